/* Point location of rigid copies (docs/numerics.md, "Rows: point location
 * of copies"). A grid made by cgrid_grid_copy and a geometry made by
 * cgrid_geometry_copy with the same motion x' = R x + t from the grid and
 * geometry of an association located earlier hold that association's
 * points in the same cells at the same local coordinates: the trilinear
 * map commutes with a rigid motion (its weights sum to 1). The copy takes
 * those cells and coordinates instead of searching. Grids or geometries
 * with coordinates of their own (per-blade files) are located themselves. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "model_impl.h"

#define LOC_TOL 1e-12 /* relative to the source grid's diagonal, as rows (row.c) */

static double box_diagonal(const double *x, size_t n, int dim) {
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY}, s = 0;
  for (size_t q = 0; q < n; q++)
    for (int d = 0; d < dim; d++) {
      lo[d] = fmin(lo[d], x[q * dim + d]);
      hi[d] = fmax(hi[d], x[q * dim + d]);
    }
  for (int d = 0; d < dim; d++) s += (hi[d] - lo[d]) * (hi[d] - lo[d]);
  return sqrt(s);
}

/* y = R x + t to tol at each of n points (2-D: the top-left of R). A check
 * of what the copy's construction made, so that coordinates changed since
 * (or a motion recorded wrongly) fall back to a search. */
static int moved_by(const double *R, const double *t, int dim, size_t n, const double *x,
                    const double *y, double tol) {
  for (size_t q = 0; q < n; q++) {
    const double *a = x + q * dim, *b = y + q * dim;
    for (int r = 0; r < dim; r++) {
      double v = t[r];
      for (int c = 0; c < dim; c++) v += R[3 * r + c] * a[c];
      if (!(fabs(v - b[r]) <= tol)) return 0;
    }
  }
  return 1;
}

/* The earlier association (index < i) whose location association i can
 * take, -1 when none. */
static int source_of(const struct cgrid_model_s *m, int i) {
  const cgrid_assoc *a = &m->assoc[i];
  const struct cgrid_grid_s *g = a->g, *gs = g->copy_src;
  const struct cgrid_geometry_s *p = a->geom, *ps = p->copy_src;
  if (!gs || !ps || gs->dim != g->dim || ps->npts != p->npts ||
      memcmp(gs->n, g->n, sizeof g->n) || memcmp(g->copy_R, p->copy_R, sizeof g->copy_R) ||
      memcmp(g->copy_t, p->copy_t, sizeof g->copy_t))
    return -1; /* not both copies by one motion */
  for (int d = 0; d < 3; d++)
    if (g->periodic[d] != gs->periodic[d]) return -1;
  int j = -1;
  for (int k = 0; k < i && j < 0; k++)
    if (m->assoc[k].g == gs && m->assoc[k].geom == ps && m->assoc[k].loc_src < 0) j = k;
  if (j < 0) return -1;
  const double tol = LOC_TOL * box_diagonal(gs->x, gs->nnodes, gs->dim);
  if (!moved_by(g->copy_R, g->copy_t, g->dim, g->nnodes, gs->x, g->x, tol) ||
      !moved_by(p->copy_R, p->copy_t, p->dim, p->npts, ps->x0, p->x0, tol))
    return -1;
  return j;
}

cgrid_status cgrid_locate_assoc(struct cgrid_model_s *m, int i) {
  cgrid_assoc *a = &m->assoc[i];
  const size_t np = a->geom->npts;
  a->loc_src = -1;
  const char *e = getenv("CGRID_LOCATE_COPIES"); /* 0: every copy searches (tests, benchmarks) */
  int j = e && !strcmp(e, "0") ? -1 : source_of(m, i);
  if (j < 0) return cgrid_locate_points(a->g, np, a->geom->x0, a->cell, a->xi, &a->report);
  const cgrid_assoc *s = &m->assoc[j];
  memcpy(a->cell, s->cell, np * sizeof *a->cell);
  memcpy(a->xi, s->xi, np * a->g->dim * sizeof *a->xi);
  a->report = s->report;
  a->loc_src = j;
  return CGRID_SUCCESS;
}
