/* OpenCL backend, part 2: buffers, the perturbation field, interpolation
 * and the transposes (kernels/interp.cl). */
#include <stdlib.h>
#include <string.h>

#include "cl_impl.h"

cgrid_status cgrid_cl_buf_alloc(cgrid_context ctx, cgrid_buf *b, size_t bytes, const void *init) {
  cl_int err;
  if (!bytes) bytes = 8;
  b->p = clCreateBuffer(cgrid_cl(ctx)->context,
                        init ? CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR : CL_MEM_READ_WRITE, bytes,
                        (void *)init, &err);
  CGRID_CL_CHECK(err, "clCreateBuffer", "model buffer");
  b->bytes = bytes;
  return CGRID_SUCCESS;
}

/* On a CPU device the buffer uses the host array as its storage
 * (CL_MEM_USE_HOST_PTR) when the array has the device's base address
 * alignment: kernels write it in place, reading it back is a map. A GPU,
 * or a misaligned array (a caller's seed), gets an ordinary buffer. */
cgrid_status cgrid_cl_buf_alloc_host(cgrid_context ctx, cgrid_buf *b, size_t bytes, void *host) {
  if (!bytes || !cgrid_host_memory(ctx, host)) return cgrid_cl_buf_alloc(ctx, b, bytes, host);
  cl_int err;
  b->p = clCreateBuffer(cgrid_cl(ctx)->context, CL_MEM_READ_WRITE | CL_MEM_USE_HOST_PTR, bytes,
                        host, &err);
  CGRID_CL_CHECK(err, "clCreateBuffer", "host-backed model buffer");
  b->bytes = bytes;
  b->host = host;
  return CGRID_SUCCESS;
}

/* The storage starts at the array's address rounded down to the device's
 * base address alignment (same page: those bytes are mapped, and no kernel
 * reads them), so that PoCL uses the array itself rather than a copy. */
cgrid_status cgrid_cl_buf_wrap_read(cgrid_context ctx, cgrid_buf *b, size_t bytes,
                                    const void *host) {
  size_t lead = (uintptr_t)host % cgrid_cl(ctx)->align;
  cl_int err;
  b->p = clCreateBuffer(cgrid_cl(ctx)->context, CL_MEM_READ_ONLY | CL_MEM_USE_HOST_PTR,
                        lead + bytes, (char *)host - lead, &err);
  CGRID_CL_CHECK(err, "clCreateBuffer", "seed read in place");
  b->bytes = bytes;
  b->off = lead / sizeof(double);
  return CGRID_SUCCESS;
}

void cgrid_cl_buf_free(cgrid_context ctx, cgrid_buf *b) {
  (void)ctx;
  if (b->p) clReleaseMemObject((cl_mem)b->p);
  b->p = NULL;
  b->host = NULL;
  b->bytes = 0;
  b->off = 0;
}

cgrid_status cgrid_cl_buf_write(cgrid_context ctx, cgrid_buf *b, const void *src) {
  CGRID_CL_CHECK(clEnqueueWriteBuffer(cgrid_cl(ctx)->queue, (cl_mem)b->p, CL_TRUE, 0, b->bytes, src,
                                      0, NULL, NULL),
                 "clEnqueueWriteBuffer", "model buffer");
  return CGRID_SUCCESS;
}

/* Through a write map: on a CPU device the runtime's storage itself (no
 * second copy), on a GPU a staging area sent at the unmap. */
cgrid_status cgrid_cl_buf_write_finite(cgrid_context ctx, cgrid_buf *b, const double *src,
                                       size_t *bad) {
  cl_int err;
  double *q = clEnqueueMapBuffer(cgrid_cl(ctx)->queue, (cl_mem)b->p, CL_TRUE,
                                 CL_MAP_WRITE_INVALIDATE_REGION, 0, b->bytes, 0, NULL, NULL, &err);
  CGRID_CL_CHECK(err, "clEnqueueMapBuffer", "model buffer");
  *bad = cgrid_copy_finite(q, src, b->bytes / sizeof(double));
  CGRID_CL_CHECK(clEnqueueUnmapMemObject(cgrid_cl(ctx)->queue, (cl_mem)b->p, q, 0, NULL, NULL),
                 "clEnqueueUnmapMemObject", "model buffer");
  return CGRID_SUCCESS;
}

cgrid_status cgrid_cl_buf_read(cgrid_context ctx, const cgrid_buf *b, void *dst) {
  if (b->host && dst == b->host) { /* a map: the runtime syncs its storage with the array */
    cl_int err;
    void *q = clEnqueueMapBuffer(cgrid_cl(ctx)->queue, (cl_mem)b->p, CL_TRUE, CL_MAP_READ, 0,
                                 b->bytes, 0, NULL, NULL, &err);
    CGRID_CL_CHECK(err, "clEnqueueMapBuffer", "host-backed model buffer");
    if (q != dst) memcpy(dst, q, b->bytes); /* a runtime that kept its own copy */
    CGRID_CL_CHECK(clEnqueueUnmapMemObject(cgrid_cl(ctx)->queue, (cl_mem)b->p, q, 0, NULL, NULL),
                   "clEnqueueUnmapMemObject", "host-backed model buffer");
    return CGRID_SUCCESS;
  }
  CGRID_CL_CHECK(clEnqueueReadBuffer(cgrid_cl(ctx)->queue, (cl_mem)b->p, CL_TRUE, 0, b->bytes, dst,
                                     0, NULL, NULL),
                 "clEnqueueReadBuffer", "model buffer");
  return CGRID_SUCCESS;
}

/* Enqueue k over `global` work-items in work-groups of 256 (fewer if the
 * kernel allows fewer), the range padded to whole groups (kernels check
 * their bounds): the runtime's own choice for a prime-sized range is tiny
 * groups, each with its overhead, and one group size for every launch means
 * one work-group function to compile (PoCL compiles one per size). */
cgrid_status cgrid_cl_enqueue_wg(cgrid_context ctx, cl_kernel k, size_t global, size_t wg,
                                 const char *name) {
  if (!global) return CGRID_SUCCESS;
  size_t kmax = 0;
  if (clGetKernelWorkGroupInfo(k, cgrid_cl(ctx)->dev.device, CL_KERNEL_WORK_GROUP_SIZE, sizeof kmax,
                               &kmax, NULL) == CL_SUCCESS &&
      kmax > 0 && kmax < wg)
    wg = kmax;
  size_t padded = (global + wg - 1) / wg * wg;
  CGRID_CL_CHECK(
      clEnqueueNDRangeKernel(cgrid_cl(ctx)->queue, k, 1, NULL, &padded, &wg, 0, NULL, NULL),
      "clEnqueueNDRangeKernel", name);
  return CGRID_SUCCESS;
}

cgrid_status cgrid_cl_enqueue(cgrid_context ctx, cl_kernel k, size_t global, const char *name) {
  return cgrid_cl_enqueue_wg(ctx, k, global, 256, name);
}

cgrid_status cgrid_cl_launch(cgrid_context ctx, const char *prog, const char *name, size_t global,
                             const karg *args, int nargs) {
  cl_kernel k;
  CGRID_CALL(cgrid_cl_shared_kernel(ctx, prog, name, &k));
  for (int i = 0; i < nargs; i++)
    CGRID_CL_CHECK(clSetKernelArg(k, i, args[i].size, args[i].ptr), "clSetKernelArg", name);
  return cgrid_cl_enqueue(ctx, k, global, name);
}

static cgrid_status launch(cgrid_context ctx, const char *name, size_t global, const karg *args,
                           int nargs) {
  return cgrid_cl_launch(ctx, "interp", name, global, args, nargs);
}


cgrid_status cgrid_cl_field(cgrid_context ctx, size_t nnodes, int ncol, int dim,
                             const cgrid_buf *T, const cgrid_buf *v, cgrid_buf *field) {
  cl_uint nn = (cl_uint)nnodes;
  cl_int nc = ncol, d = dim;
  karg a[] = {{sizeof nn, &nn}, {sizeof nc, &nc}, {sizeof d, &d}, MEM(T), MEM(v), MEM(field)};
  return launch(ctx, T->f32 ? "field_f32" : "field", nnodes, a, 6);
}

cgrid_status cgrid_cl_field_t(cgrid_context ctx, size_t nnodes, int ncol, int dim,
                              const cgrid_buf *T, const cgrid_buf *g, cgrid_buf *part,
                              cgrid_buf *gcol) {
  cl_uint nn = (cl_uint)nnodes;
  cl_int nc = ncol, d = dim, nb = CGRID_FIELD_T_BLOCKS;
  int rows = cgrid_cl(ctx)->cpu; /* a CPU streams rows best */
  const char *name =
      rows ? (T->f32 ? "field_t_rows_f32" : "field_t_rows") : (T->f32 ? "field_t_f32" : "field_t");
  karg a[] = {{sizeof nn, &nn}, {sizeof nc, &nc}, {sizeof d, &d}, {sizeof nb, &nb},
              MEM(T),           MEM(g),           MEM(part)};
  /* rows: work-groups of one block each, so that every core takes blocks;
   * else work-groups along the columns: neighbouring work-items read
   * neighbouring entries */
  size_t one[2] = {1, 1}, l16[2] = {16, 1};
  size_t grows[2] = {CGRID_FIELD_T_BLOCKS, 1},
         gcols[2] = {((size_t)ncol + 15) / 16 * 16, CGRID_FIELD_T_BLOCKS};
  CGRID_CALL(cgrid_cl_launch(ctx, "interp", name, 0, a, 7)); /* arguments only */
  cl_kernel k;
  CGRID_CALL(cgrid_cl_shared_kernel(ctx, "interp", name, &k));
  CGRID_CL_CHECK(clEnqueueNDRangeKernel(cgrid_cl(ctx)->queue, k, rows ? 1 : 2, NULL,
                                        rows ? grows : gcols, rows ? one : l16, 0, NULL, NULL),
                 "clEnqueueNDRangeKernel", name);
  karg s[] = {{sizeof nc, &nc}, {sizeof nb, &nb}, MEM(part), MEM(gcol)};
  return launch(ctx, "field_t_sum", (size_t)ncol, s, 4);
}

/* Slots per work-item of the interpolation kernels: on a CPU device long
 * runs in work-groups of one (scalar loads; at least 64 work-items so that
 * every core gets some), on a GPU one point per work-item in work-groups of
 * 256. ctx->interp_run > 0 overrides (CGRID_INTERP_RUN; 1 on a CPU is the
 * work-item-per-point launch, for benchmarks). */
static cl_uint interp_run(cgrid_context ctx, size_t npts) {
  if (ctx->interp_run > 0) return (cl_uint)ctx->interp_run;
  if (!cgrid_cl(ctx)->cpu) return 1;
  size_t run = npts / 64;
  return (cl_uint)(run < 64 ? 64 : run > 4096 ? 4096 : run);
}

/* Kernel `name` of interp.cl over n items in runs of `run` per work-item:
 * work-groups of one for runs, of 256 for single items. */
static cgrid_status launch_runs(cgrid_context ctx, const char *name, size_t n, cl_uint run,
                                const karg *a, int na) {
  CGRID_CALL(cgrid_cl_launch(ctx, "interp", name, 0, a, na)); /* arguments only */
  cl_kernel k;
  CGRID_CALL(cgrid_cl_shared_kernel(ctx, "interp", name, &k));
  return cgrid_cl_enqueue_wg(ctx, k, (n + run - 1) / run, run > 1 ? 1 : 256, name);
}

/* interp3_base_nt (x_out by non-temporal whole-line stores): where
 * cgrid_interp_streams says, no periodic axis, runs of points on a CPU
 * device, and
 * buffers on 64-byte boundaries (so that 8 points are 3 whole lines). */
static int interp_streams(cgrid_context ctx, const cgrid_interp *ip, cl_uint run) {
  return cgrid_interp_streams(ip) && ip->base && cgrid_cl(ctx)->cpu &&
         run >= 64 && cgrid_cl(ctx)->align >= 64 && cgrid_cl(ctx)->align % 64 == 0;
}

cgrid_status cgrid_cl_interp(cgrid_context ctx, const cgrid_interp *ip, const cgrid_buf *field,
                              const cgrid_buf *x_in, cgrid_buf *x_out) {
  cl_uint np = (cl_uint)ip->npts, run = interp_run(ctx, ip->npts);
  cl_int srt = ip->sorted, slots = x_in == &ip->x0, d = ip->dim, n0 = ip->n[0], n1 = ip->n[1],
         n2 = ip->n[2], per = ip->periodic;
  cl_mem in = x_in ? (cl_mem)x_in->p : NULL; /* NULL: a zero base (the kernels' BASE3) */
  if (interp_streams(ctx, ip, run)) {
    karg s[] = {{sizeof np, &np},  {sizeof run, &run}, {sizeof n0, &n0},
                {sizeof n1, &n1},  MEM(&ip->cell),     MEM(&ip->xi),
                MEM(field),        MEM_CL(in),         MEM(x_out)};
    return launch_runs(ctx, "interp3_base_nt", ip->npts, run, s, 9);
  }
  const cgrid_buf *order = ip->sorted ? &ip->order : &ip->cell; /* never read unsorted */
  karg a[15] = {
      {sizeof np, &np}, {sizeof run, &run}, {sizeof srt, &srt}, {sizeof slots, &slots}, MEM(order)};
  int na = 5;
  const char *name;
  if (ip->base) { /* no periodic axis: n0 (and n1 in 3-D) */
    name = ip->dim == 2 ? "interp2_base" : "interp3_base";
    a[na++] = (karg){sizeof n0, &n0};
    if (ip->dim == 3) a[na++] = (karg){sizeof n1, &n1};
  } else {
    name = ip->dim == 3 ? "interp3" : "interp";
    if (ip->dim != 3) a[na++] = (karg){sizeof d, &d};
    a[na++] = (karg){sizeof n0, &n0};
    a[na++] = (karg){sizeof n1, &n1};
    a[na++] = (karg){sizeof n2, &n2};
    a[na++] = (karg){sizeof per, &per};
  }
  a[na++] = (karg)MEM(&ip->cell);
  a[na++] = (karg)MEM(&ip->xi);
  a[na++] = (karg)MEM(field);
  a[na++] = (karg)MEM_CL(in);
  a[na++] = (karg)MEM(x_out);
  return launch_runs(ctx, name, ip->npts, run, a, na);
}

cgrid_status cgrid_cl_interp_t(cgrid_context ctx, const cgrid_interp *ip, const cgrid_buf *u,
                               cgrid_buf *g) {
  cl_uint nn = (cl_uint)ip->nnodes, run = interp_run(ctx, ip->nnodes), uo = (cl_uint)u->off;
  cl_int d = ip->dim;
  karg a[] = {{sizeof nn, &nn}, {sizeof run, &run}, {sizeof d, &d},
              MEM(&ip->tptr),   MEM(&ip->tpt),      MEM(&ip->tw),
              MEM(u),           {sizeof uo, &uo},   MEM(g)};
  const char *name = d == 3 ? "interp_t3" : "interp_t";
  if (d == 3) memmove(a + 2, a + 3, 6 * sizeof(karg)); /* no dim */
  return launch_runs(ctx, name, ip->nnodes, run, a, d == 3 ? 8 : 9);
}

/* The arguments both FFD kernels start with: npts, n0..n2, basis, the
 * degree per axis, u and the inside flags (10 entries of a). */
typedef struct {
  cl_uint np;
  cl_int v[7];
} ffd_head;

static void ffd_args(const cgrid_ffd_points *fp, ffd_head *h, karg *a) {
  const int v[7] = {fp->n[0],      fp->n[1],      fp->n[2],     fp->basis,
                    fp->degree[0], fp->degree[1], fp->degree[2]};
  h->np = (cl_uint)fp->npts;
  a[0] = (karg){sizeof h->np, &h->np};
  for (int i = 0; i < 7; i++) {
    h->v[i] = v[i];
    a[1 + i] = (karg){sizeof h->v[i], &h->v[i]};
  }
  a[8] = (karg)MEM(&fp->u);
  a[9] = (karg)MEM(&fp->in);
}

cgrid_status cgrid_cl_ffd_apply(cgrid_context ctx, const cgrid_ffd_points *fp, const cgrid_buf *P,
                                const cgrid_buf *x_in, cgrid_buf *x_out) {
  ffd_head h;
  karg a[13] = {[10] = MEM(P), [11] = MEM(x_in), [12] = MEM(x_out)};
  ffd_args(fp, &h, a);
  return cgrid_cl_launch(ctx, "ffd", "ffd_apply", fp->npts, a, 13);
}

cgrid_status cgrid_cl_ffd_apply_t(cgrid_context ctx, const cgrid_ffd_points *fp,
                                  const cgrid_buf *s, cgrid_buf *G) {
  ffd_head h;
  cl_uint so = (cl_uint)s->off;
  karg a[13] = {[10] = MEM(s), [11] = {sizeof so, &so}, [12] = MEM(G)};
  ffd_args(fp, &h, a);
  return cgrid_cl_launch(ctx, "ffd", "ffd_apply_t", (size_t)fp->n[0] * fp->n[1] * fp->n[2], a, 13);
}
