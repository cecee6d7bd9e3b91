/* The deformation kernel alone (buffers resident, no host copies) against a
 * STREAM-style copy on the same device, 10^6 and 10^7 random points in a
 * 3-D grid; the yardstick: at least 1/3 of the copy-bound rate.
 * Side by side in each run: on OpenCL CPU devices the default launch (runs
 * of points per work-item) against a work-item per point; on a 101^3 grid
 * (a 24 MB field, larger than the caches) points in the user's random order
 * against points sorted by cell. JSON lines. */
#include <string.h>

#include "bench_util.h"
#include "cgrid_impl.h"
#include "model_impl.h"

static void die(const char *what) {
  fprintf(stderr, "bench_interp: %s: %s\n", what, cgrid_last_error());
  exit(1);
}
#define OK(call) \
  if ((call) != CGRID_SUCCESS) die(#call)

/* Median seconds of the interpolation kernel and of a copy of 48 bytes a
 * point (x in, x out; through the interface both backends have, a read +
 * a write is two copies) on model m's first association. */
static void time_kernel(cgrid_model m, size_t np, const double *x, int samples, double *tk,
                        double *tc) {
  cgrid_context ctx = m->ctx;
  const cgrid_backend *b = ctx->backend;
  cgrid_assoc *a = &m->assoc[0];
  cgrid_grid g = a->g;
  cgrid_geometry geom = a->geom;
  double *t = malloc(samples * sizeof(double)), *c = malloc(samples * sizeof(double));
  void *probe = malloc(g->dv.bytes);
  const cgrid_buf *x_in = cgrid_assoc_base(a, &geom->dx0); /* as cgrid_model_deform */
  OK(b->interp(ctx, &a->ip, &g->dfield, x_in, &geom->dx)); /* warm-up */
  for (int k = 0; k < samples; k++) {
    double t0 = b_now();
    OK(b->interp(ctx, &a->ip, &g->dfield, x_in, &geom->dx));
    OK(b->buf_read(ctx, &g->dv, probe)); /* a blocking read: the queue has finished */
    t[k] = b_now() - t0;
  }
  size_t bytes = 3 * np * sizeof(double);
  cgrid_buf src, dst;
  OK(b->buf_alloc(ctx, &src, bytes, x));
  OK(b->buf_alloc(ctx, &dst, bytes, NULL));
  double *host = malloc(bytes);
  for (int k = 0; k < samples; k++) {
    double t0 = b_now();
    OK(b->buf_read(ctx, &src, host));
    OK(b->buf_write(ctx, &dst, host));
    c[k] = (b_now() - t0) / 2;
  }
  *tk = b_median(t, samples);
  *tc = b_median(c, samples);
  b->buf_free(ctx, &src);
  b->buf_free(ctx, &dst);
  free(host);
  free(probe);
  free(t);
  free(c);
}

static void report(cgrid_context ctx, const int *n, size_t np, int sorted, int run, int samples,
                   double tk, double tc) {
  double copy_bw = 2.0 * 3 * np * sizeof(double) / tc, bound = copy_bw / 76.0; /* 76 B a point */
  printf(
      "{\"bench\":\"interp_kernel\",\"grid\":\"%dx%dx%d\",\"points\":%zu,\"backend\":\"%s\","
      "\"device\":\"%s\",\"sorted\":%d,\"points_per_workitem\":\"%s\",\"samples\":%d,"
      "\"median_s\":%.6e,\"points_per_s\":%.4e,\"copy_bytes_per_s\":%.4e,"
      "\"copy_bound_points_per_s\":%.4e,\"fraction_of_bound\":%.3f}\n",
      n[0], n[1], n[2], np, cgrid_context_backend(ctx), cgrid_context_device_name(ctx), sorted,
      run ? "1" : "default", samples, tk, np / tk, copy_bw, bound, (np / tk) / bound);
  fflush(stdout);
}

/* np random points in an n[0] x n[1] x n[2] unit box; sort: the points'
 * order for the association (0 user's, 1 by cell); launch: also time a
 * work-item per point (OpenCL CPU devices). */
static void run(cgrid_context ctx, const int *n, size_t np, int sort, int launch, int samples) {
  cgrid_model m;
  OK(cgrid_model_create(ctx, &m));
  double lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
  cgrid_grid g;
  OK(cgrid_grid_create_box(m, "box", 3, n, lo, hi, NULL, &g));
  OK(cgrid_grid_set_face_even(g, CGRID_KMAX, 4));
  double *x = malloc(3 * np * sizeof(double));
  unsigned long long r = 9;
  for (size_t i = 0; i < 3 * np; i++) {
    r = r * 6364136223846793005ULL + 1442695040888963407ULL;
    x[i] = (double)(r >> 11) / 9007199254740992.0;
  }
  cgrid_geometry geom;
  OK(cgrid_geometry_create(m, "pts", 3, np, x, 3 * np, &geom));
  OK(cgrid_model_associate(m, g, geom, 1));
  int keep = ctx->sort_points;
  ctx->sort_points = sort;
  OK(cgrid_model_build(m));
  ctx->sort_points = keep;
  int ndv;
  OK(cgrid_model_num_dvs(m, &ndv));
  double *D = calloc(ndv, sizeof(double));
  OK(cgrid_model_deform(m, D, ndv)); /* fields on the device */
  double tk, tc;
  time_kernel(m, np, x, samples, &tk, &tc);
  report(ctx, n, np, m->assoc[0].ip.sorted, 0, samples, tk, tc);
  if (launch) {
    ctx->interp_run = 1;
    time_kernel(m, np, x, samples, &tk, &tc);
    ctx->interp_run = 0;
    report(ctx, n, np, m->assoc[0].ip.sorted, 1, samples, tk, tc);
  }
  free(D);
  free(x);
  cgrid_model_destroy(&m);
}

int main(int argc, char **argv) {
  int samples = b_samples();
  cgrid_context ctxs[2] = {NULL, NULL};
  OK(cgrid_context_create("ref", &ctxs[0]));
  if (cgrid_device_count() > 0) OK(cgrid_context_create(argc > 1 ? argv[1] : "cpu", &ctxs[1]));
  b_print_device(ctxs[0]);
  b_print_device(ctxs[1]);
  const size_t sizes[2] = {1000000, 10000000};
  const int small[3] = {21, 11, 11}, big[3] = {101, 101, 101};
  for (int s = 0; s < 2; s++)
    for (int c = 0; c < 2; c++) {
      cgrid_context ctx = ctxs[c];
      if (!ctx || !b_want_backend(cgrid_context_backend(ctx))) continue;
      run(ctx, small, sizes[s], 0, c == 1 && cgrid_cl_is_cpu(ctx), samples);
      run(ctx, big, sizes[s], 0, 0, samples);
      run(ctx, big, sizes[s], 1, 0, samples);
    }
  cgrid_context_destroy(&ctxs[0]);
  cgrid_context_destroy(&ctxs[1]);
  return 0;
}
