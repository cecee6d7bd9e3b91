/* Element quality of deformed meshes: each element's signed measure at its
 * corners against the same corners in the mesh's own coordinates, and the
 * largest step along a deformation before the first element turns inside
 * out. Deformation is linear in the design vector, so along
 * x(t) = x0 + t (x - x0) each corner measure is a polynomial of degree <= 3
 * in t and its first root is found exactly (monotone pieces, bisection). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_impl.h"

/* Corner simplices per VTK type: a corner, then its edge neighbours in an
 * order that makes the simplex positive for a well-shaped element (the
 * sign does not matter: every corner is compared with itself). */
typedef struct {
  int type, nnodes, ncorners, nn; /* nn: neighbours per corner (2 or 3) */
  const char *name;
  signed char c[8][4];
} corner_table;

/* clang-format off */
static const corner_table tables[] = {
    {5, 3, 1, 2, "triangle", {{0, 1, 2}}},
    {9, 4, 4, 2, "quadrilateral", {{0, 1, 3}, {1, 2, 0}, {2, 3, 1}, {3, 0, 2}}},
    {10, 4, 1, 3, "tetrahedron", {{0, 1, 2, 3}}},
    {12, 8, 8, 3, "hexahedron", {{0, 1, 3, 4}, {1, 2, 0, 5}, {2, 3, 1, 6}, {3, 0, 2, 7},
                                 {4, 7, 5, 0}, {5, 4, 6, 1}, {6, 5, 7, 2}, {7, 6, 4, 3}}},
    {13, 6, 6, 3, "prism", {{0, 1, 2, 3}, {1, 2, 0, 4}, {2, 0, 1, 5},
                            {3, 5, 4, 0}, {4, 3, 5, 1}, {5, 4, 3, 2}}},
    /* the apex has four edges: its corner is no simplex */
    {14, 5, 4, 3, "pyramid", {{0, 1, 3, 4}, {1, 2, 0, 4}, {2, 3, 1, 4}, {3, 0, 2, 4}}},
};
/* clang-format on */

static const corner_table *table_of(int type) {
  for (size_t i = 0; i < sizeof tables / sizeof tables[0]; i++)
    if (tables[i].type == type) return &tables[i];
  return NULL;
}

static double det3(const double *a, const double *b, const double *c) {
  return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
         a[2] * (b[0] * c[1] - b[1] * c[0]);
}

/* Coefficients q[0..3] of the corner measure m(t) = det(a_i + t b_i): the
 * determinant is linear in each column, so the t^k coefficient sums the
 * determinants with k columns taken from b. 2-D: 2x2. A surface element in
 * 3-D (two edges) gets the original normal a_1 x a_2 as a constant third
 * column: its area along that normal. Without full only q[0] = m(0) and
 * q[1] = m(1) - m(0) (their sum is all a ratio needs). Returns the scale |a_1|..|a_n| that
 * q[0] is compared with to call the original corner degenerate. */
static double corner_poly(int dim, int nn, int full, const double a[3][3], const double b[3][3],
                          double q[4]) {
  double A[3][3], B[3][3], scale = 1;
  memcpy(A, a, sizeof A);
  memcpy(B, b, sizeof B);
  for (int i = 0; i < nn; i++) {
    double l = 0;
    for (int d = 0; d < dim; d++) l += A[i][d] * A[i][d];
    scale *= sqrt(l);
  }
  int ncol = nn;
  if (dim == 3 && nn == 2) {
    A[2][0] = A[0][1] * A[1][2] - A[0][2] * A[1][1];
    A[2][1] = A[0][2] * A[1][0] - A[0][0] * A[1][2];
    A[2][2] = A[0][0] * A[1][1] - A[0][1] * A[1][0];
    B[2][0] = B[2][1] = B[2][2] = 0;
    scale *= scale; /* q[0] = |a_1 x a_2|^2 */
    ncol = 3;
  }
  for (int k = 0; k < 4; k++) q[k] = 0;
  if (!full) { /* only m(0) and m(1) - m(0): 2 determinants, not 2^ncol */
    double S[3][3];
    for (int i = 0; i < 3; i++)
      for (int d = 0; d < 3; d++) S[i][d] = A[i][d] + B[i][d];
    q[0] = ncol == 2 ? A[0][0] * A[1][1] - A[0][1] * A[1][0] : det3(A[0], A[1], A[2]);
    q[1] = (ncol == 2 ? S[0][0] * S[1][1] - S[0][1] * S[1][0] : det3(S[0], S[1], S[2])) - q[0];
    return scale;
  }
  for (int mask = 0; mask < (1 << ncol); mask++) {
    const double *col[3];
    int k = 0;
    for (int i = 0; i < ncol; i++) {
      col[i] = (mask >> i & 1) ? B[i] : A[i];
      k += mask >> i & 1;
    }
    q[k] +=
        ncol == 2 ? col[0][0] * col[1][1] - col[0][1] * col[1][0] : det3(col[0], col[1], col[2]);
  }
  return scale;
}

static double poly(const double *p, double t) {
  return p[0] + t * (p[1] + t * (p[2] + t * p[3]));
}

/* First t in (0, hi] with p(t) <= 0 for p(0) = 1 (p[0..3]), or hi. The
 * roots of p' cut [0, hi] into monotone pieces; the first piece that ends
 * at p <= 0 holds the root, bisected to the last bracket end that is > 0. */
static double first_root(const double *p, double hi) {
  double cut[4] = {0}, dp[3] = {p[1], 2 * p[2], 3 * p[3]};
  int nc = 0;
  if (dp[2] != 0) {
    double disc = dp[1] * dp[1] - 4 * dp[2] * dp[0];
    if (disc >= 0) { /* the stable pair of roots */
      double s = -0.5 * (dp[1] + copysign(sqrt(disc), dp[1]));
      double r1 = s / dp[2], r2 = s != 0 ? dp[0] / s : r1;
      if (r1 > r2) {
        double t = r1;
        r1 = r2;
        r2 = t;
      }
      if (r1 > 0 && r1 < hi) cut[nc++] = r1;
      if (r2 > 0 && r2 < hi && r2 != r1) cut[nc++] = r2;
    }
  } else if (dp[1] != 0) {
    double r = -dp[0] / dp[1];
    if (r > 0 && r < hi) cut[nc++] = r;
  }
  cut[nc++] = hi;
  double lo = 0;
  for (int i = 0; i < nc; i++) {
    double r = cut[i];
    if (!(poly(p, r) <= 0)) {
      lo = r;
      continue;
    }
    for (int it = 0; it < 200 && r - lo > 1e-15 * r; it++) {
      double mid = 0.5 * (lo + r);
      if (poly(p, mid) > 0)
        lo = mid;
      else
        r = mid;
    }
    return lo;
  }
  return hi;
}

static void centroid(const double *x, int dim, const int64_t *v, int n, double *c) {
  for (int d = 0; d < 3; d++) {
    double s = 0;
    for (int i = 0; i < n && d < dim; i++) s += x[v[i] * dim + d];
    c[d] = s / n;
  }
}

void cgrid_mesh_quality_reset(cgrid_mesh_quality_info *q, double max_step) {
  memset(q, 0, sizeof *q);
  q->worst = 1;
  q->worst_elem = q->step_elem = -1;
  q->worst_kind = q->step_kind = "";
  q->step = max_step;
}

cgrid_status cgrid_mesh_quality(cgrid_mesh m, const double *x, size_t nx, double max_step,
                                cgrid_mesh_quality_info *q) {
  CGRID_CHECK(m && x && q, CGRID_ERR_INVALID_ARG, "mesh, coordinates or output is NULL");
  CGRID_CHECK(nx == m->npts * (size_t)m->dim, CGRID_ERR_INVALID_ARG,
              "%s: %zu coordinates for %zu points of dimension %d", m->path, nx, m->npts, m->dim);
  CGRID_CHECK(max_step >= 0 && isfinite(max_step), CGRID_ERR_INVALID_ARG,
              "max_step must be finite and >= 0, got %g", max_step);
  cgrid_mesh_quality_reset(q, max_step);
  cgrid_cellset cs;
  cgrid_status st = cgrid_mesh_cellset(m, 1, &cs);
  if (st) {
    cgrid_cellset_free(&cs);
    return st;
  }
  const int dim = m->dim;
  const double *x0 = m->x;
  for (size_t e = 0; e < cs.n; e++) {
    const corner_table *tb = table_of(cs.type[e]);
    const int64_t *v = cs.conn + cs.off[e];
    if (!tb || cs.off[e + 1] - cs.off[e] != (size_t)tb->nnodes) continue;
    if (tb->nn == 2 ? dim < 2 : dim != 3) continue; /* a 3-D cell needs 3-D points */
    double ratio = INFINITY, step = max_step;
    for (int k = 0; k < tb->ncorners; k++) {
      double a[3][3] = {{0}}, b[3][3] = {{0}}, p[4];
      const signed char *c = tb->c[k];
      for (int i = 0; i < tb->nn; i++)
        for (int d = 0; d < dim; d++) {
          a[i][d] = x0[v[c[i + 1]] * dim + d] - x0[v[c[0]] * dim + d];
          b[i][d] = x[v[c[i + 1]] * dim + d] - x[v[c[0]] * dim + d] - a[i][d];
        }
      double scale = corner_poly(dim, tb->nn, max_step > 0, a, b, p);
      if (!(fabs(p[0]) > 1e-12 * scale)) continue; /* flat in the original: no sign to keep */
      for (int i = 3; i >= 0; i--) p[i] /= p[0];
      double r = p[0] + p[1] + p[2] + p[3];
      if (isnan(r) || r < ratio) ratio = r; /* a NaN sticks: not finite is inverted */
      if (max_step > 0 && step > 0) {
        double pr[4] = {1, p[1], p[2], p[3]}; /* searched up to the best step so far only */
        double t = first_root(pr, fmin(step, q->step));
        if (t < step) step = t;
      }
    }
    if (ratio == INFINITY) {
      q->ndegenerate++;
      continue;
    }
    q->nelem++;
    if (!(ratio > 0)) q->ninverted++;
    if (q->nelem == 1 || isnan(ratio) || ratio < q->worst) {
      q->worst = ratio;
      q->worst_elem = (int64_t)e;
      q->worst_kind = tb->name;
      centroid(x0, dim, v, tb->nnodes, q->where);
    }
    if (max_step > 0 && step < q->step) {
      q->step = step;
      q->step_elem = (int64_t)e;
      q->step_kind = tb->name;
      centroid(x0, dim, v, tb->nnodes, q->step_where);
    }
  }
  cgrid_cellset_free(&cs);
  return CGRID_SUCCESS;
}
