/* Table build: point Jacobi vs red-black SOR vs multigrid to a 1e-6
 * residual reduction, same binary, same problems, side by side; reference
 * path and OpenCL. JSON lines, medians of $CGRID_BENCH_SAMPLES (default 5);
 * Jacobi (and SOR on 101^3) run $CGRID_BENCH_SLOW_SAMPLES times (default 1:
 * Jacobi takes minutes on 201x81) and Jacobi is skipped on 101^3 (hours). Optional argument: the
 * OpenCL device; CGRID_BENCH_GRIDS=0,1,2 picks the cases and CGRID_BENCH_SOLVERS (e.g. "sor,mg")
 * the solvers, CGRID_BENCH_BACKENDS ("ref", "opencl") the backends. CGRID_BENCH_SOR_SCALING=1
 * instead times red-black SOR alone on the 201x81 problem's smoother at 51x21 .. 401x161
 * (iterations and solve time, the estimated omega or $CGRID_BENCH_SOR_OMEGA). */
#include <math.h>
#include <string.h>

#include "bench_util.h"
#include "cgrid.h"
#include "cgrid_impl.h"

static void die(const char *what) {
  fprintf(stderr, "bench_solvers: %s: %s\n", what, cgrid_last_error());
  exit(1);
}
#define OK(call) \
  if ((call) != CGRID_SUCCESS) die(#call)

/* 0: 201x81, 64 hat functions on jmin (vertical); 1: 21x11x11, 72 DVs
 * (6x6 on kmin and kmax); 2: 101x101x101, 32 DVs (4x4 on kmin and kmax). */
static double build_once(cgrid_context ctx, int which, cgrid_solver solver, int mg_f32, int *ndv,
                         int *iters) {
  cgrid_model m;
  OK(cgrid_model_create(ctx, &m));
  double up[3] = {0, 1, 0};
  cgrid_grid g;
  double p2[2] = {0.5, 0.0}, p3[3] = {0.5, 0.0, 0.5};
  cgrid_geometry geom;
  if (which == 0) {
    int n[2] = {201, 81};
    double lo[2] = {-0.5, -0.5}, hi[2] = {1.5, 0.5};
    OK(cgrid_grid_create_box(m, "g", 2, n, lo, hi, NULL, &g));
    OK(cgrid_grid_set_face_even(g, CGRID_JMIN, 64));
    OK(cgrid_grid_set_direction(g, CGRID_JMIN, CGRID_DIR_VECTOR, up, NULL));
    OK(cgrid_geometry_create(m, "p", 2, 1, p2, 2, &geom));
  } else {
    int big = which == 2, ns = big ? 4 : 6;
    int n[3] = {big ? 101 : 21, big ? 101 : 11, big ? 101 : 11};
    double lo[3] = {-0.25, -0.3, 0}, hi[3] = {1.25, 0.3, 1};
    OK(cgrid_grid_create_box(m, "g", 3, n, lo, hi, NULL, &g));
    double s6[6];
    for (int l = 0; l < ns; l++) s6[l] = (l + 1) / (ns + 1.0);
    OK(cgrid_grid_set_axis_stations(g, 0, ns, s6));
    OK(cgrid_grid_set_axis_stations(g, 1, ns, s6));
    const double s2[2] = {0, 1};
    OK(cgrid_grid_set_axis_stations(g, 2, 2, s2));
    OK(cgrid_grid_set_face(g, CGRID_KMIN, CGRID_FACE_DESIGN));
    OK(cgrid_grid_set_face(g, CGRID_KMAX, CGRID_FACE_DESIGN));
    OK(cgrid_grid_set_direction(g, CGRID_KMIN, CGRID_DIR_VECTOR, up, NULL));
    OK(cgrid_grid_set_direction(g, CGRID_KMAX, CGRID_DIR_VECTOR, up, NULL));
    OK(cgrid_geometry_create(m, "p", 3, 1, p3, 3, &geom));
  }
  OK(cgrid_model_associate(m, g, geom, 1));
  cgrid_solve_opts o;
  cgrid_solve_opts_default(&o);
  o.rtol = 1e-6;
  o.solver = solver;
  o.mg_f32 = mg_f32;
  o.check_every = 10;
  o.fail_unconverged = 1;
  OK(cgrid_model_set_solve_opts(m, &o));
  double t0 = b_now();
  OK(cgrid_model_build(m));
  double t = b_now() - t0;
  OK(cgrid_model_num_dvs(m, ndv));
  *iters = -1; /* the model does not expose iteration counts; see CGRID_DEBUG=1 */
  cgrid_model_destroy(&m);
  return t;
}

static int want(int which) {
  const char *e = getenv("CGRID_BENCH_GRIDS");
  if (!e) return 1;
  char c = (char)('0' + which);
  return strchr(e, c) != NULL;
}

static int want_solver(const char *name) {
  const char *e = getenv("CGRID_BENCH_SOLVERS");
  return !e || strstr(e, name) != NULL;
}

/* The 201x81 case's solve at n[0] x n[1]: index-Laplace (average) weights,
 * Dirichlet boundary, 64 hat functions along jmin (ends held). */
static void sor_scaling(cgrid_context ctx, int samples) {
  const char *oe = getenv("CGRID_BENCH_SOR_OMEGA");
  double omega = oe ? atof(oe) : 0;
  const char *re = getenv("CGRID_BENCH_SOR_RHS");
  const int nr = re && atoi(re) > 0 ? atoi(re) : 64;
  for (int sz = 0; sz < 4; sz++) {
    if (!want(sz)) continue;
    int n[2] = {50 * (1 << sz) + 1, 20 * (1 << sz) + 1}; /* 51x21, 101x41, 201x81, 401x161 */
    size_t nn = (size_t)n[0] * n[1];
    unsigned char *mask = malloc(nn);
    double *u0 = calloc(nn * nr, sizeof(double)), *u = malloc(nn * nr * sizeof(double));
    double *t = malloc(samples * sizeof(double));
    for (int j = 0; j < n[1]; j++)
      for (int i = 0; i < n[0]; i++) {
        size_t q = i + (size_t)n[0] * j;
        mask[q] = i == 0 || j == 0 || i == n[0] - 1 || j == n[1] - 1;
        if (j == 0)
          for (int r = 0; r < nr; r++) { /* hat r on stations (r+1)/(nr+1) */
            double s = (double)i / (n[0] - 1) * (nr + 1) - (r + 1);
            u0[q * nr + r] = fabs(s) < 1 ? 1 - fabs(s) : 0;
          }
      }
    const cgrid_end ends[4] = {CGRID_END_DIRICHLET, CGRID_END_DIRICHLET, CGRID_END_DIRICHLET,
                               CGRID_END_DIRICHLET};
    cgrid_smoother sm;
    OK(cgrid_smoother_create(ctx, 2, n, NULL, 0, CGRID_WEIGHT_AVERAGE, ends, mask, nn, &sm));
    cgrid_solve_opts o;
    cgrid_solve_opts_default(&o);
    o.solver = CGRID_SOLVER_SOR;
    o.rtol = 1e-6;
    o.check_every = 10;
    o.omega = omega;
    o.fail_unconverged = 1;
    cgrid_solve_info info;
    double omega_used = omega > 0 ? omega : cgrid_sor_omega(sm);
    for (int k = 0; k < samples; k++) {
      memcpy(u, u0, nn * nr * sizeof(double));
      double a = b_now();
      OK(cgrid_smoother_solve(sm, nr, u, nn * nr, &o, &info));
      t[k] = b_now() - a;
    }
    printf(
        "{\"bench\":\"sor_scaling\",\"grid\":\"%dx%d\",\"nodes\":%zu,\"rhs\":%d,"
        "\"rtol\":1e-6,\"omega\":\"%s\",\"omega_used\":%.4f,\"backend\":\"%s\",\"samples\":%d,"
        "\"iterations\":%d,\"median_s\":%.6e}\n",
        n[0], n[1], nn, nr, oe ? oe : "estimated", omega_used, cgrid_context_backend(ctx), samples,
        info.iterations, b_median(t, samples));
    fflush(stdout);
    cgrid_smoother_destroy(&sm);
    free(mask);
    free(u0);
    free(u);
    free(t);
  }
}

int main(int argc, char **argv) {
  int samples = b_samples(), slow = 1;
  const char *se = getenv("CGRID_BENCH_SLOW_SAMPLES");
  if (se && atoi(se) > 0) slow = atoi(se);
  cgrid_context ctxs[2] = {NULL, NULL};
  OK(cgrid_context_create("ref", &ctxs[0]));
  if (cgrid_device_count() > 0) OK(cgrid_context_create(argc > 1 ? argv[1] : "cpu", &ctxs[1]));
  b_print_device(ctxs[0]);
  b_print_device(ctxs[1]);
  const char *ss = getenv("CGRID_BENCH_SOR_SCALING");
  if (ss && !strcmp(ss, "1")) {
    for (int c = 0; c < 2; c++)
      if (ctxs[c] && b_want_backend(cgrid_context_backend(ctxs[c]))) sor_scaling(ctxs[c], samples);
    cgrid_context_destroy(&ctxs[0]);
    cgrid_context_destroy(&ctxs[1]);
    return 0;
  }
  const char *names[3] = {"201x81", "21x11x11", "101x101x101"};
  /* mg: the default (mixed-precision cycles where blocked); mg_double: the
   * same multigrid in double throughout. The fast ones take turns, sample
   * by sample, so that a slow spell of the machine hits both. */
  static const char *const solvers[4] = {"jacobi", "sor", "mg", "mg_double"};
  for (int which = 0; which < 3; which++)
    for (int c = 0; c < 2; c++) {
      if (!ctxs[c] || !want(which) || !b_want_backend(cgrid_context_backend(ctxs[c]))) continue;
      double med[4] = {NAN, NAN, NAN, NAN}, *t[4] = {NULL, NULL, NULL, NULL};
      int ndv = 0, it, ns[4];
      for (int sv = 0; sv < 4; sv++) {
        ns[sv] = sv == 0 || (which == 2 && sv == 1) ? slow : samples; /* the slow ones */
        if ((sv == 0 && which == 2) || !want_solver(solvers[sv])) ns[sv] = 0;
        t[sv] = malloc((ns[sv] + 1) * sizeof(double));
      }
      for (int k = 0; k < samples || k < slow; k++)
        for (int sv = 0; sv < 4; sv++)
          if (k < ns[sv])
            t[sv][k] = build_once(ctxs[c], which, sv == 3 ? CGRID_SOLVER_MG : (cgrid_solver)sv,
                                  sv == 3 ? -1 : 0, &ndv, &it);
      for (int sv = 0; sv < 4; sv++) {
        if (ns[sv]) {
          med[sv] = b_median(t[sv], ns[sv]);
          printf(
              "{\"bench\":\"table_build\",\"grid\":\"%s\",\"ndv\":%d,\"rtol\":1e-6,"
              "\"solver\":\"%s\",\"backend\":\"%s\",\"device\":\"%s\",\"samples\":%d,"
              "\"median_s\":%.6e}\n",
              names[which], ndv, solvers[sv], cgrid_context_backend(ctxs[c]),
              cgrid_context_device_name(ctxs[c]), ns[sv], med[sv]);
        }
        free(t[sv]);
      }
      printf(
          "{\"bench\":\"table_build_ratio\",\"grid\":\"%s\",\"backend\":\"%s\","
          "\"jacobi_over_mg\":%.2f,\"sor_over_mg\":%.2f,\"mg_double_over_mg\":%.3f}\n",
          names[which], cgrid_context_backend(ctxs[c]), med[0] / med[2], med[1] / med[2],
          med[3] / med[2]);
      fflush(stdout);
    }
  cgrid_context_destroy(&ctxs[0]);
  cgrid_context_destroy(&ctxs[1]);
  return 0;
}
