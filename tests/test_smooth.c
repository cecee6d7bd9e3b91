/* The smoothing engine's defining properties (docs/numerics.md section 4), on the
 * backend chosen by $CGRID_DEVICE. */
#include "test_util.h"

typedef struct {
  int dim, n[3];
  size_t nn;
  double *x;  /* coordinates */
  cgrid_end ends[6];
} grid;

/* Uniform rectilinear box with spacings h[], optionally bent (curvilinear). */
static grid make_grid(int dim, int ni, int nj, int nk, const double *h, double bend) {
  grid g = {dim, {ni, nj, dim == 3 ? nk : 1}, 0, NULL, {0}};
  g.nn = (size_t)ni * nj * g.n[2];
  g.x = calloc(g.nn * dim, sizeof(double));
  for (size_t n = 0; n < g.nn; n++) {
    int i = n % ni, j = (n / ni) % nj, k = n / ((size_t)ni * nj);
    double x = i * h[0], y = j * h[1], z = dim == 3 ? k * h[2] : 0;
    g.x[n * dim + 0] = x + bend * sin(1.3 * y + 0.7 * z);
    g.x[n * dim + 1] = y + bend * x * x;
    if (dim == 3) g.x[n * dim + 2] = z + bend * cos(x);
  }
  return g;
}

static double solve(cgrid_context ctx, const grid *g, cgrid_weight w, double *u, int nrhs,
                    double rtol) {
  cgrid_smoother s;
  T_OK(cgrid_smoother_create(ctx, g->dim, g->n, g->x, g->nn * g->dim, w, g->ends, NULL, 0, &s));
  cgrid_solve_opts o;
  cgrid_solve_opts_default(&o);
  o.rtol = rtol;
  o.max_iters = 400000;
  o.fail_unconverged = 1;
  cgrid_solve_info info;
  T_OK(cgrid_smoother_solve(s, nrhs, u, g->nn * nrhs, &o, &info));
  cgrid_smoother_destroy(&s);
  return info.rel_residual;
}

static int on_dirichlet_boundary(const grid *g, size_t n) {
  int ijk[3] = {(int)(n % g->n[0]), (int)((n / g->n[0]) % g->n[1]),
                (int)(n / ((size_t)g->n[0] * g->n[1]))};
  for (int a = 0; a < g->dim; a++)
    if ((ijk[a] == 0 && g->ends[2 * a] == CGRID_END_DIRICHLET) ||
        (ijk[a] == g->n[a] - 1 && g->ends[2 * a + 1] == CGRID_END_DIRICHLET))
      return 1;
  return 0;
}

/* Constant boundary data: the constant everywhere, every weight rule,
 * straight and bent grids. */
static void test_constant(cgrid_context ctx) {
  const double h[3] = {0.1, 0.25, 0.2};
  for (int dim = 2; dim <= 3; dim++)
    for (int w = 0; w < 3; w++) {
      grid g = make_grid(dim, 9, 7, 6, h, 0.03);
      double *u = calloc(g.nn, sizeof(double));
      for (size_t n = 0; n < g.nn; n++) u[n] = on_dirichlet_boundary(&g, n) ? 3.25 : 0.0;
      solve(ctx, &g, (cgrid_weight)w, u, 1, 1e-13);
      double err = 0;
      for (size_t n = 0; n < g.nn; n++) err = fmax(err, fabs(u[n] - 3.25));
      T_CHECK(err <= 1e-11, "dim %d weight %d: constant error %.3e > 1e-11", dim, w, err);
      free(u);
      free(g.x);
    }
}

/* Linear boundary data on uniform rectilinear grids: the linear field in
 * the interior to 1e-10 for average and fd (several rhs in one batch). */
static void test_linear(cgrid_context ctx) {
  const double h[3] = {0.1, 0.25, 0.2};
  for (int dim = 2; dim <= 3; dim++)
    for (int w = 0; w < 2; w++) {
      grid g = make_grid(dim, dim == 2 ? 17 : 9, dim == 2 ? 13 : 8, 7, h, 0.0);
      const int nrhs = 3;
      double *u = calloc(g.nn * nrhs, sizeof(double)), *ex = calloc(g.nn * nrhs, sizeof(double));
      for (size_t n = 0; n < g.nn; n++)
        for (int r = 0; r < nrhs; r++) {
          const double *x = g.x + n * dim;
          double f = 1.0 + (r + 1) * x[0] - 2.0 * x[1] + (dim == 3 ? (0.5 + r) * x[2] : 0.0);
          ex[n * nrhs + r] = f;
          u[n * nrhs + r] = on_dirichlet_boundary(&g, n) ? f : 0.0;
        }
      solve(ctx, &g, (cgrid_weight)w, u, nrhs, 1e-14);
      double err = t_max_rel_diff(u, ex, g.nn * nrhs);
      T_CHECK(err <= 1e-10, "dim %d weight %d: linear field error %.3e > 1e-10", dim, w, err);
      free(u);
      free(ex);
      free(g.x);
    }
}

/* Discrete maximum principle: random boundary data on a bent grid, every
 * rule; no interior value outside [min, max] of the boundary values. */
static void test_max_principle(cgrid_context ctx) {
  const double h[3] = {0.1, 0.1, 0.1};
  unsigned long long seed = 42;
  for (int dim = 2; dim <= 3; dim++)
    for (int w = 0; w < 3; w++) {
      grid g = make_grid(dim, 11, 9, 7, h, 0.05);
      double *u = calloc(g.nn, sizeof(double)), lo = INFINITY, hi = -INFINITY;
      for (size_t n = 0; n < g.nn; n++)
        if (on_dirichlet_boundary(&g, n)) {
          u[n] = 4.0 * t_rand(&seed) - 1.0;
          lo = fmin(lo, u[n]);
          hi = fmax(hi, u[n]);
        }
      solve(ctx, &g, (cgrid_weight)w, u, 1, 1e-12);
      double tol = 1e-13 * (hi - lo);
      for (size_t n = 0; n < g.nn; n++)
        if (u[n] < lo - tol || u[n] > hi + tol) {
          T_CHECK(0, "dim %d weight %d: node %zu value %.17g outside [%.17g, %.17g]", dim, w, n,
                  u[n], lo, hi);
          break;
        }
      free(u);
      free(g.x);
    }
}

/* Periodic axis: an annulus (i periodic around, j radial), inner ring 1,
 * outer ring 0: the solution does not depend on i, and with average weights
 * it is linear in j. Data cos(theta) on the inner ring: mirror symmetry. */
static void test_periodic(cgrid_context ctx) {
  const int ni = 24, nj = 9;
  grid g = {2, {ni, nj, 1}, (size_t)ni * nj, NULL, {0}};
  g.x = calloc(g.nn * 2, sizeof(double));
  g.ends[0] = g.ends[1] = CGRID_END_PERIODIC;
  for (int j = 0; j < nj; j++)
    for (int i = 0; i < ni; i++) {
      double th = 2 * M_PI * i / ni, r = 1.0 + 0.5 * j;
      g.x[2 * (i + ni * j)] = r * cos(th);
      g.x[2 * (i + ni * j) + 1] = r * sin(th);
    }
  for (int w = 0; w < 3; w++) {
    double *u = calloc(g.nn * 2, sizeof(double));
    for (int i = 0; i < ni; i++) {
      u[2 * i] = 1.0;
      u[2 * i + 1] = cos(2 * M_PI * i / ni);
    }
    solve(ctx, &g, (cgrid_weight)w, u, 2, 1e-13);
    double dev = 0, lin = 0, sym = 0;
    for (int j = 0; j < nj; j++)
      for (int i = 0; i < ni; i++) {
        dev = fmax(dev, fabs(u[2 * (i + ni * j)] - u[2 * (ni * j)]));
        lin = fmax(lin, fabs(u[2 * (i + ni * j)] - (1.0 - (double)j / (nj - 1))));
        sym = fmax(sym, fabs(u[2 * (i + ni * j) + 1] - u[2 * ((ni - i) % ni + ni * j) + 1]));
      }
    T_CHECK(dev <= 1e-11, "weight %d: periodic solution varies around the ring by %.3e", w, dev);
    T_CHECK(sym <= 1e-11, "weight %d: cos(theta) data not mirror-symmetric: %.3e", w, sym);
    if (w == CGRID_WEIGHT_AVERAGE)
      T_CHECK(lin <= 1e-10, "average: periodic radial solution not linear in j: %.3e", lin);
    /* the seam: node ni-1 neighbours node 0, so the ring row is smooth */
    T_CHECK(u[2 * (ni - 1 + ni * 4) + 1] > 0.0, "weight %d: seam value has the wrong sign", w);
    free(u);
  }
  free(g.x);
}

/* Neumann faces: 2-D with imin and imax Neumann, linear data on jmin/jmax
 * gives the 1-D solution; 3-D with imin Neumann and data linear in (y,z)
 * gives that linear field. */
static void test_neumann(cgrid_context ctx) {
  const double h[3] = {0.1, 0.2, 0.15};
  for (int w = 0; w < 2; w++) {
    grid g = make_grid(2, 12, 10, 1, h, 0.0);
    g.ends[CGRID_IMIN] = g.ends[CGRID_IMAX] = CGRID_END_NEUMANN;
    double *u = calloc(g.nn, sizeof(double)), err = 0;
    for (size_t n = 0; n < g.nn; n++)
      if (on_dirichlet_boundary(&g, n)) u[n] = 2.0 - 3.0 * g.x[2 * n + 1];
    solve(ctx, &g, (cgrid_weight)w, u, 1, 1e-14);
    for (size_t n = 0; n < g.nn; n++) err = fmax(err, fabs(u[n] - (2.0 - 3.0 * g.x[2 * n + 1])));
    T_CHECK(err <= 1e-10, "2-D weight %d: Neumann 1-D solution error %.3e", w, err);
    free(u);
    free(g.x);

    g = make_grid(3, 8, 7, 6, h, 0.0);
    g.ends[CGRID_IMIN] = CGRID_END_NEUMANN;
    u = calloc(g.nn, sizeof(double));
    err = 0;
    for (size_t n = 0; n < g.nn; n++)
      if (on_dirichlet_boundary(&g, n)) u[n] = 0.5 + g.x[3 * n + 1] - 2 * g.x[3 * n + 2];
    solve(ctx, &g, (cgrid_weight)w, u, 1, 1e-14);
    for (size_t n = 0; n < g.nn; n++)
      err = fmax(err, fabs(u[n] - (0.5 + g.x[3 * n + 1] - 2 * g.x[3 * n + 2])));
    T_CHECK(err <= 1e-10, "3-D weight %d: Neumann face linear solution error %.3e", w, err);
    /* a Neumann face is not Dirichlet: its nodes were solved for */
    free(u);
    free(g.x);
  }
}

/* Internal Dirichlet nodes keep their values exactly; the fixed-count
 * mode runs exactly that many iterations. */
static void test_mask_and_count(cgrid_context ctx) {
  int n[2] = {9, 9};
  cgrid_end ends[4] = {0, 0, 0, 0};
  unsigned char mask[81] = {0};
  mask[4 + 9 * 4] = 1;
  double u[81] = {0};
  u[4 + 9 * 4] = 7.0;
  cgrid_smoother s;
  T_OK(cgrid_smoother_create(ctx, 2, n, NULL, 0, CGRID_WEIGHT_AVERAGE, ends, mask, 81, &s));
  size_t nn, nd;
  T_OK(cgrid_smoother_size(s, &nn, &nd));
  T_CHECK(nn == 81 && nd == 33, "sizes %zu nodes %zu Dirichlet (expected 81, 33)", nn, nd);
  cgrid_solve_opts o;
  cgrid_solve_opts_default(&o);
  o.rtol = 0;
  o.max_iters = 17;
  cgrid_solve_info info;
  T_OK(cgrid_smoother_solve(s, 1, u, 81, &o, &info));
  T_CHECK(info.iterations == 17, "fixed count ran %d iterations", info.iterations);
  T_CHECK(u[4 + 9 * 4] == 7.0, "internal Dirichlet node changed to %.17g", u[40]);
  T_CHECK(u[3 + 9 * 4] > 0 && u[3 + 9 * 4] < 7.0, "neighbour of the internal node: %g", u[39]);
  double rel;
  T_OK(cgrid_smoother_residual(s, 1, u, 81, CGRID_LAYOUT_NODE_RHS, &rel));
  T_CHECK(t_close(rel, info.rel_residual, 1e-12, 0), "residual %.6e vs solve's %.6e", rel,
          info.rel_residual);
  cgrid_smoother_destroy(&s);
}

/* A Neumann face is the mirror plane of a grid twice the size with mirrored
 * data: the half-grid solution equals the full-grid one on its half. */
static void test_neumann_mirror(cgrid_context ctx) {
  const double h[3] = {0.1, 0.17, 0.1};
  const int ni = 8, nj = 7, nf = 2 * ni - 1;
  unsigned long long seed = 7;
  for (int w = 0; w < 3; w++) {
    grid half = make_grid(2, ni, nj, 1, h, 0.0), full = make_grid(2, nf, nj, 1, h, 0.0);
    half.ends[CGRID_IMIN] = CGRID_END_NEUMANN;
    double *uh = calloc(half.nn, sizeof(double)), *uf = calloc(full.nn, sizeof(double));
    for (int j = 0; j < nj; j++)
      for (int i = 0; i < ni; i++) {
        size_t n = i + (size_t)ni * j;
        if (!on_dirichlet_boundary(&half, n)) continue;
        uh[n] = t_rand(&seed) - 0.5;
        uf[(ni - 1 + i) + (size_t)nf * j] = uf[(ni - 1 - i) + (size_t)nf * j] = uh[n];
      }
    solve(ctx, &half, (cgrid_weight)w, uh, 1, 1e-14);
    solve(ctx, &full, (cgrid_weight)w, uf, 1, 1e-14);
    double err = 0;
    for (int j = 0; j < nj; j++)
      for (int i = 0; i < ni; i++)
        err = fmax(err, fabs(uh[i + (size_t)ni * j] - uf[(ni - 1 + i) + (size_t)nf * j]));
    T_CHECK(err <= 1e-11, "weight %d: Neumann half grid differs from mirrored full grid by %.3e",
            w, err);
    free(uh);
    free(uf);
    free(half.x);
    free(full.x);
  }
}

int main(void) {
  cgrid_context ctx = t_context();
  test_constant(ctx);
  test_linear(ctx);
  test_max_principle(ctx);
  test_periodic(ctx);
  test_neumann(ctx);
  test_neumann_mirror(ctx);
  test_mask_and_count(ctx);
  cgrid_context_destroy(&ctx);
  return t_finish("test_smooth");
}
