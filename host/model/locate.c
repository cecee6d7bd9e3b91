/* Point location: which cell holds a point and where (inverse of the
 * bi/trilinear cell map by Newton), with a bin structure over the cells'
 * bounding boxes so that each point tries only a few cells. A trilinear
 * cell lies in the convex hull of its corners, so its corner box holds it. */
#include <math.h>
#include <stdint.h>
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
/* loops over axes and corners unrolled: GCC's -O2 leaves the short inner
 * loops rolled, which made Newton twice as slow; unrolling keeps the
 * operations and their order */
#ifdef __OPTIMIZE__
#define UNROLL _Pragma("GCC unroll 8")
#else /* an unoptimized build has no unrolling (GCC warns that it ignores it) */
#define UNROLL
#endif

INLINE void cell_map(int dim, const double *cx, const double *xi, double *x, double *J) {
  int nk = 1 << dim;
  UNROLL
  for (int r = 0; r < dim; r++) {
    x[r] = 0;
    UNROLL
    for (int s = 0; s < dim; s++) J[r * dim + s] = 0;
  }
  UNROLL
  for (int k = 0; k < nk; k++) {
    double f[3], df[3];
    UNROLL
    for (int a = 0; a < dim; a++) {
      int bit = (k >> a) & 1;
      f[a] = bit ? xi[a] : 1.0 - xi[a];
      df[a] = bit ? 1.0 : -1.0;
    }
    double N = 1;
    UNROLL
    for (int a = 0; a < dim; a++) N *= f[a];
    UNROLL
    for (int s = 0; s < dim; s++) {
      double dN = df[s];
      UNROLL
      for (int a = 0; a < dim; a++)
        if (a != s) dN *= f[a];
      UNROLL
      for (int r = 0; r < dim; r++) J[r * dim + s] += dN * cx[k * dim + r];
    }
    UNROLL
    for (int r = 0; r < dim; r++) x[r] += N * cx[k * dim + r];
  }
}

/* x alone, by the same operations as cell_map's x (the same bits) */
INLINE void cell_map_x(int dim, const double *cx, const double *xi, double *x) {
  int nk = 1 << dim;
  UNROLL
  for (int r = 0; r < dim; r++) x[r] = 0;
  UNROLL
  for (int k = 0; k < nk; k++) {
    double N = 1;
    UNROLL
    for (int a = 0; a < dim; a++) N *= ((k >> a) & 1) ? xi[a] : 1.0 - xi[a];
    UNROLL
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
  UNROLL
  for (int s = 0; s < dim; s++) {
    double M[9];
    memcpy(M, J, sizeof(double) * dim * dim);
    UNROLL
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
  UNROLL
  for (int a = 0; a < dim; a++) xi[a] = start[a];
  for (int it = 0; it < 40; it++) {
    cell_map(dim, cx, xi, X, J);
    double rn = 0, dn = 0;
    UNROLL
    for (int a = 0; a < dim; a++) {
      r[a] = x[a] - X[a];
      rn = MAX_D(fabs(r[a]), rn);
    }
    if (rn <= 1e-15 * scale) break;
    if (!solve_small(dim, J, r, d)) return -1;
    UNROLL
    for (int a = 0; a < dim; a++) {
      double v = xi[a] + d[a];
      xi[a] = MIN_D(MAX_D(v, -1.0), 2.0); /* keep divergent starts bounded */
      dn = MAX_D(fabs(d[a]), dn);
    }
    if (dn <= 1e-15) break;
  }
  cell_map_x(dim, cx, xi, X);
  double rn = 0;
  UNROLL
  for (int a = 0; a < dim; a++) rn = MAX_D(fabs(x[a] - X[a]), rn);
  if (rn > 1e-11 * scale) return -1;
  UNROLL
  for (int a = 0; a < dim; a++)
    if (xi[a] < -XI_TOL || xi[a] > 1 + XI_TOL) return 0;
  /* a point on a cell face gets exactly 0 or 1 there (Newton's last bits
   * would otherwise leak a 1e-19 weight to the far side, e.g. off a fixed
   * face); the shift is below 1e-13 of the cell size */
  UNROLL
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
  UNROLL
  for (int a = 0; a < dim; a++) { /* outside the corner box: not in the cell */
    double lo = cx[a], hi = cx[a];
    UNROLL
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
  unsigned wrap;        /* bit a: the cell's upper side along a wraps to node 0 (periodic) */
  size_t base;          /* node of corner 0 */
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
  UNROLL
  for (int a = 0; a < dim; a++)
    if (x[a] < f->box[a] || x[a] > f->box[3 + a]) return 1;
  double d[3];
  UNROLL
  for (int r = 0; r < dim; r++) d[r] = x[r] - f->o[r];
  UNROLL
  for (int a = 0; a < dim; a++) {
    double px = 0;
    UNROLL
    for (int r = 0; r < dim; r++) px += f->n[a][r] * d[r];
    if (px < f->slo[a] || px > f->shi[a]) return 1;
  }
  return 0;
}

typedef struct {
  int dim, nb[3];
  double lo[3], h[3];
  size_t *start;       /* nbins+1 */
  uint32_t *cells;     /* ascending cell indices per bin */
  cell_filter *filter; /* per cell */
  size_t step[3];      /* node index step along each axis, and the step back */
  size_t wrap_step[3]; /* from the last node to node 0 on a periodic axis (mod 2^64) */
} bins;

/* cell c's corner coordinates, as cgrid_cell_coords gives them, from the
 * node of corner 0 and the steps (no index division per candidate) */
INLINE void corners_n(int dim, const bins *b, const double *gx, const cell_filter *f, double *cx) {
  UNROLL
  for (int k = 0; k < (1 << dim); k++) {
    size_t node = f->base;
    UNROLL
    for (int a = 0; a < dim; a++)
      if ((k >> a) & 1) node += ((f->wrap >> a) & 1) ? b->wrap_step[a] : b->step[a];
    UNROLL
    for (int a = 0; a < dim; a++) cx[k * dim + a] = gx[node * dim + a];
  }
}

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
  CGRID_CHECK(ncell <= UINT32_MAX, CGRID_ERR_INVALID_ARG,
              "control grid '%s' has %zu cells: point location handles up to 2^32", g->name, ncell);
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
  for (int a = 0; a < dim; a++) {
    b->step[a] = a == 0 ? 1 : b->step[a - 1] * (size_t)g->n[a - 1];
    b->wrap_step[a] = (size_t)0 - (size_t)(g->n[a] - 1) * b->step[a];
  }
#pragma omp parallel for schedule(static) if (ncell >= 4096)
  for (size_t c = 0; c < ncell; c++) {
    double cx[24], clo[3], chi[3];
    cgrid_cell_coords(g, c, cx);
    size_t ci[3] = {c % nc[0], (c / nc[0]) % nc[1], c / ((size_t)nc[0] * nc[1])};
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
    cell_filter *f = b->filter + c;
    filter_make(dim, cx, eps, f);
    for (int a = 0; a < dim; a++) {
      f->base += ci[a] * b->step[a];
      f->wrap |= (unsigned)(ci[a] + 1 == (size_t)g->n[a]) << a;
    }
  }
  size_t *fill = NULL;
  for (int pass = 0; pass < 2 && !st; pass++) { /* count, then list cells ascending */
    if (pass == 1) {
      for (size_t i = 0; i < nbins; i++) b->start[i + 1] += b->start[i];
      st = cgrid_calloc(b->start[nbins] + 1, sizeof(uint32_t), &b->cells);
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
              b->cells[b->start[bi] + fill[bi]++] = (uint32_t)c;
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

/* One point: the candidate cells of its bin in ascending order, the first
 * that in_cell accepts (the lowest cell index that holds the point). The
 * reference scan runs in_cell on each candidate, from cgrid_cell_coords;
 * the default first drops candidates by the cell's stored box and slabs
 * (cell_filter), tests that reject only cells in_cell would reject, and
 * reads the corners by corners_n (the same values), so that both give the
 * same cell and, from the same in_cell, the same xi bits. */
INLINE int64_t locate_one(int dim, const struct cgrid_grid_s *g, const bins *b, double scale,
                          const double *xp, double *xip, int scan) {
  double eps = 1e-9 * scale;
  for (int a = 0; a < dim; a++) xip[a] = 0;
  for (int a = 0; a < dim; a++)
    if (xp[a] < b->lo[a] - eps || xp[a] > b->lo[a] + b->nb[a] * b->h[a] + eps) return -1;
  size_t bi = 0;
  for (int a = dim - 1; a >= 0; a--) {
    /* bin_range's bin: the point is inside the padded box, so truncation
     * and floor agree after the clamp */
    int v = (int)((xp[a] - b->lo[a]) / b->h[a]);
    v = v < 0 ? 0 : v >= b->nb[a] ? b->nb[a] - 1 : v;
    bi = bi * (size_t)b->nb[a] + (size_t)v;
  }
  for (size_t q = b->start[bi]; q < b->start[bi + 1]; q++) {
    size_t c = b->cells[q];
    double cx[24], t[3];
    if (scan) {
      cgrid_cell_coords(g, c, cx);
      if (!in_cell_n(dim, cx, xp, scale, t)) continue;
    } else {
      const cell_filter *f = b->filter + c;
      if (filter_rejects_n(dim, f, xp)) continue;
      corners_n(dim, b, g->x, f, cx);
      if (!in_cell_n(dim, cx, xp, scale, t)) continue;
    }
    memcpy(xip, t, dim * sizeof(double));
    return (int64_t)c;
  }
  return -1;
}

/* Within a block of points, the points are visited in Morton order of
 * their position in the bins' box (24 bits: 8 an axis in 3-D, 12 in 2-D),
 * so that neighbours in the visit share bins, cells and corners in cache;
 * the block's inputs and outputs stay in cache too. Each point's answer
 * goes to its own slot and does not depend on when it is visited. */
static uint32_t spread(uint32_t q, int dim) { /* bit i of q to bit dim*i */
  if (dim == 2) {
    q = (q | q << 8) & 0x00ff00ffu;
    q = (q | q << 4) & 0x0f0f0f0fu;
    q = (q | q << 2) & 0x33333333u;
    return (q | q << 1) & 0x55555555u;
  }
  q = (q | q << 16) & 0x030000ffu;
  q = (q | q << 8) & 0x0300f00fu;
  q = (q | q << 4) & 0x030c30c3u;
  return (q | q << 2) & 0x09249249u;
}

static uint32_t morton_key(const bins *b, const double *xp) {
  const int bits = 24 / b->dim;
  const double top = (double)((1u << bits) - 1);
  uint32_t key = 0;
  for (int a = 0; a < b->dim; a++) {
    double u = (xp[a] - b->lo[a]) / (b->nb[a] * b->h[a]) * (top + 1);
    uint32_t q = u > 0 ? (u < top ? (uint32_t)u : (uint32_t)top) : 0; /* points are finite */
    key |= spread(q, b->dim) << a;
  }
  return key;
}

enum { SORT_MIN_POINTS = 8192, VISIT_BLOCK = 16384 };

/* order[0..n-1]: the block's points (0..n-1) by key, two passes of 12 bits
 * (LSD radix, stable) */
static void block_order(const bins *b, const double *x, size_t n, uint64_t *kv, uint64_t *tmp,
                        uint32_t *order) {
  for (size_t i = 0; i < n; i++) kv[i] = (uint64_t)morton_key(b, x + i * b->dim) << 32 | i;
  for (int pass = 0; pass < 2; pass++) {
    int shift = 32 + 12 * pass;
    uint32_t count[4097] = {0};
    for (size_t i = 0; i < n; i++) count[((kv[i] >> shift) & 4095) + 1]++;
    for (int k = 0; k < 4096; k++) count[k + 1] += count[k];
    for (size_t i = 0; i < n; i++) tmp[count[(kv[i] >> shift) & 4095]++] = kv[i];
    uint64_t *t = kv;
    kv = tmp;
    tmp = t;
  }
  for (size_t i = 0; i < n; i++) order[i] = (uint32_t)kv[i];
}

static cgrid_status locate(const struct cgrid_grid_s *g, size_t npts, const double *x,
                           int64_t *cell, double *xi, cgrid_location_report *rep, int scan) {
  bins b;
  double scale;
  CGRID_CALL(bins_build(g, npts, &b, &scale));
  int dim = g->dim, sort = !scan && npts >= SORT_MIN_POINTS;
  size_t n_in = 0, n_face = 0, n_out = 0;
  int fail = 0;
  /* points are independent: blocks of them split over threads (each
   * point's answer does not depend on the split or the visit order) */
#pragma omp parallel reduction(+ : n_in, n_face, n_out, fail)
  {
    uint64_t *kv = NULL, *tmp = NULL;
    uint32_t *order = NULL;
    if (sort) {
      kv = malloc(VISIT_BLOCK * sizeof *kv);
      tmp = malloc(VISIT_BLOCK * sizeof *tmp);
      order = malloc(VISIT_BLOCK * sizeof *order);
      fail = !kv || !tmp || !order;
    }
#pragma omp for schedule(dynamic, 1)
    for (size_t i0 = 0; i0 < npts; i0 += VISIT_BLOCK) {
      if (fail) continue;
      size_t nb = npts - i0 < VISIT_BLOCK ? npts - i0 : VISIT_BLOCK;
      if (sort) block_order(&b, x + i0 * dim, nb, kv, tmp, order);
      for (size_t i = 0; i < nb; i++) {
        size_t p = i0 + (sort ? order[i] : i);
        const double *xp = x + p * dim;
        double *xip = xi + p * dim;
        int64_t c;
        if (dim == 3)
          c = scan ? locate_one(3, g, &b, scale, xp, xip, 1)
                   : locate_one(3, g, &b, scale, xp, xip, 0);
        else
          c = scan ? locate_one(2, g, &b, scale, xp, xip, 1)
                   : locate_one(2, g, &b, scale, xp, xip, 0);
        cell[p] = c;
        if (c < 0)
          n_out++;
        else if (on_outer_face(g, (size_t)c, xip))
          n_face++;
        else
          n_in++;
      }
    }
    free(kv);
    free(tmp);
    free(order);
  }
  bins_free(&b);
  CGRID_CHECK(!fail, CGRID_ERR_OUT_OF_MEMORY, "out of memory for the point location's order");
  if (rep) *rep = (cgrid_location_report){n_in, n_face, n_out, 0};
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
