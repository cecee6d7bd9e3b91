/* Upper bounds on sizes that come from input: a count from a case file, a
 * file header or an API argument is checked here before anything is
 * allocated for it, so that a wrong or hostile number fails at once with
 * "too large" instead of paging through gigabytes. */
#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "cgrid_impl.h"

#define DEFAULT_MAX_NODES ((uint64_t)1 << 28)
#define DEFAULT_MAX_POINTS ((uint64_t)1 << 28)
#define DEFAULT_MAX_LINE ((uint64_t)1 << 24)
#define DEFAULT_MAX_DEPTH 64

static cgrid_limits limits = {DEFAULT_MAX_NODES, DEFAULT_MAX_POINTS, DEFAULT_MAX_LINE,
                              DEFAULT_MAX_DEPTH, 0};

cgrid_status cgrid_limits_get(cgrid_limits *l) {
  CGRID_CHECK(l != NULL, CGRID_ERR_INVALID_ARG, "limits output is NULL");
  *l = limits;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_limits_set(const cgrid_limits *l) {
  CGRID_CHECK(l != NULL, CGRID_ERR_INVALID_ARG, "limits are NULL");
  CGRID_CHECK(l->max_depth >= 0, CGRID_ERR_INVALID_ARG, "max_depth %d is negative", l->max_depth);
  if (l->max_nodes) limits.max_nodes = l->max_nodes;
  if (l->max_points) limits.max_points = l->max_points;
  if (l->max_line) limits.max_line = l->max_line;
  if (l->max_depth) limits.max_depth = l->max_depth;
  limits.allow_unconverged = l->allow_unconverged;
  return CGRID_SUCCESS;
}

uint64_t cgrid_mul_sat(uint64_t a, uint64_t b) {
  uint64_t r;
  return __builtin_mul_overflow(a, b, &r) ? UINT64_MAX : r;
}

cgrid_status cgrid_limit_check_(int kind, uint64_t n, const char *file, int line, const char *func,
                                const char *fmt, ...) {
  uint64_t max = kind == CGRID_LIMIT_NODES ? limits.max_nodes : limits.max_points;
  if (n <= max) return CGRID_SUCCESS;
  char what[1024];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(what, sizeof what, fmt, ap);
  va_end(ap);
  char count[32];
  if (n == UINT64_MAX)
    snprintf(count, sizeof count, "more than 2^64");
  else
    snprintf(count, sizeof count, "%llu", (unsigned long long)n);
  const char *unit = kind == CGRID_LIMIT_NODES ? "nodes" : "points";
  return cgrid_error_set(CGRID_ERR_INVALID_ARG, file, line, func,
                         "%s: %s %s is too large (limit %llu %s; raise it with --max-%s or "
                         "cgrid_limits_set)",
                         what, count, unit, (unsigned long long)max, unit, unit);
}

uint64_t cgrid_max_line(void) {
  return limits.max_line;
}
int cgrid_max_depth(void) {
  return limits.max_depth;
}
int cgrid_allow_unconverged(void) {
  return limits.allow_unconverged;
}

cgrid_status cgrid_regular_file(const char *what, const char *path) {
  struct stat sb;
  const char *sp = what[0] ? " " : "";
  CGRID_CHECK(stat(path, &sb) == 0, CGRID_ERR_IO, "cannot open %s%s'%s': %s", what, sp, path,
              strerror(errno));
  CGRID_CHECK(S_ISREG(sb.st_mode), CGRID_ERR_IO,
              "%s%s'%s' is not a regular file (pipes and devices are refused: reading needs the "
              "file's size)",
              what, sp, path);
  return CGRID_SUCCESS;
}
