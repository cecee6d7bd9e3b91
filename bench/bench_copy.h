/* Copy bounds for the throughput benchmarks (docs/performance.md, "Copy
 * bounds"): a kernel that streams B bytes a point cannot beat the
 * machine's best copy of B bytes. Measured in the benchmark's process,
 * one sample of every copy beside each sample of the kernel:
 *   stream   the STREAM copy, a[i] = b[i] over all cores (OpenMP);
 *   nt       the same with non-temporal stores (x86: _mm_stream_pd),
 *            blocks of 64 KB to whichever thread is free (with other
 *            processes on the cores a static split waits for the slowest);
 *   memcpy   glibc's memcpy, one slice a thread;
 *   cl4/cl8  OpenCL copy kernels of double4 / double8 on the device, a
 *            work-item an element; cl8run: a run of 4096 double8 a
 *            work-item (how CPU devices run loops best).
 * Bandwidths count bytes read plus bytes written (STREAM's convention);
 * each copy moves as many bytes in all as the kernel does. */
#ifndef CGRID_BENCH_COPY_H
#define CGRID_BENCH_COPY_H

#include <omp.h>
#include <stdint.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "bench_util.h"
#include "cl_impl.h"

enum { B_STREAM, B_NT, B_MEMCPY, B_CL4, B_CL8, B_CL8RUN, B_NCOPY };
static const char *const b_copy_names[B_NCOPY] = {"stream", "nt", "memcpy", "cl4", "cl8", "cl8run"};
#define B_CL_RUN 4096

typedef struct {
  size_t n;           /* doubles in each of src, dst (a multiple of 8) */
  double *src, *dst;  /* host arrays, 64-byte aligned */
  cl_command_queue q; /* NULL: no OpenCL device */
  cl_mem csrc, cdst;
  cl_program prog;
  cl_kernel k[3]; /* cl4, cl8, cl8run */
  int samples, taken, warm;
  double *t; /* B_NCOPY * samples seconds */
} b_copy;

static const char b_copy_cl[] =
    "#pragma OPENCL EXTENSION cl_khr_fp64 : enable\n"
    "__kernel void copy4(__global const double4 *a, __global double4 *b) {\n"
    "  size_t i = get_global_id(0); b[i] = a[i]; }\n"
    "__kernel void copy8(__global const double8 *a, __global double8 *b) {\n"
    "  size_t i = get_global_id(0); b[i] = a[i]; }\n"
    "__kernel void copy8run(__global const double8 *a, __global double8 *b, const uint n) {\n"
    "  size_t i = get_global_id(0) * 4096, e = min((size_t)n, i + 4096);\n"
    "  for (; i < e; i++) b[i] = a[i]; }\n";

static void b_copy_die(const char *what, cl_int err) {
  fprintf(stderr, "bench copy bound: %s failed (%d)\n", what, (int)err);
  exit(1);
}

/* Copies of `bytes` in all (bytes/2 read, bytes/2 written), samples of
 * each; on ctx's OpenCL device too where ctx is an OpenCL context. */
static inline void b_copy_init(b_copy *c, cgrid_context ctx, size_t bytes, int samples) {
  memset(c, 0, sizeof *c);
  c->n = (bytes / 2 / sizeof(double) + 7) / 8 * 8;
  c->samples = samples;
  c->t = calloc((size_t)B_NCOPY * samples, sizeof(double));
  if (posix_memalign((void **)&c->src, 64, c->n * sizeof(double)) ||
      posix_memalign((void **)&c->dst, 64, c->n * sizeof(double)) || !c->t)
    b_copy_die("allocation", 0);
#pragma omp parallel for schedule(static)
  for (size_t i = 0; i < c->n; i++) c->src[i] = c->dst[i] = (double)i; /* pages on each thread */
  if (!ctx || strcmp(cgrid_context_backend(ctx), "opencl")) return;
  struct cgrid_cl_state *cl = cgrid_cl(ctx);
  cl_int err;
  const char *srcs[1] = {b_copy_cl};
  size_t sz = c->n * sizeof(double);
  c->q = cl->queue;
  c->csrc = clCreateBuffer(cl->context, CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, sz, c->src, &err);
  if (err) b_copy_die("clCreateBuffer", err);
  c->cdst = clCreateBuffer(cl->context, CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, sz, c->dst, &err);
  if (err) b_copy_die("clCreateBuffer", err);
  c->prog = clCreateProgramWithSource(cl->context, 1, srcs, NULL, &err);
  if (err) b_copy_die("clCreateProgramWithSource", err);
  err = clBuildProgram(c->prog, 1, &cl->dev.device, "", NULL, NULL);
  if (err) b_copy_die("clBuildProgram", err);
  const char *kn[3] = {"copy4", "copy8", "copy8run"};
  cl_uint n8 = (cl_uint)(c->n / 8);
  for (int k = 0; k < 3; k++) {
    c->k[k] = clCreateKernel(c->prog, kn[k], &err);
    if (err) b_copy_die("clCreateKernel", err);
    clSetKernelArg(c->k[k], 0, sizeof(cl_mem), &c->csrc);
    clSetKernelArg(c->k[k], 1, sizeof(cl_mem), &c->cdst);
    if (k == 2) clSetKernelArg(c->k[k], 2, sizeof n8, &n8);
  }
}

static inline void b_copy_stream(double *restrict dst, const double *restrict src, size_t n) {
#pragma omp parallel for schedule(static)
  for (size_t i = 0; i < n; i++) dst[i] = src[i];
}

/* Non-temporal stores where the CPU has them (the written lines bypass
 * the caches: no read for ownership), else the STREAM copy. */
static inline void b_copy_nt(double *restrict dst, const double *restrict src, size_t n) {
#if defined(__SSE2__)
#pragma omp parallel for schedule(dynamic, 1024)
  for (size_t i = 0; i < n; i += 8) {
    _mm_stream_pd(dst + i, _mm_load_pd(src + i));
    _mm_stream_pd(dst + i + 2, _mm_load_pd(src + i + 2));
    _mm_stream_pd(dst + i + 4, _mm_load_pd(src + i + 4));
    _mm_stream_pd(dst + i + 6, _mm_load_pd(src + i + 6));
  }
  _mm_sfence();
#else
  b_copy_stream(dst, src, n);
#endif
}

static inline void b_copy_memcpy(double *dst, const double *src, size_t n) {
#pragma omp parallel
  {
    size_t nt = (size_t)omp_get_num_threads(), t = (size_t)omp_get_thread_num();
    size_t lo = n * t / nt / 8 * 8, hi = t + 1 == nt ? n : n * (t + 1) / nt / 8 * 8;
    memcpy(dst + lo, src + lo, (hi - lo) * sizeof(double));
  }
}

static inline double b_copy_cl_run(b_copy *c, int k) {
  size_t n8 = c->n / 8, g = k == 0 ? c->n / 4 : k == 1 ? n8 : (n8 + B_CL_RUN - 1) / B_CL_RUN;
  size_t local = 1;
  omp_pause_resource_all(omp_pause_soft); /* no spinning host workers on the device's cores */
  double t0 = b_now();
  cl_int err =
      clEnqueueNDRangeKernel(c->q, c->k[k], 1, NULL, &g, k == 2 ? &local : NULL, 0, NULL, NULL);
  if (!err) err = clFinish(c->q);
  if (err) b_copy_die("copy kernel", err);
  return b_now() - t0;
}

/* One sample of every copy (call once beside each sample of the kernel;
 * the first call of b_copy_init's process also warms them up). */
static inline void b_copy_sample(b_copy *c) {
  if (c->taken >= c->samples) return;
  if (!c->warm++) { /* warm-up: threads started, kernels compiled, pages mapped */
    b_copy_stream(c->dst, c->src, c->n);
    b_copy_nt(c->dst, c->src, c->n);
    for (int k = 0; c->q && k < 3; k++) b_copy_cl_run(c, k);
  }
  double *t = c->t + c->taken;
  double t0 = b_now();
  b_copy_stream(c->dst, c->src, c->n);
  t[B_STREAM * c->samples] = b_now() - t0;
  t0 = b_now();
  b_copy_nt(c->dst, c->src, c->n);
  t[B_NT * c->samples] = b_now() - t0;
  t0 = b_now();
  b_copy_memcpy(c->dst, c->src, c->n);
  t[B_MEMCPY * c->samples] = b_now() - t0;
  for (int k = 0; k < 3; k++) t[(B_CL4 + k) * c->samples] = c->q ? b_copy_cl_run(c, k) : 0;
  c->taken++;
}

/* Median bandwidths (bytes read + written a second) of every copy (0: not
 * run), the STREAM copy's, and the best C and best OpenCL copies'. */
typedef struct {
  double bw[B_NCOPY], stream, best_c, best_cl, best;
  int ibest_c, ibest_cl;
} b_copy_bw;

static inline b_copy_bw b_copy_result(b_copy *c) {
  b_copy_bw r;
  memset(&r, 0, sizeof r);
  r.ibest_cl = -1;
  for (int k = 0; k < B_NCOPY && c->taken; k++) {
    double med = b_median(c->t + k * c->samples, c->taken);
    r.bw[k] = med > 0 ? 2.0 * c->n * sizeof(double) / med : 0;
    if (k < B_CL4 && r.bw[k] > r.best_c) {
      r.best_c = r.bw[k];
      r.ibest_c = k;
    }
    if (k >= B_CL4 && r.bw[k] > r.best_cl) {
      r.best_cl = r.bw[k];
      r.ibest_cl = k;
    }
  }
  r.stream = r.bw[B_STREAM];
  r.best = r.best_c > r.best_cl ? r.best_c : r.best_cl;
  c->taken = 0; /* the next measurement takes new samples */
  return r;
}

/* The JSON members for a kernel moving bytes_per_point bytes a point at
 * points_per_s, against the copies of r. */
static inline void b_copy_print(FILE *f, const b_copy_bw *r, double bytes_per_point,
                                double points_per_s) {
  double kb = bytes_per_point * points_per_s;
  fprintf(f, "\"bytes_per_point\":%.0f,\"kernel_bytes_per_s\":%.4e", bytes_per_point, kb);
  for (int k = 0; k < B_NCOPY; k++)
    if (r->bw[k] > 0) fprintf(f, ",\"copy_%s_bytes_per_s\":%.4e", b_copy_names[k], r->bw[k]);
  fprintf(f,
          ",\"best_c_copy\":\"%s\",\"best_cl_copy\":\"%s\",\"stream_copy_points_per_s\":%.4e,"
          "\"best_copy_points_per_s\":%.4e,\"fraction_of_stream_copy\":%.3f,"
          "\"fraction_of_best_copy\":%.3f",
          b_copy_names[r->ibest_c], r->ibest_cl >= 0 ? b_copy_names[r->ibest_cl] : "none",
          r->stream / bytes_per_point, r->best / bytes_per_point, kb / r->stream, kb / r->best);
}

static inline void b_copy_free(b_copy *c) {
  if (c->q) {
    for (int k = 0; k < 3; k++) clReleaseKernel(c->k[k]);
    clReleaseProgram(c->prog);
    clReleaseMemObject(c->csrc);
    clReleaseMemObject(c->cdst);
  }
  free(c->src);
  free(c->dst);
  free(c->t);
  memset(c, 0, sizeof *c);
}

#endif
