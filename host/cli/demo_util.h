/* Helpers of the built-in demos (demo*.c). */
#ifndef CGRID_DEMO_UTIL_H
#define CGRID_DEMO_UTIL_H

#include <time.h>

#include "cli.h"

static inline double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

/* A call that must succeed: else rc = the failure's exit code, goto done. */
#define TRY(what, call)                 \
  do {                                  \
    cgrid_status st_ = (call);          \
    if (st_) {                          \
      rc = cli_fail("demo", what, st_); \
      goto done;                        \
    }                                   \
  } while (0)

#endif
