/* The Jacobian, assembled from tables, weights, linking and FFD bases,
 * equals JVPs with unit vectors column by column, and J^T u equals the VJP;
 * on a 2-D airfoil and on a 3-D model with two grids, a linked variable and
 * an FFD lattice acting on the same points. */
#include "model_fixtures.h"

static void check_model(cgrid_model m, cgrid_geometry geom, int dim, size_t npts, const char *what) {
  int ndv;
  T_OK(cgrid_model_num_dvs(m, &ndv));
  size_t rows = npts * dim;
  double *J = calloc(rows * ndv, sizeof(double)), *col = calloc(rows, sizeof(double)),
         *e = calloc(ndv, sizeof(double)), *u = calloc(rows, sizeof(double)),
         *g = calloc(ndv, sizeof(double));
  T_OK(cgrid_model_jacobian(m, geom, J, rows * ndv));
  double worst = 0;
  for (int k = 0; k < ndv; k++) {
    memset(e, 0, ndv * sizeof(double));
    e[k] = 1;
    T_OK(cgrid_model_jvp(m, geom, e, ndv, col, rows));
    double scale = 0, d = 0;
    for (size_t r = 0; r < rows; r++) {
      scale = fmax(scale, fabs(col[r]));
      d = fmax(d, fabs(J[r * ndv + k] - col[r]));
    }
    if (scale > 0) worst = fmax(worst, d / scale);
    else worst = fmax(worst, d);
  }
  T_CHECK(worst <= 1e-12, "%s: Jacobian columns vs JVP(e_k): %.3e", what, worst);
  unsigned long long seed = 17;
  for (size_t r = 0; r < rows; r++) u[r] = t_rand(&seed) - 0.5;
  const double *s[1] = {u};
  T_OK(cgrid_model_vjp(m, 1, &geom, s, g, ndv));
  double dv = 0, sc = 0;
  for (int k = 0; k < ndv; k++) {
    double jt = 0;
    for (size_t r = 0; r < rows; r++) jt += J[r * ndv + k] * u[r];
    dv = fmax(dv, fabs(jt - g[k]));
    sc = fmax(sc, fabs(g[k]));
  }
  T_CHECK(dv <= 1e-12 * sc, "%s: J^T u vs VJP: %.3e (scale %.3e)", what, dv, sc);
  T_FAILS(cgrid_model_jacobian(m, geom, J, rows * ndv - 1), CGRID_ERR_INVALID_ARG, "entries");
  free(J);
  free(col);
  free(e);
  free(u);
  free(g);
}

int main(void) {
  cgrid_context ctx = t_context();
  cgrid_geometry geom;
  cgrid_model m = fx_airfoil(ctx, 8, NULL, &geom);
  T_OK(cgrid_model_build(m));
  check_model(m, geom, 2, 201, "2-D airfoil");
  cgrid_model_destroy(&m);

  T_OK(cgrid_model_create(ctx, &m));
  enum { NP = 300 };
  double x[3 * NP];
  fx_box_points(NP, x);
  T_OK(cgrid_geometry_create(m, "pts", 3, NP, x, 3 * NP, &geom));
  int na[3] = {7, 6, 5}, nb[3] = {6, 5, 5};
  double loa[3] = {0, 0, 0}, hia[3] = {1, 1, 1}, lob[3] = {0.5, 0, 0}, hib[3] = {1.5, 1, 1};
  cgrid_grid A, B;
  T_OK(cgrid_grid_create_box(m, "A", 3, na, loa, hia, NULL, &A));
  T_OK(cgrid_grid_create_box(m, "B", 3, nb, lob, hib, NULL, &B));
  const double s3[2] = {0.3, 0.7};
  for (int a = 0; a < 3; a++) {
    T_OK(cgrid_grid_set_axis_stations(A, a, 2, s3));
    T_OK(cgrid_grid_set_axis_stations(B, a, 2, s3));
  }
  T_OK(cgrid_grid_set_face(A, CGRID_JMAX, CGRID_FACE_DESIGN));
  T_OK(cgrid_grid_set_face(B, CGRID_IMAX, CGRID_FACE_DESIGN));
  T_OK(cgrid_model_associate(m, A, geom, 1));
  T_OK(cgrid_model_associate(m, B, geom, 1));
  const char *t[2] = {"A.jmax.0.0", "B.imax.1.1"};
  double sc[2] = {1.0, -0.5};
  T_OK(cgrid_model_define_dv(m, "shared", 2, t, sc));
  int n[3] = {3, 3, 2};
  double o[3] = {0.2, 0.1, 0.0}, L[3] = {1.0, 0.8, 1.0}, rot[3] = {5, 10, 15};
  cgrid_ffd f;
  T_OK(cgrid_ffd_create(m, "lat", n, o, L, rot, &f));
  T_OK(cgrid_model_associate_ffd(m, f, geom));
  T_OK(cgrid_model_build(m));
  check_model(m, geom, 3, NP, "3-D grids + link + FFD");
  cgrid_model_destroy(&m);
  cgrid_context_destroy(&ctx);
  return t_finish("test_jacobian");
}
