/* Benchmark helpers: monotonic time, medians, JSON-line output. */
#ifndef CGRID_BENCH_UTIL_H
#define CGRID_BENCH_UTIL_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static inline double b_now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

static int b_cmp(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static inline double b_median(double *v, int n) {
  qsort(v, n, sizeof *v, b_cmp);
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* Samples per measurement: $CGRID_BENCH_SAMPLES, at least 5 by default. */
static inline int b_samples(void) {
  const char *e = getenv("CGRID_BENCH_SAMPLES");
  int n = e ? atoi(e) : 5;
  return n > 0 ? n : 5;
}

/* Whether to run a backend ("ref", "opencl"): $CGRID_BENCH_BACKENDS names
 * the ones wanted, all by default. */
static inline int b_want_backend(const char *name) {
  const char *e = getenv("CGRID_BENCH_BACKENDS");
  return !e || strstr(e, name) != NULL;
}

#endif
