/* Every solver reaches the Jacobi-converged answer (1e-9) on a curvilinear
 * 3-D grid with a Neumann face, a periodic axis and internal Dirichlet
 * nodes, and in 2-D; SOR needs far fewer sweeps. */
#include "test_util.h"

static void problem(int dim, const int *n, double **x, unsigned char **mask, double **u0,
                    cgrid_end *ends, size_t *nn) {
  *nn = (size_t)n[0] * n[1] * (dim == 3 ? n[2] : 1);
  *x = calloc(*nn * dim, sizeof(double));
  *mask = calloc(*nn, 1);
  *u0 = calloc(*nn * 2, sizeof(double));
  for (size_t p = 0; p < *nn; p++) {
    int i = p % n[0], j = (p / n[0]) % n[1], k = p / ((size_t)n[0] * n[1]);
    double th = 2 * M_PI * i / n[0], r = 1.0 + 0.15 * j + 0.02 * sin(3 * th);
    (*x)[p * dim] = r * cos(th); /* i periodic around, j radial, k along */
    (*x)[p * dim + 1] = r * sin(th);
    if (dim == 3) (*x)[p * dim + 2] = 0.2 * k + 0.05 * sin(th) * k;
    (*mask)[p] = (i == 3 && j == n[1] / 2) || (i == n[0] / 2 && j == 2);
    (*u0)[2 * p] = (j == 0) ? cos(th) : (*mask)[p] ? 0.5 : (j == n[1] - 1 ? 0.2 * k : 0);
    (*u0)[2 * p + 1] = (j == 0) ? 1.0 : 0.0;
  }
  for (int e = 0; e < 6; e++) ends[e] = CGRID_END_DIRICHLET;
  ends[CGRID_IMIN] = ends[CGRID_IMAX] = CGRID_END_PERIODIC;
  if (dim == 3) ends[CGRID_KMAX] = CGRID_END_NEUMANN;
}

int main(void) {
  cgrid_context ctx = t_context();
  for (int dim = 2; dim <= 3; dim++)
    for (int w = 0; w < 3; w++) {
      int n[3] = {24, 9, 7};
      double *x, *u0;
      unsigned char *mask;
      cgrid_end ends[6];
      size_t nn;
      problem(dim, n, &x, &mask, &u0, ends, &nn);
      cgrid_smoother s;
      T_OK(cgrid_smoother_create(ctx, dim, n, x, nn * dim, (cgrid_weight)w, ends, mask, nn, &s));
      double *uj = malloc(nn * 2 * sizeof(double)), *us = malloc(nn * 2 * sizeof(double));
      memcpy(uj, u0, nn * 2 * sizeof(double));
      memcpy(us, u0, nn * 2 * sizeof(double));
      cgrid_solve_opts o;
      cgrid_solve_opts_default(&o);
      o.rtol = 1e-13;
      o.max_iters = 1000000;
      o.fail_unconverged = 1;
      o.solver = CGRID_SOLVER_JACOBI;
      cgrid_solve_info ij, is;
      T_OK(cgrid_smoother_solve(s, 2, uj, nn * 2, &o, &ij));
      o.solver = CGRID_SOLVER_SOR;
      T_OK(cgrid_smoother_solve(s, 2, us, nn * 2, &o, &is));
      double d = t_max_rel_diff(us, uj, nn * 2);
      T_CHECK(d <= 1e-9, "%d-D weight %d: SOR vs Jacobi converged answers differ by %.3e", dim, w,
              d);
      T_CHECK(is.iterations * 4 < ij.iterations, "%d-D weight %d: SOR took %d sweeps, Jacobi %d",
              dim, w, is.iterations, ij.iterations);
      for (size_t p = 0; p < nn; p++)
        if (mask[p]) T_CHECK(us[2 * p] == 0.5, "internal node %zu changed", p);
      if (dim == 3 && w == 1)
        printf("curvilinear 3-D fd: Jacobi %d sweeps, SOR %d sweeps (omega estimated)\n",
               ij.iterations, is.iterations);
      cgrid_smoother_destroy(&s);
      free(x);
      free(mask);
      free(u0);
      free(uj);
      free(us);
    }
  cgrid_solve_opts o;
  cgrid_solve_opts_default(&o);
  o.solver = CGRID_SOLVER_SOR;
  o.omega = 2.5;
  int n[2] = {5, 5};
  cgrid_end e[4] = {0};
  cgrid_smoother s;
  T_OK(cgrid_smoother_create(ctx, 2, n, NULL, 0, CGRID_WEIGHT_AVERAGE, e, NULL, 0, &s));
  double u[25] = {0};
  T_FAILS(cgrid_smoother_solve(s, 1, u, 25, &o, NULL), CGRID_ERR_INVALID_ARG, "omega must be in");
  cgrid_smoother_destroy(&s);
  cgrid_context_destroy(&ctx);
  return t_finish("test_solvers");
}
