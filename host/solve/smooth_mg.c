/* Geometric multigrid for the smoothing equations: V-cycles of red-black
 * Gauss-Seidel, rediscretized coarse levels (every other node along each
 * axis that can be halved, coordinates sampled, the same weight rule on
 * the level-0 index spacing), multilinear prolongation and its scaled
 * transpose as restriction. A coarse node is Dirichlet where any fine node
 * it restricts from is (build_xfer), so internal walls cut every level.
 * Should the cycles stall the solve goes on with SOR, so the answer is
 * always the one every solver converges to. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cgrid_impl.h"


/* Coarse node count along an axis, or n if the axis is not halved. */
static int coarse_count(int n, cgrid_end e) {
  if (e == CGRID_END_PERIODIC) return (n % 2 == 0 && n >= 6) ? n / 2 : n;
  return n >= 5 ? n / 2 + 1 : n;
}

/* Fine index of coarse index I along an axis of nf nodes halved to nc. */
static int fine_of(int I, int nf, int nc) {
  return nc == nf ? I : (2 * I < nf ? 2 * I : nf - 1);
}

/* The transfer tables, and the coarse Dirichlet mask: a coarse node is
 * Dirichlet (zero correction) where any fine node it restricts from is, so
 * that an internal wall of Dirichlet nodes between coarse nodes still cuts
 * the coarse problem as it cuts the fine one (what lies behind it stays
 * exactly as it was). */
static cgrid_status build_xfer(cgrid_context ctx, struct cgrid_mg_xfer *x, int dim,
                               const cgrid_end *ends, const unsigned char *fmask,
                               unsigned char *cmask) {
  const cgrid_backend *b = ctx->backend;
  size_t nfs = 0, ncs = 0;
  for (int a = 0; a < CGRID_MAX_DIM; a++) {
    nfs += (size_t)x->nf[a];
    ncs += (size_t)x->nc[a];
  }
  int32_t *pi = NULL, *ri = NULL;
  double *pt = NULL, *rw = NULL;
  cgrid_status st;
  CGRID_TRY(st, cgrid_calloc(2 * nfs, sizeof *pi, &pi), done);
  CGRID_TRY(st, cgrid_calloc(nfs, sizeof *pt, &pt), done);
  CGRID_TRY(st, cgrid_calloc(3 * ncs, sizeof *ri, &ri), done);
  CGRID_TRY(st, cgrid_calloc(3 * ncs, sizeof *rw, &rw), done);
  size_t of = 0, oc = 0;
  for (int a = 0; a < CGRID_MAX_DIM; a++) {
    int nf = x->nf[a], nc = x->nc[a], per = a < dim && ends[2 * a] == CGRID_END_PERIODIC;
    for (int i = 0; i < nf; i++) {
      int i0 = i, i1 = i;
      double t = 0;
      if (nc != nf) {
        i0 = i / 2 < nc - 1 ? i / 2 : nc - 1;
        if (!per && i0 == nc - 1) i0 = nc - 2;
        i1 = per ? (i0 + 1) % nc : i0 + 1;
        int f0 = fine_of(i0, nf, nc), f1 = per && i1 == 0 ? nf : fine_of(i1, nf, nc);
        t = (double)(i - f0) / (f1 - f0);
      }
      pi[2 * (of + i)] = i0;
      pi[2 * (of + i) + 1] = i1;
      pt[of + i] = t;
    }
    for (int I = 0; I < nc; I++) { /* the transpose, normalized to sum 1 */
      int cnt = 0;
      double sum = 0;
      for (int k = 0; k < 3; k++) ri[3 * (oc + I) + k] = -1;
      for (int i = 0; i < nf; i++) {
        double w = (pi[2 * (of + i)] == I ? 1 - pt[of + i] : 0) +
                   (pi[2 * (of + i) + 1] == I && nc != nf ? pt[of + i] : 0);
        if (w <= 0 || cnt == 3) continue;
        ri[3 * (oc + I) + cnt] = i;
        rw[3 * (oc + I) + cnt++] = w;
        sum += w;
      }
      for (int k = 0; k < cnt; k++) rw[3 * (oc + I) + k] /= sum;
    }
    of += (size_t)nf;
    oc += (size_t)nc;
  }
  size_t ncn = (size_t)x->nc[0] * x->nc[1] * x->nc[2];
  for (size_t c = 0; c < ncn; c++) {
    int I[3] = {(int)(c % x->nc[0]), (int)((c / x->nc[0]) % x->nc[1]),
                (int)(c / ((size_t)x->nc[0] * x->nc[1]))};
    const int32_t *r[3] = {ri + 3 * I[0], ri + 3 * (x->nc[0] + I[1]),
                           ri + 3 * (x->nc[0] + x->nc[1] + I[2])};
    unsigned char m = 0;
    for (int kk = 0; kk < 3 && !m; kk++)
      for (int jj = 0; jj < 3 && !m; jj++)
        for (int ii = 0; ii < 3 && !m; ii++)
          if (r[0][ii] >= 0 && r[1][jj] >= 0 && r[2][kk] >= 0)
            m = fmask[(size_t)r[0][ii] +
                      (size_t)x->nf[0] * ((size_t)r[1][jj] + (size_t)x->nf[1] * r[2][kk])];
    cmask[c] = m;
  }
  CGRID_TRY(st, b->buf_alloc(ctx, &x->p_idx, 2 * nfs * sizeof *pi, pi), done);
  CGRID_TRY(st, b->buf_alloc(ctx, &x->p_t, nfs * sizeof *pt, pt), done);
  CGRID_TRY(st, b->buf_alloc(ctx, &x->r_idx, 3 * ncs * sizeof *ri, ri), done);
  CGRID_TRY(st, b->buf_alloc(ctx, &x->r_w, 3 * ncs * sizeof *rw, rw), done);
  x->hp_idx = pi; /* kept: the blocked cycle's backends gather them */
  x->hp_t = pt;
  x->hr_idx = ri;
  x->hr_w = rw;
  return CGRID_SUCCESS;
done:
  free(pi);
  free(pt);
  free(ri);
  free(rw);
  return st;
}

void cgrid_mg_free(struct cgrid_smoother_s *s) {
  struct cgrid_mg *mg = s->mg;
  if (!mg) return;
  const cgrid_backend *b = s->ctx->backend;
  if (mg->blk) b->mg_blk_free(mg);
  for (int l = 0; l < mg->nlev; l++) {
    if (l > 0) cgrid_smoother_destroy(&mg->lev[l]);
    if (l < mg->nlev - 1) {
      b->buf_free(s->ctx, &mg->x[l].p_idx);
      b->buf_free(s->ctx, &mg->x[l].p_t);
      b->buf_free(s->ctx, &mg->x[l].r_idx);
      b->buf_free(s->ctx, &mg->x[l].r_w);
      free(mg->x[l].hp_idx);
      free(mg->x[l].hp_t);
      free(mg->x[l].hr_idx);
      free(mg->x[l].hr_w);
    }
    for (int a = 0; a < CGRID_MAX_DIM; a++) free(mg->hidx[l][a]);
  }
  free(mg);
  s->mg = NULL;
}

/* The next coarser level of the last one; *added 0 when no axis halves. */
static cgrid_status add_level(struct cgrid_mg *mg, int *added) {
  int l = mg->nlev - 1;
  struct cgrid_smoother_s *f = mg->lev[l];
  int nc[CGRID_MAX_DIM], halved = 0;
  for (int a = 0; a < CGRID_MAX_DIM; a++) {
    nc[a] = a < f->dim ? coarse_count(f->n[a], f->ends[2 * a]) : 1;
    halved |= nc[a] != f->n[a];
  }
  *added = 0;
  if (!halved) return CGRID_SUCCESS;
  size_t ncn = (size_t)nc[0] * nc[1] * nc[2];
  unsigned char *mask = NULL;
  double *cx = NULL;
  cgrid_status st;
  CGRID_TRY(st, cgrid_calloc(ncn, 1, &mask), done);
  if (f->x) CGRID_TRY(st, cgrid_calloc(ncn * f->xdim, sizeof(double), &cx), done);
  for (int a = 0; a < CGRID_MAX_DIM; a++) {
    CGRID_TRY(st, cgrid_calloc((size_t)nc[a], sizeof(int), &mg->hidx[l + 1][a]), done);
    for (int I = 0; I < nc[a]; I++)
      mg->hidx[l + 1][a][I] = mg->hidx[l][a][fine_of(I, f->n[a], nc[a])];
  }
  for (size_t c = 0; c < ncn; c++) {
    int I = (int)(c % nc[0]), J = (int)((c / nc[0]) % nc[1]),
        K = (int)(c / ((size_t)nc[0] * nc[1]));
    size_t fn = (size_t)fine_of(I, f->n[0], nc[0]) +
                (size_t)f->n[0] * ((size_t)fine_of(J, f->n[1], nc[1]) +
                                   (size_t)f->n[1] * fine_of(K, f->n[2], nc[2]));
    if (cx)
      for (int d = 0; d < f->xdim; d++) cx[c * f->xdim + d] = f->x[fn * f->xdim + d];
  }
  int n0[CGRID_MAX_DIM] = {mg->lev[0]->n[0], mg->lev[0]->n[1], mg->lev[0]->n[2]};
  const int *const hidx[CGRID_MAX_DIM] = {mg->hidx[l + 1][0], mg->hidx[l + 1][1],
                                          mg->hidx[l + 1][2]};
  struct cgrid_mg_xfer *x = &mg->x[l];
  for (int a = 0; a < CGRID_MAX_DIM; a++) {
    x->nf[a] = f->n[a];
    x->nc[a] = nc[a];
  }
  CGRID_TRY(st, build_xfer(f->ctx, x, f->dim, f->ends, f->mask, mask), done);
  CGRID_TRY(st,
            cgrid_smoother_create_level(f->ctx, f->dim, nc, cx, f->xdim, f->weight, f->ends, mask,
                                        hidx, n0, &mg->lev[l + 1]),
            done);
  mg->nlev++;
  *added = 1;
done:
  free(mask);
  free(cx);
  return st;
}

static cgrid_status build(struct cgrid_smoother_s *s) {
  struct cgrid_mg *mg;
  CGRID_CALL(cgrid_calloc(1, sizeof *mg, &mg));
  s->mg = mg;
  mg->nlev = 1;
  mg->lev[0] = s;
  for (int a = 0; a < CGRID_MAX_DIM; a++) {
    CGRID_CALL(cgrid_calloc((size_t)s->n[a], sizeof(int), &mg->hidx[0][a]));
    for (int i = 0; i < s->n[a]; i++) mg->hidx[0][a][i] = i;
  }
  int added = 1;
  while (added && mg->nlev < CGRID_MG_MAX_LEVELS && mg->lev[mg->nlev - 1]->nnodes > 64)
    CGRID_CALL(add_level(mg, &added));
  struct cgrid_smoother_s *c = mg->lev[mg->nlev - 1];
  int nmax = c->n[0] > c->n[1] ? c->n[0] : c->n[1];
  mg->csweeps = 2 * (nmax > c->n[2] ? nmax : c->n[2]) + 8; /* enough for its longest axis */
  mg->comega = cgrid_sor_omega(c);
  return CGRID_SUCCESS;
}

/* Give every coarse level the fine level's rhs count and layout (and
 * stencil direction). Their contents need no upload: restriction writes a
 * level's source and zeroes its state before anything reads them. */
static cgrid_status load_levels(struct cgrid_mg *mg) {
  struct cgrid_smoother_s *f = mg->lev[0];
  double *z = NULL;
  cgrid_status st = CGRID_SUCCESS;
  for (int l = 1; l < mg->nlev && !st; l++) {
    struct cgrid_smoother_s *c = mg->lev[l];
    c->transpose = f->transpose;
    if (c->nrhs == f->nrhs && c->layout == f->layout) continue; /* shaped by an earlier solve */
    if (!z) st = cgrid_calloc(mg->lev[1]->nnodes * (size_t)f->nrhs, sizeof(double), &z);
    if (!st) st = f->ctx->backend->smoother_load(c, f->nrhs, z, f->layout);
  }
  free(z);
  return st;
}

static cgrid_status vcycle(struct cgrid_mg *mg, int l) {
  const cgrid_backend *b = mg->lev[0]->ctx->backend;
  struct cgrid_smoother_s *s = mg->lev[l];
  if (l == mg->nlev - 1) return b->smoother_sweep(s, mg->csweeps, mg->comega);
  if (mg->pre) CGRID_CALL(b->smoother_sweep(s, mg->pre, mg->omega));
  CGRID_CALL(b->mg_restrict(s, mg->lev[l + 1], &mg->x[l]));
  mg->lev[l + 1]->has_src = 1; /* the restricted residual */
  CGRID_CALL(vcycle(mg, l + 1));
  CGRID_CALL(b->mg_prolong(s, mg->lev[l + 1], &mg->x[l]));
  if (mg->post) CGRID_CALL(b->smoother_sweep(s, mg->post, mg->omega));
  return CGRID_SUCCESS;
}

/* A cycle that reduces the residual by less than this for 3 cycles in a
 * row counts as stalled. */
#define MG_STALL 0.7

/* Level by level: every launch takes all rhs of one level (GPUs). */
static cgrid_status level_solve(struct cgrid_smoother_s *s, const cgrid_solve_opts *o,
                                cgrid_solve_info *info, double *rel, int *stalled) {
  struct cgrid_mg *mg = s->mg;
  CGRID_CALL(load_levels(mg));
  CGRID_CALL(cgrid_smoother_rel_residual(s, rel));
  int cycles = 0, slow = 0;
  while ((o->rtol == 0 || *rel > o->rtol) && cycles < o->max_iters) {
    double prev = *rel;
    CGRID_CALL(vcycle(mg, 0));
    cycles++;
    CGRID_CALL(cgrid_smoother_rel_residual(s, rel));
    cgrid_solve_progress(o, *rel);
    slow = prev > 0 && *rel > MG_STALL * prev ? slow + 1 : 0;
    if (slow == 3 && o->rtol > 0) break;
  }
  info->iterations = cycles;
  *stalled = slow == 3;
  return CGRID_SUCCESS;
}

/* By blocks of bw rhs (CPU devices): each block cycles until its own rhs
 * meet the tolerance (the criterion is per rhs, so the answer meets it as
 * the level-by-level one does). Wider blocks spread the per-node work
 * (indices, weights) over more rhs; at least 4 blocks keep the cores busy.
 * With float corrections (a vector is eight rhs: blocks of 8 at least)
 * and 64 rhs or more, blocks as equal as multiples of 8 allow, at most 32
 * and one per compute unit at least where that leaves 8: with 16 floats a
 * node the per-node work is spread over two vectors only (201x81, 64 rhs,
 * two cores: 7.0-7.4 ms a cycle with blocks of 16, 4.8-5.2 with 32, 7.0-7.3
 * in double; 21x11x11, 72 rhs: builds of 8.0, 7.0 and 8.1 ms with blocks of
 * 16, 24 and 32). */
static void blk_shape(struct cgrid_mg *mg, int nrhs, int mixed) {
  int units = cgrid_compute_units(mg->lev[0]->ctx);
  mg->mixed = mixed && nrhs >= 4 * 8;
  mg->bw = nrhs >= 4 * 16 ? 16 : nrhs >= 4 * 8 ? 8 : 4;
  if (mg->mixed && nrhs >= 64) {
    int nb = (nrhs + 31) / 32, most = nrhs / 8;
    if (nb < (units < most ? units : most)) nb = units < most ? units : most;
    mg->bw = ((nrhs + nb - 1) / nb + 7) / 8 * 8;
  }
  mg->nblk = (nrhs + mg->bw - 1) / mg->bw;
  size_t off = 0; /* a block's levels: state, source, residual */
  for (int l = 0; l < mg->nlev; l++)
    for (int k = 0; k < 3; k++) {
      mg->boff[l][k] = off;
      off += mg->lev[l]->nnodes * (size_t)mg->bw;
    }
  mg->bstride = (off + 7) / 8 * 8; /* blocks on separate cache lines */
}

typedef struct {
  double *rn, *rn0, *rel, *prev;
  int *active, *slow, *done;
} blk_work;

static void blk_rel(const struct cgrid_smoother_s *s, int k, const blk_work *w) {
  int bw = s->mg->bw, q0 = k * bw, nq = s->nrhs - q0 < bw ? s->nrhs - q0 : bw;
  w->rel[k] = cgrid_max_rel(nq, w->rn + q0, w->rn0 + q0);
}

static cgrid_status blk_loop(struct cgrid_smoother_s *s, const cgrid_solve_opts *o,
                             const blk_work *w, int *cycles, int *stalled) {
  struct cgrid_mg *mg = s->mg;
  const cgrid_backend *b = s->ctx->backend;
  CGRID_CALL(b->mg_blk_cycle(mg, 0, NULL, w->rn, w->rn0));
  for (int k = 0; k < mg->nblk; k++) blk_rel(s, k, w);
  for (*cycles = 0; *cycles < o->max_iters; ++*cycles) {
    int any = 0;
    double worst = 0;
    for (int k = 0; k < mg->nblk; k++) {
      w->active[k] = !w->done[k] && (o->rtol == 0 || w->rel[k] > o->rtol);
      any |= w->active[k];
      w->prev[k] = w->rel[k];
    }
    if (!any) break;
    CGRID_CALL(b->mg_blk_cycle(mg, 1, w->active, w->rn, NULL));
    for (int k = 0; k < mg->nblk; k++) {
      if (!w->active[k]) continue;
      blk_rel(s, k, w);
      w->slow[k] = w->prev[k] > 0 && w->rel[k] > MG_STALL * w->prev[k] ? w->slow[k] + 1 : 0;
      if (w->slow[k] == 3 && o->rtol > 0) w->done[k] = *stalled = 1;
      worst = w->rel[k] > worst ? w->rel[k] : worst;
    }
    cgrid_solve_progress(o, worst);
  }
  return CGRID_SUCCESS;
}

static cgrid_status blk_solve(struct cgrid_smoother_s *s, const cgrid_solve_opts *o,
                              cgrid_solve_info *info, double *rel, int *stalled,
                              const cgrid_cols *t) {
  struct cgrid_mg *mg = s->mg;
  const cgrid_backend *b = s->ctx->backend;
  blk_shape(mg, s->nrhs, o->mg_f32 >= 0);
  info->mixed = mg->mixed;
  size_t nq = (size_t)mg->nblk * mg->bw;
  for (int l = 1; l < mg->nlev; l++) mg->lev[l]->transpose = s->transpose;
  double *d;
  int *iw;
  CGRID_CALL(cgrid_calloc(2 * nq + 2 * (size_t)mg->nblk, sizeof(double), &d));
  cgrid_status st = cgrid_calloc(3 * (size_t)mg->nblk, sizeof(int), &iw);
  if (st) {
    free(d);
    return st;
  }
  blk_work w = {d, d + nq, d + 2 * nq, d + 2 * nq + mg->nblk, iw, iw + mg->nblk, iw + 2 * mg->nblk};
  CGRID_TRY(st, b->mg_blk_load(mg, t), done);
  CGRID_TRY(st, blk_loop(s, o, &w, &info->iterations, stalled), done);
  CGRID_TRY(st, b->mg_blk_store(mg, t), done);
  free(s->r0); /* the zero-start norms, kept for later checks as a residual would */
  s->r0 = NULL;
  CGRID_TRY(st, cgrid_calloc((size_t)s->nrhs, sizeof(double), &s->r0), done);
  memcpy(s->r0, w.rn0, (size_t)s->nrhs * sizeof(double));
  s->r0_valid = 1;
  *rel = cgrid_max_rel(s->nrhs, w.rn, w.rn0);
done:
  free(d);
  free(iw);
  return st;
}

double cgrid_mg_omega(const cgrid_solve_opts *o) {
  return o->mg_omega > 0 ? o->mg_omega : CGRID_MG_OMEGA;
}

int cgrid_mg_inplace(const struct cgrid_smoother_s *s) {
  for (int a = 0; a < s->dim; a++)
    if (s->ends[2 * a] == CGRID_END_PERIODIC && s->n[a] % 2) return 0;
  return 1;
}

/* With fewer than 8 rhs (or fewer values than the context's threshold)
 * one pass per level over all nodes uses the cores better. */
int cgrid_mg_blocked(const struct cgrid_smoother_s *s, int nrhs) {
  size_t from = s->ctx->mg_blocks;
  return from && s->ctx->backend->mg_blk_cycle && nrhs >= 8 && s->nnodes * (size_t)nrhs >= from;
}

cgrid_status cgrid_mg_solve(struct cgrid_smoother_s *s, const cgrid_solve_opts *o,
                            cgrid_solve_info *info, double *rel, const cgrid_cols *t) {
  if (!s->mg) CGRID_CALL(build(s));
  cgrid_host_threads_pause(s->ctx); /* after build's parallel loops */
  struct cgrid_mg *mg = s->mg;
  int given = o->mg_pre || o->mg_post;
  mg->pre = given ? o->mg_pre : 2;
  mg->post = given ? o->mg_post : 2;
  mg->omega = cgrid_mg_omega(o);
  info->levels = mg->nlev;
  int stalled = 0;
  if (cgrid_mg_blocked(s, s->nrhs))
    CGRID_CALL(blk_solve(s, o, info, rel, &stalled, t));
  else
    CGRID_CALL(level_solve(s, o, info, rel, &stalled));
  if (!(o->rtol > 0 && *rel > o->rtol && stalled)) return CGRID_SUCCESS;
  if (t) CGRID_CALL(cgrid_cols_load(s, s->nrhs, t)); /* stalled: SOR from here */
  CGRID_CALL(cgrid_sweep_solve(s, o, o->omega > 0 ? o->omega : cgrid_sor_omega(s),
                               &info->fallback_sweeps, rel));
  return t ? cgrid_cols_store(s, t) : CGRID_SUCCESS;
}
