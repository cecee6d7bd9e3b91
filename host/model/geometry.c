/* Geometries: named point sets with optional connectivity and normals. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model_impl.h"

cgrid_status cgrid_geometry_create(cgrid_model m, const char *name, int dim, size_t npts,
                                   const double *coords, size_t ncoords, cgrid_geometry *out) {
  CGRID_CHECK(m && out, CGRID_ERR_INVALID_ARG, "model or output handle is NULL");
  *out = NULL;
  CGRID_CHECK(!m->prepared, CGRID_ERR_STATE, "model is built; add geometries before building");
  return cgrid_geometry_new(m, name, dim, npts, coords, ncoords, out);
}

cgrid_status cgrid_geometry_new(struct cgrid_model_s *m, const char *name, int dim, size_t npts,
                                const double *coords, size_t ncoords, cgrid_geometry *out) {
  CGRID_CHECK(name && *name && strlen(name) < CGRID_NAME_MAX, CGRID_ERR_INVALID_ARG,
              "geometry name must be 1..%d characters", CGRID_NAME_MAX - 1);
  for (int i = 0; i < m->ngeoms; i++)
    CGRID_CHECK(strcmp(m->geoms[i]->name, name) != 0, CGRID_ERR_DUPLICATE,
                "a geometry named '%s' already exists", name);
  CGRID_CHECK(dim == 2 || dim == 3, CGRID_ERR_INVALID_ARG,
              "geometry '%s': dimension must be 2 or 3, got %d", name, dim);
  CGRID_CHECK(npts > 0 && coords, CGRID_ERR_INVALID_ARG, "geometry '%s' has no points", name);
  CGRID_CHECK(ncoords == npts * dim, CGRID_ERR_INVALID_ARG,
              "geometry '%s': %zu coordinates given; %zu points in %d-D need %zu", name, ncoords,
              npts, dim, npts * dim);
  size_t bad;
  CGRID_CHECK(cgrid_all_finite(coords, ncoords, &bad), CGRID_ERR_NOT_FINITE,
              "geometry '%s': point %zu has a NaN or infinite coordinate", name, bad / dim);
  struct cgrid_geometry_s *g;
  CGRID_CALL(cgrid_calloc(1, sizeof *g, &g));
  cgrid_status st = cgrid_calloc(ncoords, sizeof(double), &g->x0);
  if (!st) st = cgrid_calloc_aligned(ncoords, sizeof(double), &g->x); /* device storage */
  void *grown = st ? NULL : realloc(m->geoms, (m->ngeoms + 1) * sizeof *m->geoms);
  if (!grown) {
    free(g->x0);
    free(g->x);
    free(g);
    return st ? st : CGRID_ERR(CGRID_ERR_OUT_OF_MEMORY, "growing the geometry list");
  }
  m->geoms = grown;
  m->geoms[m->ngeoms++] = g;
  g->model = m;
  snprintf(g->name, sizeof g->name, "%s", name);
  g->dim = dim;
  g->npts = npts;
  memcpy(g->x0, coords, ncoords * sizeof(double));
  memcpy(g->x, coords, ncoords * sizeof(double));
  *out = g;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_geometry_set_cells(cgrid_geometry g, int nper, size_t ncells,
                                      const int64_t *conn) {
  CGRID_CHECK(g != NULL, CGRID_ERR_INVALID_ARG, "geometry is NULL");
  CGRID_CHECK(nper >= 2 && nper <= 4, CGRID_ERR_INVALID_ARG,
              "geometry '%s': cells need 2 (segments), 3 (triangles) or 4 (quads) points, got %d",
              g->name, nper);
  CGRID_CHECK(ncells == 0 || conn, CGRID_ERR_INVALID_ARG, "geometry '%s': connectivity is NULL",
              g->name);
  for (size_t i = 0; i < ncells * nper; i++)
    CGRID_CHECK(conn[i] >= 0 && (size_t)conn[i] < g->npts, CGRID_ERR_INVALID_ARG,
                "geometry '%s': cell %zu refers to point %lld; the geometry has %zu points",
                g->name, i / nper, (long long)conn[i], g->npts);
  int64_t *copy;
  CGRID_CALL(cgrid_calloc(ncells * nper, sizeof(int64_t), &copy));
  if (ncells) memcpy(copy, conn, ncells * nper * sizeof(int64_t));
  free(g->conn);
  g->conn = copy;
  g->nper = nper;
  g->ncells = ncells;
  free(g->normals);
  g->normals = NULL;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_geometry_get_cells(cgrid_geometry g, int *nper, size_t *ncells,
                                      const int64_t **conn) {
  CGRID_CHECK(g && nper && ncells && conn, CGRID_ERR_INVALID_ARG, "NULL argument");
  *nper = g->nper;
  *ncells = g->ncells;
  *conn = g->conn;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_find_geometry(cgrid_model m, const char *name, cgrid_geometry *g) {
  CGRID_CHECK(m && name && g, CGRID_ERR_INVALID_ARG, "model, name or output is NULL");
  for (int i = 0; i < m->ngeoms; i++)
    if (!strcmp(m->geoms[i]->name, name)) {
      *g = m->geoms[i];
      return CGRID_SUCCESS;
    }
  return CGRID_ERR(CGRID_ERR_NOT_FOUND, "no geometry named '%s'", name);
}

cgrid_status cgrid_geometry_get_info(cgrid_geometry g, cgrid_geometry_info *info) {
  CGRID_CHECK(g && info, CGRID_ERR_INVALID_ARG, "geometry or output is NULL");
  info->name = g->name;
  info->dim = g->dim;
  info->npts = g->npts;
  info->nper = g->conn ? g->nper : 0;
  info->ncells = g->ncells;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_geometry_coords(cgrid_geometry g, int deformed, const double **x,
                                   size_t *npts) {
  CGRID_CHECK(g && x, CGRID_ERR_INVALID_ARG, "geometry or output is NULL");
  *x = deformed ? g->x : g->x0;
  if (npts) *npts = g->npts;
  return CGRID_SUCCESS;
}

/* 2-D: a curve in point order (closed when its ends coincide), normal =
 * tangent turned by -90 degrees, flipped for a clockwise closed curve so
 * it points outward. 3-D: area-weighted normals of the cells. */
cgrid_status cgrid_geometry_compute_normals(struct cgrid_geometry_s *g) {
  double *nrm;
  CGRID_CALL(cgrid_calloc(g->npts * g->dim, sizeof(double), &nrm));
  const double *x = g->x0;
  if (g->dim == 2) {
    size_t n = g->npts;
    int closed = n > 2 && x[0] == x[2 * (n - 1)] && x[1] == x[2 * (n - 1) + 1];
    double area = 0;
    for (size_t i = 0; i + 1 < n; i++) area += x[2 * i] * x[2 * i + 3] - x[2 * i + 2] * x[2 * i + 1];
    double sgn = (closed && area < 0) ? -1.0 : 1.0;
    for (size_t i = 0; i < n; i++) {
      size_t a = i > 0 ? i - 1 : (closed ? n - 2 : 0), b = i + 1 < n ? i + 1 : (closed ? 1 : i);
      double tx = x[2 * b] - x[2 * a], ty = x[2 * b + 1] - x[2 * a + 1], l = hypot(tx, ty);
      if (l > 0) {
        nrm[2 * i] = sgn * ty / l;
        nrm[2 * i + 1] = -sgn * tx / l;
      }
    }
  } else {
    if (!g->conn || g->nper < 3) {
      free(nrm);
      return CGRID_ERR(CGRID_ERR_INVALID_ARG,
                       "geometry '%s': 3-D normals need triangle or quad connectivity", g->name);
    }
    for (size_t c = 0; c < g->ncells; c++) {
      const int64_t *v = g->conn + c * g->nper;
      double nc[3] = {0, 0, 0};
      for (int k = 0; k < g->nper; k++) { /* Newell's method: area vector of the polygon */
        const double *p = x + 3 * v[k], *q = x + 3 * v[(k + 1) % g->nper];
        nc[0] += (p[1] - q[1]) * (p[2] + q[2]);
        nc[1] += (p[2] - q[2]) * (p[0] + q[0]);
        nc[2] += (p[0] - q[0]) * (p[1] + q[1]);
      }
      for (int k = 0; k < g->nper; k++)
        for (int d = 0; d < 3; d++) nrm[3 * v[k] + d] += nc[d];
    }
    for (size_t i = 0; i < g->npts; i++) {
      double l = sqrt(nrm[3 * i] * nrm[3 * i] + nrm[3 * i + 1] * nrm[3 * i + 1] +
                      nrm[3 * i + 2] * nrm[3 * i + 2]);
      if (l > 0)
        for (int d = 0; d < 3; d++) nrm[3 * i + d] /= l;
    }
  }
  free(g->normals);
  g->normals = nrm;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_geometry_normals(cgrid_geometry g, const double **nrm) {
  CGRID_CHECK(g && nrm, CGRID_ERR_INVALID_ARG, "geometry or output is NULL");
  if (!g->normals) CGRID_CALL(cgrid_geometry_compute_normals(g));
  *nrm = g->normals;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_naca4(const char *digits, int npts, double *out) {
  CGRID_CHECK(digits && strlen(digits) == 4 && strspn(digits, "0123456789") == 4,
              CGRID_ERR_INVALID_ARG, "NACA designation must be 4 digits, got '%s'",
              digits ? digits : "(null)");
  CGRID_CHECK(npts >= 5 && npts % 2 == 1 && out, CGRID_ERR_INVALID_ARG,
              "NACA airfoil needs an odd number of points >= 5, got %d", npts);
  double mc = (digits[0] - '0') / 100.0, pc = (digits[1] - '0') / 10.0,
         t = atoi(digits + 2) / 100.0;
  int half = (npts - 1) / 2; /* panels per side */
  for (int i = 0; i < npts; i++) {
    int upper = i <= half;
    int j = upper ? half - i : i - half; /* 0 at the leading edge */
    double beta = M_PI * j / half, x = 0.5 * (1 - cos(beta));
    /* closed trailing edge: last coefficient -0.1036 */
    double yt = 5 * t * (0.2969 * sqrt(x) - 0.1260 * x - 0.3516 * x * x + 0.2843 * x * x * x -
                         0.1036 * x * x * x * x);
    double yc = 0, dyc = 0;
    if (mc > 0 && pc > 0) {
      if (x < pc) {
        yc = mc / (pc * pc) * (2 * pc * x - x * x);
        dyc = 2 * mc / (pc * pc) * (pc - x);
      } else {
        yc = mc / ((1 - pc) * (1 - pc)) * ((1 - 2 * pc) + 2 * pc * x - x * x);
        dyc = 2 * mc / ((1 - pc) * (1 - pc)) * (pc - x);
      }
    }
    double th = atan(dyc), sg = upper ? 1 : -1;
    out[2 * i] = x - sg * yt * sin(th);
    out[2 * i + 1] = yc + sg * yt * cos(th);
  }
  out[0] = out[2 * (npts - 1)] = 1.0; /* exactly closed */
  out[1] = out[2 * (npts - 1) + 1] = 0.0;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_num_geometries(cgrid_model m, int *n) {
  CGRID_CHECK(m && n, CGRID_ERR_INVALID_ARG, "model or output is NULL");
  *n = m->ngeoms;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_geometry_at(cgrid_model m, int i, cgrid_geometry *g) {
  CGRID_CHECK(m && g && i >= 0 && i < m->ngeoms, CGRID_ERR_INVALID_ARG,
              "geometry %d out of range (the model has %d)", i, m ? m->ngeoms : 0);
  *g = m->geoms[i];
  return CGRID_SUCCESS;
}
