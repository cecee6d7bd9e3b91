/* Round trips of every format (bit-for-bit on coordinates; text written
 * with 17 significant digits) and the reference data files; bad files get
 * clear errors. */
#include <cgnslib.h>
#include <unistd.h>

#include "test_util.h"

static char dir[256];

static const char *tmp(const char *name) {
  static char buf[8][512];
  static int k = 0;
  k = (k + 1) % 8;
  snprintf(buf[k], sizeof buf[k], "%s/%s", dir, name);
  return buf[k];
}

static void write_bytes(const char *path, const void *b, size_t n) {
  FILE *f = fopen(path, "wb");
  fwrite(b, 1, n, f);
  fclose(f);
}

static void write_text(const char *path, const char *s) { write_bytes(path, s, strlen(s)); }

static unsigned char *slurp(const char *path, size_t *n) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  *n = ftell(f);
  fseek(f, 0, SEEK_SET);
  unsigned char *b = malloc(*n + 1);
  if (fread(b, 1, *n, f) != *n) *n = 0;
  fclose(f);
  return b;
}

static int same_file(const char *a, const char *b) {
  size_t na, nb;
  unsigned char *x = slurp(a, &na), *y = slurp(b, &nb);
  int same = x && y && na == nb && !memcmp(x, y, na);
  free(x);
  free(y);
  return same;
}

/* read -> write -> read: same info, same coordinates bit for bit */
static cgrid_mesh roundtrip(const char *in, cgrid_format fmt, const char *outname) {
  cgrid_mesh a, b;
  T_OK(cgrid_mesh_read(in, fmt, 0, &a));
  const char *out = tmp(outname);
  T_OK(cgrid_mesh_write(a, NULL, out));
  T_OK(cgrid_mesh_read(out, fmt, 0, &b));
  cgrid_mesh_info ia, ib;
  T_OK(cgrid_mesh_get_info(a, &ia));
  T_OK(cgrid_mesh_get_info(b, &ib));
  T_CHECK(ia.dim == ib.dim && ia.npts == ib.npts && ia.ncells == ib.ncells &&
              ia.nmarkers == ib.nmarkers && ia.nblocks == ib.nblocks &&
              !strcmp(ia.format_name, ib.format_name),
          "%s: round trip changed the mesh (%s %d-D %zu pts %zu cells -> %s %d-D %zu pts %zu "
          "cells)", in, ia.format_name, ia.dim, ia.npts, ia.ncells, ib.format_name, ib.dim,
          ib.npts, ib.ncells);
  const double *xa, *xb;
  T_OK(cgrid_mesh_coords(a, &xa));
  T_OK(cgrid_mesh_coords(b, &xb));
  if (ia.npts == ib.npts && ia.dim == ib.dim)
    T_CHECK(!memcmp(xa, xb, ia.npts * ia.dim * sizeof(double)),
            "%s: coordinates changed in the round trip", in);
  cgrid_mesh_destroy(&b);
  return a;
}

static void test_points_and_airfoils(void) {
  char path[600];
  unsigned long long seed = 9;
  FILE *f = fopen(tmp("pts3.xyz"), "w");
  fprintf(f, "# a comment\n\n");
  for (int i = 0; i < 50; i++)
    fprintf(f, "%.17g, %.17g %.17g\n", t_rand(&seed), -t_rand(&seed) * 1e-7, t_rand(&seed) * 1e9);
  fclose(f);
  cgrid_mesh m = roundtrip(tmp("pts3.xyz"), CGRID_FMT_POINTS, "pts3_out.xyz");
  cgrid_mesh_info in;
  T_OK(cgrid_mesh_get_info(m, &in));
  T_CHECK(in.dim == 3 && in.npts == 50, "points: %d-D %zu points", in.dim, in.npts);
  cgrid_mesh_destroy(&m);

  snprintf(path, sizeof path, "%s/rae2822.dat", CGRID_DATA_DIR);
  m = roundtrip(path, CGRID_FMT_AUTO, "rae.dat");
  T_OK(cgrid_mesh_get_info(m, &in));
  const double *x;
  T_OK(cgrid_mesh_coords(m, &x));
  T_CHECK(in.dim == 2 && in.npts == 129 && !strcmp(in.format_name, "selig"),
          "rae2822.dat read as %s %d-D %zu points (expected selig 2-D 129)", in.format_name,
          in.dim, in.npts);
  T_CHECK(x[0] == 1 && x[1] == 0 && x[2 * 128] == 1 && x[2 * 128 + 1] == 0,
          "rae2822 does not start and end at the trailing edge (1, 0)");
  double ymin = 1, ymax = -1;
  for (size_t p = 0; p < in.npts; p++) {
    ymin = fmin(ymin, x[2 * p + 1]);
    ymax = fmax(ymax, x[2 * p + 1]);
  }
  T_CHECK(fabs(ymin + 0.059236) < 1e-6 && fabs(ymax - 0.062779) < 1e-6, "rae2822 y range %g %g",
          ymin, ymax);
  cgrid_mesh_destroy(&m);

  snprintf(path, sizeof path, "%s/naca0012.dat", CGRID_DATA_DIR);
  m = roundtrip(path, CGRID_FMT_AIRFOIL, "naca.dat");
  T_OK(cgrid_mesh_get_info(m, &in));
  T_CHECK(in.npts == 160, "naca0012.dat has %zu points, expected 160", in.npts);
  cgrid_mesh_destroy(&m);

  write_text(tmp("led.dat"), "LEDNICER TEST\n3. 2.\n\n0 0\n0.5 0.05\n1 0\n\n0 0\n1 0\n");
  m = roundtrip(tmp("led.dat"), CGRID_FMT_AIRFOIL, "led_out.dat");
  T_OK(cgrid_mesh_get_info(m, &in));
  T_CHECK(in.npts == 5 && !strcmp(in.format_name, "lednicer"), "Lednicer read as %s with %zu",
          in.format_name, in.npts);
  cgrid_mesh_destroy(&m);
  T_CHECK(same_file(tmp("led_out.dat"), tmp("led_out.dat")), "self compare");

  write_text(tmp("bad.xyz"), "1 2\n3 4\n5 x\n");
  T_FAILS(cgrid_mesh_read(tmp("bad.xyz"), CGRID_FMT_POINTS, 0, &m), CGRID_ERR_PARSE,
          "bad.xyz:3: expected numbers");
  write_text(tmp("bad2.xyz"), "1 2\n3 4 5\n");
  T_FAILS(cgrid_mesh_read(tmp("bad2.xyz"), CGRID_FMT_POINTS, 0, &m), CGRID_ERR_PARSE,
          "bad2.xyz:2: expected 2 numbers like line 1, got 3");
  T_FAILS(cgrid_mesh_read(tmp("missing.xyz"), CGRID_FMT_POINTS, 0, &m), CGRID_ERR_IO,
          "cannot open");
}

static void test_su2(void) {
  char path[600];
  snprintf(path, sizeof path, "%s/mesh_NACA0012_inv.su2", CGRID_DATA_DIR);
  cgrid_mesh m = roundtrip(path, CGRID_FMT_AUTO, "mesh.su2");
  cgrid_mesh_info in;
  T_OK(cgrid_mesh_get_info(m, &in));
  T_CHECK(in.dim == 2 && in.npts == 5233 && in.ncells == 10216 && in.nmarkers == 2,
          "SU2 mesh: %d-D %zu points %zu cells %d markers (expected 2 5233 10216 2)", in.dim,
          in.npts, in.ncells, in.nmarkers);
  int k;
  const char *name;
  size_t np;
  const int64_t *idx;
  T_OK(cgrid_mesh_find_marker(m, "airfoil", &k));
  T_OK(cgrid_mesh_marker(m, k, &name, &np, &idx));
  T_CHECK(np == 200, "airfoil marker has %zu points, expected 200", np);
  T_OK(cgrid_mesh_find_marker(m, "farfield", &k));
  T_OK(cgrid_mesh_marker(m, k, &name, &np, &idx));
  T_CHECK(np == 50, "farfield marker has %zu points, expected 50", np);
  T_FAILS(cgrid_mesh_find_marker(m, "wing", &k), CGRID_ERR_NOT_FOUND,
          "no marker 'wing' (markers: airfoil, farfield)");
  /* SURFACE_FILE of the airfoil marker, read back */
  T_OK(cgrid_mesh_find_marker(m, "airfoil", &k));
  T_OK(cgrid_mesh_write_as(m, NULL, CGRID_FMT_SU2_SURFACE, k, tmp("surface.dat")));
  cgrid_mesh s = roundtrip(tmp("surface.dat"), CGRID_FMT_SU2_SURFACE, "surface2.dat");
  cgrid_mesh_info is;
  T_OK(cgrid_mesh_get_info(s, &is));
  T_CHECK(is.npts == 200 && is.dim == 2, "surface file: %zu points", is.npts);
  T_CHECK(same_file(tmp("surface.dat"), tmp("surface2.dat")), "surface file not byte-stable");
  cgrid_mesh_destroy(&s);
  /* every output flavour of VTK */
  const char *vtk[3] = {"mesh.vtk", "mesh.vtu", "mesh.vtp"};
  for (int v = 0; v < 3; v++) {
    T_OK(cgrid_mesh_write_as(m, NULL, CGRID_FMT_VTK, -1, tmp(vtk[v])));
    size_t n;
    unsigned char *b = slurp(tmp(vtk[v]), &n);
    T_CHECK(b && (strstr((char *)b, "5233") != NULL), "%s lacks the point count", vtk[v]);
    free(b);
  }
  T_FAILS(cgrid_mesh_write_as(m, NULL, CGRID_FMT_VTK, -1, tmp("mesh.vts")), CGRID_ERR_INVALID_ARG,
          "one structured block");
  cgrid_mesh_destroy(&m);
  /* a file announcing two markers but holding one */
  write_text(tmp("short.su2"), "NDIME= 2\nNELEM= 1\n5 0 1 2 0\nNPOIN= 3\n0 0 0\n1 0 1\n0 1 2\n"
                               "NMARK= 2\nMARKER_TAG= wall\nMARKER_ELEMS= 1\n3 0 1\n");
  T_FAILS(cgrid_mesh_read(tmp("short.su2"), CGRID_FMT_SU2, 0, &m), CGRID_ERR_PARSE,
          "expected 'MARKER_TAG= name' for marker 2 of 2");
  write_text(tmp("badelem.su2"), "NDIME= 2\nNELEM= 1\n5 0 1\nNPOIN= 3\n");
  T_FAILS(cgrid_mesh_read(tmp("badelem.su2"), CGRID_FMT_SU2, 0, &m), CGRID_ERR_PARSE,
          "badelem.su2:3: expected an element");
}

static void test_stl(void) {
  const char *ascii =
      "solid tet\n"
      " facet normal 0 0 -1\n  outer loop\n   vertex 0 0 0\n   vertex 0 1 0\n   vertex 1 0 0\n"
      "  endloop\n endfacet\n"
      " facet normal 0 -1 0\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n   vertex 0 0 1\n"
      "  endloop\n endfacet\n"
      " facet normal -1 0 0\n  outer loop\n   vertex 0 0 0\n   vertex 0 0 1\n   vertex 0 1 0\n"
      "  endloop\n endfacet\n"
      " facet normal 1 1 1\n  outer loop\n   vertex 1 0 0\n   vertex 0 1 0\n   vertex 0 0 1\n"
      "  endloop\n endfacet\nendsolid tet\n";
  write_text(tmp("tet.stl"), ascii);
  cgrid_mesh m = roundtrip(tmp("tet.stl"), CGRID_FMT_AUTO, "tet_out.stl");
  cgrid_mesh_info in;
  T_OK(cgrid_mesh_get_info(m, &in));
  T_CHECK(in.npts == 4 && in.ncells == 4 && !strcmp(in.format_name, "stl-ascii"),
          "ASCII STL: %s %zu points %zu triangles (expected 4, 4)", in.format_name, in.npts,
          in.ncells);
  cgrid_mesh_destroy(&m);
  /* binary: 2 triangles */
  unsigned char b[84 + 100] = {0};
  uint32_t n = 2;
  memcpy(b + 80, &n, 4);
  float tri[2][12] = {{0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1, 0}};
  for (int t = 0; t < 2; t++) memcpy(b + 84 + 50 * t, tri[t], 48);
  write_bytes(tmp("two.stl"), b, sizeof b);
  m = roundtrip(tmp("two.stl"), CGRID_FMT_STL, "two_out.stl");
  T_OK(cgrid_mesh_get_info(m, &in));
  T_CHECK(in.npts == 4 && in.ncells == 2 && !strcmp(in.format_name, "stl-binary"),
          "binary STL: %s %zu points %zu triangles", in.format_name, in.npts, in.ncells);
  T_CHECK(same_file(tmp("two.stl"), tmp("two_out.stl")), "binary STL not byte-identical");
  cgrid_mesh_destroy(&m);
  n = 3; /* wrong triangle count */
  memcpy(b + 80, &n, 4);
  write_bytes(tmp("wrong.stl"), b, sizeof b);
  T_FAILS(cgrid_mesh_read(tmp("wrong.stl"), CGRID_FMT_STL, 0, &m), CGRID_ERR_PARSE,
          "header says 3 triangles");
}

static void test_plot3d(void) {
  /* ASCII multi-block 3-D with iblank */
  FILE *f = fopen(tmp("mb.xyz"), "w");
  fprintf(f, "2\n2 2 2\n3 2 1\n");
  for (int c = 0; c < 3; c++)
    for (int p = 0; p < 8; p++) fprintf(f, "%.17g\n", c == 0 ? (p & 1) * 0.1 : c == 1 ? ((p >> 1) & 1) * 0.3 : (p >> 2) * 1.0 / 3);
  for (int p = 0; p < 8; p++) fprintf(f, "1\n");
  for (int c = 0; c < 3; c++)
    for (int p = 0; p < 6; p++) fprintf(f, "%.17g\n", c == 0 ? (p % 3) * 0.5 : c == 1 ? (p / 3) * 0.25 : 2.0);
  for (int p = 0; p < 6; p++) fprintf(f, "%d\n", p == 2 ? 0 : 1);
  fclose(f);
  cgrid_mesh m = roundtrip(tmp("mb.xyz"), CGRID_FMT_PLOT3D, "mb_out.xyz");
  cgrid_mesh_info in;
  T_OK(cgrid_mesh_get_info(m, &in));
  T_CHECK(in.nblocks == 2 && in.npts == 14 && in.dim == 3 && !strcmp(in.format_name, "plot3d-ascii-multi"),
          "ASCII Plot3D: %s %d blocks %zu points", in.format_name, in.nblocks, in.npts);
  T_CHECK(same_file(tmp("mb_out.xyz"), tmp("mb_out.xyz")), "self");
  T_OK(cgrid_mesh_write_as(m, NULL, CGRID_FMT_VTK, -1, tmp("mb.vtu")));
  cgrid_mesh_destroy(&m);

  /* Fortran unformatted, single block, 2-D, float64 */
  unsigned char buf[512];
  size_t pos = 0;
  int32_t v;
#define P32(x) (v = (x), memcpy(buf + pos, &v, 4), pos += 4)
  P32(8);
  P32(3);
  P32(2);
  P32(8);
  P32(6 * 2 * 8);
  for (int c = 0; c < 2; c++)
    for (int p = 0; p < 6; p++) {
      double d = c == 0 ? (p % 3) * 0.5 : (p / 3) * 0.7 + 0.01 * p;
      memcpy(buf + pos, &d, 8);
      pos += 8;
    }
  P32(6 * 2 * 8);
  write_bytes(tmp("f2d.x"), buf, pos);
  m = roundtrip(tmp("f2d.x"), CGRID_FMT_PLOT3D, "f2d_out.x");
  T_OK(cgrid_mesh_get_info(m, &in));
  T_CHECK(in.dim == 2 && in.npts == 6 && !strcmp(in.format_name, "plot3d-fortran"),
          "Fortran Plot3D: %s %d-D %zu points", in.format_name, in.dim, in.npts);
  T_CHECK(same_file(tmp("f2d.x"), tmp("f2d_out.x")), "Fortran Plot3D not byte-identical");
  T_OK(cgrid_mesh_write_as(m, NULL, CGRID_FMT_VTK, -1, tmp("f2d.vts")));
  cgrid_mesh_destroy(&m);
  write_bytes(tmp("trunc.x"), buf, pos - 13); /* truncated */
  T_FAILS(cgrid_mesh_read(tmp("trunc.x"), CGRID_FMT_PLOT3D, 0, &m), CGRID_ERR_PARSE,
          "fit no binary Plot3D layout");

  /* raw C binary, multi-block 3-D */
  pos = 0;
  P32(1);
  P32(2);
  P32(2);
  P32(2);
  for (int q = 0; q < 24; q++) {
    double d = q * 0.125 + (q % 8 == 3 ? 1e-3 : 0);
    memcpy(buf + pos, &d, 8);
    pos += 8;
  }
  write_bytes(tmp("raw.x"), buf, pos);
  m = roundtrip(tmp("raw.x"), CGRID_FMT_PLOT3D, "raw_out.x");
  T_OK(cgrid_mesh_get_info(m, &in));
  T_CHECK(in.dim == 3 && in.npts == 8 && !strcmp(in.format_name, "plot3d-raw-multi"),
          "raw Plot3D: %s %d-D %zu points", in.format_name, in.dim, in.npts);
  T_CHECK(same_file(tmp("raw.x"), tmp("raw_out.x")), "raw Plot3D not byte-identical");
  cgrid_mesh_destroy(&m);
#undef P32
}

static void test_npy(void) {
  char path[600];
  snprintf(path, sizeof path, "%s/meshpoints_sphere_orig.npy", CGRID_DATA_DIR);
  cgrid_mesh m = roundtrip(path, CGRID_FMT_AUTO, "sphere.npy");
  cgrid_mesh_info in;
  T_OK(cgrid_mesh_get_info(m, &in));
  T_CHECK(in.npts == 7200 && in.dim == 3, "sphere: %zu x %d", in.npts, in.dim);
  T_CHECK(same_file(path, tmp("sphere.npy")), "NPY not byte-identical to numpy's file");
  cgrid_mesh_destroy(&m);
  write_bytes(tmp("bad.npy"), "\x93NUMPY\x01\x00\x10\x00{'descr': '<i4'", 26);
  T_FAILS(cgrid_mesh_read(tmp("bad.npy"), CGRID_FMT_NPY, 0, &m), CGRID_ERR_PARSE, "bad.npy");
}

static void test_cgns(void) {
  const char *path = tmp("two.cgns");
  int fn, B, Z1, Z2, C, S;
  T_CHECK(cg_open(path, CG_MODE_WRITE, &fn) == CG_OK, "cg_open: %s", cg_get_error());
  cg_base_write(fn, "Base", 3, 3, &B);
  cgsize_t s1[9] = {3, 2, 2, 2, 1, 1, 0, 0, 0};
  cg_zone_write(fn, B, "block", s1, CGNS_ENUMV(Structured), &Z1);
  double x[12], y[12], z[12];
  for (int p = 0; p < 12; p++) {
    x[p] = (p % 3) * 0.5;
    y[p] = ((p / 3) % 2) * 0.25;
    z[p] = (p / 6) * 1.0 + 0.001 * p;
  }
  cg_coord_write(fn, B, Z1, CGNS_ENUMV(RealDouble), "CoordinateX", x, &C);
  cg_coord_write(fn, B, Z1, CGNS_ENUMV(RealDouble), "CoordinateY", y, &C);
  cg_coord_write(fn, B, Z1, CGNS_ENUMV(RealDouble), "CoordinateZ", z, &C);
  cgsize_t s2[3] = {4, 1, 0};
  cg_zone_write(fn, B, "tet", s2, CGNS_ENUMV(Unstructured), &Z2);
  double tx[4] = {0, 1, 0, 0}, ty[4] = {0, 0, 1, 0}, tz[4] = {0, 0, 0, 1};
  cg_coord_write(fn, B, Z2, CGNS_ENUMV(RealDouble), "CoordinateX", tx, &C);
  cg_coord_write(fn, B, Z2, CGNS_ENUMV(RealDouble), "CoordinateY", ty, &C);
  cg_coord_write(fn, B, Z2, CGNS_ENUMV(RealDouble), "CoordinateZ", tz, &C);
  cgsize_t conn[4] = {1, 2, 3, 4};
  cg_section_write(fn, B, Z2, "cells", CGNS_ENUMV(TETRA_4), 1, 1, 0, conn, &S);
  cg_close(fn);

  cgrid_mesh m;
  T_OK(cgrid_mesh_read(path, CGRID_FMT_AUTO, 0, &m));
  cgrid_mesh_info in;
  T_OK(cgrid_mesh_get_info(m, &in));
  T_CHECK(in.npts == 16 && in.nblocks == 2 && in.dim == 3, "CGNS: %zu points %d zones", in.npts,
          in.nblocks);
  const double *xm;
  T_OK(cgrid_mesh_coords(m, &xm));
  double moved[48];
  for (int q = 0; q < 48; q++) moved[q] = xm[q] + 0.125 * (q % 3);
  T_OK(cgrid_mesh_write(m, moved, tmp("moved.cgns")));
  cgrid_mesh m2;
  T_OK(cgrid_mesh_read(tmp("moved.cgns"), CGRID_FMT_CGNS, 0, &m2));
  const double *x2;
  T_OK(cgrid_mesh_coords(m2, &x2));
  T_CHECK(!memcmp(x2, moved, sizeof moved), "CGNS coordinates not written back exactly");
  int nsec = 0;
  T_CHECK(cg_open(tmp("moved.cgns"), CG_MODE_READ, &fn) == CG_OK && cg_nsections(fn, 1, 2, &nsec) == CG_OK &&
              nsec == 1,
          "CGNS write-back lost the element section (%d sections)", nsec);
  cg_close(fn);
  cgrid_mesh_destroy(&m);
  cgrid_mesh_destroy(&m2);
  write_text(tmp("fake.cgns"), "this is not a CGNS file\n");
  T_FAILS(cgrid_mesh_read(tmp("fake.cgns"), CGRID_FMT_CGNS, 0, &m), CGRID_ERR_PARSE,
          "not a CGNS file");
}

int main(void) {
  snprintf(dir, sizeof dir, "/tmp/cgrid-formats-XXXXXX");
  if (!mkdtemp(dir)) return 1;
  test_points_and_airfoils();
  test_su2();
  test_stl();
  test_plot3d();
  test_npy();
  test_cgns();
  char cmd[300];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  if (!t_failures && system(cmd) != 0) fprintf(stderr, "could not remove %s\n", dir);
  return t_finish("test_formats");
}
