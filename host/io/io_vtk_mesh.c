/* VTK output of meshes: legacy .vtk and XML .vtu (unstructured), .vtp
 * (poly data), .vts (one structured block); ASCII, full precision. The
 * point array "displacement" holds x - x_file. */
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "mesh_impl.h"

typedef cgrid_cellset cellset;

static void xyz_d(int dim, const double *x, size_t p, double *o) {
  for (int k = 0; k < 3; k++) o[k] = k < dim ? x[p * dim + k] : 0.0;
}

static void xyz(const struct cgrid_mesh_s *m, const double *x, size_t p, double *o) {
  xyz_d(m->dim, x, p, o);
}

void cgrid_vtk_legacy(FILE *f, const char *title, int dim, size_t npts, const double *x,
                      const double *x0, const cgrid_cellset *c) {
  fprintf(f, "# vtk DataFile Version 3.0\n%.200s\nASCII\nDATASET UNSTRUCTURED_GRID\n", title);
  fprintf(f, "POINTS %zu double\n", npts);
  for (size_t p = 0; p < npts; p++) {
    double o[3];
    xyz_d(dim, x, p, o);
    fprintf(f, "%.17g %.17g %.17g\n", o[0], o[1], o[2]);
  }
  fprintf(f, "CELLS %zu %zu\n", c->n, c->n + c->off[c->n]);
  for (size_t q = 0; q < c->n; q++) {
    fprintf(f, "%zu", c->off[q + 1] - c->off[q]);
    for (size_t k = c->off[q]; k < c->off[q + 1]; k++) fprintf(f, " %lld", (long long)c->conn[k]);
    fputc('\n', f);
  }
  fprintf(f, "CELL_TYPES %zu\n", c->n);
  for (size_t q = 0; q < c->n; q++) fprintf(f, "%d\n", c->type[q]);
  fprintf(f, "POINT_DATA %zu\nVECTORS displacement double\n", npts);
  for (size_t p = 0; p < npts; p++) {
    double a[3], b[3];
    xyz_d(dim, x, p, a);
    xyz_d(dim, x0, p, b);
    fprintf(f, "%.17g %.17g %.17g\n", a[0] - b[0], a[1] - b[1], a[2] - b[2]);
  }
}

static void xml_points(FILE *f, const struct cgrid_mesh_s *m, const double *x) {
  fprintf(f, "<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n");
  for (size_t p = 0; p < m->npts; p++) {
    double o[3];
    xyz(m, x, p, o);
    fprintf(f, "%.17g %.17g %.17g\n", o[0], o[1], o[2]);
  }
  fprintf(f, "</DataArray></Points>\n");
}

static void xml_pointdata(FILE *f, const struct cgrid_mesh_s *m, const double *x) {
  fprintf(f, "<PointData Vectors=\"displacement\"><DataArray type=\"Float64\" "
             "Name=\"displacement\" NumberOfComponents=\"3\" format=\"ascii\">\n");
  for (size_t p = 0; p < m->npts; p++) {
    double a[3], b[3];
    xyz(m, x, p, a);
    xyz(m, m->x, p, b);
    fprintf(f, "%.17g %.17g %.17g\n", a[0] - b[0], a[1] - b[1], a[2] - b[2]);
  }
  fprintf(f, "</DataArray></PointData>\n");
}

static void xml_cells(FILE *f, const cellset *c, const char *tag, int with_types) {
  fprintf(f, "<%s><DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n", tag);
  for (size_t q = 0; q < c->off[c->n]; q++) fprintf(f, "%lld\n", (long long)c->conn[q]);
  fprintf(f, "</DataArray><DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
  for (size_t e = 0; e < c->n; e++) fprintf(f, "%zu\n", c->off[e + 1]);
  fprintf(f, "</DataArray>\n");
  if (with_types) {
    fprintf(f, "<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
    for (size_t e = 0; e < c->n; e++) fprintf(f, "%d\n", c->type[e]);
    fprintf(f, "</DataArray>\n");
  }
  fprintf(f, "</%s>\n", tag);
}

static const char *ext(const char *path) {
  const char *d = strrchr(path, '.');
  return d ? d + 1 : "";
}

static cgrid_status write_vtk_mesh(const struct cgrid_mesh_s *m, const double *x,
                                   const char *path) {
  const char *e = ext(path);
  int vtu = !strcasecmp(e, "vtu"), vtp = !strcasecmp(e, "vtp"), vts = !strcasecmp(e, "vts"),
      leg = !strcasecmp(e, "vtk");
  CGRID_CHECK(vtu || vtp || vts || leg, CGRID_ERR_INVALID_ARG,
              "%s: VTK output needs the extension .vtk, .vtu, .vtp or .vts", path);
  CGRID_CHECK(!vts || (m->nblocks == 1 && m->bdims), CGRID_ERR_INVALID_ARG,
              "%s: .vts holds one structured block; this mesh has %d (use .vtu)", path, m->nblocks);
  cellset c;
  cgrid_status st = vts ? CGRID_SUCCESS : cgrid_mesh_cellset(m, 0, &c);
  if (st) {
    cgrid_cellset_free(&c);
    return st;
  }
  cgrid_atomic_file af;
  st = cgrid_atomic_open(&af, path);
  if (st) {
    if (!vts) cgrid_cellset_free(&c);
    return st;
  }
  FILE *f = af.f;
  if (leg) {
    char title[300];
    snprintf(title, sizeof title, "cgrid mesh from %.250s", m->path);
    cgrid_vtk_legacy(f, title, m->dim, m->npts, x, m->x, &c);
  } else {
    const char *kind = vtu ? "UnstructuredGrid" : vtp ? "PolyData" : "StructuredGrid";
    fprintf(f, "<?xml version=\"1.0\"?>\n<VTKFile type=\"%s\" version=\"1.0\" "
               "byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<%s", kind, kind);
    if (vts) {
      const int *d = m->bdims[0];
      fprintf(f, " WholeExtent=\"0 %d 0 %d 0 %d\">\n<Piece Extent=\"0 %d 0 %d 0 %d\">\n",
              d[0] - 1, d[1] - 1, d[2] - 1, d[0] - 1, d[1] - 1, d[2] - 1);
    } else if (vtu)
      fprintf(f, ">\n<Piece NumberOfPoints=\"%zu\" NumberOfCells=\"%zu\">\n", m->npts, c.n);
    else {
      size_t nv = 0, nl = 0, np = 0;
      for (size_t q = 0; q < c.n; q++) {
        nv += c.type[q] == 1;
        nl += c.type[q] == 3 || c.type[q] == 4;
        np += c.type[q] != 1 && c.type[q] != 3 && c.type[q] != 4;
      }
      fprintf(f, ">\n<Piece NumberOfPoints=\"%zu\" NumberOfVerts=\"%zu\" NumberOfLines=\"%zu\" "
                 "NumberOfPolys=\"%zu\">\n", m->npts, nv, nl, np);
    }
    xml_pointdata(f, m, x);
    xml_points(f, m, x);
    if (vtu) xml_cells(f, &c, "Cells", 1);
    if (vtp) { /* split the cells by kind */
      const char *tags[3] = {"Verts", "Lines", "Polys"};
      for (int t = 0; t < 3; t++) {
        cellset s = {0, NULL, NULL, NULL};
        s.off = calloc(c.n + 1, sizeof(size_t));
        s.conn = calloc(c.off[c.n] + 1, sizeof(int64_t));
        if (!s.off || !s.conn) {
          free(s.off);
          free(s.conn);
          st = CGRID_ERR(CGRID_ERR_OUT_OF_MEMORY, "%s", path);
          break;
        }
        for (size_t q = 0; q < c.n; q++) {
          int k = c.type[q] == 1 ? 0 : (c.type[q] == 3 || c.type[q] == 4) ? 1 : 2;
          if (k != t) continue;
          size_t len = c.off[q + 1] - c.off[q];
          memcpy(s.conn + s.off[s.n], c.conn + c.off[q], len * sizeof(int64_t));
          s.off[s.n + 1] = s.off[s.n] + len;
          s.n++;
        }
        if (s.n) xml_cells(f, &s, tags[t], 0);
        free(s.off);
        free(s.conn);
      }
    }
    fprintf(f, "</Piece>\n</%s>\n</VTKFile>\n", kind);
  }
  if (!vts) cgrid_cellset_free(&c);
  cgrid_status cst = cgrid_atomic_close(&af, st == CGRID_SUCCESS);
  return st ? st : cst;
}

/* Output only: the extension picks legacy .vtk or the XML kinds. */
const cgrid_format_ops cgrid_format_vtk = {.name = "vtk",
                                           .aliases = "vtu vtp vts",
                                           .extensions = "vtk vtu vtp vts",
                                           .write_file = write_vtk_mesh};
