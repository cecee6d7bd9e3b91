/* The reference path's multigrid building blocks for one value type,
 * included by backend_ref.c twice: RT double (the solvers; RV ref_view,
 * names as they are) and RT float (the corrections of mixed-precision
 * blocked cycles; RV ref_fview, names with _f), the same loops as
 * kernels/smooth.cl's, which reads weights as doubles and rounds them
 * where they are used, as here. */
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

/* acc[q] = sum over the neighbours d, ascending, of w[d] times the value
 * (nb[d], q0 + q), plus the source's, for q < m: from 0, one value's order
 * (vector loops over the right-hand sides, the same bits). */
static inline __attribute__((always_inline)) void RF(stencil_sum)(
    RT *acc, const RT *u, const RT *srcn, const long *nb, const double *w, int nd, size_t sn,
    size_t sr, int q0, int m) {
REF_SIMD
  for (int q = 0; q < m; q++) acc[q] = 0;
  for (int d = 0; d < nd; d++) {
    const RT wd = (RT)w[d], *ud = u + (size_t)nb[d] * sn + (size_t)q0 * sr;
REF_SIMD
    for (int q = 0; q < m; q++) acc[q] += wd * ud[q * sr];
  }
  if (srcn) {
    const RT *sq = srcn + (size_t)q0 * sr;
REF_SIMD
    for (int q = 0; q < m; q++) acc[q] += sq[q * sr];
  }
}

/* One pass over the nodes from a->u into v (v may be a->u where no two
 * nodes of one color are neighbours): color -1 updates every node
 * (Jacobi), 0/1 only nodes with (i+j+k)%2 == color, relaxed by omega.
 * A node's right-hand sides go in chunks of REF_CHUNK, neighbour by
 * neighbour over the chunk (vector loops over the right-hand sides); each
 * value still sums its neighbours in ascending order from 0: the bits of
 * one value at a time. */
#ifndef REF_CHUNK
#define REF_CHUNK 64     /* right-hand sides a vector loop takes at a time */
#define REF_NODE_BLK 256 /* nodes a call of a cloned loop takes */
#endif
REF_CLONES static void RF(pass_nodes)(const struct cgrid_smoother_s *s, const RV *a, RT *v,
                                     int color, double omega, size_t lo, size_t hi) {
  ref_smoother *r = s->impl;
  const int nd = 2 * s->dim, nrhs = a->nrhs;
  const size_t sn = a->sn, sr = a->sr;
  const RT *u = a->u, *src = a->src, om = (RT)omega;
  for (size_t node = lo; node < hi; node++) {
    const long *nb = r->nb + node * nd;
    const double *w = (s->transpose ? s->wadj : s->w) + node * nd;
    int par =
        (int)((node % s->n[0] + (node / s->n[0]) % s->n[1] + node / ((size_t)s->n[0] * s->n[1])) &
              1);
    int update = !s->mask[node] && (color < 0 || par == color);
    const RT *un = u + node * sn;
    RT *vn = v + node * sn;
    if (!update) {
      if (vn != un)
        for (int q = 0; q < nrhs; q++) vn[q * sr] = un[q * sr];
      continue;
    }
    for (int q0 = 0; q0 < nrhs; q0 += REF_CHUNK) {
      const int m = nrhs - q0 < REF_CHUNK ? nrhs - q0 : REF_CHUNK;
      RT acc[REF_CHUNK];
      RF(stencil_sum)(acc, u, src ? src + node * sn : NULL, nb, w, nd, sn, sr, q0, m);
      const RT *oq = un + (size_t)q0 * sr;
      RT *vq = vn + (size_t)q0 * sr;
      if (color >= 0) {
REF_SIMD
        for (int q = 0; q < m; q++) vq[q * sr] = oq[q * sr] + om * (acc[q] - oq[q * sr]);
      } else {
REF_SIMD
        for (int q = 0; q < m; q++) vq[q * sr] = acc[q];
      }
    }
  }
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

/* The fine residual of nodes lo..hi-1 into fa->res (restrict_to), in
 * pass_nodes' chunks: each value's sum in the order of one at a time. */
REF_CLONES static void RF(residual_nodes)(const struct cgrid_smoother_s *f, const ref_smoother *rf,
                                         const RV *fa, int nd, int nrhs, size_t sn, size_t sr,
                                         size_t lo, size_t hi) {
  for (size_t node = lo; node < hi; node++) {
    const long *nb = rf->nb + node * nd;
    const double *w = (f->transpose ? f->wadj : f->w) + node * nd;
    RT *res = fa->res + node * sn;
    if (f->mask[node]) {
      for (int q = 0; q < nrhs; q++) res[q * sr] = 0;
      continue;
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
}

/* acc[q] = sum over e < n, ascending, of w[e] times the value (row[e],
 * q0 + q) of a state with strides sn, sr, for q < m: from 0, one value's
 * order (restriction and prolongation). */
static inline __attribute__((always_inline)) void RF(rows_sum)(RT *acc, const RT *a, size_t sn,
                                                               size_t sr, const size_t *row,
                                                               const RT *w, int n, int q0, int m) {
REF_SIMD
  for (int q = 0; q < m; q++) acc[q] = 0;
  for (int e = 0; e < n; e++) {
    const RT we = w[e], *ae = a + row[e] * sn + (size_t)q0 * sr;
REF_SIMD
    for (int q = 0; q < m; q++) acc[q] += we * ae[q * sr];
  }
}

/* A coarse node's source, src[q*csr] = (sum over e < ne, ascending, of
 * wt[e] times the fine residual (fn[e], q)) * inv_diag, and its state 0:
 * chunks of right-hand sides, each value in the order of one at a time. */
REF_CLONES static void RF(restrict_node)(RT *src, RT *u, size_t csr, const RT *res, size_t sn,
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

/* The fine residual (unnormalized) into fa->res, its restriction into the
 * coarse source; the coarse state set to 0. */
static void RF(restrict_to)(const struct cgrid_smoother_s *f, const RV *fa,
                            const struct cgrid_smoother_s *c, const RV *ca,
                            const struct cgrid_mg_xfer *x) {
  ref_smoother *rf = f->impl;
  const int nd = 2 * f->dim, nrhs = fa->nrhs;
  const size_t sn = fa->sn, sr = fa->sr, csn = ca->sn, csr = ca->sr;
  size_t oc[3];
#pragma omp parallel for schedule(static) if (RF(par_loop)(f, fa))
  for (size_t lo = 0; lo < f->nnodes; lo += REF_NODE_BLK)
    RF(residual_nodes)(f, rf, fa, nd, nrhs, sn, sr, lo,
                       f->nnodes - lo < REF_NODE_BLK ? f->nnodes : lo + REF_NODE_BLK);
  axis_offsets(x->nc, oc);
  const int32_t *ri = x->hr_idx;
  const double *rw = x->hr_w;
#pragma omp parallel for schedule(static) if (RF(par_loop)(f, fa))
  for (size_t cn = 0; cn < c->nnodes; cn++) {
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
    RF(restrict_node)(ca->src + cn * csn, ca->u + cn * csn, csr, fa->res, sn, sr, fn, wt, ne,
                      (RT)(1.0 / c->diag[cn]), nrhs);
  }
}

/* u[q*sr] += the sum over k < n, ascending, of wt[k] times coarse value
 * (cn[k], q): chunks of right-hand sides, each value summed in the order
 * of one at a time. */
REF_CLONES static void RF(prolong_add)(RT *u, size_t sr, const RT *cu, size_t csn, size_t csr,
                                      const size_t *cn, const RT *wt, int n, int nrhs) {
  for (int q0 = 0; q0 < nrhs; q0 += REF_CHUNK) {
    const int m = nrhs - q0 < REF_CHUNK ? nrhs - q0 : REF_CHUNK;
    RT acc[REF_CHUNK];
    RF(rows_sum)(acc, cu, csn, csr, cn, wt, n, q0, m);
    RT *uq = u + (size_t)q0 * sr;
REF_SIMD
    for (int q = 0; q < m; q++) uq[q * sr] += acc[q];
  }
}

/* Fine unknowns += multilinear interpolation of the coarse state. */
static void RF(prolong_from)(const struct cgrid_smoother_s *f, const RV *fa,
                             const struct cgrid_smoother_s *c, const RV *ca,
                             const struct cgrid_mg_xfer *x) {
  const size_t sn = fa->sn, sr = fa->sr, csn = ca->sn, csr = ca->sr;
  size_t of[3];
  axis_offsets(x->nf, of);
  const int32_t *pi = x->hp_idx;
  const double *pt = x->hp_t;
#pragma omp parallel for schedule(static) if (RF(par_loop)(f, fa))
  for (size_t node = 0; node < f->nnodes; node++) {
    if (f->mask[node]) continue;
    int ijk[3] = {(int)(node % f->n[0]), (int)((node / f->n[0]) % f->n[1]),
                  (int)(node / ((size_t)f->n[0] * f->n[1]))};
    size_t cn[8];
    double wt[8];
    for (int k = 0; k < 8; k++) { /* corners in bit order, weights by axis */
      int I[3];
      wt[k] = 1;
      for (int a = 0; a < 3; a++) {
        int bit = (k >> a) & 1;
        size_t e = of[a] + ijk[a];
        I[a] = pi[2 * e + bit];
        wt[k] *= bit ? pt[e] : 1 - pt[e];
      }
      cn[k] = (size_t)I[0] + (size_t)c->n[0] * ((size_t)I[1] + (size_t)c->n[1] * I[2]);
    }
    size_t cz[8];
    RT wz[8];
    int nz = 0; /* the corners that weigh, in bit order */
    for (int k = 0; k < 8; k++)
      if (wt[k] != 0) {
        cz[nz] = cn[k];
        wz[nz++] = (RT)wt[k];
      }
    RF(prolong_add)(fa->u + node * sn, sr, ca->u, csn, csr, cz, wz, nz, fa->nrhs);
  }
}

/* One V-cycle of the blocked path on a block's levels v[0..nlev-1]. */
static void RF(blk_vcycle_on)(struct cgrid_mg *mg, RV *v) {
  const int nl = mg->nlev;
  for (int l = 0; l < nl - 1; l++) {
    RF(blk_sweeps)(mg->lev[l], &v[l], mg->pre, mg->omega);
    RF(restrict_to)(mg->lev[l], &v[l], mg->lev[l + 1], &v[l + 1], &mg->x[l]);
  }
  RF(blk_sweeps)(mg->lev[nl - 1], &v[nl - 1], mg->csweeps, mg->comega);
  for (int l = nl - 2; l >= 0; l--) {
    RF(prolong_from)(mg->lev[l], &v[l], mg->lev[l + 1], &v[l + 1], &mg->x[l]);
    RF(blk_sweeps)(mg->lev[l], &v[l], mg->post, mg->omega);
  }
}
