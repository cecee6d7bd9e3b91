/* The deformation kernel alone (buffers resident, no host copies) against a
 * STREAM-style copy on the same device, 10^6 and 10^7 points in a 3-D grid;
 * the issue-7 yardstick: at least 1/3 of the copy-bound rate. JSON lines. */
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

static void run(cgrid_context ctx, size_t np, int samples) {
  cgrid_model m;
  OK(cgrid_model_create(ctx, &m));
  int n[3] = {21, 11, 11};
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
  OK(cgrid_model_build(m));
  int ndv;
  OK(cgrid_model_num_dvs(m, &ndv));
  double *D = calloc(ndv, sizeof(double));
  OK(cgrid_model_deform(m, D, ndv)); /* fields on the device */
  const cgrid_backend *b = ctx->backend;
  cgrid_assoc *a = &m->assoc[0];
  double *t = malloc(samples * sizeof(double)), *tc = malloc(samples * sizeof(double));
  OK(b->interp(ctx, &a->ip, &g->dfield, &geom->dx0, &geom->dx)); /* warm-up */
  for (int k = 0; k < samples; k++) {
    double t0 = b_now();
    OK(b->interp(ctx, &a->ip, &g->dfield, &geom->dx0, &geom->dx));
    OK(b->buf_read(ctx, &g->dv, D)); /* a blocking read: the queue has finished */
    t[k] = b_now() - t0;
  }
  /* STREAM-style copy of the same 48 bytes per point (x in, x out) */
  size_t bytes = 3 * np * sizeof(double);
  cgrid_buf src, dst;
  OK(b->buf_alloc(ctx, &src, bytes, x));
  OK(b->buf_alloc(ctx, &dst, bytes, NULL));
  double *host = malloc(bytes);
  for (int k = 0; k < samples; k++) {
    double t0 = b_now();
    /* through the interface both backends have: read + write is two copies */
    OK(b->buf_read(ctx, &src, host));
    OK(b->buf_write(ctx, &dst, host));
    tc[k] = (b_now() - t0) / 2;
  }
  double med = b_median(t, samples), medc = b_median(tc, samples);
  double copy_bw = 2.0 * bytes / medc, bound = copy_bw / 76.0; /* 76 bytes per point streamed */
  printf("{\"bench\":\"interp_kernel\",\"points\":%zu,\"backend\":\"%s\",\"device\":\"%s\","
         "\"samples\":%d,\"median_s\":%.6e,\"points_per_s\":%.4e,\"copy_bytes_per_s\":%.4e,"
         "\"copy_bound_points_per_s\":%.4e,\"fraction_of_bound\":%.3f}\n",
         np, cgrid_context_backend(ctx), cgrid_context_device_name(ctx), samples, med, np / med,
         copy_bw, bound, (np / med) / bound);
  fflush(stdout);
  b->buf_free(ctx, &src);
  b->buf_free(ctx, &dst);
  free(host);
  free(t);
  free(tc);
  free(D);
  free(x);
  cgrid_model_destroy(&m);
}

int main(int argc, char **argv) {
  int samples = b_samples();
  cgrid_context ref, ocl = NULL;
  OK(cgrid_context_create("ref", &ref));
  if (cgrid_device_count() > 0) OK(cgrid_context_create(argc > 1 ? argv[1] : "cpu", &ocl));
  const size_t sizes[2] = {1000000, 10000000};
  for (int s = 0; s < 2; s++) {
    run(ref, sizes[s], samples);
    if (ocl) run(ocl, sizes[s], samples);
  }
  cgrid_context_destroy(&ref);
  cgrid_context_destroy(&ocl);
  return 0;
}
