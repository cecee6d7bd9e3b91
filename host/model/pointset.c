/* Point sets added to a built model: a geometry located once in the grids
 * that move it, with the same interpolation data and device buffers a
 * geometry of the build gets, so deform, JVP, VJP and the Jacobian treat
 * both alike (and give the same bits for the same points). */
#include <stdlib.h>
#include <string.h>

#include "model_impl.h"

/* Undo a partly added point set: its associations (the last ones) and the
 * geometry (the last one). */
static void drop_last(struct cgrid_model_s *m, int nassoc0) {
  for (int i = nassoc0; i < m->nassoc; i++) {
    free(m->assoc[i].cell);
    free(m->assoc[i].xi);
    cgrid_interp_free(m->ctx, &m->assoc[i].ip);
  }
  m->nassoc = nassoc0;
  cgrid_geometry_free(m->ctx, m->geoms[--m->ngeoms]);
}

static cgrid_status locate_in(struct cgrid_model_s *m, cgrid_assoc *a) {
  size_t np = a->geom->npts;
  CGRID_CALL(cgrid_calloc(np, sizeof(int64_t), &a->cell));
  CGRID_CALL(cgrid_calloc(np * a->g->dim, sizeof(double), &a->xi));
  CGRID_CALL(cgrid_locate_points(a->g, np, a->geom->x0, a->cell, a->xi, &a->report));
  a->report.fixed_nodes = a->g->nfixed_nodes;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_add_points(cgrid_model m, const char *name, int dim, size_t npts,
                                    const double *coords, size_t ncoords, int ngrids,
                                    const cgrid_grid *grids, cgrid_geometry *out) {
  CGRID_CHECK(m && out, CGRID_ERR_INVALID_ARG, "model or output handle is NULL");
  *out = NULL;
  CGRID_CHECK(m->built, CGRID_ERR_STATE, "model is not built (call cgrid_model_build first)");
  CGRID_CHECK(ngrids >= 0 && (ngrids == 0 || grids), CGRID_ERR_INVALID_ARG,
              "point set '%s': grid list is NULL", name ? name : "");
  for (int i = 0; i < ngrids; i++) {
    CGRID_CHECK(grids[i] && grids[i]->model == m, CGRID_ERR_INVALID_ARG,
                "point set '%s': grid %d is NULL or of another model", name ? name : "", i);
    CGRID_CHECK(grids[i]->dim == dim, CGRID_ERR_INVALID_ARG,
                "point set '%s' is %d-D but control grid '%s' is %d-D", name ? name : "", dim,
                grids[i]->name, grids[i]->dim);
  }
  cgrid_geometry g;
  CGRID_CALL(cgrid_geometry_new(m, name, dim, npts, coords, ncoords, &g));
  int nassoc0 = m->nassoc, n = ngrids ? ngrids : m->ngrids;
  cgrid_status st = CGRID_SUCCESS;
  size_t in_some = 0;
  for (int i = 0; i < n && !st; i++) {
    cgrid_grid gr = ngrids ? grids[i] : m->grids[i];
    if (gr->dim != dim) continue;
    if ((st = cgrid_assoc_add(m, gr, g, 1))) break;
    cgrid_assoc *a = &m->assoc[m->nassoc - 1];
    st = locate_in(m, a);
    size_t located = st ? 0 : a->report.inside + a->report.on_face;
    if (!st && !located && ngrids)
      st = CGRID_ERR(CGRID_ERR_NO_POINTS,
                     "point set '%s' has no point inside control grid '%s' (%zu points, all "
                     "outside)",
                     name, gr->name, npts);
    if (!st && !located) { /* every grid: keep only those holding a point */
      free(a->cell);
      free(a->xi);
      m->nassoc--;
      continue;
    }
    in_some += located;
    if (!st) st = cgrid_interp_setup(m, a);
  }
  if (!st && !in_some)
    st =
        CGRID_ERR(CGRID_ERR_NO_POINTS, "point set '%s' has no point inside any control grid", name);
  if (!st) st = cgrid_geometry_buffers(m, g);
  if (st) {
    drop_last(m, nassoc0);
    return st;
  }
  *out = g;
  return CGRID_SUCCESS;
}
