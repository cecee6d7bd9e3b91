/* One design variable around a whole perimeter (linked stations on the
 * outer face of an annular grid, the paper's axisymmetric example) changes
 * a circle uniformly in the radial direction, up to a discretization error
 * that shrinks with refinement. Also the tube generator in 3-D. */
#include "model_fixtures.h"

static double spread(cgrid_context ctx, int n_theta, int n_r, double *mean) {
  cgrid_model m;
  T_OK(cgrid_model_create(ctx, &m));
  enum { NC = 360 };
  double c[2 * NC], ctr[2] = {0.1, -0.2};
  for (int p = 0; p < NC; p++) {
    double th = 2 * M_PI * (p + 0.37) / NC; /* points off the grid's rays */
    c[2 * p] = ctr[0] + cos(th);
    c[2 * p + 1] = ctr[1] + sin(th);
  }
  cgrid_geometry geom;
  T_OK(cgrid_geometry_create(m, "circle", 2, NC, c, 2 * NC, &geom));
  cgrid_grid g;
  T_OK(cgrid_grid_create_annulus(m, "ring", n_theta, n_r, ctr, 0.5, 1.5, &g));
  T_OK(cgrid_grid_set_face_even(g, CGRID_JMAX, 8));
  T_OK(cgrid_grid_set_direction(g, CGRID_JMAX, CGRID_DIR_NORMAL, NULL, NULL));
  T_OK(cgrid_model_associate(m, g, geom, 1));
  const char *t[8];
  char names[8][32];
  for (int s = 0; s < 8; s++) {
    snprintf(names[s], sizeof names[s], "ring.jmax.%d", s);
    t[s] = names[s];
  }
  T_OK(cgrid_model_define_dv(m, "radius", 8, t, NULL));
  T_OK(cgrid_model_build(m));
  int ndv;
  T_OK(cgrid_model_num_dvs(m, &ndv));
  T_CHECK(ndv == 1, "perimeter case has %d design variables, expected 1", ndv);
  double D = 0.1;
  T_OK(cgrid_model_deform(m, &D, 1));
  const double *x;
  T_OK(cgrid_geometry_coords(geom, 1, &x, NULL));
  double lo = 1e9, hi = -1e9, sum = 0, tang = 0;
  for (int p = 0; p < NC; p++) {
    double rx = c[2 * p] - ctr[0], ry = c[2 * p + 1] - ctr[1];
    double dx = x[2 * p] - c[2 * p], dy = x[2 * p + 1] - c[2 * p + 1];
    double dr = dx * rx + dy * ry; /* radial part (|r| = 1) */
    lo = fmin(lo, dr);
    hi = fmax(hi, dr);
    sum += dr;
    tang = fmax(tang, fabs(-dx * ry + dy * rx));
  }
  *mean = sum / NC;
  cgrid_model_destroy(&m);
  return fmax(hi - lo, tang);
}

int main(void) {
  cgrid_context ctx = t_context();
  double m1, m2, m3;
  double e1 = spread(ctx, 32, 9, &m1), e2 = spread(ctx, 64, 17, &m2), e3 = spread(ctx, 128, 33, &m3);
  printf("perimeter DV: radial change %.5f / %.5f / %.5f, non-uniformity %.2e / %.2e / %.2e\n", m1,
         m2, m3, e1, e2, e3);
  /* the components are smoothed separately, and cos/sin of the angle vary
   * around the ring, so the change at mid radius is below the linear 0.05;
   * it must agree between refinements */
  T_CHECK(m3 > 0.02 && m3 < 0.05 && fabs(m3 - m2) < 1e-3, "radial change %.5f / %.5f", m2, m3);
  T_CHECK(e2 < 0.5 * e1 && e3 < 0.5 * e2, "non-uniformity does not shrink with refinement: %.2e "
          "%.2e %.2e", e1, e2, e3);
  /* tube: radial DVs on the outer face, ends fixed */
  cgrid_model m;
  T_OK(cgrid_model_create(ctx, &m));
  cgrid_grid g;
  double ctr[2] = {0, 0};
  T_OK(cgrid_grid_create_tube(m, "tube", 24, 5, 6, ctr, 0.5, 1.0, 0.0, 2.0, &g));
  cgrid_grid_info gi;
  T_OK(cgrid_grid_get_info(g, &gi));
  T_CHECK(gi.dim == 3 && gi.periodic[0] && gi.nnodes == 24 * 5 * 6, "tube grid: %d-D %zu nodes",
          gi.dim, gi.nnodes);
  T_FAILS(cgrid_grid_create_tube(m, "bad", 24, 5, 6, ctr, 0.0, 1.0, 0, 2, &g),
          CGRID_ERR_INVALID_ARG, "0 < r_in < r_out");
  cgrid_model_destroy(&m);
  cgrid_context_destroy(&ctx);
  return t_finish("test_annulus");
}
