/* Legacy VTK output (ASCII, full double precision). Uses the public API. */
#include <math.h>
#include <stdio.h>

#include "mesh_impl.h"

/* The same file as `cgrid deform` writes for a mesh: UNSTRUCTURED_GRID,
 * the geometry's cells (a 2-D curve without cells: VTK_LINE segments) and
 * the point vectors "displacement" (zero for the original). */
cgrid_status cgrid_write_vtk_geometry(cgrid_geometry g, int deformed, const char *path) {
  cgrid_geometry_info in;
  CGRID_CALL(cgrid_geometry_get_info(g, &in));
  const double *x, *x0;
  CGRID_CALL(cgrid_geometry_coords(g, deformed, &x, NULL));
  CGRID_CALL(cgrid_geometry_coords(g, 0, &x0, NULL));
  int nper = 0;
  size_t nc = 0;
  const int64_t *conn = NULL;
  CGRID_CALL(cgrid_geometry_get_cells(g, &nper, &nc, &conn));
  cgrid_cellset c;
  cgrid_status st = conn && nc ? cgrid_cellset_uniform(&c, nper, nc, conn)
                               : cgrid_cellset_points(&c, in.npts, in.dim == 2);
  cgrid_atomic_file af;
  if (!st) st = cgrid_atomic_open(&af, path);
  if (st) {
    cgrid_cellset_free(&c);
    return st;
  }
  char title[300];
  snprintf(title, sizeof title, "cgrid geometry %.200s (%s)", in.name,
           deformed ? "deformed" : "original");
  cgrid_vtk_legacy(af.f, title, in.dim, in.npts, x, x0, &c);
  cgrid_cellset_free(&c);
  return cgrid_atomic_close(&af, 1);
}

cgrid_status cgrid_write_vtk_grid(cgrid_grid g, const char *path) {
  cgrid_grid_info in;
  CGRID_CALL(cgrid_grid_get_info(g, &in));
  const double *x, *pert = NULL;
  CGRID_CALL(cgrid_grid_coords(g, &x));
  if (cgrid_grid_perturbation(g, &pert) != CGRID_SUCCESS) {
    cgrid_error_clear(); /* not built yet: write the grid alone */
    pert = NULL;
  }
  cgrid_atomic_file af;
  CGRID_CALL(cgrid_atomic_open(&af, path));
  FILE *f = af.f;
  fprintf(f, "# vtk DataFile Version 3.0\ncgrid control grid %s\nASCII\nDATASET STRUCTURED_GRID\n",
          in.name);
  fprintf(f, "DIMENSIONS %d %d %d\nPOINTS %zu double\n", in.n[0], in.n[1], in.n[2], in.nnodes);
  for (size_t n = 0; n < in.nnodes; n++)
    fprintf(f, "%.17g %.17g %.17g\n", x[n * in.dim], x[n * in.dim + 1],
            in.dim == 3 ? x[n * in.dim + 2] : 0.0);
  if (pert) {
    fprintf(f, "POINT_DATA %zu\nVECTORS perturbation double\n", in.nnodes);
    for (size_t n = 0; n < in.nnodes; n++)
      fprintf(f, "%.17g %.17g %.17g\n", pert[n * in.dim], pert[n * in.dim + 1],
              in.dim == 3 ? pert[n * in.dim + 2] : 0.0);
    fprintf(f, "SCALARS magnitude double 1\nLOOKUP_TABLE default\n");
    for (size_t n = 0; n < in.nnodes; n++) {
      double s = 0;
      for (int c = 0; c < in.dim; c++) s += pert[n * in.dim + c] * pert[n * in.dim + c];
      fprintf(f, "%.17g\n", sqrt(s));
    }
  }
  return cgrid_atomic_close(&af, 1);
}
