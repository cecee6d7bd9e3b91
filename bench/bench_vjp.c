/* VJP time against the number of design variables, table mode vs
 * table-free mode, on a 3-D grid (41x41x21 by default, $CGRID_BENCH_N for
 * the first two axes), 2x10^5 points; also the deformation time of each
 * mode on the same points, so that VJP/deform is read off one run. JSON
 * lines; medians of $CGRID_BENCH_SAMPLES. Optional argument: the device. */
#include <math.h>
#include <string.h>

#include "bench_util.h"
#include "cgrid.h"

static void die(const char *what) {
  fprintf(stderr, "bench_vjp: %s: %s\n", what, cgrid_last_error());
  exit(1);
}
#define OK(call) \
  if ((call) != CGRID_SUCCESS) die(#call)

static void run(cgrid_context ctx, int nn, int ns, cgrid_table_mode mode, size_t np, int samples) {
  cgrid_model m;
  OK(cgrid_model_create(ctx, &m));
  int n[3] = {nn, nn, (nn + 1) / 2};
  double lo[3] = {0, 0, 0}, hi[3] = {1, 1, 0.5}, up[3] = {0, 0, 1};
  cgrid_grid g;
  OK(cgrid_grid_create_box(m, "box", 3, n, lo, hi, NULL, &g));
  double *st = malloc(ns * sizeof(double));
  for (int l = 0; l < ns; l++) st[l] = (l + 1.0) / (ns + 1.0);
  const double s2[2] = {0, 1};
  OK(cgrid_grid_set_axis_stations(g, 0, ns, st));
  OK(cgrid_grid_set_axis_stations(g, 1, ns, st));
  OK(cgrid_grid_set_axis_stations(g, 2, 2, s2));
  OK(cgrid_grid_set_face(g, CGRID_KMAX, CGRID_FACE_DESIGN));
  OK(cgrid_grid_set_direction(g, CGRID_KMAX, CGRID_DIR_VECTOR, up, NULL));
  double *x = malloc(np * 3 * sizeof(double)), *u = malloc(np * 3 * sizeof(double));
  unsigned long long s = 7;
  for (size_t i = 0; i < np * 3; i++) {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    double r = (double)(s >> 11) / 9007199254740992.0;
    x[i] = lo[i % 3] + (hi[i % 3] - lo[i % 3]) * (0.02 + 0.96 * r);
    u[i] = r - 0.5;
  }
  cgrid_geometry geom;
  OK(cgrid_geometry_create(m, "pts", 3, np, x, np * 3, &geom));
  OK(cgrid_model_associate(m, g, geom, 1));
  OK(cgrid_model_set_table_mode(m, mode, 0));
  double t0 = b_now();
  OK(cgrid_model_build(m));
  double t_build = b_now() - t0;
  int ndv;
  OK(cgrid_model_num_dvs(m, &ndv));
  double *D = calloc(ndv, sizeof(double)), *gd = calloc(ndv, sizeof(double));
  double *td = malloc(samples * sizeof(double)), *tv = malloc(samples * sizeof(double));
  double *ta = malloc(samples * sizeof(double));
  for (int k = 0; k < ndv; k++) D[k] = 0.01 * sin(k);
  const double *seeds[1] = {u};
  /* the same seed in page-aligned memory: read in place on CPU devices */
  size_t ub = (np * 3 * sizeof(double) + 4095) / 4096 * 4096;
  double *ua = aligned_alloc(4096, ub);
  memcpy(ua, u, np * 3 * sizeof(double));
  const double *aseeds[1] = {ua};
  OK(cgrid_model_deform(m, D, ndv)); /* warm-up */
  OK(cgrid_model_vjp(m, 1, &geom, seeds, gd, ndv));
  for (int k = 0; k < samples; k++) {
    D[0] += 1e-6;
    double a = b_now();
    OK(cgrid_model_deform(m, D, ndv));
    td[k] = b_now() - a;
    a = b_now();
    OK(cgrid_model_vjp(m, 1, &geom, seeds, gd, ndv));
    tv[k] = b_now() - a;
    a = b_now();
    OK(cgrid_model_vjp(m, 1, &geom, aseeds, gd, ndv));
    ta[k] = b_now() - a;
  }
  double md = b_median(td, samples), mv = b_median(tv, samples), ma = b_median(ta, samples);
  printf(
      "{\"bench\":\"vjp_vs_ndv\",\"grid\":\"%dx%dx%d\",\"points\":%zu,\"ndv\":%d,"
      "\"mode\":\"%s\",\"backend\":\"%s\",\"device\":\"%s\",\"samples\":%d,"
      "\"build_s\":%.4e,\"deform_median_s\":%.4e,\"vjp_median_s\":%.4e,"
      "\"vjp_over_deform\":%.3f,\"vjp_aligned_seed_median_s\":%.4e,"
      "\"vjp_aligned_over_deform\":%.3f}\n",
      n[0], n[1], n[2], np, ndv, mode == CGRID_TABLE_FREE ? "table_free" : "table",
      cgrid_context_backend(ctx), cgrid_context_device_name(ctx), samples, t_build, md, mv, mv / md,
      ma, ma / md);
  fflush(stdout);
  free(st);
  free(x);
  free(u);
  free(ua);
  free(ta);
  free(D);
  free(gd);
  free(td);
  free(tv);
  cgrid_model_destroy(&m);
}

int main(int argc, char **argv) {
  cgrid_context ctx;
  OK(cgrid_context_create(argc > 1 ? argv[1] : NULL, &ctx));
  b_print_device(ctx);
  const char *e = getenv("CGRID_BENCH_N");
  int nn = e && atoi(e) >= 9 ? atoi(e) : 41, samples = b_samples();
  const int ns[4] = {2, 4, 8, 16}; /* 4 .. 256 design variables */
  for (int k = 0; k < 4; k++)
    for (int mode = CGRID_TABLE_ON; mode <= CGRID_TABLE_FREE; mode++)
      run(ctx, nn, ns[k], (cgrid_table_mode)mode, 200000, samples);
  cgrid_context_destroy(&ctx);
  return 0;
}
