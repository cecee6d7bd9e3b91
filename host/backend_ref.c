/* The plain C reference backend: readable loops that define what the
 * OpenCL kernels must compute. Neighbour indices are tabulated once. */
#include "cgrid_impl.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
  long *nb;        /* nnodes * 2*dim neighbour indices (-1: none) */
  double *u, *v;   /* working state and scratch, nnodes*nrhs */
  size_t cap;      /* doubles allocated in u and v */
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
  free(r);
  s->impl = NULL;
}

static cgrid_status ref_load(struct cgrid_smoother_s *s, int nrhs, const double *u,
                             cgrid_layout layout) {
  ref_smoother *r = s->impl;
  size_t n = s->nnodes * (size_t)nrhs;
  if (n > r->cap) {
    free(r->u);
    free(r->v);
    r->u = r->v = NULL;
    r->cap = 0;
    CGRID_CALL(cgrid_calloc(n, sizeof(double), &r->u));
    CGRID_CALL(cgrid_calloc(n, sizeof(double), &r->v));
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

/* Strides of a node and of a rhs in the working arrays. */
static void strides(const struct cgrid_smoother_s *s, size_t *sn, size_t *sr) {
  if (s->layout == CGRID_LAYOUT_NODE_RHS) {
    *sn = (size_t)s->nrhs;
    *sr = 1;
  } else {
    *sn = 1;
    *sr = s->nnodes;
  }
}

static cgrid_status ref_sweep(struct cgrid_smoother_s *s, int iters) {
  ref_smoother *r = s->impl;
  const int nd = 2 * s->dim, nrhs = s->nrhs;
  size_t sn, sr;
  strides(s, &sn, &sr);
  for (int it = 0; it < iters; it++) {
    const double *u = r->u;
    double *v = r->v;
    for (size_t node = 0; node < s->nnodes; node++) {
      const long *nb = r->nb + node * nd;
      const double *w = s->w + node * nd;
      for (int q = 0; q < nrhs; q++) {
        double acc;
        if (s->mask[node]) {
          acc = u[node * sn + q * sr];
        } else {
          acc = 0;
          for (int d = 0; d < nd; d++) acc += w[d] * u[(size_t)nb[d] * sn + q * sr];
        }
        v[node * sn + q * sr] = acc;
      }
    }
    r->v = r->u;
    r->u = v;
  }
  return CGRID_SUCCESS;
}

static cgrid_status ref_residual(struct cgrid_smoother_s *s, double *rn, double *r0) {
  ref_smoother *r = s->impl;
  const int nd = 2 * s->dim, nrhs = s->nrhs;
  size_t sn, sr;
  strides(s, &sn, &sr);
  for (int q = 0; q < nrhs; q++) rn[q] = r0[q] = 0;
  for (size_t node = 0; node < s->nnodes; node++) {
    if (s->mask[node]) continue;
    const long *nb = r->nb + node * nd;
    const double *w = s->w + node * nd;
    for (int q = 0; q < nrhs; q++) {
      double acc = 0, acc0 = 0;
      for (int d = 0; d < nd; d++) {
        double un = r->u[(size_t)nb[d] * sn + q * sr];
        acc += w[d] * un;
        if (s->mask[nb[d]]) acc0 += w[d] * un;
      }
      double res = acc - r->u[node * sn + q * sr];
      rn[q] += res * res;
      r0[q] += acc0 * acc0;
    }
  }
  for (int q = 0; q < nrhs; q++) {
    rn[q] = sqrt(rn[q]);
    r0[q] = sqrt(r0[q]);
  }
  return CGRID_SUCCESS;
}

const cgrid_backend cgrid_backend_ref = {
    .name = "ref",
    .smoother_setup = ref_setup,
    .smoother_free = ref_free,
    .smoother_load = ref_load,
    .smoother_sweep = ref_sweep,
    .smoother_residual = ref_residual,
    .smoother_store = ref_store,
};
