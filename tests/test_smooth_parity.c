/* OpenCL and the reference path agree to 1e-12 (relative to the largest
 * value) after the same number of Jacobi or SOR sweeps or multigrid cycles,
 * on every combination of dimension, weight rule, axis ends, internal nodes
 * and layout; in tolerance mode both stop at the same iteration. The same
 * holds for the blocked multigrid cycle (CGRID_MG_BLOCKS=1 on both) with
 * 9, 20, 40 and 70 rhs (blocks of 4 in double, 8 and 16 or 32, the last
 * one partial, with float corrections: mixed precision, the float V-cycle
 * of both backends rounding alike; 40 and 70 again in double), forward
 * and adjoint; there the OpenCL cycle's stages run as one pass over the
 * rows (the wavefront, CGRID_MG_WAVE) and give the bits of the cycle that
 * runs them stage by stage (CGRID_MG_WAVE=0). */
#include "cgrid_impl.h"
#include "test_util.h"

typedef struct {
  int dim, n[3];
  cgrid_end ends[6];
} config;

/* The same solve from u0 on two contexts into a and b. */
static void solve_pair(cgrid_context ca, cgrid_context cb, const config *c, const double *x,
                       const unsigned char *mask, size_t nn, cgrid_weight w, const double *u0,
                       int nrhs, const cgrid_solve_opts *o, int adjoint, double *a, double *b,
                       cgrid_solve_info *ia, cgrid_solve_info *ib) {
  cgrid_smoother sa, sb;
  T_OK(cgrid_smoother_create(ca, c->dim, c->n, x, nn * c->dim, w, c->ends, mask, nn, &sa));
  T_OK(cgrid_smoother_create(cb, c->dim, c->n, x, nn * c->dim, w, c->ends, mask, nn, &sb));
  memcpy(a, u0, nn * nrhs * sizeof(double));
  memcpy(b, u0, nn * nrhs * sizeof(double));
  if (adjoint) {
    T_OK(cgrid_smoother_solve_adjoint(sa, nrhs, a, nn * nrhs, o, ia));
    T_OK(cgrid_smoother_solve_adjoint(sb, nrhs, b, nn * nrhs, o, ib));
  } else {
    T_OK(cgrid_smoother_solve(sa, nrhs, a, nn * nrhs, o, ia));
    T_OK(cgrid_smoother_solve(sb, nrhs, b, nn * nrhs, o, ib));
  }
  cgrid_smoother_destroy(&sa);
  cgrid_smoother_destroy(&sb);
}

/* The same solve on `ocl` and on `flat` (the same device, stages one by
 * one): bit for bit. */
static void same_bits(cgrid_context ocl, cgrid_context flat, const config *c, const double *x,
                      const unsigned char *mask, size_t nn, cgrid_weight w, const double *u0,
                      int nrhs, const cgrid_solve_opts *o, int adjoint) {
  double *a = malloc(nn * nrhs * sizeof(double)), *b = malloc(nn * nrhs * sizeof(double));
  cgrid_solve_info ia, ib;
  solve_pair(ocl, flat, c, x, mask, nn, w, u0, nrhs, o, adjoint, a, b, &ia, &ib);
  T_CHECK(!memcmp(a, b, nn * nrhs * sizeof(double)) && ia.iterations == ib.iterations &&
              ia.rel_residual == ib.rel_residual,
          "dim %d weight %d nrhs %d adjoint %d rtol %g: wavefront vs stage by stage differ "
          "(max rel %.3e, %d vs %d cycles)",
          c->dim, (int)w, nrhs, adjoint, o->rtol, t_max_rel_diff(a, b, nn * nrhs), ia.iterations,
          ib.iterations);
  free(a);
  free(b);
}

static cgrid_context flat_ctx; /* CGRID_MG_WAVE=0, in the blocked part only */
static int mg_f32;             /* the blocked part's precision option */

static void run(cgrid_context ref, cgrid_context ocl, const config *c, cgrid_weight w,
                cgrid_layout layout, cgrid_solver solver, int nrhs, int iters,
                unsigned long long *seed) {
  size_t nn = (size_t)c->n[0] * c->n[1] * (c->dim == 3 ? c->n[2] : 1);
  double *x = calloc(nn * c->dim, sizeof(double));
  unsigned char *mask = calloc(nn, 1);
  double *u0 = calloc(nn * nrhs, sizeof(double)), *ur = calloc(nn * nrhs, sizeof(double)),
         *uo = calloc(nn * nrhs, sizeof(double));
  for (size_t n = 0; n < nn; n++) {
    int i = n % c->n[0], j = (n / c->n[0]) % c->n[1], k = n / ((size_t)c->n[0] * c->n[1]);
    /* a twisted, stretched grid: fd/idw weights vary node to node */
    x[n * c->dim] = i * (1.0 + 0.05 * j) + 0.1 * t_rand(seed);
    x[n * c->dim + 1] = j * 0.7 + 0.2 * sin(0.4 * i) + 0.1 * t_rand(seed);
    if (c->dim == 3) x[n * c->dim + 2] = k * 1.3 + 0.1 * i * 0.1 + 0.1 * t_rand(seed);
    mask[n] = t_rand(seed) < 0.03;
  }
  for (size_t q = 0; q < nn * nrhs; q++) u0[q] = 2.0 * t_rand(seed) - 1.0;
  cgrid_solve_opts o;
  cgrid_solve_opts_default(&o);
  o.mg_f32 = mg_f32;
  o.rtol = 0;
  o.max_iters = iters;
  o.layout = layout;
  o.solver = solver;
  cgrid_solve_info ir, io;
  solve_pair(ref, ocl, c, x, mask, nn, w, u0, nrhs, &o, 0, ur, uo, &ir, &io);
  if (flat_ctx) same_bits(ocl, flat_ctx, c, x, mask, nn, w, u0, nrhs, &o, 0);
  double d = t_max_rel_diff(uo, ur, nn * nrhs), moved = t_max_rel_diff(ur, u0, nn * nrhs);
  T_CHECK(d <= 1e-12, "solver %d dim %d weight %d layout %d ends %d%d%d%d%d%d: OpenCL vs ref %.3e",
          (int)solver, c->dim, (int)w, (int)layout, c->ends[0], c->ends[1], c->ends[2], c->ends[3],
          c->ends[4], c->ends[5], d);
  T_CHECK(moved > 1e-3, "the sweeps changed nothing (%.3e): the comparison would be empty", moved);
  int mixed = flat_ctx && nrhs >= 32 && mg_f32 >= 0; /* the blocked part: float corrections? */
  T_CHECK(ir.mixed == mixed && io.mixed == mixed,
          "%d rhs, mg_f32 %d: mixed ref %d OpenCL %d, want %d", nrhs, mg_f32, ir.mixed, io.mixed,
          mixed);
  T_CHECK(t_close(ir.rel_residual, io.rel_residual, 1e-10, 1e-300),
          "residuals differ: ref %.17g OpenCL %.17g", ir.rel_residual, io.rel_residual);
  /* tolerance mode stops at the same iteration on both */
  o.rtol = 1e-6;
  o.max_iters = 100000;
  o.check_every = 10;
  solve_pair(ref, ocl, c, x, mask, nn, w, u0, nrhs, &o, 0, ur, uo, &ir, &io);
  if (flat_ctx) same_bits(ocl, flat_ctx, c, x, mask, nn, w, u0, nrhs, &o, 0);
  T_CHECK(ir.iterations == io.iterations, "tolerance mode: ref %d vs OpenCL %d iterations",
          ir.iterations, io.iterations);
  T_CHECK(ir.rel_residual <= 1e-6, "ref did not converge: %.3e", ir.rel_residual);
  if (solver == CGRID_SOLVER_MG && nrhs > 5) { /* the adjoint: transposed stencil, a source */
    o.rtol = 0;
    o.max_iters = iters;
    solve_pair(ref, ocl, c, x, mask, nn, w, u0, nrhs, &o, 1, ur, uo, &ir, &io);
    if (flat_ctx) same_bits(ocl, flat_ctx, c, x, mask, nn, w, u0, nrhs, &o, 1);
    d = t_max_rel_diff(uo, ur, nn * nrhs);
    T_CHECK(d <= 1e-12, "adjoint dim %d weight %d layout %d nrhs %d: OpenCL vs ref %.3e", c->dim,
            (int)w, (int)layout, nrhs, d);
  }
  free(x);
  free(mask);
  free(u0);
  free(ur);
  free(uo);
}

/* Columns of a wider node-major table solved in place
 * (cgrid_smoother_solve_cols: the table build's path; blocks packed
 * straight from the table where it is host memory) give the bits of the
 * same columns gathered into a state array and solved, and leave the other
 * columns alone; the same for a table at an unaligned address (gathered on
 * OpenCL). */
static void check_cols(cgrid_context ctx, const config *c, int nrhs, unsigned long long *seed) {
  size_t nn = (size_t)c->n[0] * c->n[1] * (c->dim == 3 ? c->n[2] : 1), stride = nrhs + 3;
  double *x = calloc(nn * c->dim, sizeof(double)), *u = malloc(nn * nrhs * sizeof(double));
  double *tab = aligned_alloc(4096, 4096 * ((nn * stride * sizeof(double) + 4095) / 4096));
  double *raw = malloc((nn * stride + 1) * sizeof(double)), *un = raw + 1; /* 8 past malloc's */
  double *orig = malloc(nn * stride * sizeof(double));
  unsigned char *mask = calloc(nn, 1);
  int *cols = malloc(nrhs * sizeof(int));
  for (int q = 0; q < nrhs; q++)
    cols[q] = (int)((q * 5 + 2) % stride); /* distinct: 5 and stride are coprime */
  for (size_t n = 0; n < nn; n++) {        /* a jittered lattice */
    size_t ijk[3] = {n % c->n[0], n / c->n[0] % c->n[1], n / ((size_t)c->n[0] * c->n[1])};
    for (int d = 0; d < c->dim; d++) x[n * c->dim + d] = ijk[d] + (d ? 0.0 : 0.2 * t_rand(seed));
    mask[n] = t_rand(seed) < 0.05;
  }
  cgrid_smoother s;
  T_OK(cgrid_smoother_create(ctx, c->dim, c->n, x, nn * c->dim, CGRID_WEIGHT_IDW, c->ends, mask, nn,
                             &s));
  for (size_t n = 0; n < nn; n++) /* data on Dirichlet nodes, zeros elsewhere; other columns 7 */
    for (size_t k = 0; k < stride; k++) orig[n * stride + k] = 7.0;
  for (size_t n = 0; n < nn; n++)
    for (int q = 0; q < nrhs; q++)
      orig[n * stride + cols[q]] = s->mask[n] ? 2.0 * t_rand(seed) - 1.0 : 0.0;
  for (size_t v = 0; v < nn * nrhs; v++) u[v] = orig[v / nrhs * stride + cols[v % nrhs]];
  memcpy(tab, orig, nn * stride * sizeof(double));
  memcpy(un, orig, nn * stride * sizeof(double));
  cgrid_solve_opts o;
  cgrid_solve_opts_default(&o);
  o.rtol = 1e-8;
  cgrid_solve_info i1, i2, i3;
  cgrid_cols t = {tab, stride, cols}, tu = {un, stride, cols};
  T_OK(cgrid_smoother_solve(s, nrhs, u, nn * nrhs, &o, &i1));
  T_OK(cgrid_smoother_solve_cols(s, nrhs, &t, &o, &i2));
  T_OK(cgrid_smoother_solve_cols(s, nrhs, &tu, &o, &i3));
  size_t bad = 0, other = 0, moved = 0;
  for (size_t n = 0; n < nn; n++) {
    for (int q = 0; q < nrhs; q++) {
      double a = u[n * nrhs + q], b = tab[n * stride + cols[q]], e = un[n * stride + cols[q]];
      bad += memcmp(&a, &b, sizeof a) != 0 || memcmp(&a, &e, sizeof a) != 0;
      moved += !s->mask[n] && a != 0.0;
    }
    for (size_t k = 0; k < stride; k++)
      other +=
          orig[n * stride + k] == 7.0 && (tab[n * stride + k] != 7.0 || un[n * stride + k] != 7.0);
  }
  T_CHECK(!bad && i1.iterations == i2.iterations && i1.iterations == i3.iterations,
          "%s dim %d nrhs %d: %zu values of the in-place columns differ from the state's "
          "(%d, %d, %d cycles)",
          cgrid_context_backend(ctx), c->dim, nrhs, bad, i1.iterations, i2.iterations,
          i3.iterations);
  T_CHECK(!other, "%s: %zu values of the other columns changed", cgrid_context_backend(ctx), other);
  T_CHECK(moved > nn / 2, "%s: only %zu unknowns moved: the comparison would be empty",
          cgrid_context_backend(ctx), moved);
  cgrid_smoother_destroy(&s);
  free(x);
  free(u);
  free(tab);
  free(raw);
  free(orig);
  free(mask);
  free(cols);
}

/* A grid 100 times finer across than along stalls the point-smoother
 * cycles, and SOR takes over: for table columns solved in place too, where
 * the columns then go through the smoother's state. Both ways reach the
 * tolerance and the same answer. */
static void check_cols_stall(cgrid_context ctx) {
  enum { N = 33, NR = 16 };
  int n[2] = {N, N};
  size_t nn = (size_t)N * N, stride = NR + 1;
  double *x = malloc(nn * 2 * sizeof(double)), *u = calloc(nn * NR, sizeof(double));
  double *tab = aligned_alloc(4096, 4096 * ((nn * stride * sizeof(double) + 4095) / 4096));
  int cols[NR];
  for (int q = 0; q < NR; q++) cols[q] = q + 1; /* column 0 stays 7 */
  for (size_t p = 0; p < nn; p++) {
    x[2 * p] = (double)(p % N);
    x[2 * p + 1] = (double)(p / N) / 100.0;
  }
  for (size_t p = 0; p < nn * stride; p++) tab[p] = p % stride ? 0.0 : 7.0;
  for (int q = 0; q < NR; q++)
    for (int i = 0; i < N; i++) u[i * NR + q] = tab[i * stride + q + 1] = sin(0.3 * i * (q + 1));
  cgrid_end e[4] = {0};
  cgrid_smoother s, sc; /* one each: the in-place solve must not find the other's state */
  T_OK(cgrid_smoother_create(ctx, 2, n, x, nn * 2, CGRID_WEIGHT_FD, e, NULL, 0, &s));
  T_OK(cgrid_smoother_create(ctx, 2, n, x, nn * 2, CGRID_WEIGHT_FD, e, NULL, 0, &sc));
  cgrid_solve_opts o;
  cgrid_solve_opts_default(&o);
  o.rtol = 1e-8;
  o.fail_unconverged = 1;
  cgrid_solve_info i1, i2;
  cgrid_cols t = {tab, stride, cols};
  T_OK(cgrid_smoother_solve_cols(sc, NR, &t, &o, &i2));
  T_OK(cgrid_smoother_solve(s, NR, u, nn * NR, &o, &i1));
  double d = 0, scale = 0;
  int other = 0;
  for (size_t p = 0; p < nn; p++) {
    for (int q = 0; q < NR; q++) {
      d = fmax(d, fabs(u[p * NR + q] - tab[p * stride + q + 1]));
      scale = fmax(scale, fabs(u[p * NR + q]));
    }
    other += tab[p * stride] != 7.0;
  }
  T_CHECK(i1.fallback_sweeps > 0 && i2.fallback_sweeps > 0,
          "%s: the anisotropic grid did not stall the cycles (%d, %d SOR sweeps): nothing tested",
          cgrid_context_backend(ctx), i1.fallback_sweeps, i2.fallback_sweeps);
  T_CHECK(i2.rel_residual <= 1e-8 && d <= 1e-6 * scale && !other,
          "%s: stalled columns in place: residual %.3e, %.3e from the state's answer, %d other "
          "values changed",
          cgrid_context_backend(ctx), i2.rel_residual, d / scale, other);
  printf("%s: stalled after %d cycles, then %d SOR sweeps; in place %.2e from the state's\n",
         cgrid_context_backend(ctx), i2.iterations, i2.fallback_sweeps, d / scale);
  cgrid_smoother_destroy(&s);
  cgrid_smoother_destroy(&sc);
  free(x);
  free(u);
  free(tab);
}

int main(void) {
  cgrid_context ocl = t_opencl_context(), ref;
  T_OK(cgrid_context_create("ref", &ref));
  unsigned long long seed = 2024;
  const config cfg[] = {
      {2, {13, 9, 1}, {0, 0, 0, 0, 0, 0}},
      {2, {13, 9, 1}, {CGRID_END_PERIODIC, CGRID_END_PERIODIC, 0, CGRID_END_NEUMANN, 0, 0}},
      {2, {12, 9, 1}, {CGRID_END_PERIODIC, CGRID_END_PERIODIC, CGRID_END_NEUMANN, 0, 0, 0}},
      {2,
       {7, 11, 1},
       {CGRID_END_NEUMANN, CGRID_END_NEUMANN, CGRID_END_PERIODIC, CGRID_END_PERIODIC, 0, 0}},
      {3, {7, 6, 5}, {0, 0, 0, 0, 0, 0}},
      {3,
       {7, 6, 5},
       {CGRID_END_NEUMANN, 0, CGRID_END_PERIODIC, CGRID_END_PERIODIC, 0, CGRID_END_NEUMANN}},
  };
  for (size_t c = 0; c < sizeof cfg / sizeof cfg[0]; c++)
    for (int w = 0; w < 3; w++)
      for (int l = 0; l < 2; l++)
        for (int sv = 0; sv < 3; sv++) /* 5 rhs: the kernels' 4-wide path and a scalar tail */
          run(ref, ocl, &cfg[c], (cgrid_weight)w, (cgrid_layout)l, (cgrid_solver)sv, 5,
              sv == CGRID_SOLVER_MG ? 3 : 137, &seed);
  cgrid_context_destroy(&ocl);
  cgrid_context_destroy(&ref);
  setenv("CGRID_MG_BLOCKS", "1", 1); /* both backends cycle by blocks of rhs */
  ocl = t_opencl_context();
  T_OK(cgrid_context_create("ref", &ref));
  setenv("CGRID_MG_WAVE", "0", 1);
  flat_ctx = t_opencl_context();
  unsetenv("CGRID_MG_WAVE");
  static const int nrhs[] = {9, 20, 40, 70};
  for (mg_f32 = 0; mg_f32 >= -1; mg_f32--) /* float corrections (40, 70 rhs), then double */
    for (size_t c = 0; c < sizeof cfg / sizeof cfg[0]; c++)
      for (int w = 0; w < 3; w++)
        for (int l = 0; l < 2; l++)
          if (!mg_f32 || (c + w + l) % 4 >= 2)
            run(ref, ocl, &cfg[c], (cgrid_weight)w, (cgrid_layout)l, CGRID_SOLVER_MG,
                nrhs[(c + w + l) % 4], 3, &seed);
  mg_f32 = 0;
  for (size_t c = 0; c < sizeof cfg / sizeof cfg[0]; c++) {
    check_cols(ref, &cfg[c], nrhs[c % 4], &seed);
    check_cols(ocl, &cfg[c], nrhs[c % 4], &seed);
  }
  check_cols_stall(ref);
  check_cols_stall(ocl);
  cgrid_context_destroy(&ocl);
  cgrid_context_destroy(&ref);
  cgrid_context_destroy(&flat_ctx);
  return t_finish("test_smooth_parity");
}
