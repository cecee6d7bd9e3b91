/* Blocked multigrid on OpenCL (kernels/smooth.cl mg_blk): the coarse
 * levels' masks, weights and diagonals gathered into one array each, the
 * transfers into one int and one double array, a level table of offsets,
 * and the blocks' states. Level 0 keeps its own buffers. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cl_impl.h"

enum {
  L_N0,
  L_N1,
  L_N2,
  L_ENDS,
  L_MASK,
  L_W,
  L_DIAG,
  L_PI,
  L_PT,
  L_RI,
  L_RW,
  L_X,
  L_S,
  L_R,
  L_INPL,
  MGL_N
};

typedef struct {
  cl_mem lv, maskc, wc, wadjc, diagc, xi, xd, active, rn, rn0;
  cl_mem state[2];     /* the blocks' double state; [1]: float (mixed precision) */
  size_t cap[2];       /* values in state[] */
  int bcap;            /* blocks in active, rn, rn0 */
  int zs;              /* loaded from columns: zero at unknowns, no source */
  cl_kernel cyc;       /* this hierarchy's own: its arguments stay set */
  cl_kernel cycf, def; /* the float cycle and the defect pass (mixed precision) */
} cl_blk;

static const size_t state_value[2] = {sizeof(double), sizeof(float)};

void cgrid_cl_mg_blk_free(struct cgrid_mg *mg) {
  cl_blk *c = mg->blk;
  if (!c) return;
  struct cgrid_cl_state *cl = cgrid_cl(mg->lev[0]->ctx);
  for (int k = 0; k < 2; k++) { /* kept for the next solve */
    size_t bytes = c->cap[k] * state_value[k];
    if (c->state[k] && bytes <= CGRID_CL_SPARE_MAX && bytes > cl->spare_bytes[k]) {
      cgrid_cl_release(&cl->spare[k]);
      cl->spare[k] = c->state[k];
      cl->spare_bytes[k] = bytes;
      c->state[k] = NULL;
    }
  }
  cl_mem *m[] = {&c->lv, &c->maskc,    &c->wc,       &c->wadjc,  &c->diagc, &c->xi,
                 &c->xd, &c->state[0], &c->state[1], &c->active, &c->rn,    &c->rn0};
  for (size_t i = 0; i < sizeof m / sizeof *m; i++) cgrid_cl_release(m[i]);
  cl_kernel *kk[] = {&c->cyc, &c->cycf, &c->def};
  for (size_t i = 0; i < sizeof kk / sizeof *kk; i++)
    if (*kk[i]) clReleaseKernel(*kk[i]);
  free(c);
  mg->blk = NULL;
}

/* Sizes of the gathered arrays (counted with NULL outputs), then filled. */
typedef struct {
  int *lv, *xi;
  unsigned char *mask;
  double *w, *wadj, *diag, *xd;
  size_t nmask, nw, ndiag, nxi, nxd;
} gathered;

static void gather(const struct cgrid_mg *mg, gathered *g) {
  g->nmask = g->nw = g->ndiag = g->nxi = g->nxd = 0;
  for (int l = 0; l < mg->nlev; l++) {
    const struct cgrid_smoother_s *s = mg->lev[l];
    size_t nd = 2 * (size_t)s->dim;
    int *t = g->lv ? g->lv + l * MGL_N : NULL;
    if (t) {
      t[L_N0] = s->n[0];
      t[L_N1] = s->n[1];
      t[L_N2] = s->n[2];
      t[L_ENDS] = cgrid_cl_pack_ends(s);
      t[L_X] = (int)(mg->boff[l][0] / mg->bw); /* in nodes: the kernel scales by bw */
      t[L_S] = (int)(mg->boff[l][1] / mg->bw);
      t[L_R] = (int)(mg->boff[l][2] / mg->bw);
      t[L_INPL] = cgrid_mg_inplace(s);
    }
    if (l > 0) {
      if (t) {
        t[L_MASK] = (int)g->nmask;
        t[L_W] = (int)g->nw;
        t[L_DIAG] = (int)g->ndiag;
        memcpy(g->mask + g->nmask, s->mask, s->nnodes);
        memcpy(g->w + g->nw, s->w, s->nnodes * nd * sizeof(double));
        memcpy(g->wadj + g->nw, s->wadj, s->nnodes * nd * sizeof(double));
        memcpy(g->diag + g->ndiag, s->diag, s->nnodes * sizeof(double));
      }
      g->nmask += s->nnodes;
      g->nw += s->nnodes * nd;
      g->ndiag += s->nnodes;
    }
    if (l == mg->nlev - 1) continue;
    const struct cgrid_mg_xfer *x = &mg->x[l];
    size_t nfs = (size_t)x->nf[0] + x->nf[1] + x->nf[2],
           ncs = (size_t)x->nc[0] + x->nc[1] + x->nc[2];
    if (t) {
      t[L_PI] = (int)g->nxi;
      t[L_RI] = (int)(g->nxi + 2 * nfs);
      t[L_PT] = (int)g->nxd;
      t[L_RW] = (int)(g->nxd + nfs);
      memcpy(g->xi + g->nxi, x->hp_idx, 2 * nfs * sizeof(int));
      memcpy(g->xi + g->nxi + 2 * nfs, x->hr_idx, 3 * ncs * sizeof(int));
      memcpy(g->xd + g->nxd, x->hp_t, nfs * sizeof(double));
      memcpy(g->xd + g->nxd + nfs, x->hr_w, 3 * ncs * sizeof(double));
    }
    g->nxi += 2 * nfs + 3 * ncs;
    g->nxd += nfs + 3 * ncs;
  }
}

static cgrid_status setup(struct cgrid_mg *mg) {
  cgrid_context ctx = mg->lev[0]->ctx;
  CGRID_CALL(cgrid_calloc(1, sizeof(cl_blk), &mg->blk));
  cl_blk *c = mg->blk;
  gathered g = {0};
  gather(mg, &g);
  CGRID_CHECK(mg->bstride < 2147483647u && g.nw < 2147483647u, CGRID_ERR_INVALID_ARG,
              "multigrid levels of %zu nodes exceed the blocked kernel's indexing",
              mg->lev[0]->nnodes);
  cgrid_status st;
  CGRID_TRY(st, cgrid_calloc((size_t)mg->nlev * MGL_N, sizeof(int), &g.lv), done);
  CGRID_TRY(st, cgrid_calloc(g.nmask + 1, 1, &g.mask), done);
  CGRID_TRY(st, cgrid_calloc(g.nw + 1, sizeof(double), &g.w), done);
  CGRID_TRY(st, cgrid_calloc(g.nw + 1, sizeof(double), &g.wadj), done);
  CGRID_TRY(st, cgrid_calloc(g.ndiag + 1, sizeof(double), &g.diag), done);
  CGRID_TRY(st, cgrid_calloc(g.nxi + 1, sizeof(int), &g.xi), done);
  CGRID_TRY(st, cgrid_calloc(g.nxd + 1, sizeof(double), &g.xd), done);
  gather(mg, &g);
  CGRID_TRY(st,
            cgrid_cl_make_buffer(ctx, (size_t)mg->nlev * MGL_N * sizeof(int), g.lv, &c->lv,
                                 "multigrid level table"),
            done);
  CGRID_TRY(st, cgrid_cl_make_buffer(ctx, g.nmask + 1, g.mask, &c->maskc, "coarse masks"), done);
  CGRID_TRY(st,
            cgrid_cl_make_buffer(ctx, (g.nw + 1) * sizeof(double), g.w, &c->wc, "coarse weights"),
            done);
  CGRID_TRY(st,
            cgrid_cl_make_buffer(ctx, (g.nw + 1) * sizeof(double), g.wadj, &c->wadjc,
                                 "coarse adjoint weights"),
            done);
  CGRID_TRY(st,
            cgrid_cl_make_buffer(ctx, (g.ndiag + 1) * sizeof(double), g.diag, &c->diagc,
                                 "coarse diagonals"),
            done);
  CGRID_TRY(
      st, cgrid_cl_make_buffer(ctx, (g.nxi + 1) * sizeof(int), g.xi, &c->xi, "multigrid transfers"),
      done);
  CGRID_TRY(
      st,
      cgrid_cl_make_buffer(ctx, (g.nxd + 1) * sizeof(double), g.xd, &c->xd, "multigrid transfers"),
      done);
  CGRID_TRY(st, cgrid_cl_kernel(ctx, "smooth_blk", "mg_blk", &c->cyc), done);
done:
  free(g.lv);
  free(g.mask);
  free(g.w);
  free(g.wadj);
  free(g.diag);
  free(g.xi);
  free(g.xd);
  return st;
}

/* State k (0 double, 1 float) for nblk blocks: the context's spare when it
 * is large enough (the last solve's, its pages mapped), else a new buffer. */
static cgrid_status reserve_state(struct cgrid_mg *mg, int k) {
  cgrid_context ctx = mg->lev[0]->ctx;
  struct cgrid_cl_state *cl = cgrid_cl(ctx);
  cl_blk *c = mg->blk;
  size_t n = (size_t)mg->nblk * mg->bstride, v = state_value[k];
  if (n <= c->cap[k]) return CGRID_SUCCESS;
  cgrid_cl_release(&c->state[k]);
  c->cap[k] = 0;
  if (cl->spare[k] && cl->spare_bytes[k] >= n * v) {
    c->state[k] = cl->spare[k];
    c->cap[k] = cl->spare_bytes[k] / v;
    cl->spare[k] = NULL;
    cl->spare_bytes[k] = 0;
    return CGRID_SUCCESS;
  }
  CGRID_CALL(cgrid_cl_make_buffer(ctx, n * v, NULL, &c->state[k],
                                  k ? "multigrid float block state" : "multigrid block state"));
  c->cap[k] = n;
  return CGRID_SUCCESS;
}

/* The state, and the per-block flags and norms. */
static cgrid_status reserve(struct cgrid_mg *mg) {
  cgrid_context ctx = mg->lev[0]->ctx;
  cl_blk *c = mg->blk;
  CGRID_CALL(reserve_state(mg, 0));
  if (mg->mixed) {
    CGRID_CALL(reserve_state(mg, 1));
    if (!c->cycf) CGRID_CALL(cgrid_cl_kernel(ctx, "smooth_f32", "mg_blk", &c->cycf));
    if (!c->def) CGRID_CALL(cgrid_cl_kernel(ctx, "smooth_blk", "mg_blk_defect", &c->def));
  }
  if (mg->nblk > c->bcap) {
    cgrid_cl_release(&c->active);
    cgrid_cl_release(&c->rn);
    cgrid_cl_release(&c->rn0);
    c->bcap = 0;
    size_t nq = (size_t)mg->nblk * mg->bw * sizeof(double);
    CGRID_CALL(cgrid_cl_make_buffer(ctx, (size_t)mg->nblk * sizeof(int), NULL, &c->active,
                                    "multigrid block flags"));
    CGRID_CALL(cgrid_cl_make_buffer(ctx, nq, NULL, &c->rn, "multigrid block norms"));
    CGRID_CALL(cgrid_cl_make_buffer(ctx, nq, NULL, &c->rn0, "multigrid block norms"));
    c->bcap = mg->nblk;
  }
  return CGRID_SUCCESS;
}

/* Between the loaded state (and source), or the columns of t (a host
 * array the device uses in place: only called where cgrid_host_memory
 * says so), and the blocks' level 0. */
static cgrid_status pack(struct cgrid_mg *mg, int unpack, const cgrid_cols *t) {
  const struct cgrid_smoother_s *s = mg->lev[0];
  cgrid_context ctx = s->ctx;
  cl_smoother *f = s->impl;
  cl_blk *c = mg->blk;
  cl_uint nn = (cl_uint)s->nnodes, x0 = (cl_uint)mg->boff[0][0], s0 = (cl_uint)mg->boff[0][1];
  cl_uint us = t ? (cl_uint)t->stride : (cl_uint)s->nrhs;
  cl_int nrhs = s->nrhs, nm = t || s->layout == CGRID_LAYOUT_NODE_RHS, hs = s->has_src,
         nblk = mg->nblk, bw = mg->bw, up = unpack, hc = t != NULL;
  cl_ulong bs = mg->bstride;
  cl_mem u = f->u, cols = c->lv; /* cols: any buffer when unused */
  cgrid_status st = CGRID_SUCCESS;
  if (t) {
    size_t bytes = s->nnodes * t->stride * sizeof(double);
    cl_int err, e2;
    u = clCreateBuffer(cgrid_cl(ctx)->context, CL_MEM_READ_WRITE | CL_MEM_USE_HOST_PTR, bytes, t->a,
                       &err);
    cols = clCreateBuffer(cgrid_cl(ctx)->context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                          (size_t)nrhs * sizeof(int), (void *)t->cols, &e2);
    if (err || e2) {
      st = CGRID_ERR(CGRID_ERR_OPENCL, "%s in clCreateBuffer(multigrid columns in place)",
                     cgrid_cl_error_name(err ? err : e2));
      goto done;
    }
  }
  karg a[] = {{sizeof nn, &nn}, {sizeof nrhs, &nrhs}, {sizeof nm, &nm},     MEM_CL(u),
              {sizeof us, &us}, MEM_CL(cols),         {sizeof hc, &hc},     MEM_CL(f->mask),
              MEM_CL(f->src),   {sizeof hs, &hs},     MEM_CL(c->state[0]),  {sizeof bs, &bs},
              {sizeof x0, &x0}, {sizeof s0, &s0},     {sizeof nblk, &nblk}, {sizeof bw, &bw},
              {sizeof up, &up}};
  CGRID_TRY(st, cgrid_cl_launch(ctx, "smooth_blk", "mg_blk_pack", s->nnodes, a, 17), done);
  if (t && unpack) { /* the host sees the kernel's writes after a map */
    cl_int err;
    void *p = clEnqueueMapBuffer(cgrid_cl(ctx)->queue, u, CL_TRUE, CL_MAP_READ, 0,
                                 s->nnodes * t->stride * sizeof(double), 0, NULL, NULL, &err);
    if (!err) err = clEnqueueUnmapMemObject(cgrid_cl(ctx)->queue, u, p, 0, NULL, NULL);
    if (!err) err = clFinish(cgrid_cl(ctx)->queue);
    if (err)
      st =
          CGRID_ERR(CGRID_ERR_OPENCL, "%s mapping the multigrid columns", cgrid_cl_error_name(err));
  }
done:
  if (t) { /* released once the queue is done with them */
    if (u) clReleaseMemObject(u);
    if (cols) clReleaseMemObject(cols);
  }
  return st;
}

cgrid_status cgrid_cl_mg_blk_load(struct cgrid_mg *mg, const cgrid_cols *t) {
  if (!mg->blk) CGRID_CALL(setup(mg));
  CGRID_CALL(reserve(mg));
  ((cl_blk *)mg->blk)->zs = t != NULL && !mg->lev[0]->has_src;
  return pack(mg, 0, t);
}

cgrid_status cgrid_cl_mg_blk_store(struct cgrid_mg *mg, const cgrid_cols *t) {
  return pack(mg, 1, t);
}

static cgrid_status launch_blocks(struct cgrid_mg *mg, cl_kernel k, const karg *a, cl_uint na,
                                  const char *name) {
  cl_command_queue q = cgrid_cl(mg->lev[0]->ctx)->queue;
  for (cl_uint i = 0; i < na; i++)
    CGRID_CL_CHECK(clSetKernelArg(k, i, a[i].size, a[i].ptr), "clSetKernelArg", name);
  size_t global = (size_t)mg->nblk, local = 1; /* a block per work-group: one core each */
  CGRID_CL_CHECK(clEnqueueNDRangeKernel(q, k, 1, NULL, &global, &local, 0, NULL, NULL),
                 "clEnqueueNDRangeKernel", name);
  return CGRID_SUCCESS;
}

/* The mg_blk kernel k (double or float) on the block state st: a cycle or
 * (double, cycle 0) the zero-start norms; hs: level 0 has a source. */
static cgrid_status launch_cycle(struct cgrid_mg *mg, cl_kernel k, cl_mem st, cl_int hs,
                                 cl_int cycle, cl_int zs, const char *name) {
  const struct cgrid_smoother_s *s = mg->lev[0];
  cl_smoother *f = s->impl;
  cl_blk *c = mg->blk;
  cl_int dim = s->dim, nlev = mg->nlev, pre = mg->pre, post = mg->post, cs = mg->csweeps,
         nblk = mg->nblk, bw = mg->bw, wave = s->ctx->mg_wave;
  cl_double om = mg->comega, mom = mg->omega;
  cl_ulong bs = mg->bstride;
  const cl_mem *w0 = s->transpose ? &f->wadj : &f->w, *wc = s->transpose ? &c->wadjc : &c->wc;
  karg a[] = {{sizeof dim, &dim}, {sizeof nlev, &nlev}, MEM_CL(c->lv),      MEM_CL(f->mask),
              MEM_CL(c->maskc),   MEM_CL(*w0),          MEM_CL(*wc),        MEM_CL(f->diag),
              MEM_CL(c->diagc),   MEM_CL(c->xi),        MEM_CL(c->xd),      MEM_CL(st),
              {sizeof bs, &bs},   {sizeof hs, &hs},     {sizeof pre, &pre}, {sizeof post, &post},
              {sizeof cs, &cs},   {sizeof om, &om},     {sizeof mom, &mom}, {sizeof cycle, &cycle},
              MEM_CL(c->active),  MEM_CL(c->rn),        MEM_CL(c->rn0),     {sizeof nblk, &nblk},
              {sizeof bw, &bw},   {sizeof wave, &wave}, {sizeof zs, &zs}};
  return launch_blocks(mg, k, a, sizeof a / sizeof *a, name);
}

/* Mixed precision: the float V-cycle on the correction (cycle), then the
 * double defect pass (the update, the norms, the next source). */
static cgrid_status mixed_cycle(struct cgrid_mg *mg, int cycle) {
  const struct cgrid_smoother_s *s = mg->lev[0];
  cl_smoother *f = s->impl;
  cl_blk *c = mg->blk;
  if (cycle) CGRID_CALL(launch_cycle(mg, c->cycf, c->state[1], 1, 1, 0, "mg_blk (float)"));
  cl_int dim = s->dim, hs = s->has_src, up = cycle, zs = c->zs, nblk = mg->nblk, bw = mg->bw;
  cl_ulong bs = mg->bstride;
  const cl_mem *w0 = s->transpose ? &f->wadj : &f->w;
  karg d[] = {{sizeof dim, &dim}, MEM_CL(c->lv),       MEM_CL(f->mask),      MEM_CL(*w0),
              MEM_CL(f->diag),    MEM_CL(c->state[0]), {sizeof bs, &bs},     MEM_CL(c->state[1]),
              {sizeof hs, &hs},   {sizeof up, &up},    {sizeof zs, &zs},     MEM_CL(c->active),
              MEM_CL(c->rn),      MEM_CL(c->rn0),      {sizeof nblk, &nblk}, {sizeof bw, &bw}};
  return launch_blocks(mg, c->def, d, sizeof d / sizeof *d, "mg_blk_defect");
}

cgrid_status cgrid_cl_mg_blk_cycle(struct cgrid_mg *mg, int cycle, const int *active, double *rn,
                                   double *rn0) {
  const struct cgrid_smoother_s *s = mg->lev[0];
  cl_blk *c = mg->blk;
  cl_command_queue q = cgrid_cl(s->ctx)->queue;
  size_t nq = (size_t)mg->nblk * mg->bw;
  if (cycle)
    CGRID_CL_CHECK(clEnqueueWriteBuffer(q, c->active, CL_FALSE, 0, mg->nblk * sizeof(int), active,
                                        0, NULL, NULL),
                   "clEnqueueWriteBuffer", "multigrid block flags");
  if (mg->mixed)
    CGRID_CALL(mixed_cycle(mg, cycle));
  else
    CGRID_CALL(launch_cycle(mg, c->cyc, c->state[0], s->has_src, cycle, c->zs, "mg_blk"));
  double *p;
  CGRID_CALL(cgrid_calloc(2 * nq, sizeof(double), &p));
  cl_int err = clEnqueueReadBuffer(q, c->rn, CL_TRUE, 0, nq * sizeof(double), p, 0, NULL, NULL);
  if (!cycle)
    err |= clEnqueueReadBuffer(q, c->rn0, CL_TRUE, 0, nq * sizeof(double), p + nq, 0, NULL, NULL);
  if (err != CL_SUCCESS) {
    free(p);
    return CGRID_ERR(CGRID_ERR_OPENCL, "%s in clEnqueueReadBuffer(multigrid block norms)",
                     cgrid_cl_error_name(err));
  }
  for (int k = 0; k < mg->nblk; k++) /* the blocks that ran; the rest keep their norms */
    if (!cycle || active[k])
      for (int j = 0; j < mg->bw; j++) {
        size_t i = (size_t)k * mg->bw + j;
        rn[i] = sqrt(p[i]);
        if (!cycle) rn0[i] = sqrt(p[nq + i]);
      }
  free(p);
  return CGRID_SUCCESS;
}
