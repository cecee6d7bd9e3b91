/* Small test harness: silent on success, one line per failed check with
 * the numbers and the tolerance, exit 1 on any failure, 77 to skip. */
#ifndef CGRID_TEST_UTIL_H
#define CGRID_TEST_UTIL_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cgrid.h"

static int t_failures = 0;

#define T_CHECK(cond, ...)                                          \
  do {                                                              \
    if (!(cond)) {                                                  \
      fprintf(stderr, "%s:%d: FAIL (%s): ", __FILE__, __LINE__, #cond); \
      fprintf(stderr, __VA_ARGS__);                                 \
      fputc('\n', stderr);                                          \
      t_failures++;                                                 \
    }                                                               \
  } while (0)

/* A call that must succeed; on failure the test cannot go on. */
#define T_OK(call)                                                              \
  do {                                                                          \
    cgrid_status t_s_ = (call);                                                 \
    if (t_s_ != CGRID_SUCCESS) {                                                \
      fprintf(stderr, "%s:%d: FAIL: %s returned %s: %s\n", __FILE__, __LINE__, #call, \
              cgrid_status_name(t_s_), cgrid_last_error());                    \
      exit(1);                                                                  \
    }                                                                           \
  } while (0)

/* A call that must fail with `code` and a message containing `needle`. */
#define T_FAILS(call, code, needle)                                                   \
  do {                                                                                \
    cgrid_status t_s_ = (call);                                                       \
    T_CHECK(t_s_ == (code), "%s returned %s, expected %s (message: %s)", #call,         \
            cgrid_status_name(t_s_), cgrid_status_name(code), cgrid_last_error());     \
    T_CHECK(strstr(cgrid_last_error(), (needle)) != NULL,                               \
            "message of %s lacks '%s': %s", #call, (needle), cgrid_last_error());       \
  } while (0)

/* NaN-safe |a-b| <= atol + rtol*max(|a|,|b|). */
static inline int t_close(double a, double b, double rtol, double atol) {
  if (isnan(a) || isnan(b)) return 0;
  if (a == b) return 1;
  double d = fabs(a - b), m = fmax(fabs(a), fabs(b));
  return d <= atol + rtol * m;
}

/* Largest |a-b| / (atol_scale + max|b|) over n values. */
static inline double t_max_rel_diff(const double *a, const double *b, size_t n) {
  double scale = 0, d = 0;
  for (size_t i = 0; i < n; i++) scale = fmax(scale, fabs(b[i]));
  if (scale == 0) scale = 1;
  for (size_t i = 0; i < n; i++) {
    double e = fabs(a[i] - b[i]);
    if (isnan(e)) return INFINITY;
    d = fmax(d, e);
  }
  return d / scale;
}

/* The context the test runs on: $CGRID_DEVICE (ctest sets ref or an
 * OpenCL device). An OpenCL run on a machine without OpenCL is a skip. */
static inline cgrid_context t_context(void) {
  const char *want = getenv("CGRID_DEVICE");
  if (want && strcmp(want, "ref") != 0 && cgrid_device_count() == 0) {
    fprintf(stderr, "SKIP: OpenCL unavailable: %s\n", cgrid_opencl_unavailable_reason());
    exit(77);
  }
  cgrid_context ctx;
  T_OK(cgrid_context_create(NULL, &ctx));
  return ctx;
}

/* An OpenCL context for parity tests, or a skip. */
static inline cgrid_context t_opencl_context(void) {
  if (cgrid_device_count() == 0) {
    fprintf(stderr, "SKIP: OpenCL unavailable: %s\n", cgrid_opencl_unavailable_reason());
    exit(77);
  }
  const char *want = getenv("CGRID_TEST_OPENCL_DEVICE");
  cgrid_context ctx;
  T_OK(cgrid_context_create(want && *want ? want : "cpu", &ctx));
  if (strcmp(cgrid_context_backend(ctx), "opencl") != 0) {
    fprintf(stderr, "FAIL: expected an OpenCL context, got %s\n", cgrid_context_device_name(ctx));
    exit(1);
  }
  return ctx;
}

static inline int t_finish(const char *name) {
  if (t_failures) fprintf(stderr, "%s: %d check(s) failed\n", name, t_failures);
  return t_failures ? 1 : 0;
}

/* Deterministic pseudo-random numbers in [0,1). */
static inline double t_rand(unsigned long long *state) {
  *state = *state * 6364136223846793005ULL + 1442695040888963407ULL;
  return (double)(*state >> 11) / 9007199254740992.0;
}

#endif
