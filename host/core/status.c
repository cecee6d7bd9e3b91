/* Status codes, the per-thread last-error message, checked allocation. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cgrid_impl.h"

static const char *const status_names[] = {
#define CGRID_STATUS_NAME(code, cls, msg) #code,
    CGRID_STATUS_LIST(CGRID_STATUS_NAME)
#undef CGRID_STATUS_NAME
};
static const char *const status_msgs[] = {
#define CGRID_STATUS_MSG(code, cls, msg) msg,
    CGRID_STATUS_LIST(CGRID_STATUS_MSG)
#undef CGRID_STATUS_MSG
};
enum { CLASS_NONE, CLASS_BAD_INPUT, CLASS_FAILURE };
static const unsigned char status_class[] = {
#define CGRID_STATUS_CLASS(code, cls, msg) CLASS_##cls,
    CGRID_STATUS_LIST(CGRID_STATUS_CLASS)
#undef CGRID_STATUS_CLASS
};

/* One message per thread: callers on different threads do not clobber
 * each other's diagnostics. */
static _Thread_local char last_error[4096];

const char *cgrid_status_name(cgrid_status s) {
  return (s >= 0 && s < CGRID_STATUS_COUNT) ? status_names[s] : "CGRID_UNKNOWN";
}

const char *cgrid_status_string(cgrid_status s) {
  return (s >= 0 && s < CGRID_STATUS_COUNT) ? status_msgs[s] : "unknown status";
}

int cgrid_status_is_bad_input(cgrid_status s) {
  return s >= 0 && s < CGRID_STATUS_COUNT && status_class[s] == CLASS_BAD_INPUT;
}

const char *cgrid_last_error(void) {
  return last_error;
}

const char *cgrid_version(void) {
  return CGRID_VERSION_STRING;
}

void cgrid_error_clear(void) {
  last_error[0] = '\0';
}

/* The path from the last "host/" folder on (a checkout's own folder may
 * end in "host", as in .../buildhost/host/model/model.c). */
static const char *short_path(const char *file) {
  const char *p = NULL;
  for (const char *q = strstr(file, "host/"); q; q = strstr(q + 1, "host/"))
    if (q == file || q[-1] == '/') p = q;
  return p ? p : file;
}

cgrid_status cgrid_error_set(cgrid_status code, const char *file, int line, const char *func,
                             const char *fmt, ...) {
  char msg[3072];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  /* the source location is for developers (CGRID_DEBUG=1), not users */
  if (cgrid_debug_enabled()) {
    snprintf(last_error, sizeof last_error, "%.40s: %.3071s [%.60s; %.200s:%d in %.100s]",
             cgrid_status_name(code), msg, cgrid_status_string(code), short_path(file), line, func);
    fprintf(stderr, "cgrid: error: %s\n", last_error);
  } else
    snprintf(last_error, sizeof last_error, "%.40s: %.3071s", cgrid_status_name(code), msg);
  return code;
}

cgrid_status cgrid_error_push(cgrid_status code, const char *fmt, ...) {
  char prefix[1024], old[sizeof last_error];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(prefix, sizeof prefix, fmt, ap);
  va_end(ap);
  memcpy(old, last_error, sizeof old);
  /* keep the code name first: "CODE: prefix: message [...]" */
  const char *name = cgrid_status_name(code);
  size_t n = strlen(name);
  if (!strncmp(old, name, n) && old[n] == ':' && old[n + 1] == ' ')
    snprintf(last_error, sizeof last_error, "%s: %.1000s: %.3000s", name, prefix, old + n + 2);
  else
    snprintf(last_error, sizeof last_error, "%.1000s: %.3000s", prefix, old);
  return code;
}

/* memset(p, 0, n) by both cores when large: the first touch of fresh pages
 * is a page fault each, and a 16 MB table has 4,000 of them. */
static void zero(void *p, size_t n) {
  const size_t chunk = (size_t)1 << 20;
  if (n < 4 * chunk) {
    memset(p, 0, n);
    return;
  }
  long nc = (long)((n + chunk - 1) / chunk);
#pragma omp parallel for schedule(static)
  for (long c = 0; c < nc; c++) {
    size_t at = (size_t)c * chunk;
    memset((char *)p + at, 0, n - at < chunk ? n - at : chunk);
  }
}

/* Zeroed memory of n x size bytes, freed with free(); align > 0: aligned
 * to it (arrays that may become the storage of a device buffer:
 * CL_MEM_USE_HOST_PTR needs the device's base address alignment). */
cgrid_status cgrid_alloc_(size_t n, size_t size, size_t align, void *out, const char *file,
                          int line, const char *func) {
  void **p = (void **)out;
  *p = NULL;
  if (n == 0 || size == 0) n = size = 1; /* a valid, freeable pointer */
  if (n > SIZE_MAX / size)
    return cgrid_error_set(CGRID_ERR_OUT_OF_MEMORY, file, line, func,
                           "allocation of %zu x %zu bytes overflows", n, size);
  if (!align)
    *p = calloc(n, size);
  else if (posix_memalign(p, align, n * size) == 0)
    zero(*p, n * size); /* calloc knows fresh pages are zero; posix_memalign does not */
  else
    *p = NULL;
  if (!*p)
    return cgrid_error_set(CGRID_ERR_OUT_OF_MEMORY, file, line, func, "cannot allocate %zu bytes",
                           n * size);
  return CGRID_SUCCESS;
}

/* XXH3 (libxxhash): cache keys and checksums against torn or flipped bytes,
 * not a defence against adversaries; tens of GB/s, so a table of many
 * megabytes is keyed and checked in a millisecond or two. */
void cgrid_hash_init(cgrid_hash *h) {
  XXH3_128bits_reset(&h->st);
}

void cgrid_hash_bytes(cgrid_hash *h, const void *p, size_t n) {
  if (n) XXH3_128bits_update(&h->st, p, n);
}

void cgrid_hash_final(const cgrid_hash *h, uint64_t key[2]) {
  XXH128_hash_t d = XXH3_128bits_digest(&h->st);
  key[0] = d.high64;
  key[1] = d.low64;
}

uint64_t cgrid_checksum(const void *p, size_t n) {
  return XXH3_64bits(p, n);
}

void cgrid_hash_str(cgrid_hash *h, const char *s) {
  size_t n = s ? strlen(s) : 0;
  cgrid_hash_bytes(h, &n, sizeof n); /* length first: "ab"+"c" != "a"+"bc" */
  if (n) cgrid_hash_bytes(h, s, n);
}

double cgrid_wtime(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int cgrid_debug_enabled(void) {
  const char *e = getenv("CGRID_DEBUG");
  return e && *e && strcmp(e, "0") != 0;
}

void cgrid_debug(const char *fmt, ...) {
  if (!cgrid_debug_enabled()) return;
  va_list ap;
  va_start(ap, fmt);
  fputs("cgrid: ", stderr);
  vfprintf(stderr, fmt, ap);
  fputc('\n', stderr);
  va_end(ap);
}

/* The index of the first non-finite value of src (n: none), copying src to
 * dst on the way when dst is given: by blocks of 1024 without a branch per
 * value (so the compiler vectorizes the scan), a bad block scanned again
 * for the index. One thread: PoCL's threads are busy right after. */
static size_t scan_finite(double *dst, const double *src, size_t n) {
  for (size_t lo = 0; lo < n; lo += 1024) {
    size_t hi = n - lo < 1024 ? n : lo + 1024;
    int any = 0;
    if (dst)
      for (size_t i = lo; i < hi; i++) {
        dst[i] = src[i];
        any |= !isfinite(src[i]);
      }
    else
      for (size_t i = lo; i < hi; i++) any |= !isfinite(src[i]);
    for (size_t i = lo; any && i < hi; i++)
      if (!isfinite(src[i])) return i;
  }
  return n;
}

int cgrid_all_finite(const double *x, size_t n, size_t *bad) {
  /* large arrays (a deformation's output) on all cores: blocks scanned
   * independently, the lowest bad index kept, as the serial scan finds */
  size_t i = n;
  if (n >= ((size_t)1 << 18)) {
    const size_t blk = (size_t)1 << 16;
#pragma omp parallel for schedule(static) reduction(min : i)
    for (size_t lo = 0; lo < n; lo += blk) {
      size_t len = n - lo < blk ? n - lo : blk, j = scan_finite(NULL, x + lo, len);
      if (j < len && lo + j < i) i = lo + j;
    }
  } else
    i = scan_finite(NULL, x, n);
  if (i < n && bad) *bad = i;
  return i == n;
}

/* dst = src and the first non-finite index in one pass: a seed is checked
 * while it is copied to the device. */
size_t cgrid_copy_finite(double *dst, const double *src, size_t n) {
  return scan_finite(dst, src, n);
}
