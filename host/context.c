/* Contexts: which backend and device a computation runs on. */
#include "cgrid_impl.h"

#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static int ci_contains(const char *hay, const char *needle) {
  size_t nh = strlen(hay), nn = strlen(needle);
  for (size_t i = 0; i + nn <= nh; i++) {
    size_t j = 0;
    while (j < nn && tolower((unsigned char)hay[i + j]) == tolower((unsigned char)needle[j])) j++;
    if (j == nn) return 1;
  }
  return 0;
}

static void list_devices(char *buf, size_t n, const cgrid_device_info *d, int nd,
                         const char *reason) {
  size_t used = 0;
  buf[0] = '\0';
  for (int i = 0; i < nd && used < n; i++)
    used += snprintf(buf + used, n - used, "%d: %s (%s, %s)%s; ", i, d[i].name, d[i].type,
                     d[i].platform, d[i].fp64 ? "" : " no fp64");
  if (used < n)
    snprintf(buf + used, n - used, "ref (plain C reference path)%s%s", reason ? "; OpenCL: " : "",
             reason ? reason : "");
}

/* Resolve a device string to an index into d[], -1 for ref, -2 unknown. */
static int resolve(const char *want, const cgrid_device_info *d, int nd) {
  if (!strcmp(want, "ref")) return -1;
  char *end;
  long idx = strtol(want, &end, 10);
  if (*want && *end == '\0') return (idx >= 0 && idx < nd) ? (int)idx : -2;
  if (!strcmp(want, "cpu") || !strcmp(want, "gpu")) {
    for (int pass = 0; pass < 2; pass++) /* prefer fp64 devices of that type */
      for (int i = 0; i < nd; i++)
        if (!strcmp(d[i].type, want) && (pass || d[i].fp64)) return i;
    return -2;
  }
  for (int i = 0; i < nd; i++)
    if (ci_contains(d[i].name, want) || ci_contains(d[i].platform, want)) return i;
  return -2;
}

/* Node values (nodes x columns) of a table solved on the host of a CPU
 * device by default. There the reference path's blocked cycles are as
 * fast as PoCL's (bench_solvers, multigrid, CGRID_MG_BLOCKS=1 on both, 2
 * cores: 21x11x11 with 72 design variables, 0.55M values, 47 ms host, 56
 * ms device; 201x81 with 64, 2.1M values, 131 vs 140 ms), and a first run
 * then compiles no smoothing kernels (seconds). */
#define CGRID_HOST_TABLES_DEFAULT ((size_t)1 << 20)

cgrid_status cgrid_context_create(const char *device, cgrid_context *out) {
  CGRID_CHECK(out != NULL, CGRID_ERR_INVALID_ARG, "context output handle is NULL");
  *out = NULL;
  const char *want = device && *device ? device : getenv("CGRID_DEVICE");
  const char *source = device && *device ? "device option" : "CGRID_DEVICE";
  cgrid_device_info *d = NULL;
  const char *reason = NULL;
  /* "ref" never touches the OpenCL loader */
  int nd = (want && !strcmp(want, "ref")) ? 0 : cgrid_devices_list(&d, &reason);
  int pick = -1;
  cgrid_status st = CGRID_SUCCESS;
  if (want && *want) {
    pick = resolve(want, d, nd);
    if (pick == -2) {
      char avail[2048];
      list_devices(avail, sizeof avail, d, nd, reason);
      st = CGRID_ERR(CGRID_ERR_NO_DEVICE, "unknown device '%s' (from %s); available: %s", want,
                     source, avail);
      free(d);
      return st;
    }
  } else {
    for (int i = 0; i < nd; i++)
      if (d[i].is_default) pick = i;
  }
  struct cgrid_context_s *ctx;
  st = cgrid_calloc(1, sizeof *ctx, &ctx);
  if (st) {
    free(d);
    return st;
  }
  const char *kc = getenv("CGRID_KERNEL_CACHE");
  ctx->kernel_cache = !(kc && !strcmp(kc, "0"));
  ctx->debug = cgrid_debug_enabled();
  if (pick >= 0) ctx->mem_bytes = d[pick].global_mem;
  else { /* the reference path's memory is the host's */
    long pages = sysconf(_SC_PHYS_PAGES), psz = sysconf(_SC_PAGESIZE);
    ctx->mem_bytes = pages > 0 && psz > 0 ? (uint64_t)pages * (uint64_t)psz : 0;
  }
  if (pick < 0) {
    ctx->backend = &cgrid_backend_ref;
    snprintf(ctx->device_name, sizeof ctx->device_name, "ref (plain C reference path)");
  } else {
    ctx->backend = &cgrid_backend_opencl;
    st = cgrid_cl_open(ctx, pick);
  }
  free(d);
  if (st) {
    cgrid_context_destroy(&ctx);
    return st;
  }
  /* Blocked multigrid cycles on OpenCL CPU devices (a few cores, each with
   * its cache); GPUs want every node of a level in one launch, and the
   * reference path's loops are faster level by level. */
  const char *mb = getenv("CGRID_MG_BLOCKS");
  ctx->mg_blocks = mb && *mb ? strcmp(mb, "0") != 0 : cgrid_cl_is_cpu(ctx);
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
  cgrid_cl_close(*ctx);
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
  return cgrid_cl_build_all(ctx, nprograms);
}

cgrid_context cgrid_host_context(cgrid_context ctx) {
  if (!cgrid_cl_is_cpu(ctx)) return ctx;
  if (!ctx->host) {
    cgrid_context h;
    if (cgrid_context_create("ref", &h)) {
      cgrid_error_clear();
      return ctx;
    }
    h->mg_blocks = ctx->mg_blocks;
    h->mg_wave = ctx->mg_wave;
    h->units = cgrid_compute_units(ctx); /* the same blocks as on the device */
    ctx->host = h;
  }
  return ctx->host;
}
