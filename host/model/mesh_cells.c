/* The cells of a mesh as one list of VTK cells: what VTK output writes and
 * what the element-quality check rates. */
#include <stdlib.h>
#include <string.h>

#include "mesh_impl.h"

static int vtk_type(int nper) {
  switch (nper) {
    case 1:
      return 1; /* vertex */
    case 2:
      return 3; /* line */
    case 3:
      return 5; /* triangle */
    case 4:
      return 9; /* quad (a 3-D mesh of 4-node cells here is a surface) */
    case 8:
      return 12; /* hexahedron */
    default:
      return 7; /* polygon */
  }
}

cgrid_status cgrid_cellset_uniform(cgrid_cellset *c, int nper, size_t n, const int64_t *conn) {
  memset(c, 0, sizeof *c);
  c->n = n;
  CGRID_CALL(cgrid_calloc(c->n, sizeof(int), &c->type));
  CGRID_CALL(cgrid_calloc(c->n + 1, sizeof(size_t), &c->off));
  CGRID_CALL(cgrid_calloc(c->n * nper + 1, sizeof(int64_t), &c->conn));
  for (size_t e = 0; e < c->n; e++) {
    c->type[e] = vtk_type(nper);
    c->off[e + 1] = c->off[e] + nper;
  }
  memcpy(c->conn, conn, c->n * nper * sizeof(int64_t));
  return CGRID_SUCCESS;
}

/* A curve as npts-1 two-point lines (VTK_LINE, which every reader takes;
 * meshio refuses the poly-line), else vertices. */
cgrid_status cgrid_cellset_points(cgrid_cellset *c, size_t npts, int curve) {
  memset(c, 0, sizeof *c);
  int line = curve && npts >= 2;
  c->n = line ? npts - 1 : npts;
  CGRID_CALL(cgrid_calloc(c->n, sizeof(int), &c->type));
  CGRID_CALL(cgrid_calloc(c->n + 1, sizeof(size_t), &c->off));
  CGRID_CALL(cgrid_calloc(line ? 2 * c->n + 1 : npts + 1, sizeof(int64_t), &c->conn));
  for (size_t e = 0; e < c->n; e++) {
    c->type[e] = line ? 3 : 1;
    c->off[e + 1] = c->off[e] + (line ? 2 : 1);
    c->conn[c->off[e]] = (int64_t)e;
    if (line) c->conn[c->off[e] + 1] = (int64_t)e + 1;
  }
  return CGRID_SUCCESS;
}

cgrid_status cgrid_mesh_cellset(const struct cgrid_mesh_s *m, int any_blocks, cgrid_cellset *c) {
  memset(c, 0, sizeof *c);
  if (m->nelem) {
    c->n = m->nelem;
    CGRID_CALL(cgrid_calloc(c->n, sizeof(int), &c->type));
    CGRID_CALL(cgrid_calloc(c->n + 1, sizeof(size_t), &c->off));
    CGRID_CALL(cgrid_calloc(m->eoff[m->nelem] + 1, sizeof(int64_t), &c->conn));
    memcpy(c->type, m->etype, c->n * sizeof(int));
    memcpy(c->off, m->eoff, (c->n + 1) * sizeof(size_t));
    memcpy(c->conn, m->enodes, m->eoff[m->nelem] * sizeof(int64_t));
    return CGRID_SUCCESS;
  }
  if (m->conn && m->ncells) return cgrid_cellset_uniform(c, m->nper, m->ncells, m->conn);
  size_t cap = 0;
  if (m->nblocks && m->bdims &&
      (any_blocks || (cgrid_format_flags(m->format) & CGRID_FORMAT_BLOCK_CELLS))) {
    for (int b = 0; b < m->nblocks; b++) {
      const int *d = m->bdims[b];
      cap +=
          (size_t)(d[0] > 1 ? d[0] - 1 : 1) * (d[1] > 1 ? d[1] - 1 : 1) * (d[2] > 1 ? d[2] - 1 : 1);
    }
    CGRID_CALL(cgrid_calloc(cap, sizeof(int), &c->type));
    CGRID_CALL(cgrid_calloc(cap + 1, sizeof(size_t), &c->off));
    CGRID_CALL(cgrid_calloc(cap * 8 + 1, sizeof(int64_t), &c->conn));
    size_t base = 0;
    for (int b = 0; b < m->nblocks; b++) {
      const int *d = m->bdims[b];
      int axes[3], na = 0;
      for (int a = 0; a < 3; a++)
        if (d[a] > 1) axes[na++] = a;
      size_t stride[3] = {1, (size_t)d[0], (size_t)d[0] * d[1]};
      int lim[3] = {1, 1, 1};
      for (int q = 0; q < na; q++) lim[q] = d[axes[q]] - 1;
      for (int k = 0; k < lim[2]; k++)
        for (int j = 0; j < lim[1]; j++)
          for (int i = 0; i < lim[0]; i++) {
            size_t o = base + i * (na > 0 ? stride[axes[0]] : 0) +
                       j * (na > 1 ? stride[axes[1]] : 0) + k * (na > 2 ? stride[axes[2]] : 0);
            size_t s0 = na > 0 ? stride[axes[0]] : 0, s1 = na > 1 ? stride[axes[1]] : 0,
                   s2 = na > 2 ? stride[axes[2]] : 0;
            int64_t v[8] = {(int64_t)o,
                            (int64_t)(o + s0),
                            (int64_t)(o + s0 + s1),
                            (int64_t)(o + s1),
                            (int64_t)(o + s2),
                            (int64_t)(o + s0 + s2),
                            (int64_t)(o + s0 + s1 + s2),
                            (int64_t)(o + s1 + s2)};
            int nv = na == 3 ? 8 : na == 2 ? 4 : 2;
            c->type[c->n] = na == 3 ? 12 : na == 2 ? 9 : 3;
            memcpy(c->conn + c->off[c->n], v, nv * sizeof(int64_t));
            c->off[c->n + 1] = c->off[c->n] + nv;
            c->n++;
          }
      base += (size_t)d[0] * d[1] * d[2];
    }
    return CGRID_SUCCESS;
  }
  /* points only: a 2-D curve as lines, else vertices */
  return cgrid_cellset_points(c, m->npts,
                              m->dim == 2 && (cgrid_format_flags(m->format) & CGRID_FORMAT_CURVE));
}

void cgrid_cellset_free(cgrid_cellset *c) {
  free(c->type);
  free(c->off);
  free(c->conn);
  memset(c, 0, sizeof *c);
}
