/* Inverse design by least squares: a known design vector is recovered from
 * the geometry it produced; the paper's Fig. 4/5 set-up (NACA 0012, 201x81
 * grid, 32+32 vertical DVs, the lower surface perturbed by a fixed random
 * field, the upper surface held by internal boundary conditions) fits with a
 * reported residual and an untouched upper surface; bounds are kept. */
#include "model_fixtures.h"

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
  double target[402], D[64];
  memcpy(target, af, sizeof target);
  /* a random but fixed field on the lower surface: six random sine modes
   * in x plus a little white noise (which no smooth parameterization fits) */
  unsigned long long seed = 4;
  double amp[6];
  for (int k = 0; k < 6; k++) amp[k] = 0.004 * (t_rand(&seed) - 0.5) / (k + 1);
  for (int p = 101; p < 200; p++) {
    double xx = af[2 * p], dy = 0.0002 * (t_rand(&seed) - 0.5);
    for (int k = 0; k < 6; k++) dy += amp[k] * sin((k + 1) * M_PI * xx);
    target[2 * p + 1] += dy;
  }
  cgrid_fit_info info;
  T_OK(cgrid_model_fit(m, geom, target, 402, NULL, D, 64, &info));
  T_OK(cgrid_model_deform(m, D, 64));
  const double *x;
  T_OK(cgrid_geometry_coords(geom, 1, &x, NULL));
  T_CHECK(!memcmp(x, af, 101 * 2 * sizeof(double)), "the held upper surface moved");
  T_CHECK(info.rms < 0.3 * info.rms0 && info.rms_grad < 1e-8,
          "fit did not reduce the residual enough: %.4e -> %.4e (gradient %.2e)", info.rms0,
          info.rms, info.rms_grad);
  printf("Fig. 4/5 case (201x81, 64 DVs, upper surface held): RMS distance %.4e -> %.4e, "
         "objective %.4e -> %.4e, RMS gradient %.2e\n", info.rms0, info.rms, info.obj0, info.obj,
         info.rms_grad);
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
  T_OK(cgrid_model_fit(m, geom, target, 402, &o, Du, 8, &iu));
  o.bounds = 1;
  T_OK(cgrid_model_fit(m, geom, target, 402, &o, D, 8, &ib));
  for (int k = 0; k < 8; k++)
    T_CHECK(D[k] >= -0.002 && D[k] <= 0.002, "DV %d = %g outside [-0.002, 0.002]", k, D[k]);
  T_CHECK(ib.obj >= iu.obj - 1e-15 && ib.rms_grad < 1e-8, "bounded fit: obj %.6e (free %.6e), "
          "projected gradient %.2e", ib.obj, iu.obj, ib.rms_grad);
  o.bounds = 0;
  o.tikhonov = 10.0;
  T_OK(cgrid_model_fit(m, geom, target, 402, &o, D, 8, &ib));
  double nu = 0, nt = 0;
  for (int k = 0; k < 8; k++) {
    nu += Du[k] * Du[k];
    nt += D[k] * D[k];
  }
  T_CHECK(nt < nu, "Tikhonov did not shrink the design vector (%g vs %g)", nt, nu);
  T_FAILS(cgrid_model_fit(m, geom, target, 400, NULL, D, 8, NULL), CGRID_ERR_INVALID_ARG,
          "has 400 values");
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
  test_bounds(ctx);
  test_curve(ctx);
  cgrid_context_destroy(&ctx);
  return t_finish("test_fit");
}
