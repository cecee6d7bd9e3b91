/* Face smoothing (3-D): the tip face's edges carry the linear interpolation
 * of the design points on them, its interior satisfies the 2-D discrete
 * equation to the solver tolerance, and only perimeter points are design
 * variables; face smoothing on a 2-D grid is refused. */
#include "model_fixtures.h"

int main(void) {
  cgrid_context ctx = t_context();
  cgrid_model m;
  T_OK(cgrid_model_create(ctx, &m));
  int n[3] = {21, 11, 11};
  double lo[3] = {-0.25, -0.3, 0}, hi[3] = {1.25, 0.3, 3}, up[3] = {0, 1, 0};
  cgrid_grid g;
  T_OK(cgrid_grid_create_box(m, "w", 3, n, lo, hi, NULL, &g));
  const double s6[6] = {0, 0.2, 0.4, 0.6, 0.8, 1}, s2[2] = {0, 1};
  T_OK(cgrid_grid_set_axis_stations(g, 0, 6, s6));
  T_OK(cgrid_grid_set_axis_stations(g, 1, 6, s6));
  T_OK(cgrid_grid_set_axis_stations(g, 2, 2, s2));
  for (int f = 0; f < 6; f++) {
    if (f == CGRID_KMIN) continue;
    T_OK(cgrid_grid_set_face(g, (cgrid_face)f, CGRID_FACE_DESIGN));
    T_OK(cgrid_grid_set_direction(g, (cgrid_face)f, CGRID_DIR_VECTOR, up, NULL));
  }
  T_OK(cgrid_grid_set_face_smoothing(g, CGRID_KMAX, 1));
  double pt[3] = {0.5, 0, 1.5};
  cgrid_geometry geom;
  T_OK(cgrid_geometry_create(m, "p", 3, 1, pt, 3, &geom));
  T_OK(cgrid_model_associate(m, g, geom, 1));
  T_OK(cgrid_model_build(m));
  int ndv;
  T_OK(cgrid_model_num_dvs(m, &ndv));
  T_CHECK(ndv == 20, "smoothed tip: %d design variables, expected the 20 perimeter points", ndv);
  double *D = calloc(ndv, sizeof(double)), s[3];
  unsigned long long seed = 12;
  for (int k = 0; k < ndv; k++) D[k] = t_rand(&seed) - 0.5;
  T_OK(cgrid_model_deform(m, D, ndv));
  const double *F;
  T_OK(cgrid_grid_perturbation(g, &F));
  /* the edge j = 0 of the tip: linear in s_i through the points (s_i, 0, 1) */
  double es[6], ev[6];
  int ne = 0;
  for (int k = 0; k < ndv; k++) {
    cgrid_grid gk;
    T_OK(cgrid_model_dv_location(m, k, &gk, s));
    if (s[1] == 0 && s[2] == 1 && ne < 6) {
      es[ne] = s[0];
      ev[ne++] = D[k];
    }
  }
  T_CHECK(ne == 6, "the tip's j = 0 edge has %d design points, expected 6", ne);
  for (int a = 0; a < ne; a++) /* by station (numbering visits faces, not stations, in order) */
    for (int b = a + 1; b < ne; b++)
      if (es[b] < es[a]) {
        double t = es[a];
        es[a] = es[b];
        es[b] = t;
        t = ev[a];
        ev[a] = ev[b];
        ev[b] = t;
      }
  double eerr = 0;
  for (int i = 0; i < 21; i++) {
    double si = i / 20.0, want = 0;
    for (int q = 0; q + 1 < ne; q++)
      if (si >= es[q] - 1e-15 && si <= es[q + 1] + 1e-15)
        want = ev[q] + (ev[q + 1] - ev[q]) * (si - es[q]) / (es[q + 1] - es[q]);
    size_t node = i + 21 * (0 + 11 * 10);
    eerr = fmax(eerr, fabs(F[3 * node + 1] - want));
  }
  T_CHECK(eerr <= 1e-14, "tip edge is not the linear interpolation of its points (%.3e)", eerr);
  /* inside the tip: the 2-D discrete equation */
  double res = 0, scale = 0;
  for (int j = 1; j < 10; j++)
    for (int i = 1; i < 20; i++) {
      size_t c = i + 21 * (j + 11 * 10);
      double avg = 0.25 * (F[3 * (c - 1) + 1] + F[3 * (c + 1) + 1] + F[3 * (c - 21) + 1] +
                           F[3 * (c + 21) + 1]);
      res = fmax(res, fabs(F[3 * c + 1] - avg));
      scale = fmax(scale, fabs(F[3 * c + 1]));
    }
  T_CHECK(scale > 1e-3 && res <= 1e-9 * scale, "tip interior residual %.3e (scale %.3e)", res,
          scale);
  free(D);
  cgrid_model_destroy(&m);
  /* 2-D: refused */
  T_OK(cgrid_model_create(ctx, &m));
  int n2[2] = {5, 5};
  double l2[2] = {0, 0}, h2[2] = {1, 1};
  T_OK(cgrid_grid_create_box(m, "flat", 2, n2, l2, h2, NULL, &g));
  T_FAILS(cgrid_grid_set_face_smoothing(g, CGRID_JMAX, 1), CGRID_ERR_INVALID_ARG,
          "face smoothing needs a 3-D grid");
  cgrid_model_destroy(&m);
  cgrid_context_destroy(&ctx);
  return t_finish("test_face_smoothing");
}
