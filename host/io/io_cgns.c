/* CGNS through libcgns: every zone of every base, structured or
 * unstructured; points are the zones' GridCoordinates concatenated.
 * Writing copies the input file and overwrites only the coordinate arrays
 * (cg_coord_write in MODIFY mode), so everything else is preserved. */
#include <cgnslib.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "mesh_impl.h"

static const char *const coord_names[3] = {"CoordinateX", "CoordinateY", "CoordinateZ"};

/* An HDF5 CGNS file, by its signature and libcgns's word; *fsize: its
 * size, which bounds what its zones can claim. */
static cgrid_status check_file(const char *path, uint64_t *fsize) {
  struct stat sb;
  CGRID_CHECK(stat(path, &sb) == 0, CGRID_ERR_IO, "cannot open '%s': %s", path, strerror(errno));
  *fsize = (uint64_t)sb.st_size;
  /* HDF5 only: libcgns's ADF reader overruns its buffers on damaged files
   * (found by fuzz_cgns), so ADF files are refused before libcgns sees them */
  unsigned char magic[16] = {0};
  FILE *f = fopen(path, "rb");
  CGRID_CHECK(f != NULL, CGRID_ERR_IO, "cannot open '%s': %s", path, strerror(errno));
  size_t nm = fread(magic, 1, sizeof magic, f);
  fclose(f);
  CGRID_CHECK(nm < 16 || memcmp(magic + 4, "ADF Database", 12), CGRID_ERR_PARSE,
              "%s: a CGNS file in the old ADF format is not read (libcgns's ADF reader is unsafe on "
              "damaged files); convert it to HDF5 with adf2hdf", path);
  CGRID_CHECK(nm >= 8 && !memcmp(magic, "\x89HDF\r\n\x1a\n", 8), CGRID_ERR_PARSE,
              "%s: not a CGNS file (no HDF5 signature)", path);
  int ftype;
  CGRID_CHECK(cg_is_cgns(path, &ftype) == CG_OK, CGRID_ERR_PARSE,
              "%s: not a CGNS file (libcgns: %s)", path, cg_get_error());
  return CGRID_SUCCESS;
}

/* The reading so far: the open file, the mesh with its blocks, the points
 * of the zones read (npts of dim values in x). */
typedef struct {
  const char *path;
  int fn;
  uint64_t fsize;
  struct cgrid_mesh_s *m;
  int dim, nblk, cap;
  size_t npts, xcap;
  double *x;
} cgns_reader;

/* One zone's vertex range: 1..size on each index axis (1 axis for an
 * unstructured zone), its node counts and how many points. */
typedef struct {
  char name[33];
  cgsize_t rmin[3], rmax[3];
  int bd[3];
  uint64_t npts;
} cgns_zone;

/* Zone Z of base B: its range, within the limits and what the file can hold. */
static cgrid_status zone_extent(const cgns_reader *R, int B, int Z, cgns_zone *z) {
  const char *path = R->path;
  cgsize_t size[9] = {0};
  CGNS_ENUMT(ZoneType_t) zt;
  int idim;
  CGRID_CHECK(cg_zone_read(R->fn, B, Z, z->name, size) == CG_OK &&
                  cg_zone_type(R->fn, B, Z, &zt) == CG_OK &&
                  cg_index_dim(R->fn, B, Z, &idim) == CG_OK,
              CGRID_ERR_PARSE, "%s: zone %d: %s", path, Z, cg_get_error());
  int na = zt == CGNS_ENUMV(Structured) ? idim : 1;
  CGRID_CHECK(na >= 1 && na <= 3, CGRID_ERR_PARSE,
              "%s: base %d zone '%s': index dimension %d (expected 1 to 3)", path, B, z->name,
              idim);
  z->npts = 1;
  for (int a = 0; a < 3; a++) z->rmin[a] = z->rmax[a] = z->bd[a] = 1;
  for (int a = 0; a < na; a++) {
    CGRID_CHECK(size[a] >= 1, CGRID_ERR_PARSE, "%s: base %d zone '%s': %lld vertices on axis %d",
                path, B, z->name, (long long)size[a], a + 1);
    z->rmax[a] = size[a];
    z->bd[a] = (int)size[a];
    z->npts = cgrid_mul_sat(z->npts, (uint64_t)size[a]);
  }
  CGRID_CALL(cgrid_limit_check(CGRID_LIMIT_POINTS, R->npts + z->npts, "%s: base %d zone '%s'", path,
                               B, z->name));
  /* the coordinates take 4 bytes a value at least (float32, not compressed) */
  CGRID_CHECK(cgrid_mul_sat(z->npts, 4 * (uint64_t)R->dim) <= R->fsize, CGRID_ERR_PARSE,
              "%s: base %d zone '%s' claims %llu vertices, more than "
              "the %llu-byte file holds",
              path, B, z->name, (unsigned long long)z->npts, (unsigned long long)R->fsize);
  return CGRID_SUCCESS;
}

/* Room for one more block and the zone's points. */
static cgrid_status grow(cgns_reader *R, uint64_t nz_pts) {
  struct cgrid_mesh_s *m = R->m;
  if (R->nblk == R->cap) {
    R->cap = R->cap ? 2 * R->cap : 8;
    void *a = realloc(m->bdims, R->cap * sizeof *m->bdims),
         *b = realloc(m->cgz, R->cap * sizeof *m->cgz);
    if (a) m->bdims = a;
    if (b) m->cgz = b;
    CGRID_CHECK(a && b, CGRID_ERR_OUT_OF_MEMORY, "%s", R->path);
  }
  if ((R->npts + nz_pts) * R->dim > R->xcap) {
    R->xcap = 2 * (R->npts + nz_pts) * R->dim;
    double *nx = realloc(R->x, R->xcap * sizeof(double));
    CGRID_CHECK(nx, CGRID_ERR_OUT_OF_MEMORY, "%s", R->path);
    R->x = nx;
  }
  return CGRID_SUCCESS;
}

/* The zone's coordinates as float64 after the points so far; *type: the
 * data type they are stored in (written back the same). */
static cgrid_status zone_coords(cgns_reader *R, int B, int Z, const cgns_zone *z,
                                CGNS_ENUMT(DataType_t) * type) {
  const int dim = R->dim;
  double *tmp = malloc(z->npts * sizeof(double));
  CGRID_CHECK(tmp, CGRID_ERR_OUT_OF_MEMORY, "%s", R->path);
  cgrid_status st = CGRID_SUCCESS;
  for (int c = 0; c < dim && !st; c++) {
    char cname[33];
    if (cg_coord_info(R->fn, B, Z, c + 1, type, cname) != CG_OK ||
        cg_coord_read(R->fn, B, Z, coord_names[c], CGNS_ENUMV(RealDouble), z->rmin, z->rmax, tmp) !=
            CG_OK)
      st = CGRID_ERR(CGRID_ERR_PARSE, "%s: base %d zone '%s': cannot read %s: %s", R->path, B,
                     z->name, coord_names[c], cg_get_error());
    for (size_t p = 0; p < z->npts && !st; p++) {
      if (!isfinite(tmp[p]))
        st = CGRID_ERR(CGRID_ERR_PARSE, "%s: base %d zone '%s': %s of vertex %zu is not finite",
                       R->path, B, z->name, coord_names[c], p + 1);
      R->x[(R->npts + p) * dim + c] = tmp[p];
    }
  }
  free(tmp);
  return st;
}

/* Every zone of base B, each a block of the mesh. */
static cgrid_status read_base(cgns_reader *R, int B) {
  const char *path = R->path;
  char bname[33];
  int cdim, pdim, nz;
  CGRID_CHECK(
      cg_base_read(R->fn, B, bname, &cdim, &pdim) == CG_OK && cg_nzones(R->fn, B, &nz) == CG_OK,
      CGRID_ERR_PARSE, "%s: base %d: %s", path, B, cg_get_error());
  CGRID_CHECK(!R->dim || pdim == R->dim, CGRID_ERR_PARSE,
              "%s: bases of physical dimension %d and %d", path, R->dim, pdim);
  R->dim = pdim;
  CGRID_CHECK(R->dim == 2 || R->dim == 3, CGRID_ERR_PARSE,
              "%s: physical dimension %d (expected 2 or 3)", path, R->dim);
  for (int Z = 1; Z <= nz; Z++) {
    cgns_zone z;
    CGRID_CALL(zone_extent(R, B, Z, &z));
    CGRID_CALL(grow(R, z.npts));
    CGNS_ENUMT(DataType_t) type = CGNS_ENUMV(RealDouble);
    CGRID_CALL(zone_coords(R, B, Z, &z, &type));
    struct cgrid_mesh_s *m = R->m;
    memcpy(m->bdims[R->nblk], z.bd, sizeof z.bd);
    m->cgz[R->nblk][0] = B;
    m->cgz[R->nblk][1] = Z;
    m->cgz[R->nblk][2] = (int)type;
    R->nblk++;
    R->npts += z.npts;
  }
  return CGRID_SUCCESS;
}

static cgrid_status read_cgns(const char *path, int dim_hint, cgrid_mesh *out) {
  cgns_reader R = {.path = path};
  CGRID_CALL(check_file(path, &R.fsize));
  CGRID_CHECK(cg_open(path, CG_MODE_READ, &R.fn) == CG_OK, CGRID_ERR_PARSE, "%s: cannot open: %s",
              path, cg_get_error());
  cgrid_status st = cgrid_mesh_alloc(&R.m, CGRID_FMT_CGNS, path);
  int nbases = 0;
  if (!st && cg_nbases(R.fn, &nbases) != CG_OK)
    st = CGRID_ERR(CGRID_ERR_PARSE, "%s: %s", path, cg_get_error());
  for (int B = 1; B <= nbases && !st; B++) st = read_base(&R, B);
  cg_close(R.fn);
  if (!st && R.npts == 0)
    st = CGRID_ERR(CGRID_ERR_PARSE, "%s: no zone with grid coordinates", path);
  if (st) {
    free(R.x);
    cgrid_mesh_destroy(&R.m);
    return st;
  }
  snprintf(R.m->variant, sizeof R.m->variant, "cgns");
  cgrid_mesh_set_points(R.m, R.dim, R.npts, R.x);
  R.m->nblocks = R.nblk;
  *out = R.m;
  return CGRID_SUCCESS;
}

static cgrid_status copy_file(const char *from, FILE *to) {
  FILE *f = fopen(from, "rb");
  CGRID_CHECK(f != NULL, CGRID_ERR_IO, "cannot reopen '%s' to copy it: %s", from, strerror(errno));
  char buf[65536];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, f)) > 0)
    if (fwrite(buf, 1, n, to) != n) {
      fclose(f);
      return CGRID_ERR(CGRID_ERR_WRITE, "copying '%s' failed", from);
    }
  int err = ferror(f);
  fclose(f);
  CGRID_CHECK(!err, CGRID_ERR_IO, "reading '%s' failed", from);
  return CGRID_SUCCESS;
}

static cgrid_status write_cgns(const struct cgrid_mesh_s *m, const double *x, const char *path) {
  CGRID_CHECK(m->format == CGRID_FMT_CGNS && m->path[0], CGRID_ERR_INVALID_ARG,
              "%s: CGNS output needs a mesh read from a CGNS file", path);
  cgrid_atomic_file af;
  CGRID_CALL(cgrid_atomic_open(&af, path));
  cgrid_status st = copy_file(m->path, af.f);
  if (!st && fflush(af.f) != 0) st = CGRID_ERR(CGRID_ERR_WRITE, "%s: flush failed", af.tmp);
  int fn = -1;
  if (!st && cg_open(af.tmp, CG_MODE_MODIFY, &fn) != CG_OK)
    st = CGRID_ERR(CGRID_ERR_WRITE, "%s: cannot open the copy for writing: %s", path,
                   cg_get_error());
  size_t off = 0;
  double *tmp = NULL;
  for (int b = 0; b < m->nblocks && !st; b++) {
    size_t np = (size_t)m->bdims[b][0] * m->bdims[b][1] * m->bdims[b][2];
    tmp = realloc(tmp, np * sizeof(double));
    if (!tmp) {
      st = CGRID_ERR(CGRID_ERR_OUT_OF_MEMORY, "%s", path);
      break;
    }
    for (int c = 0; c < m->dim && !st; c++) {
      for (size_t p = 0; p < np; p++) tmp[p] = x[(off + p) * m->dim + c];
      int C;
      CGNS_ENUMT(DataType_t) type = (CGNS_ENUMT(DataType_t))m->cgz[b][2];
      void *data = tmp;
      float *ftmp = NULL;
      if (type == CGNS_ENUMV(RealSingle)) { /* keep the file's precision */
        ftmp = malloc(np * sizeof(float));
        if (ftmp)
          for (size_t p = 0; p < np; p++) ftmp[p] = (float)tmp[p];
        data = ftmp;
      } else type = CGNS_ENUMV(RealDouble);
      if (!data || cg_coord_write(fn, m->cgz[b][0], m->cgz[b][1], type, coord_names[c], data, &C) !=
                       CG_OK)
        st = CGRID_ERR(CGRID_ERR_WRITE, "%s: writing %s of block %d: %s", path, coord_names[c],
                       b + 1, cg_get_error());
      free(ftmp);
    }
    off += np;
  }
  free(tmp);
  if (fn >= 0 && cg_close(fn) != CG_OK && !st)
    st = CGRID_ERR(CGRID_ERR_WRITE, "%s: closing: %s", path, cg_get_error());
  cgrid_status cst = cgrid_atomic_close(&af, st == CGRID_SUCCESS);
  return st ? st : cst;
}

/* A CGNS file is an HDF5 file (its signature) or an ADF one ("@(#)" in
 * its own bytes, then "ADF Database Version"). */
static int probe_cgns(const unsigned char *head, size_t n) {
  return (n >= 8 && !memcmp(head, "\x89HDF\r\n\x1a\n", 8)) ||
         (n >= 24 && !memcmp(head + 4, "ADF Database Version", 20));
}

const cgrid_format_ops cgrid_format_cgns = {.name = "cgns",
                                            .aliases = "",
                                            .extensions = "cgns",
                                            .probe = probe_cgns,
                                            .read = read_cgns,
                                            .write_file = write_cgns};
