/* Plot3D grid files: ASCII, Fortran unformatted (record markers, float64
 * or float32) or raw C binary (int32 + float64), single- or multi-block,
 * 2-D or 3-D, with or without iblank. The layout is the one whose sizes
 * match the file exactly; a file no layout fits is reported as truncated
 * or malformed. Per block the x, then y [, then z] of all nodes, i fastest. */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_impl.h"

typedef struct {
  int multi, dim, iblank, prec; /* prec: 8 or 4 bytes (binary) */
  int nblocks;
  int (*dims)[3];
  size_t npts;
} layout;

/* Nodes of a block; SIZE_MAX if the product overflows or exceeds cap (a
 * count no file of that size could hold). */
static size_t block_pts_cap(const int *d, int dim, size_t cap) {
  size_t n = 1;
  for (int a = 0; a < dim; a++) {
    if (d[a] < 1 || n > cap / (size_t)d[a]) return SIZE_MAX;
    n *= (size_t)d[a];
  }
  return n;
}

static size_t block_pts(const int *d, int dim) { return block_pts_cap(d, dim, SIZE_MAX); }

/* Build the mesh from a layout and a reader of numbers. */
static cgrid_status finish(struct cgrid_mesh_s *m, const layout *L, double *x, int *ib,
                           const char *variant) {
  snprintf(m->variant, sizeof m->variant, "%s", variant);
  cgrid_mesh_set_points(m, L->dim, L->npts, x);
  m->iblank = ib;
  m->nblocks = L->nblocks;
  CGRID_CALL(cgrid_calloc(L->nblocks, sizeof *m->bdims, &m->bdims));
  memcpy(m->bdims, L->dims, L->nblocks * sizeof *m->bdims);
  /* a surface (3-D blocks with one node count 1) gets quads for normals */
  int surf = L->dim == 3;
  size_t nq = 0;
  for (int b = 0; b < L->nblocks && surf; b++) {
    const int *d = L->dims[b];
    int ones = (d[0] == 1) + (d[1] == 1) + (d[2] == 1);
    surf = ones == 1;
    int a0 = d[0] == 1 ? 1 : 0, a1 = d[2] == 1 ? 1 : 2;
    nq += (size_t)(d[a0] - 1) * (d[a1] - 1);
  }
  if (surf && nq) {
    CGRID_CALL(cgrid_calloc(nq * 4, sizeof(int64_t), &m->conn));
    size_t off = 0, q = 0;
    for (int b = 0; b < L->nblocks; b++) {
      const int *d = L->dims[b];
      int a0 = d[0] == 1 ? 1 : 0, a1 = d[2] == 1 ? 1 : 2;
      size_t s0 = a0 == 0 ? 1 : (size_t)d[0], s1 = a1 == 1 ? (size_t)d[0] : (size_t)d[0] * d[1];
      for (int j = 0; j + 1 < d[a1]; j++)
        for (int i = 0; i + 1 < d[a0]; i++) {
          int64_t base = (int64_t)(off + i * s0 + j * s1);
          int64_t *c = m->conn + 4 * q++;
          c[0] = base;
          c[1] = base + s0;
          c[2] = base + s0 + s1;
          c[3] = base + s1;
        }
      off += block_pts(d, 3);
    }
    m->nper = 4;
    m->ncells = nq;
  }
  return CGRID_SUCCESS;
}

/* ---- ASCII -------------------------------------------------------------- */
/* Numbers separated by blanks, line breaks, ',' or ';', any number per
 * line (the format fixes none); '#' starts a comment to the end of the
 * line. Read token by token: memory is the values', whatever the lines. */
static cgrid_status read_tokens(const char *path, double **v, size_t *n, int *is_text) {
  FILE *f = fopen(path, "rb");
  CGRID_CHECK(f != NULL, CGRID_ERR_IO, "cannot open '%s'", path);
  unsigned char probe[256];
  size_t got = fread(probe, 1, sizeof probe, f);
  *is_text = 1;
  for (size_t i = 0; i < got; i++)
    if (!(probe[i] == '\n' || probe[i] == '\r' || probe[i] == '\t' ||
          (probe[i] >= 32 && probe[i] < 127)))
      *is_text = 0;
  *v = NULL;
  *n = 0;
  if (!*is_text) {
    fclose(f);
    return CGRID_SUCCESS;
  }
  rewind(f);
  size_t cap = 0;
  long line = 1;
  cgrid_status st = CGRID_SUCCESS;
  char tok[80];
  size_t len = 0;
  for (int c = 0, comment = 0; c != EOF && !st;) {
    c = getc_unlocked(f);
    int sep = c == EOF || c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == ',' || c == ';';
    if (comment) {
      comment = c != '\n' && c != EOF;
    } else if (c == '#' && len == 0) {
      comment = 1;
    } else if (!sep) {
      if (c == '\0' || len + 1 >= sizeof tok)
        st = CGRID_ERR(
            CGRID_ERR_PARSE, "%s:%ld: %s", path, line,
            c == '\0' ? "a NUL byte (a binary file?)" : "a number longer than 80 characters");
      else
        tok[len++] = (char)c;
    } else if (len) {
      tok[len] = '\0';
      len = 0;
      char *e;
      errno = 0;
      double d = strtod(tok, &e);
      if (*e || errno == ERANGE || !isfinite(d)) {
        st = CGRID_ERR(CGRID_ERR_PARSE, "%s:%ld: expected a finite number, got '%.40s'", path, line,
                       tok);
        break;
      }
      if (*n == cap) {
        if ((st = cgrid_limit_check(CGRID_LIMIT_POINTS, (uint64_t)(*n / 4 + 1),
                                    "%s:%ld: the values hold at least", path, line)))
          break;
        cap = 2 * cap + 1024;
        double *nv = realloc(*v, cap * sizeof(double));
        if (!nv) {
          st = CGRID_ERR(CGRID_ERR_OUT_OF_MEMORY, "%s: %zu values", path, cap);
          break;
        }
        *v = nv;
      }
      (*v)[(*n)++] = d;
    }
    line += c == '\n';
  }
  if (!st && ferror(f)) st = CGRID_ERR(CGRID_ERR_IO, "%s: read error at line %ld", path, line);
  fclose(f);
  if (st) {
    free(*v);
    *v = NULL;
  }
  return st;
}

static int is_int(double d) { return d >= 1 && d == floor(d) && d < 1e9; }

/* Does the token stream fit this layout exactly? Fills dims. */
static int fits_ascii(const double *v, size_t n, layout *L) {
  size_t pos = 0;
  L->nblocks = 1;
  if (L->multi) {
    if (n < 1 || !is_int(v[0])) return 0;
    L->nblocks = (int)v[0];
    pos = 1;
  }
  if (pos + (size_t)L->nblocks * L->dim > n) return 0;
  L->npts = 0;
  for (int b = 0; b < L->nblocks; b++) {
    for (int a = 0; a < L->dim; a++)
      if (!is_int(v[pos + b * L->dim + a])) return 0;
  }
  size_t need = pos + (size_t)L->nblocks * L->dim;
  for (int b = 0; b < L->nblocks; b++) {
    int d[3] = {1, 1, 1};
    for (int a = 0; a < L->dim; a++) d[a] = (int)v[pos + b * L->dim + a];
    size_t np = block_pts_cap(d, L->dim, n);
    if (np == SIZE_MAX) return 0;
    L->npts += np;
    need += np * (L->dim + (L->iblank ? 1 : 0));
  }
  return need == n;
}

static cgrid_status read_ascii(const char *path, int dim_hint, const double *v, size_t n,
                               struct cgrid_mesh_s *m) {
  layout L;
  static const int order[8][3] = {{1, 3, 0}, {0, 3, 0}, {1, 2, 0}, {0, 2, 0},
                                  {1, 3, 1}, {0, 3, 1}, {1, 2, 1}, {0, 2, 1}};
  int found = 0;
  for (int o = 0; o < 8 && !found; o++) {
    memset(&L, 0, sizeof L);
    L.multi = order[o][0];
    L.dim = order[o][1];
    L.iblank = order[o][2];
    if (dim_hint && L.dim != dim_hint) continue;
    if (fits_ascii(v, n, &L)) found = 1;
  }
  CGRID_CHECK(found, CGRID_ERR_PARSE,
              "%s: %zu numbers fit no Plot3D layout (single/multi-block, 2-D/3-D, with or "
              "without iblank): truncated or malformed", path, n);
  CGRID_CALL(cgrid_calloc(L.nblocks, sizeof *L.dims, &L.dims));
  size_t pos = L.multi ? 1 : 0;
  for (int b = 0; b < L.nblocks; b++)
    for (int a = 0; a < 3; a++) L.dims[b][a] = a < L.dim ? (int)v[pos + b * L.dim + a] : 1;
  pos += (size_t)L.nblocks * L.dim;
  double *x = NULL;
  int *ib = NULL;
  cgrid_status st = cgrid_limit_check(CGRID_LIMIT_POINTS, L.npts, "%s", path);
  if (!st) st = cgrid_calloc(L.npts * L.dim, sizeof(double), &x);
  if (!st && L.iblank) st = cgrid_calloc(L.npts, sizeof(int), &ib);
  size_t off = 0;
  for (int b = 0; b < L.nblocks && !st; b++) {
    size_t np = block_pts(L.dims[b], L.dim);
    for (int c = 0; c < L.dim; c++)
      for (size_t p = 0; p < np; p++) x[(off + p) * L.dim + c] = v[pos++];
    for (size_t p = 0; L.iblank && p < np && !st; p++, pos++) {
      if (v[pos] != floor(v[pos]) || fabs(v[pos]) > INT32_MAX) /* no out-of-range cast */
        st = CGRID_ERR(CGRID_ERR_PARSE, "%s: block %d: iblank of node %zu is %g, not an integer",
                       path, b + 1, p, v[pos]);
      else
        ib[off + p] = (int)v[pos];
    }
    off += np;
  }
  if (!st) st = finish(m, &L, x, ib, L.multi ? "plot3d-ascii-multi" : "plot3d-ascii");
  if (st) {
    free(x);
    free(ib);
  }
  free(L.dims);
  return st;
}

/* ---- binary ------------------------------------------------------------- */
typedef struct {
  const unsigned char *b;
  size_t n, pos;
} bytes;

static int get32(bytes *s, int32_t *v) {
  if (s->pos + 4 > s->n) return 0;
  memcpy(v, s->b + s->pos, 4);
  s->pos += 4;
  return 1;
}

/* Fortran unformatted: marker, payload, same marker. */
static int record(bytes *s, size_t *start, size_t *len) {
  int32_t a, b;
  if (!get32(s, &a) || a < 0 || s->pos + (size_t)a + 4 > s->n) return 0;
  *start = s->pos;
  *len = (size_t)a;
  s->pos += a;
  if (!get32(s, &b) || b != a) return 0;
  return 1;
}

static int try_fortran(bytes s, int dim_hint, layout *L) {
  size_t st, len;
  if (!record(&s, &st, &len)) return 0;
  int32_t nb = 1;
  L->multi = 0;
  if (len == 4) { /* nblocks record */
    memcpy(&nb, s.b + st, 4);
    L->multi = 1;
    if (!record(&s, &st, &len)) return 0;
  }
  if (nb < 1 || len % (4 * (size_t)nb) || (len / (4 * nb) != 2 && len / (4 * nb) != 3)) return 0;
  L->dim = (int)(len / (4 * nb));
  if (dim_hint && L->dim != dim_hint) return 0;
  L->nblocks = nb;
  L->dims = calloc(nb, sizeof *L->dims);
  if (!L->dims) return 0;
  L->npts = 0;
  for (int b = 0; b < nb; b++)
    for (int a = 0; a < 3; a++) {
      int32_t d = 1;
      if (a < L->dim) memcpy(&d, s.b + st + 4 * (b * L->dim + a), 4);
      if (d < 1) return 0;
      L->dims[b][a] = d;
    }
  L->prec = 0;
  for (int b = 0; b < nb; b++) {
    size_t np = block_pts_cap(L->dims[b], L->dim, s.n);
    if (np == SIZE_MAX) return 0;
    L->npts += np;
    if (!record(&s, &st, &len)) return 0;
    int prec = 0, ib = 0;
    for (int p = 8; p >= 4 && !prec; p -= 4)
      for (int i = 0; i < 2 && !prec; i++)
        if (len == np * (L->dim * (size_t)p + (i ? 4 : 0))) {
          prec = p;
          ib = i;
        }
    if (!prec || (L->prec && (prec != L->prec || ib != L->iblank))) return 0;
    L->prec = prec;
    L->iblank = ib;
  }
  return s.pos == s.n;
}

static int try_raw(bytes s, int dim_hint, int multi, int dim, int iblank, layout *L) {
  if (dim_hint && dim != dim_hint) return 0;
  int32_t nb = 1;
  if (multi && !get32(&s, &nb)) return 0;
  if (nb < 1 || nb > 1000000) return 0;
  L->multi = multi;
  L->dim = dim;
  L->iblank = iblank;
  L->prec = 8;
  L->nblocks = nb;
  L->dims = calloc(nb, sizeof *L->dims);
  if (!L->dims) return 0;
  L->npts = 0;
  for (int b = 0; b < nb; b++)
    for (int a = 0; a < 3; a++) {
      int32_t d = 1;
      if (a < dim && !get32(&s, &d)) return 0;
      if (d < 1) return 0;
      L->dims[b][a] = d;
    }
  size_t need = s.pos;
  for (int b = 0; b < nb; b++) {
    size_t np = block_pts_cap(L->dims[b], dim, s.n);
    if (np == SIZE_MAX) return 0;
    L->npts += np;
    need += np * (dim * 8 + (iblank ? 4 : 0));
  }
  return need == s.n;
}

static cgrid_status read_binary(const char *path, int dim_hint, struct cgrid_mesh_s *m) {
  FILE *f = fopen(path, "rb");
  CGRID_CHECK(f != NULL, CGRID_ERR_IO, "cannot open '%s'", path);
  fseek(f, 0, SEEK_END);
  long size = ftell(f);
  fseek(f, 0, SEEK_SET);
  /* the fewest points a file of this size holds: 3-D float64 with iblank */
  cgrid_status lst = cgrid_limit_check(CGRID_LIMIT_POINTS, size > 0 ? (uint64_t)size / 28 : 0,
                                       "%s: a %ld-byte Plot3D file holds at least", path, size);
  if (lst) {
    fclose(f);
    return lst;
  }
  unsigned char *buf = malloc(size > 0 ? (size_t)size : 1);
  size_t got = buf ? fread(buf, 1, (size_t)size, f) : 0;
  fclose(f);
  CGRID_CHECK(buf && got == (size_t)size, CGRID_ERR_IO, "cannot read '%s'", path);
  bytes s = {buf, got, 0};
  layout L;
  memset(&L, 0, sizeof L);
  int fortran = try_fortran(s, dim_hint, &L), found = fortran;
  static const int order[8][3] = {{1, 3, 0}, {0, 3, 0}, {1, 2, 0}, {0, 2, 0},
                                  {1, 3, 1}, {0, 3, 1}, {1, 2, 1}, {0, 2, 1}};
  for (int o = 0; o < 8 && !found; o++) {
    free(L.dims);
    memset(&L, 0, sizeof L);
    found = try_raw(s, dim_hint, order[o][0], order[o][1], order[o][2], &L);
  }
  if (!found) {
    free(L.dims);
    free(buf);
    return CGRID_ERR(CGRID_ERR_PARSE,
                     "%s: %ld bytes fit no binary Plot3D layout (Fortran records or raw; "
                     "single/multi-block; 2-D/3-D; iblank): truncated or malformed", path, size);
  }
  double *x = NULL;
  int *ib = NULL;
  cgrid_status st = cgrid_limit_check(CGRID_LIMIT_POINTS, L.npts, "%s", path);
  if (!st) st = cgrid_calloc(L.npts * L.dim, sizeof(double), &x);
  if (!st && L.iblank) st = cgrid_calloc(L.npts, sizeof(int), &ib);
  /* position of the first block's coordinates */
  size_t pos = 0;
  if (fortran) pos = (L.multi ? 12 : 0) + 8 + 4 * (size_t)L.nblocks * L.dim;
  else pos = (L.multi ? 4 : 0) + 4 * (size_t)L.nblocks * L.dim;
  size_t off = 0;
  for (int b = 0; b < L.nblocks && !st; b++) {
    size_t np = block_pts(L.dims[b], L.dim);
    if (fortran) pos += 4;
    for (int c = 0; c < L.dim; c++)
      for (size_t p = 0; p < np; p++) {
        double d;
        if (L.prec == 8) memcpy(&d, buf + pos, 8);
        else {
          float fl;
          memcpy(&fl, buf + pos, 4);
          d = fl;
        }
        pos += L.prec;
        if (!isfinite(d) && !st)
          st = CGRID_ERR(CGRID_ERR_PARSE,
                         "%s: block %d, node %zu: coordinate %c is not finite "
                         "(byte offset %zu)",
                         path, b + 1, p, "xyz"[c], pos - L.prec);
        x[(off + p) * L.dim + c] = d;
      }
    if (L.iblank)
      for (size_t p = 0; p < np; p++, pos += 4) {
        int32_t v;
        memcpy(&v, buf + pos, 4);
        ib[off + p] = v;
      }
    if (fortran) pos += 4;
    off += np;
  }
  char variant[32];
  snprintf(variant, sizeof variant, "plot3d-%s%s%s", fortran ? "fortran" : "raw",
           L.prec == 4 ? "-r4" : "", L.multi ? "-multi" : "");
  if (!st) st = finish(m, &L, x, ib, variant);
  if (st) {
    free(x);
    free(ib);
  }
  free(L.dims);
  free(buf);
  return st;
}

static cgrid_status read_plot3d(const char *path, int dim_hint, cgrid_mesh *out) {
  double *v = NULL;
  size_t n = 0;
  int text;
  CGRID_CALL(read_tokens(path, &v, &n, &text));
  struct cgrid_mesh_s *m;
  cgrid_status st = cgrid_mesh_alloc(&m, CGRID_FMT_PLOT3D, path);
  if (!st) st = text ? read_ascii(path, dim_hint, v, n, m) : read_binary(path, dim_hint, m);
  free(v);
  if (st) {
    cgrid_mesh_destroy(&m);
    return st;
  }
  *out = m;
  return CGRID_SUCCESS;
}

static void put32(FILE *f, int32_t v) { fwrite(&v, 4, 1, f); }

static cgrid_status write_plot3d(const struct cgrid_mesh_s *m, const double *x, int marker,
                                 FILE *f) {
  const char *v = m->variant;
  int ascii = strstr(v, "ascii") != NULL, fortran = strstr(v, "fortran") != NULL,
      multi = strstr(v, "multi") != NULL, r4 = strstr(v, "-r4") != NULL, dim = m->dim;
  int prec = r4 ? 4 : 8;
  if (ascii) {
    if (multi) fprintf(f, "%d\n", m->nblocks);
    for (int b = 0; b < m->nblocks; b++) {
      for (int a = 0; a < dim; a++) fprintf(f, a ? " %d" : "%d", m->bdims[b][a]);
      fputc('\n', f);
    }
  } else {
    if (multi) {
      if (fortran) put32(f, 4);
      put32(f, m->nblocks);
      if (fortran) put32(f, 4);
    }
    if (fortran) put32(f, 4 * m->nblocks * dim);
    for (int b = 0; b < m->nblocks; b++)
      for (int a = 0; a < dim; a++) put32(f, m->bdims[b][a]);
    if (fortran) put32(f, 4 * m->nblocks * dim);
  }
  size_t off = 0;
  for (int b = 0; b < m->nblocks; b++) {
    size_t np = block_pts(m->bdims[b], dim);
    int32_t rec = (int32_t)(np * (dim * prec + (m->iblank ? 4 : 0)));
    if (fortran) put32(f, rec);
    for (int c = 0; c < dim; c++)
      for (size_t p = 0; p < np; p++) {
        double d = x[(off + p) * dim + c];
        if (ascii) fprintf(f, "%.17g\n", d);
        else if (prec == 8) fwrite(&d, 8, 1, f);
        else {
          float fl = (float)d;
          fwrite(&fl, 4, 1, f);
        }
      }
    if (m->iblank)
      for (size_t p = 0; p < np; p++) {
        if (ascii) fprintf(f, "%d\n", m->iblank[off + p]);
        else put32(f, m->iblank[off + p]);
      }
    if (fortran) put32(f, rec);
    off += np;
  }
  return CGRID_SUCCESS;
}

/* No probe: a grid file has no signature (plain numbers or raw records). */
const cgrid_format_ops cgrid_format_plot3d = {.name = "plot3d",
                                              .aliases = "p3d",
                                              .extensions = "x g p3d xyz grd",
                                              .read = read_plot3d,
                                              .write = write_plot3d,
                                              .flags = CGRID_FORMAT_BLOCK_CELLS};
