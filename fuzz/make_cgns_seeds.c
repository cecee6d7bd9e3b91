/* Writes the CGNS seeds of fuzz_cgns with libcgns: a structured 2-D zone,
 * a 3-D unstructured zone and a two-zone file, in ADF (small files that
 * mutate into something libcgns still opens) and HDF5.
 * usage: make_cgns_seeds DIR */
#include <cgnslib.h>
#include <stdio.h>
#include <stdlib.h>

static void check(int ok, const char *what) {
  if (!ok) {
    fprintf(stderr, "make_cgns_seeds: %s: %s\n", what, cg_get_error());
    exit(1);
  }
}

static void write_seed(const char *dir, const char *name, int type, int nzones, int pdim,
                       int structured) {
  char path[512];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  check(cg_set_file_type(type) == CG_OK, "cg_set_file_type");
  int fn, B, Z, C;
  check(cg_open(path, CG_MODE_WRITE, &fn) == CG_OK, path);
  check(cg_base_write(fn, "Base", pdim, pdim, &B) == CG_OK, "cg_base_write");
  double x[12], y[12], z[12];
  for (int p = 0; p < 12; p++) {
    x[p] = p % 4;
    y[p] = (p / 4) % 3;
    z[p] = 0.5 * p;
  }
  for (int k = 0; k < nzones; k++) {
    char zname[16];
    snprintf(zname, sizeof zname, "Zone%d", k + 1);
    cgsize_t size[9] = {4, 3, 3, 2, 0, 0, 0, 0, 0}; /* vertices, cells, boundary */
    if (!structured) {
      size[0] = 12;
      size[1] = 1;
      size[2] = 0;
    }
    check(
        cg_zone_write(fn, B, zname, size,
                      structured ? CGNS_ENUMV(Structured) : CGNS_ENUMV(Unstructured), &Z) == CG_OK,
        "cg_zone_write");
    check(cg_coord_write(fn, B, Z, CGNS_ENUMV(RealDouble), "CoordinateX", x, &C) == CG_OK, "x");
    check(cg_coord_write(fn, B, Z, CGNS_ENUMV(RealDouble), "CoordinateY", y, &C) == CG_OK, "y");
    if (pdim == 3)
      check(cg_coord_write(fn, B, Z, CGNS_ENUMV(RealDouble), "CoordinateZ", z, &C) == CG_OK, "z");
  }
  check(cg_close(fn) == CG_OK, "cg_close");
}

int main(int argc, char **argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: make_cgns_seeds DIR\n");
    return 2;
  }
  write_seed(argv[1], "struct2d.adf.cgns", CG_FILE_ADF, 1, 2, 1);
  write_seed(argv[1], "unstruct3d.adf.cgns", CG_FILE_ADF, 1, 3, 0);
  write_seed(argv[1], "two_zones.adf.cgns", CG_FILE_ADF, 2, 2, 1);
  write_seed(argv[1], "struct2d.hdf5.cgns", CG_FILE_HDF5, 1, 2, 1);
  return 0;
}
