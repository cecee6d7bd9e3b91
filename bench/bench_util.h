/* Benchmark helpers: monotonic time, medians, JSON-line output. */
#ifndef CGRID_BENCH_UTIL_H
#define CGRID_BENCH_UTIL_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cgrid.h"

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

/* Compute units of the context's OpenCL device (0 on the reference path). */
static inline unsigned b_compute_units(cgrid_context ctx) {
  unsigned cu = 0;
  for (int i = 0; ctx && strcmp(cgrid_context_backend(ctx), "ref") && i < cgrid_device_count();
       i++) {
    cgrid_device_info d;
    if (!cgrid_device_get_info(i, &d) && !strcmp(d.name, cgrid_context_device_name(ctx)))
      cu = d.compute_units;
  }
  return cu;
}

/* One JSON line naming the device a benchmark's numbers come from. */
static inline void b_print_device(cgrid_context ctx) {
  if (!ctx) return;
  printf("{\"bench\":\"device\",\"backend\":\"%s\",\"device\":\"%s\",\"compute_units\":%u}\n",
         cgrid_context_backend(ctx), cgrid_context_device_name(ctx), b_compute_units(ctx));
  fflush(stdout);
}

#endif
