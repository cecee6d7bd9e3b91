/* Shared model set-ups for the model tests. */
#ifndef CGRID_MODEL_FIXTURES_H
#define CGRID_MODEL_FIXTURES_H

#include "test_util.h"

/* The paper's Fig. 3 set-up: NACA 0012 (201 points) in an ni x nj box (fx_airfoil: 21x11),
 * vertical design variables on jmin and jmax (nvar each, ends held), imin
 * and imax fixed. */
static inline cgrid_model fx_airfoil_grid(cgrid_context ctx, int ni, int nj, int nvar,
                                          cgrid_grid *gout, cgrid_geometry *geom_out) {
  cgrid_model m;
  T_OK(cgrid_model_create(ctx, &m));
  double af[402];
  T_OK(cgrid_naca4("0012", 201, af));
  cgrid_geometry geom;
  T_OK(cgrid_geometry_create(m, "airfoil", 2, 201, af, 402, &geom));
  int n[2] = {ni, nj};
  double lo[2] = {-0.25, -0.3}, hi[2] = {1.25, 0.3}, up[3] = {0, 1, 0};
  cgrid_grid g;
  T_OK(cgrid_grid_create_box(m, "box", 2, n, lo, hi, NULL, &g));
  T_OK(cgrid_grid_set_face_even(g, CGRID_JMIN, nvar));
  T_OK(cgrid_grid_set_face_even(g, CGRID_JMAX, nvar));
  T_OK(cgrid_grid_set_direction(g, CGRID_JMIN, CGRID_DIR_VECTOR, up, NULL));
  T_OK(cgrid_grid_set_direction(g, CGRID_JMAX, CGRID_DIR_VECTOR, up, NULL));
  T_OK(cgrid_model_associate(m, g, geom, 1));
  cgrid_solve_opts o;
  cgrid_solve_opts_default(&o);
  o.rtol = 1e-13;
  T_OK(cgrid_model_set_solve_opts(m, &o));
  if (gout) *gout = g;
  if (geom_out) *geom_out = geom;
  return m;
}

static inline cgrid_model fx_airfoil(cgrid_context ctx, int nvar, cgrid_grid *gout,
                                     cgrid_geometry *geom_out) {
  return fx_airfoil_grid(ctx, 21, 11, nvar, gout, geom_out);
}

/* np pseudo-random 3-D points in [0,1.5]x[0,1]x[0,1] (fixed seed 5): the
 * point cloud of the two-box models. */
static inline void fx_box_points(int np, double *x) {
  unsigned long long seed = 5;
  for (int p = 0; p < np; p++) {
    x[3 * p] = 1.5 * t_rand(&seed);
    x[3 * p + 1] = t_rand(&seed);
    x[3 * p + 2] = t_rand(&seed);
  }
}

/* Build m with the model-wide solver tolerance rtol; its number of design
 * variables. */
static inline int fx_build(cgrid_model m, double rtol) {
  cgrid_solve_opts o;
  cgrid_solve_opts_default(&o);
  o.rtol = rtol;
  T_OK(cgrid_model_set_solve_opts(m, &o));
  T_OK(cgrid_model_build(m));
  int ndv;
  T_OK(cgrid_model_num_dvs(m, &ndv));
  return ndv;
}

static inline double fx_dot(const double *a, const double *b, size_t n) {
  double s = 0;
  for (size_t i = 0; i < n; i++) s += a[i] * b[i];
  return s;
}

#endif
