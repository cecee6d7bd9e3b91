/* Every solver reaches the Jacobi-converged answer (1e-9) on a curvilinear
 * 3-D grid with a Neumann face, a periodic axis and internal Dirichlet
 * nodes, and in 2-D; SOR needs far fewer sweeps, multigrid far fewer
 * cycles; the adjoint solve passes the dot-product test with SOR and
 * multigrid on all three weight rules. The blocked multigrid cycle
 * (CGRID_MG_BLOCKS=1: blocks of 4 rhs cycled on their own, 10 rhs so that
 * one block is partial) reaches the same answer to 1e-9. */
#include "cgrid_impl.h" /* CGRID_MG_OMEGA: mg_omega's default */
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

/* The adjoint by the dot-product test: for the solution operator S (Dirichlet
 * values b -> smoothed field), <g, S b> = <S^T g, b> with b the Dirichlet
 * values of u0 and a fixed pseudo-random seed g. */
static void check_adjoint(cgrid_smoother s, const cgrid_solve_opts *o, const double *u0,
                          const double *us, const unsigned char *mask, size_t nn, int dim, int w,
                          const char *name) {
  double *g = malloc(nn * 2 * sizeof(double));
  unsigned seed = 12345;
  for (size_t p = 0; p < nn * 2; p++) {
    seed = seed * 1103515245u + 12345u;
    g[p] = (double)(seed >> 8) / (1u << 24) - 0.5;
  }
  double lhs = 0, rhs = 0, scale = 0;
  for (size_t p = 0; p < nn * 2; p++) {
    lhs += g[p] * us[p];
    scale += fabs(g[p] * us[p]);
  }
  cgrid_solve_info info;
  T_OK(cgrid_smoother_solve_adjoint(s, 2, g, nn * 2, o, &info));
  int outside = 0;
  for (size_t p = 0; p < nn; p++) {
    size_t j = (p / 24) % 9, k = p / (24 * 9);
    int dir = mask[p] || j == 0 || j == 8 || (dim == 3 && k == 0);
    for (int r = 0; r < 2; r++) {
      if (dir)
        rhs += g[2 * p + r] * u0[2 * p + r];
      else
        outside |= g[2 * p + r] != 0;
    }
  }
  T_CHECK(!outside, "%d-D weight %d %s: adjoint is nonzero at an unknown node", dim, w, name);
  T_CHECK(fabs(lhs - rhs) <= 1e-9 * scale, "%d-D weight %d %s: <g,Sb> %.15e vs <S^T g,b> %.15e",
          dim, w, name, lhs, rhs);
  free(g);
}

/* The Jacobi answer (2 rhs) scaled by 1..nrhs/2 as nrhs rhs, solved by
 * blocks: 10 rhs (blocks of 4, double), 40 (blocks of 8) and 64 with float
 * corrections (mixed precision, mg_f32 0) and in double (mg_f32 -1). The
 * cycles to rtol; returned in *cycles. */
static void check_blocked(cgrid_context cb, int dim, const int *n, const double *x, int w,
                          const cgrid_end *ends, const unsigned char *mask, const double *u0,
                          const double *uj, size_t nn, int nrhs, int mg_f32, int *cycles) {
  cgrid_smoother s;
  T_OK(cgrid_smoother_create(cb, dim, n, x, nn * dim, (cgrid_weight)w, ends, mask, nn, &s));
  double *u = malloc(nn * nrhs * sizeof(double));
  for (size_t p = 0; p < nn; p++)
    for (int q = 0; q < nrhs; q++) u[p * nrhs + q] = (q / 2 + 1) * u0[2 * p + q % 2];
  cgrid_solve_opts o;
  cgrid_solve_opts_default(&o);
  o.rtol = 1e-13;
  o.fail_unconverged = 1;
  o.mg_f32 = mg_f32;
  cgrid_solve_info info;
  T_OK(cgrid_smoother_solve(s, nrhs, u, nn * nrhs, &o, &info));
  double d = 0, scale = 0;
  for (size_t p = 0; p < nn; p++)
    for (int q = 0; q < nrhs; q++) {
      double ref = (q / 2 + 1) * uj[2 * p + q % 2];
      d = fmax(d, fabs(u[p * nrhs + q] - ref));
      scale = fmax(scale, fabs(ref));
    }
  int mixed = nrhs >= 32 && mg_f32 >= 0; /* float vectors of 8: blocks of 8 rhs at least */
  T_CHECK(d <= 1e-9 * scale,
          "%d-D weight %d, %d rhs, mixed %d: blocked multigrid vs Jacobi differ by %.3e", dim, w,
          nrhs, mixed, d / scale);
  T_CHECK(info.iterations <= 40 && info.fallback_sweeps == 0 && info.mixed == mixed,
          "%d-D weight %d, %d rhs: blocked multigrid %d cycles, %d fallback sweeps, mixed %d (want "
          "%d)",
          dim, w, nrhs, info.iterations, info.fallback_sweeps, info.mixed, mixed);
  *cycles = info.iterations;
  cgrid_smoother_destroy(&s);
  free(u);
}

int main(void) {
  cgrid_context ctx = t_context(), cb;
  setenv("CGRID_MG_BLOCKS", "1", 1);
  T_OK(cgrid_context_create(NULL, &cb));
  unsetenv("CGRID_MG_BLOCKS");
  static const char *const names[] = {"Jacobi", "SOR", "multigrid"};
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
      double *u[3];
      cgrid_solve_info info[3];
      cgrid_solve_opts o;
      cgrid_solve_opts_default(&o);
      o.rtol = 1e-13;
      o.max_iters = 1000000;
      o.fail_unconverged = 1;
      for (int k = 0; k < 3; k++) {
        u[k] = malloc(nn * 2 * sizeof(double));
        memcpy(u[k], u0, nn * 2 * sizeof(double));
        o.solver = (cgrid_solver)k;
        T_OK(cgrid_smoother_solve(s, 2, u[k], nn * 2, &o, &info[k]));
      }
      for (int k = 1; k < 3; k++) {
        double d = t_max_rel_diff(u[k], u[0], nn * 2);
        T_CHECK(d <= 1e-9, "%d-D weight %d: %s vs Jacobi converged answers differ by %.3e", dim, w,
                names[k], d);
        for (size_t p = 0; p < nn; p++)
          if (mask[p]) T_CHECK(u[k][2 * p] == 0.5, "%s: internal node %zu changed", names[k], p);
      }
      T_CHECK(info[1].iterations * 4 < info[0].iterations,
              "%d-D weight %d: SOR took %d sweeps, "
              "Jacobi %d",
              dim, w, info[1].iterations, info[0].iterations);
      T_CHECK(info[2].levels >= 2 && info[2].fallback_sweeps == 0 && info[2].iterations <= 40,
              "%d-D weight %d: multigrid %d cycles on %d levels (%d SOR fallback sweeps)", dim, w,
              info[2].iterations, info[2].levels, info[2].fallback_sweeps);
      printf("%d-D %s: Jacobi %d sweeps, SOR %d sweeps, multigrid %d V(2,2) cycles on %d levels\n",
             dim,
             w == 0   ? "average"
             : w == 1 ? "fd"
                      : "idw",
             info[0].iterations, info[1].iterations, info[2].iterations, info[2].levels);
      for (int k = 1; k < 3; k++) {
        o.solver = (cgrid_solver)k;
        check_adjoint(s, &o, u0, u[2], mask, nn, dim, w, names[k]);
      }
      int cyc10, cyc40, cycm, cycd;
      check_blocked(cb, dim, n, x, w, ends, mask, u0, u[0], nn, 10, 0, &cyc10);
      check_blocked(cb, dim, n, x, w, ends, mask, u0, u[0], nn, 40, 0, &cyc40);
      check_blocked(cb, dim, n, x, w, ends, mask, u0, u[0], nn, 64, 0, &cycm);
      check_blocked(cb, dim, n, x, w, ends, mask, u0, u[0], nn, 64, -1, &cycd);
      /* float corrections, double residuals: the double cycle's convergence */
      T_CHECK(cycm <= cycd + 1 && cyc40 <= cyc10 + 1,
              "%d-D weight %d: mixed-precision cycles %d (64 rhs) and %d (40) vs double %d and %d",
              dim, w, cycm, cyc40, cycd, cyc10);
      printf(
          "%d-D %s: blocked multigrid to 1e-13: %d cycles in double (10 rhs), %d mixed (40 rhs), "
          "%d mixed and %d double (64 rhs)\n",
          dim,
          w == 0   ? "average"
          : w == 1 ? "fd"
                   : "idw",
          cyc10, cyc40, cycm, cycd);
      cgrid_smoother_destroy(&s);
      free(x);
      free(mask);
      free(u0);
      for (int k = 0; k < 3; k++) free(u[k]);
    }
  /* grid independence: 16x the nodes, at most 2 more cycles to 1e-10 */
  int cyc[2], cyc1[2];
  for (int r = 0; r < 2; r++) {
    int n[2] = {r ? 201 : 51, r ? 81 : 21};
    size_t nn = (size_t)n[0] * n[1];
    cgrid_end e[4] = {CGRID_END_DIRICHLET, CGRID_END_DIRICHLET, CGRID_END_DIRICHLET,
                      CGRID_END_NEUMANN};
    cgrid_smoother s;
    T_OK(cgrid_smoother_create(ctx, 2, n, NULL, 0, CGRID_WEIGHT_AVERAGE, e, NULL, 0, &s));
    double *u = calloc(nn, sizeof(double));
    for (int i = 0; i < n[0]; i++)
      u[i] = sin(M_PI * i / (n[0] - 1)) + 0.3 * sin(7 * M_PI * i / (n[0] - 1));
    cgrid_solve_opts o;
    cgrid_solve_opts_default(&o);
    o.fail_unconverged = 1;
    double *u1 = malloc(nn * sizeof(double));
    memcpy(u1, u, nn * sizeof(double));
    cgrid_solve_info info;
    T_OK(cgrid_smoother_solve(s, 1, u, nn, &o, &info));
    cyc[r] = info.iterations;
    o.mg_omega = 1.0; /* plain Gauss-Seidel sweeps: the same answer, more cycles */
    T_OK(cgrid_smoother_solve(s, 1, u1, nn, &o, &info));
    cyc1[r] = info.iterations;
    double d = t_max_rel_diff(u1, u, nn);
    /* both stop at a 1e-10 residual reduction: their errors are ~1e-9 */
    T_CHECK(d <= 1e-8, "multigrid omega 1.0 vs %g: answers differ by %.3e", CGRID_MG_OMEGA, d);
    cgrid_smoother_destroy(&s);
    free(u);
    free(u1);
  }
  T_CHECK(cyc[1] <= cyc[0] + 2, "multigrid: %d cycles on 51x21, %d on 201x81", cyc[0], cyc[1]);
  T_CHECK(cyc[0] < cyc1[0] && cyc[1] < cyc1[1],
          "multigrid relaxation %g: %d and %d cycles, not fewer than Gauss-Seidel's %d and %d",
          CGRID_MG_OMEGA, cyc[0], cyc[1], cyc1[0], cyc1[1]);
  printf("multigrid to 1e-10: %d cycles on 51x21, %d on 201x81 (omega 1.0: %d and %d)\n", cyc[0],
         cyc[1], cyc1[0], cyc1[1]);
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
  o.omega = 0;
  o.solver = CGRID_SOLVER_MG;
  o.mg_omega = 2.0;
  T_FAILS(cgrid_smoother_solve(s, 1, u, 25, &o, NULL), CGRID_ERR_INVALID_ARG,
          "mg_omega must be in (0, 2)");
  cgrid_smoother_destroy(&s);
  cgrid_context_destroy(&ctx);
  cgrid_context_destroy(&cb);
  return t_finish("test_solvers");
}
