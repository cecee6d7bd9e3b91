/* The smoothing engine of DESIGN.md section 4: set-up (validation, stencil
 * weights, Dirichlet mask) and the solve loop; the sweeps and residuals run
 * in the context's backend. */
#include "cgrid_impl.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void cgrid_solve_opts_default(cgrid_solve_opts *o) {
  memset(o, 0, sizeof *o);
  o->solver = CGRID_SOLVER_SOR; /* same answer as Jacobi, 10-40x fewer sweeps */
  o->layout = CGRID_LAYOUT_NODE_RHS;
  o->max_iters = 200000;
  o->rtol = 1e-10;
  o->check_every = 50;
  o->fail_unconverged = 0;
}

long cgrid_smoother_neighbor(const struct cgrid_smoother_s *s, const int *ijk, int dir) {
  int a = dir / 2, side = dir % 2;
  int idx[CGRID_MAX_DIM] = {ijk[0], ijk[1], ijk[2]};
  int na = s->n[a];
  cgrid_end e = s->ends[dir];
  if (side == 0) {
    if (idx[a] > 0) idx[a]--;
    else if (e == CGRID_END_PERIODIC) idx[a] = na - 1;
    else if (e == CGRID_END_NEUMANN) idx[a] = 1; /* mirror of the inward one */
    else return -1;
  } else {
    if (idx[a] < na - 1) idx[a]++;
    else if (e == CGRID_END_PERIODIC) idx[a] = 0;
    else if (e == CGRID_END_NEUMANN) idx[a] = na - 2;
    else return -1;
  }
  return (long)idx[0] + (long)s->n[0] * ((long)idx[1] + (long)s->n[1] * idx[2]);
}

static void node_ijk(const struct cgrid_smoother_s *s, size_t node, int *ijk) {
  ijk[0] = (int)(node % (size_t)s->n[0]);
  ijk[1] = (int)((node / (size_t)s->n[0]) % (size_t)s->n[1]);
  ijk[2] = (int)(node / ((size_t)s->n[0] * (size_t)s->n[1]));
}

static const char *weight_name(cgrid_weight w) {
  return w == CGRID_WEIGHT_FD ? "fd" : w == CGRID_WEIGHT_IDW ? "idw" : "average";
}

static cgrid_status validate(int dim, const int *n, const double *coords, cgrid_weight weight,
                             const cgrid_end *ends) {
  CGRID_CHECK(dim == 2 || dim == 3, CGRID_ERR_INVALID_ARG,
              "smoother dimension must be 2 or 3, got %d", dim);
  CGRID_CHECK(n != NULL && ends != NULL, CGRID_ERR_INVALID_ARG,
              "smoother needs node counts and axis ends (got NULL)");
  for (int a = 0; a < dim; a++) {
    CGRID_CHECK(n[a] >= 2, CGRID_ERR_INVALID_ARG,
                "smoother axis %d has %d nodes; need at least 2", a, n[a]);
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
  CGRID_CHECK(weight >= CGRID_WEIGHT_AVERAGE && weight <= CGRID_WEIGHT_IDW, CGRID_ERR_INVALID_ARG,
              "unknown weight rule %d (average=0, fd=1, idw=2)", (int)weight);
  CGRID_CHECK(coords || weight == CGRID_WEIGHT_AVERAGE, CGRID_ERR_INVALID_ARG,
              "weight rule '%s' needs node coordinates (got NULL)", weight_name(weight));
  return CGRID_SUCCESS;
}

/* Normalized stencil weights of every unknown node; a zero distance to a
 * neighbour is a degenerate grid. */
static cgrid_status build_weights(struct cgrid_smoother_s *s, const double *coords) {
  int nd = 2 * s->dim;
  for (size_t node = 0; node < s->nnodes; node++) {
    if (s->mask[node]) continue;
    int ijk[3];
    node_ijk(s, node, ijk);
    double sum = 0, *w = s->w + node * nd;
    for (int d = 0; d < nd; d++) {
      long nb = cgrid_smoother_neighbor(s, ijk, d);
      double wd = 1.0;
      if (s->weight != CGRID_WEIGHT_AVERAGE) {
        double d2 = 0;
        for (int c = 0; c < s->dim; c++) {
          double dx = coords[(size_t)nb * s->dim + c] - coords[node * s->dim + c];
          d2 += dx * dx;
        }
        CGRID_CHECK(d2 > 0 && isfinite(d2), CGRID_ERR_DEGENERATE,
                    "nodes (%d,%d,%d) and its neighbour in direction %d coincide (or are not "
                    "finite); weight rule '%s' needs distinct nodes",
                    ijk[0], ijk[1], ijk[2], d, weight_name(s->weight));
        wd = s->weight == CGRID_WEIGHT_FD ? 1.0 / d2 : 1.0 / sqrt(d2);
      }
      w[d] = wd;
      sum += wd;
    }
    for (int d = 0; d < nd; d++) w[d] /= sum;
  }
  return CGRID_SUCCESS;
}

cgrid_status cgrid_smoother_create(cgrid_context ctx, int dim, const int *n, const double *coords,
                                   size_t ncoords, cgrid_weight weight, const cgrid_end *ends,
                                   const unsigned char *mask, size_t nmask, cgrid_smoother *out) {
  CGRID_CHECK(out != NULL, CGRID_ERR_INVALID_ARG, "smoother output handle is NULL");
  *out = NULL;
  CGRID_CHECK(ctx != NULL, CGRID_ERR_INVALID_ARG, "context is NULL");
  CGRID_CALL(validate(dim, n, coords, weight, ends));
  struct cgrid_smoother_s *s;
  CGRID_CALL(cgrid_calloc(1, sizeof *s, &s));
  cgrid_status st = CGRID_SUCCESS;
  s->ctx = ctx;
  s->dim = dim;
  s->weight = weight;
  s->nnodes = 1;
  for (int a = 0; a < CGRID_MAX_DIM; a++) {
    s->n[a] = a < dim ? n[a] : 1;
    s->nnodes *= (size_t)s->n[a];
  }
  for (int e = 0; e < 2 * CGRID_MAX_DIM; e++)
    s->ends[e] = e < 2 * dim ? ends[e] : CGRID_END_DIRICHLET;
  if ((coords && ncoords != s->nnodes * dim) || (!coords && ncoords)) {
    st = CGRID_ERR(CGRID_ERR_INVALID_ARG,
                   "coordinate array has %zu values; a %dx%dx%d grid in %d-D needs %zu", ncoords,
                   s->n[0], s->n[1], s->n[2], dim, s->nnodes * dim);
    goto fail;
  }
  if ((mask && nmask != s->nnodes) || (!mask && nmask)) {
    st = CGRID_ERR(CGRID_ERR_INVALID_ARG, "Dirichlet mask has %zu entries; the grid has %zu nodes",
                   nmask, s->nnodes);
    goto fail;
  }
  if (coords) {
    size_t bad;
    if (!cgrid_all_finite(coords, s->nnodes * dim, &bad)) {
      st = CGRID_ERR(CGRID_ERR_NOT_FINITE, "smoother node %zu has a non-finite coordinate",
                     bad / dim);
      goto fail;
    }
  }
  CGRID_TRY(st, cgrid_calloc(s->nnodes, 1, &s->mask), fail);
  CGRID_TRY(st, cgrid_calloc(s->nnodes * 2 * dim, sizeof(double), &s->w), fail);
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
  CGRID_TRY(st, build_weights(s, coords), fail);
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
  if (s->impl) s->ctx->backend->smoother_free(s);
  free(s->mask);
  free(s->w);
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
 * periodic axis). An estimate on curvilinear and masked grids. */
static double sor_omega(const struct cgrid_smoother_s *s) {
  double rho = 0;
  for (int a = 0; a < s->dim; a++) {
    double L = s->n[a] - 1.0;
    if (s->ends[2 * a] == CGRID_END_PERIODIC) L = s->n[a] / 2.0;
    else L *= (s->ends[2 * a] == CGRID_END_NEUMANN) + (s->ends[2 * a + 1] == CGRID_END_NEUMANN) + 1;
    rho += cos(M_PI / L);
  }
  rho /= s->dim;
  double om = 2.0 / (1.0 + sqrt(fmax(0.0, 1.0 - rho * rho)));
  return fmin(om, 1.95);
}

static double max_rel(int nrhs, const double *rn, const double *r0) {
  double m = 0;
  for (int r = 0; r < nrhs; r++) {
    double rel = r0[r] > 0 ? rn[r] / r0[r] : rn[r];
    if (rel > m) m = rel;
  }
  return m;
}

cgrid_status cgrid_smoother_solve(cgrid_smoother s, int nrhs, double *u, size_t len,
                                  const cgrid_solve_opts *opts_in, cgrid_solve_info *info) {
  cgrid_solve_opts opts;
  if (opts_in) opts = *opts_in;
  else cgrid_solve_opts_default(&opts);
  CGRID_CALL(check_rhs(s, nrhs, u, len, opts.layout));
  CGRID_CHECK(opts.solver == CGRID_SOLVER_JACOBI || opts.solver == CGRID_SOLVER_SOR,
              CGRID_ERR_INVALID_ARG, "unknown solver %d (jacobi=0, sor=1)", (int)opts.solver);
  CGRID_CHECK(opts.omega >= 0 && opts.omega < 2, CGRID_ERR_INVALID_ARG,
              "SOR relaxation omega must be in (0, 2) (0: estimated), got %g", opts.omega);
  double omega = 0; /* 0 means Jacobi to the backend */
  if (opts.solver == CGRID_SOLVER_SOR) omega = opts.omega > 0 ? opts.omega : sor_omega(s);
  CGRID_CHECK(opts.max_iters >= 0 && opts.rtol >= 0, CGRID_ERR_INVALID_ARG,
              "max_iters (%d) and rtol (%g) must be >= 0", opts.max_iters, opts.rtol);
  if (opts.check_every <= 0) opts.check_every = 50;
  const cgrid_backend *b = s->ctx->backend;
  double *rn, *r0;
  CGRID_CALL(cgrid_calloc(2 * (size_t)nrhs, sizeof(double), &rn));
  r0 = rn + nrhs;
  cgrid_status st;
  CGRID_TRY(st, b->smoother_load(s, nrhs, u, opts.layout), done);
  int it = 0;
  double rel = 0;
  if (opts.rtol > 0) {
    CGRID_TRY(st, b->smoother_residual(s, rn, r0), done);
    rel = max_rel(nrhs, rn, r0);
    while (rel > opts.rtol && it < opts.max_iters) {
      int chunk = opts.check_every < opts.max_iters - it ? opts.check_every : opts.max_iters - it;
      CGRID_TRY(st, b->smoother_sweep(s, chunk, omega), done);
      it += chunk;
      CGRID_TRY(st, b->smoother_residual(s, rn, r0), done);
      rel = max_rel(nrhs, rn, r0);
      if (opts.progress && rel > 0) /* log-scale progress towards rtol */
        opts.progress(opts.progress_stage ? opts.progress_stage : "smoothing",
                      fmax(0.0, fmin(1.0, log(rel) / log(opts.rtol))), opts.progress_user);
    }
  } else {
    CGRID_TRY(st, b->smoother_sweep(s, opts.max_iters, omega), done);
    it = opts.max_iters;
    CGRID_TRY(st, b->smoother_residual(s, rn, r0), done);
    rel = max_rel(nrhs, rn, r0);
  }
  CGRID_TRY(st, b->smoother_store(s, u), done);
  if (info) {
    info->iterations = it;
    info->rel_residual = rel;
  }
  if (opts.rtol > 0 && rel > opts.rtol && opts.fail_unconverged)
    st = CGRID_ERR(CGRID_ERR_NOT_CONVERGED,
                   "%s reached relative residual %.3e after %d iterations; tolerance %.3e",
                   omega ? "SOR" : "Jacobi", rel, it, opts.rtol);
done:
  free(rn);
  return st;
}

cgrid_status cgrid_smoother_residual(cgrid_smoother s, int nrhs, const double *u, size_t len,
                                     cgrid_layout layout, double *rel) {
  CGRID_CALL(check_rhs(s, nrhs, u, len, layout));
  CGRID_CHECK(rel != NULL, CGRID_ERR_INVALID_ARG, "residual output is NULL");
  double *rn;
  CGRID_CALL(cgrid_calloc(2 * (size_t)nrhs, sizeof(double), &rn));
  cgrid_status st;
  CGRID_TRY(st, s->ctx->backend->smoother_load(s, nrhs, u, layout), done);
  CGRID_TRY(st, s->ctx->backend->smoother_residual(s, rn, rn + nrhs), done);
  *rel = max_rel(nrhs, rn, rn + nrhs);
done:
  free(rn);
  return st;
}
