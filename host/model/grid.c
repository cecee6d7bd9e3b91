/* Control grids: creation, faces, stations, directions, cell geometry. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model_impl.h"

static const char *const face_names[6] = {"imin", "imax", "jmin", "jmax", "kmin", "kmax"};
const char *cgrid_face_name(int f) { return (f >= 0 && f < 6) ? face_names[f] : "?"; }

static cgrid_status check_name(const char *what, const char *name) {
  CGRID_CHECK(name && *name, CGRID_ERR_INVALID_ARG, "%s name is empty", what);
  CGRID_CHECK(strlen(name) < CGRID_NAME_MAX, CGRID_ERR_INVALID_ARG,
              "%s name '%.40s...' is longer than %d characters", what, name, CGRID_NAME_MAX - 1);
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_add_grid(struct cgrid_model_s *m, const char *name, int dim, const int *n,
                                  struct cgrid_grid_s **out) {
  CGRID_CHECK(m != NULL && out != NULL, CGRID_ERR_INVALID_ARG, "model or output handle is NULL");
  *out = NULL;
  CGRID_CHECK(!m->prepared, CGRID_ERR_STATE, "model is built; add grids before cgrid_model_build");
  CGRID_CALL(check_name("control grid", name));
  for (int i = 0; i < m->ngrids; i++)
    CGRID_CHECK(strcmp(m->grids[i]->name, name) != 0, CGRID_ERR_DUPLICATE,
                "a control grid named '%s' already exists", name);
  CGRID_CHECK(dim == 2 || dim == 3, CGRID_ERR_INVALID_ARG,
              "control grid '%s': dimension must be 2 or 3, got %d", name, dim);
  CGRID_CHECK(n != NULL, CGRID_ERR_INVALID_ARG, "control grid '%s': node counts are NULL", name);
  uint64_t nn = 1;
  for (int a = 0; a < dim; a++) {
    CGRID_CHECK(n[a] >= 2, CGRID_ERR_INVALID_ARG,
                "control grid '%s': axis %c has %d nodes; need at least 2", name, "ijk"[a], n[a]);
    nn = cgrid_mul_sat(nn, (uint64_t)n[a]);
  }
  CGRID_CALL(cgrid_limit_check(CGRID_LIMIT_NODES, nn, "control grid '%s' (%dx%d%s%.0d)", name, n[0],
                               n[1], dim == 3 ? "x" : "", dim == 3 ? n[2] : 0));
  struct cgrid_grid_s *g;
  CGRID_CALL(cgrid_calloc(1, sizeof *g, &g));
  cgrid_status st = cgrid_calloc(nn * dim, sizeof(double), &g->x);
  void *grown = st ? NULL : realloc(m->grids, (m->ngrids + 1) * sizeof *m->grids);
  if (!grown) {
    free(g->x);
    free(g);
    return st ? st : CGRID_ERR(CGRID_ERR_OUT_OF_MEMORY, "growing the grid list");
  }
  m->grids = grown;
  m->grids[m->ngrids++] = g;
  g->model = m;
  snprintf(g->name, sizeof g->name, "%s", name);
  g->dim = dim;
  for (int a = 0; a < 3; a++) g->n[a] = a < dim ? n[a] : 1;
  g->nnodes = nn;
  g->weight = CGRID_WEIGHT_AVERAGE;
  for (int f = 0; f < 6; f++) g->dir[f] = CGRID_DIR_NORMAL;
  *out = g;
  return CGRID_SUCCESS;
}

/* Positions in [0,1] of n nodes with last/first cell ratio r (geometric). */
static void spacing(int n, double r, double *t) {
  int m = n - 1;
  double q = (m > 1 && r > 0 && r != 1) ? pow(r, 1.0 / (m - 1)) : 1.0, h = 1.0, sum = 0;
  t[0] = 0;
  for (int i = 1; i <= m; i++) {
    sum += h;
    t[i] = sum;
    h *= q;
  }
  for (int i = 1; i <= m; i++) t[i] /= sum;
  t[m] = 1.0;
}

cgrid_status cgrid_grid_create_box(cgrid_model m, const char *name, int dim, const int *n,
                                   const double *lo, const double *hi, const double *stretch,
                                   cgrid_grid *out) {
  CGRID_CHECK(lo && hi, CGRID_ERR_INVALID_ARG, "control grid '%s': box corners are NULL",
              name ? name : "");
  for (int a = 0; a < (dim == 3 ? 3 : 2); a++) {
    CGRID_CHECK(isfinite(lo[a]) && isfinite(hi[a]), CGRID_ERR_NOT_FINITE,
                "control grid '%s': box corner on axis %d is not finite", name, a);
    CGRID_CHECK(hi[a] > lo[a], CGRID_ERR_DEGENERATE,
                "control grid '%s': box is empty on axis %d (lo %g >= hi %g)", name, a, lo[a],
                hi[a]);
    CGRID_CHECK(!stretch || (stretch[a] > 0 && isfinite(stretch[a])), CGRID_ERR_INVALID_ARG,
                "control grid '%s': stretching ratio on axis %d must be > 0, got %g", name, a,
                stretch ? stretch[a] : 0.0);
  }
  struct cgrid_grid_s *g;
  CGRID_CALL(cgrid_model_add_grid(m, name, dim, n, &g));
  double *t[3];
  for (int a = 0; a < dim; a++) {
    CGRID_CALL(cgrid_calloc(g->n[a], sizeof(double), &t[a]));
    spacing(g->n[a], stretch ? stretch[a] : 1.0, t[a]);
  }
  for (size_t node = 0; node < g->nnodes; node++) {
    size_t idx[3] = {node % g->n[0], (node / g->n[0]) % g->n[1], node / ((size_t)g->n[0] * g->n[1])};
    for (int a = 0; a < dim; a++) g->x[node * dim + a] = lo[a] + (hi[a] - lo[a]) * t[a][idx[a]];
  }
  for (int a = 0; a < dim; a++) free(t[a]);
  *out = g;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_grid_create_coords(cgrid_model m, const char *name, int dim, const int *n,
                                      const double *coords, size_t ncoords, cgrid_grid *out) {
  CGRID_CHECK(coords != NULL, CGRID_ERR_INVALID_ARG, "control grid '%s': coordinates are NULL",
              name ? name : "");
  struct cgrid_grid_s *g;
  CGRID_CALL(cgrid_model_add_grid(m, name, dim, n, &g));
  size_t bad = 0, need = g->nnodes * dim;
  cgrid_status st = CGRID_SUCCESS;
  if (ncoords != need)
    st = CGRID_ERR(CGRID_ERR_INVALID_ARG,
                   "control grid '%s': %zu coordinates given; %zu nodes in %d-D need %zu", name,
                   ncoords, g->nnodes, dim, need);
  else if (!cgrid_all_finite(coords, ncoords, &bad))
    st = CGRID_ERR(CGRID_ERR_NOT_FINITE,
                   "control grid '%s': node %zu has a NaN or infinite coordinate", name, bad / dim);
  if (st) { /* undo the add: the model stays as it was */
    m->ngrids--;
    free(g->x);
    free(g);
    return st;
  }
  memcpy(g->x, coords, ncoords * sizeof(double));
  *out = g;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_grid_create_extrude(cgrid_model m, const char *name, const int *n2,
                                       const double *coords2, size_t ncoords2, int nk,
                                       const double *sweep, double twist_deg, const double *center,
                                       cgrid_grid *out) {
  CGRID_CHECK(n2 && coords2 && sweep, CGRID_ERR_INVALID_ARG,
              "control grid '%s': extrusion needs node counts, 2-D coordinates and a sweep vector",
              name ? name : "");
  CGRID_CHECK(n2[0] >= 2 && n2[1] >= 2 && ncoords2 == (size_t)n2[0] * n2[1] * 2,
              CGRID_ERR_INVALID_ARG,
              "control grid '%s': base grid %dx%d needs %zu coordinates, got %zu", name, n2[0],
              n2[1], (size_t)(n2[0] > 0 && n2[1] > 0 ? n2[0] * n2[1] * 2 : 0), ncoords2);
  size_t bad;
  CGRID_CHECK(cgrid_all_finite(coords2, ncoords2, &bad), CGRID_ERR_NOT_FINITE,
              "control grid '%s': base node %zu is not finite", name, bad / 2);
  int n[3] = {n2[0], n2[1], nk};
  struct cgrid_grid_s *g;
  CGRID_CALL(cgrid_model_add_grid(m, name, 3, n, &g));
  double cx = center ? center[0] : 0, cy = center ? center[1] : 0;
  size_t nb = (size_t)n2[0] * n2[1];
  for (int k = 0; k < nk; k++) {
    double f = (double)k / (nk - 1), th = f * twist_deg * M_PI / 180.0;
    for (size_t b = 0; b < nb; b++) {
      double dx = coords2[2 * b] - cx, dy = coords2[2 * b + 1] - cy;
      double *x = g->x + 3 * (b + nb * k);
      x[0] = cx + cos(th) * dx - sin(th) * dy + f * sweep[0];
      x[1] = cy + sin(th) * dx + cos(th) * dy + f * sweep[1];
      x[2] = f * sweep[2];
    }
  }
  *out = g;
  return CGRID_SUCCESS;
}

static cgrid_status check_grid(cgrid_grid g) {
  CGRID_CHECK(g != NULL, CGRID_ERR_INVALID_ARG, "control grid is NULL");
  CGRID_CHECK(!g->model->prepared, CGRID_ERR_STATE,
              "control grid '%s': the model is built; change grids before cgrid_model_build",
              g->name);
  return CGRID_SUCCESS;
}

static cgrid_status check_face(cgrid_grid g, cgrid_face f) {
  CGRID_CHECK((int)f >= 0 && (int)f < 2 * g->dim, CGRID_ERR_INVALID_ARG,
              "control grid '%s': face %d does not exist in %d-D", g->name, (int)f, g->dim);
  CGRID_CHECK(!g->periodic[f / 2], CGRID_ERR_INVALID_ARG,
              "control grid '%s': face %s lies on periodic axis %c, which has no faces", g->name,
              cgrid_face_name(f), "ijk"[f / 2]);
  return CGRID_SUCCESS;
}

cgrid_status cgrid_grid_set_periodic(cgrid_grid g, int axis) {
  CGRID_CALL(check_grid(g));
  CGRID_CHECK(axis >= 0 && axis < g->dim, CGRID_ERR_INVALID_ARG,
              "control grid '%s': axis %d does not exist", g->name, axis);
  CGRID_CHECK(g->n[axis] >= 3, CGRID_ERR_INVALID_ARG,
              "control grid '%s': periodic axis %c needs at least 3 nodes", g->name, "ijk"[axis]);
  g->periodic[axis] = 1;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_grid_set_weight(cgrid_grid g, cgrid_weight w) {
  CGRID_CALL(check_grid(g));
  CGRID_CHECK(cgrid_weight_valid(w), CGRID_ERR_INVALID_ARG,
              "control grid '%s': unknown weight rule %d", g->name, (int)w);
  g->weight = w;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_grid_set_solve_opts(cgrid_grid g, const cgrid_solve_opts *opts) {
  CGRID_CALL(check_grid(g));
  CGRID_CHECK(opts != NULL, CGRID_ERR_INVALID_ARG, "control grid '%s': options are NULL", g->name);
  g->opts = *opts;
  g->has_opts = 1;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_grid_set_face(cgrid_grid g, cgrid_face f, cgrid_face_type t) {
  CGRID_CALL(check_grid(g));
  CGRID_CALL(check_face(g, f));
  CGRID_CHECK(t >= CGRID_FACE_FIXED && t <= CGRID_FACE_NEUMANN, CGRID_ERR_INVALID_ARG,
              "control grid '%s': unknown face type %d", g->name, (int)t);
  g->face[f] = t;
  return CGRID_SUCCESS;
}

static cgrid_status set_list(cgrid_grid g, const char *what, int n, const double *s, int periodic,
                             int *count, double **list) {
  CGRID_CHECK(n >= 0 && (n == 0 || s != NULL), CGRID_ERR_INVALID_ARG,
              "control grid '%s': %s: %d stations with %s list", g->name, what, n,
              s ? "a" : "a NULL");
  for (int i = 0; i < n; i++) {
    CGRID_CHECK(isfinite(s[i]) && s[i] >= 0 && (periodic ? s[i] < 1 : s[i] <= 1),
                CGRID_ERR_INVALID_ARG, "control grid '%s': %s: station %d is %g, outside [0,1%c",
                g->name, what, i, s[i], periodic ? ')' : ']');
    CGRID_CHECK(i == 0 || s[i] > s[i - 1], CGRID_ERR_INVALID_ARG,
                "control grid '%s': %s: stations must increase (%g after %g)", g->name, what, s[i],
                s[i - 1]);
  }
  double *copy;
  CGRID_CALL(cgrid_calloc(n, sizeof(double), &copy));
  if (n) memcpy(copy, s, n * sizeof(double));
  free(*list);
  *list = copy;
  *count = n;
  return CGRID_SUCCESS;
}

/* The tangential axes of face f (ascending), returns their count. */
static int tangents(const struct cgrid_grid_s *g, int f, int *t) {
  int nt = 0;
  for (int a = 0; a < g->dim; a++)
    if (a != f / 2) t[nt++] = a;
  return nt;
}

cgrid_status cgrid_grid_set_face_smoothing(cgrid_grid g, cgrid_face f, int on) {
  CGRID_CALL(check_grid(g));
  CGRID_CHECK(g->dim == 3, CGRID_ERR_INVALID_ARG,
              "control grid '%s': face smoothing needs a 3-D grid (a 2-D face is a line)", g->name);
  CGRID_CALL(check_face(g, f));
  g->smooth[f] = on != 0;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_grid_set_face_stations(cgrid_grid g, cgrid_face f, int n, const double *s) {
  CGRID_CALL(check_grid(g));
  CGRID_CALL(check_face(g, f));
  CGRID_CHECK(g->dim == 2, CGRID_ERR_INVALID_ARG,
              "control grid '%s' is 3-D: stations are per axis (cgrid_grid_set_axis_stations)",
              g->name);
  int t[2];
  tangents(g, f, t);
  char what[32];
  snprintf(what, sizeof what, "face %s", cgrid_face_name(f));
  return set_list(g, what, n, s, g->periodic[t[0]], &g->nst_face[f], &g->st_face[f]);
}

cgrid_status cgrid_grid_set_axis_stations(cgrid_grid g, int axis, int n, const double *s) {
  CGRID_CALL(check_grid(g));
  CGRID_CHECK(g->dim == 3, CGRID_ERR_INVALID_ARG,
              "control grid '%s' is 2-D: stations are per face (cgrid_grid_set_face_stations)",
              g->name);
  CGRID_CHECK(axis >= 0 && axis < 3, CGRID_ERR_INVALID_ARG, "control grid '%s': axis %d",
              g->name, axis);
  char what[32];
  snprintf(what, sizeof what, "axis %c", "ijk"[axis]);
  return set_list(g, what, n, s, g->periodic[axis], &g->nst_axis[axis], &g->st_axis[axis]);
}

cgrid_status cgrid_grid_set_face_even(cgrid_grid g, cgrid_face f, int nvars) {
  CGRID_CALL(check_grid(g));
  CGRID_CALL(check_face(g, f));
  CGRID_CHECK(nvars >= 1, CGRID_ERR_INVALID_ARG,
              "control grid '%s': face %s: need at least 1 design variable, got %d", g->name,
              cgrid_face_name(f), nvars);
  int t[2], nt = tangents(g, f, t);
  /* More variables than nodes along a face is allowed (a rank-deficient
   * set-up that cgrid fit diagnoses); the bound is the table, one column of
   * the grid's nodes per design point. */
  uint64_t cols = nt == 2 ? cgrid_mul_sat((uint64_t)nvars, (uint64_t)nvars) : (uint64_t)nvars;
  CGRID_CALL(cgrid_limit_check(CGRID_LIMIT_NODES, cgrid_mul_sat(cols, (uint64_t)g->nnodes),
                               "control grid '%s': face %s: %d design variables (a table column "
                               "of %zu nodes each)",
                               g->name, cgrid_face_name(f), nvars, g->nnodes));
  double *s;
  CGRID_CALL(cgrid_calloc(nvars, sizeof(double), &s));
  cgrid_status st = CGRID_SUCCESS;
  for (int i = 0; i < nt && !st; i++) {
    for (int l = 0; l < nvars; l++)
      s[l] = g->periodic[t[i]] ? (double)l / nvars : (double)(l + 1) / (nvars + 1);
    st = g->dim == 2 ? cgrid_grid_set_face_stations(g, f, nvars, s)
                     : cgrid_grid_set_axis_stations(g, t[i], nvars, s);
  }
  free(s);
  CGRID_CALL(st);
  g->face[f] = CGRID_FACE_DESIGN;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_grid_set_direction(cgrid_grid g, cgrid_face f, cgrid_direction d,
                                      const double *vec, const char *geometry) {
  CGRID_CALL(check_grid(g));
  CGRID_CALL(check_face(g, f));
  CGRID_CHECK(d >= CGRID_DIR_VECTOR && d <= CGRID_DIR_GEOMETRY_NORMAL, CGRID_ERR_INVALID_ARG,
              "control grid '%s': unknown direction kind %d", g->name, (int)d);
  CGRID_CHECK(d != CGRID_DIR_TANGENT_B || g->dim == 3, CGRID_ERR_INVALID_ARG,
              "control grid '%s': tangent_b needs a 3-D grid", g->name);
  if (d == CGRID_DIR_VECTOR) {
    CGRID_CHECK(vec != NULL, CGRID_ERR_INVALID_ARG,
                "control grid '%s': face %s: direction vector is NULL", g->name,
                cgrid_face_name(f));
    double nrm = 0;
    for (int c = 0; c < g->dim; c++) nrm += vec[c] * vec[c];
    nrm = sqrt(nrm);
    CGRID_CHECK(nrm > 0 && isfinite(nrm), CGRID_ERR_INVALID_ARG,
                "control grid '%s': face %s: direction vector must be finite and nonzero",
                g->name, cgrid_face_name(f));
    for (int c = 0; c < 3; c++) g->dirvec[f][c] = c < g->dim ? vec[c] / nrm : 0;
  }
  if (d == CGRID_DIR_GEOMETRY_NORMAL) {
    CGRID_CALL(check_name("direction geometry", geometry));
    cgrid_geometry geom; /* named now, not first at the build */
    CGRID_CHECK(cgrid_model_find_geometry(g->model, geometry, &geom) == CGRID_SUCCESS,
                CGRID_ERR_NOT_FOUND,
                "control grid '%s': face %s: direction geometry_normal names no geometry '%s' "
                "(create it first)",
                g->name, cgrid_face_name(f), geometry);
    snprintf(g->dirgeom[f], sizeof g->dirgeom[f], "%s", geometry);
  }
  g->dir[f] = d;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_grid_get_info(cgrid_grid g, cgrid_grid_info *info) {
  CGRID_CHECK(g && info, CGRID_ERR_INVALID_ARG, "grid or output is NULL");
  info->dim = g->dim;
  for (int a = 0; a < 3; a++) {
    info->n[a] = g->n[a];
    info->periodic[a] = g->periodic[a];
  }
  info->nnodes = g->nnodes;
  info->ndesign = g->ndp;
  info->name = g->name;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_grid_coords(cgrid_grid g, const double **x) {
  CGRID_CHECK(g && x, CGRID_ERR_INVALID_ARG, "grid or output is NULL");
  *x = g->x;
  return CGRID_SUCCESS;
}

size_t cgrid_grid_ncells(const struct cgrid_grid_s *g, int *nc) {
  size_t total = 1;
  for (int a = 0; a < 3; a++) {
    nc[a] = a < g->dim ? (g->periodic[a] ? g->n[a] : g->n[a] - 1) : 1;
    total *= (size_t)nc[a];
  }
  return total;
}

void cgrid_grid_cell_corners(const struct cgrid_grid_s *g, size_t c, size_t *corner) {
  int nc[3];
  cgrid_grid_ncells(g, nc);
  int ci[3] = {(int)(c % nc[0]), (int)((c / nc[0]) % nc[1]), (int)(c / ((size_t)nc[0] * nc[1]))};
  for (int k = 0; k < (1 << g->dim); k++) {
    size_t idx[3];
    for (int a = 0; a < 3; a++) {
      int v = ci[a] + (a < g->dim ? (k >> a) & 1 : 0);
      idx[a] = (size_t)(v == g->n[a] ? 0 : v); /* wraps only on periodic axes */
    }
    corner[k] = idx[0] + (size_t)g->n[0] * (idx[1] + (size_t)g->n[1] * idx[2]);
  }
}

void cgrid_cell_coords(const struct cgrid_grid_s *g, size_t c, double *cx) {
  size_t corner[8];
  cgrid_grid_cell_corners(g, c, corner);
  for (int k = 0; k < (1 << g->dim); k++)
    for (int a = 0; a < g->dim; a++) cx[k * g->dim + a] = g->x[corner[k] * g->dim + a];
}

/* Every cell's Jacobian at its corners must be nonzero and of one sign:
 * a zero-volume or folded cell would make point location and the fd/idw
 * weights meaningless. */
/* Signs (+1, -1, 0 for degenerate) of the map's Jacobian at the corners
 * of cell c, relative to the cell's size; the determinants in det (may be
 * NULL). The cell's corners and scale are found once for all corners. */
static void cell_corner_signs(const struct cgrid_grid_s *g, size_t c, int *sign, double *det) {
  double cx[24], J[9], diam = 0;
  cgrid_cell_coords(g, c, cx);
  int last = (1 << g->dim) - 1;
  for (int a = 0; a < g->dim; a++) {
    double d = cx[last * g->dim + a] - cx[a];
    diam += d * d;
  }
  double scale = g->dim == 2 ? diam : diam * sqrt(diam); /* diameter^dim */
  for (int k = 0; k <= last; k++) {
    /* the map's Jacobian at a corner: its edge vectors, column s along axis
     * s (what cgrid_cell_map gives there, to the bit: the other shape
     * functions' derivatives vanish exactly at a corner) */
    for (int s = 0; s < g->dim; s++) {
      int lo = k & ~(1 << s), hi = k | (1 << s);
      for (int r = 0; r < g->dim; r++)
        J[r * g->dim + s] = cx[hi * g->dim + r] - cx[lo * g->dim + r];
    }
    double dk = cgrid_det(g->dim, J);
    if (det) det[k] = dk;
    sign[k] = dk > 1e-12 * scale ? 1 : dk < -1e-12 * scale ? -1 : 0;
  }
}

cgrid_status cgrid_grid_check_cells(const struct cgrid_grid_s *g) {
  int nc[3];
  size_t ncell = cgrid_grid_ncells(g, nc);
  size_t bad;
  CGRID_CHECK(cgrid_all_finite(g->x, g->nnodes * g->dim, &bad), CGRID_ERR_NOT_FINITE,
              "control grid '%s': node %zu has a NaN or infinite coordinate", g->name,
              bad / g->dim);
  /* the orientation is that of cell 0's first corner; every corner of every
   * cell must share it (cells in parallel: the lowest bad cell is reported) */
  int s0[8];
  cell_corner_signs(g, 0, s0, NULL);
  int sign = s0[0], nk = 1 << g->dim;
  size_t first_bad = ncell;
#pragma omp parallel for schedule(static) reduction(min : first_bad) if (ncell >= 4096)
  for (size_t c = 0; c < ncell; c++) {
    int s[8];
    cell_corner_signs(g, c, s, NULL);
    for (int k = 0; k < nk; k++)
      if (s[k] == 0 || s[k] != sign) {
        if (c < first_bad) first_bad = c;
        break;
      }
  }
  if (first_bad == ncell) return CGRID_SUCCESS;
  int s[8], c = (int)first_bad;
  double det[8];
  cell_corner_signs(g, first_bad, s, det);
  int ci[3] = {c % nc[0], (c / nc[0]) % nc[1], c / (nc[0] * nc[1])};
  double cx[24], mid[3] = {0, 0, 0}; /* where it is: the mean of its corners */
  cgrid_cell_coords(g, first_bad, cx);
  for (int k = 0; k < nk; k++)
    for (int a = 0; a < g->dim; a++) mid[a] += cx[k * g->dim + a] / nk;
  for (int k = 0; k < nk; k++) {
    if (s[k] != 0 && s[k] == sign) continue;
    return CGRID_ERR(CGRID_ERR_DEGENERATE,
                     "control grid '%s': cell %zu (%d,%d,%d) at (%g, %g, %g) is %s (Jacobian "
                     "%.3e at corner %d)", g->name, first_bad, ci[0], ci[1], ci[2], mid[0], mid[1],
                     mid[2], s[k] == 0 ? "of zero volume" : "folded", det[k], k);
  }
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_find_grid(cgrid_model m, const char *name, cgrid_grid *g) {
  CGRID_CHECK(m && name && g, CGRID_ERR_INVALID_ARG, "model, name or output is NULL");
  for (int i = 0; i < m->ngrids; i++)
    if (!strcmp(m->grids[i]->name, name)) {
      *g = m->grids[i];
      return CGRID_SUCCESS;
    }
  return CGRID_ERR(CGRID_ERR_NOT_FOUND, "no control grid named '%s'", name);
}

cgrid_status cgrid_model_num_grids(cgrid_model m, int *n) {
  CGRID_CHECK(m && n, CGRID_ERR_INVALID_ARG, "model or output is NULL");
  *n = m->ngrids;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_grid_at(cgrid_model m, int i, cgrid_grid *g) {
  CGRID_CHECK(m && g && i >= 0 && i < m->ngrids, CGRID_ERR_INVALID_ARG,
              "grid %d out of range (the model has %d)", i, m ? m->ngrids : 0);
  *g = m->grids[i];
  return CGRID_SUCCESS;
}

cgrid_status cgrid_grid_create_tube(cgrid_model m, const char *name, int n_theta, int n_r, int n_z,
                                    const double *center, double r_in, double r_out, double z0,
                                    double z1, cgrid_grid *out) {
  CGRID_CHECK(center && r_in > 0 && r_out > r_in && isfinite(r_out), CGRID_ERR_INVALID_ARG,
              "grid '%s': need 0 < r_in < r_out and a center (got %g, %g)", name ? name : "",
              r_in, r_out);
  CGRID_CHECK(n_theta >= 3, CGRID_ERR_INVALID_ARG, "grid '%s': %d nodes around; need >= 3",
              name ? name : "", n_theta);
  int dim = n_z > 0 ? 3 : 2, n[3] = {n_theta, n_r, n_z > 0 ? n_z : 1};
  CGRID_CHECK(dim == 2 || (isfinite(z0) && isfinite(z1) && z1 > z0), CGRID_ERR_INVALID_ARG,
              "grid '%s': need z0 < z1", name ? name : "");
  struct cgrid_grid_s *g;
  CGRID_CALL(cgrid_model_add_grid(m, name, dim, n, &g));
  for (size_t node = 0; node < g->nnodes; node++) {
    int i = (int)(node % n_theta), j = (int)((node / n_theta) % n_r),
        k = (int)(node / ((size_t)n_theta * n_r));
    double th = 2 * M_PI * i / n_theta, r = r_in + (r_out - r_in) * j / (n_r - 1);
    g->x[node * dim] = center[0] + r * cos(th);
    g->x[node * dim + 1] = center[1] + r * sin(th);
    if (dim == 3) g->x[node * dim + 2] = z0 + (z1 - z0) * k / (n_z - 1);
  }
  CGRID_CALL(cgrid_grid_set_periodic(g, 0));
  *out = g;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_grid_create_annulus(cgrid_model m, const char *name, int n_theta, int n_r,
                                       const double *center, double r_in, double r_out,
                                       cgrid_grid *out) {
  return cgrid_grid_create_tube(m, name, n_theta, n_r, 0, center, r_in, r_out, 0, 0, out);
}

cgrid_status cgrid_grid_add_algebraic_dv(cgrid_grid g, const char *name,
                                         const cgrid_algebraic_dv *dv) {
  CGRID_CALL(check_grid(g));
  CGRID_CHECK(dv && name && *name && strlen(name) < 2 * CGRID_NAME_MAX, CGRID_ERR_INVALID_ARG,
              "control grid '%s': an algebraic variable needs a name and a definition", g->name);
  CGRID_CHECK(dv->kind >= CGRID_ALG_TRANSLATE && dv->kind <= CGRID_ALG_SCALE,
              CGRID_ERR_INVALID_ARG, "control grid '%s': unknown algebraic kind %d", g->name,
              (int)dv->kind);
  cgrid_algebraic_dv a = *dv;
  if (a.kind != CGRID_ALG_SCALE) { /* v is a unit direction */
    double n = sqrt(a.v[0] * a.v[0] + a.v[1] * a.v[1] + a.v[2] * a.v[2]);
    CGRID_CHECK(n > 0 && isfinite(n), CGRID_ERR_INVALID_ARG,
                "control grid '%s': algebraic variable '%s' needs a nonzero direction", g->name,
                name);
    for (int c = 0; c < 3; c++) a.v[c] /= n;
  }
  void *na = realloc(g->alg, (g->nalg + 1) * sizeof *g->alg);
  CGRID_CHECK(na != NULL, CGRID_ERR_OUT_OF_MEMORY, "growing algebraic variables");
  g->alg = na;
  void *nn = realloc(g->alg_name, (g->nalg + 1) * sizeof *g->alg_name);
  CGRID_CHECK(nn != NULL, CGRID_ERR_OUT_OF_MEMORY, "growing algebraic variables");
  g->alg_name = nn;
  g->alg[g->nalg] = a;
  snprintf(g->alg_name[g->nalg], sizeof g->alg_name[0], "%s", name);
  g->nalg++;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_grid_add_interior_dv(cgrid_grid g, const char *name, size_t n,
                                        const int64_t *nodes, const double *dir) {
  CGRID_CALL(check_grid(g));
  CGRID_CHECK(name && *name && strlen(name) < 2 * CGRID_NAME_MAX && n > 0 && nodes && dir,
              CGRID_ERR_INVALID_ARG, "control grid '%s': an interior variable needs a name, "
              "nodes and a direction", g->name);
  double nrm = 0;
  for (int c = 0; c < g->dim; c++) nrm += dir[c] * dir[c];
  nrm = sqrt(nrm);
  CGRID_CHECK(nrm > 0 && isfinite(nrm), CGRID_ERR_INVALID_ARG,
              "control grid '%s': interior variable '%s' needs a nonzero direction", g->name, name);
  for (size_t i = 0; i < n; i++) {
    CGRID_CHECK(nodes[i] >= 0 && (size_t)nodes[i] < g->nnodes, CGRID_ERR_INVALID_ARG,
                "control grid '%s': interior variable '%s': node %lld out of range", g->name, name,
                (long long)nodes[i]);
    int ijk[3] = {(int)(nodes[i] % g->n[0]), (int)((nodes[i] / g->n[0]) % g->n[1]),
                  (int)(nodes[i] / ((int64_t)g->n[0] * g->n[1]))};
    for (int a = 0; a < g->dim; a++)
      CGRID_CHECK(g->periodic[a] || (ijk[a] > 0 && ijk[a] < g->n[a] - 1), CGRID_ERR_INVALID_ARG,
                  "control grid '%s': interior variable '%s': node (%d,%d,%d) is on the boundary",
                  g->name, name, ijk[0], ijk[1], ijk[2]);
  }
  size_t old = g->nint ? g->int_ptr[g->nint] : 0;
  void *p1 = realloc(g->int_ptr, (g->nint + 2) * sizeof *g->int_ptr);
  if (p1) g->int_ptr = p1;
  void *p2 = realloc(g->int_nodes, (old + n) * sizeof *g->int_nodes);
  if (p2) g->int_nodes = p2;
  void *p3 = realloc(g->int_dir, (g->nint + 1) * sizeof *g->int_dir);
  if (p3) g->int_dir = p3;
  void *p4 = realloc(g->int_name, (g->nint + 1) * sizeof *g->int_name);
  if (p4) g->int_name = p4;
  CGRID_CHECK(p1 && p2 && p3 && p4, CGRID_ERR_OUT_OF_MEMORY, "growing interior variables");
  if (!g->nint) g->int_ptr[0] = 0;
  memcpy(g->int_nodes + old, nodes, n * sizeof *nodes);
  g->int_ptr[g->nint + 1] = old + n;
  for (int c = 0; c < 3; c++) g->int_dir[g->nint][c] = c < g->dim ? dir[c] / nrm : 0;
  snprintf(g->int_name[g->nint], sizeof g->int_name[0], "%s", name);
  g->nint++;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_grid_check(cgrid_grid g) {
  CGRID_CHECK(g != NULL, CGRID_ERR_INVALID_ARG, "grid is NULL");
  return cgrid_grid_check_cells(g);
}
