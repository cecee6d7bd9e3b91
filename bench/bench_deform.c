/* Deformation throughput (points/s of cgrid_model_deform, end to end:
 * design vector upload, T D, interpolation, copy back, the finite check)
 * for 10^4..10^6 points in 2-D and 10^4..10^7 in 3-D, OpenCL vs the
 * reference path side by side, against the copy bounds of bench_copy.h
 * measured beside each (byte model: x0 read, cell and xi read, x written,
 * 4 + 2 * 8 * dim + 8 * dim bytes a point), and point location
 * throughput. JSON lines; medians of $CGRID_BENCH_SAMPLES;
 * $CGRID_BENCH_MIN_POINTS: skip the smaller sizes; $CGRID_BENCH_DIM: 2 or 3
 * alone. */
#include <math.h>
#include <string.h>

#include "bench_copy.h"
#include "cgrid.h"
#include "twisted_grid.h"

static void die(const char *what) {
  fprintf(stderr, "bench_deform: %s: %s\n", what, cgrid_last_error());
  exit(1);
}
#define OK(call) \
  if ((call) != CGRID_SUCCESS) die(#call)

static double bytes_per_point(int dim) {
  return 4 + 3 * 8.0 * dim;
}

static void run(cgrid_context ctx, int dim, size_t np, int samples, b_copy *cp) {
  cgrid_model m;
  OK(cgrid_model_create(ctx, &m));
  int n[3] = {21, 11, 11};
  double lo[3] = {-0.25, -0.3, 0}, hi[3] = {1.25, 0.3, 3}, up[3] = {0, 1, 0};
  cgrid_grid g;
  OK(cgrid_grid_create_box(m, "box", dim, n, lo, hi, NULL, &g));
  if (dim == 2) {
    OK(cgrid_grid_set_face_even(g, CGRID_JMIN, 8));
    OK(cgrid_grid_set_face_even(g, CGRID_JMAX, 8));
  } else {
    const double s6[6] = {0, .2, .4, .6, .8, 1}, s2[2] = {0, 1};
    OK(cgrid_grid_set_axis_stations(g, 0, 6, s6));
    OK(cgrid_grid_set_axis_stations(g, 1, 6, s6));
    OK(cgrid_grid_set_axis_stations(g, 2, 2, s2));
    OK(cgrid_grid_set_face(g, CGRID_KMAX, CGRID_FACE_DESIGN));
  }
  for (int f = 0; f < 2 * dim; f++)
    OK(cgrid_grid_set_direction(g, (cgrid_face)f, CGRID_DIR_VECTOR, up, NULL));
  double *x = malloc(np * dim * sizeof(double));
  unsigned long long s = 1;
  for (size_t i = 0; i < np * dim; i++) {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    int c = i % dim;
    x[i] = lo[c] + (hi[c] - lo[c]) * ((double)(s >> 11) / 9007199254740992.0);
  }
  cgrid_geometry geom;
  OK(cgrid_geometry_create(m, "pts", dim, np, x, np * dim, &geom));
  OK(cgrid_model_associate(m, g, geom, 1));
  cgrid_solve_opts o;
  cgrid_solve_opts_default(&o);
  o.rtol = 1e-8;
  OK(cgrid_model_set_solve_opts(m, &o));
  double t0 = b_now();
  OK(cgrid_model_build(m));
  double t_build = b_now() - t0;
  int ndv;
  OK(cgrid_model_num_dvs(m, &ndv));
  double *D = calloc(ndv, sizeof(double)), *t = malloc(samples * sizeof(double));
  for (int k = 0; k < ndv; k++) D[k] = 0.01 * sin(k);
  OK(cgrid_model_deform(m, D, ndv)); /* warm-up */
  for (int k = 0; k < samples; k++) {
    D[0] += 1e-6;
    double a = b_now();
    OK(cgrid_model_deform(m, D, ndv));
    t[k] = b_now() - a;
    b_copy_sample(cp);
  }
  double med = b_median(t, samples);
  b_copy_bw bw = b_copy_result(cp);
  printf(
      "{\"bench\":\"deform\",\"dim\":%d,\"points\":%zu,\"grid\":\"%s\",\"ndv\":%d,"
      "\"backend\":\"%s\",\"device\":\"%s\",\"samples\":%d,\"median_s\":%.6e,"
      "\"points_per_s\":%.4e,\"build_incl_location_s\":%.4f,",
      dim, np, dim == 2 ? "21x11" : "21x11x11", ndv, cgrid_context_backend(ctx),
      cgrid_context_device_name(ctx), samples, med, np / med, t_build);
  b_copy_print(stdout, &bw, bytes_per_point(dim), np / med);
  printf("}\n");
  fflush(stdout);
  /* point location alone (host code, same on every backend; up to 10^6) */
  if (!strcmp(cgrid_context_backend(ctx), "ref") && np <= 1000000) {
    int64_t *cell = malloc(np * sizeof(int64_t));
    double *xi = malloc(np * dim * sizeof(double));
    for (int k = 0; k < samples; k++) {
      double a = b_now();
      OK(cgrid_grid_locate(g, np, x, cell, xi));
      t[k] = b_now() - a;
    }
    med = b_median(t, samples);
    printf(
        "{\"bench\":\"locate\",\"dim\":%d,\"points\":%zu,\"grid\":\"%s\",\"samples\":%d,"
        "\"median_s\":%.6e,\"points_per_s\":%.4e}\n",
        dim, np, dim == 2 ? "21x11" : "21x11x11", samples, med, np / med);
    free(cell);
    free(xi);
  }
  free(t);
  free(D);
  free(x);
  cgrid_model_destroy(&m);
}

/* Location of 10^6 points in a curvilinear 3-D grid (a 21x11x11 box swept
 * with a 30-degree twist and a sweep), the target (< 2 s). */
static void locate_curvilinear(int samples) {
  cgrid_context ctx;
  OK(cgrid_context_create("ref", &ctx));
  cgrid_model m;
  OK(cgrid_model_create(ctx, &m));
  cgrid_grid g;
  OK(twisted_grid_create(m, "twisted", &g));
  const size_t np = 1000000;
  int64_t *cell = malloc(np * sizeof(int64_t)), *c0 = malloc(np * sizeof(int64_t));
  double *xi = malloc(3 * np * sizeof(double)), *x = malloc(3 * np * sizeof(double)),
         *t = malloc(samples * sizeof(double));
  unsigned long long r = 3;
  for (size_t p = 0; p < np; p++) { /* points drawn inside the grid's cells */
    r = r * 6364136223846793005ULL + 1442695040888963407ULL;
    c0[p] = (int64_t)((r >> 11) % 2000);
    for (int a = 0; a < 3; a++) {
      r = r * 6364136223846793005ULL + 1442695040888963407ULL;
      xi[3 * p + a] = (double)(r >> 11) / 9007199254740992.0;
    }
  }
  OK(cgrid_grid_map(g, np, c0, xi, x));
  for (int k = 0; k < samples; k++) {
    double a = b_now();
    OK(cgrid_grid_locate(g, np, x, cell, xi));
    t[k] = b_now() - a;
  }
  size_t miss = 0;
  for (size_t p = 0; p < np; p++) miss += cell[p] < 0;
  double med = b_median(t, samples);
  printf(
      "{\"bench\":\"locate_curvilinear\",\"grid\":\"21x11x11 twisted 30deg\",\"points\":%zu,"
      "\"not_found\":%zu,\"samples\":%d,\"median_s\":%.4f,\"points_per_s\":%.4e}\n",
      np, miss, samples, med, np / med);
  free(cell);
  free(c0);
  free(xi);
  free(x);
  free(t);
  cgrid_model_destroy(&m);
  cgrid_context_destroy(&ctx);
}

int main(int argc, char **argv) {
  int samples = b_samples();
  if (argc > 2 && !strcmp(argv[2], "locate")) {
    locate_curvilinear(samples);
    return 0;
  }
  cgrid_context ref, ocl = NULL;
  OK(cgrid_context_create("ref", &ref));
  if (cgrid_device_count() > 0) OK(cgrid_context_create(argc > 1 ? argv[1] : "cpu", &ocl));
  b_print_device(ref);
  b_print_device(ocl);
  const size_t sizes[4] = {10000, 100000, 1000000, 10000000};
  const char *e = getenv("CGRID_BENCH_MIN_POINTS");
  size_t min_points = e ? strtoull(e, NULL, 10) : 0;
  const char *de = getenv("CGRID_BENCH_DIM"); /* 2 or 3: that dimension alone */
  int dim_only = de ? atoi(de) : 0;
  for (int dim = 2; dim <= 3; dim++)
    for (int s = 0; s < (dim == 3 ? 4 : 3); s++) {
      if (sizes[s] < min_points || (dim_only && dim != dim_only)) continue;
      b_copy cp; /* the bounds: on the host and on the OpenCL device, for both backends */
      b_copy_init(&cp, ocl, (size_t)bytes_per_point(dim) * sizes[s], samples);
      if (b_want_backend("ref")) run(ref, dim, sizes[s], samples, &cp);
      if (ocl && b_want_backend("opencl")) run(ocl, dim, sizes[s], samples, &cp);
      b_copy_free(&cp);
    }
  cgrid_context_destroy(&ocl);
  cgrid_context_destroy(&ref);
  return 0;
}
