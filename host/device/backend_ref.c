/* The plain C reference backend: readable loops that define what the
 * device kernels must compute. Neighbour indices are tabulated once. Loops
 * whose iterations write only their own outputs run on all cores (OpenMP);
 * sums across iterations stay serial, so the results do not depend on the
 * thread count. */
#include <math.h>
#include <omp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#if defined(__linux__)
#include <sys/mman.h>
#endif
#if defined(__SSE2__)
#include <immintrin.h>
#endif

/* Loops below this many value updates run on one thread: a fork-join costs
 * more than they do, and with other processes on the cores (ctest -j) the
 * spinning threads cost far more. */
#define REF_PAR_MIN 65536

#include "cgrid_impl.h"

typedef struct {
  long *nb;          /* nnodes * 2*dim neighbour indices (-1: none) */
  double *u, *v;     /* working state and scratch, nnodes*nrhs */
  double *src, *res; /* source term and multigrid residual, nnodes*nrhs */
  size_t cap;        /* doubles allocated in each of u, v, src, res */
} ref_smoother;

static cgrid_status ref_setup(struct cgrid_smoother_s *s) {
  ref_smoother *r;
  CGRID_CALL(cgrid_calloc(1, sizeof *r, &r));
  int nd = 2 * s->dim;
  cgrid_status st = cgrid_calloc(s->nnodes * nd, sizeof(long), &r->nb);
  if (st) {
    free(r);
    return st;
  }
  for (size_t node = 0; node < s->nnodes; node++) {
    int ijk[3] = {(int)(node % s->n[0]), (int)((node / s->n[0]) % s->n[1]),
                  (int)(node / ((size_t)s->n[0] * s->n[1]))};
    for (int d = 0; d < nd; d++) r->nb[node * nd + d] = cgrid_smoother_neighbor(s, ijk, d);
  }
  s->impl = r;
  return CGRID_SUCCESS;
}

static void ref_free(struct cgrid_smoother_s *s) {
  ref_smoother *r = s->impl;
  free(r->nb);
  free(r->u);
  free(r->v);
  free(r->src);
  free(r->res);
  free(r);
  s->impl = NULL;
}

static cgrid_status ref_load(struct cgrid_smoother_s *s, int nrhs, const double *u,
                             cgrid_layout layout) {
  ref_smoother *r = s->impl;
  size_t n = s->nnodes * (size_t)nrhs;
  if (n > r->cap) {
    double **bufs[4] = {&r->u, &r->v, &r->src, &r->res};
    r->cap = 0;
    for (int k = 0; k < 4; k++) {
      free(*bufs[k]);
      *bufs[k] = NULL;
    }
    for (int k = 0; k < 4; k++) CGRID_CALL(cgrid_calloc(n, sizeof(double), bufs[k]));
    r->cap = n;
  }
  memcpy(r->u, u, n * sizeof(double));
  s->nrhs = nrhs;
  s->layout = layout;
  return CGRID_SUCCESS;
}

static cgrid_status ref_store(struct cgrid_smoother_s *s, double *u) {
  ref_smoother *r = s->impl;
  memcpy(u, r->u, s->nnodes * (size_t)s->nrhs * sizeof(double));
  return CGRID_SUCCESS;
}

static cgrid_status ref_finish(cgrid_context ctx) {
  (void)ctx;
  return CGRID_SUCCESS;
}

static cgrid_status ref_load_src(struct cgrid_smoother_s *s, const double *src) {
  ref_smoother *r = s->impl;
  if (src) memcpy(r->src, src, s->nnodes * (size_t)s->nrhs * sizeof(double));
  return CGRID_SUCCESS;
}

/* Offsets of axis a in the per-axis transfer tables. */
static void axis_offsets(const int *n, size_t *off) {
  off[0] = 0;
  off[1] = (size_t)n[0];
  off[2] = (size_t)n[0] + n[1];
}

/* The hot multigrid loops compiled for the host's vector width too, the
 * widest the CPU has picked at load time. The sums keep their order and
 * nothing is contracted into FMAs (ISO C mode: -ffp-contract=off; clang
 * told so below), so every version gives the same bits. */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && defined(__linux__)
#define REF_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define REF_CLONES
#endif
#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#endif
/* The chunk loops as vector loops: forced for GCC (whose -O2 cost model
 * leaves them scalar); clang vectorizes them where it can on its own and
 * warns where a forced one cannot be (sanitizer builds). */
#if defined(__clang__)
#define REF_SIMD
#else
#define REF_SIMD _Pragma("omp simd")
#endif

#define RT double
#define RV ref_view
#define RF(name) name
#include "ref_mg_real.h"
#undef RT
#undef RV
#undef RF
#define RT float
#define RV ref_fview
#define RF(name) name##_f
#include "ref_mg_real.h"
#undef RT
#undef RV
#undef RF

/* The loaded state of s. */
static ref_view loaded(const struct cgrid_smoother_s *s) {
  ref_smoother *r = s->impl;
  int nm = s->layout == CGRID_LAYOUT_NODE_RHS;
  ref_view v = {r->u,
                s->has_src ? r->src : NULL,
                r->res,
                nm ? (size_t)s->nrhs : 1,
                nm ? 1 : s->nnodes,
                s->nrhs,
                1};
  return v;
}

static cgrid_status ref_sweep(struct cgrid_smoother_s *s, int iters, double omega) {
  ref_smoother *r = s->impl;
  for (int it = 0; it < iters; it++)
    for (int h = 0; h < (omega == 0 ? 1 : 2); h++) { /* Jacobi, or red then black */
      ref_view a = loaded(s);
      pass(s, &a, r->v, omega == 0 ? -1 : h, omega == 0 ? 1.0 : omega);
      r->u = r->v;
      r->v = a.u;
    }
  return CGRID_SUCCESS;
}

/* The squared residuals of nodes lo..hi-1 added to rn and (r0 not NULL)
 * the squared residuals at a zero interior start to r0. ef/sf not NULL
 * (mixed-precision blocked cycles, bw values a node): the residual also
 * becomes the float correction's source sf and the correction ef starts at
 * 0 (both 0 at Dirichlet nodes; the device's float cycle zeroes ef itself,
 * row by row ahead of its first half-sweep). zs: the unknowns are 0 and
 * there is no source, so an unknown without a Dirichlet neighbour adds
 * exact zeros and is skipped. Each value and each norm is summed in the
 * order of one at a time; contiguous values (sr == 1) a vector at a time. */
REF_INLINE void norms_nodes(const struct cgrid_smoother_s *s, const ref_view *a, double *rn,
                            double *r0, float *ef, float *sf, int zs, size_t lo, size_t hi,
                            size_t sr) {
  ref_smoother *r = s->impl;
  const int nd = 2 * s->dim, nrhs = a->nrhs;
  const size_t sn = a->sn;
  for (size_t node = lo; node < hi; node++) {
    for (int q = 0; sf && q < nrhs; q++) sf[node * sn + q * sr] = ef[node * sn + q * sr] = 0;
    if (s->mask[node]) continue;
    const long *nb = r->nb + node * nd;
    const double *w = (s->transpose ? s->wadj : s->w) + node * nd;
    if (zs) {
      int fixed = 0;
      for (int d = 0; d < nd; d++) fixed |= s->mask[nb[d]];
      if (!fixed) continue;
    }
    const double *un = a->u + node * sn, *srcn = a->src ? a->src + node * sn : NULL;
    const int vw = (int)(sizeof(vec) / sizeof(double));
    int q1 = 0;
    if (sr == 1)
      for (; q1 + vw <= nrhs; q1 += vw) {
        vec acc = {0}, acc0 = {0}, x, y;
        for (int d = 0; d < nd; d++) {
          memcpy(&x, a->u + (size_t)nb[d] * sn + q1, sizeof x);
          acc += w[d] * x;
          if (r0 && s->mask[nb[d]]) acc0 += w[d] * x;
        }
        if (srcn) {
          memcpy(&x, srcn + q1, sizeof x);
          acc += x;
          acc0 += x;
        }
        memcpy(&x, un + q1, sizeof x);
        x = acc - x;
        memcpy(&y, rn + q1, sizeof y);
        y += x * x;
        memcpy(rn + q1, &y, sizeof y);
        if (r0) {
          memcpy(&y, r0 + q1, sizeof y);
          y += acc0 * acc0;
          memcpy(r0 + q1, &y, sizeof y);
        }
        if (sf) {
          double res[sizeof(vec) / sizeof(double)];
          memcpy(res, &x, sizeof res);
          for (int q = 0; q < vw; q++) sf[node * sn + q1 + q] = (float)res[q];
        }
      }
    for (int q = q1; q < nrhs; q++) { /* what whole vectors left, one value at a time */
      double acc = 0, acc0 = 0;
      for (int d = 0; d < nd; d++) {
        const double x = a->u[(size_t)nb[d] * sn + q * sr];
        acc += w[d] * x;
        if (s->mask[nb[d]]) acc0 += w[d] * x;
      }
      if (srcn) {
        acc += srcn[q * sr];
        acc0 += srcn[q * sr];
      }
      const double res = acc - un[q * sr];
      rn[q] += res * res;
      if (r0) r0[q] += acc0 * acc0;
      if (sf) sf[node * sn + q * sr] = (float)res;
    }
  }
}

REF_CLONES static void norms_sum(const struct cgrid_smoother_s *s, const ref_view *a, double *rn,
                                 double *r0, float *ef, float *sf, int zs, size_t lo, size_t hi) {
  REF_BY_SR(a->sr, norms_nodes, s, a, rn, r0, ef, sf, zs, lo, hi);
}

static void norms_root(int nrhs, double *rn, double *r0) {
  for (int q = 0; q < nrhs; q++) {
    rn[q] = sqrt(rn[q]);
    if (r0) r0[q] = sqrt(r0[q]);
  }
}

/* 2-norms of the residual into rn and (r0 not NULL) of the residual at a
 * zero interior start into r0 (norms_nodes). */
static void norms(const struct cgrid_smoother_s *s, const ref_view *a, double *rn, double *r0,
                  float *ef, float *sf, int zs) {
  for (int q = 0; q < a->nrhs; q++) {
    rn[q] = 0;
    if (r0) r0[q] = 0;
  }
  norms_sum(s, a, rn, r0, ef, sf, zs, 0, s->nnodes);
  norms_root(a->nrhs, rn, r0);
}


static cgrid_status ref_residual(struct cgrid_smoother_s *s, double *rn, double *r0) {
  ref_view a = loaded(s);
  norms(s, &a, rn, r0, NULL, NULL, 0);
  return CGRID_SUCCESS;
}

/* ---- multigrid transfers ---------------------------------------------- */

static cgrid_status ref_mg_restrict(struct cgrid_smoother_s *f, struct cgrid_smoother_s *c,
                                    const struct cgrid_mg_xfer *x) {
  ref_view fa = loaded(f), ca = loaded(c);
  ca.src = ((ref_smoother *)c->impl)->src;
  restrict_to(f, &fa, c, &ca, x);
  return CGRID_SUCCESS;
}

static cgrid_status ref_mg_prolong(struct cgrid_smoother_s *f, struct cgrid_smoother_s *c,
                                   const struct cgrid_mg_xfer *x) {
  ref_view fa = loaded(f), ca = loaded(c);
  prolong_from(f, &fa, c, &ca, x);
  return CGRID_SUCCESS;
}

/* ---- blocked multigrid (see the backend table's mg_blk_*) -------------- */
typedef struct {
  double *st; /* nblk * bstride */
  float *fst; /* the same for the float corrections (mixed precision) */
  size_t cap, fcap; /* their bytes (blk_map) */
  int zs; /* loaded from columns: zero at unknowns, no source (norms_nodes) */
} ref_blk;

/* Zeroed memory for the blocked states (tens of MB, every page touched in
 * each cycle): on Linux fresh anonymous pages (zero without a memset; the
 * pages a solve never touches, such as the double state's coarse levels
 * in mixed precision, cost nothing), 2 MiB aligned and in transparent huge
 * pages where the system allows them on request, so that the first touch
 * faults once per 2 MiB, not per 4 KiB, and the cycles' passes miss the
 * TLB less. *bytes is rounded up to what blk_unmap takes back. */
#if defined(__linux__) && defined(MADV_HUGEPAGE)
#define BLK_HUGE ((size_t)2 << 20)
static cgrid_status blk_map(size_t *bytes, void **out) {
  const size_t len = (*bytes + BLK_HUGE - 1) / BLK_HUGE * BLK_HUGE;
  char *p = mmap(NULL, len + BLK_HUGE, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (p == MAP_FAILED)
    return CGRID_ERR(CGRID_ERR_OUT_OF_MEMORY, "cannot map %zu bytes for the blocked cycle", len);
  char *al = (char *)(((uintptr_t)p + BLK_HUGE - 1) & ~(uintptr_t)(BLK_HUGE - 1));
  if (al > p) munmap(p, (size_t)(al - p)); /* the 2 MiB-aligned part only */
  if (p + BLK_HUGE > al) munmap(al + len, (size_t)(p + BLK_HUGE - al));
  madvise(al, len, MADV_HUGEPAGE); /* advice: without it, ordinary pages */
  *bytes = len;
  *out = al;
  return CGRID_SUCCESS;
}

static void blk_unmap(void *p, size_t bytes) {
  if (p) munmap(p, bytes);
}
#else
static cgrid_status blk_map(size_t *bytes, void **out) {
  return cgrid_calloc(*bytes, 1, out);
}

static void blk_unmap(void *p, size_t bytes) {
  (void)bytes;
  free(p);
}
#endif

/* A blocked state of at least `bytes` in *p (its size in *cap). */
static cgrid_status blk_reserve(size_t bytes, void **p, size_t *cap) {
  if (bytes <= *cap) return CGRID_SUCCESS;
  blk_unmap(*p, *cap);
  *p = NULL;
  *cap = 0;
  CGRID_CALL(blk_map(&bytes, p));
  *cap = bytes;
  return CGRID_SUCCESS;
}

/* Level l of block k. */
static ref_view blk_view(const struct cgrid_mg *mg, int k, int l) {
  double *b = ((ref_blk *)mg->blk)->st + (size_t)k * mg->bstride;
  int src = l > 0 || mg->lev[0]->has_src;
  ref_view v = {b + mg->boff[l][0],
                src ? b + mg->boff[l][1] : NULL,
                b + mg->boff[l][2],
                (size_t)mg->bw,
                1,
                mg->bw,
                0};
  return v;
}

/* Level l of block k's float correction (its source always set: level 0's
 * is the double residual). */
static ref_fview blk_fview(const struct cgrid_mg *mg, int k, int l) {
  float *b = ((ref_blk *)mg->blk)->fst + (size_t)k * mg->bstride;
  ref_fview v = {
      b + mg->boff[l][0], b + mg->boff[l][1], b + mg->boff[l][2], (size_t)mg->bw, 1, mg->bw, 0};
  return v;
}

static void ref_blk_free(struct cgrid_mg *mg) {
  ref_blk *b = mg->blk;
  if (b) {
    blk_unmap(b->st, b->cap);
    blk_unmap(b->fst, b->fcap);
  }
  free(b);
  mg->blk = NULL;
}

/* Between the loaded state a (and source), or the columns of t, and the
 * blocks' level 0, nodes lo..hi-1 (t: zero at unknowns, no source; padding
 * rhs 0). */
static void blk_copy_nodes(struct cgrid_mg *mg, int unpack, const cgrid_cols *t, const ref_view *av,
                           size_t lo, size_t hi) {
  const struct cgrid_smoother_s *s = mg->lev[0];
  ref_smoother *r = s->impl;
  const ref_view a = *av;
  const int bw = mg->bw;
  for (int k = 0; k < mg->nblk; k++) {
    ref_view b = blk_view(mg, k, 0);
    const int q0 = k * bw, nq = s->nrhs - q0 < bw ? s->nrhs - q0 : bw;
    for (size_t node = lo; node < hi; node++) {
      double *bu = b.u + node * bw;
      if (t) {
        double *row = t->a + node * t->stride;
        const int *cols = t->cols + q0;
        if (unpack)
          for (int j = 0; j < nq; j++) row[cols[j]] = bu[j];
        else if (s->mask[node])
          for (int j = 0; j < bw; j++) bu[j] = j < nq ? row[cols[j]] : 0;
        else
          memset(bu, 0, bw * sizeof *bu);
        continue;
      }
      double *au = a.u + node * a.sn + q0 * a.sr;
      if (unpack) {
        for (int j = 0; j < nq; j++) au[j * a.sr] = bu[j];
        continue;
      }
      for (int j = 0; j < bw; j++) bu[j] = j < nq ? au[j * a.sr] : 0;
      if (b.src) {
        const double *as = r->src + node * a.sn + q0 * a.sr;
        for (int j = 0; j < bw; j++) b.src[node * bw + j] = j < nq ? as[j * a.sr] : 0;
      }
    }
  }
}

static void blk_copy(struct cgrid_mg *mg, int unpack, const cgrid_cols *t) {
  const struct cgrid_smoother_s *s = mg->lev[0];
  const ref_view a = t ? (ref_view){0} : loaded(s);
  const size_t nn = s->nnodes, blk = 1024;
#pragma omp parallel for schedule(static) if (nn * (size_t)s->nrhs >= REF_PAR_MIN)
  for (size_t lo = 0; lo < nn; lo += blk)
    blk_copy_nodes(mg, unpack, t, &a, lo, nn - lo < blk ? nn : lo + blk);
}

static cgrid_status ref_blk_load(struct cgrid_mg *mg, const cgrid_cols *t) {
  size_t n = (size_t)mg->nblk * mg->bstride;
  if (!mg->blk) CGRID_CALL(cgrid_calloc(1, sizeof(ref_blk), &mg->blk));
  ref_blk *b = mg->blk;
  CGRID_CALL(blk_reserve(n * sizeof(double), (void **)&b->st, &b->cap));
  if (mg->mixed) CGRID_CALL(blk_reserve(n * sizeof(float), (void **)&b->fst, &b->fcap));
  blk_copy(mg, 0, t);
  b->zs = t != NULL && !mg->lev[0]->has_src;
  return CGRID_SUCCESS;
}

static cgrid_status ref_blk_store(struct cgrid_mg *mg, const cgrid_cols *t) {
  blk_copy(mg, 1, t);
  return CGRID_SUCCESS;
}

static void blk_vcycle(struct cgrid_mg *mg, int k) {
  ref_view v[CGRID_MG_MAX_LEVELS] = {{0}};
  for (int l = 0; l < mg->nlev; l++) v[l] = blk_view(mg, k, l);
  blk_vcycle_on(mg, v);
}

/* The float V-cycle of a mixed-precision cycle on block k's correction. */
static void blk_vcycle_f(struct cgrid_mg *mg, int k) {
  ref_fview v[CGRID_MG_MAX_LEVELS] = {{0}};
  for (int l = 0; l < mg->nlev; l++) v[l] = blk_fview(mg, k, l);
  blk_vcycle_on_f(mg, v);
}

/* u += e (the float correction) at the unknowns of nodes lo..hi-1. */
static void blk_update(const struct cgrid_smoother_s *s, const ref_view *v, const float *e, int bw,
                       size_t lo, size_t hi) {
  for (size_t node = lo; node < hi; node++)
    for (int j = 0; j < bw && !s->mask[node]; j++)
      v->u[node * bw + j] += (double)e[node * bw + j];
}

/* Mixed precision, after the float cycle (update): u += the correction at
 * the unknowns, then the norms of the double residual, the next source.
 * The update of row r (of the last axis) runs before the norms of row
 * r - 1, which read rows r - 2 to r: one pass over level 0 unless that
 * axis is periodic (the device's mg_blk_defect). */
static void blk_defect(struct cgrid_mg *mg, int k, int update, double *rn, double *rn0, int zs) {
  const struct cgrid_smoother_s *s = mg->lev[0];
  ref_view v = blk_view(mg, k, 0);
  ref_fview e = blk_fview(mg, k, 0);
  const int ax = s->dim - 1, bw = mg->bw;
  const int wave = s->ctx->mg_wave && s->dim >= 2 && s->ends[2 * ax] != CGRID_END_PERIODIC;
  const int nrow = wave ? s->n[ax] : 1;
  const size_t rs = s->nnodes / nrow;
  for (int q = 0; q < bw; q++) {
    rn[q] = 0;
    if (rn0) rn0[q] = 0;
  }
  for (int t = 0; t <= nrow; t++) {
    if (update && t < nrow) blk_update(s, &v, e.u, bw, t * rs, (t + 1) * rs);
    if (t > 0) norms_sum(s, &v, rn, rn0, e.u, e.src, zs, (t - 1) * rs, t * rs);
  }
  norms_root(bw, rn, rn0);
}

static cgrid_status ref_blk_cycle(struct cgrid_mg *mg, int cycle, const int *active, double *rn,
                                  double *rn0) {
  const int bw = mg->bw, zs = !cycle && ((ref_blk *)mg->blk)->zs;
  int fork = mg->nblk > 1 && mg->lev[0]->nnodes * (size_t)bw * mg->nblk >= REF_PAR_MIN;
#pragma omp parallel for schedule(dynamic, 1) if (fork)
  for (int k = 0; k < mg->nblk; k++) {
    if (cycle && !active[k]) continue;
    double *r0 = rn0 ? rn0 + k * bw : NULL;
    if (mg->mixed) {
      if (cycle) blk_vcycle_f(mg, k);
      blk_defect(mg, k, cycle, rn + k * bw, r0, zs);
      continue;
    }
    if (cycle) blk_vcycle(mg, k);
    ref_view v = blk_view(mg, k, 0);
    norms(mg->lev[0], &v, rn + k * bw, r0, NULL, NULL, zs);
  }
  return CGRID_SUCCESS;
}

/* ---- buffers and the deformation operations --------------------------- */
static cgrid_status ref_buf_alloc(cgrid_context ctx, cgrid_buf *b, size_t bytes, const void *init) {
  (void)ctx;
  CGRID_CALL(cgrid_calloc(bytes, 1, &b->p));
  b->bytes = bytes;
  if (init) memcpy(b->p, init, bytes);
  return CGRID_SUCCESS;
}

/* The reference path's memory is the host's: the buffer is the array. */
static cgrid_status ref_buf_alloc_host(cgrid_context ctx, cgrid_buf *b, size_t bytes, void *host) {
  (void)ctx;
  b->p = b->host = host;
  b->bytes = bytes;
  return CGRID_SUCCESS;
}

/* Only read: the array itself, as buf_alloc_host. */
static cgrid_status ref_buf_wrap_read(cgrid_context ctx, cgrid_buf *b, size_t bytes,
                                      const void *host) {
  return ref_buf_alloc_host(ctx, b, bytes, (void *)host);
}

static void ref_buf_free(cgrid_context ctx, cgrid_buf *b) {
  (void)ctx;
  if (!b->host) free(b->p);
  b->host = NULL;
  b->p = NULL;
  b->bytes = 0;
}

static cgrid_status ref_buf_write(cgrid_context ctx, cgrid_buf *b, const void *src) {
  (void)ctx;
  memcpy(b->p, src, b->bytes);
  return CGRID_SUCCESS;
}

static cgrid_status ref_buf_write_finite(cgrid_context ctx, cgrid_buf *b, const double *src,
                                         size_t *bad) {
  (void)ctx;
  *bad = cgrid_copy_finite(b->p, src, b->bytes / sizeof(double));
  return CGRID_SUCCESS;
}

static cgrid_status ref_buf_read(cgrid_context ctx, const cgrid_buf *b, void *dst) {
  (void)ctx;
  if (dst != b->p) memcpy(dst, b->p, b->bytes);
  return CGRID_SUCCESS;
}

/* Table entry q as double, whether stored as float64 or float32. */
static inline double tab(const cgrid_buf *T, size_t q) {
  return T->f32 ? (double)((const float *)T->p)[q] : ((const double *)T->p)[q];
}

static cgrid_status ref_field(cgrid_context ctx, size_t nnodes, int ncol, int dim,
                              const cgrid_buf *T, const cgrid_buf *v, cgrid_buf *field) {
  const double *vv = v->p;
  double *f = field->p;
  const int fs = cgrid_field_stride(dim);
#pragma omp parallel for schedule(static) if (nnodes * (size_t)ncol * dim >= REF_PAR_MIN)
  for (size_t node = 0; node < nnodes; node++) {
    for (int c = 0; c < dim; c++) {
      double acc = 0.0;
      for (int p = 0; p < ncol; p++) acc += tab(T, (node * ncol + p) * dim + c) * vv[p];
      f[node * fs + c] = acc;
    }
    for (int c = dim; c < fs; c++) f[node * fs + c] = 0.0;
  }
  return CGRID_SUCCESS;
}

static cgrid_status ref_field_t(cgrid_context ctx, size_t nnodes, int ncol, int dim,
                                const cgrid_buf *T, const cgrid_buf *g, cgrid_buf *part,
                                cgrid_buf *gcol) {
  const double *gg = g->p;
  double *pp = part->p, *out = gcol->p;
  const size_t nb = CGRID_FIELD_T_BLOCKS, bs = (nnodes + nb - 1) / nb;
#pragma omp parallel for schedule(static) if (nnodes * (size_t)ncol * dim >= REF_PAR_MIN)
  for (size_t b = 0; b < nb; b++) { /* the kernel's order: blocks, then nodes ascending */
    size_t lo = b * bs, hi = lo + bs < nnodes ? lo + bs : nnodes;
    for (int p = 0; p < ncol; p++) {
      double acc = 0.0;
      for (size_t node = lo; node < hi; node++)
        for (int c = 0; c < dim; c++)
          acc += tab(T, (node * ncol + p) * dim + c) * gg[node * dim + c];
      pp[b * ncol + p] = acc;
    }
  }
  for (int p = 0; p < ncol; p++) {
    double acc = 0.0;
    for (size_t b = 0; b < nb; b++) acc += pp[b * ncol + p];
    out[p] = acc;
  }
  return CGRID_SUCCESS;
}

/* Interpolation of one slot, any dimension: the definition (the kernel's
 * order: corners in bit order, weights multiplied by axis, sums from 0.0).
 * The 3-D and 2-D loops below are the same arithmetic with the dimension,
 * the field stride and (for cell-base grids) the corner offsets fixed, so
 * that the compiler keeps the values in registers; same bits. */
static void interp_slot(const cgrid_interp *ip, size_t q, const int32_t *cell, const double *xi,
                        const double *f, double *acc) {
  const int dim = ip->dim, n0 = ip->n[0], n1 = ip->n[1], n2 = ip->n[2];
  const int nc0 = (ip->periodic & 1) ? n0 : n0 - 1, nc1 = (ip->periodic & 2) ? n1 : n1 - 1;
  int c = cell[q];
  if (c < 0) return;
  int ci, cj, ck;
  if (ip->base) { /* c is the first corner node */
    ci = c % n0;
    cj = (c / n0) % n1;
    ck = c / (n0 * n1);
  } else {
    ci = c % nc0;
    cj = (c / nc0) % nc1;
    ck = c / (nc0 * nc1);
  }
  int iv[2] = {ci, ci + 1 == n0 ? 0 : ci + 1}, jv[2] = {cj, cj + 1 == n1 ? 0 : cj + 1};
  int kv[2] = {ck, dim == 3 ? (ck + 1 == n2 ? 0 : ck + 1) : 0};
  double w0[2] = {1.0 - xi[q * dim], xi[q * dim]}, w1[2] = {1.0 - xi[q * dim + 1], xi[q * dim + 1]};
  double w2[2] = {dim == 3 ? 1.0 - xi[q * dim + 2] : 1.0, dim == 3 ? xi[q * dim + 2] : 0.0};
  for (int k = 0; k < (1 << dim); k++) {
    int a = k & 1, b = (k >> 1) & 1, e = (k >> 2) & 1;
    double w = w0[a] * w1[b];
    if (dim == 3) w *= w2[e];
    size_t node = (size_t)iv[a] + (size_t)n0 * ((size_t)jv[b] + (size_t)n1 * kv[e]);
    for (int d = 0; d < dim; d++) acc[d] += w * f[node * cgrid_field_stride(dim) + d];
  }
}

/* 3-D trilinear sum at the corners i + j + k (node offsets, i in {i0, i1}
 * etc.), field padded to four: interp_slot's order, a corner's four
 * values as one vector (the pad lane 0, dropped). Separate multiplies and
 * adds, lane by lane: the scalar loop's bits on any vector width. */
typedef double ref_v4d __attribute__((vector_size(32)));
#define REF_INLINE static inline __attribute__((always_inline))
REF_INLINE void tri3(const double *t, const double *f, size_t i0, size_t i1, size_t j0,
                        size_t j1, size_t k0, size_t k1, double *acc) {
  const double a0 = 1.0 - t[0], b0 = 1.0 - t[1], e0 = 1.0 - t[2];
  const double w[8] = {a0 * b0 * e0,   t[0] * b0 * e0,   a0 * t[1] * e0,   t[0] * t[1] * e0,
                       a0 * b0 * t[2], t[0] * b0 * t[2], a0 * t[1] * t[2], t[0] * t[1] * t[2]};
  const size_t node[8] = {i0 + j0 + k0, i1 + j0 + k0, i0 + j1 + k0, i1 + j1 + k0,
                          i0 + j0 + k1, i1 + j0 + k1, i0 + j1 + k1, i1 + j1 + k1};
  ref_v4d s = {0.0, 0.0, 0.0, 0.0};
  /* unrolled: at -O2 GCC kept the loop, with s in memory (same bits) */
#pragma GCC unroll 8
  for (int k = 0; k < 8; k++) {
    ref_v4d fk, wk = {w[k], w[k], w[k], w[k]};
    memcpy(&fk, f + 4 * node[k], sizeof fk);
    s += wk * fk;
  }
  acc[0] = s[0];
  acc[1] = s[1];
  acc[2] = s[2];
}

/* The trilinear sum of slot q of a 3-D association into acc (zeros
 * outside the grid). */
REF_INLINE void interp3_acc(const cgrid_interp *ip, size_t q, const int32_t *cell,
                               const double *xi, const double *f, double *acc) {
  const size_t n0 = (size_t)ip->n[0], n01 = n0 * ip->n[1];
  int c = cell[q];
  if (c >= 0 && ip->base)
    tri3(xi + 3 * q, f, (size_t)c, (size_t)c + 1, 0, n0, 0, n01, acc);
  else if (c >= 0)
    interp_slot(ip, q, cell, xi, f, acc); /* periodic axes: wrapped corners */
}

/* The base of a slot given no x_in: 0.0 + acc, the bits of a zero x_in. */
static const double ref_zero3[3] = {0.0, 0.0, 0.0};

/* The slots lo..hi-1 of a 3-D association. (An AVX clone of this loop
 * measured no faster: the loop waits on memory.) */
static void interp3_slots(const cgrid_interp *ip, size_t lo, size_t hi, const int32_t *cell,
                          const double *xi, const double *f, const double *xin, int in_slots,
                          double *xout) {
  const uint32_t *order = ip->sorted ? ip->order.p : NULL;
  for (size_t q = lo; q < hi; q++) {
    size_t p = order ? order[q] : q, pin = in_slots ? q : p;
    double acc[3] = {0.0, 0.0, 0.0};
    interp3_acc(ip, q, cell, xi, f, acc);
    const double *b = xin ? xin + 3 * pin : ref_zero3;
    xout[3 * p] = b[0] + acc[0];
    xout[3 * p + 1] = b[1] + acc[1];
    xout[3 * p + 2] = b[2] + acc[2];
  }
}

#if defined(__SSE2__)
#define REF_STREAM 1
#define REF_STREAM_SLOTS interp3_slots_stream
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
/* Three 64-byte lines from buf to o (both 64-byte aligned) by AVX-512
 * non-temporal stores, a whole line per store (the SSE2 ones, 16 bytes a
 * store, timed slower than ordinary stores in three early runs at 10^7
 * points on a loaded machine; the two were not timed against each other).
 * A function of its own, so that no arithmetic is compiled for AVX-512
 * (whose FMA would change the bits of contracted expressions). */
__attribute__((target("avx512f"), noinline)) static void ref_stream3_512(double *o,
                                                                          const double *buf) {
  _mm512_stream_pd(o, _mm512_load_pd(buf));
  _mm512_stream_pd(o + 8, _mm512_load_pd(buf + 8));
  _mm512_stream_pd(o + 16, _mm512_load_pd(buf + 16));
}
#define REF_HAVE_512() __builtin_cpu_supports("avx512f")
#else
#define ref_stream3_512(o, buf) ((void)(o), (void)(buf))
#define REF_HAVE_512() 0
#endif

/* interp3_slots for slots that are points (unsorted): x_out is written in
 * order and not read again soon, so whole 64-byte lines of it go out by
 * non-temporal stores (SSE2, in every x86-64; AVX-512 where the CPU has
 * it), which skip the read for ownership an ordinary store makes of each
 * line (24 of a point's 100 bytes of traffic). Eight points are three
 * lines: they are computed into a buffer, then streamed; the partial lines
 * at the block's ends take ordinary stores, so no line mixes the two. Same
 * arithmetic: same bits. */
REF_INLINE void stream_slots(const cgrid_interp *ip, size_t lo, size_t hi, const int32_t *cell,
                             const double *xi, const double *f, const double *xin, double *xout,
                             int lines512) {
  size_t q = lo;
  while (q < hi && ((uintptr_t)(xout + 3 * q) % 64 || hi - q < 8)) /* to a line's start */
    interp3_slots(ip, q, q + 1, cell, xi, f, xin, 1, xout), q++;
  for (; q + 8 <= hi; q += 8) {
    double buf[24] __attribute__((aligned(64)));
    for (int k = 0; k < 8; k++) {
      double acc[3] = {0.0, 0.0, 0.0};
      interp3_acc(ip, q + k, cell, xi, f, acc);
      const double *b = xin ? xin + 3 * (q + k) : ref_zero3;
      for (int d = 0; d < 3; d++) buf[3 * k + d] = b[d] + acc[d];
    }
    if (lines512)
      ref_stream3_512(xout + 3 * q, buf);
    else
      for (int k = 0; k < 24; k += 2) _mm_stream_pd(xout + 3 * q + k, _mm_load_pd(buf + k));
  }
  interp3_slots(ip, q, hi, cell, xi, f, xin, 1, xout); /* the last partial line */
  _mm_sfence(); /* the streamed lines visible before the block counts as done */
}

static void stream_slots_sse2(const cgrid_interp *ip, size_t lo, size_t hi, const int32_t *cell,
                              const double *xi, const double *f, const double *xin,
                              double *xout) {
  stream_slots(ip, lo, hi, cell, xi, f, xin, xout, 0);
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
/* The same loop with the corners' 4-vectors as one AVX register (half the
 * vector instructions; not timed apart from the streamed stores). AVX2
 * without FMA, so multiplies and adds stay separate: same bits. */
__attribute__((target("avx2"))) static void stream_slots_avx2(
    const cgrid_interp *ip, size_t lo, size_t hi, const int32_t *cell, const double *xi,
    const double *f, const double *xin, double *xout) {
  stream_slots(ip, lo, hi, cell, xi, f, xin, xout, REF_HAVE_512());
}
#define REF_HAVE_AVX2() __builtin_cpu_supports("avx2")
#else
#define stream_slots_avx2 stream_slots_sse2
#define REF_HAVE_AVX2() 0
#endif

static void interp3_slots_stream(const cgrid_interp *ip, size_t lo, size_t hi,
                                 const int32_t *cell, const double *xi, const double *f,
                                 const double *xin, double *xout) {
  if (REF_HAVE_AVX2())
    stream_slots_avx2(ip, lo, hi, cell, xi, f, xin, xout);
  else
    stream_slots_sse2(ip, lo, hi, cell, xi, f, xin, xout);
}
#else
#define REF_STREAM 0
#define REF_STREAM_SLOTS(ip, lo, hi, cell, xi, f, xin, xout) \
  interp3_slots(ip, lo, hi, cell, xi, f, xin, 1, xout)
#endif

/* The slots lo..hi-1 of a 2-D (or any) association. */
static void interp_slots(const cgrid_interp *ip, size_t lo, size_t hi, const int32_t *cell,
                         const double *xi, const double *f, const double *xin, int in_slots,
                         double *xout) {
  const uint32_t *order = ip->sorted ? ip->order.p : NULL;
  const int dim = ip->dim;
  const size_t n0 = (size_t)ip->n[0];
  for (size_t q = lo; q < hi; q++) {
    size_t p = order ? order[q] : q, pin = in_slots ? q : p;
    double acc[3] = {0.0, 0.0, 0.0};
    int c = cell[q];
    if (c >= 0 && dim == 2 && ip->base) {
      const double *t = xi + 2 * q, *fb = f + 2 * (size_t)c, *fa = fb + 2 * n0;
      const double a0 = 1.0 - t[0], b0 = 1.0 - t[1];
      const double w[4] = {a0 * b0, t[0] * b0, a0 * t[1], t[0] * t[1]};
      acc[0] = (((acc[0] + w[0] * fb[0]) + w[1] * fb[2]) + w[2] * fa[0]) + w[3] * fa[2];
      acc[1] = (((acc[1] + w[0] * fb[1]) + w[1] * fb[3]) + w[2] * fa[1]) + w[3] * fa[3];
    } else if (c >= 0)
      interp_slot(ip, q, cell, xi, f, acc);
    const double *b = xin ? xin + pin * dim : ref_zero3;
    for (int d = 0; d < dim; d++) xout[p * dim + d] = b[d] + acc[d];
  }
}

static cgrid_status ref_interp(cgrid_context ctx, const cgrid_interp *ip, const cgrid_buf *field,
                               const cgrid_buf *x_in, cgrid_buf *x_out) {
  const int32_t *cell = ip->cell.p;
  const double *xi = ip->xi.p, *f = field->p, *xin = x_in ? x_in->p : NULL;
  double *xout = x_out->p;
  const int in_slots = !ip->sorted || x_in == &ip->x0; /* slot q holds point order[q] */
  const int streams = cgrid_interp_streams(ip);
  /* blocks of slots taken by whichever thread is free (a busy core does
   * not hold the others up); every slot is computed alone: same bits */
  const size_t np = ip->npts, blk = 4096;
#pragma omp parallel for schedule(dynamic, 1) if (np >= REF_PAR_MIN / 8)
  for (size_t lo = 0; lo < np; lo += blk) {
    size_t hi = np - lo < blk ? np : lo + blk;
    if (REF_STREAM && streams)
      REF_STREAM_SLOTS(ip, lo, hi, cell, xi, f, xin, xout);
    else if (ip->dim == 3)
      interp3_slots(ip, lo, hi, cell, xi, f, xin, in_slots, xout);
    else
      interp_slots(ip, lo, hi, cell, xi, f, xin, in_slots, xout);
  }
  return CGRID_SUCCESS;
}

/* g = W^T u: a gather per node over its (point, weight) entries in
 * ascending point order, so every node's sum has one order whatever the
 * threads: deterministic and the same bits on every run. Parallel by the
 * number of entries (a small grid of many points has few nodes and much
 * work); by component, as the kernel interp_t3. */
static cgrid_status ref_interp_t(cgrid_context ctx, const cgrid_interp *ip, const cgrid_buf *u,
                                 cgrid_buf *g) {
  const int dim = ip->dim;
  const uint32_t *ptr = ip->tptr.p, *pt = ip->tpt.p;
  const double *tw = ip->tw.p, *uu = (const double *)u->p + u->off;
  double *out = g->p;
  const size_t nn = ip->nnodes, work = (size_t)ptr[nn] * dim;
#pragma omp parallel for schedule(dynamic, 16) if (work >= REF_PAR_MIN && nn > 1)
  for (size_t node = 0; node < nn; node++) {
    double acc[3] = {0.0, 0.0, 0.0};
    if (dim == 3)
      for (uint32_t e = ptr[node], end = ptr[node + 1]; e < end; e++) {
        const double *up = uu + (size_t)pt[e] * 3, w = tw[e];
        acc[0] += w * up[0];
        acc[1] += w * up[1];
        acc[2] += w * up[2];
      }
    else
      for (uint32_t e = ptr[node]; e < ptr[node + 1]; e++)
        for (int d = 0; d < dim; d++) acc[d] += tw[e] * uu[(size_t)pt[e] * dim + d];
    for (int d = 0; d < dim; d++) out[node * dim + d] = acc[d];
  }
  return CGRID_SUCCESS;
}

/* ---- free-form deformation --------------------------------------------- */
#define REF_FFD_MAX 64
static void ffd_bases(const cgrid_ffd_points *fp, const double *u, double (*b)[REF_FFD_MAX]) {
  for (int a = 0; a < 3; a++) cgrid_ffd_basis1d(fp->basis, fp->n[a], fp->degree[a], u[a], b[a]);
}

static cgrid_status ref_ffd_apply(cgrid_context ctx, const cgrid_ffd_points *fp, const cgrid_buf *P,
                                  const cgrid_buf *x_in, cgrid_buf *x_out) {
  const double *u = fp->u.p, *pp = P->p, *xi = x_in->p;
  const int32_t *in = fp->in.p;
  double *xo = x_out->p;
  const int n0 = fp->n[0], n1 = fp->n[1], n2 = fp->n[2];
#pragma omp parallel for schedule(static) if (fp->npts * (size_t)fp->n[0] * fp->n[1] * fp->n[2] >= \
                                              REF_PAR_MIN)
  for (size_t p = 0; p < fp->npts; p++) {
    double acc[3] = {0.0, 0.0, 0.0};
    if (in[p]) {
      double b[3][REF_FFD_MAX];
      ffd_bases(fp, u + 3 * p, b);
      for (int i = 0; i < n0; i++)
        for (int j = 0; j < n1; j++) {
          double wij = b[0][i] * b[1][j];
          for (int k = 0; k < n2; k++) {
            double w = wij * b[2][k];
            const double *q = pp + 3 * (size_t)((i * n1 + j) * n2 + k);
            acc[0] += w * q[0];
            acc[1] += w * q[1];
            acc[2] += w * q[2];
          }
        }
    }
    for (int c = 0; c < 3; c++) xo[3 * p + c] = xi[3 * p + c] + acc[c];
  }
  return CGRID_SUCCESS;
}

static cgrid_status ref_ffd_apply_t(cgrid_context ctx, const cgrid_ffd_points *fp,
                                    const cgrid_buf *s, cgrid_buf *G) {
  const double *u = fp->u.p, *ss = (const double *)s->p + s->off;
  const int32_t *in = fp->in.p;
  double *g = G->p;
  const int n0 = fp->n[0], n1 = fp->n[1], n2 = fp->n[2], ncp = n0 * n1 * n2;
#pragma omp parallel for schedule(dynamic) if (fp->npts * (size_t)ncp >= REF_PAR_MIN)
  for (int cp = 0; cp < ncp; cp++) { /* the order the kernel uses: per point, ascending */
    int i = cp / (n1 * n2), j = (cp / n2) % n1, k = cp % n2;
    double acc[3] = {0.0, 0.0, 0.0};
    for (size_t p = 0; p < fp->npts; p++) {
      if (!in[p]) continue;
      double b[3][REF_FFD_MAX];
      ffd_bases(fp, u + 3 * p, b);
      double w = b[0][i] * b[1][j] * b[2][k];
      for (int c = 0; c < 3; c++) acc[c] += w * ss[3 * p + c];
    }
    for (int c = 0; c < 3; c++) g[3 * cp + c] = acc[c];
  }
  return CGRID_SUCCESS;
}

/* The host itself: its memory, its cores, no programs to build. */
static cgrid_status ref_open(cgrid_context ctx, int index, cgrid_device_caps *caps) {
  snprintf(ctx->device_name, sizeof ctx->device_name, "ref (plain C reference path)");
  long pages = sysconf(_SC_PHYS_PAGES), psz = sysconf(_SC_PAGESIZE);
  *caps = (cgrid_device_caps){
      .kind = CGRID_KIND_HOST,
      .host_memory = 1,
      .align = 1,
      .compute_units = omp_get_num_procs(),
      .global_mem = pages > 0 && psz > 0 ? (uint64_t)pages * (uint64_t)psz : 0,
      .fp64 = 1,
      /* blocked cycles from 2^17 values up (2 cores, bench_solvers: 201x81
       * with 64 rhs 42 ms blocked, 96-124 level by level; 21x11x11 with 72,
       * 6-9 vs 9 ms; below, level by level is faster: 81x21 with 46 rhs,
       * 15 vs 19 ms) */
      .mg_blocks = (size_t)1 << 17,
      .host_tables = 0,
  };
  return CGRID_SUCCESS;
}

static void ref_close(cgrid_context ctx) {
  ctx->impl = NULL;
}

static cgrid_status ref_build_programs(cgrid_context ctx, int *nprograms) {
  *nprograms = 0;
  return CGRID_SUCCESS;
}

const cgrid_backend cgrid_backend_ref = {
    .name = "ref",
    .list = NULL, /* one device, by its name */
    .open = ref_open,
    .close = ref_close,
    .build_programs = ref_build_programs,
    .smoother_setup = ref_setup,
    .smoother_free = ref_free,
    .smoother_load = ref_load,
    .smoother_sweep = ref_sweep,
    .smoother_residual = ref_residual,
    .smoother_store = ref_store,
    .smoother_load_src = ref_load_src,
    .finish = ref_finish,
    .mg_restrict = ref_mg_restrict,
    .mg_prolong = ref_mg_prolong,
    .mg_blk_load = ref_blk_load,
    .mg_blk_store = ref_blk_store,
    .mg_blk_cycle = ref_blk_cycle,
    .mg_blk_free = ref_blk_free,
    .buf_alloc = ref_buf_alloc,
    .buf_free = ref_buf_free,
    .buf_write = ref_buf_write,
    .buf_read = ref_buf_read,
    .buf_alloc_host = ref_buf_alloc_host,
    .buf_wrap_read = ref_buf_wrap_read,
    .buf_write_finite = ref_buf_write_finite,
    .field = ref_field,
    .field_t = ref_field_t,
    .interp = ref_interp,
    .interp_t = ref_interp_t,
    .ffd_apply = ref_ffd_apply,
    .ffd_apply_t = ref_ffd_apply_t,
};
