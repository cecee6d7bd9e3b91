/* The least-squares fit with the geometry's rows on several ranks: TSQR.
 * Each rank factors its own rows, J_r = Q_r R_r (LAPACK dgeqrf), and
 * turns its part of the right side into Q_r^T b_r; the small triangles
 * and their right sides go to every rank, which stacks them in rank order
 * and solves the stacked problem as cgrid_model_fit solves J: the SVD of
 * [R_0; R_1; ...] (the singular values and right singular vectors of J)
 * with the same truncation. No rank holds the whole Jacobian. */
#ifdef CGRID_HAVE_MPI
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mpi_impl.h"

/* R (n x n, upper; zero rows below a short block) and c = Q^T b of rows x n */
static cgrid_status local_qr(double *J, size_t rows, size_t n, double *b, double *R, double *c) {
  memset(R, 0, n * n * sizeof(double));
  memset(c, 0, n * sizeof(double));
  size_t k = rows < n ? rows : n;
  if (!k) return CGRID_SUCCESS;
  double *tau;
  CGRID_CALL(cgrid_calloc(k, sizeof(double), &tau));
  lapack_int il =
      LAPACKE_dgeqrf(LAPACK_ROW_MAJOR, (lapack_int)rows, (lapack_int)n, J, (lapack_int)n, tau);
  if (!il)
    il = LAPACKE_dormqr(LAPACK_ROW_MAJOR, 'L', 'T', (lapack_int)rows, 1, (lapack_int)k, J,
                        (lapack_int)n, tau, b, 1);
  free(tau);
  CGRID_CHECK(il == 0, CGRID_ERR_NOT_CONVERGED, "LAPACK QR of the local rows failed (info %d)",
              (int)il);
  for (size_t i = 0; i < k; i++) {
    for (size_t j = i; j < n; j++) R[i * n + j] = J[i * n + j];
    c[i] = b[i];
  }
  return CGRID_SUCCESS;
}

cgrid_status cgrid_par_fit(struct cgrid_model_s *m, struct cgrid_geometry_s *geom,
                           const double *target, size_t ntarget, const cgrid_fit_opts *opts,
                           double *D, size_t ndv, cgrid_fit_info *info) {
  cgrid_fit_opts o;
  if (opts)
    o = *opts;
  else
    cgrid_fit_opts_default(&o);
  cgrid_status st = CGRID_SUCCESS;
  if (!m->built || !geom || geom->model != m || !D || ndv != (size_t)m->ndv ||
      ntarget != geom->npts * geom->dim)
    st = CGRID_ERR(CGRID_ERR_INVALID_ARG,
                   "fit needs a built model, one of its geometries, its target (npts x dim "
                   "values) and a design vector of %d values",
                   m->ndv);
  else if (o.bounds || o.curve)
    st = CGRID_ERR(CGRID_ERR_INVALID_ARG,
                   "a fit with bounds or to a curve runs on one rank (the rows are spread over "
                   "%d)",
                   cgrid_par_size(m));
  else if (!(o.tikhonov >= 0 && isfinite(o.tikhonov)) ||
           !(o.rcond == CGRID_FIT_RCOND_AUTO || (o.rcond >= 0 && o.rcond < 1)))
    st = CGRID_ERR(CGRID_ERR_INVALID_ARG, "Tikhonov weight must be >= 0 and rcond in [0, 1)");
  size_t bad;
  if (!st && !cgrid_all_finite(target, ntarget, &bad))
    st = CGRID_ERR(CGRID_ERR_NOT_FINITE, "target point %zu of '%s' is not finite", bad / geom->dim,
                   geom->name);
  const size_t rows = ntarget, n = ndv, P = (size_t)cgrid_par_size(m);
  /* local: J (then its QR), b = target - x0, and the stacked [R | c] of every rank */
  double *J = NULL, *b = NULL, *Rc = NULL, *all = NULL, *S = NULL, *VT = NULL, *w = NULL;
  if (!st) st = cgrid_calloc(rows * n + 1, sizeof(double), &J);
  if (!st) st = cgrid_model_jacobian(m, geom, J, rows * n);
  if (!st) st = cgrid_calloc(rows + 1, sizeof(double), &b);
  if (!st) st = cgrid_calloc(n * (n + 1) + 1, sizeof(double), &Rc);
  if (!st) st = cgrid_calloc(P * n * (n + 1) + 1, sizeof(double), &all);
  if (!st) st = cgrid_calloc(n + 1, sizeof(double), &S);
  if (!st) st = cgrid_calloc(n * n + 1, sizeof(double), &VT);
  if (!st) st = cgrid_calloc(P * n + 1, sizeof(double), &w);
  double sums[3] = {0, 0, (double)geom->npts}, scale = 0; /* |b|^2, |J D - b|^2, points */
  for (size_t p = 0; p < geom->npts && !st; p++) {
    double d2 = 0;
    for (int c = 0; c < geom->dim; c++) {
      size_t i = p * geom->dim + c;
      b[i] = target[i] - geom->x0[i];
      d2 += b[i] * b[i];
    }
    sums[0] += d2;
    scale = fmax(scale, sqrt(d2));
  }
  double *bq = NULL; /* b, kept for the residual (the QR overwrites its copy) */
  if (!st) st = cgrid_calloc(rows + 1, sizeof(double), &bq);
  double *J0 = NULL; /* J, kept for the residual */
  if (!st) st = cgrid_calloc(rows * n + 1, sizeof(double), &J0);
  if (!st) {
    memcpy(bq, b, rows * sizeof(double));
    memcpy(J0, J, rows * n * sizeof(double));
    st = local_qr(J, rows, n, bq, Rc, Rc + n * n);
  }
  /* every rank's n x n triangle and n right sides, summed into place in
   * rank order (each slot has one rank's values, the rest zeros) */
  for (size_t q = 0; q < n * (n + 1) && all; q++) all[cgrid_par_rank(m) * n * (n + 1) + q] = Rc[q];
  st = cgrid_par_sum(m, st, all, P * n * (n + 1));
  size_t total_rows = rows;
  if (!st) st = cgrid_par_sum_sizes(m, st, &total_rows, 1);
  if (st) goto done;
  /* stacked: A (P n x n) and c (P n), from the slots */
  const size_t sr = P * n;
  double *A = all, *c = w;
  double *tmp;
  CGRID_TRY(st, cgrid_calloc(sr * n + 1, sizeof(double), &tmp), done);
  for (size_t r = 0; r < P; r++)
    for (size_t i = 0; i < n; i++) {
      memcpy(tmp + (r * n + i) * n, all + r * n * (n + 1) + i * n, n * sizeof(double));
      c[r * n + i] = all[r * n * (n + 1) + n * n + i];
    }
  memcpy(A, tmp, sr * n * sizeof(double));
  free(tmp);
  double *superb;
  CGRID_TRY(st, cgrid_calloc(n + 1, sizeof(double), &superb), done);
  lapack_int il = n ? LAPACKE_dgesvd(LAPACK_ROW_MAJOR, 'O', 'A', (lapack_int)sr, (lapack_int)n, A,
                                     (lapack_int)n, S, NULL, 1, VT, (lapack_int)n, superb)
                    : 0;
  free(superb);
  if (il != 0) {
    st = CGRID_ERR(CGRID_ERR_NOT_CONVERGED, "LAPACK dgesvd failed (info %d)", (int)il);
    goto done;
  }
  const size_t k = total_rows < n ? total_rows : n;
  double rcond;
  int kept = cgrid_fit_kept(k, S, &o, &rcond);
  memset(D, 0, n * sizeof(double)); /* D = sum_i v_i f_i u_i^T c */
  for (int i = 0; i < kept; i++) {
    double ci = 0;
    for (size_t r = 0; r < sr; r++) ci += A[r * n + i] * c[r];
    ci *= S[i] / (S[i] * S[i] + o.tikhonov);
    for (size_t j = 0; j < n; j++) D[j] += ci * VT[(size_t)i * n + j];
  }
  for (size_t r = 0; r < rows; r++) { /* the residual of this rank's rows */
    double jd = 0;
    for (size_t j = 0; j < n; j++) jd += J0[r * n + j] * D[j];
    sums[1] += pow(jd - b[r], 2);
  }
  st = cgrid_par_sum(m, st, sums, 3);
  if (!st && info) {
    memset(info, 0, sizeof *info);
    double dd = 0, dmax = 0;
    for (size_t j = 0; j < n; j++) {
      dd += D[j] * D[j];
      dmax = fmax(dmax, fabs(D[j]));
    }
    info->obj0 = 0.5 * sums[0];
    info->obj = 0.5 * sums[1] + 0.5 * o.tikhonov * dd;
    info->rms0 = sqrt(sums[0] / sums[2]);
    info->rms = sqrt(sums[1] / sums[2]);
    info->max_abs_d = dmax;
    info->target_scale = scale;                              /* this rank's points */
    st = cgrid_fit_spectrum(k, n, S, VT, rcond, kept, info); /* as cgrid_model_fit reports */
  }
done:
  free(J);
  free(J0);
  free(b);
  free(bq);
  free(Rc);
  free(all);
  free(S);
  free(VT);
  free(w);
  return st;
}
#else
typedef int cgrid_mpi_fit_unused; /* ISO C: no empty translation unit */
#endif
