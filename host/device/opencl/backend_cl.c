/* The OpenCL backend: device buffers and launches for the operations in
 * cgrid_backend. Data stays on the device between launches. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cl_impl.h"

#define NCHUNK 64 /* residual partial sums (node blocks) per rhs */

int cgrid_cl_pack_ends(const struct cgrid_smoother_s *s) {
  int e = 0;
  for (int i = 0; i < 2 * CGRID_MAX_DIM; i++) e |= (int)s->ends[i] << (2 * i);
  return e;
}

cgrid_status cgrid_cl_make_buffer(cgrid_context ctx, size_t bytes, const void *host, cl_mem *m,
                                  const char *what) {
  cl_int err;
  *m = clCreateBuffer(cgrid_cl(ctx)->context,
                      host ? CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR : CL_MEM_READ_WRITE, bytes,
                      (void *)host, &err);
  CGRID_CL_CHECK(err, "clCreateBuffer", what);
  return CGRID_SUCCESS;
}

void cgrid_cl_release(cl_mem *m) {
  if (*m) clReleaseMemObject(*m);
  *m = NULL;
}

static void cl_smoother_free(struct cgrid_smoother_s *s) {
  cl_smoother *c = s->impl;
  cgrid_cl_release(&c->mask);
  cgrid_cl_release(&c->w);
  cgrid_cl_release(&c->wadj);
  cgrid_cl_release(&c->diag);
  cgrid_cl_release(&c->u);
  cgrid_cl_release(&c->v);
  cgrid_cl_release(&c->src);
  cgrid_cl_release(&c->res);
  cgrid_cl_release(&c->part);
  cgrid_cl_release(&c->part0);
  if (c->jacobi) clReleaseKernel(c->jacobi);
  if (c->residual) clReleaseKernel(c->residual);
  if (c->rb) clReleaseKernel(c->rb);
  free(c);
  s->impl = NULL;
}

static cgrid_status cl_smoother_setup(struct cgrid_smoother_s *s) {
  cl_smoother *c;
  CGRID_CALL(cgrid_calloc(1, sizeof *c, &c));
  s->impl = c; /* freed by the caller's destroy on failure */
  /* the kernels are made at their first use: a blocked solve needs none */
  c->inplace = cgrid_mg_inplace(s);
  CGRID_CALL(cgrid_cl_make_buffer(s->ctx, s->nnodes, s->mask, &c->mask, "smoother mask"));
  CGRID_CALL(cgrid_cl_make_buffer(s->ctx, s->nnodes * 2 * s->dim * sizeof(double), s->w, &c->w,
                                  "smoother weights"));
  CGRID_CALL(cgrid_cl_make_buffer(s->ctx, s->nnodes * 2 * s->dim * sizeof(double), s->wadj,
                                  &c->wadj, "adjoint weights"));
  CGRID_CALL(cgrid_cl_make_buffer(s->ctx, s->nnodes * sizeof(double), s->diag, &c->diag,
                                  "smoother diagonal"));
  return CGRID_SUCCESS;
}

static cgrid_status cl_smoother_load(struct cgrid_smoother_s *s, int nrhs, const double *u,
                                     cgrid_layout layout) {
  cl_smoother *c = s->impl;
  size_t n = s->nnodes * (size_t)nrhs;
  CGRID_CHECK(n < 4294967296ull, CGRID_ERR_INVALID_ARG,
              "%zu nodes x %d rhs exceed the kernels' 32-bit indexing; solve fewer rhs at once",
              s->nnodes, nrhs);
  if (n > c->cap) {
    cl_mem *bufs[4] = {&c->u, &c->v, &c->src, &c->res};
    static const char *const what[4] = {"smoother state", "smoother scratch", "smoother source",
                                        "multigrid residual"};
    c->cap = 0;
    for (int k = 0; k < 4; k++) cgrid_cl_release(bufs[k]);
    for (int k = 0; k < 4; k++)
      CGRID_CALL(cgrid_cl_make_buffer(s->ctx, n * sizeof(double), NULL, bufs[k], what[k]));
    c->cap = n;
  }
  if (nrhs > c->pcap) {
    cgrid_cl_release(&c->part);
    cgrid_cl_release(&c->part0);
    c->pcap = 0;
    CGRID_CALL(cgrid_cl_make_buffer(s->ctx, (size_t)nrhs * NCHUNK * sizeof(double), NULL, &c->part,
                                    "residual partials"));
    CGRID_CALL(cgrid_cl_make_buffer(s->ctx, (size_t)nrhs * NCHUNK * sizeof(double), NULL, &c->part0,
                                    "residual partials"));
    c->pcap = nrhs;
  }
  CGRID_CL_CHECK(clEnqueueWriteBuffer(cgrid_cl(s->ctx)->queue, c->u, CL_TRUE, 0, n * sizeof(double),
                                      u, 0, NULL, NULL),
                 "clEnqueueWriteBuffer", "smoother state");
  s->nrhs = nrhs;
  s->layout = layout;
  return CGRID_SUCCESS;
}

static cgrid_status cl_smoother_store(struct cgrid_smoother_s *s, double *u) {
  cl_smoother *c = s->impl;
  CGRID_CL_CHECK(
      clEnqueueReadBuffer(cgrid_cl(s->ctx)->queue, c->u, CL_TRUE, 0,
                          s->nnodes * (size_t)s->nrhs * sizeof(double), u, 0, NULL, NULL),
      "clEnqueueReadBuffer", "smoother state");
  return CGRID_SUCCESS;
}

static cgrid_status cl_smoother_load_src(struct cgrid_smoother_s *s, const double *src) {
  cl_smoother *c = s->impl;
  if (src)
    CGRID_CL_CHECK(
        clEnqueueWriteBuffer(cgrid_cl(s->ctx)->queue, c->src, CL_TRUE, 0,
                             s->nnodes * (size_t)s->nrhs * sizeof(double), src, 0, NULL, NULL),
        "clEnqueueWriteBuffer", "smoother source");
  return CGRID_SUCCESS;
}

/* Nodes per work-item along i (kernels/smooth.cl FOR_ROW_NODES): whole rows
 * on CPU devices, single nodes on others (pairs where a red-black sweep
 * needs an even count). */
static cl_int row_seg(cgrid_context ctx, int n0, int even) {
  cl_int seg = cgrid_cl(ctx)->cpu ? n0 : 1;
  return even && seg % 2 ? seg + 1 : seg;
}

static size_t row_items(const int *n, cl_int seg) {
  return (size_t)((n[0] + seg - 1) / seg) * n[1] * n[2];
}

/* Work-group size of the row kernels: a few whole rows per group on a CPU
 * (so that every core gets groups even on a 2-D grid of 81 rows), 256 nodes
 * elsewhere. */
static size_t row_wg(cgrid_context ctx) {
  return cgrid_cl(ctx)->cpu ? 4 : 256;
}

/* Launch a row kernel whose arguments are set. */
static cgrid_status row_launch(cgrid_context ctx, cl_kernel k, const int *n, cl_int seg,
                               const char *name) {
  return cgrid_cl_enqueue_wg(ctx, k, row_items(n, seg), row_wg(ctx), name);
}

/* Set arguments, then launch a shared row kernel. */
static cgrid_status row_launch_args(cgrid_context ctx, const char *name, const int *n, cl_int seg,
                                    const karg *a, int nargs) {
  cl_kernel k;
  CGRID_CALL(cgrid_cl_launch(ctx, "smooth", name, 0, a, nargs)); /* arguments only */
  CGRID_CALL(cgrid_cl_shared_kernel(ctx, "smooth", name, &k));
  return row_launch(ctx, k, n, seg, name);
}

static cgrid_status cl_finish(cgrid_context ctx) {
  CGRID_CL_CHECK(clFinish(cgrid_cl(ctx)->queue), "clFinish", "queued kernels");
  return CGRID_SUCCESS;
}

static cl_mem *weights(struct cgrid_smoother_s *s) {
  cl_smoother *c = s->impl;
  return s->transpose ? &c->wadj : &c->w;
}

/* The arguments jacobi and residual share, in their common order. */
static cgrid_status set_grid_args(cl_kernel k, const struct cgrid_smoother_s *s, const char *what) {
  cl_int dim = s->dim, n0 = s->n[0], n1 = s->n[1], n2 = s->n[2], ends = cgrid_cl_pack_ends(s),
         nrhs = s->nrhs, nm = s->layout == CGRID_LAYOUT_NODE_RHS;
  cl_int err = clSetKernelArg(k, 0, sizeof dim, &dim);
  err |= clSetKernelArg(k, 1, sizeof n0, &n0);
  err |= clSetKernelArg(k, 2, sizeof n1, &n1);
  err |= clSetKernelArg(k, 3, sizeof n2, &n2);
  err |= clSetKernelArg(k, 4, sizeof ends, &ends);
  err |= clSetKernelArg(k, 5, sizeof nrhs, &nrhs);
  err |= clSetKernelArg(k, 6, sizeof nm, &nm);
  CGRID_CL_CHECK(err, "clSetKernelArg", what);
  return CGRID_SUCCESS;
}

static cgrid_status cl_rb_sweep(struct cgrid_smoother_s *s, int iters, double omega) {
  cl_smoother *c = s->impl;
  if (!c->rb) CGRID_CALL(cgrid_cl_kernel(s->ctx, "smooth", "rb_sweep", &c->rb));
  CGRID_CALL(set_grid_args(c->rb, s, "rb_sweep"));
  cl_int hs = s->has_src;
  cl_double om = omega;
  cl_int err = clSetKernelArg(c->rb, 7, sizeof(cl_mem), &c->mask);
  err |= clSetKernelArg(c->rb, 8, sizeof(cl_mem), weights(s));
  err |= clSetKernelArg(c->rb, 9, sizeof(cl_mem), &c->u);
  err |= clSetKernelArg(c->rb, 11, sizeof om, &om);
  err |= clSetKernelArg(c->rb, 12, sizeof(cl_mem), &c->src);
  err |= clSetKernelArg(c->rb, 13, sizeof hs, &hs);
  CGRID_CL_CHECK(err, "clSetKernelArg", "rb_sweep");
  cl_int seg = row_seg(s->ctx, s->n[0], 1);
  CGRID_CL_CHECK(clSetKernelArg(c->rb, 14, sizeof seg, &seg), "clSetKernelArg", "rb_sweep");
  for (int it = 0; it < iters; it++)
    for (cl_int color = 0; color < 2; color++) {
      CGRID_CL_CHECK(clSetKernelArg(c->rb, 10, sizeof color, &color), "clSetKernelArg", "rb_sweep");
      CGRID_CALL(row_launch(s->ctx, c->rb, s->n, seg, "rb_sweep"));
    }
  return CGRID_SUCCESS;
}

/* Queued, not waited for: the residual's read or the store waits. */
static cgrid_status cl_smoother_sweep(struct cgrid_smoother_s *s, int iters, double omega) {
  cl_smoother *c = s->impl;
  if (omega != 0 && c->inplace) return cl_rb_sweep(s, iters, omega);
  if (!c->jacobi) CGRID_CALL(cgrid_cl_kernel(s->ctx, "smooth", "jacobi", &c->jacobi));
  CGRID_CALL(set_grid_args(c->jacobi, s, "jacobi"));
  cl_int hs = s->has_src;
  cl_int err = clSetKernelArg(c->jacobi, 7, sizeof(cl_mem), &c->mask);
  err |= clSetKernelArg(c->jacobi, 8, sizeof(cl_mem), weights(s));
  err |= clSetKernelArg(c->jacobi, 13, sizeof(cl_mem), &c->src);
  err |= clSetKernelArg(c->jacobi, 14, sizeof hs, &hs);
  cl_int seg = row_seg(s->ctx, s->n[0], 0);
  err |= clSetKernelArg(c->jacobi, 15, sizeof seg, &seg);
  CGRID_CL_CHECK(err, "clSetKernelArg", "jacobi");
  int passes = omega == 0 ? 1 : 2;
  for (int it = 0; it < iters; it++)
    for (int pass = 0; pass < passes; pass++) {
      cl_int color = omega == 0 ? -1 : pass;
      cl_double om = omega == 0 ? 1.0 : omega;
      err = clSetKernelArg(c->jacobi, 9, sizeof(cl_mem), &c->u);
      err |= clSetKernelArg(c->jacobi, 10, sizeof(cl_mem), &c->v);
      err |= clSetKernelArg(c->jacobi, 11, sizeof color, &color);
      err |= clSetKernelArg(c->jacobi, 12, sizeof om, &om);
      CGRID_CL_CHECK(err, "clSetKernelArg", "jacobi");
      CGRID_CALL(row_launch(s->ctx, c->jacobi, s->n, seg, omega == 0 ? "jacobi" : "sor"));
      cl_mem t = c->u;
      c->u = c->v;
      c->v = t;
    }
  return CGRID_SUCCESS;
}

static cgrid_status cl_smoother_residual(struct cgrid_smoother_s *s, double *rn, double *r0) {
  cl_smoother *c = s->impl;
  cl_command_queue q = cgrid_cl(s->ctx)->queue;
  cl_int hs = s->has_src, nblk = NCHUNK, nrhs = s->nrhs, nm = s->layout == CGRID_LAYOUT_NODE_RHS,
         want0 = r0 != NULL;
  cl_uint nn = (cl_uint)s->nnodes;
  if (!c->residual) CGRID_CALL(cgrid_cl_kernel(s->ctx, "smooth", "residual", &c->residual));
  CGRID_CALL(set_grid_args(c->residual, s, "residual"));
  cl_int err = clSetKernelArg(c->residual, 7, sizeof(cl_mem), &c->mask);
  err |= clSetKernelArg(c->residual, 8, sizeof(cl_mem), weights(s));
  err |= clSetKernelArg(c->residual, 9, sizeof(cl_mem), &c->u);
  err |= clSetKernelArg(c->residual, 10, sizeof(cl_mem), &c->src);
  err |= clSetKernelArg(c->residual, 11, sizeof hs, &hs);
  err |= clSetKernelArg(c->residual, 12, sizeof(cl_mem), &c->v); /* scratch between sweeps */
  err |= clSetKernelArg(c->residual, 13, sizeof(cl_mem), &c->res);
  err |= clSetKernelArg(c->residual, 14, sizeof want0, &want0);
  cl_int seg = row_seg(s->ctx, s->n[0], 0);
  err |= clSetKernelArg(c->residual, 15, sizeof seg, &seg);
  CGRID_CL_CHECK(err, "clSetKernelArg", "residual");
  CGRID_CALL(row_launch(s->ctx, c->residual, s->n, seg, "residual"));
  karg a[] = {{sizeof nrhs, &nrhs}, {sizeof nn, &nn}, {sizeof nm, &nm},
              {sizeof nblk, &nblk}, MEM_CL(c->v),     MEM_CL(c->res),
              MEM_CL(c->part),      MEM_CL(c->part0), {sizeof want0, &want0}};
  size_t g2[2] = {(size_t)s->nrhs, NCHUNK}, n = (size_t)s->nrhs * NCHUNK;
  cl_kernel ks;
  CGRID_CALL(cgrid_cl_launch(s->ctx, "smooth", "residual_sum", 0, a, 9));
  CGRID_CALL(cgrid_cl_shared_kernel(s->ctx, "smooth", "residual_sum", &ks));
  CGRID_CL_CHECK(clEnqueueNDRangeKernel(q, ks, 2, NULL, g2, NULL, 0, NULL, NULL),
                 "clEnqueueNDRangeKernel", "residual_sum");
  double *p;
  CGRID_CALL(cgrid_calloc(2 * n, sizeof(double), &p));
  err = clEnqueueReadBuffer(q, c->part, CL_TRUE, 0, n * sizeof(double), p, 0, NULL, NULL);
  if (want0)
    err |= clEnqueueReadBuffer(q, c->part0, CL_TRUE, 0, n * sizeof(double), p + n, 0, NULL, NULL);
  if (err != CL_SUCCESS) {
    free(p);
    return CGRID_ERR(CGRID_ERR_OPENCL, "%s in clEnqueueReadBuffer(residual partials)",
                     cgrid_cl_error_name(err));
  }
  for (int r = 0; r < s->nrhs; r++) {
    double x = 0, y = 0;
    for (int k = 0; k < NCHUNK; k++) {
      x += p[r * NCHUNK + k];
      y += p[n + r * NCHUNK + k];
    }
    rn[r] = sqrt(x);
    if (want0) r0[r] = sqrt(y);
  }
  free(p);
  return CGRID_SUCCESS;
}

/* ---- multigrid transfers (kernels/smooth.cl) --------------------------- */
static cgrid_status cl_mg_restrict(struct cgrid_smoother_s *f, struct cgrid_smoother_s *c,
                                   const struct cgrid_mg_xfer *x) {
  cl_smoother *cf = f->impl, *cc = c->impl;
  cl_int dim = f->dim, n0 = f->n[0], n1 = f->n[1], n2 = f->n[2], ends = cgrid_cl_pack_ends(f),
         nrhs = f->nrhs, nm = f->layout == CGRID_LAYOUT_NODE_RHS, hs = f->has_src;
  cl_int c0 = c->n[0], c1 = c->n[1], c2 = c->n[2], segf = row_seg(f->ctx, f->n[0], 0),
         segc = row_seg(f->ctx, c->n[0], 0);
  karg r[] = {{sizeof dim, &dim},   {sizeof n0, &n0},     {sizeof n1, &n1}, {sizeof n2, &n2},
              {sizeof ends, &ends}, {sizeof nrhs, &nrhs}, {sizeof nm, &nm}, MEM_CL(cf->mask),
              MEM_CL(*weights(f)),  MEM_CL(cf->u),        MEM_CL(cf->src),  {sizeof hs, &hs},
              MEM_CL(cf->diag),     MEM_CL(cf->res),      {sizeof segf, &segf}};
  CGRID_CALL(row_launch_args(f->ctx, "mg_residual", f->n, segf, r, 15));
  karg a[] = {{sizeof n0, &n0}, {sizeof n1, &n1}, {sizeof n2, &n2},     {sizeof c0, &c0},
              {sizeof c1, &c1}, {sizeof c2, &c2}, {sizeof nrhs, &nrhs}, {sizeof nm, &nm},
              MEM_CL(cc->mask), MEM_CL(cc->diag), MEM(&x->r_idx),       MEM(&x->r_w),
              MEM_CL(cf->res),  MEM_CL(cc->src),  MEM_CL(cc->u),        {sizeof segc, &segc}};
  CGRID_CALL(row_launch_args(f->ctx, "mg_restrict", c->n, segc, a, 16));
  return CGRID_SUCCESS;
}

static cgrid_status cl_mg_prolong(struct cgrid_smoother_s *f, struct cgrid_smoother_s *c,
                                  const struct cgrid_mg_xfer *x) {
  cl_smoother *cf = f->impl, *cc = c->impl;
  cl_int n0 = f->n[0], n1 = f->n[1], n2 = f->n[2], c0 = c->n[0], c1 = c->n[1], c2 = c->n[2],
         nrhs = f->nrhs, nm = f->layout == CGRID_LAYOUT_NODE_RHS, seg = row_seg(f->ctx, f->n[0], 0);
  karg a[] = {{sizeof n0, &n0}, {sizeof n1, &n1}, {sizeof n2, &n2},     {sizeof c0, &c0},
              {sizeof c1, &c1}, {sizeof c2, &c2}, {sizeof nrhs, &nrhs}, {sizeof nm, &nm},
              MEM_CL(cf->mask), MEM(&x->p_idx),   MEM(&x->p_t),         MEM_CL(cc->u),
              MEM_CL(cf->u),    {sizeof seg, &seg}};
  return row_launch_args(f->ctx, "mg_prolong", f->n, seg, a, 14);
}

const cgrid_backend cgrid_backend_opencl = {
    .name = "opencl",
    .list = cgrid_cl_list,
    .open = cgrid_cl_open,
    .close = cgrid_cl_close,
    .build_programs = cgrid_cl_build_all,
    .smoother_setup = cl_smoother_setup,
    .smoother_free = cl_smoother_free,
    .smoother_load = cl_smoother_load,
    .smoother_sweep = cl_smoother_sweep,
    .smoother_residual = cl_smoother_residual,
    .smoother_store = cl_smoother_store,
    .smoother_load_src = cl_smoother_load_src,
    .finish = cl_finish,
    .mg_restrict = cl_mg_restrict,
    .mg_prolong = cl_mg_prolong,
    .mg_blk_load = cgrid_cl_mg_blk_load,
    .mg_blk_store = cgrid_cl_mg_blk_store,
    .mg_blk_cycle = cgrid_cl_mg_blk_cycle,
    .mg_blk_free = cgrid_cl_mg_blk_free,
    .buf_alloc = cgrid_cl_buf_alloc,
    .buf_free = cgrid_cl_buf_free,
    .buf_write = cgrid_cl_buf_write,
    .buf_read = cgrid_cl_buf_read,
    .buf_alloc_host = cgrid_cl_buf_alloc_host,
    .buf_wrap_read = cgrid_cl_buf_wrap_read,
    .buf_write_finite = cgrid_cl_buf_write_finite,
    .field = cgrid_cl_field,
    .field_t = cgrid_cl_field_t,
    .interp = cgrid_cl_interp,
    .interp_t = cgrid_cl_interp_t,
    .ffd_apply = cgrid_cl_ffd_apply,
    .ffd_apply_t = cgrid_cl_ffd_apply_t,
};
