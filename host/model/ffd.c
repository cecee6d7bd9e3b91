/* Free-form deformation (docs/numerics.md section 7) as PyGeM defines it, in the
 * model beside the control grids: its own design variables, the same
 * deformation, JVP and VJP paths, on the device and the reference path. */
#include <ini.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model_impl.h"


#define CGRID_FFD_FN static inline
#include "../kernels/ffd_basis.cl"

void cgrid_ffd_basis1d(int basis, int n, int p, double t, double *b) {
  cgrid_ffd_basis1d_impl(basis, n, p, t, b);
}

size_t cgrid_ffd_ncp(const struct cgrid_ffd_s *f) { return (size_t)f->n[0] * f->n[1] * f->n[2]; }

/* R = Rx(a) Ry(b) Rz(c), angles in degrees; columns are the box axes. */
static void rotation(const double *deg, double *R) {
  double a = deg[0] * M_PI / 180, b = deg[1] * M_PI / 180, c = deg[2] * M_PI / 180;
  double Rx[9] = {1, 0, 0, 0, cos(a), -sin(a), 0, sin(a), cos(a)};
  double Ry[9] = {cos(b), 0, sin(b), 0, 1, 0, -sin(b), 0, cos(b)};
  double Rz[9] = {cos(c), -sin(c), 0, sin(c), cos(c), 0, 0, 0, 1};
  double T[9];
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      T[3 * i + j] = 0;
      for (int k = 0; k < 3; k++) T[3 * i + j] += Rx[3 * i + k] * Ry[3 * k + j];
    }
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      R[3 * i + j] = 0;
      for (int k = 0; k < 3; k++) R[3 * i + j] += T[3 * i + k] * Rz[3 * k + j];
    }
}

cgrid_status cgrid_ffd_create(cgrid_model m, const char *name, const int *n, const double *origin,
                              const double *length, const double *rot_deg, cgrid_ffd *out) {
  CGRID_CHECK(m && out && n && origin && length, CGRID_ERR_INVALID_ARG, "NULL argument");
  *out = NULL;
  CGRID_CHECK(!m->prepared, CGRID_ERR_STATE, "model is built; add FFD lattices before building");
  CGRID_CHECK(name && *name && strlen(name) < CGRID_NAME_MAX, CGRID_ERR_INVALID_ARG,
              "FFD name must be 1..%d characters", CGRID_NAME_MAX - 1);
  for (int i = 0; i < m->nffd; i++)
    CGRID_CHECK(strcmp(m->ffds[i]->name, name) != 0, CGRID_ERR_DUPLICATE,
                "an FFD lattice named '%s' already exists", name);
  for (int a = 0; a < 3; a++) {
    CGRID_CHECK(n[a] >= 2 && n[a] <= CGRID_FFD_MAX_CP, CGRID_ERR_INVALID_ARG,
                "FFD '%s': %d control points on axis %d; need 2..%d", name, n[a], a, CGRID_FFD_MAX_CP);
    CGRID_CHECK(isfinite(origin[a]) && isfinite(length[a]) && length[a] > 0, CGRID_ERR_INVALID_ARG,
                "FFD '%s': origin and box lengths must be finite, lengths > 0 (axis %d: %g)",
                name, a, length[a]);
    CGRID_CHECK(!rot_deg || isfinite(rot_deg[a]), CGRID_ERR_INVALID_ARG,
                "FFD '%s': rotation angle %d is not finite", name, a);
  }
  struct cgrid_ffd_s *f;
  CGRID_CALL(cgrid_calloc(1, sizeof *f, &f));
  void *grown = realloc(m->ffds, (m->nffd + 1) * sizeof *m->ffds);
  if (!grown) {
    free(f);
    return CGRID_ERR(CGRID_ERR_OUT_OF_MEMORY, "growing the FFD list");
  }
  m->ffds = grown;
  m->ffds[m->nffd++] = f;
  f->model = m;
  snprintf(f->name, sizeof f->name, "%s", name);
  double zero[3] = {0, 0, 0};
  memcpy(f->n, n, sizeof f->n);
  memcpy(f->origin, origin, sizeof f->origin);
  memcpy(f->length, length, sizeof f->length);
  rotation(rot_deg ? rot_deg : zero, f->R);
  f->basis = CGRID_FFD_BERNSTEIN;
  for (int a = 0; a < 3; a++) f->degree[a] = n[a] - 1;
  *out = f;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_ffd_set_basis(cgrid_ffd f, cgrid_ffd_basis basis, int degree) {
  CGRID_CHECK(f != NULL, CGRID_ERR_INVALID_ARG, "FFD is NULL");
  CGRID_CHECK(!f->model->prepared, CGRID_ERR_STATE, "model is built");
  CGRID_CHECK(basis == CGRID_FFD_BERNSTEIN || basis == CGRID_FFD_BSPLINE, CGRID_ERR_INVALID_ARG,
              "FFD '%s': unknown basis %d", f->name, (int)basis);
  CGRID_CHECK(basis == CGRID_FFD_BERNSTEIN || degree >= 1, CGRID_ERR_INVALID_ARG,
              "FFD '%s': B-spline degree %d must be >= 1", f->name, degree);
  /* one degree for every axis, at most n-1 on each (2 points: linear) */
  int d[3];
  for (int a = 0; a < 3; a++)
    d[a] = basis == CGRID_FFD_BERNSTEIN || degree > f->n[a] - 1 ? f->n[a] - 1 : degree;
  f->basis = basis;
  memcpy(f->degree, d, sizeof d);
  return CGRID_SUCCESS;
}

cgrid_status cgrid_ffd_set_bspline_degrees(cgrid_ffd f, const int *degree) {
  CGRID_CHECK(f && degree, CGRID_ERR_INVALID_ARG, "FFD or degrees NULL");
  CGRID_CHECK(!f->model->prepared, CGRID_ERR_STATE, "model is built");
  for (int a = 0; a < 3; a++)
    CGRID_CHECK(degree[a] >= 1 && degree[a] <= f->n[a] - 1, CGRID_ERR_INVALID_ARG,
                "FFD '%s': B-spline degree %d on axis %d must be 1..%d (its control points - 1)",
                f->name, degree[a], a, f->n[a] - 1);
  f->basis = CGRID_FFD_BSPLINE;
  memcpy(f->degree, degree, sizeof f->degree);
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_associate_ffd(cgrid_model m, cgrid_ffd f, cgrid_geometry geom) {
  CGRID_CHECK(m && f && geom && f->model == m && geom->model == m, CGRID_ERR_INVALID_ARG,
              "model, FFD or geometry is NULL or of another model");
  CGRID_CHECK(!m->prepared, CGRID_ERR_STATE, "model is built; associate before building");
  CGRID_CHECK(geom->dim == 3, CGRID_ERR_INVALID_ARG,
              "FFD '%s' is trivariate; geometry '%s' is %d-D", f->name, geom->name, geom->dim);
  cgrid_ffd_assoc *a = realloc(m->ffd_assoc, (m->nffd_assoc + 1) * sizeof *a);
  CGRID_CHECK(a != NULL, CGRID_ERR_OUT_OF_MEMORY, "growing the FFD associations");
  m->ffd_assoc = a;
  memset(&a[m->nffd_assoc], 0, sizeof *a);
  a[m->nffd_assoc].f = f;
  a[m->nffd_assoc].geom = geom;
  m->nffd_assoc++;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_ffd_first_dv(cgrid_ffd f, int *k0, int *count) {
  CGRID_CHECK(f && k0 && f->model->prepared, CGRID_ERR_STATE, "FFD is NULL or not built");
  *k0 = f->dv0;
  if (count) *count = (int)(3 * cgrid_ffd_ncp(f));
  return CGRID_SUCCESS;
}

/* ---- PyGeM .prm through inih ----------------------------------------- */
typedef struct {
  int n[3], have_n;
  double length[3], origin[3], rot[3];
  double *mu; /* 3 * 64^3 max, allocated lazily */
  int mu_rows;
  char err[512];
} prm;

static int axis_of(const char *name, const char *prefix) {
  size_t n = strlen(prefix);
  if (strncmp(name, prefix, n) || strlen(name) != n + 1) return -1;
  char c = name[n];
  return c == 'x' ? 0 : c == 'y' ? 1 : c == 'z' ? 2 : -1;
}

static int prm_handler(void *user, const char *section, const char *name, const char *value) {
  prm *p = user;
  int a;
  char *end;
  (void)section;
  if ((a = axis_of(name, "n control points ")) >= 0) {
    long v = strtol(value, &end, 10);
    if (p->mu) { /* the rows so far were placed for the old count */
      snprintf(p->err, sizeof p->err, "'%s' comes after 'parameter' rows", name);
      return 0;
    }
    if (end == value || v < 2 || v > CGRID_FFD_MAX_CP) {
      snprintf(p->err, sizeof p->err, "'%s' must be an integer 2..%d, got '%s'", name, CGRID_FFD_MAX_CP,
               value);
      return 0;
    }
    p->n[a] = (int)v;
    p->have_n |= 1 << a;
    return 1;
  }
  double *dst = (a = axis_of(name, "box length ")) >= 0   ? &p->length[a]
                : (a = axis_of(name, "box origin ")) >= 0 ? &p->origin[a]
                : (a = axis_of(name, "rotation angle ")) >= 0 ? &p->rot[a]
                                                               : NULL;
  if (dst) {
    *dst = strtod(value, &end);
    if (end == value || !isfinite(*dst)) {
      snprintf(p->err, sizeof p->err, "'%s' must be a number, got '%s'", name, value);
      return 0;
    }
    return 1;
  }
  if ((a = axis_of(name, "parameter ")) >= 0) {
    /* "i j k value": inih hands each continuation line over separately */
    if (p->have_n != 7) {
      snprintf(p->err, sizeof p->err, "'%s' comes before the three 'n control points'", name);
      return 0;
    }
    size_t ncp = (size_t)p->n[0] * p->n[1] * p->n[2];
    if (!p->mu && !(p->mu = calloc(3 * ncp, sizeof(double)))) return 0;
    long i, j, k;
    double v;
    int got = sscanf(value, "%ld %ld %ld %lf", &i, &j, &k, &v);
    if (got != 4 || i < 0 || j < 0 || k < 0 || i >= p->n[0] || j >= p->n[1] || k >= p->n[2] ||
        !isfinite(v)) {
      snprintf(p->err, sizeof p->err, "'%s' rows must be 'i j k value' inside the lattice, got "
               "'%s'", name, value);
      return 0;
    }
    p->mu[a * ncp + ((size_t)i * p->n[1] + j) * p->n[2] + k] = v;
    p->mu_rows++;
    return 1;
  }
  snprintf(p->err, sizeof p->err, "unknown key '%s'", name);
  return 0;
}

cgrid_status cgrid_ffd_read_prm(cgrid_model m, const char *name, const char *path, cgrid_ffd *ffd,
                                double *mu, size_t nmu) {
  CGRID_CHECK(m && path && ffd, CGRID_ERR_INVALID_ARG, "NULL argument");
  CGRID_CALL(
      cgrid_regular_file("PyGeM parameter file", path)); /* inih would read a device forever */
  prm p;
  memset(&p, 0, sizeof p);
  int line = ini_parse(path, prm_handler, &p);
  cgrid_status st = CGRID_SUCCESS;
  if (line < 0) st = CGRID_ERR(CGRID_ERR_IO, "cannot open PyGeM parameter file '%s'", path);
  else if (line > 0)
    st = CGRID_ERR(CGRID_ERR_PARSE, "%s:%d: %s", path, line, p.err[0] ? p.err : "syntax error");
  else if (p.have_n != 7)
    st = CGRID_ERR(CGRID_ERR_PARSE, "%s: needs 'n control points x/y/z'", path);
  if (!st) st = cgrid_ffd_create(m, name, p.n, p.origin, p.length, p.rot, ffd);
  size_t ncp = (size_t)p.n[0] * p.n[1] * p.n[2];
  if (!st && mu) {
    if (nmu != 3 * ncp)
      st = CGRID_ERR(CGRID_ERR_INVALID_ARG, "%s: %zu displacement slots given; the lattice needs "
                     "%zu", path, nmu, 3 * ncp);
    else if (p.mu) memcpy(mu, p.mu, 3 * ncp * sizeof(double));
    else memset(mu, 0, 3 * ncp * sizeof(double));
  }
  free(p.mu);
  return st;
}

/* ---- local coordinates and the model hooks ----------------------------- */
static void to_local(const struct cgrid_ffd_s *f, const double *x, double *u) {
  double d[3] = {x[0] - f->origin[0], x[1] - f->origin[1], x[2] - f->origin[2]};
  for (int a = 0; a < 3; a++) { /* u_a = (column a of R) . d / L_a */
    double s = 0;
    for (int r = 0; r < 3; r++) s += f->R[3 * r + a] * d[r];
    u[a] = s / f->length[a];
  }
}

cgrid_status cgrid_ffd_prepare(struct cgrid_model_s *m) {
  for (int i = 0; i < m->nffd; i++) {
    m->ffds[i]->dv0 = m->ndv;
    m->ndv += (int)(3 * cgrid_ffd_ncp(m->ffds[i]));
  }
  for (int i = 0; i < m->nffd_assoc; i++) {
    cgrid_ffd_assoc *a = &m->ffd_assoc[i];
    size_t np = a->geom->npts;
    free(a->u);
    free(a->in);
    a->in = NULL;
    CGRID_CALL(cgrid_calloc(np * 3, sizeof(double), &a->u));
    CGRID_CALL(cgrid_calloc(np, sizeof(int32_t), &a->in));
    a->ninside = 0;
    for (size_t p = 0; p < np; p++) {
      to_local(a->f, a->geom->x0 + 3 * p, a->u + 3 * p);
      int in = 1;
      for (int c = 0; c < 3; c++) in &= a->u[3 * p + c] >= 0 && a->u[3 * p + c] <= 1;
      a->in[p] = in;
      a->ninside += in;
    }
  }
  return CGRID_SUCCESS;
}

cgrid_status cgrid_ffd_build(struct cgrid_model_s *m) {
  const cgrid_backend *b = m->ctx->backend;
  for (int i = 0; i < m->nffd; i++) {
    struct cgrid_ffd_s *f = m->ffds[i];
    size_t bytes = 3 * cgrid_ffd_ncp(f) * sizeof(double);
    CGRID_CALL(cgrid_calloc(3 * cgrid_ffd_ncp(f), sizeof(double), &f->P));
    CGRID_CALL(b->buf_alloc(m->ctx, &f->dP, bytes, NULL));
    CGRID_CALL(b->buf_alloc(m->ctx, &f->dG, bytes, NULL));
  }
  for (int i = 0; i < m->nffd_assoc; i++) {
    cgrid_ffd_assoc *a = &m->ffd_assoc[i];
    cgrid_ffd_points *fp = &a->fp;
    memcpy(fp->n, a->f->n, sizeof fp->n);
    fp->basis = a->f->basis;
    memcpy(fp->degree, a->f->degree, sizeof fp->degree);
    fp->npts = a->geom->npts;
    CGRID_CALL(b->buf_alloc(m->ctx, &fp->u, fp->npts * 3 * sizeof(double), a->u));
    CGRID_CALL(b->buf_alloc(m->ctx, &fp->in, fp->npts * sizeof(int32_t), a->in));
  }
  return CGRID_SUCCESS;
}

void cgrid_ffd_free_all(struct cgrid_model_s *m) {
  const cgrid_backend *b = m->ctx->backend;
  for (int i = 0; i < m->nffd_assoc; i++) {
    free(m->ffd_assoc[i].u);
    free(m->ffd_assoc[i].in);
    b->buf_free(m->ctx, &m->ffd_assoc[i].fp.u);
    b->buf_free(m->ctx, &m->ffd_assoc[i].fp.in);
  }
  for (int i = 0; i < m->nffd; i++) {
    free(m->ffds[i]->P);
    b->buf_free(m->ctx, &m->ffds[i]->dP);
    b->buf_free(m->ctx, &m->ffds[i]->dG);
    free(m->ffds[i]);
  }
  free(m->ffds);
  free(m->ffd_assoc);
}

/* Physical displacement of control point q: R diag(L) mu_q. */
static void physical(const struct cgrid_ffd_s *f, const double *D, double *P) {
  size_t ncp = cgrid_ffd_ncp(f);
  for (size_t q = 0; q < ncp; q++) {
    double loc[3];
    for (int c = 0; c < 3; c++) loc[c] = D[f->dv0 + c * ncp + q] * f->length[c];
    for (int r = 0; r < 3; r++)
      P[3 * q + r] = f->R[3 * r] * loc[0] + f->R[3 * r + 1] * loc[1] + f->R[3 * r + 2] * loc[2];
  }
}

cgrid_status cgrid_ffd_fields(struct cgrid_model_s *m, const double *D) {
  for (int i = 0; i < m->nffd; i++) {
    physical(m->ffds[i], D, m->ffds[i]->P);
    CGRID_CALL(m->ctx->backend->buf_write(m->ctx, &m->ffds[i]->dP, m->ffds[i]->P));
  }
  return CGRID_SUCCESS;
}

cgrid_status cgrid_ffd_accumulate(struct cgrid_model_s *m, struct cgrid_geometry_s *geom,
                                  const cgrid_buf *in, cgrid_buf *out, int *applied) {
  for (int i = 0; i < m->nffd_assoc; i++) {
    cgrid_ffd_assoc *a = &m->ffd_assoc[i];
    if (a->geom != geom) continue;
    CGRID_CALL(m->ctx->backend->ffd_apply(m->ctx, &a->fp, &a->f->dP, *applied ? out : in, out));
    (*applied)++;
  }
  return CGRID_SUCCESS;
}

cgrid_status cgrid_ffd_vjp(struct cgrid_model_s *m, struct cgrid_geometry_s *geom, double *out,
                           const cgrid_buf *seed) {
  for (int i = 0; i < m->nffd_assoc; i++) {
    cgrid_ffd_assoc *a = &m->ffd_assoc[i];
    if (a->geom != geom) continue;
    struct cgrid_ffd_s *f = a->f;
    size_t ncp = cgrid_ffd_ncp(f);
    CGRID_CALL(m->ctx->backend->ffd_apply_t(m->ctx, &a->fp, seed, &f->dG));
    CGRID_CALL(m->ctx->backend->buf_read(m->ctx, &f->dG, f->P));
    for (size_t q = 0; q < ncp; q++) /* d/dmu = diag(L) R^T G */
      for (int c = 0; c < 3; c++) {
        double s = 0;
        for (int r = 0; r < 3; r++) s += f->R[3 * r + c] * f->P[3 * q + r];
        out[f->dv0 + c * ncp + q] += f->length[c] * s;
      }
  }
  return CGRID_SUCCESS;
}

cgrid_status cgrid_ffd_folding(cgrid_ffd f, const double *D, size_t ndv, size_t *nneg, double *loc,
                               double *min_det) {
  CGRID_CHECK(f && D && nneg && f->model->prepared, CGRID_ERR_STATE, "FFD is NULL or not built");
  CGRID_CHECK(ndv == (size_t)f->model->ndv, CGRID_ERR_INVALID_ARG,
              "design vector has %zu values; the model has %d", ndv, f->model->ndv);
  size_t ncp = cgrid_ffd_ncp(f);
  double *P;
  CGRID_CALL(cgrid_calloc(3 * ncp, sizeof(double), &P));
  physical(f, D, P);
  /* x(u) = origin + R diag(L) u + sum B(u) P; its Jacobian by central
   * differences of the basis (h = 1e-6), relative to det(R diag(L)) */
  double det0 = f->length[0] * f->length[1] * f->length[2], worst = INFINITY, h = 1e-6;
  size_t neg = 0;
  int ns[3] = {f->n[0] + 1, f->n[1] + 1, f->n[2] + 1};
  for (int i = 0; i < ns[0]; i++)
    for (int j = 0; j < ns[1]; j++)
      for (int k = 0; k < ns[2]; k++) {
        double u[3] = {(double)i / (ns[0] - 1), (double)j / (ns[1] - 1), (double)k / (ns[2] - 1)};
        double J[9];
        for (int a = 0; a < 3; a++) {
          double up[3] = {u[0], u[1], u[2]}, um[3] = {u[0], u[1], u[2]};
          up[a] = fmin(1, u[a] + h);
          um[a] = fmax(0, u[a] - h);
          double xp[3] = {0, 0, 0}, xm[3] = {0, 0, 0}, b[3][CGRID_FFD_MAX_CP];
          for (int side = 0; side < 2; side++) {
            double *uu = side ? um : up, *xx = side ? xm : xp;
            for (int c = 0; c < 3; c++)
              cgrid_ffd_basis1d(f->basis, f->n[c], f->degree[c], uu[c], b[c]);
            for (size_t q = 0; q < ncp; q++) {
              int qi = (int)(q / (f->n[1] * f->n[2])), qj = (int)((q / f->n[2]) % f->n[1]),
                  qk = (int)(q % f->n[2]);
              double w = b[0][qi] * b[1][qj] * b[2][qk];
              for (int r = 0; r < 3; r++) xx[r] += w * P[3 * q + r];
            }
            for (int r = 0; r < 3; r++)
              for (int c = 0; c < 3; c++) xx[r] += f->R[3 * r + c] * f->length[c] * uu[c];
          }
          for (int r = 0; r < 3; r++) J[3 * r + a] = (xp[r] - xm[r]) / (up[a] - um[a]);
        }
        double det = cgrid_det(3, J) / det0;
        if (det < worst) worst = det;
        if (det <= 0) {
          if (!neg && loc) memcpy(loc, u, sizeof u);
          neg++;
        }
      }
  free(P);
  *nneg = neg;
  if (min_det) *min_det = worst;
  return CGRID_SUCCESS;
}
