/* The smoothing engine of docs/numerics.md section 4: set-up (validation, stencil
 * weights, Dirichlet mask) and the solve loop; the sweeps and residuals run
 * in the context's backend. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cgrid_impl.h"

void cgrid_solve_opts_default(cgrid_solve_opts *o) {
  memset(o, 0, sizeof *o);
  o->solver = CGRID_SOLVER_MG; /* same answer as Jacobi, grid-independent cost */
  o->layout = CGRID_LAYOUT_NODE_RHS;
  o->max_iters = 200000;
  o->rtol = 1e-10;
  o->check_every = 50;
  o->fail_unconverged = 0;
}

/* The neighbour of node ijk in direction dir (-1 past a Dirichlet end);
 * *moved: its index along the direction's axis. */
static long neighbor_at(const struct cgrid_smoother_s *s, const int *ijk, int dir, int *moved) {
  int a = dir / 2, side = dir % 2;
  *moved = -1;
  int idx[CGRID_MAX_DIM] = {ijk[0], ijk[1], ijk[2]};
  int na = s->n[a];
  cgrid_end e = s->ends[dir];
  if (side == 0) {
    if (idx[a] > 0)
      idx[a]--;
    else if (e == CGRID_END_PERIODIC)
      idx[a] = na - 1;
    else if (e == CGRID_END_NEUMANN)
      idx[a] = 1; /* mirror of the inward one */
    else
      return -1;
  } else {
    if (idx[a] < na - 1)
      idx[a]++;
    else if (e == CGRID_END_PERIODIC)
      idx[a] = 0;
    else if (e == CGRID_END_NEUMANN)
      idx[a] = na - 2;
    else
      return -1;
  }
  *moved = idx[a];
  return (long)idx[0] + (long)s->n[0] * ((long)idx[1] + (long)s->n[1] * idx[2]);
}

long cgrid_smoother_neighbor(const struct cgrid_smoother_s *s, const int *ijk, int dir) {
  int moved;
  return neighbor_at(s, ijk, dir, &moved);
}

static void node_ijk(const struct cgrid_smoother_s *s, size_t node, int *ijk) {
  ijk[0] = (int)(node % (size_t)s->n[0]);
  ijk[1] = (int)((node / (size_t)s->n[0]) % (size_t)s->n[1]);
  ijk[2] = (int)(node / ((size_t)s->n[0] * (size_t)s->n[1]));
}

static cgrid_status validate(int dim, const int *n, const double *coords, cgrid_weight weight,
                             const cgrid_end *ends) {
  CGRID_CHECK(dim == 2 || dim == 3, CGRID_ERR_INVALID_ARG,
              "smoother dimension must be 2 or 3, got %d", dim);
  CGRID_CHECK(n != NULL && ends != NULL, CGRID_ERR_INVALID_ARG,
              "smoother needs node counts and axis ends (got NULL)");
  for (int a = 0; a < dim; a++) {
    CGRID_CHECK(n[a] >= 2, CGRID_ERR_INVALID_ARG, "smoother axis %d has %d nodes; need at least 2",
                a, n[a]);
    int p0 = ends[2 * a] == CGRID_END_PERIODIC, p1 = ends[2 * a + 1] == CGRID_END_PERIODIC;
    CGRID_CHECK(p0 == p1, CGRID_ERR_INVALID_ARG,
                "axis %d is periodic at one end only; both ends must say periodic", a);
    CGRID_CHECK(!p0 || n[a] >= 3, CGRID_ERR_INVALID_ARG,
                "periodic axis %d needs at least 3 nodes, got %d", a, n[a]);
    for (int e = 0; e < 2; e++)
      CGRID_CHECK(ends[2 * a + e] >= CGRID_END_DIRICHLET && ends[2 * a + e] <= CGRID_END_PERIODIC,
                  CGRID_ERR_INVALID_ARG, "axis end %d has unknown kind %d", 2 * a + e,
                  (int)ends[2 * a + e]);
  }
  char legend[128];
  CGRID_CHECK(cgrid_weight_valid(weight), CGRID_ERR_INVALID_ARG, "unknown weight rule %d (%s)",
              (int)weight, cgrid_weight_legend(legend, sizeof legend));
  CGRID_CHECK(coords || !cgrid_weight_needs_coords(weight), CGRID_ERR_INVALID_ARG,
              "weight rule '%s' needs node coordinates (got NULL)", cgrid_weight_name(weight));
  return CGRID_SUCCESS;
}

/* Index distance (in level-0 nodes) from node index i to j along axis a. */
static int index_gap(const int *const *hidx, const int *n0, int a, int i, int j, int periodic) {
  if (!hidx) return 1;
  int h = abs(hidx[a][j] - hidx[a][i]);
  return periodic && n0[a] - h < h ? n0[a] - h : h;
}

/* Stencil weights of every unknown node: the unnormalized operator's a_d
 * (average 1/h^2, fd 1/d^2, idw 1/(d h), h the index distance, so that a
 * coarse level discretizes the same operator as level 0), their sum diag
 * and w = a/diag. A zero distance to a neighbour is a degenerate grid. */
/* Unnormalized weight of node's direction d (its neighbour nb); 0 where
 * the weight rule needs distinct nodes and they coincide (or are not
 * finite): build_weights reports it. */
static double node_weight(const struct cgrid_smoother_s *s, const double *coords,
                          const int *const *hidx, const int *n0, size_t node, const int *ijk, int d) {
  int a = d / 2, nbi;
  long nb = neighbor_at(s, ijk, d, &nbi);
  double h = index_gap(hidx, n0, a, ijk[a], nbi, s->ends[2 * a] == CGRID_END_PERIODIC);
  if (s->weight == CGRID_WEIGHT_AVERAGE) return 1.0 / (h * h);
  double d2 = 0;
  for (int c = 0; c < s->xdim; c++) {
    double dx = coords[(size_t)nb * s->xdim + c] - coords[node * s->xdim + c];
    d2 += dx * dx;
  }
  if (!(d2 > 0 && isfinite(d2))) return 0;
  switch (s->weight) { /* every rule of CGRID_WEIGHT_LIST that needs coordinates */
    case CGRID_WEIGHT_FD:
      return 1.0 / d2;
    case CGRID_WEIGHT_IDW:
      return 1.0 / (sqrt(d2) * h);
    case CGRID_WEIGHT_AVERAGE:
    case CGRID_WEIGHT_COUNT:
      break;
  }
  return 0;
}

/* Whether a node is at least two nodes away from the ends of every axis:
 * its neighbours are then away from the ends too (no wrap, no mirror). */
static int deep_inside(const struct cgrid_smoother_s *s, const int *ijk) {
  for (int a = 0; a < s->dim; a++)
    if (ijk[a] < 2 || ijk[a] > s->n[a] - 3) return 0;
  return 1;
}

/* Normalized weights and diagonals of every unknown node, then the
 * transposed stencil; nodes in parallel (each writes only its own slots, so
 * any thread count gives the same bits). */
static cgrid_status build_weights(struct cgrid_smoother_s *s, const double *coords,
                                  const int *const *hidx, const int *n0) {
  int nd = 2 * s->dim;
  size_t bad = s->nnodes; /* the lowest node with coinciding neighbours */
  int bad_d = 0;
#pragma omp parallel for schedule(static) reduction(min : bad) if (s->nnodes >= 4096)
  for (size_t node = 0; node < s->nnodes; node++) {
    s->diag[node] = 1.0;
    if (s->mask[node]) continue;
    int ijk[3];
    node_ijk(s, node, ijk);
    double sum = 0, *w = s->w + node * nd;
    for (int d = 0; d < nd; d++) {
      w[d] = node_weight(s, coords, hidx, n0, node, ijk, d);
      if (w[d] == 0 && node < bad) bad = node;
      sum += w[d];
    }
    s->diag[node] = sum;
    for (int d = 0; d < nd; d++) w[d] /= sum;
  }
  if (bad < s->nnodes) {
    int ijk[3];
    node_ijk(s, bad, ijk);
    while (node_weight(s, coords, hidx, n0, bad, ijk, bad_d) != 0)
      bad_d++;
    return CGRID_ERR(CGRID_ERR_DEGENERATE,
                     "nodes (%d,%d,%d) and its neighbour in direction %d coincide (or are not "
                     "finite); weight rule '%s' needs distinct nodes",
                     ijk[0], ijk[1], ijk[2], bad_d, cgrid_weight_name(s->weight));
  }
  /* The transpose, gathered: slot e of node j holds the a_id of its
   * neighbour i (unknown) over every direction d of i that points back at
   * j, when e is the first slot of j pointing at i (a mirror end sends two
   * directions to one slot). */
  const size_t stride[3] = {1, (size_t)s->n[0], (size_t)s->n[0] * s->n[1]};
#pragma omp parallel for schedule(static) if (s->nnodes >= 4096)
  for (size_t j = 0; j < s->nnodes; j++) {
    int jk[3];
    node_ijk(s, j, jk);
    if (deep_inside(s, jk)) { /* the neighbours' own stencils are plain: only e^1 points back */
      for (int e = 0; e < nd; e++) {
        size_t i = j + (e & 1 ? stride[e / 2] : -stride[e / 2]);
        double acc = s->mask[i] ? 0 : s->w[i * nd + (e ^ 1)] * s->diag[i];
        s->wadj[j * nd + e] = acc / s->diag[j];
      }
      continue;
    }
    for (int e = 0; e < nd; e++) {
      long i = cgrid_smoother_neighbor(s, jk, e); /* -1 past a Dirichlet end */
      int first = 1;
      for (int f = 0; f < e && first; f++) first = cgrid_smoother_neighbor(s, jk, f) != i;
      double acc = 0;
      if (i >= 0 && first && !s->mask[i]) {
        int ik[3];
        node_ijk(s, (size_t)i, ik);
        for (int d = 0; d < nd; d++)
          if (cgrid_smoother_neighbor(s, ik, d) == (long)j) acc += s->w[i * nd + d] * s->diag[i];
      }
      s->wadj[j * nd + e] = acc / s->diag[j];
    }
  }
  return CGRID_SUCCESS;
}

cgrid_status cgrid_smoother_create(cgrid_context ctx, int dim, const int *n, const double *coords,
                                   size_t ncoords, cgrid_weight weight, const cgrid_end *ends,
                                   const unsigned char *mask, size_t nmask, cgrid_smoother *out) {
  return cgrid_smoother_create_embedded(ctx, dim, n, coords, ncoords, dim, weight, ends, mask,
                                        nmask, out);
}

cgrid_status cgrid_smoother_create_embedded(cgrid_context ctx, int dim, const int *n,
                                            const double *coords, size_t ncoords, int xdim,
                                            cgrid_weight weight, const cgrid_end *ends,
                                            const unsigned char *mask, size_t nmask,
                                            cgrid_smoother *out) {
  CGRID_CHECK(out != NULL, CGRID_ERR_INVALID_ARG, "smoother output handle is NULL");
  *out = NULL;
  CGRID_CHECK(ctx != NULL, CGRID_ERR_INVALID_ARG, "context is NULL");
  CGRID_CALL(validate(dim, n, coords, weight, ends));
  CGRID_CHECK(xdim >= dim && xdim <= CGRID_MAX_DIM, CGRID_ERR_INVALID_ARG,
              "a %d-D smoother's nodes need %d to %d coordinates, got %d", dim, dim, CGRID_MAX_DIM,
              xdim);
  size_t nn = 1;
  for (int a = 0; a < dim; a++) nn *= (size_t)n[a];
  CGRID_CHECK((coords && ncoords == nn * xdim) || (!coords && !ncoords), CGRID_ERR_INVALID_ARG,
              "coordinate array has %zu values; a %dx%dx%d grid in %d-D needs %zu", ncoords, n[0],
              n[1], dim == 3 ? n[2] : 1, xdim, nn * xdim);
  CGRID_CHECK((mask && nmask == nn) || (!mask && !nmask), CGRID_ERR_INVALID_ARG,
              "Dirichlet mask has %zu entries; the grid has %zu nodes", nmask, nn);
  if (coords) {
    size_t bad;
    CGRID_CHECK(cgrid_all_finite(coords, nn * xdim, &bad), CGRID_ERR_NOT_FINITE,
                "smoother node %zu has a non-finite coordinate", bad / xdim);
  }
  return cgrid_smoother_create_level(ctx, dim, n, coords, xdim, weight, ends, mask, NULL, NULL,
                                     out);
}

cgrid_status cgrid_smoother_create_level(cgrid_context ctx, int dim, const int *n,
                                         const double *coords, int xdim, cgrid_weight weight,
                                         const cgrid_end *ends, const unsigned char *mask,
                                         const int *const *hidx, const int *n0,
                                         struct cgrid_smoother_s **out) {
  struct cgrid_smoother_s *s;
  CGRID_CALL(cgrid_calloc(1, sizeof *s, &s));
  cgrid_status st = CGRID_SUCCESS;
  s->ctx = ctx;
  s->dim = dim;
  s->xdim = xdim;
  s->weight = weight;
  s->nnodes = 1;
  for (int a = 0; a < CGRID_MAX_DIM; a++) {
    s->n[a] = a < dim ? n[a] : 1;
    s->nnodes *= (size_t)s->n[a];
  }
  for (int e = 0; e < 2 * CGRID_MAX_DIM; e++)
    s->ends[e] = e < 2 * dim ? ends[e] : CGRID_END_DIRICHLET;
  CGRID_TRY(st, cgrid_calloc(s->nnodes, 1, &s->mask), fail);
  CGRID_TRY(st, cgrid_calloc(s->nnodes * 2 * dim, sizeof(double), &s->w), fail);
  CGRID_TRY(st, cgrid_calloc(s->nnodes * 2 * dim, sizeof(double), &s->wadj), fail);
  CGRID_TRY(st, cgrid_calloc(s->nnodes, sizeof(double), &s->diag), fail);
  if (coords) { /* kept for the coarse levels of multigrid */
    CGRID_TRY(st, cgrid_calloc(s->nnodes * xdim, sizeof(double), &s->x), fail);
    memcpy(s->x, coords, s->nnodes * xdim * sizeof(double));
  }
  for (size_t node = 0; node < s->nnodes; node++) {
    int ijk[3];
    node_ijk(s, node, ijk);
    unsigned char m = mask ? (mask[node] != 0) : 0;
    for (int a = 0; a < dim; a++) /* Dirichlet ends are Dirichlet nodes */
      if ((ijk[a] == 0 && s->ends[2 * a] == CGRID_END_DIRICHLET) ||
          (ijk[a] == s->n[a] - 1 && s->ends[2 * a + 1] == CGRID_END_DIRICHLET))
        m = 1;
    s->mask[node] = m;
    s->ndirichlet += m;
  }
  CGRID_TRY(st, build_weights(s, coords, hidx, n0), fail);
  CGRID_TRY(st, ctx->backend->smoother_setup(s), fail);
  *out = s;
  return CGRID_SUCCESS;
fail:
  cgrid_smoother_destroy(&s);
  return st;
}

cgrid_status cgrid_smoother_destroy(cgrid_smoother *sp) {
  if (!sp || !*sp) return CGRID_SUCCESS;
  struct cgrid_smoother_s *s = *sp;
  cgrid_mg_free(s);
  if (s->impl) s->ctx->backend->smoother_free(s);
  free(s->mask);
  free(s->w);
  free(s->wadj);
  free(s->diag);
  free(s->x);
  free(s->r0);
  free(s);
  *sp = NULL;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_smoother_size(cgrid_smoother s, size_t *nnodes, size_t *ndirichlet) {
  CGRID_CHECK(s != NULL, CGRID_ERR_INVALID_ARG, "smoother is NULL");
  if (nnodes) *nnodes = s->nnodes;
  if (ndirichlet) *ndirichlet = s->ndirichlet;
  return CGRID_SUCCESS;
}

static cgrid_status check_rhs(cgrid_smoother s, int nrhs, const double *u, size_t len,
                              cgrid_layout layout) {
  CGRID_CHECK(s != NULL, CGRID_ERR_INVALID_ARG, "smoother is NULL");
  CGRID_CHECK(nrhs >= 1, CGRID_ERR_INVALID_ARG, "number of right-hand sides must be >= 1, got %d",
              nrhs);
  CGRID_CHECK(u != NULL, CGRID_ERR_INVALID_ARG, "right-hand-side array is NULL");
  CGRID_CHECK(len == s->nnodes * (size_t)nrhs, CGRID_ERR_INVALID_ARG,
              "right-hand-side array has %zu values; %zu nodes x %d rhs need %zu", len, s->nnodes,
              nrhs, s->nnodes * (size_t)nrhs);
  CGRID_CHECK(layout == CGRID_LAYOUT_NODE_RHS || layout == CGRID_LAYOUT_RHS_NODE,
              CGRID_ERR_INVALID_ARG, "unknown layout %d", (int)layout);
  size_t bad;
  if (!cgrid_all_finite(u, s->nnodes * (size_t)nrhs, &bad)) {
    size_t node = layout == CGRID_LAYOUT_NODE_RHS ? bad / nrhs : bad % s->nnodes;
    size_t r = layout == CGRID_LAYOUT_NODE_RHS ? bad % nrhs : bad / s->nnodes;
    return CGRID_ERR(CGRID_ERR_NOT_FINITE,
                     "boundary data or initial guess at node %zu, right-hand side %zu is %s", node,
                     r, isnan(u[bad]) ? "NaN" : "infinite");
  }
  return CGRID_SUCCESS;
}

/* Optimal SOR relaxation for the index Laplacian, 2/(1+sqrt(1-rho^2)) with
 * the Jacobi spectral radius rho = mean over axes of cos(pi/L), L the
 * axis's effective length (doubled for a Neumann end, the period for a
 * periodic axis). An estimate on curvilinear and masked grids. Not capped
 * below the optimum: above it the rate is omega - 1, below it much worse
 * (a cap at 1.95 cost 401x161 4.2x the sweeps of 201x81 instead of 2x);
 * 1.999 only keeps omega off 2 where cos(pi/L) rounds to 1. */
double cgrid_sor_omega(const struct cgrid_smoother_s *s) {
  double rho = 0;
  for (int a = 0; a < s->dim; a++) {
    double L = s->n[a] - 1.0;
    if (s->ends[2 * a] == CGRID_END_PERIODIC)
      L = s->n[a] / 2.0;
    else
      L *= (s->ends[2 * a] == CGRID_END_NEUMANN) + (s->ends[2 * a + 1] == CGRID_END_NEUMANN) + 1;
    rho += cos(M_PI / L);
  }
  rho /= s->dim;
  double om = 2.0 / (1.0 + sqrt(fmax(0.0, 1.0 - rho * rho)));
  return fmin(om, 1.999);
}

double cgrid_max_rel(int nrhs, const double *rn, const double *r0) {
  double m = 0;
  for (int r = 0; r < nrhs; r++) {
    double rel = r0[r] > 0 ? rn[r] / r0[r] : rn[r];
    if (rel > m) m = rel;
  }
  return m;
}

/* The zero-start norms are found with the first residual after a load
 * and kept: later checks compute the residual alone. */
cgrid_status cgrid_smoother_rel_residual(struct cgrid_smoother_s *s, double *rel) {
  double *rn;
  CGRID_CALL(cgrid_calloc((size_t)s->nrhs, sizeof(double), &rn));
  cgrid_status st = CGRID_SUCCESS;
  if (!s->r0_valid) {
    free(s->r0);
    s->r0 = NULL;
    st = cgrid_calloc((size_t)s->nrhs, sizeof(double), &s->r0);
  }
  if (!st) st = s->ctx->backend->smoother_residual(s, rn, s->r0_valid ? NULL : s->r0);
  if (!st) {
    s->r0_valid = 1;
    *rel = cgrid_max_rel(s->nrhs, rn, s->r0);
  }
  free(rn);
  return st;
}

static cgrid_status check_opts(const cgrid_solve_opts *o) {
  CGRID_CHECK(o->solver >= CGRID_SOLVER_JACOBI && o->solver <= CGRID_SOLVER_MG,
              CGRID_ERR_INVALID_ARG, "unknown solver %d (jacobi=0, sor=1, mg=2)", (int)o->solver);
  CGRID_CHECK(o->omega >= 0 && o->omega < 2, CGRID_ERR_INVALID_ARG,
              "SOR relaxation omega must be in (0, 2) (0: estimated), got %g", o->omega);
  CGRID_CHECK(o->max_iters >= 0 && o->rtol >= 0, CGRID_ERR_INVALID_ARG,
              "max_iters (%d) and rtol (%g) must be >= 0", o->max_iters, o->rtol);
  CGRID_CHECK(o->mg_omega >= 0 && o->mg_omega < 2, CGRID_ERR_INVALID_ARG,
              "multigrid relaxation mg_omega must be in (0, 2) (0: %g), got %g", CGRID_MG_OMEGA,
              o->mg_omega);
  CGRID_CHECK(o->mg_pre >= 0 && o->mg_post >= 0 && o->mg_pre + o->mg_post <= 64,
              CGRID_ERR_INVALID_ARG, "multigrid sweeps pre %d, post %d: need 0..64 in all",
              o->mg_pre, o->mg_post);
  CGRID_CHECK(o->mg_f32 >= -1 && o->mg_f32 <= 1, CGRID_ERR_INVALID_ARG,
              "mg_f32 must be -1 (double cycles), 0 (default: mixed) or 1 (mixed), got %d",
              o->mg_f32);
  return CGRID_SUCCESS;
}

void cgrid_solve_progress(const cgrid_solve_opts *o, double rel) {
  if (o->progress && rel > 0 && o->rtol > 0) /* log-scale progress towards rtol */
    o->progress(o->progress_stage ? o->progress_stage : "smoothing",
                fmax(0.0, fmin(1.0, log(rel) / log(o->rtol))), o->progress_user);
}

/* Jacobi or SOR sweeps on the loaded state until rtol or max_iters. */
cgrid_status cgrid_sweep_solve(struct cgrid_smoother_s *s, const cgrid_solve_opts *o, double omega,
                               int *iters, double *rel) {
  const cgrid_backend *b = s->ctx->backend;
  int it = 0;
  if (o->rtol > 0) {
    CGRID_CALL(cgrid_smoother_rel_residual(s, rel));
    while (*rel > o->rtol && it < o->max_iters) {
      int chunk = o->check_every < o->max_iters - it ? o->check_every : o->max_iters - it;
      CGRID_CALL(b->smoother_sweep(s, chunk, omega));
      it += chunk;
      CGRID_CALL(cgrid_smoother_rel_residual(s, rel));
      cgrid_solve_progress(o, *rel);
    }
  } else {
    CGRID_CALL(b->smoother_sweep(s, o->max_iters, omega));
    it = o->max_iters;
    CGRID_CALL(cgrid_smoother_rel_residual(s, rel));
  }
  *iters = it;
  return CGRID_SUCCESS;
}

/* The chosen solver on the loaded state, or (multigrid only) on the
 * columns of t. */
static cgrid_status solve_loaded(struct cgrid_smoother_s *s, const cgrid_solve_opts *o,
                                 cgrid_solve_info *info, const cgrid_cols *t) {
  cgrid_solve_info inf = {0, 0, 1, 0, 0};
  double rel = 0;
  if (o->solver == CGRID_SOLVER_MG) {
    CGRID_CALL(cgrid_mg_solve(s, o, &inf, &rel, t));
  } else {
    cgrid_host_threads_pause(s->ctx);
    double omega = 0; /* 0 means Jacobi to the backend */
    if (o->solver == CGRID_SOLVER_SOR) omega = o->omega > 0 ? o->omega : cgrid_sor_omega(s);
    CGRID_CALL(cgrid_sweep_solve(s, o, omega, &inf.iterations, &rel));
  }
  inf.rel_residual = rel;
  if (info) *info = inf;
  static const char *const names[] = {"Jacobi", "SOR", "multigrid"};
  const char *unit = o->solver == CGRID_SOLVER_MG ? "cycles" : "iterations";
  int short_of = o->rtol > 0 && rel > o->rtol;
  CGRID_CHECK(!(short_of && o->fail_unconverged > 0), CGRID_ERR_NOT_CONVERGED,
              "%s reached relative residual %.3e after %d %s; tolerance %.3e (raise max_iters)",
              names[o->solver], rel, inf.iterations, unit, o->rtol);
  if (short_of && o->fail_unconverged < 0)
    fprintf(stderr,
            "cgrid: warning: %s stopped at relative residual %.3e after %d %s, short of "
            "the tolerance %.3e; the result is inexact\n",
            names[o->solver], rel, inf.iterations, unit, o->rtol);
  return CGRID_SUCCESS;
}

/* Options (defaults for NULL) and argument checks common to the solves. */
static cgrid_status prepare(cgrid_smoother s, int nrhs, const double *u, size_t len,
                            const cgrid_solve_opts *in, cgrid_solve_opts *o) {
  if (in)
    *o = *in;
  else
    cgrid_solve_opts_default(o);
  if (o->check_every <= 0) o->check_every = 50;
  CGRID_CALL(check_rhs(s, nrhs, u, len, o->layout));
  return check_opts(o);
}

/* Load a state (and a source term, or none) for the forward stencil or its
 * transpose; the zero-start residual norms are found anew. */
static cgrid_status load(struct cgrid_smoother_s *s, int nrhs, const double *u,
                         cgrid_layout layout, const double *src, int transpose) {
  const cgrid_backend *b = s->ctx->backend;
  s->transpose = transpose;
  CGRID_CALL(b->smoother_load(s, nrhs, u, layout));
  CGRID_CALL(b->smoother_load_src(s, src));
  s->has_src = src != NULL;
  s->r0_valid = 0;
  return CGRID_SUCCESS;
}

/* The columns of t gathered into a state array, loaded; and back. */
cgrid_status cgrid_cols_load(struct cgrid_smoother_s *s, int nrhs, const cgrid_cols *t) {
  double *u;
  CGRID_CALL(cgrid_calloc(s->nnodes * (size_t)nrhs, sizeof(double), &u));
  for (size_t node = 0; node < s->nnodes; node++)
    for (int q = 0; q < nrhs; q++) u[node * nrhs + q] = t->a[node * t->stride + t->cols[q]];
  cgrid_status st = load(s, nrhs, u, CGRID_LAYOUT_NODE_RHS, NULL, 0);
  free(u);
  return st;
}

cgrid_status cgrid_cols_store(struct cgrid_smoother_s *s, const cgrid_cols *t) {
  double *u;
  size_t nn = s->nnodes;
  int nrhs = s->nrhs;
  CGRID_CALL(cgrid_calloc(nn * (size_t)nrhs, sizeof(double), &u));
  cgrid_status st = s->ctx->backend->smoother_store(s, u);
#pragma omp parallel for schedule(static) if (nn >= 4096 && !st)
  for (size_t node = 0; node < nn; node++)
    for (int q = 0; q < nrhs; q++) t->a[node * t->stride + t->cols[q]] = u[node * nrhs + q];
  free(u);
  return st;
}

cgrid_status cgrid_smoother_solve_cols(cgrid_smoother s, int nrhs, const cgrid_cols *t,
                                       const cgrid_solve_opts *opts_in, cgrid_solve_info *info) {
  cgrid_solve_opts opts;
  CGRID_CHECK(s && t && t->a && nrhs >= 1, CGRID_ERR_INVALID_ARG, "no smoother or no columns");
  if (opts_in)
    opts = *opts_in;
  else
    cgrid_solve_opts_default(&opts);
  if (opts.check_every <= 0) opts.check_every = 50;
  CGRID_CALL(check_opts(&opts));
  for (size_t node = 0; node < s->nnodes; node++) /* data sits on Dirichlet nodes only */
    for (int q = 0; q < nrhs && s->mask[node]; q++)
      CGRID_CHECK(isfinite(t->a[node * t->stride + t->cols[q]]), CGRID_ERR_NOT_FINITE,
                  "boundary value of column %d at node %zu is not finite", t->cols[q], node);
  cgrid_status st;
  if (opts.solver == CGRID_SOLVER_MG && cgrid_mg_blocked(s, nrhs) &&
      cgrid_host_memory(s->ctx, t->a)) { /* the blocks pack straight from t */
    s->nrhs = nrhs;
    s->layout = CGRID_LAYOUT_NODE_RHS;
    s->transpose = s->has_src = s->r0_valid = 0;
    return solve_loaded(s, &opts, info, t);
  }
  CGRID_CALL(cgrid_cols_load(s, nrhs, t));
  st = solve_loaded(s, &opts, info, NULL);
  if (st == CGRID_SUCCESS || st == CGRID_ERR_NOT_CONVERGED) {
    cgrid_status st2 = cgrid_cols_store(s, t);
    if (st2) return st2;
  }
  return st;
}

cgrid_status cgrid_smoother_solve(cgrid_smoother s, int nrhs, double *u, size_t len,
                                  const cgrid_solve_opts *opts_in, cgrid_solve_info *info) {
  cgrid_solve_opts opts;
  CGRID_CALL(prepare(s, nrhs, u, len, opts_in, &opts));
  CGRID_CALL(load(s, nrhs, u, opts.layout, NULL, 0));
  cgrid_status st = solve_loaded(s, &opts, info, NULL);
  if (st == CGRID_SUCCESS || st == CGRID_ERR_NOT_CONVERGED) {
    cgrid_status st2 = s->ctx->backend->smoother_store(s, u);
    if (st2) return st2;
  }
  return st;
}

/* The adjoint in the unnormalized form: with L = diag (I - W), solve
 * L_ff^T mu = g_f (the wadj stencil with source g/diag, zero Dirichlet
 * values), then dF/db_j = g_j + sum over unknown i of a_ij mu_i at the
 * Dirichlet nodes j: the same stencil evaluated there. */
cgrid_status cgrid_smoother_solve_adjoint(cgrid_smoother s, int nrhs, double *g, size_t len,
                                          const cgrid_solve_opts *opts_in, cgrid_solve_info *info) {
  cgrid_solve_opts opts;
  CGRID_CALL(prepare(s, nrhs, g, len, opts_in, &opts));
  size_t sn = opts.layout == CGRID_LAYOUT_NODE_RHS ? (size_t)nrhs : 1;
  size_t sr = opts.layout == CGRID_LAYOUT_NODE_RHS ? 1 : s->nnodes;
  double *mu;
  CGRID_CALL(cgrid_calloc(len * 2, sizeof(double), &mu));
  double *src = mu + len;
  for (size_t node = 0; node < s->nnodes; node++)
    if (!s->mask[node])
      for (int q = 0; q < nrhs; q++)
        src[node * sn + q * sr] = g[node * sn + q * sr] / s->diag[node];
  cgrid_status st;
  CGRID_TRY(st, load(s, nrhs, mu, opts.layout, src, 1), done);
  st = solve_loaded(s, &opts, info, NULL);
  if (st != CGRID_SUCCESS && st != CGRID_ERR_NOT_CONVERGED) goto done;
  cgrid_status st2 = s->ctx->backend->smoother_store(s, mu);
  if (st2) {
    st = st2;
    goto done;
  }
  const int nd = 2 * s->dim;
  for (size_t node = 0; node < s->nnodes; node++) {
    int ijk[3];
    node_ijk(s, node, ijk);
    for (int q = 0; q < nrhs; q++) {
      double acc = 0;
      if (s->mask[node]) {
        acc = g[node * sn + q * sr];
        for (int e = 0; e < nd; e++) {
          long nb = cgrid_smoother_neighbor(s, ijk, e);
          if (nb >= 0 && s->wadj[node * nd + e] != 0)
            acc += s->wadj[node * nd + e] * mu[(size_t)nb * sn + q * sr];
        }
      }
      src[node * sn + q * sr] = acc;
    }
  }
  memcpy(g, src, len * sizeof(double));
done:
  free(mu);
  return st;
}

cgrid_status cgrid_smoother_residual(cgrid_smoother s, int nrhs, const double *u, size_t len,
                                     cgrid_layout layout, double *rel) {
  CGRID_CALL(check_rhs(s, nrhs, u, len, layout));
  CGRID_CHECK(rel != NULL, CGRID_ERR_INVALID_ARG, "residual output is NULL");
  CGRID_CALL(load(s, nrhs, u, layout, NULL, 0));
  return cgrid_smoother_rel_residual(s, rel);
}
