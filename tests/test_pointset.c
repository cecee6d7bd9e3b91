/* cgrid_model_add_points: a point set added to a built model deforms,
 * differentiates and reports exactly (same bits) as the same points made a
 * geometry before the build; refused inputs leave the model unchanged. */
#include "model_fixtures.h"

#define NP 300

/* NP points in the box around the airfoil, some of them on the grid's
 * outer faces, one outside (it stays put). */
static void structure_points(double *x) {
  unsigned long long seed = 11;
  for (int p = 0; p < NP; p++) {
    x[2 * p] = -0.25 + 1.5 * t_rand(&seed);
    x[2 * p + 1] = -0.3 + 0.6 * t_rand(&seed);
  }
  x[0] = -0.25; /* on imin */
  x[3] = 0.3;   /* on jmax */
  x[4] = 2.0;   /* outside */
  x[5] = 0.0;
}

int main(void) {
  cgrid_context ctx;
  T_OK(cgrid_context_create(NULL, &ctx));
  double xs[2 * NP];
  structure_points(xs);

  /* reference: the points are a geometry of the build */
  cgrid_grid ga;
  cgrid_model a = fx_airfoil(ctx, 8, &ga, NULL);
  cgrid_geometry pa;
  T_OK(cgrid_geometry_create(a, "structure", 2, NP, xs, 2 * NP, &pa));
  T_OK(cgrid_model_associate(a, ga, pa, 1));
  T_OK(cgrid_model_build(a));

  /* the same points added after the build */
  cgrid_grid gb;
  cgrid_model b = fx_airfoil(ctx, 8, &gb, NULL);
  cgrid_geometry pb;
  T_FAILS(cgrid_model_add_points(b, "structure", 2, NP, xs, 2 * NP, 0, NULL, &pb), CGRID_ERR_STATE,
          "not built");
  T_OK(cgrid_model_build(b));
  int ng0;
  T_OK(cgrid_model_num_geometries(b, &ng0));
  double far[4] = {5, 5, 6, 6}, nan2[4] = {0, 0, NAN, 0};
  T_FAILS(cgrid_model_add_points(b, "far", 2, 2, far, 4, 1, &gb, &pb), CGRID_ERR_NO_POINTS,
          "no point inside control grid 'box'");
  T_FAILS(cgrid_model_add_points(b, "far", 2, 2, far, 4, 0, NULL, &pb), CGRID_ERR_NO_POINTS,
          "any control grid");
  T_FAILS(cgrid_model_add_points(b, "airfoil", 2, NP, xs, 2 * NP, 0, NULL, &pb),
          CGRID_ERR_DUPLICATE, "already exists");
  T_FAILS(cgrid_model_add_points(b, "bad", 2, 2, nan2, 4, 0, NULL, &pb), CGRID_ERR_NOT_FINITE,
          "point 1");
  T_FAILS(cgrid_model_add_points(b, "bad", 3, NP / 3, xs, 3 * (NP / 3), 1, &gb, &pb),
          CGRID_ERR_INVALID_ARG, "is 3-D but control grid 'box' is 2-D");
  int ng;
  T_OK(cgrid_model_num_geometries(b, &ng));
  T_CHECK(ng == ng0, "refused point sets left %d geometries, expected %d", ng, ng0);
  T_OK(cgrid_model_add_points(b, "structure", 2, NP, xs, 2 * NP, 0, NULL, &pb));
  cgrid_location_report ra, rb;
  T_OK(cgrid_model_location_report(a, ga, pa, &ra));
  T_OK(cgrid_model_location_report(b, gb, pb, &rb));
  T_CHECK(ra.inside == rb.inside && ra.on_face == rb.on_face && ra.outside == rb.outside &&
              rb.outside == 1,
          "location: build %zu/%zu/%zu, added %zu/%zu/%zu (inside/on face/outside)", ra.inside,
          ra.on_face, ra.outside, rb.inside, rb.on_face, rb.outside);

  int ndv;
  T_OK(cgrid_model_num_dvs(b, &ndv));
  double D[16], u[2 * NP], ja[2 * NP], jb[2 * NP], va[16], vb[16];
  unsigned long long seed = 3;
  for (int k = 0; k < ndv; k++) D[k] = 0.02 * (t_rand(&seed) - 0.5);
  for (int i = 0; i < 2 * NP; i++) u[i] = t_rand(&seed) - 0.5;
  T_OK(cgrid_model_deform(a, D, ndv));
  T_OK(cgrid_model_deform(b, D, ndv));
  const double *xa, *xb;
  T_OK(cgrid_geometry_coords(pa, 1, &xa, NULL));
  T_OK(cgrid_geometry_coords(pb, 1, &xb, NULL));
  /* exact: the same interpolation data and the same kernels */
  T_CHECK(!memcmp(xa, xb, sizeof xs), "deformed points differ, max rel %.3g (tolerance: 0)",
          t_max_rel_diff(xb, xa, 2 * NP));
  T_CHECK(xb[4] == 2.0 && xb[5] == 0.0, "the point outside moved to (%g, %g)", xb[4], xb[5]);
  double moved = 0;
  for (int i = 0; i < 2 * NP; i++) moved = fmax(moved, fabs(xb[i] - xs[i]));
  T_CHECK(moved > 1e-4, "largest displacement %.3g: the point set did not move", moved);
  T_OK(cgrid_model_jvp(a, pa, D, ndv, ja, 2 * NP));
  T_OK(cgrid_model_jvp(b, pb, D, ndv, jb, 2 * NP));
  T_CHECK(!memcmp(ja, jb, sizeof ja), "JVPs differ (tolerance: 0)");
  const double *ua[1] = {u};
  T_OK(cgrid_model_vjp(a, 1, &pa, ua, va, ndv));
  T_OK(cgrid_model_vjp(b, 1, &pb, ua, vb, ndv));
  T_CHECK(!memcmp(va, vb, ndv * sizeof(double)), "VJPs differ (tolerance: 0)");
  static double Ja[2 * NP * 16], Jb[2 * NP * 16];
  T_OK(cgrid_model_jacobian(a, pa, Ja, 2 * NP * ndv));
  T_OK(cgrid_model_jacobian(b, pb, Jb, 2 * NP * ndv));
  T_CHECK(!memcmp(Ja, Jb, 2 * NP * ndv * sizeof(double)), "Jacobians differ (tolerance: 0)");
  /* the airfoil still deforms as before the point set came */
  cgrid_geometry afa, afb;
  T_OK(cgrid_model_find_geometry(a, "airfoil", &afa));
  T_OK(cgrid_model_find_geometry(b, "airfoil", &afb));
  T_OK(cgrid_geometry_coords(afa, 1, &xa, NULL));
  T_OK(cgrid_geometry_coords(afb, 1, &xb, NULL));
  T_CHECK(!memcmp(xa, xb, 402 * sizeof(double)), "airfoil differs after adding points");
  cgrid_model_destroy(&a);
  cgrid_model_destroy(&b);
  cgrid_context_destroy(&ctx);
  return t_failures ? 1 : 0;
}
