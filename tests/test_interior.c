/* Interior design variables, fixed points in 3-D (exactly zero), and a
 * compressor-row set-up: three blades with twisted grids sharing one
 * design vector deform identically in their own frames. */
#include "model_fixtures.h"

static void test_interior_and_fixed(cgrid_context ctx) {
  cgrid_model m;
  T_OK(cgrid_model_create(ctx, &m));
  int n[3] = {9, 9, 9};
  double lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
  cgrid_grid g;
  T_OK(cgrid_grid_create_box(m, "box", 3, n, lo, hi, NULL, &g));
  int64_t center = 4 + 9 * (4 + 9 * 4);
  double up[3] = {0, 0, 2};
  T_OK(cgrid_grid_add_interior_dv(g, "bump", 1, &center, up));
  double pts[9] = {0.5, 0.5, 0.5, 0.55, 0.47, 0.52, 0.2, 0.2, 0.2};
  cgrid_geometry geom;
  T_OK(cgrid_geometry_create(m, "p", 3, 3, pts, 9, &geom));
  T_OK(cgrid_model_associate(m, g, geom, 1));
  int64_t fix = 2;
  T_OK(cgrid_model_fix_points(m, geom, 1, &fix));
  int64_t edge = 0;
  T_FAILS(cgrid_grid_add_interior_dv(g, "bad", 1, &edge, up), CGRID_ERR_INVALID_ARG,
          "is on the boundary");
  T_OK(cgrid_model_build(m));
  int ndv, k;
  T_OK(cgrid_model_num_dvs(m, &ndv));
  T_OK(cgrid_model_find_dv(m, "bump", &k));
  T_CHECK(ndv == 1 && k == 0, "interior DV: %d DVs", ndv);
  double D = 0.1;
  T_OK(cgrid_model_deform(m, &D, 1));
  const double *x;
  T_OK(cgrid_geometry_coords(geom, 1, &x, NULL));
  T_CHECK(x[0] == 0.5 && x[1] == 0.5 && fabs(x[2] - 0.6) < 1e-15,
          "the point on the interior node moved to (%.17g, %.17g, %.17g)", x[0], x[1], x[2]);
  T_CHECK(x[5] > 0.52 && x[5] < 0.62, "a point near the interior node moved by %g", x[5] - 0.52);
  T_CHECK(x[6] == 0.2 && x[7] == 0.2 && x[8] == 0.2, "a fixed point moved in 3-D");
  cgrid_model_destroy(&m);
}

static void rot(double th, const double *in, double *out) {
  out[0] = cos(th) * in[0] - sin(th) * in[1];
  out[1] = sin(th) * in[0] + cos(th) * in[1];
  out[2] = in[2];
}

static void test_compressor_row(cgrid_context ctx) {
  cgrid_model m;
  T_OK(cgrid_model_create(ctx, &m));
  enum { NS = 31, NZ = 4 };
  double af[2 * NS], blade[3 * NS * NZ];
  T_OK(cgrid_naca4("0012", NS, af));
  for (int k = 0; k < NZ; k++) /* a blade: sections at z, shifted to radius 3 */
    for (int p = 0; p < NS; p++) {
      double *b = blade + 3 * (p + NS * k);
      b[0] = af[2 * p] - 0.5;
      b[1] = 3.0 + af[2 * p + 1];
      b[2] = 0.1 + 0.8 * k / (NZ - 1);
    }
  int n2[2] = {9, 5};
  double base[2 * 9 * 5];
  for (int j = 0; j < 5; j++)
    for (int i = 0; i < 9; i++) {
      base[2 * (i + 9 * j)] = -0.8 + 1.6 * i / 8;
      base[2 * (i + 9 * j) + 1] = 2.8 + 0.4 * j / 4;
    }
  double sweep[3] = {0, 0, 1}, ctr[2] = {0, 3.0};
  cgrid_geometry gb[3];
  for (int q = 0; q < 3; q++) {
    double th = 2 * M_PI * q / 3, xb[3 * NS * NZ];
    for (int p = 0; p < NS * NZ; p++) rot(th, blade + 3 * p, xb + 3 * p);
    char name[16];
    snprintf(name, sizeof name, "blade%d", q);
    T_OK(cgrid_geometry_create(m, name, 3, NS * NZ, xb, 3 * NS * NZ, &gb[q]));
    /* a twisted grid around the blade, then the whole grid rotated to it */
    cgrid_model tmp;
    T_OK(cgrid_model_create(ctx, &tmp));
    cgrid_grid t;
    T_OK(cgrid_grid_create_extrude(tmp, "t", n2, base, sizeof base / sizeof base[0], 5, sweep,
                                   10.0, ctr, &t));
    const double *xt;
    T_OK(cgrid_grid_coords(t, &xt));
    double xr[3 * 9 * 5 * 5];
    for (int p = 0; p < 9 * 5 * 5; p++) rot(th, xt + 3 * p, xr + 3 * p);
    cgrid_model_destroy(&tmp);
    int n3[3] = {9, 5, 5};
    cgrid_grid g;
    snprintf(name, sizeof name, "g%d", q);
    T_OK(cgrid_grid_create_coords(m, name, 3, n3, xr, sizeof xr / sizeof xr[0], &g));
    const double si[4] = {0.2, 0.4, 0.6, 0.8}, sk[1] = {0.5}, sj[2] = {0, 1};
    T_OK(cgrid_grid_set_axis_stations(g, 0, 4, si));
    T_OK(cgrid_grid_set_axis_stations(g, 1, 2, sj));
    T_OK(cgrid_grid_set_axis_stations(g, 2, 1, sk));
    T_OK(cgrid_grid_set_face(g, CGRID_JMIN, CGRID_FACE_DESIGN)); /* normals: the grid's frame */
    T_OK(cgrid_grid_set_face(g, CGRID_JMAX, CGRID_FACE_DESIGN));
    T_OK(cgrid_model_associate(m, g, gb[q], 1));
  }
  const char *faces[2] = {"jmin", "jmax"};
  for (int f = 0; f < 2; f++)
    for (int s = 0; s < 4; s++) {
      char name[32], t[3][32];
      const char *tt[3];
      snprintf(name, sizeof name, "row.%s.%d", faces[f], s);
      for (int q = 0; q < 3; q++) {
        snprintf(t[q], sizeof t[q], "g%d.%s.%d.0", q, faces[f], s);
        tt[q] = t[q];
      }
      T_OK(cgrid_model_define_dv(m, name, 3, tt, NULL));
    }
  T_OK(cgrid_model_build(m));
  int ndv;
  T_OK(cgrid_model_num_dvs(m, &ndv));
  T_CHECK(ndv == 8, "compressor row: %d shared design variables, expected 8", ndv);
  double D[8];
  unsigned long long seed = 6;
  for (int k = 0; k < 8; k++) D[k] = 0.02 * (t_rand(&seed) - 0.5);
  T_OK(cgrid_model_deform(m, D, 8));
  const double *x0[3], *x1[3];
  for (int q = 0; q < 3; q++) {
    T_OK(cgrid_geometry_coords(gb[q], 0, &x0[q], NULL));
    T_OK(cgrid_geometry_coords(gb[q], 1, &x1[q], NULL));
  }
  double err = 0, moved = 0;
  for (int q = 1; q < 3; q++)
    for (int p = 0; p < NS * NZ; p++) {
      double d[3], back[3], ref[3];
      for (int c = 0; c < 3; c++) {
        d[c] = x1[q][3 * p + c] - x0[q][3 * p + c];
        ref[c] = x1[0][3 * p + c] - x0[0][3 * p + c];
      }
      rot(-2 * M_PI * q / 3, d, back);
      for (int c = 0; c < 3; c++) {
        err = fmax(err, fabs(back[c] - ref[c]));
        moved = fmax(moved, fabs(ref[c]));
      }
    }
  T_CHECK(moved > 1e-4 && err <= 1e-12, "blades deform differently in their own frames: %.3e "
          "(displacements up to %.3e)", err, moved);
  cgrid_model_destroy(&m);
}

int main(void) {
  cgrid_context ctx = t_context();
  test_interior_and_fixed(ctx);
  test_compressor_row(ctx);
  cgrid_context_destroy(&ctx);
  return t_finish("test_interior");
}
