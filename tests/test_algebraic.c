/* Algebraic design variables: a twist matches a true rotation to second
 * order (the error shrinks 4x when the angle halves), a ramped twist holds
 * the root, translation and scale are exact, and they link and name like
 * any design variable. */
#include "model_fixtures.h"

static cgrid_model twisted_box(cgrid_context ctx, cgrid_algebraic_dv *a, cgrid_geometry *geom,
                               const double *x, int np) {
  cgrid_model m;
  T_OK(cgrid_model_create(ctx, &m));
  int n[3] = {11, 9, 7};
  double lo[3] = {-1, -1, -1}, hi[3] = {1, 1, 1};
  cgrid_grid g;
  T_OK(cgrid_grid_create_box(m, "box", 3, n, lo, hi, NULL, &g));
  for (int f = 0; f < 6; f++) T_OK(cgrid_grid_set_face(g, (cgrid_face)f, CGRID_FACE_DESIGN));
  T_OK(cgrid_grid_add_algebraic_dv(g, "box.alg", a));
  T_OK(cgrid_geometry_create(m, "pts", 3, np, x, 3 * np, geom));
  T_OK(cgrid_model_associate(m, g, *geom, 1));
  cgrid_solve_opts o;
  cgrid_solve_opts_default(&o);
  o.rtol = 1e-13;
  T_OK(cgrid_model_set_solve_opts(m, &o));
  T_OK(cgrid_model_build(m));
  return m;
}

int main(void) {
  cgrid_context ctx = t_context();
  enum { NP = 200 };
  double x[3 * NP];
  unsigned long long seed = 8;
  for (int i = 0; i < 3 * NP; i++) x[i] = 1.6 * t_rand(&seed) - 0.8;
  cgrid_algebraic_dv tw = {CGRID_ALG_TWIST, {0, 0, 1}, {0.1, -0.2, 0}, {0, 0, 1}, 0, 0};
  cgrid_geometry geom;
  cgrid_model m = twisted_box(ctx, &tw, &geom, x, NP);
  int ndv, k;
  T_OK(cgrid_model_num_dvs(m, &ndv));
  T_OK(cgrid_model_find_dv(m, "box.alg", &k));
  T_CHECK(ndv == 1 && k == 0, "twist: %d design variables, 'box.alg' is %d", ndv, k);
  double err[2];
  for (int h = 0; h < 2; h++) {
    double th = h ? 0.025 : 0.05;
    T_OK(cgrid_model_deform(m, &th, 1));
    const double *xn;
    T_OK(cgrid_geometry_coords(geom, 1, &xn, NULL));
    double e = 0;
    for (int p = 0; p < NP; p++) {
      double dx = x[3 * p] - 0.1, dy = x[3 * p + 1] + 0.2;
      double rx = 0.1 + cos(th) * dx - sin(th) * dy, ry = -0.2 + sin(th) * dx + cos(th) * dy;
      e = fmax(e, fmax(fabs(xn[3 * p] - rx), fabs(xn[3 * p + 1] - ry)));
      e = fmax(e, fabs(xn[3 * p + 2] - x[3 * p + 2]));
    }
    err[h] = e;
  }
  double ratio = err[0] / err[1];
  printf("twist vs rotation: error %.3e at 0.05 rad, %.3e at 0.025 rad, ratio %.2f\n", err[0],
         err[1], ratio);
  T_CHECK(ratio > 3.8 && ratio < 4.2, "twist error ratio %.3f, expected 4 (second order)", ratio);
  cgrid_model_destroy(&m);

  /* ramped along z from z = -1 (root, held) to z = 1 */
  cgrid_algebraic_dv rt = {CGRID_ALG_TWIST, {0, 0, 1}, {0, 0, 0}, {0, 0, 1}, -1, 1};
  double pts[6] = {0.5, 0.3, -1.0, 0.5, 0.3, 1.0};
  m = twisted_box(ctx, &rt, &geom, pts, 2);
  double th = 0.01;
  T_OK(cgrid_model_deform(m, &th, 1));
  const double *xn;
  T_OK(cgrid_geometry_coords(geom, 1, &xn, NULL));
  T_CHECK(fabs(xn[0] - 0.5) < 1e-13 && fabs(xn[1] - 0.3) < 1e-13, "root moved under a ramped twist");
  T_CHECK(fabs(xn[3] - (0.5 - 0.01 * 0.3)) < 1e-12 && fabs(xn[4] - (0.3 + 0.01 * 0.5)) < 1e-12,
          "tip twist: (%.15g, %.15g)", xn[3], xn[4]);
  cgrid_model_destroy(&m);

  /* translation and scale reproduce exactly (linear data, average weights) */
  cgrid_algebraic_dv tr = {CGRID_ALG_TRANSLATE, {3, 4, 0}, {0}, {0}, 0, 0},
                     sc = {CGRID_ALG_SCALE, {0}, {0.2, 0.1, -0.3}, {0}, 0, 0};
  m = twisted_box(ctx, &tr, &geom, x, NP);
  double d = 0.5;
  T_OK(cgrid_model_deform(m, &d, 1));
  T_OK(cgrid_geometry_coords(geom, 1, &xn, NULL));
  double e = 0;
  for (int p = 0; p < NP; p++)
    e = fmax(e, fabs(xn[3 * p] - x[3 * p] - 0.3) + fabs(xn[3 * p + 1] - x[3 * p + 1] - 0.4));
  T_CHECK(e < 1e-11, "translation error %.3e", e);
  cgrid_model_destroy(&m);
  m = twisted_box(ctx, &sc, &geom, x, NP);
  d = 0.1;
  T_OK(cgrid_model_deform(m, &d, 1));
  T_OK(cgrid_geometry_coords(geom, 1, &xn, NULL));
  e = 0;
  for (int p = 0; p < NP; p++)
    for (int c = 0; c < 3; c++)
      e = fmax(e, fabs(xn[3 * p + c] - (x[3 * p + c] + 0.1 * (x[3 * p + c] - sc.c[c]))));
  T_CHECK(e < 1e-11, "scale error %.3e", e);
  cgrid_model_destroy(&m);
  cgrid_context_destroy(&ctx);
  return t_finish("test_algebraic");
}
