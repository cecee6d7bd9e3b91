/* 3-D end to end (paper Figs. 15/16): a rectangular wing of NACA 0012
 * sections, span 3, in a 21x11x11 grid with a 6x6x2 design grid and
 * design variables on the tip face only. With design values that are a
 * bilinear function f of the station parameters, the exact discrete
 * solution is s_k * f(s_i, s_j): the perturbation decays linearly from tip
 * to root. Checked point by point. */
#include "model_fixtures.h"

int main(void) {
  cgrid_context ctx = t_context();
  cgrid_model m;
  T_OK(cgrid_model_create(ctx, &m));
  enum { NS = 61, NZ = 7 };
  double af[2 * NS], *wing = calloc(3 * NS * NZ, sizeof(double));
  T_OK(cgrid_naca4("0012", NS, af));
  for (int k = 0; k < NZ; k++)
    for (int p = 0; p < NS; p++) {
      double *x = wing + 3 * (p + NS * k);
      x[0] = af[2 * p];
      x[1] = af[2 * p + 1];
      x[2] = 3.0 * k / (NZ - 1);
    }
  cgrid_geometry geom;
  T_OK(cgrid_geometry_create(m, "wing", 3, NS * NZ, wing, 3 * NS * NZ, &geom));
  int n[3] = {21, 11, 11};
  double lo[3] = {-0.25, -0.3, 0.0}, hi[3] = {1.25, 0.3, 3.0}, up[3] = {0, 1, 0};
  cgrid_grid g;
  T_OK(cgrid_grid_create_box(m, "wing_box", 3, n, lo, hi, NULL, &g));
  const double s6[6] = {0, 0.2, 0.4, 0.6, 0.8, 1.0}, s2[2] = {0, 1};
  T_OK(cgrid_grid_set_axis_stations(g, 0, 6, s6));
  T_OK(cgrid_grid_set_axis_stations(g, 1, 6, s6));
  T_OK(cgrid_grid_set_axis_stations(g, 2, 2, s2));
  for (int f = 0; f < 6; f++) {
    if (f == CGRID_KMIN) continue; /* the root stays fixed */
    T_OK(cgrid_grid_set_face(g, (cgrid_face)f, CGRID_FACE_DESIGN));
    T_OK(cgrid_grid_set_direction(g, (cgrid_face)f, CGRID_DIR_VECTOR, up, NULL));
  }
  T_OK(cgrid_model_associate(m, g, geom, 1));
  int ndv = fx_build(m, 1e-13);
  /* side-face points at s_k = 0 are on the fixed root; at s_k = 1 they
   * are the tip's: all 6x6 design variables are tip-face ones */
  T_CHECK(ndv == 36, "expected 36 tip design variables, got %d", ndv);
  double D[36];
  for (int k = 0; k < ndv && k < 36; k++) {
    cgrid_grid gk;
    double s[3];
    T_OK(cgrid_model_dv_location(m, k, &gk, s));
    T_CHECK(s[2] == 1.0 && gk == g, "DV %d is not on the tip (s_k = %g)", k, s[2]);
    D[k] = 0.01 + 0.02 * s[0] - 0.015 * s[1] + 0.03 * s[0] * s[1];
  }
  T_OK(cgrid_model_deform(m, D, 36));
  const double *xn;
  T_OK(cgrid_geometry_coords(geom, 1, &xn, NULL));
  double err = 0, root = 0, tipmax = 0;
  for (int p = 0; p < NS * NZ; p++) {
    const double *x = wing + 3 * p;
    double si = (x[0] - lo[0]) / (hi[0] - lo[0]), sj = (x[1] - lo[1]) / (hi[1] - lo[1]),
           sk = x[2] / 3.0;
    double want = sk * (0.01 + 0.02 * si - 0.015 * sj + 0.03 * si * sj);
    err = fmax(err, fabs(xn[3 * p + 1] - x[1] - want));
    err = fmax(err, fabs(xn[3 * p] - x[0]) + fabs(xn[3 * p + 2] - x[2]));
    if (p < NS) root = fmax(root, fabs(xn[3 * p + 1] - x[1]));
    if (p >= NS * (NZ - 1)) tipmax = fmax(tipmax, fabs(xn[3 * p + 1] - x[1]));
  }
  T_CHECK(err <= 1e-10, "wing: perturbation differs from s_k f(s_i,s_j) by %.3e", err);
  T_CHECK(root == 0.0, "wing root moved by %.3e; it lies on the fixed face", root);
  T_CHECK(tipmax > 0.01, "tip barely moved (%.3e)", tipmax);
  /* linear decay: the mid-span section moves half as much as the tip */
  double ratio_err = 0;
  for (int p = 0; p < NS; p++) {
    double tip = xn[3 * (p + NS * 6) + 1] - wing[3 * (p + NS * 6) + 1];
    double mid = xn[3 * (p + NS * 3) + 1] - wing[3 * (p + NS * 3) + 1];
    ratio_err = fmax(ratio_err, fabs(mid - 0.5 * tip));
  }
  T_CHECK(ratio_err <= 1e-10, "mid-span is not half the tip perturbation (%.3e)", ratio_err);
  free(wing);
  cgrid_model_destroy(&m);
  cgrid_context_destroy(&ctx);
  return t_finish("test_wing");
}
