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

cgrid_status cgrid_read_cgns(const char *path, cgrid_mesh *out) {
  struct stat sb;
  CGRID_CHECK(stat(path, &sb) == 0, CGRID_ERR_IO, "cannot open '%s': %s", path, strerror(errno));
  uint64_t fsize = (uint64_t)sb.st_size;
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
  int fn;
  CGRID_CHECK(cg_open(path, CG_MODE_READ, &fn) == CG_OK, CGRID_ERR_PARSE, "%s: cannot open: %s",
              path, cg_get_error());
  struct cgrid_mesh_s *m = NULL;
  cgrid_status st = cgrid_mesh_alloc(&m, CGRID_FMT_CGNS, path);
  int nbases = 0, dim = 0, nblk = 0, cap = 0;
  size_t npts = 0, xcap = 0;
  double *x = NULL;
  if (!st && cg_nbases(fn, &nbases) != CG_OK)
    st = CGRID_ERR(CGRID_ERR_PARSE, "%s: %s", path, cg_get_error());
  for (int B = 1; B <= nbases && !st; B++) {
    char bname[33];
    int cdim, pdim, nz;
    if (cg_base_read(fn, B, bname, &cdim, &pdim) != CG_OK || cg_nzones(fn, B, &nz) != CG_OK) {
      st = CGRID_ERR(CGRID_ERR_PARSE, "%s: base %d: %s", path, B, cg_get_error());
      break;
    }
    if (dim && pdim != dim) {
      st = CGRID_ERR(CGRID_ERR_PARSE, "%s: bases of physical dimension %d and %d", path, dim, pdim);
      break;
    }
    dim = pdim;
    if (dim != 2 && dim != 3) {
      st = CGRID_ERR(CGRID_ERR_PARSE, "%s: physical dimension %d (expected 2 or 3)", path, dim);
      break;
    }
    for (int Z = 1; Z <= nz && !st; Z++) {
      char zname[33];
      cgsize_t size[9] = {0};
      CGNS_ENUMT(ZoneType_t) zt;
      int idim;
      if (cg_zone_read(fn, B, Z, zname, size) != CG_OK || cg_zone_type(fn, B, Z, &zt) != CG_OK ||
          cg_index_dim(fn, B, Z, &idim) != CG_OK) {
        st = CGRID_ERR(CGRID_ERR_PARSE, "%s: zone %d: %s", path, Z, cg_get_error());
        break;
      }
      cgsize_t rmin[3] = {1, 1, 1}, rmax[3] = {1, 1, 1};
      uint64_t nz_pts = 1;
      int bd[3] = {1, 1, 1}, na = zt == CGNS_ENUMV(Structured) ? idim : 1;
      if (na < 1 || na > 3) {
        st = CGRID_ERR(CGRID_ERR_PARSE,
                       "%s: base %d zone '%s': index dimension %d (expected 1 to 3)", path, B,
                       zname, idim);
        break;
      }
      for (int a = 0; a < na && !st; a++) {
        if (size[a] < 1)
          st = CGRID_ERR(CGRID_ERR_PARSE, "%s: base %d zone '%s': %lld vertices on axis %d", path,
                         B, zname, (long long)size[a], a + 1);
        rmax[a] = size[a];
        bd[a] = (int)size[a];
        nz_pts = cgrid_mul_sat(nz_pts, (uint64_t)size[a]);
      }
      if (!st)
        st = cgrid_limit_check(CGRID_LIMIT_POINTS, npts + nz_pts, "%s: base %d zone '%s'", path, B,
                               zname);
      /* the coordinates take 4 bytes a value at least (float32, not compressed) */
      if (!st && cgrid_mul_sat(nz_pts, 4 * (uint64_t)dim) > fsize)
        st = CGRID_ERR(CGRID_ERR_PARSE,
                       "%s: base %d zone '%s' claims %llu vertices, more than "
                       "the %llu-byte file holds",
                       path, B, zname, (unsigned long long)nz_pts, (unsigned long long)fsize);
      if (st) break;
      if (nblk == cap) {
        cap = cap ? 2 * cap : 8;
        void *a = realloc(m->bdims, cap * sizeof *m->bdims), *b = realloc(m->cgz, cap * sizeof *m->cgz);
        if (a) m->bdims = a;
        if (b) m->cgz = b;
        if (!a || !b) {
          st = CGRID_ERR(CGRID_ERR_OUT_OF_MEMORY, "%s", path);
          break;
        }
      }
      if ((npts + nz_pts) * dim > xcap) {
        xcap = 2 * (npts + nz_pts) * dim;
        double *nx = realloc(x, xcap * sizeof(double));
        if (!nx) {
          st = CGRID_ERR(CGRID_ERR_OUT_OF_MEMORY, "%s", path);
          break;
        }
        x = nx;
      }
      double *tmp = malloc(nz_pts * sizeof(double));
      CGNS_ENUMT(DataType_t) type = CGNS_ENUMV(RealDouble);
      for (int c = 0; c < dim && tmp && !st; c++) {
        char cname[33];
        if (cg_coord_info(fn, B, Z, c + 1, &type, cname) != CG_OK ||
            cg_coord_read(fn, B, Z, coord_names[c], CGNS_ENUMV(RealDouble), rmin, rmax, tmp) !=
                CG_OK)
          st = CGRID_ERR(CGRID_ERR_PARSE, "%s: base %d zone '%s': cannot read %s: %s", path, B,
                         zname, coord_names[c], cg_get_error());
        for (size_t p = 0; p < nz_pts && !st; p++) {
          if (!isfinite(tmp[p]))
            st = CGRID_ERR(CGRID_ERR_PARSE, "%s: base %d zone '%s': %s of vertex %zu is not finite",
                           path, B, zname, coord_names[c], p + 1);
          x[(npts + p) * dim + c] = tmp[p];
        }
      }
      if (!tmp) st = CGRID_ERR(CGRID_ERR_OUT_OF_MEMORY, "%s", path);
      free(tmp);
      memcpy(m->bdims[nblk], bd, sizeof bd);
      m->cgz[nblk][0] = B;
      m->cgz[nblk][1] = Z;
      m->cgz[nblk][2] = (int)type;
      nblk++;
      npts += nz_pts;
    }
  }
  cg_close(fn);
  if (!st && npts == 0) st = CGRID_ERR(CGRID_ERR_PARSE, "%s: no zone with grid coordinates", path);
  if (st) {
    free(x);
    cgrid_mesh_destroy(&m);
    return st;
  }
  snprintf(m->variant, sizeof m->variant, "cgns");
  cgrid_mesh_set_points(m, dim, npts, x);
  m->nblocks = nblk;
  *out = m;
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

cgrid_status cgrid_write_cgns(const struct cgrid_mesh_s *m, const double *x, const char *path) {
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
