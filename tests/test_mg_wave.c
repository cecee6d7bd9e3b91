/* The reference path's blocked multigrid cycle (CGRID_MG_BLOCKS=1) runs a
 * level's stages as one pass over its rows (the wavefront) where its sweeps
 * are in place and its last axis is not periodic; it gives the bits of the
 * same cycle stage by stage (CGRID_MG_WAVE=0): every dimension, weight
 * rule, axis ends (waves on some levels, not on others), scattered
 * Dirichlet nodes and an internal wall, both layouts, double and mixed
 * precision (9 to 70 rhs), forward and adjoint, a fixed cycle count,
 * tolerance mode, no pre- or no post-smoothing, and columns of a table
 * solved in place (the table build's path, from a zero start). The
 * wavefront is seen to run (the context's count of its passes). */
#include "cgrid_impl.h"
#include "test_util.h"

typedef struct {
  int dim, n[3];
  cgrid_end ends[6];
} config;

static void solve(cgrid_context ctx, const config *c, const double *x, const unsigned char *mask,
                  size_t nn, cgrid_weight w, double *u, int nrhs, const cgrid_solve_opts *o,
                  int adjoint, cgrid_solve_info *info) {
  cgrid_smoother s;
  T_OK(cgrid_smoother_create(ctx, c->dim, c->n, x, nn * c->dim, w, c->ends, mask, nn, &s));
  if (adjoint)
    T_OK(cgrid_smoother_solve_adjoint(s, nrhs, u, nn * nrhs, o, info));
  else
    T_OK(cgrid_smoother_solve(s, nrhs, u, nn * nrhs, o, info));
  cgrid_smoother_destroy(&s);
}

static int compared;

static void run(cgrid_context wave, cgrid_context flat, const config *c, cgrid_weight w,
                cgrid_layout layout, int nrhs, int mg_f32, unsigned long long *seed) {
  size_t nn = (size_t)c->n[0] * c->n[1] * (c->dim == 3 ? c->n[2] : 1);
  double *x = calloc(nn * c->dim, sizeof(double));
  unsigned char *mask = calloc(nn, 1);
  double *u0 = malloc(nn * nrhs * sizeof(double)), *a = malloc(nn * nrhs * sizeof(double)),
         *b = malloc(nn * nrhs * sizeof(double));
  for (size_t n = 0; n < nn; n++) {
    int i = n % c->n[0], j = (n / c->n[0]) % c->n[1], k = n / ((size_t)c->n[0] * c->n[1]);
    x[n * c->dim] = i * (1.0 + 0.05 * j) + 0.1 * t_rand(seed);
    x[n * c->dim + 1] = j * 0.7 + 0.2 * sin(0.4 * i) + 0.1 * t_rand(seed);
    if (c->dim == 3) x[n * c->dim + 2] = k * 1.3 + 0.01 * i + 0.1 * t_rand(seed);
    /* scattered Dirichlet nodes and a wall across the middle of axis 0 */
    mask[n] = t_rand(seed) < 0.03 || (i == c->n[0] / 2 && j > 1 && j < c->n[1] - 2);
  }
  for (size_t q = 0; q < nn * nrhs; q++) u0[q] = 2.0 * t_rand(seed) - 1.0;
  /* 3 cycles, tolerance mode, the adjoint, no pre-smoothing, no
   * post-smoothing, table columns from a zero start */
  for (int mode = 0; mode < 6; mode++) {
    cgrid_solve_opts o;
    cgrid_solve_opts_default(&o);
    o.solver = CGRID_SOLVER_MG;
    o.layout = layout;
    o.mg_f32 = mg_f32;
    o.rtol = mode == 1 || mode == 5 ? 1e-7 : 0;
    o.max_iters = mode == 1 || mode == 5 ? 1000 : 3;
    o.mg_pre = mode == 3 ? 0 : mode == 4 ? 1 : 0;
    o.mg_post = mode == 3 ? 3 : 0; /* both 0: the default 2 and 2 */
    cgrid_solve_info ia, ib;
    memcpy(a, u0, nn * nrhs * sizeof(double));
    if (mode == 5) /* the boundary data, zeros at unknowns: a table's columns */
      for (size_t n = 0; n < nn; n++)
        for (int q = 0; q < nrhs && !mask[n]; q++) a[n * nrhs + q] = 0;
    memcpy(b, a, nn * nrhs * sizeof(double));
    if (mode == 5) {
      int *cols = malloc(nrhs * sizeof(int));
      for (int q = 0; q < nrhs; q++) cols[q] = q;
      cgrid_cols ta = {a, (size_t)nrhs, cols}, tb = {b, (size_t)nrhs, cols};
      cgrid_smoother sa, sb;
      T_OK(cgrid_smoother_create(wave, c->dim, c->n, x, nn * c->dim, w, c->ends, mask, nn, &sa));
      T_OK(cgrid_smoother_create(flat, c->dim, c->n, x, nn * c->dim, w, c->ends, mask, nn, &sb));
      T_OK(cgrid_smoother_solve_cols(sa, nrhs, &ta, &o, &ia));
      T_OK(cgrid_smoother_solve_cols(sb, nrhs, &tb, &o, &ib));
      cgrid_smoother_destroy(&sa);
      cgrid_smoother_destroy(&sb);
      free(cols);
    } else {
      solve(wave, c, x, mask, nn, w, a, nrhs, &o, mode == 2, &ia);
      solve(flat, c, x, mask, nn, w, b, nrhs, &o, mode == 2, &ib);
    }
    T_CHECK(!memcmp(a, b, nn * nrhs * sizeof(double)) && ia.iterations == ib.iterations &&
                ia.rel_residual == ib.rel_residual,
            "dim %d n %dx%dx%d weight %d layout %d nrhs %d f32 %d mode %d: wavefront vs stage by "
            "stage differ (max rel %.3e, %d vs %d cycles)",
            c->dim, c->n[0], c->n[1], c->n[2], (int)w, (int)layout, nrhs, mg_f32, mode,
            t_max_rel_diff(a, b, nn * nrhs), ia.iterations, ib.iterations);
    T_CHECK(t_max_rel_diff(a, u0, nn * nrhs) > 1e-3, "the cycles changed nothing: an empty test");
    T_CHECK(ia.mixed == (nrhs >= 32 && mg_f32 >= 0), "nrhs %d f32 %d: mixed %d", nrhs, mg_f32,
            ia.mixed);
    T_CHECK((mode != 1 && mode != 5) || ia.rel_residual <= 1e-7, "tolerance mode %d: %.3e", mode,
            ia.rel_residual);
    compared++;
  }
  free(x);
  free(mask);
  free(u0);
  free(a);
  free(b);
}

int main(void) {
  setenv("CGRID_MG_BLOCKS", "1", 1);
  cgrid_context wave, flat;
  T_OK(cgrid_context_create("ref", &wave));
  setenv("CGRID_MG_WAVE", "0", 1);
  T_OK(cgrid_context_create("ref", &flat));
  unsetenv("CGRID_MG_WAVE");
  const cgrid_end P = CGRID_END_PERIODIC, N = CGRID_END_NEUMANN;
  const config cfg[] = {
      {2, {41, 23, 1}, {0, 0, 0, 0, 0, 0}},
      {2, {13, 9, 1}, {P, P, 0, N, 0, 0}},  /* axis 0 periodic of odd length: no wave */
      {2, {24, 17, 1}, {P, P, N, 0, 0, 0}}, /* even: waves, a Neumann end of the last axis */
      {2, {11, 12, 1}, {N, N, P, P, 0, 0}}, /* the last axis periodic: no wave */
      {3, {13, 11, 9}, {0, 0, 0, 0, 0, 0}},
      {3, {9, 12, 7}, {N, 0, P, P, 0, N}},
  };
  static const int nrhs[] = {9, 20, 40, 70};
  unsigned long long seed = 7;
  for (size_t c = 0; c < sizeof cfg / sizeof cfg[0]; c++)
    for (int w = 0; w < 3; w++)
      for (int l = 0; l < 2; l++) {
        int k = (int)(c + w + l) % 4;
        run(wave, flat, &cfg[c], (cgrid_weight)w, (cgrid_layout)l, nrhs[k], 0, &seed);
        if (k >= 2) /* 40 and 70 rhs again in double */
          run(wave, flat, &cfg[c], (cgrid_weight)w, (cgrid_layout)l, nrhs[k], -1, &seed);
      }
  T_CHECK(wave->mg_waves > 0 && flat->mg_waves == 0,
          "wavefront passes: %zu with CGRID_MG_WAVE, %zu without (want some, none)",
          wave->mg_waves, flat->mg_waves);
  printf("test_mg_wave: %d solves compared bit for bit, %zu wavefront passes\n", compared,
         wave->mg_waves);
  cgrid_context_destroy(&wave);
  cgrid_context_destroy(&flat);
  return t_finish("test_mg_wave");
}
