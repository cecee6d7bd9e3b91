/* Reference path vs OpenCL on whole models (2-D airfoil; 3-D with two
 * overlapping grids and two geometries): deformation, JVP and VJP agree to
 * 1e-12; VJP is bit-identical run to run; dot-product test to 1e-12 and
 * JVP against central differences to 1e-8 on the 3-D multi-grid case. */
#include "model_fixtures.h"

static cgrid_model model3d(cgrid_context ctx, cgrid_geometry *ga, cgrid_geometry *gb) {
  cgrid_model m;
  T_OK(cgrid_model_create(ctx, &m));
  int na[3] = {9, 7, 6}, nb[3] = {7, 6, 5};
  double loa[3] = {0, 0, 0}, hia[3] = {1, 1, 1}, lob[3] = {0.5, 0, 0}, hib[3] = {1.5, 1, 1};
  double stretch[3] = {2.0, 1.0, 0.5};
  cgrid_grid A, B;
  T_OK(cgrid_grid_create_box(m, "A", 3, na, loa, hia, stretch, &A));
  T_OK(cgrid_grid_create_box(m, "B", 3, nb, lob, hib, NULL, &B));
  T_OK(cgrid_grid_set_weight(B, CGRID_WEIGHT_FD));
  const double s3[3] = {0.25, 0.5, 0.75}, s2[2] = {0, 1};
  for (int a = 0; a < 3; a++) {
    T_OK(cgrid_grid_set_axis_stations(A, a, 3, s3));
    T_OK(cgrid_grid_set_axis_stations(B, a, 2, s2));
  }
  T_OK(cgrid_grid_set_face(A, CGRID_JMAX, CGRID_FACE_DESIGN));
  T_OK(cgrid_grid_set_face(A, CGRID_KMIN, CGRID_FACE_DESIGN));
  T_OK(cgrid_grid_set_direction(A, CGRID_KMIN, CGRID_DIR_TANGENT_A, NULL, NULL));
  T_OK(cgrid_grid_set_face(B, CGRID_IMAX, CGRID_FACE_DESIGN));
  T_OK(cgrid_grid_set_face(B, CGRID_JMIN, CGRID_FACE_NEUMANN));
  T_OK(cgrid_grid_set_face(B, CGRID_KMAX, CGRID_FACE_DESIGN));
  enum { NA = 500, NB = 200 };
  static double xa[3 * NA], xb[3 * NB];
  unsigned long long seed = 3;
  for (int p = 0; p < NA; p++) {
    xa[3 * p] = 1.5 * t_rand(&seed);
    xa[3 * p + 1] = t_rand(&seed);
    xa[3 * p + 2] = t_rand(&seed);
  }
  for (int p = 0; p < NB; p++)
    for (int c = 0; c < 3; c++) xb[3 * p + c] = 0.1 + 0.8 * t_rand(&seed);
  T_OK(cgrid_geometry_create(m, "aero", 3, NA, xa, 3 * NA, ga));
  T_OK(cgrid_geometry_create(m, "structure", 3, NB, xb, 3 * NB, gb));
  T_OK(cgrid_model_associate(m, A, *ga, 1));
  T_OK(cgrid_model_associate(m, B, *ga, 1));
  T_OK(cgrid_model_associate(m, A, *gb, 1));
  cgrid_solve_opts o;
  cgrid_solve_opts_default(&o);
  o.rtol = 1e-12;
  T_OK(cgrid_model_set_solve_opts(m, &o));
  T_OK(cgrid_model_build(m));
  return m;
}

typedef struct {
  double *x, *jv, *vjp, *vjp2;
  int ndv;
} result;

static result run(cgrid_model m, int ngeom, cgrid_geometry *gs, int dim, unsigned long long seed) {
  result r;
  T_OK(cgrid_model_num_dvs(m, &r.ndv));
  size_t tot = 0;
  for (int i = 0; i < ngeom; i++) {
    const double *x;
    size_t np;
    T_OK(cgrid_geometry_coords(gs[i], 0, &x, &np));
    tot += np * dim;
  }
  r.x = calloc(tot, sizeof(double));
  r.jv = calloc(tot, sizeof(double));
  r.vjp = calloc(r.ndv, sizeof(double));
  r.vjp2 = calloc(r.ndv, sizeof(double));
  double *D = calloc(r.ndv, sizeof(double)), *u = calloc(tot, sizeof(double));
  for (int k = 0; k < r.ndv; k++) D[k] = 0.02 * (t_rand(&seed) - 0.5);
  for (size_t i = 0; i < tot; i++) u[i] = t_rand(&seed) - 0.5;
  T_OK(cgrid_model_deform(m, D, r.ndv));
  const double *seeds[2];
  size_t off = 0;
  for (int i = 0; i < ngeom; i++) {
    const double *xd;
    size_t np;
    T_OK(cgrid_geometry_coords(gs[i], 1, &xd, &np));
    memcpy(r.x + off, xd, np * dim * sizeof(double));
    T_OK(cgrid_model_jvp(m, gs[i], D, r.ndv, r.jv + off, np * dim));
    seeds[i] = u + off;
    off += np * dim;
  }
  T_OK(cgrid_model_vjp(m, ngeom, gs, seeds, r.vjp, r.ndv));
  T_OK(cgrid_model_vjp(m, ngeom, gs, seeds, r.vjp2, r.ndv));
  T_CHECK(!memcmp(r.vjp, r.vjp2, r.ndv * sizeof(double)), "VJP not bit-identical run to run");
  /* dot-product test on this backend */
  double lhs = fx_dot(u, r.jv, off), rhs = fx_dot(r.vjp, D, r.ndv);
  T_CHECK(fabs(lhs - rhs) <= 1e-12 * fabs(lhs), "dot-product test: %.17g vs %.17g", lhs, rhs);
  free(D);
  free(u);
  return r;
}

static void compare(const result *a, const result *b, size_t n, const char *what) {
  double dx = t_max_rel_diff(a->x, b->x, n), dj = t_max_rel_diff(a->jv, b->jv, n),
         dv = t_max_rel_diff(a->vjp, b->vjp, a->ndv);
  T_CHECK(dx <= 1e-12 && dj <= 1e-12 && dv <= 1e-12,
          "%s: ref vs OpenCL: coords %.3e, JVP %.3e, VJP %.3e (tolerance 1e-12)", what, dx, dj,
          dv);
  int same = !memcmp(a->vjp, b->vjp, a->ndv * sizeof(double));
  printf("%s: VJP ref vs OpenCL %s (max rel diff %.3e)\n", what,
         same ? "bit-identical" : "differ in rounding", dv);
}

int main(void) {
  cgrid_context ocl = t_opencl_context(), ref;
  T_OK(cgrid_context_create("ref", &ref));
  result rr, ro;
  cgrid_geometry g2r, g2o, gar, gbr, gao, gbo;
  cgrid_model m2r = fx_airfoil(ref, 8, NULL, &g2r), m2o = fx_airfoil(ocl, 8, NULL, &g2o);
  T_OK(cgrid_model_build(m2r));
  T_OK(cgrid_model_build(m2o));
  rr = run(m2r, 1, &g2r, 2, 77);
  ro = run(m2o, 1, &g2o, 2, 77);
  compare(&rr, &ro, 402, "2-D airfoil");

  cgrid_model m3r = model3d(ref, &gar, &gbr), m3o = model3d(ocl, &gao, &gbo);
  cgrid_geometry gr[2] = {gar, gbr}, go[2] = {gao, gbo};
  result qr = run(m3r, 2, gr, 3, 78), qo = run(m3o, 2, go, 3, 78);
  compare(&qr, &qo, 3 * 700, "3-D two grids");

  /* central differences of deform against the JVP (OpenCL) */
  int ndv = qo.ndv;
  double *D = calloc(ndv, sizeof(double)), *v = calloc(ndv, sizeof(double));
  double *xp = calloc(1500, sizeof(double)), jv[1500];
  unsigned long long seed = 4;
  for (int k = 0; k < ndv; k++) {
    D[k] = 0.01 * t_rand(&seed);
    v[k] = t_rand(&seed) - 0.5;
  }
  double h = 1e-4;
  for (int k = 0; k < ndv; k++) D[k] += h * v[k];
  T_OK(cgrid_model_deform(m3o, D, ndv));
  const double *x;
  T_OK(cgrid_geometry_coords(gao, 1, &x, NULL));
  memcpy(xp, x, 1500 * sizeof(double));
  for (int k = 0; k < ndv; k++) D[k] -= 2 * h * v[k];
  T_OK(cgrid_model_deform(m3o, D, ndv));
  T_OK(cgrid_geometry_coords(gao, 1, &x, NULL));
  T_OK(cgrid_model_jvp(m3o, gao, v, ndv, jv, 1500));
  double e = 0, s = 0;
  for (int i = 0; i < 1500; i++) {
    e = fmax(e, fabs((xp[i] - x[i]) / (2 * h) - jv[i]));
    s = fmax(s, fabs(jv[i]));
  }
  T_CHECK(s > 0 && e <= 1e-8 * s, "3-D JVP vs central difference: %.3e (scale %.3e)", e, s);
  free(D);
  free(v);
  free(xp);
  result *all[4] = {&rr, &ro, &qr, &qo};
  for (int i = 0; i < 4; i++) {
    free(all[i]->x);
    free(all[i]->jv);
    free(all[i]->vjp);
    free(all[i]->vjp2);
  }
  cgrid_model_destroy(&m2r);
  cgrid_model_destroy(&m2o);
  cgrid_model_destroy(&m3r);
  cgrid_model_destroy(&m3o);
  cgrid_context_destroy(&ocl);
  cgrid_context_destroy(&ref);
  return t_finish("test_model_parity");
}
