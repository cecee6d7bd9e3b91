/* The Jacobian dx/dD assembled directly: for each control-grid
 * association, interpolation weights times table rows, mapped through the
 * linking; for each FFD association, basis values times the box axes. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "model_impl.h"

/* Without tables: column k is the JVP with unit vector k (one solve each). */
static cgrid_status jacobian_by_jvp(cgrid_model m, cgrid_geometry geom, double *J) {
  const size_t nr = geom->npts * geom->dim;
  const int ndv = m->ndv;
  double *e, *col;
  CGRID_CALL(cgrid_calloc((size_t)ndv + nr, sizeof(double), &e));
  col = e + ndv;
  cgrid_status st = CGRID_SUCCESS;
  for (int k = 0; k < ndv && !st; k++) {
    e[k] = 1;
    st = cgrid_model_jvp(m, geom, e, (size_t)ndv, col, nr);
    e[k] = 0;
    for (size_t r = 0; r < nr && !st; r++) J[r * ndv + k] = col[r];
    if (m->progress) m->progress("jacobian", (k + 1.0) / ndv, m->progress_user);
  }
  free(e);
  return st;
}

cgrid_status cgrid_model_jacobian(cgrid_model m, cgrid_geometry geom, double *J, size_t n) {
  CGRID_CHECK(m && m->built, CGRID_ERR_STATE, "model is not built");
  CGRID_CHECK(geom && geom->model == m && J, CGRID_ERR_INVALID_ARG,
              "geometry or output is NULL or of another model");
  const int dim = geom->dim, ndv = m->ndv;
  CGRID_CHECK(n == geom->npts * dim * (size_t)ndv, CGRID_ERR_INVALID_ARG,
              "Jacobian of '%s' has %zu x %d = %zu entries; %zu given", geom->name,
              geom->npts * dim, ndv, geom->npts * dim * (size_t)ndv, n);
  memset(J, 0, n * sizeof(double));
  for (int a = 0; a < m->nassoc; a++)
    if (m->assoc[a].geom == geom && m->assoc[a].moves &&
        (m->assoc[a].g->table_free || m->assoc[a].g->keep)) /* keep: collective JVPs */
      return jacobian_by_jvp(m, geom, J);
  double *row;
  CGRID_CALL(cgrid_calloc(m->ndp_total ? m->ndp_total : 1, sizeof(double), &row));
  for (int a = 0; a < m->nassoc; a++) {
    cgrid_assoc *as = &m->assoc[a];
    if (as->geom != geom || !as->moves) continue;
    struct cgrid_grid_s *g = as->g;
    const size_t ncol = (size_t)g->ndp;
    const double *T;
    cgrid_status st = cgrid_row_table(g, &T); /* a row's copy: the lead's, turned */
    if (st) {
      free(row);
      return st;
    }
    for (size_t p = 0; p < geom->npts; p++) {
      if (as->cell[p] < 0) continue;
      size_t corner[8];
      double w[8];
      cgrid_grid_cell_corners(g, (size_t)as->cell[p], corner);
      cgrid_cell_weights(dim, as->xi + p * dim, w);
      for (int c = 0; c < dim; c++) {
        for (size_t q = 0; q < ncol; q++) {
          double v = 0;
          for (int k = 0; k < (1 << dim); k++) v += w[k] * T[(corner[k] * ncol + q) * dim + c];
          row[q] = v;
        }
        cgrid_link_transpose(m, g->dv0, g->ndp, row, J + (p * dim + c) * ndv);
      }
    }
  }
  free(row);
  for (int a = 0; a < m->nffd_assoc; a++) {
    cgrid_ffd_assoc *fa = &m->ffd_assoc[a];
    if (fa->geom != geom) continue;
    const struct cgrid_ffd_s *f = fa->f;
    size_t ncp = cgrid_ffd_ncp(f);
    for (size_t p = 0; p < geom->npts; p++) {
      if (!fa->in[p]) continue;
      double b[3][64];
      for (int c = 0; c < 3; c++)
        cgrid_ffd_basis1d(f->basis, f->n[c], f->degree[c], fa->u[3 * p + c], b[c]);
      for (size_t q = 0; q < ncp; q++) {
        double B = b[0][q / (f->n[1] * f->n[2])] * b[1][(q / f->n[2]) % f->n[1]] * b[2][q % f->n[2]];
        for (int c = 0; c < 3; c++) /* d x_r / d mu_{c,q} = B R[r][c] L_c */
          for (int r = 0; r < 3; r++)
            J[(p * 3 + r) * ndv + f->dv0 + c * ncp + q] += B * f->R[3 * r + c] * f->length[c];
      }
    }
  }
  return CGRID_SUCCESS;
}
