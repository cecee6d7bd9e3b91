/* Point location: which cell holds a point and where (inverse of the
 * bi/trilinear cell map by Newton), with a bin structure over the cells'
 * bounding boxes so that each point tries only a few cells. A trilinear
 * cell lies in the convex hull of its corners, so its corner box holds it. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "model_impl.h"

#define XI_TOL 1e-10

void cgrid_cell_weights(int dim, const double *xi, double *w) {
  for (int k = 0; k < (1 << dim); k++) {
    double p = 1;
    for (int a = 0; a < dim; a++) p *= ((k >> a) & 1) ? xi[a] : 1.0 - xi[a];
    w[k] = p;
  }
}

/* min/max for the hot loops (libm's fmin/fmax are calls); a NaN first
 * argument gives the second, as fmin/fmax do */
#define MIN_D(v, m) ((v) < (m) ? (v) : (m))
#define MAX_D(v, m) ((v) > (m) ? (v) : (m))
/* Inlined with a constant dim below, the loops unroll; the operations and
 * their order stay those of the generic code, so every dimension-specific
 * copy gives the same bits. */
#define INLINE static inline __attribute__((always_inline))

INLINE void cell_map(int dim, const double *cx, const double *xi, double *x, double *J) {
  int nk = 1 << dim;
  for (int r = 0; r < dim; r++) {
    x[r] = 0;
    for (int s = 0; s < dim; s++) J[r * dim + s] = 0;
  }
#pragma GCC unroll 8
  for (int k = 0; k < nk; k++) {
    double f[3], df[3];
    for (int a = 0; a < dim; a++) {
      int bit = (k >> a) & 1;
      f[a] = bit ? xi[a] : 1.0 - xi[a];
      df[a] = bit ? 1.0 : -1.0;
    }
    double N = 1;
    for (int a = 0; a < dim; a++) N *= f[a];
    for (int s = 0; s < dim; s++) {
      double dN = df[s];
      for (int a = 0; a < dim; a++)
        if (a != s) dN *= f[a];
      for (int r = 0; r < dim; r++) J[r * dim + s] += dN * cx[k * dim + r];
    }
    for (int r = 0; r < dim; r++) x[r] += N * cx[k * dim + r];
  }
}

void cgrid_cell_map(int dim, const double *cx, const double *xi, double *x, double *J) {
  cell_map(dim, cx, xi, x, J);
}

INLINE double det(int dim, const double *J) {
  if (dim == 2) return J[0] * J[3] - J[1] * J[2];
  return J[0] * (J[4] * J[8] - J[5] * J[7]) - J[1] * (J[3] * J[8] - J[5] * J[6]) +
         J[2] * (J[3] * J[7] - J[4] * J[6]);
}

double cgrid_det(int dim, const double *J) {
  return det(dim, J);
}

/* Solve J d = r by Cramer's rule; 0 if singular. */
INLINE int solve_small(int dim, const double *J, const double *r, double *d) {
  double dt = det(dim, J);
  if (dt == 0 || !isfinite(dt)) return 0;
  for (int s = 0; s < dim; s++) {
    double M[9];
    memcpy(M, J, sizeof(double) * dim * dim);
    for (int q = 0; q < dim; q++) M[q * dim + s] = r[q];
    d[s] = det(dim, M) / dt;
  }
  return 1;
}

/* Newton from one start: 1 inside the cell (xi set), 0 converged outside
 * it, -1 did not converge (try another start). */
INLINE int newton(int dim, const double *cx, const double *x, double scale, const double *start,
                  double *xi) {
  double X[3], J[9], r[3], d[3];
  for (int a = 0; a < dim; a++) xi[a] = start[a];
  for (int it = 0; it < 40; it++) {
    cell_map(dim, cx, xi, X, J);
    double rn = 0, dn = 0;
    for (int a = 0; a < dim; a++) {
      r[a] = x[a] - X[a];
      rn = MAX_D(fabs(r[a]), rn);
    }
    if (rn <= 1e-15 * scale) break;
    if (!solve_small(dim, J, r, d)) return -1;
    for (int a = 0; a < dim; a++) {
      double v = xi[a] + d[a];
      xi[a] = MIN_D(MAX_D(v, -1.0), 2.0); /* keep divergent starts bounded */
      dn = MAX_D(fabs(d[a]), dn);
    }
    if (dn <= 1e-15) break;
  }
  cell_map(dim, cx, xi, X, J);
  double rn = 0;
  for (int a = 0; a < dim; a++) rn = MAX_D(fabs(x[a] - X[a]), rn);
  if (rn > 1e-11 * scale) return -1;
  for (int a = 0; a < dim; a++)
    if (xi[a] < -XI_TOL || xi[a] > 1 + XI_TOL) return 0;
  /* a point on a cell face gets exactly 0 or 1 there (Newton's last bits
   * would otherwise leak a 1e-19 weight to the far side, e.g. off a fixed
   * face); the shift is below 1e-13 of the cell size */
  for (int a = 0; a < dim; a++) {
    xi[a] = MIN_D(MAX_D(xi[a], 0.0), 1.0);
    if (xi[a] < 1e-13) xi[a] = 0.0;
    if (xi[a] > 1.0 - 1e-13) xi[a] = 1.0;
  }
  return 1;
}

/* The map of a valid (unfolded) cell is one-to-one, so a converged Newton
 * answer outside [0,1]^d means the point is not in the cell; only a
 * start that fails to converge is retried from other starts. */
INLINE int in_cell_n(int dim, const double *cx, const double *x, double scale, double *xi) {
  static const double starts[9][3] = {{.5, .5, .5},    {.15, .15, .15}, {.85, .15, .15},
                                      {.15, .85, .15}, {.85, .85, .15}, {.15, .15, .85},
                                      {.85, .15, .85}, {.15, .85, .85}, {.85, .85, .85}};
  int nk = 1 << dim, ns = dim == 2 ? 5 : 9;
  double eps = 1e-9 * scale;
  double guess[3];
  for (int a = 0; a < dim; a++) { /* outside the corner box: not in the cell */
    double lo = cx[a], hi = cx[a];
    for (int k = 1; k < nk; k++) {
      lo = MIN_D(cx[k * dim + a], lo);
      hi = MAX_D(cx[k * dim + a], hi);
    }
    if (x[a] < lo - eps || x[a] > hi + eps) return 0;
    /* where the point sits in the box: a close start for mildly bent cells */
    guess[a] = hi > lo ? MIN_D(MAX_D((x[a] - lo) / (hi - lo), 0.05), 0.95) : 0.5;
  }
  int r = newton(dim, cx, x, scale, guess, xi);
  if (r >= 0) return r;
  for (int s = 0; s < ns; s++) {
    r = newton(dim, cx, x, scale, starts[s], xi);
    if (r >= 0) return r;
  }
  return 0;
}

/* in_cell for a grid's dimension, unrolled (fast) or generic */
static int in_cell(int dim, const double *cx, const double *x, double scale, double *xi) {
  return dim == 3 ? in_cell_n(3, cx, x, scale, xi) : in_cell_n(2, cx, x, scale, xi);
}
static __attribute__((noinline)) int in_cell_generic(int dim, const double *cx, const double *x,
                                                     double scale, double *xi) {
  return in_cell_n(dim, cx, x, scale, xi);
}

/* Cheap exact rejection before Newton, from data kept per cell: its padded
 * corner box, then two planes per axis a, normal n_a to the cell's mean
 * edges along the other axes (the Jacobian's columns at the centre), at
 * the extremes of n_a over its corners. A trilinear cell lies in the convex
 * hull of its corners, and a point Newton accepts (xi within 1e-10 outside
 * [0,1]^d, residual 1e-11 of the diagonal) within 4e-10 |n_a| of the
 * diagonal of the slab: padded by eps = 1e-9 of the diagonal and rounded
 * outwards to float, both tests reject only cells that in_cell rejects
 * too. Distances are taken from corner 0 (in double) so that no far-off
 * origin costs precision. */
typedef struct {
  double o[3];          /* corner 0 */
  float box[6];         /* lo[3] hi[3] */
  float n[3][3];        /* slab normals */
  float slo[3], shi[3]; /* slab extents along n, from o */
} cell_filter;

static float down(double v) {
  return nextafterf((float)v, -INFINITY);
}
static float up(double v) {
  return nextafterf((float)v, INFINITY);
}

static void filter_make(int dim, const double *cx, double eps, cell_filter *f) {
  int nk = 1 << dim;
  memset(f, 0, sizeof *f);
  for (int a = 0; a < dim; a++) {
    double lo = cx[a], hi = cx[a];
    for (int k = 1; k < nk; k++) {
      lo = fmin(lo, cx[k * dim + a]);
      hi = fmax(hi, cx[k * dim + a]);
    }
    f->o[a] = cx[a];
    f->box[a] = down(lo - eps);
    f->box[3 + a] = up(hi + eps);
  }
  double e[3][3] = {{0}}; /* e[s]: the sum of the cell's edges along axis s */
  for (int k = 0; k < nk; k++)
    for (int s = 0; s < dim; s++)
      if (!((k >> s) & 1))
        for (int r = 0; r < dim; r++) e[s][r] += cx[(k | 1 << s) * dim + r] - cx[k * dim + r];
  for (int a = 0; a < dim; a++) {
    if (dim == 2) {
      f->n[a][0] = (float)-e[1 - a][1];
      f->n[a][1] = (float)e[1 - a][0];
    } else {
      const double *u = e[(a + 1) % 3], *v = e[(a + 2) % 3];
      f->n[a][0] = (float)(u[1] * v[2] - u[2] * v[1]);
      f->n[a][1] = (float)(u[2] * v[0] - u[0] * v[2]);
      f->n[a][2] = (float)(u[0] * v[1] - u[1] * v[0]);
    }
    double nn = 0, lo = 0, hi = 0;
    for (int r = 0; r < dim; r++) nn += (double)f->n[a][r] * f->n[a][r];
    for (int k = 1; k < nk; k++) {
      double v = 0;
      for (int r = 0; r < dim; r++) v += f->n[a][r] * (cx[k * dim + r] - cx[r]);
      lo = fmin(lo, v);
      hi = fmax(hi, v);
    }
    double pad = eps * sqrt(nn);
    f->slo[a] = down(lo - pad);
    f->shi[a] = up(hi + pad);
  }
}

/* 1 when the filter proves that in_cell rejects point x */
INLINE int filter_rejects_n(int dim, const cell_filter *f, const double *x) {
  for (int a = 0; a < dim; a++)
    if (x[a] < f->box[a] || x[a] > f->box[3 + a]) return 1;
  double d[3];
  for (int r = 0; r < dim; r++) d[r] = x[r] - f->o[r];
  for (int a = 0; a < dim; a++) {
    double px = 0;
    for (int r = 0; r < dim; r++) px += f->n[a][r] * d[r];
    if (px < f->slo[a] || px > f->shi[a]) return 1;
  }
  return 0;
}

static int filter_rejects(int dim, const cell_filter *f, const double *x) {
  return dim == 3 ? filter_rejects_n(3, f, x) : filter_rejects_n(2, f, x);
}

typedef struct {
  int dim, nb[3];
  double lo[3], h[3];
  size_t *start;       /* nbins+1 */
  size_t *cells;       /* ascending cell indices per bin */
  cell_filter *filter; /* per cell */
} bins;

static void bin_range(const bins *b, const double *lo, const double *hi, int *b0, int *b1) {
  for (int a = 0; a < b->dim; a++) {
    b0[a] = (int)floor((lo[a] - b->lo[a]) / b->h[a]);
    b1[a] = (int)floor((hi[a] - b->lo[a]) / b->h[a]);
    b0[a] = b0[a] < 0 ? 0 : b0[a] >= b->nb[a] ? b->nb[a] - 1 : b0[a];
    b1[a] = b1[a] < 0 ? 0 : b1[a] >= b->nb[a] ? b->nb[a] - 1 : b1[a];
  }
  for (int a = b->dim; a < 3; a++) b0[a] = b1[a] = 0;
}

/* Bins over the grid's box, listing every cell whose padded corner box
 * meets them (ascending). About two bins a cell along each axis when there
 * are as many points as cells; coarser by up to 16x per axis for few
 * points, where filling fine bins would cost more than the points' lookups
 * (a 101^3 grid and one point: 8e6 bins before). Any binning finds the
 * same cell for a point: the lowest-numbered one that holds it. */
static void bins_free(bins *b) {
  free(b->start);
  free(b->cells);
  free(b->filter);
}

static cgrid_status bins_build(const struct cgrid_grid_s *g, size_t npts, bins *b, double *scale) {
  int nc[3], dim = g->dim, nk = 1 << dim;
  size_t ncell = cgrid_grid_ncells(g, nc);
  memset(b, 0, sizeof *b);
  b->dim = dim;
  double hi[3];
  for (int a = 0; a < dim; a++) b->lo[a] = hi[a] = g->x[a];
  for (size_t n = 0; n < g->nnodes; n++)
    for (int a = 0; a < dim; a++) {
      b->lo[a] = fmin(b->lo[a], g->x[n * dim + a]);
      hi[a] = fmax(hi[a], g->x[n * dim + a]);
    }
  double diag = 0;
  for (int a = 0; a < dim; a++) diag += (hi[a] - b->lo[a]) * (hi[a] - b->lo[a]);
  *scale = sqrt(diag);
  double coarse = pow((double)ncell / (double)(npts ? npts : 1), 1.0 / dim);
  coarse = coarse < 1 ? 1 : coarse > 16 ? 16 : coarse;
  size_t nbins = 1;
  for (int a = 0; a < 3; a++) {
    b->nb[a] = a < dim ? (int)ceil(2 * (nc[a] < 1 ? 1 : nc[a]) / coarse) : 1;
    b->h[a] = a < dim ? fmax((hi[a] - b->lo[a]) / b->nb[a], 1e-300) : 1;
    nbins *= (size_t)b->nb[a];
  }
  CGRID_CALL(cgrid_calloc(nbins + 1, sizeof(size_t), &b->start));
  int *range; /* per cell: the bins its padded corner box covers, b0[3] b1[3] */
  cgrid_status st = cgrid_calloc(6 * ncell, sizeof(int), &range);
  if (!st) st = cgrid_calloc(ncell, sizeof(cell_filter), &b->filter);
  if (st) {
    free(range);
    free(b->start);
    return st;
  }
  double eps = 1e-9 * *scale;
#pragma omp parallel for schedule(static) if (ncell >= 4096)
  for (size_t c = 0; c < ncell; c++) {
    double cx[24], clo[3], chi[3];
    cgrid_cell_coords(g, c, cx);
    for (int a = 0; a < dim; a++) {
      clo[a] = chi[a] = cx[a];
      for (int k = 1; k < nk; k++) {
        clo[a] = fmin(clo[a], cx[k * dim + a]);
        chi[a] = fmax(chi[a], cx[k * dim + a]);
      }
      clo[a] -= eps;
      chi[a] += eps;
    }
    bin_range(b, clo, chi, range + 6 * c, range + 6 * c + 3);
    filter_make(dim, cx, eps, b->filter + c);
  }
  size_t *fill = NULL;
  for (int pass = 0; pass < 2 && !st; pass++) { /* count, then list cells ascending */
    if (pass == 1) {
      for (size_t i = 0; i < nbins; i++) b->start[i + 1] += b->start[i];
      st = cgrid_calloc(b->start[nbins] + 1, sizeof(size_t), &b->cells);
      if (!st) st = cgrid_calloc(nbins, sizeof(size_t), &fill);
      if (st) break;
    }
    for (size_t c = 0; c < ncell; c++) {
      const int *b0 = range + 6 * c, *b1 = b0 + 3;
      for (int k = b0[2]; k <= b1[2]; k++)
        for (int j = b0[1]; j <= b1[1]; j++)
          for (int i = b0[0]; i <= b1[0]; i++) {
            size_t bi = i + (size_t)b->nb[0] * (j + (size_t)b->nb[1] * k);
            if (pass == 0)
              b->start[bi + 1]++;
            else
              b->cells[b->start[bi] + fill[bi]++] = c;
          }
    }
  }
  free(fill);
  free(range);
  if (st) bins_free(b);
  return st;
}

static int on_outer_face(const struct cgrid_grid_s *g, size_t c, const double *xi) {
  int nc[3];
  cgrid_grid_ncells(g, nc);
  int ci[3] = {(int)(c % nc[0]), (int)((c / nc[0]) % nc[1]), (int)(c / ((size_t)nc[0] * nc[1]))};
  for (int a = 0; a < g->dim; a++) {
    if (g->periodic[a]) continue;
    if ((ci[a] == 0 && xi[a] <= XI_TOL) || (ci[a] == nc[a] - 1 && xi[a] >= 1 - XI_TOL)) return 1;
  }
  return 0;
}

/* Both searches try the candidate cells of the point's bin in ascending
 * order and take the first that in_cell accepts: the lowest cell index
 * that holds the point. The reference scan runs in_cell on each; the
 * default first drops candidates by the cell's stored box and by its
 * slabs (cell_filter), tests that reject only cells in_cell would reject, so that both
 * give the same cell and, from the same in_cell, the same xi bits. */
static cgrid_status locate(const struct cgrid_grid_s *g, size_t npts, const double *x,
                           int64_t *cell, double *xi, cgrid_location_report *rep, int scan) {
  bins b;
  double scale;
  CGRID_CALL(bins_build(g, npts, &b, &scale));
  int dim = g->dim;
  double eps = 1e-9 * scale;
  cgrid_location_report r = {0, 0, 0, 0};
  size_t n_in = 0, n_face = 0, n_out = 0;
  /* points are independent: split them over threads (each point's answer
   * does not depend on the split) */
#pragma omp parallel for schedule(dynamic, 4096) reduction(+ : n_in, n_face, n_out)
  for (size_t p = 0; p < npts; p++) {
    const double *xp = x + p * dim;
    double *xip = xi + p * dim;
    cell[p] = -1;
    for (int a = 0; a < dim; a++) xip[a] = 0;
    int inside_box = 1;
    for (int a = 0; a < dim; a++)
      if (xp[a] < b.lo[a] - eps || xp[a] > b.lo[a] + b.nb[a] * b.h[a] + eps) inside_box = 0;
    if (inside_box) {
      int b0[3], b1[3];
      bin_range(&b, xp, xp, b0, b1);
      size_t bi = b0[0] + (size_t)b.nb[0] * (b0[1] + (size_t)b.nb[1] * b0[2]);
      for (size_t q = b.start[bi]; q < b.start[bi + 1]; q++) {
        size_t c = b.cells[q];
        if (!scan && filter_rejects(dim, b.filter + c, xp)) continue;
        double cx[24], t[3];
        cgrid_cell_coords(g, c, cx);
        if (scan ? in_cell_generic(dim, cx, xp, scale, t) : in_cell(dim, cx, xp, scale, t)) {
          cell[p] = (int64_t)c;
          memcpy(xip, t, dim * sizeof(double));
          break;
        }
      }
    }
    if (cell[p] < 0)
      n_out++;
    else if (on_outer_face(g, (size_t)cell[p], xip))
      n_face++;
    else
      n_in++;
  }
  r.inside = n_in;
  r.on_face = n_face;
  r.outside = n_out;
  bins_free(&b);
  if (rep) *rep = r;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_locate_points(const struct cgrid_grid_s *g, size_t npts, const double *x,
                                 int64_t *cell, double *xi, cgrid_location_report *rep) {
  return locate(g, npts, x, cell, xi, rep, 0);
}

cgrid_status cgrid_locate_points_ref(const struct cgrid_grid_s *g, size_t npts, const double *x,
                                     int64_t *cell, double *xi, cgrid_location_report *rep) {
  return locate(g, npts, x, cell, xi, rep, 1);
}

cgrid_status cgrid_grid_locate(cgrid_grid g, size_t npts, const double *x, int64_t *cell,
                               double *xi) {
  CGRID_CHECK(g && (npts == 0 || (x && cell && xi)), CGRID_ERR_INVALID_ARG,
              "grid, points or outputs are NULL");
  size_t bad;
  CGRID_CHECK(cgrid_all_finite(x, npts * g->dim, &bad), CGRID_ERR_NOT_FINITE,
              "point %zu to locate in grid '%s' is not finite", bad / g->dim, g->name);
  CGRID_CALL(cgrid_grid_check_cells(g));
  return cgrid_locate_points(g, npts, x, cell, xi, NULL);
}

cgrid_status cgrid_grid_map(cgrid_grid g, size_t npts, const int64_t *cell, const double *xi,
                            double *x) {
  CGRID_CHECK(g && (npts == 0 || (cell && xi && x)), CGRID_ERR_INVALID_ARG,
              "grid, cells or outputs are NULL");
  int nc[3];
  size_t ncell = cgrid_grid_ncells(g, nc);
  for (size_t p = 0; p < npts; p++) {
    CGRID_CHECK(cell[p] >= 0 && (size_t)cell[p] < ncell, CGRID_ERR_INVALID_ARG,
                "point %zu: cell %lld is not a cell of grid '%s' (0..%zu)", p, (long long)cell[p],
                g->name, ncell - 1);
    double cx[24], J[9];
    cgrid_cell_coords(g, (size_t)cell[p], cx);
    cgrid_cell_map(g->dim, cx, xi + p * g->dim, x + p * g->dim, J);
  }
  return CGRID_SUCCESS;
}
