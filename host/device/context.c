/* Contexts: which backend and device a computation runs on. */
#include <ctype.h>
#include <omp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cgrid_impl.h"

static int ci_contains(const char *hay, const char *needle) {
  size_t nh = strlen(hay), nn = strlen(needle);
  for (size_t i = 0; i + nn <= nh; i++) {
    size_t j = 0;
    while (j < nn && tolower((unsigned char)hay[i + j]) == tolower((unsigned char)needle[j])) j++;
    if (j == nn) return 1;
  }
  return 0;
}

/* The backends, the only door to a device: a new backend is its table
 * and one line here. The first is the fallback where no device is
 * named and no backend offers one. */
static const cgrid_backend *const backends[] = {&cgrid_backend_ref, &cgrid_backend_opencl};
#define NBACKENDS ((int)(sizeof backends / sizeof backends[0]))

typedef struct {
  cgrid_device_info info;
  const cgrid_backend *backend;
  int local; /* index in the backend's own list */
} device_entry;

typedef struct {
  device_entry *d;
  int n;
  const char *why[NBACKENDS]; /* why a listing backend offers no device (or NULL) */
} device_set;

/* The devices of backend `only` (NULL: of every backend), numbered in
 * order, the default marked: the first fp64 GPU, else the first fp64
 * device. Backends without a list are not asked (so "ref" never touches
 * another backend's loader). */
static cgrid_status devices_get(const cgrid_backend *only, device_set *set) {
  memset(set, 0, sizeof *set);
  for (int b = 0; b < NBACKENDS; b++) {
    const cgrid_backend *be = backends[b];
    if (!be->list || (only && be != only)) continue;
    cgrid_device_info *infos = NULL;
    const char *why = NULL;
    int n = be->list(&infos, &why);
    set->why[b] = n > 0 ? NULL : why;
    device_entry *d = n > 0 ? realloc(set->d, (size_t)(set->n + n) * sizeof *d) : set->d;
    if (n > 0 && !d) {
      free(infos);
      free(set->d);
      set->d = NULL;
      set->n = 0;
      return CGRID_ERR(CGRID_ERR_OUT_OF_MEMORY, "cannot list the devices of %d backends",
                       NBACKENDS);
    }
    set->d = d;
    for (int i = 0; i < n; i++) {
      device_entry *e = &set->d[set->n++];
      e->info = infos[i];
      e->info.index = set->n - 1;
      e->info.is_default = 0;
      e->backend = be;
      e->local = i;
    }
    free(infos);
  }
  int def = -1;
  for (int pass = 0; pass < 2 && def < 0; pass++)
    for (int i = 0; i < set->n && def < 0; i++)
      if (set->d[i].info.fp64 && (pass || !strcmp(set->d[i].info.type, "gpu"))) def = i;
  if (def >= 0) set->d[def].info.is_default = 1;
  return CGRID_SUCCESS;
}

/* Why the listing backends offer no device: "reason; ..." (names: "name:
 * reason; ..."). */
static void devices_why(const device_set *set, int names, char *buf, size_t n) {
  size_t used = 0;
  buf[0] = '\0';
  for (int b = 0; b < NBACKENDS && used < n; b++)
    if (set->why[b])
      used += snprintf(buf + used, n - used, "%s%s%s%s", used ? "; " : "",
                       names ? backends[b]->name : "", names ? ": " : "", set->why[b]);
}

static void list_devices(char *buf, size_t n, const device_set *set) {
  size_t used = 0;
  buf[0] = '\0';
  for (int i = 0; i < set->n && used < n; i++) {
    const cgrid_device_info *d = &set->d[i].info;
    used += snprintf(buf + used, n - used, "%d: %s (%s, %s)%s; ", i, d->name, d->type, d->platform,
                     d->fp64 ? "" : " no fp64");
  }
  if (used < n) {
    char why[1024];
    devices_why(set, 1, why, sizeof why);
    snprintf(buf + used, n - used, "ref (plain C reference path)%s%s", *why ? "; " : "", why);
  }
}

/* Resolve a device string to an index into the set, -2 unknown. */
static int resolve(const char *want, const device_set *set) {
  const device_entry *d = set->d;
  int nd = set->n;
  char *end;
  long idx = strtol(want, &end, 10);
  if (*want && *end == '\0') return (idx >= 0 && idx < nd) ? (int)idx : -2;
  if (!strcmp(want, "cpu") || !strcmp(want, "gpu")) {
    for (int pass = 0; pass < 2; pass++) /* prefer fp64 devices of that type */
      for (int i = 0; i < nd; i++)
        if (!strcmp(d[i].info.type, want) && (pass || d[i].info.fp64)) return i;
    return -2;
  }
  for (int i = 0; i < nd; i++)
    if (ci_contains(d[i].info.name, want) || ci_contains(d[i].info.platform, want)) return i;
  return -2;
}

int cgrid_device_count(void) {
  device_set set;
  if (devices_get(NULL, &set)) {
    cgrid_error_clear();
    return 0;
  }
  free(set.d);
  return set.n;
}

cgrid_status cgrid_device_get_info(int i, cgrid_device_info *info) {
  CGRID_CHECK(info != NULL, CGRID_ERR_INVALID_ARG, "device info output is NULL");
  device_set set;
  CGRID_CALL(devices_get(NULL, &set));
  int n = set.n;
  if (i >= 0 && i < n) *info = set.d[i].info;
  free(set.d);
  if (n == 0) {
    char why[1024];
    devices_why(&set, 0, why, sizeof why);
    return CGRID_ERR(CGRID_ERR_NO_OPENCL, "%s", *why ? why : "no devices");
  }
  CGRID_CHECK(i >= 0 && i < n, CGRID_ERR_NO_DEVICE, "device index %d out of range 0..%d", i, n - 1);
  return CGRID_SUCCESS;
}

cgrid_status cgrid_require_fp64(const cgrid_device_info *info) {
  CGRID_CHECK(info->fp64, CGRID_ERR_NO_FP64,
              "device '%s' (%s) reports no double precision; cgrid computes in float64: pick "
              "another device with CGRID_DEVICE or use 'ref'",
              info->name, info->platform);
  return CGRID_SUCCESS;
}

/* The backend and device a device string picks: a backend's name (its
 * default device, or itself where it has no list), an index, cpu/gpu, or
 * a substring of a device or platform name; NULL or "" the default.
 * source: where want came from, the prefix of an error ("CGRID_DEVICE: "),
 * or "" for the caller's own argument (the caller knows its origin: a case
 * file's line, a command-line option, a Python keyword). */
static cgrid_status pick_device(const char *want, const char *source, const cgrid_backend **be,
                                int *local) {
  const cgrid_backend *named = NULL;
  for (int b = 0; b < NBACKENDS && want; b++)
    if (!strcmp(want, backends[b]->name)) named = backends[b];
  *be = named ? named : backends[0];
  *local = 0;
  if (named && !named->list) return CGRID_SUCCESS;
  device_set set;
  CGRID_CALL(devices_get(named, &set));
  int pick = -1;
  if (want && *want && !named) pick = resolve(want, &set);
  for (int i = 0; i < set.n && (!want || !*want || named) && pick < 0; i++)
    if (set.d[i].info.is_default) pick = i;
  if (named && pick < 0 && set.n > 0) pick = 0; /* none with fp64: the first */
  cgrid_status st = CGRID_SUCCESS;
  if (pick >= 0) {
    *be = set.d[pick].backend;
    *local = set.d[pick].local;
  } else if (want && *want) {
    char avail[2048];
    if (named) { /* the named backend's reason; then what else there is */
      devices_why(&set, 0, avail, sizeof avail);
      st = CGRID_ERR(CGRID_ERR_NO_OPENCL, "%sbackend '%s' has no device: %s", source, want,
                     *avail ? avail : "none listed");
      free(set.d);
      return st;
    }
    list_devices(avail, sizeof avail, &set);
    st = CGRID_ERR(CGRID_ERR_NO_DEVICE, "%sunknown device '%s'; available: %s", source, want,
                   avail);
  }
  free(set.d);
  return st;
}

/* Node values (nodes x columns) of a table solved on the host of a CPU
 * device by default. There the reference path's blocked cycles are as
 * fast as PoCL's (bench_solvers, multigrid, 2 cores, medians in the same
 * rounds: 21x11x11 with 72 design variables 9-10 ms host, 9-26 ms device;
 * 201x81 with 64, 27-42 vs 34-44 ms), and a first run then compiles no
 * smoothing kernels (seconds). */
#define CGRID_HOST_TABLES_DEFAULT ((size_t)1 << 20)

cgrid_status cgrid_context_create(const char *device, cgrid_context *out) {
  CGRID_CHECK(out != NULL, CGRID_ERR_INVALID_ARG, "context output handle is NULL");
  *out = NULL;
  const char *want = device && *device ? device : getenv("CGRID_DEVICE");
  const char *source = device && *device ? "" : "CGRID_DEVICE: ";
  const cgrid_backend *be;
  int local;
  CGRID_CALL(pick_device(want, source, &be, &local));
  struct cgrid_context_s *ctx;
  CGRID_CALL(cgrid_calloc(1, sizeof *ctx, &ctx));
  const char *kc = getenv("CGRID_KERNEL_CACHE");
  ctx->kernel_cache = !(kc && !strcmp(kc, "0"));
  ctx->debug = cgrid_debug_enabled();
  ctx->backend = be;
  cgrid_status st = be->open(ctx, local, &ctx->caps);
  if (st) {
    cgrid_context_destroy(&ctx);
    return st;
  }
  const char *mb = getenv("CGRID_MG_BLOCKS");
  ctx->mg_blocks = mb && *mb ? strcmp(mb, "0") != 0 : ctx->caps.mg_blocks;
  const char *mw = getenv("CGRID_MG_WAVE");
  ctx->mg_wave = !(mw && !strcmp(mw, "0"));
  const char *sp = getenv("CGRID_SORT_POINTS");
  ctx->sort_points = sp && *sp ? strcmp(sp, "0") != 0 : -1;
  const char *ir = getenv("CGRID_INTERP_RUN");
  ctx->interp_run = ir && *ir ? atoi(ir) : 0;
  const char *ht = getenv("CGRID_HOST_TABLES");
  ctx->host_tables = ht && *ht ? strtoull(ht, NULL, 10) : CGRID_HOST_TABLES_DEFAULT;
  cgrid_debug("context on %s (%s backend)", ctx->device_name, ctx->backend->name);
  *out = ctx;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_context_destroy(cgrid_context *ctx) {
  if (!ctx || !*ctx) return CGRID_SUCCESS;
  cgrid_context_destroy(&(*ctx)->host);
  if ((*ctx)->backend) (*ctx)->backend->close(*ctx);
  free(*ctx);
  *ctx = NULL;
  return CGRID_SUCCESS;
}

const char *cgrid_context_device_name(cgrid_context ctx) { return ctx ? ctx->device_name : ""; }

const char *cgrid_context_backend(cgrid_context ctx) { return ctx ? ctx->backend->name : ""; }

cgrid_status cgrid_context_set_kernel_cache(cgrid_context ctx, int enabled) {
  CGRID_CHECK(ctx != NULL, CGRID_ERR_INVALID_ARG, "context is NULL");
  ctx->kernel_cache = enabled != 0;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_context_kernel_cache_stats(cgrid_context ctx, cgrid_kernel_cache_stats *st) {
  CGRID_CHECK(ctx != NULL && st != NULL, CGRID_ERR_INVALID_ARG, "context or output is NULL");
  *st = ctx->cache_stats;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_context_build_kernels(cgrid_context ctx, int *nprograms) {
  CGRID_CHECK(ctx != NULL && nprograms != NULL, CGRID_ERR_INVALID_ARG, "context or output is NULL");
  return ctx->backend->build_programs(ctx, nprograms);
}

cgrid_context cgrid_host_context(cgrid_context ctx) {
  if (!ctx->caps.host_tables) return ctx;
  if (!ctx->host) {
    cgrid_context h;
    if (cgrid_context_create("ref", &h)) {
      cgrid_error_clear();
      return ctx;
    }
    /* its own preference for blocked cycles (2^17 values and up, or
     * CGRID_MG_BLOCKS): below, level by level is faster on the host */
    h->mg_wave = ctx->mg_wave;
    h->units = cgrid_compute_units(ctx); /* the same blocks as on the device */
    ctx->host = h;
  }
  return ctx->host;
}

int cgrid_compute_units(cgrid_context ctx) {
  return ctx->units ? ctx->units : ctx->caps.compute_units;
}

void cgrid_host_threads_pause(cgrid_context ctx) {
  if (ctx->caps.kind == CGRID_KIND_CPU) omp_pause_resource_all(omp_pause_soft);
}

int cgrid_host_memory(cgrid_context ctx, const void *host) {
  return ctx->caps.host_memory && (uintptr_t)host % ctx->caps.align == 0;
}

int cgrid_host_readable(cgrid_context ctx, const void *host) {
  size_t a = ctx->caps.align < sizeof(double) ? ctx->caps.align : sizeof(double);
  return ctx->caps.host_memory && (uintptr_t)host % a == 0;
}
