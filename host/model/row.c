/* Rows of control grids (docs/rows.md): grids that are rigid motions
 * x = R x_lead + t of an earlier grid with the same set-up share its table
 * (the table of a copy is the lead's with every displacement vector turned
 * by R), and the points of a row's associations are stacked so that each
 * deformation, JVP and VJP is one interpolation launch per row. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "model_impl.h"

#define ROW_TOL 1e-12    /* relative: nodes to the grid diagonal, directions to 1 */
#define ROW_PAR_MIN 2048 /* points of a geometry worth the host threads */

/* ---- small linear algebra (R row-major 3x3, 2-D grids use the top-left) */
static void rot_apply(const double *R, const double *x, double *y) {
  for (int r = 0; r < 3; r++) y[r] = R[3 * r] * x[0] + R[3 * r + 1] * x[1] + R[3 * r + 2] * x[2];
}

static void rot_apply_t(const double *R, const double *x, double *y) {
  for (int r = 0; r < 3; r++) y[r] = R[r] * x[0] + R[3 + r] * x[1] + R[6 + r] * x[2];
}

static void vec_of(const double *x, int dim, double *v) {
  v[0] = x[0];
  v[1] = x[1];
  v[2] = dim == 3 ? x[2] : 0;
}

/* R proper rotation (orthonormal, det +1, and about z in 2-D) to 1e-12. */
static int is_rotation(const double *R, int dim) {
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      double d = 0;
      for (int k = 0; k < 3; k++) d += R[3 * k + i] * R[3 * k + j];
      if (fabs(d - (i == j)) > ROW_TOL) return 0;
    }
  double det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) +
               R[2] * (R[3] * R[7] - R[4] * R[6]);
  if (fabs(det - 1) > ROW_TOL) return 0;
  return dim == 3 || (fabs(R[2]) + fabs(R[5]) + fabs(R[6]) + fabs(R[7]) <= ROW_TOL);
}

static cgrid_status copy_list(const double *src, int n, double **dst) {
  *dst = NULL;
  if (!n) return CGRID_SUCCESS;
  CGRID_CALL(cgrid_calloc(n, sizeof(double), dst));
  memcpy(*dst, src, n * sizeof(double));
  return CGRID_SUCCESS;
}

static void move_alg(const double *R, const double *t, const cgrid_algebraic_dv *a,
                     cgrid_algebraic_dv *b) {
  *b = *a;
  rot_apply(R, a->v, b->v);
  rot_apply(R, a->c, b->c);
  rot_apply(R, a->s, b->s);
  double st = 0;
  for (int c = 0; c < 3; c++) {
    b->c[c] += t[c];
    st += b->s[c] * t[c];
  }
  b->s0 = a->s0 + st; /* s'.x' = s.x + s'.t */
  b->s1 = a->s1 + st;
}

/* The motion from the first source, composed: x_c = R (Rs x_s + ts) + t
 * (Rs NULL: the source is the first, Rs = I and ts = 0, and the product is
 * R and t to the bit). */
static void compose(const double *R, const double *t, const double *Rs, const double *ts,
                    double *Rc, double *tc) {
  const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, z[3] = {0, 0, 0};
  if (!Rs) {
    Rs = I;
    ts = z;
  }
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++)
      Rc[3 * i + j] = R[3 * i] * Rs[j] + R[3 * i + 1] * Rs[3 + j] + R[3 * i + 2] * Rs[6 + j];
    tc[i] = R[3 * i] * ts[0] + R[3 * i + 1] * ts[1] + R[3 * i + 2] * ts[2] + t[i];
  }
}

cgrid_status cgrid_grid_copy(cgrid_grid g, const char *name, const double *R, const double *t,
                             cgrid_grid *out) {
  CGRID_CHECK(g && R && t && out, CGRID_ERR_INVALID_ARG, "grid, motion or output is NULL");
  *out = NULL;
  CGRID_CHECK(is_rotation(R, g->dim), CGRID_ERR_INVALID_ARG,
              "copy '%s' of control grid '%s': R is not a proper rotation%s", name ? name : "",
              g->name, g->dim == 2 ? " about z" : "");
  const int dim = g->dim;
  struct cgrid_grid_s *c;
  CGRID_CALL(cgrid_model_add_grid(g->model, name, dim, g->n, &c));
  for (size_t q = 0; q < g->nnodes; q++) {
    double x[3], y[3];
    vec_of(g->x + q * dim, dim, x);
    rot_apply(R, x, y);
    for (int d = 0; d < dim; d++) c->x[q * dim + d] = y[d] + t[d];
  }
  c->weight = g->weight;
  c->has_opts = g->has_opts;
  c->opts = g->opts;
  memcpy(c->periodic, g->periodic, sizeof c->periodic);
  memcpy(c->face, g->face, sizeof c->face);
  memcpy(c->dir, g->dir, sizeof c->dir);
  memcpy(c->dirgeom, g->dirgeom, sizeof c->dirgeom);
  memcpy(c->smooth, g->smooth, sizeof c->smooth);
  for (int f = 0; f < 6; f++) rot_apply(R, g->dirvec[f], c->dirvec[f]);
  for (int f = 0; f < 6; f++) {
    c->nst_face[f] = g->nst_face[f];
    CGRID_CALL(copy_list(g->st_face[f], g->nst_face[f], &c->st_face[f]));
  }
  for (int a = 0; a < 3; a++) {
    c->nst_axis[a] = g->nst_axis[a];
    CGRID_CALL(copy_list(g->st_axis[a], g->nst_axis[a], &c->st_axis[a]));
  }
  for (int k = 0; k < g->nalg; k++) {
    cgrid_algebraic_dv a;
    move_alg(R, t, &g->alg[k], &a);
    CGRID_CALL(cgrid_grid_add_algebraic_dv(c, g->alg_name[k], &a));
  }
  for (int k = 0; k < g->nint; k++) {
    double d[3];
    rot_apply(R, g->int_dir[k], d);
    size_t e0 = g->int_ptr[k];
    CGRID_CALL(cgrid_grid_add_interior_dv(c, g->int_name[k], g->int_ptr[k + 1] - e0,
                                          g->int_nodes + e0, d));
  }
  c->copy_src = (struct cgrid_grid_s *)(g->copy_src ? g->copy_src : g);
  compose(R, t, g->copy_src ? g->copy_R : NULL, g->copy_t, c->copy_R, c->copy_t);
  *out = c;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_geometry_copy(cgrid_geometry geom, const char *name, const double *R,
                                 const double *t, cgrid_geometry *out) {
  CGRID_CHECK(geom && R && t && out, CGRID_ERR_INVALID_ARG, "geometry, motion or output is NULL");
  *out = NULL;
  CGRID_CHECK(!geom->model->prepared, CGRID_ERR_STATE,
              "model is built; copy geometries before building");
  CGRID_CHECK(is_rotation(R, geom->dim), CGRID_ERR_INVALID_ARG,
              "copy '%s' of geometry '%s': R is not a proper rotation", name ? name : "",
              geom->name);
  const int dim = geom->dim;
  double *x;
  CGRID_CALL(cgrid_calloc(geom->npts * dim, sizeof(double), &x));
  for (size_t p = 0; p < geom->npts; p++) {
    double a[3], b[3];
    vec_of(geom->x0 + p * dim, dim, a);
    rot_apply(R, a, b);
    for (int d = 0; d < dim; d++) x[p * dim + d] = b[d] + t[d];
  }
  cgrid_status st =
      cgrid_geometry_new(geom->model, name, dim, geom->npts, x, geom->npts * dim, out);
  free(x);
  CGRID_CALL(st);
  if (geom->conn) CGRID_CALL(cgrid_geometry_set_cells(*out, geom->nper, geom->ncells, geom->conn));
  (*out)->copy_src = geom->copy_src ? geom->copy_src : geom; /* row_locate.c */
  compose(R, t, geom->copy_src ? geom->copy_R : NULL, geom->copy_t, (*out)->copy_R,
          (*out)->copy_t);
  return CGRID_SUCCESS;
}

int cgrid_copies_apart(const struct cgrid_grid_s *g, const struct cgrid_geometry_s *geom) {
  return g->copy_set > 0 && g->copy_set == geom->copy_set && g->copy_k != geom->copy_k;
}

/* ---- finding rows ------------------------------------------------------ */

/* Everything but the node positions and directions that the table depends
 * on: the same solve operator and the same boundary-data pattern. */
static int same_setup(const struct cgrid_grid_s *a, const struct cgrid_grid_s *b) {
  if (a->dim != b->dim || memcmp(a->n, b->n, sizeof a->n) || a->weight != b->weight ||
      a->table_free || b->table_free)
    return 0;
  for (int d = 0; d < 3; d++)
    if (a->periodic[d] || b->periodic[d]) return 0; /* stacking needs cell-base corners */
  const cgrid_solve_opts *oa = cgrid_grid_opts(a), *ob = cgrid_grid_opts(b);
  if (oa->solver != ob->solver || oa->max_iters != ob->max_iters || oa->rtol != ob->rtol ||
      oa->omega != ob->omega || oa->mg_pre != ob->mg_pre || oa->mg_post != ob->mg_post ||
      cgrid_mg_omega(oa) != cgrid_mg_omega(ob) || oa->mg_f32 != ob->mg_f32 ||
      oa->check_every != ob->check_every)
    return 0;
  if (memcmp(a->face, b->face, sizeof a->face) || memcmp(a->dir, b->dir, sizeof a->dir) ||
      memcmp(a->smooth, b->smooth, sizeof a->smooth))
    return 0;
  for (int f = 0; f < 6; f++)
    if (a->nst_face[f] != b->nst_face[f] ||
        (a->nst_face[f] && memcmp(a->st_face[f], b->st_face[f], a->nst_face[f] * sizeof(double))))
      return 0;
  for (int x = 0; x < 3; x++)
    if (a->nst_axis[x] != b->nst_axis[x] ||
        (a->nst_axis[x] && memcmp(a->st_axis[x], b->st_axis[x], a->nst_axis[x] * sizeof(double))))
      return 0;
  if (a->ndp != b->ndp || a->nalg != b->nalg || a->nint != b->nint) return 0;
  for (int p = 0; p < a->ndp; p++)
    if (memcmp(a->dp[p].s, b->dp[p].s, sizeof a->dp[p].s) || a->dp[p].face != b->dp[p].face ||
        memcmp(a->dp[p].st, b->dp[p].st, sizeof a->dp[p].st))
      return 0;
  for (int k = 0; k < a->nalg; k++)
    if (a->alg[k].kind != b->alg[k].kind) return 0;
  if (a->nint && (memcmp(a->int_ptr, b->int_ptr, (a->nint + 1) * sizeof *a->int_ptr) ||
                  memcmp(a->int_nodes, b->int_nodes, a->int_ptr[a->nint] * sizeof *a->int_nodes)))
    return 0;
  if (memcmp(a->dirichlet, b->dirichlet, a->nnodes)) return 0; /* fixed points included */
  if (!a->imask != !b->imask || (a->imask && memcmp(a->imask, b->imask, a->nnodes))) return 0;
  return 1;
}

static double norm3(const double *v) {
  return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

int cgrid_grid_node_frame(const struct cgrid_grid_s *g, double *F) {
  const int dim = g->dim;
  double o[3], a[3], b[3], e1[3], e2[3], e3[3];
  vec_of(g->x, dim, o);
  vec_of(g->x + (size_t)(g->n[0] - 1) * dim, dim, a);
  vec_of(g->x + (size_t)g->n[0] * (g->n[1] - 1) * dim, dim, b);
  for (int c = 0; c < 3; c++) {
    e1[c] = a[c] - o[c];
    e2[c] = b[c] - o[c];
  }
  double n1 = norm3(e1);
  if (!(n1 > 0)) return 0;
  for (int c = 0; c < 3; c++) e1[c] /= n1;
  if (dim == 2) {
    e2[0] = -e1[1];
    e2[1] = e1[0];
    e2[2] = 0;
  } else {
    double d = e1[0] * e2[0] + e1[1] * e2[1] + e1[2] * e2[2];
    for (int c = 0; c < 3; c++) e2[c] -= d * e1[c];
    double n2 = norm3(e2);
    if (!(n2 > 1e-6 * norm3(b) + 0 && n2 > 0)) return 0;
    for (int c = 0; c < 3; c++) e2[c] /= n2;
  }
  e3[0] = e1[1] * e2[2] - e1[2] * e2[1];
  e3[1] = e1[2] * e2[0] - e1[0] * e2[2];
  e3[2] = e1[0] * e2[1] - e1[1] * e2[0];
  for (int r = 0; r < 3; r++) {
    F[3 * r] = e1[r];
    F[3 * r + 1] = e2[r];
    F[3 * r + 2] = e3[r];
  }
  return 1;
}

/* The motion b = R a + t: from the copies' construction where both come
 * from one source, else from the nodes' frames. */
static int motion(const struct cgrid_grid_s *a, const struct cgrid_grid_s *b, double *R,
                  double *t) {
  const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, z[3] = {0, 0, 0};
  const struct cgrid_grid_s *sa = a->copy_src ? a->copy_src : a,
                            *sb = b->copy_src ? b->copy_src : b;
  if (sa == sb) { /* x_b = Rb Ra^T (x_a - ta) + tb */
    const double *Ra = a->copy_src ? a->copy_R : I, *Rb = b->copy_src ? b->copy_R : I;
    const double *ta = a->copy_src ? a->copy_t : z, *tb = b->copy_src ? b->copy_t : z;
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++)
        R[3 * i + j] =
            Rb[3 * i] * Ra[3 * j] + Rb[3 * i + 1] * Ra[3 * j + 1] + Rb[3 * i + 2] * Ra[3 * j + 2];
    double rt[3];
    rot_apply(R, ta, rt);
    for (int c = 0; c < 3; c++) t[c] = tb[c] - rt[c];
    return 1;
  }
  double Fa[9], Fb[9];
  if (!cgrid_grid_node_frame(a, Fa) || !cgrid_grid_node_frame(b, Fb)) return 0;
  for (int i = 0; i < 3; i++) /* R = Fb Fa^T */
    for (int j = 0; j < 3; j++)
      R[3 * i + j] =
          Fb[3 * i] * Fa[3 * j] + Fb[3 * i + 1] * Fa[3 * j + 1] + Fb[3 * i + 2] * Fa[3 * j + 2];
  double xa[3], xb[3], rx[3];
  vec_of(a->x, a->dim, xa);
  vec_of(b->x, b->dim, xb);
  rot_apply(R, xa, rx);
  for (int c = 0; c < 3; c++) t[c] = xb[c] - rx[c];
  return 1;
}

static double diagonal(const struct cgrid_grid_s *g) {
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, s = 0;
  for (size_t q = 0; q < g->nnodes; q++)
    for (int d = 0; d < g->dim; d++) {
      lo[d] = fmin(lo[d], g->x[q * g->dim + d]);
      hi[d] = fmax(hi[d], g->x[q * g->dim + d]);
    }
  for (int d = 0; d < g->dim; d++) s += (hi[d] - lo[d]) * (hi[d] - lo[d]);
  return sqrt(s);
}

static int close_vec(const double *R, const double *a, const double *b, double tol) {
  double ra[3];
  rot_apply(R, a, ra);
  for (int c = 0; c < 3; c++)
    if (fabs(ra[c] - b[c]) > tol) return 0;
  return 1;
}

/* What same_under reads of a candidate lead, made once for all the grids
 * compared with it: its diagonal and its design directions (face by face,
 * node by node in loop order); ok 0 when a direction has no value. */
typedef struct {
  const struct cgrid_grid_s *g;
  double diag, *dir;
  int ok;
} lead_terms;

/* calls fn(user, f, ijk, k) for every node of every design face of g, k
 * counting them in that order; stops at the first nonzero return */
static int each_face_node(const struct cgrid_grid_s *g, int (*fn)(void *, int, const int *, size_t),
                          void *user) {
  size_t k = 0;
  for (int f = 0; f < 2 * g->dim; f++) {
    if (g->face[f] != CGRID_FACE_DESIGN) continue;
    int ax = f / 2, ijk[3] = {0, 0, 0}, lo[3] = {0, 0, 0}, hi[3];
    for (int d = 0; d < 3; d++) hi[d] = g->n[d] - 1;
    lo[ax] = hi[ax] = (f % 2) ? g->n[ax] - 1 : 0;
    for (ijk[2] = lo[2]; ijk[2] <= hi[2]; ijk[2]++)
      for (ijk[1] = lo[1]; ijk[1] <= hi[1]; ijk[1]++)
        for (ijk[0] = lo[0]; ijk[0] <= hi[0]; ijk[0]++)
          if (fn(user, f, ijk, k++)) return 1;
  }
  return 0;
}

static int count_node(void *user, int f, const int *ijk, size_t k) {
  (void)f;
  (void)ijk;
  *(size_t *)user = k + 1;
  return 0;
}

static int lead_dir(void *user, int f, const int *ijk, size_t k) {
  lead_terms *lt = user;
  double *d = lt->dir + 3 * k;
  d[0] = d[1] = d[2] = 0;
  if (cgrid_design_direction(lt->g, f, ijk, d)) {
    cgrid_error_clear();
    lt->ok = 0;
    return 1;
  }
  return 0;
}

static cgrid_status lead_terms_of(const struct cgrid_grid_s *g, lead_terms *lt) {
  free(lt->dir);
  lt->dir = NULL;
  lt->g = g;
  lt->diag = diagonal(g);
  lt->ok = 1;
  size_t n = 0;
  each_face_node(g, count_node, &n);
  CGRID_CALL(cgrid_calloc(3 * n + 1, sizeof(double), &lt->dir));
  each_face_node(g, lead_dir, lt);
  return CGRID_SUCCESS;
}

typedef struct {
  const lead_terms *lt;
  const struct cgrid_grid_s *b;
  const double *R;
} dir_check;

static int copy_dir_differs(void *user, int f, const int *ijk, size_t k) {
  const dir_check *c = user;
  double db[3] = {0, 0, 0};
  if (cgrid_design_direction(c->b, f, ijk, db)) {
    cgrid_error_clear();
    return 1;
  }
  return !close_vec(c->R, c->lt->dir + 3 * k, db, ROW_TOL);
}

/* b = R a + t to ROW_TOL (a = lt->g): every node, every design face's
 * direction at every node, the algebraic and interior variables' vectors.
 * Then b's boundary data is R times a's, and so is its table. */
static int same_under(const lead_terms *lt, const struct cgrid_grid_s *b, const double *R,
                      const double *t) {
  const struct cgrid_grid_s *a = lt->g;
  if (!lt->ok || !is_rotation(R, a->dim)) return 0;
  const int dim = a->dim;
  const double tol = ROW_TOL * lt->diag;
  for (size_t q = 0; q < a->nnodes; q++) {
    double xa[3], xb[3], ra[3];
    vec_of(a->x + q * dim, dim, xa);
    vec_of(b->x + q * dim, dim, xb);
    rot_apply(R, xa, ra);
    for (int c = 0; c < 3; c++)
      if (fabs(ra[c] + t[c] - xb[c]) > tol) return 0;
  }
  dir_check dc = {lt, b, R};
  if (each_face_node(a, copy_dir_differs, &dc)) return 0;
  for (int k = 0; k < a->nalg; k++) {
    cgrid_algebraic_dv m;
    move_alg(R, t, &a->alg[k], &m);
    const cgrid_algebraic_dv *o = &b->alg[k];
    for (int c = 0; c < 3; c++)
      if (fabs(m.v[c] - o->v[c]) > ROW_TOL || fabs(m.s[c] - o->s[c]) > ROW_TOL ||
          fabs(m.c[c] - o->c[c]) > tol)
        return 0;
    if (fabs(m.s0 - o->s0) > tol || fabs(m.s1 - o->s1) > tol) return 0;
  }
  for (int k = 0; k < a->nint; k++)
    if (!close_vec(R, a->int_dir[k], b->int_dir[k], ROW_TOL)) return 0;
  return 1;
}

cgrid_status cgrid_rows_find(struct cgrid_model_s *m) {
  const char *e = getenv("CGRID_ROWS"); /* 0: every grid its own table (benchmarks, tests) */
  const int rows_off = e && !strcmp(e, "0");
  lead_terms lt = {NULL, 0, NULL, 0}; /* the last candidate lead's (most copies: one lead) */
  cgrid_status st = CGRID_SUCCESS;
  for (int i = 0; i < m->ngrids && !st; i++) {
    struct cgrid_grid_s *g = m->grids[i];
    g->lead = NULL;
    if (!g->ndp || rows_off) continue;
    for (int j = 0; j < i && !g->lead && !st; j++) {
      struct cgrid_grid_s *l = m->grids[j];
      double R[9], t[3];
      if (l->lead || !same_setup(l, g) || !motion(l, g, R, t)) continue;
      if (lt.g != l && (st = lead_terms_of(l, &lt))) break;
      if (!same_under(&lt, g, R, t)) continue;
      g->lead = l;
      memcpy(g->R, R, sizeof R);
      memcpy(g->t, t, sizeof t);
      cgrid_debug("grid %s: a rigid copy of grid %s, its table shared", g->name, l->name);
    }
  }
  free(lt.dir);
  return st;
}

cgrid_status cgrid_grid_table_source(cgrid_grid g, cgrid_grid *source) {
  CGRID_CHECK(g && source, CGRID_ERR_INVALID_ARG, "grid or output is NULL");
  struct cgrid_model_s *m = g->model;
  CGRID_CHECK(m->prepared, CGRID_ERR_STATE,
              "model is not prepared (call cgrid_model_prepare or cgrid_model_build first)");
  if (!m->built && !m->rows_known) { /* the rows the build will find */
    for (int i = 0; i < m->ngrids; i++) CGRID_CALL(cgrid_grid_table_free(m->grids[i],
                                                                         &m->grids[i]->table_free));
    CGRID_CALL(cgrid_rows_find(m));
    m->rows_known = 1;
  }
  *source = g->lead ? g->lead : g;
  return CGRID_SUCCESS;
}

/* ---- a copy's data ------------------------------------------------------ */
cgrid_status cgrid_row_copy_buffers(struct cgrid_model_s *m, struct cgrid_grid_s *g) {
  const cgrid_backend *b = m->ctx->backend;
  CGRID_CALL(cgrid_calloc(g->nnodes * g->dim, sizeof(double), &g->field));
  CGRID_CALL(b->buf_alloc(m->ctx, &g->dfield,
                          g->nnodes * cgrid_field_stride(g->dim) * sizeof(double), NULL));
  CGRID_CALL(b->buf_alloc(m->ctx, &g->dgnode, g->nnodes * g->dim * sizeof(double), NULL));
  m->tables_shared++;
  return CGRID_SUCCESS;
}

/* T_copy[node][p] = R T_lead[node][p]: the table maps a design point to a
 * displacement vector per node, and the copy's vectors are the lead's
 * turned (docs/rows.md). */
cgrid_status cgrid_row_table(struct cgrid_grid_s *g, const double **T) {
  if (g->lead && !g->table) {
    const struct cgrid_grid_s *l = g->lead;
    const int dim = g->dim;
    const size_t nv = g->nnodes * (size_t)g->ndp;
    CGRID_CALL(cgrid_calloc(nv * dim, sizeof(double), &g->table));
    for (size_t q = 0; q < nv; q++) {
      double a[3], r[3];
      vec_of(l->table + q * dim, dim, a);
      rot_apply(g->R, a, r);
      memcpy(g->table + q * dim, r, dim * sizeof(double));
    }
  }
  *T = g->table;
  return CGRID_SUCCESS;
}

/* ---- the stacked rows --------------------------------------------------- */
static int row_of(const struct cgrid_model_s *m, const struct cgrid_grid_s *g, int *k) {
  for (int r = 0; r < m->nrows; r++)
    for (int i = 0; i < m->rows[r].n; i++)
      if (m->rows[r].g[i] == g) {
        *k = i;
        return r;
      }
  return -1;
}

static int same_links(const struct cgrid_model_s *m, const struct cgrid_grid_s *l,
                      const struct cgrid_grid_s *g) {
  for (int p = 0; p < l->ndp; p++) {
    size_t a = m->lptr[l->dv0 + p], b = m->lptr[g->dv0 + p], n = m->lptr[l->dv0 + p + 1] - a;
    if (m->lptr[g->dv0 + p + 1] - b != n) return 0;
    for (size_t e = 0; e < n; e++)
      if (m->lk[a + e] != m->lk[b + e] || m->ls[a + e] != m->ls[b + e]) return 0;
  }
  return 1;
}

/* Corner nodes and trilinear weights of an association's points, nk a
 * point (corner -1: outside); a copy that took its location from another
 * association of the row (row_locate.c) has that one's, so they are made
 * once per located association, not once per copy. */
typedef struct {
  int32_t *corner;
  double *w;
} cell_terms;

static cgrid_status terms_of(const struct cgrid_model_s *m, int i, cell_terms *t) {
  const cgrid_assoc *a = &m->assoc[i];
  const int dim = a->g->dim, nk = 1 << dim;
  const size_t np = a->geom->npts;
  CGRID_CALL(cgrid_calloc(np * nk + 1, sizeof(int32_t), &t->corner));
  CGRID_CALL(cgrid_calloc(np * nk + 1, sizeof(double), &t->w));
  for (size_t p = 0; p < np; p++) {
    size_t corner[8];
    if (a->cell[p] < 0) {
      t->corner[p * nk] = -1;
      continue;
    }
    cgrid_grid_cell_corners(a->g, (size_t)a->cell[p], corner);
    for (int c = 0; c < nk; c++) t->corner[p * nk + c] = (int32_t)corner[c];
    cgrid_cell_weights(dim, a->xi + p * dim, t->w + p * nk);
  }
  return CGRID_SUCCESS;
}

static void terms_free(cell_terms *t, int n) {
  for (int i = 0; t && i < n; i++) {
    free(t[i].corner);
    free(t[i].w);
  }
  free(t);
}

/* The association whose cell terms association i uses: the one it took
 * its location from when that one is in the same row. */
static int term_src(const struct cgrid_model_s *m, int i) {
  const cgrid_assoc *a = &m->assoc[i];
  return a->loc_src >= 0 && m->assoc[a->loc_src].row == a->row ? a->loc_src : i;
}

/* The cell terms of row r's associations, once per location. */
static cgrid_status row_terms(const struct cgrid_model_s *m, const cgrid_row *row,
                              cell_terms **terms) {
  cgrid_status st = cgrid_calloc(m->nassoc, sizeof **terms, terms);
  for (int i = 0; i < m->nassoc && !st; i++) {
    const int j = term_src(m, i);
    if (m->assoc[i].row == row - m->rows && !(*terms)[j].corner) st = terms_of(m, j, &(*terms)[j]);
  }
  return st;
}

/* The stacked interpolation of row r: slot s of association a (in model
 * order) is its point s - slot0; cell = its first corner node, plus
 * k nnodes (copy k's block of the stacked field) with own variables. The
 * transpose's node -> (slot, weight) lists and buffers come with the
 * row's first VJP (row_transpose): a row that is only deformed never
 * makes them (for 36 blades, 9 MB of lists and 9 MB of buffers). */
static cgrid_status row_interp(struct cgrid_model_s *m, cgrid_row *row) {
  const cgrid_backend *b = m->ctx->backend;
  const struct cgrid_grid_s *l = row->g[0];
  const int dim = l->dim, nk = 1 << dim;
  /* shared: every copy reads the lead's field (its displacement turned per
   * point afterwards); own: copy k's field at nodes k*nn.. */
  const size_t nn = l->nnodes, nt = row->shared ? nn : nn * row->n, ns = row->nslots;
  const size_t nall = nn * row->n;
  CGRID_CHECK(ns < 2147483647u && nt < 2147483647u, CGRID_ERR_INVALID_ARG,
              "row of grid '%s' exceeds 32-bit device indexing", l->name);
  cgrid_interp *ip = &row->ip;
  ip->dim = dim;
  memcpy(ip->n, l->n, sizeof ip->n);
  ip->base = 1;
  ip->npts = ns;
  ip->nnodes = nt;
  int32_t *cell = NULL;
  double *xi = NULL;
  cell_terms *terms = NULL;
  cgrid_status st = cgrid_calloc(ns ? ns : 1, sizeof(int32_t), &cell);
  if (!st) st = cgrid_calloc((ns ? ns : 1) * dim, sizeof(double), &xi);
  if (!st) st = row_terms(m, row, &terms);
  for (int i = 0; i < m->nassoc && !st; i++) {
    const cgrid_assoc *a = &m->assoc[i];
    int k;
    if (a->row != row - m->rows || row_of(m, a->g, &k) < 0) continue;
    const int32_t *co = terms[term_src(m, i)].corner;
    const size_t off = row->shared ? 0 : (size_t)k * nn;
    memcpy(xi + a->slot0 * dim, a->xi, a->geom->npts * dim * sizeof(double));
    for (size_t p = 0; p < a->geom->npts; p++)
      cell[a->slot0 + p] = co[p * nk] < 0 ? -1 : (int32_t)(co[p * nk] + off);
  }
  terms_free(terms, m->nassoc);
  size_t fs = cgrid_field_stride(dim);
  if (!st) st = b->buf_alloc(m->ctx, &ip->cell, (ns ? ns : 1) * sizeof(int32_t), cell);
  if (!st) st = b->buf_alloc(m->ctx, &ip->xi, (ns ? ns : 1) * dim * sizeof(double), xi);
  if (!st) st = cgrid_calloc(nall * fs, sizeof(double), &row->hfield);
  if (!st) st = cgrid_calloc((ns ? ns : 1) * dim, sizeof(double), &row->hout);
  if (!st) st = b->buf_alloc(m->ctx, &row->dfield, nt * fs * sizeof(double), NULL);
  if (!st)
    st = b->buf_alloc_host(m->ctx, &row->dout, (ns ? ns : 1) * dim * sizeof(double), row->hout);
  if (!st) st = b->buf_alloc(m->ctx, &row->dtmp, nn * fs * sizeof(double), NULL);
  if (!st) st = b->buf_alloc(m->ctx, &row->dv, (l->ndp ? l->ndp : 1) * sizeof(double), NULL);
  free(cell);
  free(xi);
  return st;
}

/* The transpose of row r's stacked interpolation: node -> (slot, weight)
 * lists in ascending slot order (a counting sort over the slots), the
 * seed and node-sum buffers. Made once, by the row's first VJP. */
static cgrid_status row_transpose(struct cgrid_model_s *m, cgrid_row *row) {
  if (row->transposed) return CGRID_SUCCESS;
  const cgrid_backend *b = m->ctx->backend;
  const struct cgrid_grid_s *l = row->g[0];
  const int dim = l->dim, nk = 1 << dim;
  const size_t nn = l->nnodes, nt = row->ip.nnodes, ns = row->nslots, nall = nn * row->n;
  cgrid_interp *ip = &row->ip;
  uint32_t *ptr = NULL, *pt = NULL, *fill = NULL;
  double *tw = NULL;
  cell_terms *terms = NULL;
  cgrid_status st = cgrid_calloc(nt + 1, sizeof(uint32_t), &ptr);
  if (!st) st = cgrid_calloc(nt ? nt : 1, sizeof(uint32_t), &fill);
  if (!st) st = row_terms(m, row, &terms);
  for (int pass = 0; pass < 2 && !st; pass++) {
    for (int i = 0; i < m->nassoc; i++) {
      const cgrid_assoc *a = &m->assoc[i];
      int k;
      if (a->row != row - m->rows || row_of(m, a->g, &k) < 0) continue;
      const int j = term_src(m, i);
      const int32_t *co = terms[j].corner;
      const double *w = terms[j].w;
      const size_t off = row->shared ? 0 : (size_t)k * nn;
      for (size_t p = 0; p < a->geom->npts; p++) {
        if (co[p * nk] < 0) continue;
        if (pass == 0)
          for (int c = 0; c < nk; c++) ptr[co[p * nk + c] + off + 1]++;
        else
          for (int c = 0; c < nk; c++) {
            size_t node = co[p * nk + c] + off, e = ptr[node] + fill[node]++;
            pt[e] = (uint32_t)(a->slot0 + p);
            tw[e] = w[p * nk + c];
          }
      }
    }
    if (pass == 0) {
      for (size_t q = 0; q < nt; q++) ptr[q + 1] += ptr[q];
      st = cgrid_calloc(ptr[nt] ? ptr[nt] : 1, sizeof(uint32_t), &pt);
      if (!st) st = cgrid_calloc(ptr[nt] ? ptr[nt] : 1, sizeof(double), &tw);
    }
  }
  terms_free(terms, m->nassoc);
  size_t ne = st ? 0 : ptr[nt];
  if (!st) st = b->buf_alloc(m->ctx, &ip->tptr, (nt + 1) * sizeof(uint32_t), ptr);
  if (!st) st = b->buf_alloc(m->ctx, &ip->tpt, (ne ? ne : 1) * sizeof(uint32_t), pt);
  if (!st) st = b->buf_alloc(m->ctx, &ip->tw, (ne ? ne : 1) * sizeof(double), tw);
  if (!st) st = cgrid_calloc(nall * dim, sizeof(double), &row->hg);
  if (!st) st = b->buf_alloc(m->ctx, &row->dseed, (ns ? ns : 1) * dim * sizeof(double), NULL);
  if (!st) st = b->buf_alloc_host(m->ctx, &row->dgnode, nt * dim * sizeof(double), row->hg);
  free(ptr);
  free(pt);
  free(tw);
  free(fill);
  if (st) { /* all or nothing: the next VJP tries again */
    b->buf_free(m->ctx, &ip->tptr);
    b->buf_free(m->ctx, &ip->tpt);
    b->buf_free(m->ctx, &ip->tw);
    b->buf_free(m->ctx, &row->dseed);
    b->buf_free(m->ctx, &row->dgnode);
    free(row->hg);
    row->hg = NULL;
    return st;
  }
  row->transposed = 1;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_rows_group(struct cgrid_model_s *m) {
  cgrid_rows_free(m);
  for (int i = 0; i < m->nassoc; i++) m->assoc[i].row = -1;
  int nlead = 0;
  for (int i = 0; i < m->ngrids; i++) nlead += m->grids[i]->lead != NULL;
  if (!nlead) return CGRID_SUCCESS;
  CGRID_CALL(cgrid_calloc(m->ngrids, sizeof(cgrid_row), &m->rows));
  for (int i = 0; i < m->ngrids; i++) { /* one row per lead with copies */
    struct cgrid_grid_s *l = m->grids[i];
    int n = 0;
    for (int j = i + 1; j < m->ngrids; j++) n += m->grids[j]->lead == l;
    if (!n || l->lead) continue;
    cgrid_row *row = &m->rows[m->nrows++];
    CGRID_CALL(cgrid_calloc(n + 1, sizeof *row->g, &row->g));
    row->g[row->n++] = l;
    for (int j = i + 1; j < m->ngrids; j++)
      if (m->grids[j]->lead == l) row->g[row->n++] = m->grids[j];
    for (int k = 0; k < row->n; k++) row->g[k]->in_row = 1;
    row->shared = 1;
    for (int k = 1; k < row->n; k++) row->shared &= same_links(m, l, row->g[k]);
    for (int a = 0; a < m->nassoc; a++) {
      cgrid_assoc *as = &m->assoc[a];
      int k;
      if (!as->moves || as->report.inside + as->report.on_face == 0) continue;
      if (row_of(m, as->g, &k) != m->nrows - 1) continue;
      as->row = m->nrows - 1;
      as->slot0 = row->nslots;
      row->nslots += as->geom->npts;
    }
  }
  return CGRID_SUCCESS;
}

cgrid_status cgrid_rows_setup(struct cgrid_model_s *m) {
  for (int r = 0; r < m->nrows; r++) {
    cgrid_row *row = &m->rows[r];
    CGRID_CALL(row_interp(m, row));
    cgrid_debug("row of grid %s: %d grids, %zu points in one interpolation, %s design variables",
                row->g[0]->name, row->n, row->nslots, row->shared ? "shared" : "own");
  }
  return CGRID_SUCCESS;
}

void cgrid_rows_free(struct cgrid_model_s *m) {
  if (!m->rows) return;
  const cgrid_backend *b = m->ctx->backend;
  for (int r = 0; r < m->nrows; r++) {
    cgrid_row *row = &m->rows[r];
    cgrid_interp_free(m->ctx, &row->ip);
    cgrid_buf *bufs[] = {&row->dfield, &row->dout, &row->dseed,
                         &row->dgnode, &row->dtmp,  &row->dv};
    for (size_t i = 0; i < sizeof bufs / sizeof bufs[0]; i++) b->buf_free(m->ctx, bufs[i]);
    free(row->hfield);
    free(row->hout);
    free(row->hg);
    free(row->hseed);
    for (int k = 0; k < row->n; k++) row->g[k]->in_row = 0;
    free(row->g);
  }
  free(m->rows);
  m->rows = NULL;
  m->nrows = 0;
}

/* host field (fs a node) of T_lead v into buf, read back to u */
static cgrid_status lead_field(struct cgrid_model_s *m, cgrid_row *row, const double *v,
                               double *u) {
  const cgrid_backend *b = m->ctx->backend;
  struct cgrid_grid_s *l = row->g[0];
  CGRID_CALL(b->buf_write(m->ctx, &row->dv, v));
  CGRID_CALL(b->field(m->ctx, l->nnodes, l->ndp, l->dim, &l->dtable, &row->dv, &row->dtmp));
  return b->buf_read(m->ctx, &row->dtmp, u);
}

static int has_loose(const struct cgrid_model_s *m, const cgrid_row *row) {
  for (int i = 0; i < m->nassoc; i++) {
    int k;
    if (m->assoc[i].row < 0 && m->assoc[i].moves && row_of(m, m->assoc[i].g, &k) >= 0 &&
        m->rows + row_of(m, m->assoc[i].g, &k) == row)
      return 1;
  }
  return 0;
}

/* The row's stacked displacements W field into hout: one launch for
 * every copy's points (no base read: cgrid_rows_deform adds x0). */
static cgrid_status row_displace(struct cgrid_model_s *m, cgrid_row *row, const cgrid_buf *field) {
  const cgrid_backend *b = m->ctx->backend;
  if (!row->nslots) return CGRID_SUCCESS;
  CGRID_CALL(b->interp(m->ctx, &row->ip, field, NULL, &row->dout));
  return b->buf_read(m->ctx, &row->dout, row->hout);
}

cgrid_status cgrid_rows_fields(struct cgrid_model_s *m, int deform) {
  const cgrid_backend *b = m->ctx->backend;
  for (int r = 0; r < m->nrows; r++) {
    cgrid_row *row = &m->rows[r];
    const struct cgrid_grid_s *l = row->g[0];
    const int dim = l->dim, fs = cgrid_field_stride(dim);
    const size_t nn = l->nnodes, blk = nn * fs;
    const int loose = has_loose(m, row);
    if (row->shared && !loose) { /* every copy reads the lead's field where it is made */
      CGRID_CALL(b->buf_write(m->ctx, &row->dv, m->vdp + l->dv0));
      CGRID_CALL(b->field(m->ctx, nn, l->ndp, dim, &l->dtable, &row->dv, &row->g[0]->dfield));
      for (int k = 0; k < row->n && deform; k++) /* read when asked for (fetch_field) */
        row->g[k]->field_stale = 1;
      CGRID_CALL(row_displace(m, row, &row->g[0]->dfield));
      continue;
    }
    double *f0 = row->hfield; /* copy 0's block: the lead's own field */
    CGRID_CALL(lead_field(m, row, m->vdp + l->dv0, f0));
    if (deform) {
      for (size_t q = 0; q < nn; q++)
        memcpy(row->g[0]->field + q * dim, f0 + q * fs, dim * sizeof(double));
      row->g[0]->field_stale = 0;
    }
    for (int k = 1; k < row->n; k++) {
      struct cgrid_grid_s *g = row->g[k];
      double *fk = row->hfield + (size_t)k * blk;
      const double *src = f0;
      if (!row->shared) { /* its own values: T_lead v_k, then turned */
        CGRID_CALL(lead_field(m, row, m->vdp + g->dv0, fk));
        src = fk;
      }
      for (size_t q = 0; q < nn; q++) {
        double a[3], o[3];
        vec_of(src + q * fs, dim, a);
        rot_apply(g->R, a, o);
        memcpy(fk + q * fs, o, dim * sizeof(double));
        if (deform) memcpy(g->field + q * dim, o, dim * sizeof(double));
      }
      if (deform) g->field_stale = 0;
    }
    CGRID_CALL(b->buf_write(m->ctx, &row->dfield, row->hfield));
    if (loose)
      for (int k = 0; k < row->n; k++)
        CGRID_CALL(b->buf_write(m->ctx, &row->g[k]->dfield, row->hfield + (size_t)k * blk));
    CGRID_CALL(row_displace(m, row, &row->dfield));
  }
  return CGRID_SUCCESS;
}

/* x = base + (R) d for the points lo..hi-1, each point alone: rot_apply's
 * arithmetic (vec_of's 0 as the third component of a 2-D vector, the same
 * products and sums in the same order: the same bits) written out, R's
 * entries held in registers (the call per point was a third of a row's
 * deformation). x may be base. Returns 1 if a value written is not finite,
 * so that a finite block needs no second pass: v - v is +0 for finite v
 * and NaN else, and sums of those are 0 unless one is NaN (no compare or
 * branch per value). */
static int turn_block(const double *R, int dim, size_t lo, size_t hi, const double *d,
                      const double *base, double *x) {
  double c0 = 0, c1 = 0, c2 = 0;
  if (!R)
    for (size_t q = lo * dim; q < hi * dim; q++) {
      const double o = base[q] + d[q];
      x[q] = o;
      c0 += o - o;
    }
  else if (dim == 3) {
    const double r0 = R[0], r1 = R[1], r2 = R[2], r3 = R[3], r4 = R[4], r5 = R[5], r6 = R[6],
                 r7 = R[7], r8 = R[8];
    for (size_t p = lo; p < hi; p++) {
      const double u0 = d[3 * p], u1 = d[3 * p + 1], u2 = d[3 * p + 2];
      const double o0 = base[3 * p] + (r0 * u0 + r1 * u1 + r2 * u2),
                   o1 = base[3 * p + 1] + (r3 * u0 + r4 * u1 + r5 * u2),
                   o2 = base[3 * p + 2] + (r6 * u0 + r7 * u1 + r8 * u2);
      x[3 * p] = o0;
      x[3 * p + 1] = o1;
      x[3 * p + 2] = o2;
      c0 += o0 - o0;
      c1 += o1 - o1;
      c2 += o2 - o2;
    }
  } else {
    const double r0 = R[0], r1 = R[1], r2 = R[2], r3 = R[3], r4 = R[4], r5 = R[5];
    for (size_t p = lo; p < hi; p++) {
      const double u0 = d[2 * p], u1 = d[2 * p + 1], u2 = 0;
      const double o0 = base[2 * p] + (r0 * u0 + r1 * u1 + r2 * u2),
                   o1 = base[2 * p + 1] + (r3 * u0 + r4 * u1 + r5 * u2);
      x[2 * p] = o0;
      x[2 * p + 1] = o1;
      c0 += o0 - o0;
      c1 += o1 - o1;
    }
  }
  return c0 + c1 + c2 != 0;
}

/* The turn of association a's row part for its points lo..hi-1 (NULL: the
 * lead's frame, no turn) and that part (its first point's). */
static const double *row_part(const struct cgrid_model_s *m, const cgrid_assoc *a,
                              const double **R) {
  const cgrid_row *row = &m->rows[a->row];
  *R = row->shared && a->g != row->g[0] ? a->g->R : NULL; /* the lead's field, turned */
  return row->hout + a->slot0 * a->geom->dim;
}

/* x = base + (R_k) d over a geometry's points: one pass, each point alone
 * (the same bits whatever the threads) */
static void turn_add(const double *R, int dim, size_t n, const double *d, const double *base,
                     double *x) {
  const size_t blk = ROW_PAR_MIN;
#pragma omp parallel for schedule(static) if (n >= ROW_PAR_MIN)
  for (size_t lo = 0; lo < n; lo += blk)
    (void)turn_block(R, dim, lo, n - lo < blk ? n : lo + blk, d, base, x);
}

int cgrid_rows_add(const struct cgrid_model_s *m, const struct cgrid_geometry_s *geom,
                   const double *base, double *x) {
  int any = 0;
  const int dim = geom->dim;
  for (int i = 0; i < m->nassoc; i++) {
    const cgrid_assoc *a = &m->assoc[i];
    if (a->geom != geom || a->row < 0) continue;
    const double *R, *d = row_part(m, a, &R), *b = any || !base ? x : base;
    turn_add(R, dim, geom->npts, d, b, x);
    any = 1;
  }
  return any;
}

/* A block of a geometry's points for cgrid_rows_deform: geometry i of the
 * list, points lo..hi-1, the first of its row associations at a0. */
typedef struct {
  int i, a0;
  size_t lo, hi, bad; /* bad: first non-finite value of the block (offset in x[i]) */
} row_block;

/* Room for `need` blocks in *blk (freed on failure). */
static cgrid_status grow_blocks(row_block **blk, size_t *cap, size_t need) {
  if (need <= *cap) return CGRID_SUCCESS;
  *cap = 2 * need;
  row_block *t = realloc(*blk, *cap * sizeof *t);
  if (!t) free(*blk);
  *blk = t;
  CGRID_CHECK(t != NULL, CGRID_ERR_OUT_OF_MEMORY, "out of memory for %zu point blocks", *cap);
  return CGRID_SUCCESS;
}

cgrid_status cgrid_rows_deform(const struct cgrid_model_s *m, int n,
                               struct cgrid_geometry_s *const *geoms, double *const *x,
                               int *moved, size_t *bad) {
  for (int i = 0; i < n; i++) bad[i] = SIZE_MAX;
  if (!m->nrows) return CGRID_SUCCESS;
  size_t nb = 0, cap = 0, points = 0;
  row_block *blk = NULL;
  for (int i = 0; i < n; i++) { /* blocks of about ROW_PAR_MIN points */
    const struct cgrid_geometry_s *g = geoms[i];
    int a0 = 0;
    while (a0 < m->nassoc && (m->assoc[a0].geom != g || m->assoc[a0].row < 0)) a0++;
    if (a0 == m->nassoc || !g->npts) continue;
    size_t k = (g->npts + ROW_PAR_MIN - 1) / ROW_PAR_MIN, len = (g->npts + k - 1) / k;
    CGRID_CALL(grow_blocks(&blk, &cap, nb + k));
    for (size_t lo = 0; lo < g->npts; lo += len)
      blk[nb++] = (row_block){i, a0, lo, g->npts - lo < len ? g->npts : lo + len, SIZE_MAX};
    points += g->npts;
  }
  /* one pass over every row point: each block takes its geometry's row
   * associations in order and checks what it wrote while it is in cache */
#pragma omp parallel for schedule(dynamic, 1) if (points >= 2 * ROW_PAR_MIN)
  for (size_t b = 0; b < nb; b++) {
    row_block *k = &blk[b];
    const struct cgrid_geometry_s *g = geoms[k->i];
    const int dim = g->dim;
    double *xi = x[k->i];
    int first = 1, any = 0;
    for (int i = k->a0; i < m->nassoc; i++) {
      const cgrid_assoc *a = &m->assoc[i];
      if (a->geom != g || a->row < 0) continue;
      const double *R, *d = row_part(m, a, &R), *base = first && !moved[k->i] ? g->x0 : xi;
      any |= turn_block(R, dim, k->lo, k->hi, d, base, xi);
      first = 0;
    }
    size_t j; /* where: the index the scan of the whole array would give */
    if (any && !cgrid_all_finite(xi + k->lo * dim, (k->hi - k->lo) * dim, &j))
      k->bad = k->lo * dim + j;
  }
  for (size_t b = 0; b < nb; b++) { /* a geometry's blocks in order: the first bad value */
    const row_block *k = &blk[b];
    const size_t size = geoms[k->i]->npts * geoms[k->i]->dim;
    if (bad[k->i] == SIZE_MAX) bad[k->i] = size;
    if (bad[k->i] == size && k->bad != SIZE_MAX) bad[k->i] = k->bad;
    moved[k->i] = 1;
  }
  free(blk);
  return CGRID_SUCCESS;
}

/* out += L_k^T T_lead^T R_k^T g for copy k's node gradient g (host). */
static cgrid_status copy_vjp(struct cgrid_model_s *m, struct cgrid_grid_s *l,
                             const struct cgrid_grid_s *g, const double *gk, double *gl, int add,
                             double *out) {
  const int dim = l->dim;
  for (size_t q = 0; q < l->nnodes; q++) {
    double a[3], o[3];
    vec_of(gk + q * dim, dim, a);
    if (g)
      rot_apply_t(g->R, a, o);
    else
      memcpy(o, a, sizeof o);
    for (int c = 0; c < dim; c++) gl[q * dim + c] = (add ? gl[q * dim + c] : 0) + o[c];
  }
  if (!out) return CGRID_SUCCESS;
  const cgrid_backend *b = m->ctx->backend;
  double *gcol;
  CGRID_CALL(cgrid_calloc(l->ndp, sizeof(double), &gcol));
  cgrid_status st = b->buf_write(m->ctx, &l->dgnode, gl);
  if (!st)
    st = b->field_t(m->ctx, l->nnodes, l->ndp, dim, &l->dtable, &l->dgnode, &l->dgpart, &l->dgcol);
  if (!st) st = b->buf_read(m->ctx, &l->dgcol, gcol);
  if (!st) cgrid_link_transpose(m, (g ? g : l)->dv0, l->ndp, gcol, out);
  free(gcol);
  return st;
}

void cgrid_row_copy_field(struct cgrid_grid_s *g) {
  for (size_t q = 0; q < g->nnodes; q++) {
    double a[3], o[3];
    vec_of(g->lead->field + q * g->dim, g->dim, a);
    rot_apply(g->R, a, o);
    memcpy(g->field + q * g->dim, o, g->dim * sizeof(double));
  }
  g->field_stale = 0;
}

cgrid_status cgrid_row_copy_vjp(struct cgrid_model_s *m, struct cgrid_grid_s *g, double *out) {
  double *gk, *gl;
  CGRID_CALL(cgrid_calloc(2 * g->nnodes * g->dim, sizeof(double), &gk));
  gl = gk + g->nnodes * g->dim;
  cgrid_status st = m->ctx->backend->buf_read(m->ctx, &g->dgnode, gk);
  if (!st) st = copy_vjp(m, g->lead, g, gk, gl, 0, out);
  free(gk);
  return st;
}

/* The stacked seed of a row's VJP in seed: u of the geometries given at
 * their slots, a shared row's copies' turned back (rot_apply_t's
 * arithmetic written out) so that W^T sums into the lead; slots of
 * geometries not given are 0. One pass over blocks of points. */
static cgrid_status stack_seed(const struct cgrid_model_s *m, int r, int ngeom,
                               const cgrid_geometry *geoms, const double *const *u, double *seed,
                               int *any) {
  const cgrid_row *row = &m->rows[r];
  const int dim = row->g[0]->dim;
  size_t nb = 0, cap = 0, covered = 0;
  row_block *blk = NULL;
  for (int i = 0; i < m->nassoc; i++) {
    const cgrid_assoc *a = &m->assoc[i];
    if (a->row != r) continue;
    int j = 0;
    while (j < ngeom && geoms[j] != a->geom) j++;
    if (j == ngeom || !a->geom->npts) continue;
    const size_t np = a->geom->npts, k = (np + ROW_PAR_MIN - 1) / ROW_PAR_MIN, len = (np + k - 1) / k;
    CGRID_CALL(grow_blocks(&blk, &cap, nb + k));
    for (size_t lo = 0; lo < np; lo += len) /* i: the association, a0: the seed */
      blk[nb++] = (row_block){i, j, lo, np - lo < len ? np : lo + len, 0};
    covered += np;
  }
  *any = nb > 0;
  if (covered < row->nslots) memset(seed, 0, row->nslots * dim * sizeof(double));
#pragma omp parallel for schedule(dynamic, 1) if (covered >= 2 * ROW_PAR_MIN)
  for (size_t b = 0; b < nb; b++) {
    const row_block *k = &blk[b];
    const cgrid_assoc *a = &m->assoc[k->i];
    const double *up = u[k->a0];
    double *sp = seed + a->slot0 * dim;
    if (!row->shared || a->g == row->g[0]) {
      memcpy(sp + k->lo * dim, up + k->lo * dim, (k->hi - k->lo) * dim * sizeof(double));
      continue;
    }
    const double *R = a->g->R;
    const double r0 = R[0], r1 = R[1], r2 = R[2], r3 = R[3], r4 = R[4], r5 = R[5], r6 = R[6],
                 r7 = R[7], r8 = R[8];
    if (dim == 3)
      for (size_t p = k->lo; p < k->hi; p++) {
        const double v0 = up[3 * p], v1 = up[3 * p + 1], v2 = up[3 * p + 2];
        sp[3 * p] = r0 * v0 + r3 * v1 + r6 * v2;
        sp[3 * p + 1] = r1 * v0 + r4 * v1 + r7 * v2;
        sp[3 * p + 2] = r2 * v0 + r5 * v1 + r8 * v2;
      }
    else
      for (size_t p = k->lo; p < k->hi; p++) {
        const double v0 = up[2 * p], v1 = up[2 * p + 1], v2 = 0;
        sp[2 * p] = r0 * v0 + r3 * v1 + r6 * v2;
        sp[2 * p + 1] = r1 * v0 + r4 * v1 + r7 * v2;
      }
  }
  free(blk);
  return CGRID_SUCCESS;
}

cgrid_status cgrid_rows_vjp(struct cgrid_model_s *m, int ngeom, const cgrid_geometry *geoms,
                            const double *const *u, double *out) {
  const cgrid_backend *b = m->ctx->backend;
  for (int r = 0; r < m->nrows; r++) {
    cgrid_row *row = &m->rows[r];
    struct cgrid_grid_s *l = row->g[0];
    const int dim = l->dim;
    const size_t nn = l->nnodes, bytes = (row->nslots ? row->nslots : 1) * dim * sizeof(double);
    int any = 0;
    if (!row->hseed) /* kept: a fresh array each call cost its page faults */
      CGRID_CALL(cgrid_calloc_aligned(bytes / sizeof(double), sizeof(double), &row->hseed));
    CGRID_CALL(stack_seed(m, r, ngeom, geoms, u, row->hseed, &any));
    if (!any) continue;
    CGRID_CALL(row_transpose(m, row));
    /* read in place where the device can (the reference path: no copy) */
    cgrid_buf wrap = {0}, *seed = &row->dseed;
    cgrid_status st;
    if (cgrid_host_readable(m->ctx, row->hseed)) {
      st = b->buf_wrap_read(m->ctx, &wrap, bytes, row->hseed);
      seed = &wrap;
    } else
      st = b->buf_write(m->ctx, &row->dseed, row->hseed);
    if (!st) st = b->interp_t(m->ctx, &row->ip, seed, &row->dgnode);
    if (!st) st = b->buf_read(m->ctx, &row->dgnode, row->hg);
    if (wrap.p) b->buf_free(m->ctx, &wrap); /* read back: the queue has finished */
    CGRID_CALL(st);
    double *gl;
    CGRID_CALL(cgrid_calloc(nn * dim, sizeof(double), &gl));
    if (row->shared) /* one product: hg is already the lead's sum */
      st = copy_vjp(m, l, NULL, row->hg, gl, 0, out);
    else
      for (int k = 0; k < row->n && !st; k++)
        st = copy_vjp(m, l, k ? row->g[k] : NULL, row->hg + (size_t)k * nn * dim, gl, 0, out);
    free(gl);
    CGRID_CALL(st);
  }
  return CGRID_SUCCESS;
}
