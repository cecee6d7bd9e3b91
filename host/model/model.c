/* The model: associations, build (numbering, location, internal boundary
 * conditions, tables), deformation and its products. Device work goes
 * through the backend table; no device API here. */
#include <assert.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_impl.h" /* the line reader */
#include "model_impl.h"
#include "mpi_impl.h"

cgrid_status cgrid_link_bounds(struct cgrid_model_s *m);

cgrid_status cgrid_model_create(cgrid_context ctx, cgrid_model *out) {
  CGRID_CHECK(ctx && out, CGRID_ERR_INVALID_ARG, "context or output handle is NULL");
  struct cgrid_model_s *m;
  CGRID_CALL(cgrid_calloc(1, sizeof *m, &m));
  m->ctx = ctx;
  cgrid_solve_opts_default(&m->opts);
  *out = m;
  return CGRID_SUCCESS;
}

static void free_grid(cgrid_context ctx, struct cgrid_grid_s *g) {
  const cgrid_backend *b = ctx->backend;
  for (int f = 0; f < 6; f++) {
    free(g->st_face[f]);
    free(g->face_dp[f]);
  }
  for (int a = 0; a < 3; a++) free(g->st_axis[a]);
  free(g->alg);
  free(g->alg_name);
  free(g->int_ptr);
  free(g->int_nodes);
  free(g->int_dir);
  free(g->int_name);
  free(g->imask);
  b->buf_free(ctx, &g->dtable);
  b->buf_free(ctx, &g->dfield);
  b->buf_free(ctx, &g->dv);
  b->buf_free(ctx, &g->dgnode);
  b->buf_free(ctx, &g->dgcol);
  b->buf_free(ctx, &g->dgpart);
  free(g->dp);
  free(g->dirichlet);
  free(g->table);
  free(g->bd_node);
  free(g->bd_col);
  free(g->bd_val);
  free(g->tf_u);
  free(g->keep);
  cgrid_smoother_destroy(&g->sm);
  free(g->field);
  free(g->x);
  free(g);
}

void cgrid_interp_free(cgrid_context ctx, cgrid_interp *ip) {
  const cgrid_backend *b = ctx->backend;
  b->buf_free(ctx, &ip->order);
  b->buf_free(ctx, &ip->x0);
  b->buf_free(ctx, &ip->cell);
  b->buf_free(ctx, &ip->xi);
  b->buf_free(ctx, &ip->tptr);
  b->buf_free(ctx, &ip->tpt);
  b->buf_free(ctx, &ip->tw);
}

void cgrid_geometry_free(cgrid_context ctx, struct cgrid_geometry_s *g) {
  const cgrid_backend *b = ctx->backend;
  b->buf_free(ctx, &g->dx0);
  b->buf_free(ctx, &g->dx);
  b->buf_free(ctx, &g->du);
  free(g->x0);
  free(g->x);
  free(g->normals);
  free(g->conn);
  free(g->fixed);
  free(g);
}

cgrid_status cgrid_model_destroy(cgrid_model *mp) {
  if (!mp || !*mp) return CGRID_SUCCESS;
  struct cgrid_model_s *m = *mp;
  for (int i = 0; i < m->nassoc; i++) {
    free(m->assoc[i].cell);
    free(m->assoc[i].xi);
    cgrid_interp_free(m->ctx, &m->assoc[i].ip);
  }
  cgrid_rows_free(m);
  for (int i = 0; i < m->ngrids; i++) free_grid(m->ctx, m->grids[i]);
  cgrid_ffd_free_all(m);
  cgrid_link_free(m);
  for (int i = 0; i < m->ndef; i++) {
    free(m->defs[i].targets);
    free(m->defs[i].scale);
  }
  free(m->defs);
  free(m->bounds);
  for (int i = 0; i < m->ngeoms; i++) cgrid_geometry_free(m->ctx, m->geoms[i]);
  free(m->assoc);
  free(m->grids);
  free(m->geoms);
  free(m->dv_names);
  cgrid_par_free(m);
  free(m);
  *mp = NULL;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_associate(cgrid_model m, cgrid_grid g, cgrid_geometry geom, int moves) {
  CGRID_CHECK(m && g && geom, CGRID_ERR_INVALID_ARG, "model, grid or geometry is NULL");
  CGRID_CHECK(!m->prepared, CGRID_ERR_STATE, "model is built; associate before building");
  return cgrid_assoc_add(m, g, geom, moves);
}

cgrid_status cgrid_assoc_add(struct cgrid_model_s *m, cgrid_grid g, cgrid_geometry geom,
                             int moves) {
  CGRID_CHECK(g->model == m && geom->model == m, CGRID_ERR_INVALID_ARG,
              "grid '%s' or geometry '%s' belongs to another model", g->name, geom->name);
  CGRID_CHECK(g->dim == geom->dim, CGRID_ERR_INVALID_ARG,
              "geometry '%s' is %d-D but control grid '%s' is %d-D", geom->name, geom->dim, g->name,
              g->dim);
  for (int i = 0; i < m->nassoc; i++)
    CGRID_CHECK(m->assoc[i].g != g || m->assoc[i].geom != geom, CGRID_ERR_DUPLICATE,
                "geometry '%s' is already associated with control grid '%s'", geom->name, g->name);
  cgrid_assoc *a = realloc(m->assoc, (m->nassoc + 1) * sizeof *a);
  CGRID_CHECK(a != NULL, CGRID_ERR_OUT_OF_MEMORY, "growing the association list");
  m->assoc = a;
  memset(&a[m->nassoc], 0, sizeof *a);
  a[m->nassoc].g = g;
  a[m->nassoc].geom = geom;
  a[m->nassoc].moves = moves != 0;
  a[m->nassoc].row = -1; /* not in a row's stack (row.c) */
  a[m->nassoc].loc_src = -1; /* located itself (row_locate.c) */
  m->nassoc++;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_associate_if_inside(cgrid_model m, cgrid_grid g, cgrid_geometry geom) {
  CGRID_CALL(cgrid_model_associate(m, g, geom, 1));
  m->assoc[m->nassoc - 1].optional = 1;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_fix_points(cgrid_model m, cgrid_geometry geom, size_t n,
                                    const int64_t *idx) {
  CGRID_CHECK(m && geom && (n == 0 || idx), CGRID_ERR_INVALID_ARG, "NULL argument");
  CGRID_CHECK(!m->prepared, CGRID_ERR_STATE, "model is built; fix points before building");
  if (!geom->fixed) CGRID_CALL(cgrid_calloc(geom->npts, 1, &geom->fixed));
  for (size_t i = 0; i < n; i++) {
    CGRID_CHECK(idx[i] >= 0 && (size_t)idx[i] < geom->npts, CGRID_ERR_INVALID_ARG,
                "geometry '%s': fixed point index %lld out of range 0..%zu", geom->name,
                (long long)idx[i], geom->npts - 1);
    geom->fixed[idx[i]] = 1;
  }
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_set_table_float32(cgrid_model m, int on) {
  CGRID_CHECK(m != NULL, CGRID_ERR_INVALID_ARG, "model is NULL");
  CGRID_CHECK(!m->built, CGRID_ERR_STATE, "model is built; choose the table precision before");
  m->table_f32 = on != 0;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_set_table_mode(cgrid_model m, cgrid_table_mode mode, uint64_t mem_cap) {
  CGRID_CHECK(m != NULL, CGRID_ERR_INVALID_ARG, "model is NULL");
  CGRID_CHECK(!m->built, CGRID_ERR_STATE, "model is built; choose the table mode before");
  CGRID_CHECK(mode >= CGRID_TABLE_AUTO && mode <= CGRID_TABLE_FREE, CGRID_ERR_INVALID_ARG,
              "unknown table mode %d (auto=0, table=1, free=2)", (int)mode);
  m->table_mode = mode;
  m->table_cap = mem_cap;
  return CGRID_SUCCESS;
}

/* Table mode or not: by the table's bytes against the cap (AUTO), whose
 * default is a quarter of the device memory. */
static int pick_table_free(cgrid_model m, const struct cgrid_grid_s *g) {
  if (!g->ndp) return 0; /* nothing to tabulate */
  if (m->table_mode != CGRID_TABLE_AUTO) return m->table_mode == CGRID_TABLE_FREE;
  uint64_t cap = m->table_cap ? m->table_cap : m->ctx->caps.global_mem / 4;
  uint64_t bytes = (uint64_t)g->nnodes * (uint64_t)g->ndp * (uint64_t)g->dim * sizeof(double);
  return cap > 0 && bytes > cap;
}

cgrid_status cgrid_grid_table_free(cgrid_grid g, int *table_free) {
  CGRID_CHECK(g && table_free, CGRID_ERR_INVALID_ARG, "grid or output is NULL");
  CGRID_CHECK(g->model->prepared, CGRID_ERR_STATE,
              "model is not prepared (call cgrid_model_prepare or cgrid_model_build first)");
  *table_free = g->model->built ? g->table_free : pick_table_free(g->model, g);
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_set_solve_opts(cgrid_model m, const cgrid_solve_opts *opts) {
  CGRID_CHECK(m && opts, CGRID_ERR_INVALID_ARG, "model or options are NULL");
  CGRID_CHECK(!m->prepared, CGRID_ERR_STATE, "model is built; set solver options before building");
  m->opts = *opts;
  return CGRID_SUCCESS;
}

/* The smoother of g: its weights, ends and every Dirichlet node (design
 * faces, fixed points, interior variables). */
static cgrid_status grid_smoother(cgrid_context ctx, const struct cgrid_grid_s *g,
                                  cgrid_smoother *s) {
  const int dim = g->dim;
  const size_t nn = g->nnodes;
  cgrid_end ends[6];
  for (int f = 0; f < 2 * dim; f++)
    ends[f] = g->periodic[f / 2]                 ? CGRID_END_PERIODIC
              : g->face[f] == CGRID_FACE_NEUMANN ? CGRID_END_NEUMANN
                                                 : CGRID_END_DIRICHLET;
  unsigned char *mask;
  CGRID_CALL(cgrid_calloc(nn, 1, &mask));
  for (size_t q = 0; q < nn; q++) mask[q] = g->dirichlet[q] | (g->imask ? g->imask[q] : 0);
  cgrid_status st =
      cgrid_smoother_create(ctx, dim, g->n, g->x, nn * dim, g->weight, ends, mask, nn, s);
  free(mask);
  return st;
}

/* The table of g: one batched solve over every nonzero (design point,
 * component) column of the assembled boundary data. */
static cgrid_status build_table(cgrid_model m, struct cgrid_grid_s *g) {
  const int dim = g->dim;
  const size_t ncol = (size_t)g->ndp * dim, nn = g->nnodes;
  double t0 = cgrid_wtime();
  CGRID_CALL(cgrid_calloc_aligned(nn * (ncol ? ncol : 1), sizeof(double), &g->table));
  if (!ncol) return CGRID_SUCCESS;
  CGRID_CALL(cgrid_design_assemble(g, g->dirichlet, g->table));
  double t1 = cgrid_wtime();
  const cgrid_solve_opts *opts = cgrid_grid_opts(g);
  cgrid_table_id key = {{0, 0}, {0}, {0}, NULL, 0, 0, 0, 0, 0};
  int lead = 0; /* a row's lead: row.c reads its whole table */
  for (int i = 0; i < m->ngrids; i++) lead |= m->grids[i]->lead == g;
  /* with MPI: a large table stays split by columns, uncached (docs/mpi.md) */
  const int keep = !lead && cgrid_par_keep_cols(m, nn * ncol * sizeof(double));
  int cache = !keep && cgrid_table_cache_enabled(m);
  if (cache && cgrid_table_key(g, opts, g->table, ncol, &key)) { /* no memory: no cache */
    cgrid_error_clear();
    cache = 0;
  }
  int hit = cache && cgrid_table_cache_load(m, &key, nn, ncol, g->table), all_hit = hit;
  cgrid_status sp = cgrid_par_all(m, CGRID_SUCCESS, &all_hit);
  if (sp || all_hit) { /* a hit (on every rank): no solve */
    cgrid_table_id_free(&key);
    if (!sp) m->tables_loaded++;
    return sp;
  }
  m->tables_solved++;
  cgrid_status st = CGRID_SUCCESS;
  if (hit) { /* on this rank only: solved anew with the others */
    memset(g->table, 0, nn * ncol * sizeof(double));
    st = cgrid_design_assemble(g, g->dirichlet, g->table);
  }
  double tk = cgrid_wtime();
  cgrid_smoother s = NULL;
  int *cols = NULL, nnz = 0, exact = 1, lo = 0, hi = 0, iters = 0;
  /* a small table on a CPU device: on the host (cgrid_host_context) */
  cgrid_context sctx = nn * ncol <= m->ctx->host_tables ? cgrid_host_context(m->ctx) : m->ctx;
  if (!st) st = cgrid_calloc(ncol, sizeof(int), &cols);
  if (!st) st = grid_smoother(sctx, g, &s);
  if (st) goto share;
  double t2 = cgrid_wtime();
  /* boundary data lives on Dirichlet nodes only (the assembly writes
   * nothing else): the smoother's mask says which rows to read */
  const unsigned char *dir = s->mask;
  for (size_t node = 0; node < nn; node++) /* row by row: the table is node-major */
    if (dir[node])
      for (size_t col = 0; col < ncol; col++) cols[col] |= g->table[node * ncol + col] != 0;
#ifndef NDEBUG /* debug builds (the sanitizer runs of the suites) hold the assembly to that */
  for (size_t node = 0; node < nn; node++)
    for (size_t col = 0; col < ncol && !dir[node]; col++) assert(g->table[node * ncol + col] == 0);
#endif
  for (size_t col = 0; col < ncol; col++)
    if (cols[col]) cols[nnz++] = (int)col; /* only components with data need a solve */
  cgrid_par_cols(m, nnz, &lo, &hi);        /* with MPI: this rank's share of them */
  cgrid_solve_opts o = *opts;
  cgrid_cols t = {g->table, ncol, cols + lo}; /* solved in the table's own columns */
  if (hi > lo) {
    double t3 = cgrid_wtime();
    o.layout = CGRID_LAYOUT_NODE_RHS;
    if (m->progress) {
      o.progress = m->progress;
      o.progress_user = m->progress_user;
      o.progress_stage = g->name;
    }
    cgrid_solve_info info;
    CGRID_TRY(st, cgrid_smoother_solve_cols(s, hi - lo, &t, &o, &info), share);
    exact = !(o.rtol > 0 && info.rel_residual > o.rtol); /* an allowed short solve */
    iters = info.iterations;
    double t4 = cgrid_wtime();
    cgrid_debug(
        "grid %s: %d columns solved in %d iterations%s (%s backend), residual %.2e; assembly %.1f "
        "ms, "
        "cache key %.1f ms, smoother %.1f ms, columns %.1f ms, solve %.1f ms",
        g->name, hi - lo, info.iterations, info.mixed ? " (float corrections)" : "",
        sctx->backend->name, info.rel_residual, 1e3 * (t1 - t0), 1e3 * (tk - t1), 1e3 * (t2 - tk),
        1e3 * (t3 - t2), 1e3 * (t4 - t3));
  }
  /* with MPI: as many cycles on every rank as one solve of every column
   * makes (the count it needs is the most any share needs), so that the
   * table has the bits of a solve on one process */
  int most = iters;
  CGRID_TRY(st, cgrid_par_max_int(m, st, &most), share);
  if (most > iters && hi > lo) {
    o.rtol = 0;
    o.max_iters = most - iters;
    o.progress = NULL;
    st = cgrid_smoother_solve_cols(s, hi - lo, &t, &o, NULL);
  }
share: /* with MPI: every rank's columns to every rank */
  st = keep ? cgrid_par_table_keep(m, st, g, cols, nnz)
            : cgrid_par_table_share(m, st, g->table, nn, ncol, cols, nnz);
  if (!st) st = cgrid_par_all(m, st, &exact);
  if (!st && cache && exact)
    cgrid_table_cache_store(m, &key, nn, ncol, g->table); /* no inexact reuse */
  cgrid_table_id_free(&key);
  if (st) cgrid_error_push(st, "building the table of control grid '%s'", g->name);
  cgrid_smoother_destroy(&s);
  free(cols);
  return st;
}

/* ---- the device field (cgrid_field_stride values a node) ---------------- */
static cgrid_status write_field(cgrid_context ctx, struct cgrid_grid_s *g, const double *u) {
  const int dim = g->dim, fs = cgrid_field_stride(dim);
  if (fs == dim) return ctx->backend->buf_write(ctx, &g->dfield, u);
  double *pad;
  CGRID_CALL(cgrid_calloc(g->nnodes * fs, sizeof(double), &pad));
  for (size_t node = 0; node < g->nnodes; node++)
    memcpy(pad + node * fs, u + node * dim, dim * sizeof(double));
  cgrid_status st = ctx->backend->buf_write(ctx, &g->dfield, pad);
  free(pad);
  return st;
}

static cgrid_status read_field(cgrid_context ctx, struct cgrid_grid_s *g, double *u) {
  const int dim = g->dim, fs = cgrid_field_stride(dim);
  if (fs == dim) return ctx->backend->buf_read(ctx, &g->dfield, u);
  double *pad;
  CGRID_CALL(cgrid_calloc(g->nnodes * fs, sizeof(double), &pad));
  cgrid_status st = ctx->backend->buf_read(ctx, &g->dfield, pad);
  for (size_t node = 0; node < g->nnodes && !st; node++)
    memcpy(u + node * dim, pad + node * fs, dim * sizeof(double));
  free(pad);
  return st;
}

/* ---- table-free mode ---------------------------------------------------- */
typedef struct {
  struct cgrid_grid_s *g;
  size_t cap;
} bd_sink;

/* Keep the nonzeros of one node's boundary data (nodes come in order, an
 * interior variable's nodes after; entries of a node add up). */
static cgrid_status bd_add(void *user, size_t node, const double *row) {
  bd_sink *k = user;
  struct cgrid_grid_s *g = k->g;
  size_t ncol = (size_t)g->ndp * g->dim;
  for (size_t c = 0; c < ncol; c++) {
    if (row[c] == 0) continue;
    if (g->nbd == k->cap) {
      size_t cap = k->cap ? 2 * k->cap : 1024;
      uint32_t *n = realloc(g->bd_node, cap * sizeof *n);
      if (n) g->bd_node = n;
      uint32_t *cl = n ? realloc(g->bd_col, cap * sizeof *cl) : NULL;
      if (cl) g->bd_col = cl;
      double *v = cl ? realloc(g->bd_val, cap * sizeof *v) : NULL;
      if (v) g->bd_val = v;
      CGRID_CHECK(v != NULL, CGRID_ERR_OUT_OF_MEMORY,
                  "out of memory for %zu boundary-data entries of grid '%s'", cap, g->name);
      k->cap = cap;
    }
    g->bd_node[g->nbd] = (uint32_t)node;
    g->bd_col[g->nbd] = (uint32_t)c;
    g->bd_val[g->nbd++] = row[c];
  }
  return CGRID_SUCCESS;
}

/* Table-free set-up: the boundary data as nonzeros, the smoother kept. */
static cgrid_status build_table_free(cgrid_model m, struct cgrid_grid_s *g) {
  bd_sink k = {g, 0};
  CGRID_CHECK(g->nnodes < UINT32_MAX && (size_t)g->ndp * g->dim < UINT32_MAX, CGRID_ERR_INVALID_ARG,
              "grid '%s' is too large for table-free mode", g->name);
  CGRID_CALL(cgrid_design_assemble_rows(g, g->dirichlet, bd_add, &k));
  CGRID_CALL(cgrid_calloc(g->nnodes * g->dim, sizeof(double), &g->tf_u));
  cgrid_status st = grid_smoother(m->ctx, g, &g->sm);
  if (st) return cgrid_error_push(st, "setting up table-free mode of control grid '%s'", g->name);
  cgrid_debug("grid %s: table-free, %zu boundary-data nonzeros", g->name, g->nbd);
  return CGRID_SUCCESS;
}

/* Solve options of table-free mode: the grid's, tightened to 1e-12 so that
 * the answers match the table's (solved column by column) to 1e-8. */
static cgrid_solve_opts free_opts(cgrid_model m, const struct cgrid_grid_s *g) {
  cgrid_solve_opts o = *cgrid_grid_opts(g);
  o.layout = CGRID_LAYOUT_NODE_RHS;
  o.progress = NULL;
  if (o.rtol == 0 || o.rtol > 1e-12) o.rtol = 1e-12;
  return o;
}

/* Perturbation field of a table-free grid for design-point values v: the
 * combined boundary data, one solve (dim right-hand sides), on the host. */
static cgrid_status field_free(cgrid_model m, struct cgrid_grid_s *g, const double *v) {
  const int dim = g->dim;
  double *u = g->tf_u;
  memset(u, 0, g->nnodes * dim * sizeof(double));
  for (size_t e = 0; e < g->nbd; e++) {
    uint32_t col = g->bd_col[e];
    u[(size_t)g->bd_node[e] * dim + col % dim] += g->bd_val[e] * v[col / dim];
  }
  cgrid_solve_opts o = free_opts(m, g);
  cgrid_status st = cgrid_smoother_solve(g->sm, dim, u, g->nnodes * dim, &o, NULL);
  if (st) return cgrid_error_push(st, "table-free solve of control grid '%s'", g->name);
  return write_field(m->ctx, g, u);
}

/* gcol[p] += sum over nodes and components of B[node, p, c] S^T gnode: the
 * VJP of a table-free grid, one adjoint solve. gnode is overwritten. */
static cgrid_status vjp_free(cgrid_model m, struct cgrid_grid_s *g, double *gnode, double *gcol) {
  const int dim = g->dim;
  cgrid_solve_opts o = free_opts(m, g);
  cgrid_status st = cgrid_smoother_solve_adjoint(g->sm, dim, gnode, g->nnodes * dim, &o, NULL);
  if (st) return cgrid_error_push(st, "table-free adjoint solve of control grid '%s'", g->name);
  for (size_t e = 0; e < g->nbd; e++) {
    uint32_t col = g->bd_col[e];
    gcol[col / dim] += g->bd_val[e] * gnode[(size_t)g->bd_node[e] * dim + col % dim];
  }
  return CGRID_SUCCESS;
}

/* Sort an association's points by cell when its field is larger than a
 * core's cache and the user's order jumps around the grid (more than a
 * quarter of consecutive points a k-slab, in 2-D a row, of cells apart):
 * then the corners a run of points reads are shared and in cache, at the
 * price of reading and writing the coordinates out of order. */
#define SORT_MIN_FIELD_BYTES (4u << 20)
static int sort_pays(cgrid_model m, const cgrid_assoc *a) {
  const struct cgrid_grid_s *g = a->g;
  if (m->ctx->sort_points >= 0) return m->ctx->sort_points;
  if ((double)g->nnodes * g->dim * sizeof(double) < SORT_MIN_FIELD_BYTES) return 0;
  int nc[3];
  cgrid_grid_ncells(g, nc);
  long slab = (long)nc[0] * (g->dim == 3 ? nc[1] : 1);
  size_t located = 0, jumps = 0;
  long prev = -1;
  for (size_t p = 0; p < a->geom->npts; p++) {
    long c = (long)a->cell[p];
    if (c < 0) continue;
    if (located++ && labs(c - prev) > slab) jumps++;
    prev = c;
  }
  return 4 * jumps > located;
}

/* order[q] = the point of slot q: points by cell (stable, so points of one
 * cell keep the user's order), points outside every cell last. A counting
 * sort: linear in points + cells. */
static cgrid_status sort_by_cell(const cgrid_assoc *a, size_t ncells, uint32_t **order) {
  size_t np = a->geom->npts, *start;
  CGRID_CALL(cgrid_calloc(ncells + 2, sizeof(size_t), &start));
  cgrid_status st = cgrid_calloc(np ? np : 1, sizeof(uint32_t), order);
  if (st) {
    free(start);
    return st;
  }
  for (size_t p = 0; p < np; p++) start[(a->cell[p] < 0 ? ncells : (size_t)a->cell[p]) + 1]++;
  for (size_t c = 0; c <= ncells; c++) start[c + 1] += start[c];
  for (size_t p = 0; p < np; p++)
    (*order)[start[a->cell[p] < 0 ? ncells : (size_t)a->cell[p]]++] = (uint32_t)p;
  free(start);
  return CGRID_SUCCESS;
}

/* Where sorting pays, put the association's points in cell order: the
 * device order table, cell32 permuted in place, *xi_slot the local
 * coordinates by slot (NULL: slots are points). */
static cgrid_status slot_order(cgrid_model m, cgrid_assoc *a, int32_t *cell32, double **xi_slot) {
  cgrid_interp *ip = &a->ip;
  size_t np = ip->npts;
  int dim = ip->dim, nc[3];
  *xi_slot = NULL;
  ip->sorted = np > 1 && sort_pays(m, a);
  if (!ip->sorted) return CGRID_SUCCESS;
  const cgrid_backend *b = m->ctx->backend;
  uint32_t *order;
  int32_t *tmp;
  double *x0 = NULL;
  CGRID_CALL(sort_by_cell(a, cgrid_grid_ncells(a->g, nc), &order));
  cgrid_status st = cgrid_calloc(np, sizeof(int32_t), &tmp);
  if (!st) st = cgrid_calloc(np * dim, sizeof(double), xi_slot);
  if (!st) st = cgrid_calloc(np * dim, sizeof(double), &x0);
  if (!st) {
    size_t row = dim * sizeof(double);
    for (size_t q = 0; q < np; q++) {
      tmp[q] = cell32[order[q]];
      memcpy(*xi_slot + q * dim, a->xi + (size_t)order[q] * dim, row);
      memcpy(x0 + q * dim, a->geom->x0 + (size_t)order[q] * dim, row);
    }
    memcpy(cell32, tmp, np * sizeof(int32_t));
    st = b->buf_alloc(m->ctx, &ip->order, np * sizeof(uint32_t), order);
    if (!st) st = b->buf_alloc(m->ctx, &ip->x0, np * row, x0);
  }
  cgrid_debug("points of '%s' in grid '%s' sorted by cell", a->geom->name, a->g->name);
  free(order);
  free(tmp);
  free(x0);
  return st;
}

/* Device data of one association: cells, local coordinates and the
 * node -> (point, weight) lists for the transpose, in ascending point
 * order so that every reverse product sums in the same order. */
cgrid_status cgrid_interp_setup(cgrid_model m, cgrid_assoc *a) {
  const cgrid_backend *b = m->ctx->backend;
  struct cgrid_grid_s *g = a->g;
  size_t np = a->geom->npts, nn = g->nnodes;
  int dim = g->dim, nk = 1 << dim;
  CGRID_CHECK(np < 2147483647u && nn < 4294967295u, CGRID_ERR_INVALID_ARG,
              "geometry '%s' or grid '%s' exceeds 32-bit device indexing", a->geom->name, g->name);
  cgrid_interp *ip = &a->ip;
  ip->dim = dim;
  for (int k = 0; k < 3; k++) {
    ip->n[k] = g->n[k];
    if (g->periodic[k]) ip->periodic |= 1 << k;
  }
  ip->npts = np;
  ip->nnodes = nn;
  ip->base = !ip->periodic;
  int32_t *cell32;
  uint32_t *ptr, *pt, *fill;
  double *tw, *xi_slot = NULL;
  CGRID_CALL(cgrid_calloc(np, sizeof(int32_t), &cell32));
  CGRID_CALL(cgrid_calloc(nn + 1, sizeof(uint32_t), &ptr));
  size_t located = 0;
  for (size_t p = 0; p < np; p++) {
    cell32[p] = (int32_t)a->cell[p];
    if (a->cell[p] < 0) continue;
    located++;
    size_t corner[8];
    cgrid_grid_cell_corners(g, (size_t)a->cell[p], corner);
    if (ip->base) cell32[p] = (int32_t)corner[0];
    for (int k = 0; k < nk; k++) ptr[corner[k] + 1]++;
  }
  for (size_t n = 0; n < nn; n++) ptr[n + 1] += ptr[n];
  size_t ne = ptr[nn];
  /* a geometry with no point in this grid (ne = 0) still gets one element:
   * the device buffers below copy at least one */
  cgrid_status st = cgrid_calloc(ne ? ne : 1, sizeof(uint32_t), &pt);
  if (!st) st = cgrid_calloc(ne ? ne : 1, sizeof(double), &tw);
  if (!st) st = cgrid_calloc(nn, sizeof(uint32_t), &fill);
  if (st) {
    free(cell32);
    free(ptr);
    return st;
  }
  for (size_t p = 0; p < np; p++) {
    if (a->cell[p] < 0) continue;
    size_t corner[8];
    double w[8];
    cgrid_grid_cell_corners(g, (size_t)a->cell[p], corner);
    cgrid_cell_weights(dim, a->xi + p * dim, w);
    for (int k = 0; k < nk; k++) {
      size_t e = ptr[corner[k]] + fill[corner[k]]++;
      pt[e] = (uint32_t)p;
      tw[e] = w[k];
    }
  }
  (void)located;
  CGRID_TRY(st, slot_order(m, a, cell32, &xi_slot), done);
  CGRID_TRY(st, b->buf_alloc(m->ctx, &ip->cell, np * sizeof(int32_t), cell32), done);
  CGRID_TRY(st, b->buf_alloc(m->ctx, &ip->xi, np * dim * sizeof(double), xi_slot ? xi_slot : a->xi),
            done);
  CGRID_TRY(st, b->buf_alloc(m->ctx, &ip->tptr, (nn + 1) * sizeof(uint32_t), ptr), done);
  CGRID_TRY(st, b->buf_alloc(m->ctx, &ip->tpt, (ne ? ne : 1) * sizeof(uint32_t), pt), done);
  CGRID_TRY(st, b->buf_alloc(m->ctx, &ip->tw, (ne ? ne : 1) * sizeof(double), tw), done);
done:
  free(cell32);
  free(xi_slot);
  free(ptr);
  free(pt);
  free(tw);
  free(fill);
  return st;
}

cgrid_status cgrid_geometry_buffers(cgrid_model m, struct cgrid_geometry_s *g) {
  const cgrid_backend *b = m->ctx->backend;
  size_t bytes = g->npts * g->dim * sizeof(double);
  CGRID_CALL(b->buf_alloc(m->ctx, &g->dx0, bytes, g->x0));
  memcpy(g->x, g->x0, bytes);
  CGRID_CALL(b->buf_alloc_host(m->ctx, &g->dx, bytes, g->x)); /* deform writes g->x in place */
  return b->buf_alloc(m->ctx, &g->du, bytes, NULL);
}

static cgrid_status build_grid_buffers(cgrid_model m, struct cgrid_grid_s *g) {
  const cgrid_backend *b = m->ctx->backend;
  size_t nn = g->nnodes, ncol = (size_t)g->ndp * g->dim;
  CGRID_CALL(cgrid_calloc(nn * g->dim, sizeof(double), &g->field));
  size_t nt = g->table_free ? 1 : nn * (ncol ? ncol : 1);
  if (g->table_free || g->keep) /* keep-columns: the host's columns (host/mpi/mpi.c) */
    CGRID_CALL(b->buf_alloc(m->ctx, &g->dtable, sizeof(double), NULL));
  else if (m->table_f32) { /* half the bytes on the device */
    float *tf;
    CGRID_CALL(cgrid_calloc(nt, sizeof(float), &tf));
    for (size_t q = 0; q < nn * ncol; q++) tf[q] = (float)g->table[q];
    cgrid_status st = b->buf_alloc(m->ctx, &g->dtable, nt * sizeof(float), tf);
    free(tf);
    CGRID_CALL(st);
    g->dtable.f32 = 1;
  } else /* in place where the device shares the host's memory: no second copy */
    CGRID_CALL(b->buf_alloc_host(m->ctx, &g->dtable, nt * sizeof(double), g->table));
  CGRID_CALL(
      b->buf_alloc(m->ctx, &g->dfield, nn * cgrid_field_stride(g->dim) * sizeof(double), NULL));
  CGRID_CALL(b->buf_alloc(m->ctx, &g->dgnode, nn * g->dim * sizeof(double), NULL));
  CGRID_CALL(b->buf_alloc(m->ctx, &g->dv, (g->ndp ? g->ndp : 1) * sizeof(double), NULL));
  CGRID_CALL(b->buf_alloc(m->ctx, &g->dgcol, (g->ndp ? g->ndp : 1) * sizeof(double), NULL));
  CGRID_CALL(b->buf_alloc(m->ctx, &g->dgpart,
                          (size_t)CGRID_FIELD_T_BLOCKS * (g->ndp ? g->ndp : 1) * sizeof(double),
                          NULL));
  return CGRID_SUCCESS;
}

/* FFD design-variable names (the grids' come from the linking). */
static void name_ffd_dvs(cgrid_model m) {
  for (int i = 0; i < m->nffd; i++) {
    struct cgrid_ffd_s *f = m->ffds[i];
    size_t ncp = cgrid_ffd_ncp(f);
    for (int c = 0; c < 3; c++)
      for (size_t q = 0; q < ncp; q++)
        snprintf(m->dv_names[f->dv0 + c * ncp + q], sizeof m->dv_names[0], "%s.%zu.%zu.%zu.%c",
                 f->name, q / (f->n[1] * f->n[2]), (q / f->n[2]) % f->n[1], q % f->n[2], "xyz"[c]);
  }
}

/* Internal boundary conditions: every corner of every cell holding a
 * fixed point of an associated geometry becomes Dirichlet zero. */
static cgrid_status apply_fixed_points(cgrid_model m) {
  for (int i = 0; i < m->nassoc; i++) {
    cgrid_assoc *a = &m->assoc[i];
    if (!a->geom->fixed) continue;
    size_t corner[8];
    for (size_t p = 0; p < a->geom->npts; p++) {
      if (!a->geom->fixed[p] || a->cell[p] < 0) continue;
      cgrid_grid_cell_corners(a->g, (size_t)a->cell[p], corner);
      for (int k = 0; k < (1 << a->g->dim); k++) a->g->dirichlet[corner[k]] = 1;
    }
  }
  for (int i = 0; i < m->ngrids; i++) {
    struct cgrid_grid_s *g = m->grids[i]; /* with MPI: the fixed points of every rank */
    CGRID_CALL(cgrid_par_or_bytes(m, CGRID_SUCCESS, g->dirichlet, g->nnodes));
    g->nfixed_nodes = 0;
    for (size_t n = 0; n < g->nnodes; n++) g->nfixed_nodes += g->dirichlet[n];
  }
  for (int i = 0; i < m->nassoc; i++) m->assoc[i].report.fixed_nodes = m->assoc[i].g->nfixed_nodes;
  return CGRID_SUCCESS;
}

static cgrid_status prepare(cgrid_model m) {
  if (m->prepared) return CGRID_SUCCESS;
  CGRID_CHECK(m->ngrids + m->nffd > 0, CGRID_ERR_INVALID_ARG,
              "model has no control grid and no FFD lattice");
  m->ndp_total = 0;
  for (int i = 0; i < m->ngrids; i++) {
    struct cgrid_grid_s *g = m->grids[i];
    CGRID_CALL(cgrid_grid_check_cells(g));
    CGRID_CALL(cgrid_design_number(g));
    g->dv0 = m->ndp_total;
    m->ndp_total += g->ndp;
    free(g->dirichlet);
    CGRID_CALL(cgrid_calloc(g->nnodes, 1, &g->dirichlet));
  }
  CGRID_CALL(cgrid_link_prepare(m));
  CGRID_CALL(cgrid_ffd_prepare(m));
  name_ffd_dvs(m);
  CGRID_CALL(cgrid_link_bounds(m));
  size_t *held; /* points located per association (with MPI: on every rank) */
  CGRID_CALL(cgrid_calloc(2 * (size_t)m->nassoc + 1, sizeof(size_t), &held));
  cgrid_status st = CGRID_SUCCESS;
  for (int i = 0; i < m->nassoc && !st; i++) {
    cgrid_assoc *a = &m->assoc[i];
    size_t np = a->geom->npts;
    free(a->cell);
    free(a->xi);
    a->xi = NULL;
    st = cgrid_calloc(np ? np : 1, sizeof(int64_t), &a->cell);
    if (!st) st = cgrid_calloc(np * a->g->dim + 1, sizeof(double), &a->xi);
    if (!st) st = cgrid_locate_assoc(m, i); /* a rigid copy's: its source's */
    held[2 * i] = a->report.inside + a->report.on_face;
    held[2 * i + 1] = np;
  }
  int taken = 0;
  for (int i = 0; i < m->nassoc && !st; i++) taken += m->assoc[i].loc_src >= 0;
  if (taken) cgrid_debug("%d rigid copies took their source's point location", taken);
  st = cgrid_par_sum_sizes(m, st, held, 2 * (size_t)m->nassoc);
  for (int i = 0; i < m->nassoc && !st; i++) {
    cgrid_assoc *a = &m->assoc[i];
    if (held[2 * i] == 0 && a->optional)
      a->moves = 0;
    else if (held[2 * i] == 0)
      st =
          CGRID_ERR(CGRID_ERR_NO_POINTS,
                    "geometry '%s' has no point inside control grid '%s' (%zu points, all outside)",
                    a->geom->name, a->g->name, held[2 * i + 1]);
  }
  for (int k = 0; k < m->ngeoms && !st; k++) { /* optional pairs: each geometry in some grid */
    int in_some = 0, optional = 0;
    for (int i = 0; i < m->nassoc; i++)
      if (m->assoc[i].geom == m->geoms[k]) {
        optional |= m->assoc[i].optional;
        in_some |= held[2 * i] > 0;
      }
    if (!in_some && optional)
      st = CGRID_ERR(CGRID_ERR_NO_POINTS, "geometry '%s' has no point inside any control grid",
                     m->geoms[k]->name);
  }
  free(held);
  CGRID_CALL(st);
  CGRID_CALL(apply_fixed_points(m));
  for (int i = 0; i < m->ngrids; i++) { /* nodes of interior variables (fixed points win) */
    struct cgrid_grid_s *g = m->grids[i];
    free(g->imask);
    g->imask = NULL;
    if (!g->nint) continue;
    CGRID_CALL(cgrid_calloc(g->nnodes, 1, &g->imask));
    for (size_t e = 0; e < g->int_ptr[g->nint]; e++)
      if (!g->dirichlet[g->int_nodes[e]]) g->imask[g->int_nodes[e]] = 1;
  }
  m->prepared = 1;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_prepare(cgrid_model m) {
  CGRID_CHECK(m != NULL, CGRID_ERR_INVALID_ARG, "model is NULL");
  return cgrid_par_agree(m, prepare(m)); /* with MPI: every rank fails if one does */
}

cgrid_status cgrid_model_set_progress(cgrid_model m, cgrid_progress_fn fn, void *user) {
  CGRID_CHECK(m != NULL, CGRID_ERR_INVALID_ARG, "model is NULL");
  m->progress = fn;
  m->progress_user = user;
  return CGRID_SUCCESS;
}

static cgrid_status build(cgrid_model m) {
  double t[5];
  t[0] = cgrid_wtime();
  CGRID_CALL(cgrid_model_prepare(m));
  t[1] = cgrid_wtime();
  m->tables_solved = m->tables_loaded = m->tables_shared = 0;
  for (int i = 0; i < m->ngrids; i++) m->grids[i]->table_free = pick_table_free(m, m->grids[i]);
  CGRID_CALL(cgrid_rows_find(m)); /* rigid copies: no table of their own */
  for (int i = 0; i < m->ngrids; i++) {
    if (m->progress) m->progress(m->grids[i]->name, 0.0, m->progress_user);
    struct cgrid_grid_s *g = m->grids[i];
    if (g->lead) {
      CGRID_CALL(cgrid_row_copy_buffers(m, g));
      if (m->progress) m->progress(g->name, 1.0, m->progress_user);
      continue;
    }
    CGRID_CALL(g->table_free ? build_table_free(m, g) : build_table(m, g));
    CGRID_CALL(build_grid_buffers(m, g));
    if (m->progress) m->progress(m->grids[i]->name, 1.0, m->progress_user);
  }
  t[2] = cgrid_wtime();
  CGRID_CALL(cgrid_rows_group(m)); /* each row's points in one interpolation */
  for (int i = 0; i < m->nassoc; i++)
    if (m->assoc[i].row < 0) CGRID_CALL(cgrid_interp_setup(m, &m->assoc[i]));
  CGRID_CALL(cgrid_rows_setup(m));
  t[3] = cgrid_wtime();
  CGRID_CALL(cgrid_ffd_build(m));
  for (int i = 0; i < m->ngeoms; i++) CGRID_CALL(cgrid_geometry_buffers(m, m->geoms[i]));
  t[4] = cgrid_wtime();
  cgrid_debug(
      "model built: preparation %.1f ms, tables %.1f ms, interpolation %.1f ms, "
      "FFD and geometry buffers %.1f ms",
      1e3 * (t[1] - t[0]), 1e3 * (t[2] - t[1]), 1e3 * (t[3] - t[2]), 1e3 * (t[4] - t[3]));
  m->built = 1;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_build(cgrid_model m) {
  CGRID_CHECK(m != NULL, CGRID_ERR_INVALID_ARG, "model is NULL");
  CGRID_CHECK(!m->built, CGRID_ERR_STATE, "model is already built");
  return cgrid_par_agree(m, build(m)); /* with MPI: every rank fails if one does */
}

static cgrid_status check_built(cgrid_model m) {
  CGRID_CHECK(m != NULL, CGRID_ERR_INVALID_ARG, "model is NULL");
  CGRID_CHECK(m->built, CGRID_ERR_STATE, "model is not built (call cgrid_model_build first)");
  return CGRID_SUCCESS;
}

static cgrid_status check_prepared(cgrid_model m) {
  CGRID_CHECK(m != NULL, CGRID_ERR_INVALID_ARG, "model is NULL");
  CGRID_CHECK(m->prepared, CGRID_ERR_STATE,
              "model is not built (call cgrid_model_prepare or cgrid_model_build first)");
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_num_dvs(cgrid_model m, int *ndv) {
  CGRID_CALL(check_prepared(m));
  CGRID_CHECK(ndv, CGRID_ERR_INVALID_ARG, "output is NULL");
  *ndv = m->ndv;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_dv_name(cgrid_model m, int k, const char **name) {
  CGRID_CALL(check_prepared(m));
  CGRID_CHECK(name && k >= 0 && k < m->ndv, CGRID_ERR_INVALID_ARG,
              "design variable %d out of range 0..%d", k, m->ndv - 1);
  *name = m->dv_names[k];
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_find_dv(cgrid_model m, const char *name, int *k) {
  CGRID_CALL(check_prepared(m));
  CGRID_CHECK(name && k, CGRID_ERR_INVALID_ARG, "name or output is NULL");
  for (int i = 0; i < m->ndv; i++)
    if (!strcmp(m->dv_names[i], name)) {
      *k = i;
      return CGRID_SUCCESS;
    }
  return CGRID_ERR(CGRID_ERR_NOT_FOUND, "no design variable named '%s'", name);
}

cgrid_status cgrid_model_dv_location(cgrid_model m, int k, cgrid_grid *g, double *s) {
  CGRID_CALL(check_prepared(m));
  CGRID_CHECK(g && s && k >= 0 && k < m->ndv, CGRID_ERR_INVALID_ARG,
              "design variable %d out of range 0..%d", k, m->ndv - 1);
  for (int i = 0; i < m->ngrids; i++) { /* the first design point it drives */
    struct cgrid_grid_s *gr = m->grids[i];
    for (int p = 0; p < gr->ndp; p++)
      for (size_t e = m->lptr[gr->dv0 + p]; e < m->lptr[gr->dv0 + p + 1]; e++)
        if (m->lk[e] == k) {
          *g = gr;
          memcpy(s, gr->dp[p].s, 3 * sizeof(double));
          return CGRID_SUCCESS;
        }
  }
  return CGRID_ERR(CGRID_ERR_NOT_FOUND, "design variable %d (%s) drives no control-grid point", k,
                   m->dv_names[k]);
}

static cgrid_status check_dv(cgrid_model m, const double *D, size_t ndv) {
  CGRID_CHECK(D != NULL || m->ndv == 0, CGRID_ERR_INVALID_ARG, "design vector is NULL");
  CGRID_CHECK(ndv == (size_t)m->ndv, CGRID_ERR_INVALID_ARG,
              "design vector has %zu values; the model has %d design variables", ndv, m->ndv);
  size_t bad;
  CGRID_CHECK(cgrid_all_finite(D, ndv, &bad), CGRID_ERR_NOT_FINITE,
              "design variable %zu (%s) is NaN or infinite", bad, m->dv_names[bad]);
  return CGRID_SUCCESS;
}

const cgrid_buf *cgrid_assoc_base(const cgrid_assoc *a, const cgrid_buf *base) {
  return a->ip.sorted && base == &a->geom->dx0 ? &a->ip.x0 : base;
}

/* Perturbation fields T_g v of every grid, on the device (deform: the
 * fields of a deformation, else of a JVP). */
static cgrid_status grid_fields(cgrid_model m, const double *D, int deform) {
  const cgrid_backend *b = m->ctx->backend;
  cgrid_link_values(m, D, m->vdp); /* design-point values v = L D */
  for (int i = 0; i < m->ngrids; i++) {
    struct cgrid_grid_s *g = m->grids[i];
    if (g->in_row) continue;        /* cgrid_rows_fields */
    if (deform) g->field_stale = 1; /* on the device; read when asked for */
    if (g->table_free) {
      CGRID_CALL(field_free(m, g, m->vdp + g->dv0));
      continue;
    }
    if (g->keep) { /* with MPI: the ranks' columns' parts summed */
      CGRID_CALL(cgrid_par_cols_field(m, g, m->vdp + g->dv0));
      CGRID_CALL(write_field(m->ctx, g, g->tf_u));
      continue;
    }
    if (g->ndp)
      CGRID_CALL(b->buf_write(m->ctx, &g->dv, m->vdp + g->dv0));
    else {
      double z = 0;
      CGRID_CALL(b->buf_write(m->ctx, &g->dv, &z));
    }
    CGRID_CALL(b->field(m->ctx, g->nnodes, g->ndp, g->dim, &g->dtable, &g->dv, &g->dfield));
  }
  CGRID_CALL(cgrid_rows_fields(m, deform));
  return cgrid_ffd_fields(m, D);
}

/* out = base + sum over the associations that move geom of W field (and
 * FFDs); base is x0 for deformation, zero for products. */
static cgrid_status accumulate(cgrid_model m, struct cgrid_geometry_s *geom, const cgrid_buf *base,
                               cgrid_buf *out, int *moved) {
  const cgrid_backend *b = m->ctx->backend;
  int applied = 0;
  for (int i = 0; i < m->nassoc; i++) {
    cgrid_assoc *a = &m->assoc[i];
    if (a->geom != geom || !a->moves || a->row >= 0) continue; /* rows: cgrid_rows_add */
    const cgrid_buf *in = applied ? out : cgrid_assoc_base(a, base);
    CGRID_CALL(b->interp(m->ctx, &a->ip, &a->g->dfield, in, out));
    applied++;
  }
  CGRID_CALL(cgrid_ffd_accumulate(m, geom, base, out, &applied));
  *moved = applied > 0; /* else out was not written: the caller knows it is base */
  return CGRID_SUCCESS;
}

/* The deformed coordinates of geoms[0..n-1] into x[i] (npts*dim each)
 * from the fields grid_fields made. Each interpolation writes x[i]
 * itself where the device can use the array as its storage (the geometry's
 * own x; a caller's array wrapped for the call on the reference path),
 * else a device buffer that is read straight into x[i] (a caller's array
 * never goes through the geometry's x); then the rows' part and the
 * finite check. */
static cgrid_status deform_to(cgrid_model m, int n, struct cgrid_geometry_s *const *geoms,
                              double *const *x) {
  const cgrid_backend *b = m->ctx->backend;
  int *moved;
  size_t *bad;
  CGRID_CALL(cgrid_calloc(n ? n : 1, sizeof(int) + sizeof(size_t), &bad));
  moved = (int *)(bad + (n ? n : 1));
  cgrid_status st = CGRID_SUCCESS;
  for (int i = 0; i < n && !st; i++) {
    struct cgrid_geometry_s *g = geoms[i];
    const size_t bytes = g->npts * g->dim * sizeof(double);
    cgrid_buf wrap = {0}, *out = x[i] == g->x ? &g->dx : &g->du;
    if (out == &g->du && bytes && cgrid_host_memory(m->ctx, x[i])) {
      st = b->buf_alloc_host(m->ctx, &wrap, bytes, x[i]);
      out = &wrap;
    }
    if (!st) st = accumulate(m, g, &g->dx0, out, &moved[i]);
    if (!st && moved[i]) st = b->buf_read(m->ctx, out, x[i]);
    if (wrap.p) b->buf_free(m->ctx, &wrap);
  }
  if (!st) st = cgrid_rows_deform(m, n, geoms, x, moved, bad); /* x0 + the rows' part */
  for (int i = 0; i < n && !st; i++) {
    struct cgrid_geometry_s *g = geoms[i];
    const size_t size = g->npts * g->dim;
    if (!moved[i]) { /* in no moving grid */
      memcpy(x[i], g->x0, size * sizeof(double));
      continue;
    }
    if (bad[i] == SIZE_MAX && cgrid_all_finite(x[i], size, &bad[i])) bad[i] = size;
    if (bad[i] < size)
      st = CGRID_ERR(CGRID_ERR_NOT_FINITE,
                     "the design vector moves point %zu of geometry '%s' to a NaN or infinite "
                     "coordinate (design values too large?)",
                     bad[i] / g->dim, g->name);
  }
  free(bad);
  return st;
}

cgrid_status cgrid_model_deform(cgrid_model m, const double *D, size_t ndv) {
  CGRID_CALL(check_built(m));
  CGRID_CALL(check_dv(m, D, ndv));
  cgrid_host_threads_pause(m->ctx); /* idle host OpenMP workers spin on the device's cores */
  CGRID_CALL(grid_fields(m, D, 1));
  double **x;
  CGRID_CALL(cgrid_calloc(m->ngeoms ? m->ngeoms : 1, sizeof *x, &x));
  for (int i = 0; i < m->ngeoms; i++) x[i] = m->geoms[i]->x;
  cgrid_status st = deform_to(m, m->ngeoms, m->geoms, x);
  free(x);
  return st;
}

/* Copy a grid's perturbation of the last deform to the host if it is not
 * there yet: deformation itself never needs it on the host. */
static cgrid_status fetch_field(struct cgrid_grid_s *g) {
  if (!g->field_stale) return CGRID_SUCCESS;
  if (g->lead && g->in_row) { /* a row's copy: the lead's field, turned */
    CGRID_CALL(fetch_field(g->lead));
    cgrid_row_copy_field(g);
    return CGRID_SUCCESS;
  }
  cgrid_context ctx = g->model->ctx;
  CGRID_CALL(read_field(ctx, g, g->field));
  g->field_stale = 0;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_grid_perturbation(cgrid_grid g, const double **field) {
  CGRID_CHECK(g && field, CGRID_ERR_INVALID_ARG, "grid or output is NULL");
  CGRID_CALL(check_built(g->model));
  CGRID_CALL(fetch_field(g));
  *field = g->field;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_grid_table(cgrid_grid g, const double **T, size_t *nnodes, int *ncol) {
  CGRID_CHECK(g && T, CGRID_ERR_INVALID_ARG, "grid or output is NULL");
  CGRID_CALL(check_built(g->model));
  CGRID_CHECK(!g->table_free, CGRID_ERR_STATE,
              "grid '%s' runs table-free (its table would exceed the memory cap): it has no table",
              g->name);
  CGRID_CHECK(!g->keep, CGRID_ERR_STATE,
              "grid '%s' keeps its table split over the MPI ranks (keep-columns mode, "
              "docs/mpi.md): no rank holds all of it",
              g->name);
  CGRID_CALL(cgrid_row_table(g, T)); /* a copy's: the lead's, turned */
  if (nnodes) *nnodes = g->nnodes;
  if (ncol) *ncol = g->ndp;
  return CGRID_SUCCESS;
}

/* ---- deformation into caller memory ------------------------------------ */
/* An address range of the arguments of cgrid_model_deform_into: who >= 0
 * out[who], -1 the design vector, else the coordinates of model geometry
 * (-2 - who) / 2, original where (-2 - who) is even. */
typedef struct {
  uintptr_t lo, hi;
  int who;
} span;

static int span_cmp(const void *a, const void *b) {
  const span *x = a, *y = b;
  return (x->lo > y->lo) - (x->lo < y->lo);
}

static int ptr_cmp(const void *a, const void *b) {
  uintptr_t x = (uintptr_t) * (void *const *)a, y = (uintptr_t) * (void *const *)b;
  return (x > y) - (x < y);
}

static void add_span(span *s, size_t *n, const void *p, size_t values, int who) {
  if (!values) return; /* an empty array overlaps nothing */
  s[*n] = (span){(uintptr_t)p, (uintptr_t)p + values * sizeof(double), who};
  (*n)++;
}

/* What an overlapping pair of spans is, for the message. */
static cgrid_status overlap_error(cgrid_model m, const cgrid_geometry *geoms, const span *a,
                                  const span *b) {
  if (a->who < 0) { /* the out first */
    const span *t = a;
    a = b;
    b = t;
  }
  if (b->who >= 0)
    return CGRID_ERR(CGRID_ERR_INVALID_ARG, "out[%d] and out[%d] (geometries '%s' and '%s') overlap",
                     a->who < b->who ? a->who : b->who, a->who < b->who ? b->who : a->who,
                     geoms[a->who < b->who ? a->who : b->who]->name,
                     geoms[a->who < b->who ? b->who : a->who]->name);
  if (b->who == -1)
    return CGRID_ERR(CGRID_ERR_INVALID_ARG, "out[%d] (geometry '%s') overlaps the design vector",
                     a->who, geoms[a->who]->name);
  int k = (-2 - b->who) / 2;
  return CGRID_ERR(CGRID_ERR_INVALID_ARG,
                   "out[%d] (geometry '%s') overlaps the model's %s coordinates of geometry '%s' "
                   "(the output must be the caller's own memory)",
                   a->who, geoms[a->who]->name, (-2 - b->who) % 2 ? "deformed" : "original",
                   m->geoms[k]->name);
}

/* The outputs of cgrid_model_deform_into: sizes, distinct geometries of m,
 * and no out that overlaps another, D or the model's coordinates. */
static cgrid_status check_outputs(cgrid_model m, const double *D, size_t ndv, int n,
                                  const cgrid_geometry *geoms, double *const *out,
                                  const size_t *nout) {
  CGRID_CHECK(n >= 0 && (n == 0 || (geoms && out && nout)), CGRID_ERR_INVALID_ARG,
              "geometries, output arrays or their sizes are NULL (or ngeom %d < 0)", n);
  for (int i = 0; i < n; i++) {
    const struct cgrid_geometry_s *g = geoms[i];
    CGRID_CHECK(g && g->model == m, CGRID_ERR_INVALID_ARG,
                "geometry %d is NULL or of another model", i);
    CGRID_CHECK(nout[i] == g->npts * g->dim, CGRID_ERR_INVALID_ARG,
                "out[%d] has %zu values; geometry '%s' needs %zu (npts*dim)", i, nout[i], g->name,
                g->npts * g->dim);
    CGRID_CHECK(out[i] || !nout[i], CGRID_ERR_INVALID_ARG, "out[%d] (geometry '%s') is NULL", i,
                g->name);
  }
  size_t ns = 0, cap = (size_t)n + 1 + 2 * (size_t)m->ngeoms;
  span *s;
  CGRID_CALL(cgrid_calloc(cap, sizeof *s + sizeof(void *), &s));
  const void **sorted = (const void **)(s + cap);
  if (n) memcpy(sorted, geoms, n * sizeof *sorted);
  qsort(sorted, n, sizeof *sorted, ptr_cmp);
  cgrid_status st = CGRID_SUCCESS;
  for (int i = 1; i < n && !st; i++)
    if (sorted[i] == sorted[i - 1])
      st = CGRID_ERR(CGRID_ERR_INVALID_ARG, "geometry '%s' is listed twice",
                     ((const struct cgrid_geometry_s *)sorted[i])->name);
  for (int i = 0; i < n; i++) add_span(s, &ns, out[i], nout[i], i);
  add_span(s, &ns, D, ndv, -1);
  for (int k = 0; k < m->ngeoms; k++) {
    const struct cgrid_geometry_s *g = m->geoms[k];
    add_span(s, &ns, g->x0, g->npts * g->dim, -2 - 2 * k);
    add_span(s, &ns, g->x, g->npts * g->dim, -3 - 2 * k);
  }
  qsort(s, ns, sizeof *s, span_cmp);
  /* every pair that overlaps: b after a in start order with b.lo < a.hi */
  for (size_t a = 0; a < ns && !st; a++)
    for (size_t b = a + 1; b < ns && s[b].lo < s[a].hi && !st; b++)
      if (s[a].who >= 0 || s[b].who >= 0) st = overlap_error(m, geoms, &s[a], &s[b]);
  free(s);
  return st;
}

cgrid_status cgrid_model_deform_into(cgrid_model m, const double *D, size_t ndv, int ngeom,
                                     const cgrid_geometry *geoms, double *const *out,
                                     const size_t *nout) {
  CGRID_CALL(check_built(m));
  CGRID_CALL(check_dv(m, D, ndv));
  CGRID_CALL(check_outputs(m, D, ndv, ngeom, geoms, out, nout));
  cgrid_host_threads_pause(m->ctx);
  /* the last deformation's perturbations to the host first: the fields
   * below overwrite the device's (as a JVP does) */
  for (int i = 0; i < m->ngrids; i++) CGRID_CALL(fetch_field(m->grids[i]));
  CGRID_CALL(grid_fields(m, D, 0));
  return deform_to(m, ngeom, geoms, out);
}

cgrid_status cgrid_model_jvp(cgrid_model m, cgrid_geometry geom, const double *v, size_t ndv,
                             double *out, size_t nout) {
  CGRID_CALL(check_built(m));
  CGRID_CALL(check_dv(m, v, ndv));
  CGRID_CHECK(geom && geom->model == m && out, CGRID_ERR_INVALID_ARG,
              "geometry or output is NULL or of another model");
  CGRID_CHECK(nout == geom->npts * geom->dim, CGRID_ERR_INVALID_ARG,
              "JVP output has %zu values; geometry '%s' needs %zu", nout, geom->name,
              geom->npts * geom->dim);
  const cgrid_backend *b = m->ctx->backend;
  cgrid_host_threads_pause(m->ctx);
  for (int i = 0; i < m->ngrids; i++) CGRID_CALL(fetch_field(m->grids[i])); /* JVP overwrites it */
  CGRID_CALL(grid_fields(m, v, 0));
  memset(out, 0, nout * sizeof(double));
  CGRID_CALL(b->buf_write(m->ctx, &geom->du, out));
  int moved;
  CGRID_CALL(accumulate(m, geom, &geom->du, &geom->du, &moved));
  if (moved) CGRID_CALL(b->buf_read(m->ctx, &geom->du, out)); /* else J v = 0 so far */
  cgrid_rows_add(m, geom, NULL, out);
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_vjp(cgrid_model m, int ngeom, const cgrid_geometry *geoms,
                             const double *const *u, double *out, size_t ndv) {
  CGRID_CALL(check_built(m));
  CGRID_CHECK(out && ndv == (size_t)m->ndv, CGRID_ERR_INVALID_ARG,
              "VJP output has %zu values; the model has %d design variables", ndv, m->ndv);
  CGRID_CHECK(ngeom >= 0 && (ngeom == 0 || (geoms && u)), CGRID_ERR_INVALID_ARG,
              "geometries or seeds are NULL");
  const cgrid_backend *b = m->ctx->backend;
  cgrid_host_threads_pause(m->ctx);
  memset(out, 0, ndv * sizeof(double));
  double *gcol, **gfree; /* table-free grids: W^T u of every geometry, summed on the host */
  CGRID_CALL(cgrid_calloc(m->ndp_total ? m->ndp_total : 1, sizeof(double), &gcol));
  cgrid_status st = cgrid_calloc(m->ngrids ? m->ngrids : 1, sizeof(double *), &gfree);
  for (int i = 0; i < ngeom && !st; i++) {
    struct cgrid_geometry_s *geom = geoms[i];
    if (!geom || geom->model != m || !u[i]) {
      st = CGRID_ERR(CGRID_ERR_INVALID_ARG, "geometry %d or its seed is NULL", i);
      break;
    }
    /* the seed: read in place where the device shares the host's memory,
     * else copied and checked in one pass */
    cgrid_buf wrap = {0}, *seed = &geom->du;
    size_t nu = geom->npts * geom->dim, bad = nu;
    if (nu && cgrid_host_readable(m->ctx, u[i])) {
      if (cgrid_all_finite(u[i], nu, &bad))
        st = b->buf_wrap_read(m->ctx, &wrap, nu * sizeof(double), u[i]);
      seed = &wrap;
    } else if (nu)
      st = b->buf_write_finite(m->ctx, &geom->du, u[i], &bad);
    if (!st && bad < nu)
      st = CGRID_ERR(CGRID_ERR_NOT_FINITE, "seed of geometry '%s' at point %zu is not finite",
                     geom->name, bad / geom->dim);
    for (int k = 0; k < m->nassoc && !st; k++) {
      cgrid_assoc *a = &m->assoc[k];
      struct cgrid_grid_s *g = a->g;
      if (a->geom != geom || !a->moves || !g->ndp || a->row >= 0) continue; /* rows below */
      st = b->interp_t(m->ctx, &a->ip, seed, &g->dgnode);
      if (!st && g->lead) { /* a copy's point set outside its row's stack */
        st = cgrid_row_copy_vjp(m, g, out);
        continue;
      }
      if (!st && (g->table_free || g->keep)) { /* summed over geometries first */
        int gi = 0;
        while (m->grids[gi] != g) gi++;
        size_t n = g->nnodes * g->dim;
        if (!gfree[gi]) st = cgrid_calloc(n, sizeof(double), &gfree[gi]);
        if (!st) st = b->buf_read(m->ctx, &g->dgnode, g->tf_u);
        for (size_t q = 0; q < n && !st; q++) gfree[gi][q] += g->tf_u[q];
        continue;
      }
      if (!st)
        st = b->field_t(m->ctx, g->nnodes, g->ndp, g->dim, &g->dtable, &g->dgnode, &g->dgpart,
                        &g->dgcol);
      if (!st) st = b->buf_read(m->ctx, &g->dgcol, gcol);
      if (!st) cgrid_link_transpose(m, g->dv0, g->ndp, gcol, out);
    }
    if (!st) st = cgrid_ffd_vjp(m, geom, out, seed);
    if (wrap.p) b->buf_free(m->ctx, &wrap); /* the queue has finished: results were read */
  }
  if (!st) st = cgrid_rows_vjp(m, ngeom, geoms, u, out); /* one interp_t per row */
  for (int gi = 0; gi < m->ngrids && !st; gi++) { /* one adjoint solve per table-free grid */
    struct cgrid_grid_s *g = m->grids[gi];
    /* keep-columns: a collective on every rank */
    if (!gfree[gi] && !g->keep) continue;
    memset(gcol, 0, g->ndp * sizeof(double));
    st = g->keep ? cgrid_par_cols_vjp(m, st, g, gfree[gi], gcol) : vjp_free(m, g, gfree[gi], gcol);
    if (!st) cgrid_link_transpose(m, g->dv0, g->ndp, gcol, out);
  }
  for (int gi = 0; gi < m->ngrids && gfree; gi++) free(gfree[gi]);
  free(gfree);
  free(gcol);
  return cgrid_par_sum(m, st, out, ndv); /* with MPI: the ranks' parts in rank order */
}

cgrid_status cgrid_model_table_counts(cgrid_model m, int *solved, int *loaded, int *shared) {
  CGRID_CALL(check_built(m));
  if (solved) *solved = m->tables_solved;
  if (loaded) *loaded = m->tables_loaded;
  if (shared) *shared = m->tables_shared;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_location_report(cgrid_model m, cgrid_grid g, cgrid_geometry geom,
                                         cgrid_location_report *r) {
  CGRID_CALL(check_prepared(m));
  CGRID_CHECK(g && geom && r, CGRID_ERR_INVALID_ARG, "NULL argument");
  for (int i = 0; i < m->nassoc; i++)
    if (m->assoc[i].g == g && m->assoc[i].geom == geom) {
      *r = m->assoc[i].report;
      return CGRID_SUCCESS;
    }
  return CGRID_ERR(CGRID_ERR_NOT_FOUND, "geometry '%s' is not associated with grid '%s'",
                   geom->name, g->name);
}

cgrid_status cgrid_grid_quality(cgrid_grid g, double *min_ratio, size_t *worst) {
  CGRID_CHECK(g && min_ratio, CGRID_ERR_INVALID_ARG, "grid or output is NULL");
  int nc[3];
  size_t ncell = cgrid_grid_ncells(g, nc), wc = 0;
  double best = INFINITY;
  for (size_t c = 0; c < ncell; c++) {
    double cx[24], x[3], J[9], lo = INFINITY, hi = 0;
    cgrid_cell_coords(g, c, cx);
    for (int k = 0; k < (1 << g->dim); k++) {
      double xi[3] = {(double)(k & 1), (double)((k >> 1) & 1), (double)((k >> 2) & 1)};
      cgrid_cell_map(g->dim, cx, xi, x, J);
      double d = fabs(cgrid_det(g->dim, J));
      lo = fmin(lo, d);
      hi = fmax(hi, d);
    }
    double r = hi > 0 ? lo / hi : 0;
    if (r < best) {
      best = r;
      wc = c;
    }
  }
  *min_ratio = best;
  if (worst) *worst = wc;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_read_dv(cgrid_model m, const char *path, double *D, size_t ndv) {
  CGRID_CALL(check_prepared(m));
  CGRID_CHECK(path && D && ndv == (size_t)m->ndv, CGRID_ERR_INVALID_ARG,
              "design vector output has %zu values; the model has %d", ndv, m->ndv);
  cgrid_lines r; /* bounded lines without NUL bytes */
  CGRID_CALL(cgrid_lines_open(&r, path));
  char *line, *seen = NULL;
  size_t count = 0;
  long lineno = 0;
  int named = -1; /* -1 unknown yet, 0 plain values, 1 "name value" */
  cgrid_status st = cgrid_calloc(ndv ? ndv : 1, 1, &seen);
  while (!st && cgrid_lines_next(&r)) {
    lineno = r.lineno;
    line = r.line;
    char *h = strchr(line, '#');
    if (h) *h = '\0';
    char *tok = strtok(line, " \t\r\n,"), *tok2 = tok ? strtok(NULL, " \t\r\n,") : NULL;
    if (!tok) continue;
    char *extra = tok2 ? strtok(NULL, " \t\r\n,") : NULL;
    int is_named = tok2 != NULL;
    if (named < 0) named = is_named;
    if (extra || named != is_named) {
      st = CGRID_ERR(CGRID_ERR_PARSE, "%s:%ld: expected %s, like the first value line", path,
                     lineno, named ? "'name value'" : "one value");
      break;
    }
    const char *num = named ? tok2 : tok;
    char *end;
    double v = strtod(num, &end);
    if (end == num || *end) {
      st = CGRID_ERR(CGRID_ERR_PARSE, "%s:%ld: expected a number, got '%s'", path, lineno, num);
      break;
    }
    if (!isfinite(v)) {
      st = CGRID_ERR(CGRID_ERR_NOT_FINITE, "%s:%ld: design value is %s", path, lineno, num);
      break;
    }
    size_t k = count;
    if (named) {
      int kk;
      if (cgrid_model_find_dv(m, tok, &kk) != CGRID_SUCCESS) {
        st = CGRID_ERR(CGRID_ERR_NOT_FOUND,
                       "%s:%ld: unknown design variable '%s' (the model "
                       "has %d, e.g. '%s')",
                       path, lineno, tok, m->ndv, m->ndv ? m->dv_names[0] : "none");
        break;
      }
      k = (size_t)kk;
      if (seen[k]) {
        st = CGRID_ERR(CGRID_ERR_PARSE, "%s:%ld: design variable '%s' is given twice", path, lineno,
                       tok);
        break;
      }
    } else if (k >= ndv) {
      st = CGRID_ERR(CGRID_ERR_PARSE, "%s:%ld: more than the model's %zu design values", path,
                     lineno, ndv);
      break;
    }
    D[k] = v;
    seen[k] = 1;
    count++;
  }
  if (!st) st = cgrid_lines_end(&r);
  if (!st && count != ndv) {
    size_t miss = 0;
    while (miss < ndv && seen[miss]) miss++;
    st = CGRID_ERR(CGRID_ERR_PARSE, "%s: %zu design values given; the model has %zu%s%s", path,
                   count, ndv, named == 1 && miss < ndv ? "; missing e.g. " : "",
                   named == 1 && miss < ndv ? m->dv_names[miss] : "");
  }
  free(seen);
  cgrid_lines_close(&r);
  return st;
}

cgrid_status cgrid_model_unmoved_points(cgrid_model m, cgrid_geometry geom, size_t *n) {
  CGRID_CALL(check_prepared(m));
  CGRID_CHECK(geom && n, CGRID_ERR_INVALID_ARG, "geometry or output is NULL");
  size_t count = 0;
  for (size_t p = 0; p < geom->npts; p++) {
    int moved = 0;
    for (int i = 0; i < m->nassoc && !moved; i++)
      moved = m->assoc[i].geom == geom && m->assoc[i].moves && m->assoc[i].cell[p] >= 0;
    for (int i = 0; i < m->nffd_assoc && !moved; i++)
      moved = m->ffd_assoc[i].geom == geom && m->ffd_assoc[i].in[p];
    count += !moved;
  }
  *n = count;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_geometry_held(cgrid_model m, cgrid_geometry geom, int *held) {
  CGRID_CALL(check_prepared(m));
  CGRID_CHECK(geom && held, CGRID_ERR_INVALID_ARG, "geometry or output is NULL");
  int any = 0, moving = 0; /* an optional pair dropped at prepare was meant to move */
  for (int i = 0; i < m->nassoc; i++)
    if (m->assoc[i].geom == geom) {
      any = 1;
      moving |= m->assoc[i].moves || m->assoc[i].optional;
    }
  for (int i = 0; i < m->nffd_assoc; i++) moving |= m->ffd_assoc[i].geom == geom;
  *held = any && !moving;
  return CGRID_SUCCESS;
}
