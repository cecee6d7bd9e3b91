/* OpenCL programs: embedded (or overridden) sources, built once per
 * context, with compiled binaries cached on disk by a hash of everything
 * the binary depends on. Entry layout (little-endian host):
 *   "CGRIDKB1" | key u64 | size u64 | checksum u64 | binary[size]
 * An entry is trusted only if all four match; else it is rebuilt. */
#include "cl_impl.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static const char build_options[] = "-cl-std=CL1.2";
static const char magic[8] = {'C', 'G', 'R', 'I', 'D', 'K', 'B', '1'};

static char *read_file(const char *path, size_t *len) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  char *buf = NULL;
  if (fseek(f, 0, SEEK_END) == 0) {
    long n = ftell(f);
    if (n >= 0 && fseek(f, 0, SEEK_SET) == 0 && (buf = malloc((size_t)n + 1))) {
      if (fread(buf, 1, (size_t)n, f) != (size_t)n) {
        free(buf);
        buf = NULL;
      } else {
        buf[n] = '\0';
        *len = (size_t)n;
      }
    }
  }
  fclose(f);
  return buf;
}

/* Source text of kernels/<name>.cl: $CGRID_KERNEL_DIR first, then the
 * copy embedded at build time. *owned says whether to free it. */
static cgrid_status kernel_source(const char *name, const char **src, int *owned) {
  const char *dir = getenv("CGRID_KERNEL_DIR");
  *owned = 0;
  if (dir && *dir) {
    char path[4096];
    size_t len;
    snprintf(path, sizeof path, "%s/%s.cl", dir, name);
    char *s = read_file(path, &len);
    CGRID_CHECK(s != NULL, CGRID_ERR_IO, "cannot read kernel source '%s' (CGRID_KERNEL_DIR): %s",
                path, strerror(errno));
    cgrid_debug("kernel source %s from %s", name, path);
    *src = s;
    *owned = 1;
    return CGRID_SUCCESS;
  }
  *src = cgrid_embedded_kernel(name);
  CGRID_CHECK(*src != NULL, CGRID_ERR_NOT_FOUND, "no embedded kernel source named '%s'", name);
  return CGRID_SUCCESS;
}

/* Every program: its name, the file of definitions or shared code put
 * before its main source (the host compiles shared files as C too), and
 * that source. A run builds only the programs its operations use: smooth
 * (level kernels: GPUs, the SOR fallback), smooth_blk (the blocked cycle
 * of CPU devices), smooth_f32 (its float twin, mixed precision), interp
 * (the field and the interpolation, both ways) and ffd. */
static const struct {
  const char *program, *prefix, *main;
} programs[] = {{"smooth", NULL, "smooth"},
                {"smooth_blk", "blk_f64", "smooth"},
                {"smooth_f32", "blk_f32", "smooth"},
                {"interp", NULL, "interp"},
                {"ffd", "ffd_basis", "ffd"}};
#define NPROGRAMS ((int)(sizeof programs / sizeof programs[0]))

static cgrid_status program_source(const char *name, const char **src, int *owned) {
  const char *pre = NULL, *main = name;
  for (int i = 0; i < NPROGRAMS; i++)
    if (!strcmp(programs[i].program, name)) {
      pre = programs[i].prefix;
      main = programs[i].main;
    }
  if (!pre) return kernel_source(main, src, owned);
  const char *a, *b;
  int oa, ob;
  CGRID_CALL(kernel_source(pre, &a, &oa));
  cgrid_status st = kernel_source(main, &b, &ob);
  char *cat = NULL;
  if (!st) st = cgrid_calloc(strlen(a) + strlen(b) + 2, 1, &cat);
  if (!st) {
    strcpy(cat, a);
    strcat(cat, "\n");
    strcat(cat, b);
  }
  if (oa) free((void *)a);
  if (!st && ob) free((void *)b);
  if (st) return st;
  *src = cat;
  *owned = 1;
  return CGRID_SUCCESS;
}

static int cache_dir(char *buf, size_t n) {
  const char *x = getenv("XDG_CACHE_HOME"), *home = getenv("HOME");
  if (x && *x) snprintf(buf, n, "%s/cgrid", x);
  else if (home && *home) snprintf(buf, n, "%s/.cache/cgrid", home);
  else return 0;
  if (cgrid_make_folder(buf) == CGRID_SUCCESS) return 1;
  cgrid_debug("kernel cache disabled: %s", cgrid_last_error());
  cgrid_error_clear();
  return 0;
}

static uint64_t cache_key(const struct cgrid_cl_state *cl, const char *name, const char *src) {
  cgrid_hash h;
  cgrid_hash_init(&h);
  cgrid_hash_str(&h, CGRID_VERSION_STRING);
  cgrid_hash_str(&h, name);
  cgrid_hash_str(&h, src);
  cgrid_hash_str(&h, build_options);
  cgrid_hash_str(&h, cl->dev.info.platform);
  cgrid_hash_str(&h, cl->dev.info.name);
  char *version = cgrid_cl_device_str(cl->dev.device, CL_DEVICE_VERSION); /* whole, not cut */
  cgrid_hash_str(&h, version ? version : cl->dev.info.version);
  free(version);
  cgrid_hash_str(&h, cl->dev.info.driver);
  uint64_t key[2];
  cgrid_hash_final(&h, key);
  return key[0] ^ key[1];
}

/* A program from a cache entry, or NULL (and rejected++) if it is absent,
 * torn, corrupt or refused by the driver. */
static cl_program cache_load(cgrid_context ctx, const char *path, uint64_t key) {
  struct cgrid_cl_state *cl = cgrid_cl(ctx);
  size_t len;
  char *buf = read_file(path, &len);
  if (!buf) return NULL; /* no entry: a plain miss */
  cl_program prog = NULL;
  uint64_t hdr[3];
  const char *why = NULL;
  if (len < 32 || memcmp(buf, magic, 8) != 0) why = "bad magic or short header";
  else {
    memcpy(hdr, buf + 8, sizeof hdr);
    if (hdr[0] != key) why = "key mismatch";
    else if (hdr[1] != len - 32) why = "truncated or overlong";
    else if (hdr[2] != cgrid_checksum(buf + 32, len - 32))
      why = "checksum mismatch";
  }
  if (!why) {
    const unsigned char *bin = (const unsigned char *)buf + 32;
    size_t bl = len - 32;
    cl_int err, bst;
    prog = clCreateProgramWithBinary(cl->context, 1, &cl->dev.device, &bl, &bin, &bst, &err);
    if (err != CL_SUCCESS || bst != CL_SUCCESS) why = "driver refused the binary";
    else if (clBuildProgram(prog, 1, &cl->dev.device, build_options, NULL, NULL) != CL_SUCCESS)
      why = "binary failed to build";
    if (why && prog) {
      clReleaseProgram(prog);
      prog = NULL;
    }
  }
  free(buf);
  if (why) {
    ctx->cache_stats.rejected++;
    cgrid_debug("kernel cache: rejected %s (%s); rebuilding", path, why);
    return NULL;
  }
  ctx->cache_stats.hits++;
  cgrid_debug("kernel cache: loaded %s", path);
  return prog;
}

/* Write-to-temp, fsync, rename: readers never see a partial entry. A
 * failure to cache is logged, not fatal. */
static void cache_store(cgrid_context ctx, const char *path, uint64_t key, cl_program prog) {
  double t0 = cgrid_wtime(); /* PoCL compiles every kernel here */
  size_t bl = 0;
  if (clGetProgramInfo(prog, CL_PROGRAM_BINARY_SIZES, sizeof bl, &bl, NULL) != CL_SUCCESS || !bl)
    return;
  unsigned char *bin = malloc(bl);
  if (!bin) return;
  if (clGetProgramInfo(prog, CL_PROGRAM_BINARIES, sizeof bin, &bin, NULL) != CL_SUCCESS) {
    free(bin);
    return;
  }
  char tmp[4200];
  snprintf(tmp, sizeof tmp, "%s.tmpXXXXXX", path);
  int fd = mkstemp(tmp);
  if (fd < 0) {
    free(bin);
    cgrid_debug("kernel cache: cannot create %s: %s", tmp, strerror(errno));
    return;
  }
  uint64_t hdr[3] = {key, bl, cgrid_checksum(bin, bl)};
  int ok = write(fd, magic, 8) == 8 && write(fd, hdr, sizeof hdr) == (ssize_t)sizeof hdr &&
           write(fd, bin, bl) == (ssize_t)bl && fsync(fd) == 0;
  ok = (close(fd) == 0) && ok;
  if (ok && rename(tmp, path) == 0) {
    ctx->cache_stats.written++;
    cgrid_debug("kernel cache: wrote %s (%.0f ms)", path, 1e3 * (cgrid_wtime() - t0));
  } else {
    unlink(tmp);
    cgrid_debug("kernel cache: cannot write %s", path);
  }
  free(bin);
}

static cgrid_status build_from_source(cgrid_context ctx, const char *name, const char *src,
                                      cl_program *out) {
  struct cgrid_cl_state *cl = cgrid_cl(ctx);
  cl_int err;
  cl_program prog = clCreateProgramWithSource(cl->context, 1, &src, NULL, &err);
  CGRID_CL_CHECK(err, "clCreateProgramWithSource", name);
  err = clBuildProgram(prog, 1, &cl->dev.device, build_options, NULL, NULL);
  if (err != CL_SUCCESS) {
    size_t n = 0;
    clGetProgramBuildInfo(prog, cl->dev.device, CL_PROGRAM_BUILD_LOG, 0, NULL, &n);
    char *log = malloc(n + 1);
    if (log) {
      clGetProgramBuildInfo(prog, cl->dev.device, CL_PROGRAM_BUILD_LOG, n, log, NULL);
      log[n] = '\0';
    }
    cgrid_status st = CGRID_ERR(CGRID_ERR_BUILD, "%s in clBuildProgram(%s) on '%s'; build log:\n%s",
                                cgrid_cl_error_name(err), name, cl->dev.info.name,
                                log ? log : "(unavailable)");
    free(log);
    clReleaseProgram(prog);
    return st;
  }
  *out = prog;
  return CGRID_SUCCESS;
}

/* Whether the driver keeps what it compiles in a cache of its own, which
 * an entry of ours would only repeat: PoCL ($POCL_CACHE_DIR, unless
 * POCL_KERNEL_CACHE=0). Its binary is dear besides: handing it out
 * compiles every kernel of the program, where a run compiles only those
 * it launches (seconds on a cold first run). There entries are written by
 * cgrid_context_build_kernels (cgrid cache warm) alone. */
static int driver_caches(const struct cgrid_cl_state *cl) {
  const char *e = getenv("POCL_KERNEL_CACHE");
  return cl->pocl && !(e && !strcmp(e, "0"));
}

/* Program `name` from the context, the cache or its source; store: write
 * its cache entry even where the driver keeps its own. */
static cgrid_status get_program(cgrid_context ctx, const char *name, int store, cl_program *out) {
  struct cgrid_cl_state *cl = cgrid_cl(ctx);
  CGRID_CHECK(cl != NULL, CGRID_ERR_STATE, "context has no OpenCL device");
  cgrid_cl_program_slot *slot = NULL;
  for (int i = 0; i < cl->nprograms && !slot; i++)
    if (!strcmp(cl->programs[i].name, name)) slot = &cl->programs[i];
  if (slot && (slot->cached || !store)) {
    *out = slot->program;
    return CGRID_SUCCESS;
  }
  char dir[4000], path[4100];
  int use_cache = ctx->kernel_cache && cache_dir(dir, sizeof dir);
  if (slot) { /* built here and left to the driver's cache: write it now */
    snprintf(path, sizeof path, "%s/%016llx.clbin", dir, (unsigned long long)slot->key);
    if (use_cache) cache_store(ctx, path, slot->key, slot->program);
    slot->cached = use_cache;
    *out = slot->program;
    return CGRID_SUCCESS;
  }
  CGRID_CHECK(cl->nprograms < CGRID_CL_MAX_PROGRAMS, CGRID_ERR_STATE, "too many programs");
  CGRID_CALL(cgrid_require_fp64(&cl->dev.info));
  const char *src;
  int owned;
  CGRID_CALL(program_source(name, &src, &owned));
  uint64_t key = cache_key(cl, name, src);
  cl_program prog = NULL;
  if (use_cache) {
    snprintf(path, sizeof path, "%s/%016llx.clbin", dir, (unsigned long long)key);
    prog = cache_load(ctx, path, key);
  }
  int cached = prog != NULL;
  cgrid_status st = CGRID_SUCCESS;
  if (!prog) {
    ctx->cache_stats.misses++;
    double t0 = cgrid_wtime();
    st = build_from_source(ctx, name, src, &prog);
    if (!st)
      cgrid_debug("kernel program %s built from source in %.0f ms", name,
                  1e3 * (cgrid_wtime() - t0));
    if (!st && use_cache && (store || !driver_caches(cl))) {
      cache_store(ctx, path, key, prog);
      cached = 1;
    } else if (!st && use_cache) {
      ctx->cache_stats.deferred++;
      cgrid_debug("kernel cache: %s left to the driver's own cache", name);
    }
  }
  if (owned) free((void *)src);
  if (st) return st;
  slot = &cl->programs[cl->nprograms++];
  snprintf(slot->name, sizeof slot->name, "%s", name);
  slot->program = prog;
  slot->key = key;
  slot->cached = cached;
  *out = prog;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_cl_program(cgrid_context ctx, const char *name, cl_program *out) {
  return get_program(ctx, name, 0, out);
}

cgrid_status cgrid_cl_build_all(cgrid_context ctx, int *nprograms) {
  *nprograms = 0;
  for (int i = 0; i < NPROGRAMS; i++) {
    cl_program p;
    CGRID_CALL(get_program(ctx, programs[i].program, 1, &p));
    ++*nprograms;
  }
  return CGRID_SUCCESS;
}

cgrid_status cgrid_cl_kernel(cgrid_context ctx, const char *pname, const char *kname,
                             cl_kernel *k) {
  cl_program prog;
  CGRID_CALL(cgrid_cl_program(ctx, pname, &prog));
  cl_int err;
  *k = clCreateKernel(prog, kname, &err);
  CGRID_CL_CHECK(err, "clCreateKernel", kname);
  return CGRID_SUCCESS;
}

cgrid_status cgrid_cl_shared_kernel(cgrid_context ctx, const char *pname, const char *kname,
                                    cl_kernel *k) {
  struct cgrid_cl_state *cl = cgrid_cl(ctx);
  for (int i = 0; i < cl->nkernels; i++)
    if (!strcmp(cl->kernels[i].name, kname)) {
      *k = cl->kernels[i].kernel;
      return CGRID_SUCCESS;
    }
  CGRID_CHECK(cl->nkernels < CGRID_CL_MAX_KERNELS, CGRID_ERR_STATE, "too many kernels");
  CGRID_CALL(cgrid_cl_kernel(ctx, pname, kname, k));
  snprintf(cl->kernels[cl->nkernels].name, sizeof cl->kernels[0].name, "%s", kname);
  cl->kernels[cl->nkernels++].kernel = *k;
  return CGRID_SUCCESS;
}
