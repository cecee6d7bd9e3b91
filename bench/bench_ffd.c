/* FFD vs control-grid deformation throughput on the same 10^5 and 10^6
 * points, side by side in one run, reference path and OpenCL. JSON lines. */
#include <math.h>
#include <string.h>

#include "bench_util.h"
#include "cgrid.h"

static void die(const char *what) {
  fprintf(stderr, "bench_ffd: %s: %s\n", what, cgrid_last_error());
  exit(1);
}
#define OK(call) \
  if ((call) != CGRID_SUCCESS) die(#call)

/* kind 0: control grid 21x11x11 (6x6x2 design grid on the tip);
 * kind n > 0: Bernstein FFD lattice n x n x n over the same box. */
static double run(cgrid_context ctx, int kind, const double *x, size_t np, int samples, int *ndv_out) {
  cgrid_model m;
  OK(cgrid_model_create(ctx, &m));
  cgrid_geometry geom;
  OK(cgrid_geometry_create(m, "pts", 3, np, x, 3 * np, &geom));
  double lo[3] = {-0.25, -0.3, 0}, hi[3] = {1.25, 0.3, 3};
  if (kind == 0) {
    int n[3] = {21, 11, 11};
    cgrid_grid g;
    OK(cgrid_grid_create_box(m, "box", 3, n, lo, hi, NULL, &g));
    const double s6[6] = {0, .2, .4, .6, .8, 1}, s2[2] = {0, 1}, up[3] = {0, 1, 0};
    OK(cgrid_grid_set_axis_stations(g, 0, 6, s6));
    OK(cgrid_grid_set_axis_stations(g, 1, 6, s6));
    OK(cgrid_grid_set_axis_stations(g, 2, 2, s2));
    OK(cgrid_grid_set_face(g, CGRID_KMAX, CGRID_FACE_DESIGN));
    OK(cgrid_grid_set_direction(g, CGRID_KMAX, CGRID_DIR_VECTOR, up, NULL));
    OK(cgrid_model_associate(m, g, geom, 1));
    cgrid_solve_opts o;
    cgrid_solve_opts_default(&o);
    o.rtol = 1e-8;
    OK(cgrid_model_set_solve_opts(m, &o));
  } else {
    int n[3] = {kind, kind, kind};
    double L[3] = {hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]};
    cgrid_ffd f;
    OK(cgrid_ffd_create(m, "ffd", n, lo, L, NULL, &f));
    OK(cgrid_model_associate_ffd(m, f, geom));
  }
  OK(cgrid_model_build(m));
  int ndv;
  OK(cgrid_model_num_dvs(m, &ndv));
  double *D = calloc(ndv, sizeof(double)), *t = malloc(samples * sizeof(double));
  for (int k = 0; k < ndv; k++) D[k] = 0.01 * sin(k + 1.0);
  OK(cgrid_model_deform(m, D, ndv));
  for (int k = 0; k < samples; k++) {
    D[0] += 1e-6;
    double a = b_now();
    OK(cgrid_model_deform(m, D, ndv));
    t[k] = b_now() - a;
  }
  double med = b_median(t, samples);
  free(t);
  free(D);
  cgrid_model_destroy(&m);
  *ndv_out = ndv;
  return med;
}

int main(int argc, char **argv) {
  int samples = b_samples();
  cgrid_context ctxs[2] = {NULL, NULL};
  OK(cgrid_context_create("ref", &ctxs[0]));
  if (cgrid_device_count() > 0) OK(cgrid_context_create(argc > 1 ? argv[1] : "cpu", &ctxs[1]));
  b_print_device(ctxs[0]);
  b_print_device(ctxs[1]);
  const size_t sizes[2] = {100000, 1000000};
  const int kinds[3] = {0, 3, 10};
  for (int s = 0; s < 2; s++) {
    size_t np = sizes[s];
    double *x = malloc(3 * np * sizeof(double)), lo[3] = {-0.25, -0.3, 0}, hi[3] = {1.25, 0.3, 3};
    unsigned long long r = 7;
    for (size_t i = 0; i < 3 * np; i++) {
      r = r * 6364136223846793005ULL + 1442695040888963407ULL;
      x[i] = lo[i % 3] + (hi[i % 3] - lo[i % 3]) * ((double)(r >> 11) / 9007199254740992.0);
    }
    for (int c = 0; c < 2; c++) {
      if (!ctxs[c] || !b_want_backend(cgrid_context_backend(ctxs[c]))) continue;
      double rate[3];
      for (int k = 0; k < 3; k++) {
        int ndv;
        double med = run(ctxs[c], kinds[k], x, np, samples, &ndv);
        rate[k] = np / med;
        printf("{\"bench\":\"deform_vs_ffd\",\"method\":\"%s\",\"lattice\":%d,\"ndv\":%d,"
               "\"points\":%zu,\"backend\":\"%s\",\"device\":\"%s\",\"samples\":%d,"
               "\"median_s\":%.6e,\"points_per_s\":%.4e}\n",
               kinds[k] ? "ffd" : "control_grid", kinds[k], ndv, np,
               cgrid_context_backend(ctxs[c]), cgrid_context_device_name(ctxs[c]), samples, med,
               rate[k]);
        fflush(stdout);
      }
      printf("{\"bench\":\"deform_vs_ffd_ratio\",\"points\":%zu,\"backend\":\"%s\","
             "\"control_grid_over_ffd3\":%.2f,\"control_grid_over_ffd10\":%.2f}\n",
             np, cgrid_context_backend(ctxs[c]), rate[0] / rate[1], rate[0] / rate[2]);
    }
    free(x);
  }
  cgrid_context_destroy(&ctxs[0]);
  cgrid_context_destroy(&ctxs[1]);
  return 0;
}
