/* STL, ASCII and binary. Coincident vertices are merged (exact match) so
 * that the surface has points and triangles; written back in the variant
 * read, with facet normals recomputed from the coordinates. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_impl.h"

static const double *sort_base;
static int cmp_vert(const void *a, const void *b) {
  const double *p = sort_base + 3 * *(const size_t *)a, *q = sort_base + 3 * *(const size_t *)b;
  for (int c = 0; c < 3; c++)
    if (p[c] != q[c]) return p[c] < q[c] ? -1 : 1;
  return (*(const size_t *)a > *(const size_t *)b) - (*(const size_t *)a < *(const size_t *)b);
}

/* 3*ntri raw vertices -> unique points (first-seen order) + connectivity. */
static cgrid_status merge(struct cgrid_mesh_s *m, double *raw, size_t ntri) {
  size_t nv = 3 * ntri, *ord, *id;
  CGRID_CALL(cgrid_calloc(nv, sizeof(size_t), &ord));
  cgrid_status st = cgrid_calloc(nv, sizeof(size_t), &id);
  if (st) {
    free(ord);
    return st;
  }
  for (size_t i = 0; i < nv; i++) ord[i] = i;
  sort_base = raw; /* qsort has no context argument; single-threaded use */
  qsort(ord, nv, sizeof(size_t), cmp_vert);
  /* the representative of each run is its smallest raw index */
  for (size_t i = 0; i < nv;) {
    size_t j = i;
    while (j < nv && !memcmp(raw + 3 * ord[j], raw + 3 * ord[i], 3 * sizeof(double))) j++;
    for (size_t k = i; k < j; k++) id[ord[k]] = ord[i];
    i = j;
  }
  size_t *newid = ord; /* reuse: raw index -> point number */
  for (size_t i = 0; i < nv; i++) newid[i] = SIZE_MAX;
  size_t np = 0;
  double *x = NULL;
  int64_t *conn = NULL;
  st = cgrid_calloc(nv * 3, sizeof(double), &x);
  if (!st) st = cgrid_calloc(nv, sizeof(int64_t), &conn);
  if (!st) {
    for (size_t i = 0; i < nv; i++) {
      size_t r = id[i];
      if (newid[r] == SIZE_MAX) {
        newid[r] = np;
        memcpy(x + 3 * np, raw + 3 * r, 3 * sizeof(double));
        np++;
      }
      conn[i] = (int64_t)newid[r];
    }
    cgrid_mesh_set_points(m, 3, np, x);
    m->conn = conn;
    m->nper = 3;
    m->ncells = ntri;
  } else {
    free(x);
    free(conn);
  }
  free(ord);
  free(id);
  return st;
}

static cgrid_status read_binary(const char *path, FILE *f, long size, struct cgrid_mesh_s *m) {
  unsigned char hdr[84];
  CGRID_CHECK(fread(hdr, 1, 84, f) == 84, CGRID_ERR_PARSE, "%s: binary STL header is truncated",
              path);
  uint32_t n;
  memcpy(&n, hdr + 80, 4);
  long want = 84 + 50L * n;
  CGRID_CHECK(want == size, CGRID_ERR_PARSE,
              "%s: binary STL header says %u triangles (%ld bytes), the file has %ld bytes (%s)",
              path, n, want, size, size < want ? "truncated" : "trailing data");
  CGRID_CHECK(n > 0, CGRID_ERR_PARSE, "%s: binary STL with no triangles", path);
  CGRID_CALL(cgrid_limit_check(CGRID_LIMIT_POINTS, 3 * (uint64_t)n, "%s: %u triangles' vertices",
                               path, n));
  memcpy(m->header, hdr, 80);
  m->header[80] = '\0';
  double *raw;
  CGRID_CALL(cgrid_calloc((size_t)n * 9, sizeof(double), &raw));
  for (uint32_t t = 0; t < n; t++) {
    unsigned char rec[50];
    float v[12];
    if (fread(rec, 1, 50, f) != 50) {
      free(raw);
      return CGRID_ERR(CGRID_ERR_PARSE, "%s: triangle %u is truncated", path, t);
    }
    memcpy(v, rec, 48);
    for (int k = 0; k < 9; k++) {
      if (!isfinite(v[3 + k])) {
        free(raw);
        return CGRID_ERR(CGRID_ERR_PARSE, "%s: triangle %u has a non-finite vertex", path, t);
      }
      raw[9 * (size_t)t + k] = v[3 + k];
    }
  }
  cgrid_status st = merge(m, raw, n);
  free(raw);
  return st;
}

static cgrid_status read_ascii(const char *path, struct cgrid_mesh_s *m) {
  cgrid_lines r;
  CGRID_CALL(cgrid_lines_open(&r, path));
  cgrid_status st = CGRID_SUCCESS;
  double *raw = NULL;
  size_t nv = 0, cap = 0;
  int in_solid = 0, ended = 0;
  while (cgrid_lines_next(&r)) {
    char *s = r.line;
    while (*s == ' ' || *s == '\t') s++;
    if (!*s) continue;
    if (!strncmp(s, "solid", 5) && !in_solid) {
      in_solid = 1;
      snprintf(m->header, sizeof m->header, "%s", s[5] == ' ' ? s + 6 : "");
    } else if (!strncmp(s, "vertex", 6)) {
      double v[4];
      const char *bad;
      if (cgrid_parse_doubles(s + 6, v, 4, &bad) != 3 || !isfinite(v[0] + v[1] + v[2])) {
        st = CGRID_PARSE_ERR(r, "%s:%ld: expected 'vertex x y z', got '%.60s'", path, r.lineno, s);
        goto done;
      }
      if (nv == cap) {
        if ((st = cgrid_limit_check(CGRID_LIMIT_POINTS, (uint64_t)nv + 1, "%s:%ld: vertices", path,
                                    r.lineno)))
          goto done;
        cap = cap ? 2 * cap : 768;
        double *nr = realloc(raw, cap * 3 * sizeof(double));
        if (!nr) {
          st = CGRID_ERR(CGRID_ERR_OUT_OF_MEMORY, "%s", path);
          goto done;
        }
        raw = nr;
      }
      memcpy(raw + 3 * nv++, v, sizeof(double) * 3);
    } else if (!strncmp(s, "endsolid", 8)) {
      ended = 1;
      break;
    } else if (strncmp(s, "facet", 5) && strncmp(s, "outer", 5) && strncmp(s, "endloop", 7) &&
               strncmp(s, "endfacet", 8)) {
      st = CGRID_PARSE_ERR(r, "%s:%ld: unexpected '%.40s' in ASCII STL", path, r.lineno, s);
      goto done;
    }
  }
  if ((st = cgrid_lines_end(&r))) goto done;
  if (!in_solid || !ended || nv % 3 || nv == 0) {
    st = CGRID_PARSE_ERR(r, "%s:%ld: ASCII STL %s", path, r.lineno,
                         !in_solid ? "has no 'solid' line" : !ended ? "ends without 'endsolid'"
                         : nv == 0 ? "has no triangles" : "has a facet without 3 vertices");
    goto done;
  }
  st = merge(m, raw, nv / 3);
done:
  free(raw);
  cgrid_lines_close(&r);
  return st;
}

static cgrid_status read_stl(const char *path, int dim_hint, cgrid_mesh *out) {
  FILE *f = fopen(path, "rb");
  CGRID_CHECK(f != NULL, CGRID_ERR_IO, "cannot open '%s'", path);
  char head[6] = {0};
  size_t got = fread(head, 1, 5, f);
  fseek(f, 0, SEEK_END);
  long size = ftell(f);
  fseek(f, 0, SEEK_SET);
  uint32_t n = 0;
  if (size >= 84) {
    fseek(f, 80, SEEK_SET);
    if (fread(&n, 4, 1, f) != 1) n = 0;
    fseek(f, 0, SEEK_SET);
  }
  /* ASCII starts with "solid"; so do some binaries, whose size then fits */
  int binary = !(got == 5 && !memcmp(head, "solid", 5)) || (size >= 84 && 84 + 50L * n == size);
  struct cgrid_mesh_s *m;
  cgrid_status st = cgrid_mesh_alloc(&m, CGRID_FMT_STL, path);
  if (!st) {
    snprintf(m->variant, sizeof m->variant, binary ? "stl-binary" : "stl-ascii");
    st = binary ? read_binary(path, f, size, m) : read_ascii(path, m);
  }
  fclose(f);
  if (st) {
    cgrid_mesh_destroy(&m);
    return st;
  }
  *out = m;
  return CGRID_SUCCESS;
}

static void facet_normal(const double *x, const int64_t *t, double *nrm) {
  const double *a = x + 3 * t[0], *b = x + 3 * t[1], *c = x + 3 * t[2];
  double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  nrm[0] = u[1] * v[2] - u[2] * v[1];
  nrm[1] = u[2] * v[0] - u[0] * v[2];
  nrm[2] = u[0] * v[1] - u[1] * v[0];
  double l = sqrt(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]);
  for (int k = 0; k < 3; k++) nrm[k] = l > 0 ? nrm[k] / l + 0.0 : 0; /* no -0 */
}

static cgrid_status write_stl(const struct cgrid_mesh_s *m, const double *x, int marker, FILE *f) {
  int binary = !strcmp(m->variant, "stl-binary");
  if (binary) {
    unsigned char hdr[80] = {0};
    memcpy(hdr, m->header, strnlen(m->header, 80));
    uint32_t n = (uint32_t)m->ncells;
    fwrite(hdr, 1, 80, f);
    fwrite(&n, 4, 1, f);
  } else fprintf(f, "solid %s\n", m->header);
  for (size_t t = 0; t < m->ncells; t++) {
    const int64_t *tri = m->conn + 3 * t;
    double nrm[3];
    facet_normal(x, tri, nrm);
    if (binary) {
      float v[12];
      unsigned char rec[50] = {0};
      for (int k = 0; k < 3; k++) v[k] = (float)nrm[k];
      for (int q = 0; q < 3; q++)
        for (int k = 0; k < 3; k++) v[3 + 3 * q + k] = (float)x[3 * tri[q] + k];
      memcpy(rec, v, 48);
      fwrite(rec, 1, 50, f);
    } else {
      fprintf(f, "  facet normal %.9g %.9g %.9g\n    outer loop\n", nrm[0], nrm[1], nrm[2]);
      for (int q = 0; q < 3; q++)
        fprintf(f, "      vertex %.17g %.17g %.17g\n", x[3 * tri[q]], x[3 * tri[q] + 1],
                x[3 * tri[q] + 2]);
      fprintf(f, "    endloop\n  endfacet\n");
    }
  }
  if (!binary) fprintf(f, "endsolid %s\n", m->header);
  return CGRID_SUCCESS;
}

/* ASCII STL: "solid", then facets (a binary one's size is checked when read). */
static int probe_stl(const unsigned char *head, size_t n) {
  const char *s = (const char *)head;
  s += strspn(s, " \t\r\n");
  return !strncmp(s, "solid", 5) && strstr(s, "facet") != NULL;
}

const cgrid_format_ops cgrid_format_stl = {.name = "stl",
                                           .aliases = "",
                                           .extensions = "stl",
                                           .probe = probe_stl,
                                           .read = read_stl,
                                           .write = write_stl};
