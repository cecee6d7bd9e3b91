/* Inverse design by least squares: a known design vector is recovered from
 * the geometry it produced; the paper's Fig. 4/5 set-up (NACA 0012, 201x81
 * grid, 32+32 vertical DVs, the lower surface perturbed by a fixed random
 * field, the upper surface held by internal boundary conditions) fits with a
 * reported residual and an untouched upper surface; there and on the 21x11
 * control grid the default (truncated) answer is a usable design vector where
 * the unregularized one is not; rank, condition and null space are reported and
 * checked against an SVD of the Jacobian here; bounds are kept. */
#include <lapacke.h>

#include "model_fixtures.h"

/* The Fig. 4/5 target: the airfoil af with its lower surface (points
 * 101..199) moved by a random but fixed field, six random sine modes in x plus
 * a little white noise (which no smooth parameterization fits). */
static void fig4_target(const double *af, double *target) {
  memcpy(target, af, 402 * sizeof(double));
  unsigned long long seed = 4;
  double amp[6];
  for (int k = 0; k < 6; k++) amp[k] = 0.004 * (t_rand(&seed) - 0.5) / (k + 1);
  for (int p = 101; p < 200; p++) {
    double xx = af[2 * p], dy = 0.0002 * (t_rand(&seed) - 0.5);
    for (int k = 0; k < 6; k++) dy += amp[k] * sin((k + 1) * M_PI * xx);
    target[2 * p + 1] += dy;
  }
}

static double max_abs(const double *a, int n) {
  double m = 0;
  for (int i = 0; i < n; i++) m = fmax(m, fabs(a[i]));
  return m;
}

/* Singular values (descending) of the rows x n matrix made of the columns of
 * J (rows x ndv) not in drop[0..ndrop-1]; returns n. */
static int svd_columns(const double *J, int rows, int ndv, const int *drop, int ndrop, double *S) {
  double *A = calloc((size_t)rows * ndv, sizeof(double)), sup[256];
  int n = 0;
  for (int k = 0; k < ndv; k++) {
    int skip = 0;
    for (int i = 0; i < ndrop; i++) skip |= drop[i] == k;
    if (skip) continue;
    for (int r = 0; r < rows; r++) A[(size_t)r * (ndv - ndrop) + n] = J[(size_t)r * ndv + k];
    n++;
  }
  lapack_int il =
      LAPACKE_dgesvd(LAPACK_ROW_MAJOR, 'N', 'N', rows, n, A, ndv - ndrop, S, NULL, 1, NULL, 1, sup);
  T_CHECK(il == 0, "dgesvd info %d", (int)il);
  free(A);
  return n;
}

static int count_above(const double *S, int n, double rel) {
  int r = 0;
  while (r < n && S[r] > rel * S[0]) r++;
  return r;
}

/* 21x11 grid, nvar stations on each of the lower and upper faces, the upper
 * surface held (Fig. 5) or in the cost function (Fig. 4). The default answer
 * fits within 10 % of the unregularized RMS with max |D| below 100 times the
 * target's largest point displacement max_p |target_p - x0_p|; the
 * unregularized answer (rcond 0) is far above that, or this case would show
 * nothing. Rank and the kept singular values match an SVD done here. */
static void test_default_usable(cgrid_context ctx, int nvar, int held) {
  cgrid_geometry geom;
  cgrid_model m = fx_airfoil(ctx, nvar, NULL, &geom);
  double af[402], target[402];
  T_OK(cgrid_naca4("0012", 201, af));
  int64_t upper[101];
  for (int i = 0; i <= 100; i++) upper[i] = i;
  if (held) T_OK(cgrid_model_fix_points(m, geom, 101, upper));
  cgrid_solve_opts so;
  cgrid_solve_opts_default(&so);
  so.rtol = 1e-10;
  T_OK(cgrid_model_set_solve_opts(m, &so));
  T_OK(cgrid_model_build(m));
  const int n = 2 * nvar;
  fig4_target(af, target);
  double scale = 0;
  for (int p = 0; p < 201; p++)
    scale = fmax(scale, hypot(target[2 * p] - af[2 * p], target[2 * p + 1] - af[2 * p + 1]));
  double D[64], Du[64];
  cgrid_fit_opts o;
  cgrid_fit_opts_default(&o);
  cgrid_fit_info in, iu;
  T_OK(cgrid_model_fit(m, geom, target, 402, &o, D, n, &in));
  o.rcond = 0;
  T_OK(cgrid_model_fit(m, geom, target, 402, &o, Du, n, &iu));
  const char *what = held ? "Fig. 5 (upper surface held)" : "Fig. 4 (upper surface in the cost)";
  printf(
      "%s, 21x11, %d+%d DVs: rank %d, %d kept, condition %.3e (kept %.3e); RMS %.4e -> "
      "%.4e (unregularized %.4e); max|D| %.3e (unregularized %.3e), target scale %.3e\n",
      what, nvar, nvar, in.rank, in.kept, in.cond, in.cond_kept, in.rms0, in.rms, iu.rms,
      max_abs(D, n), max_abs(Du, n), scale);
  T_CHECK(in.rms <= 1.10 * iu.rms,
          "%s: default RMS %.4e, more than 10 %% above the "
          "unregularized %.4e",
          what, in.rms, iu.rms);
  T_CHECK(max_abs(D, n) < 100 * scale, "%s: default max|D| %.3e >= 100 x target scale %.3e", what,
          max_abs(D, n), scale);
  T_CHECK(max_abs(Du, n) > 100 * scale,
          "%s: the unregularized max|D| %.3e is below 100 x %.3e: "
          "the case does not show the problem",
          what, max_abs(Du, n), scale);
  T_CHECK(in.max_abs_d == max_abs(D, n) && t_close(in.target_scale, scale, 1e-14, 0),
          "%s: info max|D| %.17g (%.17g), scale %.17g (%.17g)", what, in.max_abs_d, max_abs(D, n),
          in.target_scale, scale);
  /* the reported spectrum against an SVD of the Jacobian done here */
  double *J = calloc((size_t)402 * n, sizeof(double)), S[64];
  T_OK(cgrid_model_jacobian(m, geom, J, (size_t)402 * n));
  svd_columns(J, 402, n, NULL, 0, S);
  int rank = count_above(S, n, CGRID_FIT_EPS_RANK);
  T_CHECK(in.rank == rank && iu.rank == rank && in.nnull == n - rank,
          "%s: rank %d (unregularized %d, nnull %d), SVD here %d", what, in.rank, iu.rank, in.nnull,
          rank);
  T_CHECK(in.kept >= 1 && in.kept <= rank && iu.kept == rank &&
              t_close(in.sigma_max, S[0], 1e-10, 0) &&
              t_close(in.sigma_kept, S[in.kept - 1], 1e-8, 0) &&
              t_close(in.cond_kept, S[0] / S[in.kept - 1], 1e-8, 0) &&
              (rank < n ? in.cond > 1 / CGRID_FIT_EPS_RANK
                        : t_close(in.cond, S[0] / S[n - 1], 1e-8, 0)),
          "%s: kept %d of %d, sigma_max %.6e (%.6e), sigma_kept %.6e, cond_kept %.6e, cond %.3e "
          "(%.3e)",
          what, in.kept, rank, in.sigma_max, S[0], in.sigma_kept, in.cond_kept, in.cond,
          S[0] / S[n - 1]);
  free(J);
  cgrid_model_destroy(&m);
}

static void test_recover(cgrid_context ctx) {
  cgrid_geometry geom;
  cgrid_model m = fx_airfoil(ctx, 8, NULL, &geom);
  T_OK(cgrid_model_build(m));
  double Dstar[16], D[16], target[402];
  unsigned long long seed = 31;
  for (int k = 0; k < 16; k++) Dstar[k] = 0.04 * (t_rand(&seed) - 0.5);
  T_OK(cgrid_model_deform(m, Dstar, 16));
  const double *x;
  T_OK(cgrid_geometry_coords(geom, 1, &x, NULL));
  memcpy(target, x, sizeof target);
  cgrid_fit_info info;
  T_OK(cgrid_model_fit(m, geom, target, 402, NULL, D, 16, &info));
  double err = 0, sc = 0;
  for (int k = 0; k < 16; k++) {
    err = fmax(err, fabs(D[k] - Dstar[k]));
    sc = fmax(sc, fabs(Dstar[k]));
  }
  T_CHECK(err <= 1e-8 * sc, "recovered design vector is off by %.3e (scale %.3e)", err, sc);
  T_CHECK(info.rms <= 1e-12 && info.rms0 > 1e-3, "recovery residual %.3e (before %.3e)", info.rms,
          info.rms0);
  cgrid_model_destroy(&m);
}

static void test_fig4(cgrid_context ctx) {
  cgrid_geometry geom;
  cgrid_model m = fx_airfoil_grid(ctx, 201, 81, 32, NULL, &geom);
  double af[402];
  T_OK(cgrid_naca4("0012", 201, af)); /* the fixture's airfoil */
  int64_t upper[101];
  for (int i = 0; i <= 100; i++) upper[i] = i; /* trailing edge -> upper surface -> leading edge */
  T_OK(cgrid_model_fix_points(m, geom, 101, upper));
  cgrid_solve_opts o;
  cgrid_solve_opts_default(&o);
  o.rtol = 1e-10;
  T_OK(cgrid_model_set_solve_opts(m, &o));
  T_OK(cgrid_model_build(m));
  int ndv;
  T_OK(cgrid_model_num_dvs(m, &ndv));
  T_CHECK(ndv == 64, "Fig. 4 case has %d design variables, expected 64", ndv);
  double target[402], D[64], Du[64];
  fig4_target(af, target);
  double scale = 0;
  for (int p = 101; p < 200; p++) /* max point displacement: only y moves */
    scale = fmax(scale, fabs(target[2 * p + 1] - af[2 * p + 1]));
  cgrid_fit_opts fo;
  cgrid_fit_opts_default(&fo);
  cgrid_fit_info info, iu;
  T_OK(cgrid_model_fit(m, geom, target, 402, &fo, D, 64, &info));
  fo.rcond = 0;
  T_OK(cgrid_model_fit(m, geom, target, 402, &fo, Du, 64, &iu));
  T_OK(cgrid_model_deform(m, D, 64));
  const double *x;
  T_OK(cgrid_geometry_coords(geom, 1, &x, NULL));
  T_CHECK(!memcmp(x, af, 101 * 2 * sizeof(double)), "the held upper surface moved");
  T_CHECK(info.rms < 0.3 * info.rms0, "fit did not reduce the residual enough: %.4e -> %.4e",
          info.rms0, info.rms);
  /* the unregularized answer is the exact least-squares one (stationary) but
   * buys its last 16 % of RMS, the white noise, with D of 1e8 times the
   * displacements; the default gives that up for max|D| below 100 times */
  T_CHECK(iu.rms_grad < 1e-8 && iu.rms <= info.rms,
          "unregularized fit: RMS gradient %.2e, "
          "RMS %.4e (default %.4e)",
          iu.rms_grad, iu.rms, info.rms);
  T_CHECK(info.max_abs_d < 100 * scale && info.rms <= 1.20 * iu.rms,
          "default fit: max|D| %.3e (100 x scale %.3e), RMS %.4e (unregularized %.4e, 20 %% "
          "allowed)",
          info.max_abs_d, 100 * scale, info.rms, iu.rms);
  printf(
      "Fig. 4/5 case (201x81, 64 DVs, upper surface held): RMS distance %.4e -> %.4e "
      "(unregularized %.4e), rank %d, %d kept, condition %.3e (kept %.3e), max|D| %.3e "
      "(unregularized %.3e), target scale %.3e\n",
      info.rms0, info.rms, iu.rms, info.rank, info.kept, info.cond, info.cond_kept, info.max_abs_d,
      iu.max_abs_d, scale);
  cgrid_model_destroy(&m);
}

/* 23 stations on each of two 21-node faces: more variables than the faces'
 * 19 free nodes can tell apart, so J has rank 32 of 46. The 14 variables
 * reported as spanning the null space are distinct, and the other 32 columns
 * of J have full rank (an SVD here): fixing the listed ones removes every null
 * direction. */
static void test_rank_deficient(cgrid_context ctx) {
  cgrid_geometry geom;
  cgrid_model m = fx_airfoil(ctx, 23, NULL, &geom);
  T_OK(cgrid_model_build(m));
  double af[402], target[402], D[46];
  T_OK(cgrid_naca4("0012", 201, af));
  fig4_target(af, target);
  cgrid_fit_info in;
  T_OK(cgrid_model_fit(m, geom, target, 402, NULL, D, 46, &in));
  printf(
      "23+23 stations on 21-node faces: rank %d of 46, %d null directions, condition %.3e "
      "(kept %d: %.3e); null space spanned by",
      in.rank, in.nnull, in.cond, in.kept, in.cond_kept);
  for (int i = 0; i < in.nnull && i < CGRID_FIT_NULL_LIST; i++) {
    const char *name;
    T_OK(cgrid_model_dv_name(m, in.null_dv[i], &name));
    printf(" %s", name);
  }
  printf("\n");
  T_CHECK(in.rank == 32 && in.nnull == 14, "23+23 stations: rank %d, nnull %d (expected 32, 14)",
          in.rank, in.nnull);
  int distinct = 1;
  for (int i = 0; i < in.nnull; i++)
    for (int j = 0; j < i; j++) distinct &= in.null_dv[i] != in.null_dv[j];
  T_CHECK(distinct, "null-space variables repeat");
  double *J = calloc(402 * 46, sizeof(double)), S[46];
  T_OK(cgrid_model_jacobian(m, geom, J, 402 * 46));
  int nr = svd_columns(J, 402, 46, in.null_dv, in.nnull, S);
  T_CHECK(nr == 32 && count_above(S, nr, CGRID_FIT_EPS_RANK) == nr,
          "J without the %d listed variables: rank %d of %d (smallest singular value %.3e of "
          "%.3e)",
          in.nnull, count_above(S, nr, CGRID_FIT_EPS_RANK), nr, S[nr - 1], S[0]);
  free(J);
  cgrid_model_destroy(&m);
}

static void test_bounds(cgrid_context ctx) {
  cgrid_geometry geom;
  cgrid_model m = fx_airfoil(ctx, 4, NULL, &geom);
  const char *names[8] = {"box.jmin.0", "box.jmin.1", "box.jmin.2", "box.jmin.3",
                          "box.jmax.0", "box.jmax.1", "box.jmax.2", "box.jmax.3"};
  for (int k = 0; k < 8; k++) T_OK(cgrid_model_set_dv_bounds(m, names[k], -0.002, 0.002));
  T_OK(cgrid_model_build(m));
  const double *x0;
  T_OK(cgrid_geometry_coords(geom, 0, &x0, NULL));
  double target[402], D[8], Du[8];
  for (int i = 0; i < 402; i++) target[i] = x0[i] + (i % 2 ? 0.01 : 0.0); /* lift everything */
  cgrid_fit_opts o;
  cgrid_fit_opts_default(&o);
  cgrid_fit_info iu, ib;
  o.rcond = 0; /* the unconstrained minimum, for comparison */
  T_OK(cgrid_model_fit(m, geom, target, 402, &o, Du, 8, &iu));
  o.rcond = CGRID_FIT_RCOND_AUTO;
  o.bounds = 1;
  T_OK(cgrid_model_fit(m, geom, target, 402, &o, D, 8, &ib));
  for (int k = 0; k < 8; k++)
    T_CHECK(D[k] >= -0.002 && D[k] <= 0.002, "DV %d = %g outside [-0.002, 0.002]", k, D[k]);
  /* the same Jacobian's spectrum, reported for the bounded solve too */
  T_CHECK(ib.rank == 8 && ib.kept == 8 && ib.nnull == 0 && ib.cond >= 1 && isfinite(ib.cond) &&
              ib.cond == iu.cond && ib.sigma_max == iu.sigma_max,
          "bounded fit: rank %d kept %d nnull %d cond %.6e (unbounded %.6e)", ib.rank, ib.kept,
          ib.nnull, ib.cond, iu.cond);
  T_CHECK(ib.obj >= iu.obj - 1e-15 && ib.rms_grad < 1e-8,
          "bounded fit: obj %.6e (free %.6e), "
          "projected gradient %.2e",
          ib.obj, iu.obj, ib.rms_grad);
  o.bounds = 0;
  o.tikhonov = 10.0;
  T_OK(cgrid_model_fit(m, geom, target, 402, &o, D, 8, &ib));
  double nu = 0, nt = 0;
  for (int k = 0; k < 8; k++) {
    nu += Du[k] * Du[k];
    nt += D[k] * D[k];
  }
  T_CHECK(nt < nu, "Tikhonov did not shrink the design vector (%g vs %g)", nt, nu);
  T_CHECK(ib.kept == ib.rank, "Tikhonov truncated: %d of %d kept", ib.kept, ib.rank);
  T_FAILS(cgrid_model_fit(m, geom, target, 400, NULL, D, 8, NULL), CGRID_ERR_INVALID_ARG,
          "has 400 values");
  o.tikhonov = 0;
  o.rcond = 1.0;
  T_FAILS(cgrid_model_fit(m, geom, target, 402, &o, D, 8, NULL), CGRID_ERR_INVALID_ARG,
          "rcond must be in [0, 1)");
  o.rcond = -0.5;
  T_FAILS(cgrid_model_fit(m, geom, target, 402, &o, D, 8, NULL), CGRID_ERR_INVALID_ARG,
          "rcond must be in [0, 1)");
  cgrid_model_destroy(&m);
}

/* A target sampled differently: the deformed airfoil resampled at twice the
 * points; fitting the distance to that curve. */
static void test_curve(cgrid_context ctx) {
  cgrid_geometry geom;
  cgrid_model m = fx_airfoil(ctx, 8, NULL, &geom);
  T_OK(cgrid_model_build(m));
  double Dstar[16], D[16];
  unsigned long long seed = 41;
  for (int k = 0; k < 16; k++) Dstar[k] = 0.03 * (t_rand(&seed) - 0.5);
  T_OK(cgrid_model_deform(m, Dstar, 16));
  const double *x;
  T_OK(cgrid_geometry_coords(geom, 1, &x, NULL));
  double curve[2 * 401];
  for (int p = 0; p < 200; p++) { /* points and midpoints of the deformed polygon */
    for (int c = 0; c < 2; c++) {
      curve[2 * (2 * p) + c] = x[2 * p + c];
      curve[2 * (2 * p + 1) + c] = 0.5 * (x[2 * p + c] + x[2 * p + 2 + c]);
    }
  }
  curve[800] = x[400];
  curve[801] = x[401];
  cgrid_fit_opts o;
  cgrid_fit_opts_default(&o);
  o.curve = 1;
  cgrid_fit_info info;
  T_OK(cgrid_model_fit(m, geom, curve, 802, &o, D, 16, &info));
  printf("point-to-curve fit: RMS distance %.3e -> %.3e in %d rounds\n", info.rms0, info.rms,
         info.iterations);
  T_CHECK(info.rms0 > 1e-3 && info.rms < 1e-6, "point-to-curve fit: %.3e -> %.3e", info.rms0,
          info.rms);
  cgrid_model_destroy(&m);
}

int main(void) {
  cgrid_context ctx = t_context();
  test_recover(ctx);
  test_fig4(ctx);
  test_default_usable(ctx, 8, 1);
  test_default_usable(ctx, 16, 1);
  test_default_usable(ctx, 16, 0);
  test_rank_deficient(ctx);
  test_bounds(ctx);
  test_curve(ctx);
  cgrid_context_destroy(&ctx);
  return t_finish("test_fit");
}
