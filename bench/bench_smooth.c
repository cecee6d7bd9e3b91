/* One Jacobi sweep: node updates per second, OpenCL vs the reference path
 * and both right-hand-side layouts, side by side in one run. JSON lines. */
#include <string.h>

#include "bench_util.h"
#include "cgrid_impl.h"

typedef struct {
  const char *name;
  int dim, n[3], nrhs;
} problem;

static double time_sweeps(cgrid_context ctx, const problem *p, cgrid_layout layout, int sweeps,
                          int samples) {
  size_t nn = (size_t)p->n[0] * p->n[1] * (p->dim == 3 ? p->n[2] : 1);
  double *x = malloc(nn * p->dim * sizeof(double)), *u = calloc(nn * p->nrhs, sizeof(double));
  for (size_t n = 0; n < nn; n++)
    for (int c = 0; c < p->dim; c++) {
      size_t idx = c == 0 ? n % p->n[0] : c == 1 ? (n / p->n[0]) % p->n[1] : n / (p->n[0] * p->n[1]);
      x[n * p->dim + c] = 0.01 * idx * (1 + 0.1 * c);
    }
  for (size_t q = 0; q < nn * p->nrhs; q++) u[q] = (q % 7) * 0.1;
  cgrid_end ends[6] = {0};
  cgrid_smoother s;
  cgrid_status st = cgrid_smoother_create(ctx, p->dim, p->n, x, nn * p->dim, CGRID_WEIGHT_FD,
                                          ends, NULL, 0, &s);
  if (st) {
    fprintf(stderr, "bench_smooth: %s\n", cgrid_last_error());
    exit(1);
  }
  const cgrid_backend *b = ctx->backend;
  double *t = malloc(samples * sizeof(double));
  if (b->smoother_load(s, p->nrhs, u, layout) || b->smoother_sweep(s, 1, 0) ||
      b->finish(ctx)) { /* warm-up */
    fprintf(stderr, "bench_smooth: %s\n", cgrid_last_error());
    exit(1);
  }
  for (int k = 0; k < samples; k++) {
    double t0 = b_now();
    if (b->smoother_sweep(s, sweeps, 0) || b->finish(ctx)) {
      fprintf(stderr, "bench_smooth: %s\n", cgrid_last_error());
      exit(1);
    }
    t[k] = (b_now() - t0) / sweeps;
  }
  double med = b_median(t, samples);
  free(t);
  cgrid_smoother_destroy(&s);
  free(x);
  free(u);
  return med;
}

int main(int argc, char **argv) {
  const problem probs[] = {{"201x81", 2, {201, 81, 1}, 64}, {"65x65x65", 3, {65, 65, 65}, 8}};
  const char *ocl_dev = argc > 1 ? argv[1] : "cpu";
  int samples = b_samples();
  cgrid_context ref, ocl = NULL;
  if (cgrid_context_create("ref", &ref)) return 1;
  if (cgrid_device_count() > 0 && cgrid_context_create(ocl_dev, &ocl)) {
    fprintf(stderr, "bench_smooth: %s\n", cgrid_last_error());
    return 1;
  }
  unsigned cu = b_compute_units(ocl);
  for (size_t p = 0; p < sizeof probs / sizeof probs[0]; p++) {
    size_t nn = (size_t)probs[p].n[0] * probs[p].n[1] * probs[p].n[2];
    double updates = (double)nn * probs[p].nrhs;
    double best[2] = {0, 0};
    for (int l = 0; l < 2; l++)
      for (int which = 0; which < 2; which++) {
        cgrid_context ctx = which ? ocl : ref;
        if (!ctx) continue;
        int sweeps = which ? 20 : 5;
        double sec = time_sweeps(ctx, &probs[p], (cgrid_layout)l, sweeps, samples);
        double rate = updates / sec;
        if (rate > best[which]) best[which] = rate;
        printf("{\"bench\":\"jacobi_sweep\",\"grid\":\"%s\",\"nrhs\":%d,\"weight\":\"fd\","
               "\"backend\":\"%s\",\"device\":\"%s\",\"compute_units\":%u,\"layout\":\"%s\","
               "\"samples\":%d,\"sweeps_per_sample\":%d,\"median_s_per_sweep\":%.6e,"
               "\"node_updates_per_s\":%.4e}\n",
               probs[p].name, probs[p].nrhs, cgrid_context_backend(ctx),
               cgrid_context_device_name(ctx), which ? cu : 1u, l ? "rhs_node" : "node_rhs",
               samples, sweeps, sec, rate);
        fflush(stdout);
      }
    if (ocl)
      printf("{\"bench\":\"jacobi_sweep_ratio\",\"grid\":\"%s\",\"best_opencl_over_best_ref\":%.3f}\n",
             probs[p].name, best[1] / best[0]);
  }
  cgrid_context_destroy(&ref);
  cgrid_context_destroy(&ocl);
  return 0;
}
