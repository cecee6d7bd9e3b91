/* Point location throughput: N 3-D points ($CGRID_BENCH_N, default 10^6)
 * drawn inside the cells of a 21x11x11 grid swept with a 30-degree twist,
 * located by the default search and by the reference scan (every candidate
 * cell of the point's bin in ascending order), the two taking turns sample
 * by sample, in random order and in Morton-like (cell) order. JSON lines;
 * medians of $CGRID_BENCH_SAMPLES. Also checks that both give the same
 * cells and local coordinates. */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "bench_util.h"
#include "cgrid.h"
#include "model_impl.h"
#include "twisted_grid.h"

static void die(const char *what) {
  fprintf(stderr, "bench_locate: %s: %s\n", what, cgrid_last_error());
  exit(1);
}
#define OK(call) \
  if ((call) != CGRID_SUCCESS) die(#call)

/* CPU time of the process (all threads): on a loaded machine a steadier
 * measure of work than wall time */
static double cpu_now(void) {
  struct timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

static unsigned long long lcg(unsigned long long *r) {
  *r = *r * 6364136223846793005ULL + 1442695040888963407ULL;
  return *r >> 11;
}

int main(void) {
  int samples = b_samples();
  /* CGRID_BENCH_SCAN=0 times the default search alone (the scan's answer is
   * then not compared) */
  const char *se = getenv("CGRID_BENCH_SCAN");
  int scan = !se || atoi(se) != 0;
  const char *ne = getenv("CGRID_BENCH_N");
  size_t np = ne && atoll(ne) > 0 ? (size_t)atoll(ne) : 1000000;
  cgrid_context ctx;
  OK(cgrid_context_create("ref", &ctx));
  b_print_device(ctx);
  cgrid_model m;
  OK(cgrid_model_create(ctx, &m));
  cgrid_grid g;
  OK(twisted_grid_create(m, "twisted", &g));
  int64_t *c0 = malloc(np * sizeof(int64_t)),
          *cell[2] = {malloc(np * sizeof(int64_t)), malloc(np * sizeof(int64_t))};
  double *x = malloc(3 * np * sizeof(double)),
         *xi[2] = {malloc(3 * np * sizeof(double)), malloc(3 * np * sizeof(double))};
  double *t[2] = {malloc(samples * sizeof(double)), malloc(samples * sizeof(double))};
  double *tc[2] = {malloc(samples * sizeof(double)), malloc(samples * sizeof(double))};
  if (!c0 || !cell[0] || !cell[1] || !x || !xi[0] || !xi[1] || !t[0] || !t[1] || !tc[0] || !tc[1])
    die("malloc");
  static const char *const orders[2] = {"random", "by_cell"};
  for (int order = 0; order < 2; order++) {
    unsigned long long r = 3;
    for (size_t p = 0; p < np; p++) { /* points drawn inside the grid's cells */
      c0[p] = (int64_t)(order ? p * 2000 / np : lcg(&r) % 2000);
      for (int a = 0; a < 3; a++) xi[0][3 * p + a] = (double)lcg(&r) / 9007199254740992.0;
    }
    OK(cgrid_grid_map(g, np, c0, xi[0], x));
    for (int k = 0; k < samples; k++)
      for (int v = 0; v < 2; v++) {
        double a = b_now(), ac = cpu_now();
        if (v == 0 && !scan) {
          t[v][k] = tc[v][k] = 0;
          continue;
        } else if (v == 0) {
          OK(cgrid_locate_points_ref(g, np, x, cell[v], xi[v], NULL));
        } else {
          OK(cgrid_locate_points(g, np, x, cell[v], xi[v], NULL));
        }
        t[v][k] = b_now() - a;
        tc[v][k] = cpu_now() - ac;
      }
    size_t miss = 0, cell_diff = 0;
    double xi_diff = 0;
    for (size_t p = 0; p < np; p++) {
      miss += cell[1][p] < 0;
      if (!scan) continue;
      cell_diff += cell[0][p] != cell[1][p];
      for (int a = 0; a < 3; a++)
        xi_diff = fmax(xi_diff, fabs(xi[0][3 * p + a] - xi[1][3 * p + a]));
    }
    double med[2] = {b_median(t[0], samples), b_median(t[1], samples)};
    double cpu[2] = {b_median(tc[0], samples), b_median(tc[1], samples)};
    for (int v = !scan; v < 2; v++)
      printf(
          "{\"bench\":\"locate\",\"grid\":\"21x11x11 twisted 30deg\",\"points\":%zu,"
          "\"order\":\"%s\",\"method\":\"%s\",\"samples\":%d,\"median_s\":%.4f,"
          "\"cpu_s\":%.4f,\"points_per_s\":%.4e}\n",
          np, orders[order], v ? "default" : "reference_scan", samples, med[v], cpu[v],
          np / med[v]);
    if (scan)
      printf(
          "{\"bench\":\"locate_ratio\",\"points\":%zu,\"order\":\"%s\",\"speedup\":%.2f,"
          "\"cpu_speedup\":%.2f,\"not_found\":%zu,\"cells_differing\":%zu,\"max_xi_diff\":%.3e}\n",
          np, orders[order], med[0] / med[1], cpu[0] / cpu[1], miss, cell_diff, xi_diff);
    fflush(stdout);
  }
  for (int v = 0; v < 2; v++) {
    free(cell[v]);
    free(xi[v]);
    free(t[v]);
    free(tc[v]);
  }
  free(c0);
  free(x);
  cgrid_model_destroy(&m);
  cgrid_context_destroy(&ctx);
  return 0;
}
