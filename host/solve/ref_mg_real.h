/* The reference path's multigrid building blocks for one value type,
 * included by backend_ref.c twice: RT double (the solvers; RV ref_view,
 * names as they are) and RT float (the corrections of mixed-precision
 * blocked cycles; RV ref_fview, names with _f), the same loops as
 * kernels/smooth.cl's, which reads weights as doubles and rounds them
 * where they are used, as here. */
#ifndef REF_CHUNK
#define REF_CHUNK 64     /* right-hand sides a vector loop takes at a time */
#define REF_NODE_BLK 256 /* nodes a call of a cloned loop takes */
/* f(..., sr) with a literal 1 where the rhs stride sr is 1 (node-major and
 * blocked states; for the transfers, on both levels): the inlined chunk
 * loops then load a node's values as vectors instead of one by one (the
 * same operations, the same bits). */
#define REF_BY_SR(sr, f, ...)          \
  do {                                 \
    if ((sr) == 1)                     \
      f(__VA_ARGS__, (size_t)1);       \
    else                               \
      f(__VA_ARGS__, (sr));            \
  } while (0)
#define REF_INLINE static inline __attribute__((always_inline))
#define REF_VBYTES 64
#define REF_VW ((int)(REF_VBYTES / sizeof(RT))) /* values of a vector */
#endif

/* A state to work on: value (node n, rhs q) at u[n*sn + q*sr], likewise
 * its source (NULL: none) and multigrid residual; par: loops may fork. */
typedef struct {
  RT *u, *src, *res;
  size_t sn, sr;
  int nrhs, par;
} RV;

static int RF(par_loop)(const struct cgrid_smoother_s *s, const RV *a) {
  return a->par && s->nnodes * (size_t)a->nrhs >= REF_PAR_MIN;
}

/* Contiguous values (sr == 1) a vector at a time: 64 bytes, one AVX-512
 * register (the compiler splits it where the CPU has narrower ones), its
 * sum kept in a register across the terms. Element-wise operations in the
 * same order as one value at a time, so the same bits. */
typedef RT RF(vec) __attribute__((vector_size(REF_VBYTES)));

/* *out = the stencil sum (+ source) of contiguous values q.. of a node:
 * wr[d] its weights, rounded. */
REF_INLINE void RF(stencil_vec)(RF(vec) * out, const RT *u, const RT *srcn, const long *nb,
                                const RT *wr, int nd, size_t sn, int q) {
  RF(vec) a = {0}, x;
  for (int d = 0; d < nd; d++) {
    memcpy(&x, u + (size_t)nb[d] * sn + q, sizeof x);
    a += wr[d] * x;
  }
  if (srcn) {
    memcpy(&x, srcn + q, sizeof x);
    a += x;
  }
  *out = a;
}

/* The same for the two vectors at q and q + REF_VW, their sums side by
 * side (two independent chains of additions in flight). */
REF_INLINE void RF(stencil_vec2)(RF(vec) * out, const RT *u, const RT *srcn, const long *nb,
                                 const RT *wr, int nd, size_t sn, int q) {
  RF(vec) a = {0}, b = {0}, x, y;
  for (int d = 0; d < nd; d++) {
    const RT *p = u + (size_t)nb[d] * sn + q;
    memcpy(&x, p, sizeof x);
    memcpy(&y, p + REF_VW, sizeof y);
    a += wr[d] * x;
    b += wr[d] * y;
  }
  if (srcn) {
    memcpy(&x, srcn + q, sizeof x);
    memcpy(&y, srcn + q + REF_VW, sizeof y);
    a += x;
    b += y;
  }
  out[0] = a;
  out[1] = b;
}

/* A relaxed (color >= 0) or Jacobi update of the contiguous values q.. of
 * a node from their stencil sum acc; res: also the residual dg (acc - new). */
REF_INLINE void RF(relax_vec)(const RF(vec) * acc, const RT *un, RT *vn, RT *rn, int q, int color,
                              RT om, RT dg) {
  RF(vec) old, nw;
  memcpy(&old, un + q, sizeof old);
  nw = color >= 0 ? old + om * (*acc - old) : *acc;
  memcpy(vn + q, &nw, sizeof nw);
  if (rn) {
    RF(vec) r = dg * (*acc - nw);
    memcpy(rn + q, &r, sizeof r);
  }
}
/* acc[q] = sum over the neighbours d, ascending, of w[d] times the value
 * (nb[d], q0 + q), plus the source's, for q < m: from 0, one value's order
 * (vector loops over the right-hand sides, the same bits). */
REF_INLINE void RF(stencil_sum)(RT *acc, const RT *u, const RT *srcn, const long *nb,
                                const double *w, int nd, size_t sn, size_t sr, int q0, int m) {
  int q1 = 0;
  if (sr == 1) { /* whole vectors: the sum in a register, term by term */
    RT wr[6];
    for (int d = 0; d < nd; d++) wr[d] = (RT)w[d];
    for (; q1 + REF_VW <= m; q1 += REF_VW) {
      RF(vec) a;
      RF(stencil_vec)(&a, u, srcn, nb, wr, nd, sn, q0 + q1);
      memcpy(acc + q1, &a, sizeof a);
    }
  }
  if (q1 == m) return;
REF_SIMD
  for (int q = q1; q < m; q++) acc[q] = 0;
  for (int d = 0; d < nd; d++) {
    const RT wd = (RT)w[d], *ud = u + (size_t)nb[d] * sn + (size_t)q0 * sr;
REF_SIMD
    for (int q = q1; q < m; q++) acc[q] += wd * ud[q * sr];
  }
  if (srcn) {
    const RT *sq = srcn + (size_t)q0 * sr;
REF_SIMD
    for (int q = q1; q < m; q++) acc[q] += sq[q * sr];
  }
}

/* One pass over the nodes from a->u into v (v may be a->u where no two
 * nodes of one color are neighbours): color -1 updates every node
 * (Jacobi), 0/1 only nodes with (i+j+k)%2 == color, relaxed by omega.
 * A node's right-hand sides go in chunks of REF_CHUNK, neighbour by
 * neighbour over the chunk (vector loops over the right-hand sides); each
 * value still sums its neighbours in ascending order from 0: the bits of
 * one value at a time. */
/* Node `node` from a->u into v (color < 0: Jacobi, else relaxed by om).
 * res (not NULL, in place only): also its residual dg (sum - new value),
 * the residual stage's value where its neighbours no longer change. */
REF_INLINE void RF(relax_at)(
    const struct cgrid_smoother_s *s, const ref_smoother *r, const RV *a, RT *v, size_t node,
    int color, RT om, RT *res, RT dg, size_t sr) {
  const int nd = 2 * s->dim, nrhs = a->nrhs;
  const size_t sn = a->sn;
  const long *nb = r->nb + node * nd;
  const double *w = (s->transpose ? s->wadj : s->w) + node * nd;
  const RT *un = a->u + node * sn, *srcn = a->src ? a->src + node * sn : NULL;
  RT *vn = v + node * sn;
  int q1 = 0;
  if (sr == 1) { /* whole vectors, in registers from the loads to the stores */
    RT wr[6];
    for (int d = 0; d < nd; d++) wr[d] = (RT)w[d];
    RT *rn = res ? res + node * sn : NULL;
    for (; q1 + 2 * REF_VW <= nrhs; q1 += 2 * REF_VW) {
      RF(vec) acc[2];
      RF(stencil_vec2)(acc, a->u, srcn, nb, wr, nd, sn, q1);
      RF(relax_vec)(acc, un, vn, rn, q1, color, om, dg);
      RF(relax_vec)(acc + 1, un, vn, rn, q1 + REF_VW, color, om, dg);
    }
    for (; q1 + REF_VW <= nrhs; q1 += REF_VW) {
      RF(vec) acc;
      RF(stencil_vec)(&acc, a->u, srcn, nb, wr, nd, sn, q1);
      RF(relax_vec)(&acc, un, vn, rn, q1, color, om, dg);
    }
  }
  for (int q0 = q1; q0 < nrhs; q0 += REF_CHUNK) { /* the rest, chunk by chunk */
    const int m = nrhs - q0 < REF_CHUNK ? nrhs - q0 : REF_CHUNK;
    RT acc[REF_CHUNK];
    RF(stencil_sum)(acc, a->u, srcn, nb, w, nd, sn, sr, q0, m);
    const RT *oq = un + (size_t)q0 * sr;
    RT *vq = vn + (size_t)q0 * sr;
    if (res) {
      RT *rq = res + node * sn + (size_t)q0 * sr;
REF_SIMD
      for (int q = 0; q < m; q++) {
        const RT nw = oq[q * sr] + om * (acc[q] - oq[q * sr]);
        vq[q * sr] = nw;
        rq[q * sr] = dg * (acc[q] - nw);
      }
    } else if (color >= 0) {
REF_SIMD
      for (int q = 0; q < m; q++) vq[q * sr] = oq[q * sr] + om * (acc[q] - oq[q * sr]);
    } else {
REF_SIMD
      for (int q = 0; q < m; q++) vq[q * sr] = acc[q];
    }
  }
}

REF_INLINE void RF(pass_nodes_sr)(const struct cgrid_smoother_s *s, const RV *a, RT *v, int color,
                                  double omega, size_t lo, size_t hi, size_t sr) {
  const ref_smoother *r = s->impl;
  const int nrhs = a->nrhs;
  const size_t sn = a->sn;
  for (size_t node = lo; node < hi; node++) {
    int par =
        (int)((node % s->n[0] + (node / s->n[0]) % s->n[1] + node / ((size_t)s->n[0] * s->n[1])) &
              1);
    if (!s->mask[node] && (color < 0 || par == color)) {
      RF(relax_at)(s, r, a, v, node, color, (RT)omega, NULL, 0, sr);
      continue;
    }
    const RT *un = a->u + node * sn;
    RT *vn = v + node * sn;
    if (vn != un)
      for (int q = 0; q < nrhs; q++) vn[q * sr] = un[q * sr];
  }
}

REF_CLONES static void RF(pass_nodes)(const struct cgrid_smoother_s *s, const RV *a, RT *v,
                                     int color, double omega, size_t lo, size_t hi) {
  REF_BY_SR(a->sr, RF(pass_nodes_sr), s, a, v, color, omega, lo, hi);
}

static void RF(pass)(const struct cgrid_smoother_s *s, const RV *a, RT *v, int color,
                     double omega) {
  const size_t nn = s->nnodes, blk = REF_NODE_BLK;
#pragma omp parallel for schedule(static) if (RF(par_loop)(s, a))
  for (size_t lo = 0; lo < nn; lo += blk)
    RF(pass_nodes)(s, a, v, color, omega, lo, nn - lo < blk ? nn : lo + blk);
}

/* Red-black sweeps of the blocked cycle: in place, or (a periodic axis of
 * odd length) through the residual array and back. */
static void RF(blk_sweeps)(const struct cgrid_smoother_s *s, const RV *a, int iters, double omega) {
  int inpl = cgrid_mg_inplace(s);
  RV b = *a;
  b.u = a->res;
  for (int it = 0; it < iters; it++) {
    RF(pass)(s, a, inpl ? a->u : a->res, 0, omega);
    RF(pass)(s, inpl ? a : &b, a->u, 1, omega);
  }
}

/* The fine residual of node `node` into fa->res (restrict_to), in
 * pass_nodes' chunks: each value's sum in the order of one at a time. */
REF_INLINE void RF(residual_at)(
    const struct cgrid_smoother_s *f, const ref_smoother *rf, const RV *fa, size_t node,
    size_t sr) {
  const int nd = 2 * f->dim, nrhs = fa->nrhs;
  const size_t sn = fa->sn;
  const long *nb = rf->nb + node * nd;
  const double *w = (f->transpose ? f->wadj : f->w) + node * nd;
  RT *res = fa->res + node * sn;
  if (f->mask[node]) {
    for (int q = 0; q < nrhs; q++) res[q * sr] = 0;
    return;
  }
  const RT dg = (RT)f->diag[node], *un = fa->u + node * sn;
  for (int q0 = 0; q0 < nrhs; q0 += REF_CHUNK) {
    const int m = nrhs - q0 < REF_CHUNK ? nrhs - q0 : REF_CHUNK;
    RT acc[REF_CHUNK];
    RF(stencil_sum)(acc, fa->u, fa->src ? fa->src + node * sn : NULL, nb, w, nd, sn, sr, q0, m);
    const RT *oq = un + (size_t)q0 * sr;
    RT *rq = res + (size_t)q0 * sr;
REF_SIMD
    for (int q = 0; q < m; q++) rq[q * sr] = dg * (acc[q] - oq[q * sr]);
  }
}

REF_INLINE void RF(residual_nodes_sr)(const struct cgrid_smoother_s *f, const RV *fa, size_t lo,
                                      size_t hi, size_t sr) {
  for (size_t node = lo; node < hi; node++) RF(residual_at)(f, f->impl, fa, node, sr);
}

REF_CLONES static void RF(residual_nodes)(const struct cgrid_smoother_s *f, const RV *fa,
                                         size_t lo, size_t hi) {
  REF_BY_SR(fa->sr, RF(residual_nodes_sr), f, fa, lo, hi);
}

/* acc[q] = sum over e < n, ascending, of w[e] times the value (row[e],
 * q0 + q) of a state with strides sn, sr, for q < m: from 0, one value's
 * order (restriction and prolongation). */
/* *out = the same sum for the contiguous values q.. of the rows. */
REF_INLINE void RF(rows_vec)(RF(vec) * out, const RT *a, size_t sn, const size_t *row,
                             const RT *w, int n, int q) {
  RF(vec) s = {0}, x;
  for (int e = 0; e < n; e++) {
    memcpy(&x, a + row[e] * sn + q, sizeof x);
    s += w[e] * x;
  }
  *out = s;
}

REF_INLINE void RF(rows_sum)(RT *acc, const RT *a, size_t sn, size_t sr, const size_t *row,
                             const RT *w, int n, int q0, int m) {
  int q1 = 0;
  if (sr == 1)
    for (; q1 + REF_VW <= m; q1 += REF_VW) {
      RF(vec) s;
      RF(rows_vec)(&s, a, sn, row, w, n, q0 + q1);
      memcpy(acc + q1, &s, sizeof s);
    }
  if (q1 == m) return;
REF_SIMD
  for (int q = q1; q < m; q++) acc[q] = 0;
  for (int e = 0; e < n; e++) {
    const RT we = w[e], *ae = a + row[e] * sn + (size_t)q0 * sr;
REF_SIMD
    for (int q = q1; q < m; q++) acc[q] += we * ae[q * sr];
  }
}

/* A coarse node's source, src[q*csr] = (sum over e < ne, ascending, of
 * wt[e] times the fine residual (fn[e], q)) * inv_diag, and its state 0:
 * chunks of right-hand sides, each value in the order of one at a time. */
REF_INLINE void RF(restrict_node)(RT *src, RT *u, size_t csr, const RT *res, size_t sn,
                                        size_t sr, const size_t *fn, const RT *wt, int ne,
                                        RT inv_diag, int nrhs) {
  for (int q0 = 0; q0 < nrhs; q0 += REF_CHUNK) {
    const int m = nrhs - q0 < REF_CHUNK ? nrhs - q0 : REF_CHUNK;
    RT acc[REF_CHUNK];
    RF(rows_sum)(acc, res, sn, sr, fn, wt, ne, q0, m);
    RT *sq = src + (size_t)q0 * csr, *uq = u + (size_t)q0 * csr;
REF_SIMD
    for (int q = 0; q < m; q++) {
      sq[q * csr] = acc[q] * inv_diag;
      uq[q * csr] = 0;
    }
  }
}

/* Coarse nodes lo..hi-1: the restriction of the fine residual into their
 * source, their state set to 0. */
REF_INLINE void RF(restrict_nodes_sr)(const struct cgrid_smoother_s *f, const RV *fa,
                                      const struct cgrid_smoother_s *c, const RV *ca,
                                      const struct cgrid_mg_xfer *x, size_t lo, size_t hi,
                                      size_t unit) {
  const size_t sr = unit == 1 ? 1 : fa->sr, csr = unit == 1 ? 1 : ca->sr;
  size_t oc[3];
  axis_offsets(x->nc, oc);
  const int32_t *ri = x->hr_idx;
  const double *rw = x->hr_w;
  for (size_t cn = lo; cn < hi; cn++) {
    int I[3] = {(int)(cn % c->n[0]), (int)((cn / c->n[0]) % c->n[1]),
                (int)(cn / ((size_t)c->n[0] * c->n[1]))};
    size_t fn[27];
    RT wt[27];
    int ne = 0; /* the fine nodes and weights, in the order of the sum */
    if (!c->mask[cn])
      for (int kk = 0; kk < 3; kk++) {
        int k = ri[3 * (oc[2] + I[2]) + kk];
        if (k < 0) continue;
        for (int jj = 0; jj < 3; jj++) {
          int j = ri[3 * (oc[1] + I[1]) + jj];
          if (j < 0) continue;
          for (int ii = 0; ii < 3; ii++) {
            int i = ri[3 * (oc[0] + I[0]) + ii];
            if (i < 0) continue;
            wt[ne] = (RT)(rw[3 * (oc[0] + I[0]) + ii] * rw[3 * (oc[1] + I[1]) + jj] *
                          rw[3 * (oc[2] + I[2]) + kk]);
            fn[ne++] = (size_t)i + (size_t)f->n[0] * ((size_t)j + (size_t)f->n[1] * k);
          }
        }
      }
    RF(restrict_node)(ca->src + cn * ca->sn, ca->u + cn * ca->sn, csr, fa->res, fa->sn, sr, fn, wt,
                      ne, (RT)(1.0 / c->diag[cn]), fa->nrhs);
  }
}

REF_CLONES static void RF(restrict_nodes)(const struct cgrid_smoother_s *f, const RV *fa,
                                         const struct cgrid_smoother_s *c, const RV *ca,
                                         const struct cgrid_mg_xfer *x, size_t lo, size_t hi) {
  REF_BY_SR(fa->sr == 1 && ca->sr == 1 ? 1 : 0, RF(restrict_nodes_sr), f, fa, c, ca, x, lo, hi);
}

/* The fine residual (unnormalized) into fa->res, its restriction into the
 * coarse source; the coarse state set to 0. */
static void RF(restrict_to)(const struct cgrid_smoother_s *f, const RV *fa,
                            const struct cgrid_smoother_s *c, const RV *ca,
                            const struct cgrid_mg_xfer *x) {
  const size_t blk = REF_NODE_BLK;
#pragma omp parallel for schedule(static) if (RF(par_loop)(f, fa))
  for (size_t lo = 0; lo < f->nnodes; lo += blk)
    RF(residual_nodes)(f, fa, lo, f->nnodes - lo < blk ? f->nnodes : lo + blk);
#pragma omp parallel for schedule(static) if (RF(par_loop)(f, fa))
  for (size_t lo = 0; lo < c->nnodes; lo += blk)
    RF(restrict_nodes)(f, fa, c, ca, x, lo, c->nnodes - lo < blk ? c->nnodes : lo + blk);
}

/* u[q*sr] += the sum over k < n, ascending, of wt[k] times coarse value
 * (cn[k], q): chunks of right-hand sides, each value summed in the order
 * of one at a time. */
REF_INLINE void RF(prolong_add)(RT *u, size_t sr, const RT *cu, size_t csn, size_t csr,
                                const size_t *cn, const RT *wt, int n, int nrhs) {
  int q1 = 0;
  if (sr == 1 && csr == 1) /* whole vectors, in registers */
    for (; q1 + REF_VW <= nrhs; q1 += REF_VW) {
      RF(vec) acc, x;
      RF(rows_vec)(&acc, cu, csn, cn, wt, n, q1);
      memcpy(&x, u + q1, sizeof x);
      x += acc;
      memcpy(u + q1, &x, sizeof x);
    }
  for (int q0 = q1; q0 < nrhs; q0 += REF_CHUNK) {
    const int m = nrhs - q0 < REF_CHUNK ? nrhs - q0 : REF_CHUNK;
    RT acc[REF_CHUNK];
    RF(rows_sum)(acc, cu, csn, csr, cn, wt, n, q0, m);
    RT *uq = u + (size_t)q0 * sr;
REF_SIMD
    for (int q = 0; q < m; q++) uq[q * sr] += acc[q];
  }
}

/* Fine unknowns lo..hi-1 += multilinear interpolation of the coarse state. */
REF_INLINE void RF(prolong_nodes_sr)(const struct cgrid_smoother_s *f, const RV *fa,
                                     const struct cgrid_smoother_s *c, const RV *ca,
                                     const struct cgrid_mg_xfer *x, size_t lo, size_t hi,
                                     size_t unit) {
  const size_t sr = unit == 1 ? 1 : fa->sr, csr = unit == 1 ? 1 : ca->sr;
  size_t of[3];
  axis_offsets(x->nf, of);
  const int32_t *pi = x->hp_idx;
  const double *pt = x->hp_t;
  int ijk[3] = {(int)(lo % f->n[0]), (int)((lo / f->n[0]) % f->n[1]),
                (int)(lo / ((size_t)f->n[0] * f->n[1]))};
  for (size_t node = lo; node < hi; node++) {
    if (node > lo && ++ijk[0] == f->n[0]) { /* the next node's indices, no division */
      ijk[0] = 0;
      if (++ijk[1] == f->n[1]) {
        ijk[1] = 0;
        ijk[2]++;
      }
    }
    if (f->mask[node]) continue;
    double w1[3][2]; /* by axis: the 1-D weights and coarse indices of both ends */
    size_t i1[3][2];
    for (int a = 0; a < 3; a++) {
      size_t e = of[a] + ijk[a];
      w1[a][0] = 1 - pt[e];
      w1[a][1] = pt[e];
      i1[a][0] = (size_t)pi[2 * e];
      i1[a][1] = (size_t)pi[2 * e + 1];
    }
    size_t cz[8];
    RT wz[8];
    int nz = 0; /* the corners that weigh, in bit order, weights ((1 w_i) w_j) w_k */
    for (int k = 0; k < 8; k++) {
      const int b0 = k & 1, b1 = (k >> 1) & 1, b2 = k >> 2;
      double wt = 1;
      wt *= w1[0][b0];
      wt *= w1[1][b1];
      wt *= w1[2][b2];
      if (wt == 0) continue;
      cz[nz] = i1[0][b0] + (size_t)c->n[0] * (i1[1][b1] + (size_t)c->n[1] * i1[2][b2]);
      wz[nz++] = (RT)wt;
    }
    RF(prolong_add)(fa->u + node * fa->sn, sr, ca->u, ca->sn, csr, cz, wz, nz, fa->nrhs);
  }
}

REF_CLONES static void RF(prolong_nodes)(const struct cgrid_smoother_s *f, const RV *fa,
                                        const struct cgrid_smoother_s *c, const RV *ca,
                                        const struct cgrid_mg_xfer *x, size_t lo, size_t hi) {
  REF_BY_SR(fa->sr == 1 && ca->sr == 1 ? 1 : 0, RF(prolong_nodes_sr), f, fa, c, ca, x, lo, hi);
}

/* Fine unknowns += multilinear interpolation of the coarse state. */
static void RF(prolong_from)(const struct cgrid_smoother_s *f, const RV *fa,
                             const struct cgrid_smoother_s *c, const RV *ca,
                             const struct cgrid_mg_xfer *x) {
  const size_t blk = REF_NODE_BLK;
#pragma omp parallel for schedule(static) if (RF(par_loop)(f, fa))
  for (size_t lo = 0; lo < f->nnodes; lo += blk)
    RF(prolong_nodes)(f, fa, c, ca, x, lo, f->nnodes - lo < blk ? f->nnodes : lo + blk);
}

/* ---- the blocked cycle's stages as one pass over the rows ------------- */

/* Whether a level's stages can run as a wavefront over the rows of its
 * last axis (a row: a line of nodes in 2-D, a plane in 3-D): in-place
 * sweeps, and that axis not periodic (a row's neighbours are then the rows
 * on either side only). */
static int RF(waves)(const struct cgrid_smoother_s *s) {
  return s->ctx->mg_wave && s->dim >= 2 && cgrid_mg_inplace(s) &&
         s->ends[2 * (s->dim - 1)] != CGRID_END_PERIODIC;
}

/* In-place half-sweep of one color over rows r0..r1-1, line by line
 * (every other node of a line). res_out: each relaxed node also leaves its
 * residual in a->res (relax_at), which the residual stage then skips. */
REF_INLINE void RF(half_rows_sr)(const struct cgrid_smoother_s *s, const RV *a, int color,
                                 double omega, int res_out, int r0, int r1, size_t sr) {
  const ref_smoother *r = s->impl;
  const int n0 = s->n[0], n1 = s->n[1];
  const size_t lpr = s->dim == 3 ? (size_t)n1 : 1; /* lines a row */
  for (size_t line = r0 * lpr; line < r1 * lpr; line++) {
    const int par = (int)((line % n1 + line / n1) & 1); /* j + k */
    for (size_t node = line * n0 + ((color + par) & 1); node < (line + 1) * n0; node += 2)
      if (!s->mask[node])
        RF(relax_at)(s, r, a, a->u, node, color, (RT)omega, res_out ? a->res : NULL,
                     res_out ? (RT)s->diag[node] : 0, sr);
  }
}

REF_CLONES static void RF(half_rows)(const struct cgrid_smoother_s *s, const RV *a, int color,
                                    double omega, int res_out, int r0, int r1) {
  REF_BY_SR(a->sr, RF(half_rows_sr), s, a, color, omega, res_out, r0, r1);
}

/* The residual of rows r0..r1-1, but for the unknown nodes of color done
 * (-1: none), whose residual the last half-sweep left. */
REF_INLINE void RF(residual_rows_sr)(const struct cgrid_smoother_s *f, const RV *fa, int done,
                                     int r0, int r1, size_t sr) {
  const int n0 = f->n[0], n1 = f->n[1];
  const size_t lpr = f->dim == 3 ? (size_t)n1 : 1;
  for (size_t line = r0 * lpr; line < r1 * lpr; line++) {
    const int par = (int)((line % n1 + line / n1) & 1);
    for (int i = 0; i < n0; i++) {
      size_t node = line * n0 + i;
      if (f->mask[node] || ((i + par) & 1) != done) RF(residual_at)(f, f->impl, fa, node, sr);
    }
  }
}

REF_CLONES static void RF(residual_rows)(const struct cgrid_smoother_s *f, const RV *fa, int done,
                                        int r0, int r1) {
  REF_BY_SR(fa->sr, RF(residual_rows_sr), f, fa, done, r0, r1);
}

/* The last fine row of the last axis that coarse row R's restriction reads. */
static int RF(last_fine)(const struct cgrid_smoother_s *c, const struct cgrid_mg_xfer *x, int R) {
  size_t oc[3];
  axis_offsets(x->nc, oc);
  const int32_t *e = x->hr_idx + 3 * (oc[c->dim - 1] + R);
  int m = e[0] > e[1] ? e[0] : e[1];
  return m > e[2] ? m : e[2];
}

/* One side of a cycle on level l as a wavefront over its rows: down, the
 * sweeps, then the residual, restricted into level l + 1 as soon as a
 * coarse row's fine rows are done; up, the prolongation from level l + 1,
 * then the sweeps. Stage s of row r runs at step r + s, the stages of a
 * step in order: a stage of row r reads rows r - 1 to r + 1, which the
 * stage before has finished there and the stage after has not touched, so
 * every value is the one stage-by-stage passes give, bit for bit, while
 * each row goes through the cache once instead of once per stage (the
 * device's blk_wave, kernels/smooth.cl). */
static void RF(wave)(struct cgrid_mg *mg, RV *v, int l, int iters, double omega, int down) {
  const struct cgrid_smoother_s *f = mg->lev[l], *c = mg->lev[l + 1];
  const struct cgrid_mg_xfer *x = &mg->x[l];
  const int ax = f->dim - 1, nrow = f->n[ax], crow = c->n[ax], head = !down;
  const int ns = head + 2 * iters + down, done = iters ? 1 : -1;
  const size_t rs = f->nnodes / nrow, crs = c->nnodes / crow;
  int R = 0; /* coarse rows restricted */
#pragma omp atomic
  f->ctx->mg_waves++;
  for (int t = 0; t < nrow + ns - 1; t++)
    for (int st = 0; st < ns; st++) {
      int r = t - st, h = st - head;
      if (r < 0 || r >= nrow) continue;
      if (h < 0) {
        RF(prolong_nodes)(f, &v[l], c, &v[l + 1], x, r * rs, (r + 1) * rs);
      } else if (h < 2 * iters) {
        RF(half_rows)(f, &v[l], h & 1, omega, down && h == 2 * iters - 1, r, r + 1);
      } else {
        RF(residual_rows)(f, &v[l], done, r, r + 1);
        int R1 = R;
        while (R1 < crow && RF(last_fine)(c, x, R1) <= r) R1++;
        RF(restrict_nodes)(f, &v[l], c, &v[l + 1], x, R * crs, R1 * crs);
        R = R1;
      }
    }
  if (down && R < crow) RF(restrict_nodes)(f, &v[l], c, &v[l + 1], x, R * crs, crow * crs);
}

/* One V-cycle of the blocked path on a block's levels v[0..nlev-1]. */
static void RF(blk_vcycle_on)(struct cgrid_mg *mg, RV *v) {
  const int nl = mg->nlev;
  for (int l = 0; l < nl - 1; l++) {
    if (RF(waves)(mg->lev[l])) {
      RF(wave)(mg, v, l, mg->pre, mg->omega, 1);
      continue;
    }
    RF(blk_sweeps)(mg->lev[l], &v[l], mg->pre, mg->omega);
    RF(restrict_to)(mg->lev[l], &v[l], mg->lev[l + 1], &v[l + 1], &mg->x[l]);
  }
  RF(blk_sweeps)(mg->lev[nl - 1], &v[nl - 1], mg->csweeps, mg->comega);
  for (int l = nl - 2; l >= 0; l--) {
    if (RF(waves)(mg->lev[l])) {
      RF(wave)(mg, v, l, mg->post, mg->omega, 0);
      continue;
    }
    RF(prolong_from)(mg->lev[l], &v[l], mg->lev[l + 1], &v[l + 1], &mg->x[l]);
    RF(blk_sweeps)(mg->lev[l], &v[l], mg->post, mg->omega);
  }
}
