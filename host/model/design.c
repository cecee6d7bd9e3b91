/* Design grids and boundary assembly (docs/numerics.md sections 2 and 3):
 * numbering of design points, interpolation of their magnitudes to the
 * boundary nodes, directions, and the shared-node rule. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model_impl.h"

static int face_tangents(const struct cgrid_grid_s *g, int f, int *t) {
  int nt = 0;
  for (int a = 0; a < g->dim; a++)
    if (a != f / 2) t[nt++] = a;
  return nt;
}

static void face_list(const struct cgrid_grid_s *g, int f, int ti, int axis, int *n,
                      const double **s) {
  if (g->dim == 2) {
    *n = g->nst_face[f];
    *s = g->st_face[f];
  } else {
    *n = g->nst_axis[axis];
    *s = g->st_axis[axis];
  }
  (void)ti;
}

/* Does the point with parameters s lie on a fixed face? */
static int on_fixed_face(const struct cgrid_grid_s *g, const double *s) {
  for (int a = 0; a < g->dim; a++) {
    if (g->periodic[a]) continue;
    if (s[a] == 0.0 && g->face[2 * a] == CGRID_FACE_FIXED) return 1;
    if (s[a] == 1.0 && g->face[2 * a + 1] == CGRID_FACE_FIXED) return 1;
  }
  return 0;
}

cgrid_status cgrid_design_number(struct cgrid_grid_s *g) {
  free(g->dp);
  g->dp = NULL;
  g->ndp = 0;
  int cap = 0;
  for (int f = 0; f < 2 * g->dim; f++) {
    free(g->face_dp[f]);
    g->face_dp[f] = NULL;
    if (g->periodic[f / 2] || g->face[f] != CGRID_FACE_DESIGN) continue;
    int t[2], nt = face_tangents(g, f, t), m[2] = {1, 1};
    const double *L[2] = {NULL, NULL};
    int empty = 0;
    for (int i = 0; i < nt; i++) {
      face_list(g, f, i, t[i], &m[i], &L[i]);
      if (m[i] == 0 && g->nalg > 0) empty = 1; /* carries algebraic values only */
      char axis[16] = ""; /* 3-D: which tangential axis */
      if (g->dim == 3) snprintf(axis, sizeof axis, " along axis %c", "ijk"[t[i]]);
      CGRID_CHECK(m[i] > 0 || empty, CGRID_ERR_INVALID_ARG,
                  "control grid '%s': design face %s has zero stations%s", g->name,
                  cgrid_face_name(f), axis);
    }
    if (empty) continue;
    CGRID_CALL(cgrid_calloc((size_t)m[0] * m[1], sizeof(int), &g->face_dp[f]));
    for (int ib = 0; ib < m[1]; ib++)
      for (int ia = 0; ia < m[0]; ia++) {
        double s[3] = {0, 0, 0};
        s[f / 2] = (f % 2) ? 1.0 : 0.0;
        s[t[0]] = L[0][ia];
        if (nt == 2) s[t[1]] = L[1][ib];
        int id = -1;
        int interior = g->smooth[f] && L[0][ia] != 0.0 && L[0][ia] != 1.0 &&
                       (nt < 2 || (L[1][ib] != 0.0 && L[1][ib] != 1.0));
        if (!on_fixed_face(g, s) && !interior) {
          for (int q = 0; q < g->ndp && id < 0; q++)
            if (!memcmp(g->dp[q].s, s, sizeof s)) id = q; /* shared: keeps its first number */
          if (id < 0) {
            if (g->ndp == cap) {
              cap = cap ? 2 * cap : 16;
              cgrid_dpoint *nw = realloc(g->dp, cap * sizeof *nw);
              CGRID_CHECK(nw != NULL, CGRID_ERR_OUT_OF_MEMORY, "growing design points");
              g->dp = nw;
            }
            cgrid_dpoint *d = &g->dp[g->ndp];
            memcpy(d->s, s, sizeof s);
            d->face = f;
            d->st[0] = ia;
            d->st[1] = ib;
            id = g->ndp++;
          }
        }
        g->face_dp[f][ia + m[0] * ib] = id;
      }
  }
  for (int k = 0; k < g->nalg + g->nint; k++) { /* algebraic, then interior variables last */
    cgrid_dpoint *nw = realloc(g->dp, (g->ndp + 1) * sizeof *nw);
    CGRID_CHECK(nw != NULL, CGRID_ERR_OUT_OF_MEMORY, "growing design points");
    g->dp = nw;
    memset(&g->dp[g->ndp], 0, sizeof *nw);
    g->dp[g->ndp].face = k < g->nalg ? -1 : -2;
    g->dp[g->ndp].st[0] = k < g->nalg ? k : k - g->nalg;
    g->ndp++;
  }
  return CGRID_SUCCESS;
}

/* The formula of algebraic variable a at position x (dim components). */
static void algebraic_value(const cgrid_algebraic_dv *a, int dim, const double *x, double *out) {
  double p[3] = {x[0], x[1], dim == 3 ? x[2] : 0}, r = 1;
  if (a->s1 != a->s0) {
    double t = (a->s[0] * p[0] + a->s[1] * p[1] + a->s[2] * p[2] - a->s0) / (a->s1 - a->s0);
    r = t < 0 ? 0 : t > 1 ? 1 : t;
  }
  double d[3] = {p[0] - a->c[0], p[1] - a->c[1], p[2] - a->c[2]}, v[3];
  switch (a->kind) {
    case CGRID_ALG_TRANSLATE:
      memcpy(v, a->v, sizeof v);
      break;
    case CGRID_ALG_TWIST:
      v[0] = r * (a->v[1] * d[2] - a->v[2] * d[1]);
      v[1] = r * (a->v[2] * d[0] - a->v[0] * d[2]);
      v[2] = r * (a->v[0] * d[1] - a->v[1] * d[0]);
      break;
    case CGRID_ALG_SHEAR:
      for (int c = 0; c < 3; c++) v[c] = r * a->v[c];
      break;
    default:
      memcpy(v, d, sizeof v);
  }
  for (int c = 0; c < dim; c++) out[c] = v[c];
}

/* Bracketing stations of parameter s in a station list with virtual zero
 * ends (non-periodic) or cyclic wrap (periodic): up to two (station, weight)
 * pairs; station -1 is a virtual end carrying magnitude 0. */
static int bracket(int m, const double *L, int periodic, double s, int *st, double *w) {
  if (periodic) {
    if (m == 1) {
      st[0] = 0;
      w[0] = 1;
      return 1;
    }
    int hi = 0;
    while (hi < m && L[hi] <= s) hi++;
    int lo = hi - 1;
    double slo, shi;
    if (lo < 0) { /* before the first station: from the last, wrapped */
      lo = m - 1;
      slo = L[lo] - 1.0;
    } else
      slo = L[lo];
    if (hi == m) {
      hi = 0;
      shi = L[0] + 1.0;
    } else
      shi = L[hi];
    double t = (s - slo) / (shi - slo);
    st[0] = lo;
    w[0] = 1 - t;
    st[1] = hi;
    w[1] = t;
    return 2;
  }
  /* exact hit on a station */
  for (int i = 0; i < m; i++)
    if (L[i] == s) {
      st[0] = i;
      w[0] = 1;
      return 1;
    }
  int hi = 0;
  while (hi < m && L[hi] < s) hi++;
  double slo = hi > 0 ? L[hi - 1] : 0.0, shi = hi < m ? L[hi] : 1.0;
  double t = shi > slo ? (s - slo) / (shi - slo) : 0.0;
  st[0] = hi > 0 ? hi - 1 : -1;
  w[0] = 1 - t;
  st[1] = hi < m ? hi : -1;
  w[1] = t;
  return 2;
}

static size_t node_of(const struct cgrid_grid_s *g, const int *ijk) {
  return ijk[0] + (size_t)g->n[0] * (ijk[1] + (size_t)g->n[1] * ijk[2]);
}

/* Central difference of the coordinates along axis a (one-sided at
 * non-periodic ends). */
static void tangent(const struct cgrid_grid_s *g, const int *ijk, int a, double *t) {
  int p[3] = {ijk[0], ijk[1], ijk[2]}, q[3] = {ijk[0], ijk[1], ijk[2]};
  if (g->periodic[a]) {
    p[a] = (ijk[a] + 1) % g->n[a];
    q[a] = (ijk[a] - 1 + g->n[a]) % g->n[a];
  } else {
    p[a] = ijk[a] + 1 < g->n[a] ? ijk[a] + 1 : ijk[a];
    q[a] = ijk[a] > 0 ? ijk[a] - 1 : ijk[a];
  }
  const double *xp = g->x + node_of(g, p) * g->dim, *xq = g->x + node_of(g, q) * g->dim;
  for (int c = 0; c < 3; c++) t[c] = c < g->dim ? xp[c] - xq[c] : 0;
}

static int normalize(double *v) {
  double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (!(n > 0) || !isfinite(n)) return 0;
  for (int c = 0; c < 3; c++) v[c] /= n;
  return 1;
}

static cgrid_status geometry_normal_at(const struct cgrid_grid_s *g, int f, const double *x,
                                       double *dir) {
  cgrid_geometry geom;
  CGRID_CALL(cgrid_model_find_geometry(g->model, g->dirgeom[f], &geom));
  CGRID_CHECK(geom->dim == g->dim && geom->npts > 0, CGRID_ERR_INVALID_ARG,
              "control grid '%s': face %s: geometry_normal geometry '%s' is %d-D with %zu points",
              g->name, cgrid_face_name(f), geom->name, geom->dim, geom->npts);
  if (!geom->normals) CGRID_CALL(cgrid_geometry_compute_normals(geom));
  size_t best = 0;
  double bd = INFINITY;
  for (size_t p = 0; p < geom->npts; p++) {
    double d = 0;
    for (int c = 0; c < g->dim; c++) d += pow(geom->x0[p * g->dim + c] - x[c], 2);
    if (d < bd) {
      bd = d;
      best = p;
    }
  }
  for (int c = 0; c < 3; c++) dir[c] = c < g->dim ? geom->normals[best * g->dim + c] : 0;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_design_direction(const struct cgrid_grid_s *g, int f, const int *ijk,
                                    double *dir) {
  int t[2], nt = face_tangents(g, f, t);
  const double *x = g->x + node_of(g, ijk) * g->dim;
  switch (g->dir[f]) {
    case CGRID_DIR_VECTOR:
      memcpy(dir, g->dirvec[f], 3 * sizeof(double));
      return CGRID_SUCCESS;
    case CGRID_DIR_TANGENT_A:
    case CGRID_DIR_TANGENT_B:
      tangent(g, ijk, t[g->dir[f] == CGRID_DIR_TANGENT_B && nt == 2 ? 1 : 0], dir);
      break;
    case CGRID_DIR_GEOMETRY_NORMAL:
      CGRID_CALL(geometry_normal_at(g, f, x, dir));
      break;
    case CGRID_DIR_NORMAL: {
      double ta[3], tb[3] = {0, 0, 1};
      tangent(g, ijk, t[0], ta);
      if (nt == 2) tangent(g, ijk, t[1], tb);
      dir[0] = ta[1] * tb[2] - ta[2] * tb[1]; /* 2-D: (ty, -tx) */
      dir[1] = ta[2] * tb[0] - ta[0] * tb[2];
      dir[2] = ta[0] * tb[1] - ta[1] * tb[0];
      int in[3] = {ijk[0], ijk[1], ijk[2]}, a = f / 2;
      in[a] += (f % 2) ? -1 : 1;
      const double *xin = g->x + node_of(g, in) * g->dim;
      double dot = 0;
      for (int c = 0; c < g->dim; c++) dot += dir[c] * (xin[c] - x[c]);
      if (dot > 0)
        for (int c = 0; c < 3; c++) dir[c] = -dir[c]; /* outward */
      break;
    }
  }
  CGRID_CHECK(normalize(dir), CGRID_ERR_DEGENERATE,
              "control grid '%s': face %s: direction at node (%d,%d,%d) has zero length", g->name,
              cgrid_face_name(f), ijk[0], ijk[1], ijk[2]);
  return CGRID_SUCCESS;
}

/* The 3-D coordinates of face f's nodes, face node (a, b) at xf[3*(a + na*b)]
 * (NULL for a weight rule that needs none, as 'average'). */
static cgrid_status face_coords(const struct cgrid_grid_s *g, int f, const int *t, double **out) {
  *out = NULL;
  if (!cgrid_weight_needs_coords(g->weight)) return CGRID_SUCCESS;
  int na = g->n[t[0]], nb = g->n[t[1]];
  double *xf;
  CGRID_CALL(cgrid_calloc((size_t)na * nb * 3, sizeof(double), &xf));
  int ijk[3];
  ijk[f / 2] = f % 2 ? g->n[f / 2] - 1 : 0;
  for (int b = 0; b < nb; b++)
    for (int a = 0; a < na; a++) {
      ijk[t[0]] = a;
      ijk[t[1]] = b;
      memcpy(xf + 3 * ((size_t)a + (size_t)na * b), g->x + node_of(g, ijk) * 3, 3 * sizeof(double));
    }
  *out = xf;
  return CGRID_SUCCESS;
}

/* Face smoothing: mag[(a + na*b)*ndp + p], the magnitude of design point
 * p at face node (a, b): linear along the four edges from the design points
 * on them, a 2-D Laplace solve inside with the grid's weight rule on the
 * face nodes' 3-D coordinates. */
static cgrid_status smooth_face(const struct cgrid_grid_s *g, int f, double **out) {
  int t[2] = {0, 1};
  face_tangents(g, f, t);
  int na = g->n[t[0]], nb = g->n[t[1]], m[2];
  const double *L[2];
  for (int i = 0; i < 2; i++) face_list(g, f, i, t[i], &m[i], &L[i]);
  size_t nfn = (size_t)na * nb, ndp = (size_t)g->ndp;
  double *mag;
  unsigned char *cnt;
  CGRID_CALL(cgrid_calloc(nfn * (ndp ? ndp : 1), sizeof(double), &mag));
  cgrid_status cst = cgrid_calloc(nfn, 1, &cnt);
  if (cst) {
    free(mag);
    return cst;
  }
  /* edges: along a at b = 0 / n-1 (if that end has a station), along b
   * likewise; the 1-D interpolation of the edge's design points */
  for (int side = 0; side < 2; side++)
    for (int e = 0; e < 2; e++) { /* e = 0: edges b = const; e = 1: edges a = const */
      int along = e ? 1 : 0, across = 1 - along;
      double send = side ? 1.0 : 0.0;
      int kst = -1;
      for (int q = 0; q < m[across]; q++)
        if (L[across][q] == send) kst = q;
      if (kst < 0 || g->periodic[t[across]]) continue; /* no station at that end: zero */
      int nal = along ? nb : na;
      for (int idx = 0; idx < nal; idx++) {
        int aa = g->periodic[t[along]];
        double s = aa ? (double)idx / nal : (double)idx / (nal - 1);
        int st[2];
        double w[2];
        int nbk = bracket(m[along], L[along], aa, s, st, w);
        int fa = along ? (side ? na - 1 : 0) : idx, fb = along ? idx : (side ? nb - 1 : 0);
        cnt[(size_t)fa + (size_t)na * fb]++;
        for (int k = 0; k < nbk; k++) {
          if (st[k] < 0) continue;
          int ia = along ? kst : st[k], ib = along ? st[k] : kst;
          int p = g->face_dp[f][ia + m[0] * ib];
          if (p >= 0) mag[((size_t)fa + (size_t)na * fb) * ndp + p] += w[k];
        }
      }
    }
  /* a corner is on two edges: both gave the corner design point's value */
  for (size_t q = 0; q < nfn; q++)
    if (cnt[q] > 1)
      for (size_t p = 0; p < ndp; p++) mag[q * ndp + p] /= cnt[q];
  free(cnt);
  cgrid_end ends[4] = {g->periodic[t[0]] ? CGRID_END_PERIODIC : CGRID_END_DIRICHLET,
                       g->periodic[t[0]] ? CGRID_END_PERIODIC : CGRID_END_DIRICHLET,
                       g->periodic[t[1]] ? CGRID_END_PERIODIC : CGRID_END_DIRICHLET,
                       g->periodic[t[1]] ? CGRID_END_PERIODIC : CGRID_END_DIRICHLET};
  cgrid_smoother sm = NULL;
  int n2[2] = {na, nb};
  double *xf = NULL;
  cgrid_status st = ndp ? face_coords(g, f, t, &xf) : CGRID_SUCCESS;
  if (!st && ndp)
    st = cgrid_smoother_create_embedded(g->model->ctx, 2, n2, xf, xf ? nfn * 3 : 0, 3, g->weight,
                                        ends, NULL, 0, &sm);
  free(xf);
  if (!st && ndp) {
    cgrid_solve_opts o = *cgrid_grid_opts(g); /* the grid's solver */
    o.rtol = 1e-13;
    o.layout = CGRID_LAYOUT_NODE_RHS;
    o.progress = NULL;
    o.fail_unconverged = 1;
    st = cgrid_smoother_solve(sm, (int)ndp, mag, nfn * ndp, &o, NULL);
  }
  cgrid_smoother_destroy(&sm);
  if (st) {
    free(mag);
    return cgrid_error_push(st, "face smoothing of %s on grid '%s'", cgrid_face_name(f), g->name);
  }
  *out = mag;
  return CGRID_SUCCESS;
}

/* Boundary data of one node (a row of ncol values, zeroed here when the
 * node has any, so that nodes without data cost nothing); *any 0 when the
 * node carries none. */
static cgrid_status assemble_node(const struct cgrid_grid_s *g, size_t node, double *const *smag,
                                  double *row, int *any) {
  const int dim = g->dim;
  int ijk[3] = {(int)(node % g->n[0]), (int)((node / g->n[0]) % g->n[1]),
                (int)(node / ((size_t)g->n[0] * g->n[1]))};
  int faces[6], nf = 0, fixed = 0, ndesign = 0;
  *any = 0;
  for (int a = 0; a < dim; a++) {
    if (g->periodic[a]) continue;
    if (ijk[a] == 0) faces[nf++] = 2 * a;
    if (ijk[a] == g->n[a] - 1) faces[nf++] = 2 * a + 1;
  }
  for (int q = 0; q < nf; q++) {
    fixed |= g->face[faces[q]] == CGRID_FACE_FIXED;
    ndesign += g->face[faces[q]] == CGRID_FACE_DESIGN;
  }
  if (fixed || !ndesign) return CGRID_SUCCESS; /* fixed wins; Neumann faces carry no data */
  *any = 1;
  memset(row, 0, (size_t)g->ndp * dim * sizeof(double));
  for (int p = g->ndp - g->nalg - g->nint; p < g->ndp - g->nint; p++) { /* algebraic */
    double v[3];
    algebraic_value(&g->alg[g->dp[p].st[0]], dim, g->x + node * dim, v);
    for (int c = 0; c < dim; c++) row[(size_t)p * dim + c] = v[c];
  }
  for (int q = 0; q < nf; q++) {
    int f = faces[q];
    if (g->face[f] != CGRID_FACE_DESIGN || !g->face_dp[f]) continue;
    int t[2], nt = face_tangents(g, f, t), m[2] = {1, 1}, st[2][2] = {{0, -1}, {0, -1}},
              nb[2] = {1, 1};
    double w[2][2] = {{1, 0}, {1, 0}};
    for (int i = 0; i < nt; i++) {
      const double *L;
      face_list(g, f, i, t[i], &m[i], &L);
      int a = t[i];
      double s = g->periodic[a] ? (double)ijk[a] / g->n[a] : (double)ijk[a] / (g->n[a] - 1);
      nb[i] = bracket(m[i], L, g->periodic[a], s, st[i], w[i]);
    }
    double dir[3];
    CGRID_CALL(cgrid_design_direction(g, f, ijk, dir));
    if (smag[f]) { /* face smoothing: the solved magnitudes */
      int na = g->n[t[0]];
      const double *mg = smag[f] + ((size_t)ijk[t[0]] + (size_t)na * ijk[t[1]]) * g->ndp;
      for (int p = 0; p < g->ndp; p++)
        if (mg[p] != 0)
          for (int c = 0; c < dim; c++) row[(size_t)p * dim + c] += mg[p] / ndesign * dir[c];
      continue;
    }
    for (int ib = 0; ib < nb[1]; ib++)
      for (int ia = 0; ia < nb[0]; ia++) {
        if (st[0][ia] < 0 || (nt == 2 && st[1][ib] < 0)) continue; /* virtual zero end */
        int p = g->face_dp[f][st[0][ia] + m[0] * (nt == 2 ? st[1][ib] : 0)];
        double wt = w[0][ia] * (nt == 2 ? w[1][ib] : 1.0) / ndesign; /* mean of design faces */
        if (p < 0 || wt == 0) continue;
        for (int c = 0; c < dim; c++) row[(size_t)p * dim + c] += wt * dir[c];
      }
  }
  return CGRID_SUCCESS;
}

cgrid_status cgrid_design_assemble_rows(const struct cgrid_grid_s *g, const unsigned char *held,
                                        cgrid_row_fn emit, void *user) {
  const int dim = g->dim;
  const size_t ncol = (size_t)g->ndp * dim;
  double *smag[6] = {NULL, NULL, NULL, NULL, NULL, NULL}, *row = NULL;
  cgrid_status st = cgrid_calloc(ncol ? ncol : 1, sizeof(double), &row);
  for (int f = 0; f < 2 * dim && !st; f++)
    if (g->smooth[f] && g->face[f] == CGRID_FACE_DESIGN && g->face_dp[f])
      st = smooth_face(g, f, &smag[f]);
  for (size_t node = 0; node < g->nnodes && !st; node++) {
    if (held && held[node]) continue;
    int any;
    st = assemble_node(g, node, smag, row, &any);
    if (!st && any) st = emit(user, node, row);
  }
  for (int k = 0; k < g->nint && !st; k++) { /* interior variables: their own nodes */
    int p = g->ndp - g->nint + k;
    memset(row, 0, ncol * sizeof(double));
    for (int c = 0; c < dim; c++) row[(size_t)p * dim + c] = g->int_dir[k][c];
    for (size_t e = g->int_ptr[k]; e < g->int_ptr[k + 1] && !st; e++) {
      size_t node = (size_t)g->int_nodes[e];
      if (held && held[node]) continue; /* fixed points win */
      st = emit(user, node, row);
    }
  }
  for (int k = 0; k < 6; k++) free(smag[k]);
  free(row);
  return st;
}

typedef struct {
  double *u;
  size_t ncol;
} dense_rows;

static cgrid_status add_dense(void *user, size_t node, const double *row) {
  dense_rows *d = user;
  for (size_t c = 0; c < d->ncol; c++) d->u[node * d->ncol + c] += row[c];
  return CGRID_SUCCESS;
}

cgrid_status cgrid_design_assemble(const struct cgrid_grid_s *g, const unsigned char *held,
                                   double *u) {
  dense_rows d = {u, (size_t)g->ndp * g->dim};
  return cgrid_design_assemble_rows(g, held, add_dense, &d);
}
