/* What a table cache entry is filed under and what it holds to be matched
 * (docs/numerics.md, "Table cache key"). The table depends on the grid
 * only through the solve's weights (distances between nodes) and the
 * boundary data (a displacement vector per Dirichlet node and design
 * point), so a grid moved rigidly, x' = R x + t, has the table R T. The
 * description is written in a frame of the grid's own nodes (origin node
 * 0, axes from the last nodes along i and j): the same numbers, to
 * round-off, after any rigid motion. The file name hashes the exact
 * set-up (sizes, faces, solver options, Dirichlet, interior and boundary
 * data masks) and
 * a coarse shape (corner nodes and boundary-data column sums in that
 * frame, rounded to 2^-20 of their scale); the entry holds the full
 * description, matched to 1e-12 of the scale on load, so different grids
 * never share a table even when their coarse shapes agree. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "model_impl.h"

#define TC_VERSION 5 /* 3: XXH3; 4: face smoothing by the weight rule; 5: the node frame */
#define KEY_TOL 1e-12
#define COARSE_BITS 20

/* y = F^T v, the first dim components */
static void to_frame(const double *F, const double *v, int dim, double *y) {
  double a[3] = {v[0], v[1], dim == 3 ? v[2] : 0};
  for (int r = 0; r < dim; r++) y[r] = F[r] * a[0] + F[3 + r] * a[1] + F[6 + r] * a[2];
}

/* a power of two near 2^-COARSE_BITS s (0: s is 0) */
static double quantum(double s) {
  if (!(s > 0)) return 0;
  int e;
  frexp(s, &e);
  return ldexp(1.0, e - COARSE_BITS);
}

static int64_t coarse(double v, double q) {
  return q > 0 ? (int64_t)llround(v / q) : 0;
}

cgrid_status cgrid_table_key(const struct cgrid_grid_s *g, const cgrid_solve_opts *o,
                             const double *bdata, size_t ncol, cgrid_table_id *id) {
  const int dim = g->dim;
  const size_t nn = g->nnodes, nvp = ncol / dim;
  memset(id, 0, sizeof *id);
  id->dim = dim;
  const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  int framed = cgrid_grid_node_frame(g, id->F); /* degenerate: the given axes */
  if (framed)
    for (int c = 0; c < dim; c++) id->o[c] = g->x[c];
  else
    memcpy(id->F, I, sizeof I);
  unsigned char *held; /* nodes with boundary data (design faces, interior variables) */
  CGRID_CALL(cgrid_calloc(nn + 1, 1, &held));
  size_t nheld = 0;
  for (size_t q = 0; q < nn; q++) {
    for (size_t c = 0; c < ncol && !held[q]; c++) held[q] = bdata[q * ncol + c] != 0;
    nheld += held[q]; /* a rigid motion keeps a zero vector zero, a nonzero one nonzero */
  }
  id->nx = nn * dim;
  id->ndesc = id->nx + nheld * ncol;
  double *colsum = NULL;
  cgrid_status st = cgrid_calloc(id->ndesc + 1, sizeof(double), &id->desc);
  if (!st) st = cgrid_calloc(ncol + 1, sizeof(double), &colsum);
  if (st) {
    free(held);
    return st;
  }
  double *y = id->desc, *b = id->desc + id->nx, lx = 0, lb = 0;
  for (size_t q = 0; q < nn; q++) {
    double d[3] = {0, 0, 0};
    for (int c = 0; c < dim; c++) d[c] = g->x[q * dim + c] - id->o[c];
    to_frame(id->F, d, dim, y + q * dim);
    lx = fmax(lx, sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]));
  }
  for (size_t q = 0, r = 0; q < nn; q++) {
    if (!held[q]) continue;
    for (size_t p = 0; p < nvp; p++, r++) {
      const double *v = bdata + q * ncol + p * dim;
      double *w = b + r * dim, n2 = 0;
      to_frame(id->F, v, dim, w);
      for (int c = 0; c < dim; c++) {
        n2 += v[c] * v[c];
        colsum[p * dim + c] += w[c];
      }
      lb = fmax(lb, sqrt(n2));
    }
  }
  id->tol_x = KEY_TOL * lx;
  id->tol_b = KEY_TOL * lb;
  cgrid_hash h;
  cgrid_hash_init(&h);
  int meta[15] = {
      TC_VERSION,     (int)sizeof(double), g->dim,         g->n[0],        g->n[1],
      g->n[2],        g->periodic[0],      g->periodic[1], g->periodic[2], (int)g->weight,
      (int)o->solver, o->max_iters,        o->mg_pre,      o->mg_post,     framed};
  cgrid_hash_bytes(&h, meta, sizeof meta);
  cgrid_hash_bytes(&h, g->face, sizeof g->face); /* Neumann ends change the solve */
  cgrid_hash_bytes(&h, &o->rtol, sizeof o->rtol);
  cgrid_hash_bytes(&h, &o->omega, sizeof o->omega);
  double mg_omega = cgrid_mg_omega(o); /* 0 and its value are the same solve */
  cgrid_hash_bytes(&h, &mg_omega, sizeof mg_omega);
  int mixed = o->mg_f32 >= 0; /* float corrections: the same tolerance, other last digits */
  cgrid_hash_bytes(&h, &mixed, sizeof mixed);
  cgrid_hash_bytes(&h, &ncol, sizeof ncol);
  cgrid_hash_bytes(&h, g->dirichlet, nn);
  if (g->imask) cgrid_hash_bytes(&h, g->imask, nn);
  cgrid_hash_bytes(&h, held, nn);
  free(held);
  /* the coarse shape: corner nodes and column sums (frame-free) */
  const double qx = quantum(lx), qb = quantum(lb);
  for (int k = 0; k < (1 << dim); k++) {
    size_t idx = 0, stride = 1;
    for (int a = 0; a < dim; a++) {
      idx += ((k >> a) & 1 ? (size_t)g->n[a] - 1 : 0) * stride;
      stride *= (size_t)g->n[a];
    }
    for (int c = 0; c < dim; c++) {
      int64_t v = coarse(y[idx * dim + c], qx);
      cgrid_hash_bytes(&h, &v, sizeof v);
    }
  }
  for (size_t c = 0; c < ncol; c++) {
    int64_t v = coarse(colsum[c], qb);
    cgrid_hash_bytes(&h, &v, sizeof v);
  }
  free(colsum);
  cgrid_hash_final(&h, id->key);
  return CGRID_SUCCESS;
}

void cgrid_table_id_free(cgrid_table_id *id) {
  free(id->desc);
  id->desc = NULL;
}

int cgrid_table_id_match(const cgrid_table_id *id, const double *desc) {
  for (size_t i = 0; i < id->ndesc; i++)
    if (!(fabs(desc[i] - id->desc[i]) <= (i < id->nx ? id->tol_x : id->tol_b))) return 0;
  return 1;
}

void cgrid_table_id_turn(const cgrid_table_id *id, const double *Fs, const double *os,
                         const double *Ts, size_t nvec, double *T) {
  const int dim = id->dim;
  if (!memcmp(Fs, id->F, sizeof id->F) && !memcmp(os, id->o, sizeof id->o)) {
    memcpy(T, Ts, nvec * dim * sizeof(double));
    return;
  }
  double R[9]; /* R = F Fs^T: from the stored grid's frame to this one's */
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      R[3 * i + j] =
          id->F[3 * i] * Fs[3 * j] + id->F[3 * i + 1] * Fs[3 * j + 1] + id->F[3 * i + 2] * Fs[3 * j + 2];
  for (size_t q = 0; q < nvec; q++) {
    const double *a = Ts + q * dim;
    double v[3] = {a[0], a[1], dim == 3 ? a[2] : 0};
    for (int r = 0; r < dim; r++)
      T[q * dim + r] = R[3 * r] * v[0] + R[3 * r + 1] * v[1] + R[3 * r + 2] * v[2];
  }
}
