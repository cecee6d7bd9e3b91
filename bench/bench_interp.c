/* The deformation kernel alone (buffers resident, no host copies) against
 * the copy bounds of bench_copy.h measured beside it (the STREAM copy and
 * the best C and OpenCL copies), 10^6 and 10^7 random points in a 3-D
 * grid. $CGRID_BENCH_SMALL_ONLY: the 21x11x11 grid only.
 * Side by side in each run: x_out by non-temporal (streaming) stores, the
 * default, and by ordinary stores, in turns; on OpenCL CPU devices the
 * default launch (runs of points per work-item) against a work-item per
 * point; on the host, the layout bound (the kernel's streams without its
 * arithmetic); on a 101^3 grid
 * (a 24 MB field, larger than the caches) points in the user's random order
 * against points sorted by cell. JSON lines. */
#include <string.h>

#include "bench_copy.h"
#include "cgrid_impl.h"
#include "model_impl.h"

static void die(const char *what) {
  fprintf(stderr, "bench_interp: %s: %s\n", what, cgrid_last_error());
  exit(1);
}
#define OK(call) \
  if ((call) != CGRID_SUCCESS) die(#call)

/* Median seconds of the interpolation kernel on model m's first
 * association, x_out streamed (nt, the default) and by ordinary stores
 * (ip.plain_stores), the two in turns, and a sample of the copy bounds cp
 * beside each pair. */
static void time_kernel(cgrid_model m, int samples, b_copy *cp, double *tk_nt, double *tk_plain) {
  cgrid_context ctx = m->ctx;
  const cgrid_backend *b = ctx->backend;
  cgrid_assoc *a = &m->assoc[0];
  cgrid_grid g = a->g;
  cgrid_geometry geom = a->geom;
  double *t = malloc(2 * samples * sizeof(double));
  void *probe = malloc(g->dv.bytes);
  const cgrid_buf *x_in = cgrid_assoc_base(a, &geom->dx0); /* as cgrid_model_deform */
  for (int k = 0; k < 2 * samples + 2; k++) { /* two warm-ups */
    a->ip.plain_stores = k % 2;
    double t0 = b_now();
    OK(b->interp(ctx, &a->ip, &g->dfield, x_in, &geom->dx));
    OK(b->buf_read(ctx, &g->dv, probe)); /* a blocking read: the queue has finished */
    if (k >= 2) t[(k % 2) * samples + (k - 2) / 2] = b_now() - t0;
    if (k >= 2 && k % 2) b_copy_sample(cp);
  }
  a->ip.plain_stores = 0;
  *tk_nt = b_median(t, samples);
  *tk_plain = b_median(t + samples, samples);
  free(probe);
  free(t);
}

/* The layout bound: the kernel's streams without its arithmetic, a C loop
 * on the host (all cores, blocks of 4096 points to whichever thread is
 * free, x_out by non-temporal stores of whole lines as in the reference
 * path): x_out = x_in + xi where cell >= 0. What the per-point format
 * allows, apart from the trilinear sum. */
static void layout_pass(const int32_t *cell, const double *xi, const double *xin, double *xout,
                        size_t np) {
#pragma omp parallel for schedule(dynamic, 1)
  for (size_t lo = 0; lo < np; lo += 4096) {
    size_t hi = np - lo < 4096 ? np : lo + 4096;
    for (size_t q = lo; q < hi; q += 8) {
      double buf[24] __attribute__((aligned(16)));
      size_t e = hi - q < 8 ? hi - q : 8;
      for (size_t k = 0; k < e; k++)
        for (int d = 0; d < 3; d++)
          buf[3 * k + d] = xin[3 * (q + k) + d] + (cell[q + k] >= 0 ? xi[3 * (q + k) + d] : 0.0);
#if defined(__SSE2__)
      if (e == 8 && (uintptr_t)(xout + 3 * q) % 16 == 0) {
        for (int k = 0; k < 24; k += 2) _mm_stream_pd(xout + 3 * q + k, _mm_load_pd(buf + k));
        continue;
      }
#endif
      memcpy(xout + 3 * q, buf, 3 * e * sizeof(double));
    }
#if defined(__SSE2__)
    _mm_sfence();
#endif
  }
}

/* Median seconds of layout_pass on the reference model m's arrays, a
 * sample of the copy bounds cp beside each. */
static double time_layout(cgrid_model m, int samples, b_copy *cp) {
  cgrid_assoc *a = &m->assoc[0];
  const cgrid_buf *x_in = cgrid_assoc_base(a, &a->geom->dx0);
  double *t = malloc(samples * sizeof(double));
  for (int k = -1; k < samples; k++) {
    double t0 = b_now();
    layout_pass(a->ip.cell.p, a->ip.xi.p, x_in->p, a->geom->dx.p, a->ip.npts);
    if (k >= 0) t[k] = b_now() - t0;
    if (k >= 0) b_copy_sample(cp);
  }
  double tk = b_median(t, samples);
  free(t);
  return tk;
}

/* The byte model: a slot reads its cell (4 bytes), xi and x_in (24 each)
 * and writes x_out (24), 76 bytes; sorted slots also read order (4). The
 * field's corners are not counted (in cache on the 21x11x11 grid). */
static double bytes_per_point(int sorted) {
  return 4 + 3 * 8 + 3 * 8 + 3 * 8 + (sorted ? 4 : 0);
}

static void report(cgrid_context ctx, const int *n, size_t np, int sorted, int run, int samples,
                   int plain, double tk, const b_copy_bw *bw) {
  printf(
      "{\"bench\":\"interp_kernel\",\"grid\":\"%dx%dx%d\",\"points\":%zu,\"backend\":\"%s\","
      "\"device\":\"%s\",\"sorted\":%d,\"points_per_workitem\":\"%s\",\"stores\":\"%s\","
      "\"samples\":%d,"
      "\"median_s\":%.6e,\"points_per_s\":%.4e,",
      n[0], n[1], n[2], np, cgrid_context_backend(ctx), cgrid_context_device_name(ctx), sorted,
      run ? "1" : "default", plain ? "plain" : "stream", samples, tk, np / tk);
  b_copy_print(stdout, bw, bytes_per_point(sorted), np / tk);
  printf("}\n");
  fflush(stdout);
}

/* np random points in an n[0] x n[1] x n[2] unit box; sort: the points'
 * order for the association (0 user's, 1 by cell); launch: also time a
 * work-item per point (OpenCL CPU devices). */
static void run(cgrid_context ctx, const int *n, size_t np, int sort, int launch, int samples,
                b_copy *cp) {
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
  for (int l = 0; l <= launch; l++) {
    double tk[2];
    ctx->interp_run = l;
    time_kernel(m, samples, cp, &tk[0], &tk[1]);
    ctx->interp_run = 0;
    b_copy_bw bw = b_copy_result(cp);
    for (int plain = 0; plain < 2; plain++)
      report(ctx, n, np, m->assoc[0].ip.sorted, l, samples, plain, tk[plain], &bw);
  }
  if (!strcmp(cgrid_context_backend(ctx), "ref") && !m->assoc[0].ip.sorted) {
    double tl = time_layout(m, samples, cp);
    b_copy_bw bw = b_copy_result(cp);
    printf("{\"bench\":\"interp_layout_bound\",\"grid\":\"%dx%dx%d\",\"points\":%zu,"
           "\"samples\":%d,\"median_s\":%.6e,",
           n[0], n[1], n[2], np, samples, tl);
    b_copy_print(stdout, &bw, bytes_per_point(0), np / tl);
    printf("}\n");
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
  for (int s = 0; s < 2; s++) {
    b_copy cp; /* the bounds: on the host and on the OpenCL device, for both backends */
    b_copy_init(&cp, ctxs[1], (size_t)bytes_per_point(0) * sizes[s], samples);
    for (int c = 0; c < 2; c++) {
      cgrid_context ctx = ctxs[c];
      if (!ctx || !b_want_backend(cgrid_context_backend(ctx))) continue;
      run(ctx, small, sizes[s], 0, c == 1 && ctx->caps.kind == CGRID_KIND_CPU, samples, &cp);
      if (getenv("CGRID_BENCH_SMALL_ONLY")) continue;
      run(ctx, big, sizes[s], 0, 0, samples, &cp);
      run(ctx, big, sizes[s], 1, 0, samples, &cp);
    }
    b_copy_free(&cp);
  }
  cgrid_context_destroy(&ctxs[0]);
  cgrid_context_destroy(&ctxs[1]);
  return 0;
}
