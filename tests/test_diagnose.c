/* Blocking diagnosis (a wall of fixed points cuts the design face off from
 * the geometry), the reach of each design variable, and the gap between two
 * surfaces. */
#include "model_fixtures.h"

static cgrid_model walled(cgrid_context ctx, int wall, cgrid_geometry *geom) {
  cgrid_model m;
  T_OK(cgrid_model_create(ctx, &m));
  int n[2] = {21, 11};
  double lo[2] = {0, 0}, hi[2] = {2, 1}, up[3] = {0, 1, 0};
  cgrid_grid g;
  T_OK(cgrid_grid_create_box(m, "box", 2, n, lo, hi, NULL, &g));
  T_OK(cgrid_grid_set_face_even(g, CGRID_JMAX, 4));
  T_OK(cgrid_grid_set_direction(g, CGRID_JMAX, CGRID_DIR_VECTOR, up, NULL));
  double pts[2 * 40];
  for (int i = 0; i < 20; i++) { /* 20 wall points at y = 0.55, 20 targets at y = 0.2 */
    pts[2 * i] = 0.05 + 0.1 * i;
    pts[2 * i + 1] = 0.55;
    pts[2 * (20 + i)] = 0.05 + 0.1 * i;
    pts[2 * (20 + i) + 1] = 0.2;
  }
  cgrid_geometry w, t;
  T_OK(cgrid_geometry_create(m, "wall", 2, 20, pts, 40, &w));
  T_OK(cgrid_geometry_create(m, "target", 2, 20, pts + 40, 40, &t));
  T_OK(cgrid_model_associate(m, g, w, 0)); /* located, held, not moved */
  T_OK(cgrid_model_associate(m, g, t, 1));
  if (wall) {
    int64_t idx[20];
    for (int i = 0; i < 20; i++) idx[i] = i;
    T_OK(cgrid_model_fix_points(m, w, 20, idx));
  }
  *geom = t;
  return m;
}

int main(void) {
  cgrid_context ctx = t_context();
  for (int wall = 0; wall < 2; wall++) {
    cgrid_geometry t;
    cgrid_model m = walled(ctx, wall, &t);
    T_OK(cgrid_model_prepare(m));
    unsigned char blocked[4];
    size_t nb;
    T_OK(cgrid_model_blocked_dvs(m, blocked, 4, &nb));
    T_CHECK(nb == (wall ? 4u : 0u), "wall %d: %zu blocked design variables", wall, nb);
    T_OK(cgrid_model_build(m));
    double D[4] = {0.1, 0.1, 0.1, 0.1}, reach[4];
    T_OK(cgrid_model_deform(m, D, 4));
    const double *x0, *x;
    T_OK(cgrid_geometry_coords(t, 0, &x0, NULL));
    T_OK(cgrid_geometry_coords(t, 1, &x, NULL));
    int moved = memcmp(x0, x, 40 * sizeof(double)) != 0;
    T_CHECK(moved == !wall, "wall %d: the targets %s", wall, moved ? "moved" : "did not move");
    T_OK(cgrid_model_dv_reach(m, t, reach, 4));
    for (int k = 0; k < 4; k++) {
      double e[4] = {0}, jv[40], best = 0;
      e[k] = 1;
      T_OK(cgrid_model_jvp(m, t, e, 4, jv, 40));
      for (int p = 0; p < 20; p++) best = fmax(best, hypot(jv[2 * p], jv[2 * p + 1]));
      T_CHECK(fabs(best - reach[k]) <= 1e-14 + 1e-12 * best, "reach of DV %d: %.17g vs %.17g", k,
              reach[k], best);
      T_CHECK(wall ? reach[k] == 0 : reach[k] > 1e-3, "wall %d: reach of DV %d is %g", wall, k,
              reach[k]);
    }
    cgrid_model_destroy(&m);
  }
  /* the gap between upper and lower surface shrinks when they are pushed
   * together */
  cgrid_geometry geom;
  cgrid_model m = fx_airfoil(ctx, 4, NULL, &geom);
  T_OK(cgrid_model_build(m));
  int64_t upper[81], lower[81];
  for (int i = 0; i < 81; i++) {
    upper[i] = 10 + i;
    lower[i] = 110 + i;
  }
  double D0[8] = {0}, Dsq[8] = {0.02, 0.03, 0.03, 0.02, -0.02, -0.03, -0.03, -0.02}, g0, g1;
  T_OK(cgrid_model_min_gap(m, geom, 81, upper, 81, lower, D0, 8, &g0));
  T_OK(cgrid_model_min_gap(m, geom, 81, upper, 81, lower, Dsq, 8, &g1));
  T_CHECK(g0 > 0.005 && g1 < g0, "gap %.4f -> %.4f when squeezed", g0, g1);
  cgrid_model_destroy(&m);
  cgrid_context_destroy(&ctx);
  return t_finish("test_diagnose");
}
