/* Inverse design: the least-squares design vector for target coordinates.
 * The deformation is exactly linear, x(D) = x0 + J D, so the problem is a
 * linear least-squares one, solved from the SVD of J (LAPACK dgesvd): a
 * truncated or Tikhonov-filtered pseudo-inverse without bounds; with bounds,
 * NLopt's L-BFGS on the quadratic built from J^T J. The SVD also gives the
 * reported rank, condition and null space. */
#include <lapacke.h>
#include <math.h>
#include <nlopt.h>
#include <stdlib.h>
#include <string.h>

#include "model_impl.h"
#include "mpi_impl.h"

void cgrid_fit_opts_default(cgrid_fit_opts *o) {
  memset(o, 0, sizeof *o);
  o->rcond = CGRID_FIT_RCOND_AUTO;
  o->max_iters = 2000;
  o->tol = 1e-14;
}

typedef struct {
  int n;
  const double *H, *g; /* objective 1/2 D'HD - g'D + c */
  double c;
} quad;

static double quad_obj(unsigned n, const double *x, double *grad, void *data) {
  const quad *q = data;
  double f = q->c;
  for (unsigned i = 0; i < n; i++) {
    double hx = 0;
    for (unsigned j = 0; j < n; j++) hx += q->H[i * n + j] * x[j];
    f += 0.5 * x[i] * hx - q->g[i] * x[i];
    if (grad) grad[i] = hx - q->g[i];
  }
  return f;
}

/* The spectral part of info from the SVD (S descending, k = min(rows, n) of
 * them, VT n x n); the null-space rows of VT are overwritten. */
cgrid_status cgrid_fit_spectrum(size_t k, size_t n, const double *S, double *VT, double rcond,
                                int kept, cgrid_fit_info *info) {
  const double smax = k ? S[0] : 0.0;
  int rank = 0;
  while ((size_t)rank < k && S[rank] > CGRID_FIT_EPS_RANK * smax) rank++;
  info->rank = rank;
  info->kept = kept;
  info->rcond_used = rcond;
  info->sigma_max = smax;
  info->sigma_min = k == n && k ? S[k - 1] : 0.0;
  info->sigma_kept = kept ? S[kept - 1] : 0.0;
  info->cond = info->sigma_min > 0 ? smax / info->sigma_min : INFINITY;
  info->cond_kept = info->sigma_kept > 0 ? smax / info->sigma_kept : INFINITY;
  info->nnull = (int)n - rank;
  memset(info->null_dv, 0, sizeof info->null_dv);
  if (info->nnull == 0) return CGRID_SUCCESS;
  /* pivoted QR of the null-space basis (rows rank..n-1 of V^T): its first
   * pivots are the variables whose removal leaves no null direction */
  const size_t nn = n - (size_t)rank;
  lapack_int *jpvt = NULL;
  double *tau = NULL;
  cgrid_status st = cgrid_calloc(n, sizeof(lapack_int), &jpvt);
  if (!st) st = cgrid_calloc(nn, sizeof(double), &tau);
  if (!st) {
    lapack_int il = LAPACKE_dgeqp3(LAPACK_ROW_MAJOR, (lapack_int)nn, (lapack_int)n,
                                   VT + (size_t)rank * n, (lapack_int)n, jpvt, tau);
    if (il != 0) st = CGRID_ERR(CGRID_ERR_NOT_CONVERGED, "LAPACK dgeqp3 failed (info %d)", (int)il);
  }
  for (size_t i = 0; !st && i < nn && i < CGRID_FIT_NULL_LIST; i++)
    info->null_dv[i] = (int)jpvt[i] - 1;
  free(jpvt);
  free(tau);
  return st;
}

/* How many singular values the unbounded solve keeps: those above
 * *rcond * sigma_max, *rcond = max(rcond, CGRID_FIT_EPS_RANK) where rcond by
 * default is CGRID_FIT_RCOND without Tikhonov and 0 with it (the weight damps
 * small singular values itself) or with bounds (L-BFGS sees the whole
 * quadratic). */
int cgrid_fit_kept(size_t k, const double *S, const cgrid_fit_opts *o, double *rcond) {
  double r = o->rcond != CGRID_FIT_RCOND_AUTO ? o->rcond : o->tikhonov > 0 ? 0.0 : CGRID_FIT_RCOND;
  *rcond = fmax(o->bounds ? 0.0 : r, CGRID_FIT_EPS_RANK);
  int kept = 0;
  while ((size_t)kept < k && S[kept] > *rcond * S[0]) kept++;
  return kept;
}

/* Arguments and options of a fit: *o is opts_in or the defaults. */
static cgrid_status fit_check(cgrid_model m, cgrid_geometry geom, const double *target,
                              size_t ntarget, const cgrid_fit_opts *opts_in, double *D, size_t ndv,
                              cgrid_fit_opts *o) {
  CGRID_CHECK(m && m->built, CGRID_ERR_STATE, "model is not built");
  CGRID_CHECK(geom && target && D && ndv == (size_t)m->ndv, CGRID_ERR_INVALID_ARG,
              "fit needs a geometry, its target and a design vector of %d values", m->ndv);
  CGRID_CHECK(ntarget == geom->npts * geom->dim, CGRID_ERR_INVALID_ARG,
              "target of '%s' has %zu values; %zu points x %d needed", geom->name, ntarget,
              geom->npts, geom->dim);
  size_t bad;
  CGRID_CHECK(cgrid_all_finite(target, ntarget, &bad), CGRID_ERR_NOT_FINITE,
              "target point %zu of '%s' is not finite", bad / geom->dim, geom->name);
  if (opts_in)
    *o = *opts_in;
  else
    cgrid_fit_opts_default(o);
  CGRID_CHECK(o->tikhonov >= 0 && isfinite(o->tikhonov), CGRID_ERR_INVALID_ARG,
              "Tikhonov weight must be >= 0, got %g", o->tikhonov);
  CGRID_CHECK(o->rcond == CGRID_FIT_RCOND_AUTO || (o->rcond >= 0 && o->rcond < 1),
              CGRID_ERR_INVALID_ARG, "rcond must be in [0, 1) (or CGRID_FIT_RCOND_AUTO), got %g",
              o->rcond);
  return CGRID_SUCCESS;
}

/* The least-squares problem of one fit: J (rows x n), r = target - x0 in b,
 * the normal equations H = J^T J + tikhonov I and g = J^T b, the SVD of J
 * (U in A's first k columns, S, V^T) and a gradient's room w. */
typedef struct {
  size_t rows, n, k;
  double *J, *A, *b, *H, *g, *S, *VT, *w;
  double rr, scale; /* |r|^2, the largest point distance of r */
} fit_problem;

static void fit_problem_free(fit_problem *P) {
  free(P->J);
  free(P->A);
  free(P->b);
  free(P->H);
  free(P->g);
  free(P->S);
  free(P->VT);
  free(P->w);
}

static cgrid_status fit_problem_alloc(cgrid_model m, cgrid_geometry geom, size_t rows, size_t n,
                                      fit_problem *P) {
  memset(P, 0, sizeof *P);
  P->rows = rows;
  P->n = n;
  P->k = rows < n ? rows : n;
  cgrid_status st = cgrid_calloc(rows * n + 1, sizeof(double), &P->J);
  if (!st) st = cgrid_model_jacobian(m, geom, P->J, rows * n);
  if (!st) st = cgrid_calloc(rows * n + 1, sizeof(double), &P->A);
  if (!st) st = cgrid_calloc(rows + 1, sizeof(double), &P->b);
  if (!st) st = cgrid_calloc(n * n + 1, sizeof(double), &P->H);
  if (!st) st = cgrid_calloc(n + 1, sizeof(double), &P->g);
  if (!st) st = cgrid_calloc(n + 1, sizeof(double), &P->S);
  if (!st) st = cgrid_calloc(n * n + 1, sizeof(double), &P->VT);
  if (!st) st = cgrid_calloc(n + 1, sizeof(double), &P->w);
  return st;
}

/* b = target - x0 with its norm and largest point distance, then H and g. */
static void fit_normal_equations(cgrid_geometry geom, const double *target, double tikhonov,
                                 fit_problem *P) {
  const size_t rows = P->rows, n = P->n;
  const double *J = P->J;
  double *b = P->b, rr = 0, scale = 0;
  for (size_t p = 0; p < geom->npts; p++) {
    double d2 = 0;
    for (int c = 0; c < geom->dim; c++) {
      size_t i = p * geom->dim + c;
      b[i] = target[i] - geom->x0[i];
      d2 += b[i] * b[i];
    }
    rr += d2;
    scale = fmax(scale, sqrt(d2));
  }
  P->rr = rr;
  P->scale = scale;
  for (size_t i = 0; i < n; i++)
    for (size_t j = 0; j < n; j++) {
      double h = 0;
      for (size_t r = 0; r < rows; r++) h += J[r * n + i] * J[r * n + j];
      P->H[i * n + j] = h + (i == j ? tikhonov : 0.0);
    }
  for (size_t i = 0; i < n; i++) {
    double s = 0;
    for (size_t r = 0; r < rows; r++) s += J[r * n + i] * b[r];
    P->g[i] = s;
  }
}

/* J = U S V^T: U overwrites A (its first k columns), V^T is n x n. */
static cgrid_status fit_svd(fit_problem *P) {
  const size_t rows = P->rows, n = P->n;
  memcpy(P->A, P->J, rows * n * sizeof(double));
  lapack_int il =
      P->k ? LAPACKE_dgesvd(LAPACK_ROW_MAJOR, 'O', 'A', (lapack_int)rows, (lapack_int)n, P->A,
                            (lapack_int)n, P->S, NULL, 1, P->VT, (lapack_int)n, P->w)
           : 0;
  CGRID_CHECK(il == 0, CGRID_ERR_NOT_CONVERGED, "LAPACK dgesvd failed (info %d)", (int)il);
  return CGRID_SUCCESS;
}

/* Without bounds: D = sum_i v_i f_i u_i^T b, f_i = sigma_i / (sigma_i^2 +
 * lambda), over the kept singular values. */
static void fit_unbounded(const fit_problem *P, int kept, double tikhonov, double *D) {
  const size_t rows = P->rows, n = P->n;
  memset(D, 0, n * sizeof(double));
  for (int i = 0; i < kept; i++) {
    double c = 0;
    for (size_t r = 0; r < rows; r++) c += P->A[r * n + i] * P->b[r];
    c *= P->S[i] / (P->S[i] * P->S[i] + tikhonov);
    for (size_t j = 0; j < n; j++) D[j] += c * P->VT[(size_t)i * n + j];
  }
}

/* With bounds: L-BFGS on the quadratic q from a feasible start. */
static cgrid_status fit_bounded(cgrid_model m, quad *q, const cgrid_fit_opts *o, double *D,
                                int *iters) {
  const size_t n = (size_t)q->n;
  nlopt_opt opt = nlopt_create(NLOPT_LD_LBFGS, (unsigned)n);
  CGRID_CHECK(opt, CGRID_ERR_OUT_OF_MEMORY, "nlopt_create");
  nlopt_set_lower_bounds(opt, m->dv_lo);
  nlopt_set_upper_bounds(opt, m->dv_hi);
  nlopt_set_min_objective(opt, quad_obj, q);
  nlopt_set_ftol_rel(opt, o->tol);
  nlopt_set_xtol_rel(opt, o->tol);
  nlopt_set_maxeval(opt, o->max_iters);
  for (size_t i = 0; i < n; i++) /* a feasible start */
    D[i] = fmin(fmax(0.0, m->dv_lo[i]), m->dv_hi[i]);
  double fmin_;
  nlopt_result r = nlopt_optimize(opt, D, &fmin_);
  *iters = nlopt_get_numevals(opt);
  nlopt_destroy(opt);
  CGRID_CHECK(r >= 0, CGRID_ERR_NOT_CONVERGED, "NLopt L-BFGS failed (result %d)", (int)r);
  return CGRID_SUCCESS;
}

/* What the fit reached: objective and residual before and after, the
 * projected gradient, then the spectrum (fit_spectrum). */
static cgrid_status fit_report(cgrid_model m, cgrid_geometry geom, const double *target,
                               fit_problem *P, quad *q, const cgrid_fit_opts *o, const double *D,
                               int iters, double rcond, int kept, cgrid_fit_info *info) {
  const size_t rows = P->rows, n = P->n;
  const double *J = P->J;
  double *w = P->w, gs = 0, dmax = 0;
  info->obj0 = 0.5 * P->rr;
  quad_obj((unsigned)n, D, w, q);  /* w: the gradient now */
  for (size_t i = 0; i < n; i++) { /* projected: zero where a bound is active outward */
    double gi = w[i];
    if ((D[i] <= m->dv_lo[i] && gi > 0) || (D[i] >= m->dv_hi[i] && gi < 0)) gi = 0;
    gs += gi * gi;
    dmax = fmax(dmax, fabs(D[i]));
  }
  info->rms_grad = n ? sqrt(gs / n) : 0;
  double res = 0;
  for (size_t r = 0; r < rows; r++) {
    double jd = 0;
    for (size_t j = 0; j < n; j++) jd += J[r * n + j] * D[j];
    res += pow(geom->x0[r] + jd - target[r], 2);
  }
  double dd = 0;
  for (size_t j = 0; j < n; j++) dd += D[j] * D[j];
  info->obj = 0.5 * res + 0.5 * o->tikhonov * dd; /* from the residual: no cancellation */
  info->rms0 = sqrt(P->rr / geom->npts);
  info->rms = sqrt(res / geom->npts);
  info->iterations = iters;
  info->max_abs_d = dmax;
  info->target_scale = P->scale;
  return cgrid_fit_spectrum(P->k, n, P->S, P->VT, rcond, kept, info);
}

static cgrid_status fit_points(cgrid_model m, cgrid_geometry geom, const double *target,
                               size_t ntarget, const cgrid_fit_opts *opts_in, double *D, size_t ndv,
                               cgrid_fit_info *info) {
  cgrid_fit_opts o;
  CGRID_CALL(fit_check(m, geom, target, ntarget, opts_in, D, ndv, &o));
  fit_problem P;
  cgrid_status st = fit_problem_alloc(m, geom, ntarget, ndv, &P);
  if (!st) {
    fit_normal_equations(geom, target, o.tikhonov, &P);
    st = fit_svd(&P);
  }
  double rcond = 0;
  int kept = 0, iters = 0;
  quad q = {(int)P.n, P.H, P.g, 0.5 * P.rr};
  if (!st) kept = cgrid_fit_kept(P.k, P.S, &o, &rcond);
  if (!st && !o.bounds) fit_unbounded(&P, kept, o.tikhonov, D);
  if (!st && o.bounds) st = fit_bounded(m, &q, &o, D, &iters);
  if (!st && info) st = fit_report(m, geom, target, &P, &q, &o, D, iters, rcond, kept, info);
  fit_problem_free(&P);
  return st;
}

/* Closest point to p on the target: a polyline in 2-D, the nearest point in
 * 3-D. */
static void closest(int dim, const double *t, size_t nt, const double *p, double *out) {
  double best = INFINITY;
  for (size_t i = 0; i < nt; i++) {
    double d = 0;
    for (int c = 0; c < dim; c++) d += pow(t[i * dim + c] - p[c], 2);
    if (d < best) {
      best = d;
      memcpy(out, t + i * dim, dim * sizeof(double));
    }
    if (dim == 2 && i + 1 < nt) { /* the segment to the next point */
      const double *a = t + 2 * i, *b = t + 2 * i + 2;
      double ex = b[0] - a[0], ey = b[1] - a[1], l2 = ex * ex + ey * ey;
      if (l2 <= 0) continue;
      double s = ((p[0] - a[0]) * ex + (p[1] - a[1]) * ey) / l2;
      if (s <= 0 || s >= 1) continue;
      double q[2] = {a[0] + s * ex, a[1] + s * ey};
      double dq = (q[0] - p[0]) * (q[0] - p[0]) + (q[1] - p[1]) * (q[1] - p[1]);
      if (dq < best) {
        best = dq;
        memcpy(out, q, sizeof q);
      }
    }
  }
}

cgrid_status cgrid_model_fit(cgrid_model m, cgrid_geometry geom, const double *target,
                             size_t ntarget, const cgrid_fit_opts *opts, double *D, size_t ndv,
                             cgrid_fit_info *info) {
  if (m && cgrid_par_size(m) > 1) /* rows on several ranks: host/mpi/mpi_fit.c */
    return cgrid_par_fit(m, geom, target, ntarget, opts, D, ndv, info);
  if (!opts || !opts->curve) return fit_points(m, geom, target, ntarget, opts, D, ndv, info);
  CGRID_CHECK(m && m->built && geom && target && D && ndv == (size_t)m->ndv, CGRID_ERR_INVALID_ARG,
              "fit needs a built model, a geometry, a target and %d values", m ? m->ndv : 0);
  const int dim = geom->dim;
  CGRID_CHECK(ntarget >= (size_t)dim && ntarget % dim == 0, CGRID_ERR_INVALID_ARG,
              "curve target has %zu values, not a whole number of %d-D points", ntarget, dim);
  size_t nt = ntarget / dim, rows = geom->npts * dim;
  double *proj, *x;
  CGRID_CALL(cgrid_calloc(rows, sizeof(double), &proj));
  cgrid_status st = cgrid_calloc(rows, sizeof(double), &x);
  memset(D, 0, ndv * sizeof(double));
  cgrid_fit_info fi;
  memset(&fi, 0, sizeof fi);
  double first = -1, scale0 = 0;
  for (int round = 0; round < 50 && !st; round++) {
    /* the current shape, its closest points on the curve, and a fit to them */
    if (round == 0)
      memcpy(x, geom->x0, rows * sizeof(double));
    else {
      st = cgrid_model_deform(m, D, ndv);
      if (!st) memcpy(x, geom->x, rows * sizeof(double));
    }
    for (size_t p = 0; p < geom->npts && !st; p++)
      closest(dim, target, nt, x + p * dim, proj + p * dim);
    double dist = 0;
    for (size_t r = 0; r < rows; r++) dist += pow(x[r] - proj[r], 2);
    if (first < 0) first = dist;
    double Dold[4096];
    int small = ndv <= 4096;
    if (small) memcpy(Dold, D, ndv * sizeof(double));
    if (!st) st = fit_points(m, geom, proj, rows, opts, D, ndv, &fi);
    if (round == 0) scale0 = fi.target_scale; /* x0 to the curve */
    double change = 0, scale = 0;
    for (size_t k = 0; small && k < ndv; k++) {
      change = fmax(change, fabs(D[k] - Dold[k]));
      scale = fmax(scale, fabs(D[k]));
    }
    fi.iterations = round + 1;
    if (small && change <= 1e-12 * fmax(scale, 1e-300)) break;
  }
  if (!st && info) { /* distances to the curve at the end */
    st = cgrid_model_deform(m, D, ndv);
    double dist = 0;
    for (size_t p = 0; p < geom->npts && !st; p++) {
      double q[3];
      closest(dim, target, nt, geom->x + p * dim, q);
      for (int c = 0; c < dim; c++) dist += pow(geom->x[p * dim + c] - q[c], 2);
    }
    *info = fi;
    info->obj0 = 0.5 * first;
    info->obj = 0.5 * dist;
    info->rms0 = sqrt(first / geom->npts);
    info->rms = sqrt(dist / geom->npts);
    info->target_scale = scale0;
  }
  free(proj);
  free(x);
  return st;
}
