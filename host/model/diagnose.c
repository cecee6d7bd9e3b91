/* Diagnostics for users setting up design variables: blocking, the reach of
 * each variable, and the gap between two surfaces. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "model_impl.h"

/* Grid neighbour of node (ijk) in direction d with periodic wrap and
 * Neumann mirror; -1 past a Dirichlet end. */
static long neighbor(const struct cgrid_grid_s *g, const int *ijk, int d) {
  int a = d / 2, side = d % 2, idx[3] = {ijk[0], ijk[1], ijk[2]}, n = g->n[a];
  int neu = !g->periodic[a] && g->face[2 * a + side] == CGRID_FACE_NEUMANN;
  if (side == 0) {
    if (idx[a] > 0) idx[a]--;
    else if (g->periodic[a]) idx[a] = n - 1;
    else if (neu) idx[a] = 1;
    else return -1;
  } else {
    if (idx[a] < n - 1) idx[a]++;
    else if (g->periodic[a]) idx[a] = 0;
    else if (neu) idx[a] = n - 2;
    else return -1;
  }
  return idx[0] + (long)g->n[0] * (idx[1] + (long)g->n[1] * idx[2]);
}

/* Dirichlet nodes as the smoother makes them: non-periodic, non-Neumann
 * ends, and the internal ones. */
static int is_dirichlet(const struct cgrid_grid_s *g, size_t node, const int *ijk) {
  if (g->dirichlet[node] || (g->imask && g->imask[node])) return 1;
  for (int a = 0; a < g->dim; a++) {
    if (g->periodic[a]) continue;
    if ((ijk[a] == 0 && g->face[2 * a] != CGRID_FACE_NEUMANN) ||
        (ijk[a] == g->n[a] - 1 && g->face[2 * a + 1] != CGRID_FACE_NEUMANN))
      return 1;
  }
  return 0;
}

cgrid_status cgrid_model_blocked_dvs(cgrid_model m, unsigned char *blocked, size_t ndv,
                                     size_t *nblocked) {
  CGRID_CHECK(m && m->prepared, CGRID_ERR_STATE, "model is not prepared or built");
  CGRID_CHECK(blocked && ndv == (size_t)m->ndv, CGRID_ERR_INVALID_ARG,
              "blocked flags need %d entries, got %zu", m->ndv, ndv);
  unsigned char *dp_ok;
  CGRID_CALL(cgrid_calloc(m->ndp_total ? m->ndp_total : 1, 1, &dp_ok));
  cgrid_status st = CGRID_SUCCESS;
  for (int gi = 0; gi < m->ngrids && !st; gi++) {
    struct cgrid_grid_s *g = m->grids[gi];
    size_t nn = g->nnodes, ncol = (size_t)g->ndp * g->dim;
    if (!g->ndp) continue;
    double *u = NULL;
    unsigned char *target = NULL, *seen = NULL;
    size_t *queue = NULL;
    st = cgrid_calloc(nn * ncol, sizeof(double), &u);
    if (!st) st = cgrid_calloc(nn, 1, &target);
    if (!st) st = cgrid_calloc(nn, 1, &seen);
    if (!st) st = cgrid_calloc(nn, sizeof(size_t), &queue);
    if (!st) st = cgrid_design_assemble(g, g->dirichlet, u);
    /* nodes whose values reach moving points: corners of the cells
     * holding them */
    for (int a = 0; a < m->nassoc && !st; a++) {
      cgrid_assoc *as = &m->assoc[a];
      if (as->g != g || !as->moves) continue;
      for (size_t p = 0; p < as->geom->npts; p++) {
        if (as->cell[p] < 0) continue;
        size_t corner[8];
        cgrid_grid_cell_corners(g, (size_t)as->cell[p], corner);
        for (int k = 0; k < (1 << g->dim); k++) target[corner[k]] = 1;
      }
    }
    for (int p = 0; p < g->ndp && !st; p++) {
      memset(seen, 0, nn);
      size_t head = 0, tail = 0;
      int ok = 0;
      for (size_t node = 0; node < nn; node++) { /* the variable's boundary data */
        int any = 0;
        for (int c = 0; c < g->dim; c++) any |= u[node * ncol + (size_t)p * g->dim + c] != 0;
        if (!any) continue;
        seen[node] = 1;
        ok |= target[node];
        queue[tail++] = node;
      }
      while (head < tail && !ok) { /* through unknown nodes only */
        size_t node = queue[head++];
        int ijk[3] = {(int)(node % g->n[0]), (int)((node / g->n[0]) % g->n[1]),
                      (int)(node / ((size_t)g->n[0] * g->n[1]))};
        for (int d = 0; d < 2 * g->dim; d++) {
          long nb = neighbor(g, ijk, d);
          if (nb < 0 || seen[nb]) continue;
          int nijk[3] = {(int)(nb % g->n[0]), (int)((nb / g->n[0]) % g->n[1]),
                         (int)(nb / ((size_t)g->n[0] * g->n[1]))};
          if (is_dirichlet(g, (size_t)nb, nijk)) continue;
          seen[nb] = 1;
          ok |= target[nb];
          queue[tail++] = (size_t)nb;
        }
      }
      dp_ok[g->dv0 + p] = (unsigned char)ok;
    }
    free(u);
    free(target);
    free(seen);
    free(queue);
  }
  size_t count = 0;
  for (int k = 0; k < m->ndv && !st; k++) {
    int any = 0, grid_dv = 0;
    for (int q = 0; q < m->ndp_total; q++)
      for (size_t e = m->lptr[q]; e < m->lptr[q + 1]; e++)
        if (m->lk[e] == k) {
          grid_dv = 1;
          any |= dp_ok[q];
        }
    blocked[k] = grid_dv && !any;
    count += blocked[k];
  }
  free(dp_ok);
  if (nblocked) *nblocked = count;
  return st;
}

cgrid_status cgrid_model_dv_reach(cgrid_model m, cgrid_geometry geom, double *reach, size_t ndv) {
  CGRID_CHECK(m && m->built && geom && reach && ndv == (size_t)m->ndv, CGRID_ERR_INVALID_ARG,
              "needs a built model, a geometry and %d outputs", m ? m->ndv : 0);
  size_t rows = geom->npts * geom->dim;
  double *J;
  CGRID_CALL(cgrid_calloc(rows * ndv + 1, sizeof(double), &J));
  cgrid_status st = cgrid_model_jacobian(m, geom, J, rows * ndv);
  for (size_t k = 0; k < ndv && !st; k++) {
    double best = 0;
    for (size_t p = 0; p < geom->npts; p++) {
      double s = 0;
      for (int c = 0; c < geom->dim; c++) s += pow(J[(p * geom->dim + c) * ndv + k], 2);
      best = fmax(best, sqrt(s));
    }
    reach[k] = best;
  }
  free(J);
  return st;
}

cgrid_status cgrid_model_min_gap(cgrid_model m, cgrid_geometry geom, size_t na, const int64_t *a,
                                 size_t nb, const int64_t *b, const double *D, size_t ndv,
                                 double *gap) {
  CGRID_CHECK(m && m->built && geom && a && b && na && nb && gap, CGRID_ERR_INVALID_ARG,
              "needs a built model, a geometry, two non-empty subsets and an output");
  for (size_t i = 0; i < na; i++)
    CGRID_CHECK(a[i] >= 0 && (size_t)a[i] < geom->npts, CGRID_ERR_INVALID_ARG,
                "subset point %lld out of range", (long long)a[i]);
  for (size_t i = 0; i < nb; i++)
    CGRID_CHECK(b[i] >= 0 && (size_t)b[i] < geom->npts, CGRID_ERR_INVALID_ARG,
                "subset point %lld out of range", (long long)b[i]);
  CGRID_CALL(cgrid_model_deform(m, D, ndv));
  const double *x = geom->x;
  double best = INFINITY;
  for (size_t i = 0; i < na; i++)
    for (size_t j = 0; j < nb; j++) {
      if (a[i] == b[j]) continue; /* a shared point (e.g. the leading edge) */
      double d = 0;
      for (int c = 0; c < geom->dim; c++) d += pow(x[a[i] * geom->dim + c] - x[b[j] * geom->dim + c], 2);
      best = fmin(best, d);
    }
  *gap = sqrt(best);
  return CGRID_SUCCESS;
}
