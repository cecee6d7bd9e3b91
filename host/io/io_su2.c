/* SU2 native meshes (.su2): NDIME, NELEM + elements, NPOIN + points,
 * NMARK + MARKER_TAG/MARKER_ELEMS + boundary elements; '%' comments. Element
 * types are VTK's. Text after the markers (e.g. FFD boxes) is kept
 * verbatim. Also SU2's SURFACE_FILE ("GlobalID x y [z]" per line). */
#include <ctype.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_impl.h"

static int nodes_of(int type) {
  switch (type) {
    case 3: return 2;  /* line */
    case 5: return 3;  /* triangle */
    case 9: return 4;  /* quadrilateral */
    case 10: return 4; /* tetrahedron */
    case 12: return 8; /* hexahedron */
    case 13: return 6; /* prism */
    case 14: return 5; /* pyramid */
    default: return 0;
  }
}

/* "KEY= value" lines: value of key, or NULL. */
static const char *keyword(const char *line, const char *key) {
  while (*line == ' ' || *line == '\t') line++;
  size_t n = strlen(key);
  if (strncmp(line, key, n) != 0) return NULL;
  line += n;
  while (*line == ' ' || *line == '\t') line++;
  if (*line != '=') return NULL;
  line++;
  while (*line == ' ' || *line == '\t') line++;
  return line;
}

/* A point id: a whole number that fits an int64 (no out-of-range cast). */
static int is_id(double v) {
  return v >= 0 && v < 0x1p63 && v == floor(v);
}

static int next_data(cgrid_lines *r) {
  while (cgrid_lines_next(r))
    if (!cgrid_blank_or_comment(r->line, "%")) return 1;
  return 0;
}

static cgrid_status count_value(cgrid_lines *r, const char *key, long *v, long min) {
  if (!next_data(r))
    return r->err ? r->err
                  : CGRID_PARSE_ERR(r, "%s:%ld: expected '%s= N', got end of file", r->path,
                                    r->lineno, key);
  const char *s = keyword(r->line, key);
  char *end;
  *v = s ? strtol(s, &end, 10) : -1;
  if (!s || end == s || *v < min || *v == LONG_MAX)
    return CGRID_PARSE_ERR(r, "%s:%ld: expected '%s= N' with N >= %ld, got '%.60s'", r->path,
                           r->lineno, key, min, r->line);
  if (*v > r->size) /* each entry takes at least a byte: the file is too short */
    return CGRID_PARSE_ERR(r, "%s:%ld: %s= %ld exceeds what a %ld-byte file can hold", r->path,
                           r->lineno, key, *v, r->size);
  return CGRID_SUCCESS;
}

/* n elements: "type n1 .. nk [id]" lines. */
static cgrid_status read_elements(cgrid_lines *r, size_t n, size_t npoin_known, int **etype,
                                  size_t **eoff, int64_t **enodes, int64_t **eid) {
  CGRID_CALL(cgrid_limit_check(CGRID_LIMIT_POINTS, n, "%s:%ld: elements (each of at least two)",
                               r->path, r->lineno));
  CGRID_CALL(cgrid_calloc(n, sizeof(int), etype));
  CGRID_CALL(cgrid_calloc(n + 1, sizeof(size_t), eoff));
  CGRID_CALL(cgrid_calloc(n * 8 + 1, sizeof(int64_t), enodes));
  if (eid) CGRID_CALL(cgrid_calloc(n + 1, sizeof(int64_t), eid));
  for (size_t e = 0; e < n; e++) {
    if (!next_data(r))
      return r->err ? r->err
                    : CGRID_PARSE_ERR(r, "%s:%ld: file ends after %zu of %zu elements", r->path,
                                      r->lineno, e, n);
    char *s = r->line, *end;
    long v[10];
    int k = 0;
    for (; k < 10; k++) {
      v[k] = strtol(s, &end, 10);
      if (end == s) break;
      s = end;
    }
    while (*s == ' ' || *s == '\t') s++;
    int nn = k > 0 ? nodes_of((int)v[0]) : 0;
    if (*s || nn == 0 || (k != nn + 1 && k != nn + 2))
      return CGRID_PARSE_ERR(r,
                             "%s:%ld: expected an element 'type node..[id]' (types 3 5 9 10 12 "
                             "13 14), got '%.60s'",
                             r->path, r->lineno, r->line);
    (*etype)[e] = (int)v[0];
    (*eoff)[e + 1] = (*eoff)[e] + nn;
    for (int q = 0; q < nn; q++) {
      if (v[1 + q] < 0 || (npoin_known && (size_t)v[1 + q] >= npoin_known))
        return CGRID_PARSE_ERR(r, "%s:%ld: node %ld out of range", r->path, r->lineno, v[1 + q]);
      (*enodes)[(*eoff)[e] + q] = v[1 + q];
    }
    if (eid) (*eid)[e] = k == nn + 2 ? v[nn + 1] : -1;
  }
  return CGRID_SUCCESS;
}

static int cmp64(const void *a, const void *b) {
  int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
  return (x > y) - (x < y);
}

static cgrid_status marker_points(cgrid_marker *mk) {
  size_t n = mk->eoff[mk->nelem];
  CGRID_CALL(cgrid_calloc(n ? n : 1, sizeof(int64_t), &mk->pts));
  memcpy(mk->pts, mk->enodes, n * sizeof(int64_t));
  qsort(mk->pts, n, sizeof(int64_t), cmp64);
  size_t u = 0;
  for (size_t i = 0; i < n; i++)
    if (u == 0 || mk->pts[i] != mk->pts[u - 1]) mk->pts[u++] = mk->pts[i];
  mk->npts = u;
  return CGRID_SUCCESS;
}

static cgrid_status read_body(cgrid_lines *r, struct cgrid_mesh_s *m) {
  long ndime, nelem, npoin, nmark;
  CGRID_CALL(count_value(r, "NDIME", &ndime, 2));
  if (ndime != 2 && ndime != 3)
    return CGRID_PARSE_ERR(r, "%s:%ld: NDIME must be 2 or 3, got %ld", r->path, r->lineno, ndime);
  m->dim = (int)ndime;
  CGRID_CALL(count_value(r, "NELEM", &nelem, 0));
  m->nelem = (size_t)nelem;
  CGRID_CALL(read_elements(r, m->nelem, 0, &m->etype, &m->eoff, &m->enodes, &m->eid));
  CGRID_CALL(count_value(r, "NPOIN", &npoin, 1));
  { /* "NPOIN= n [ndomain]" */
    const char *s = keyword(r->line, "NPOIN");
    char *end;
    strtol(s, &end, 10);
    long nd = strtol(end, &end, 10);
    m->npoin_domain = nd > 0 ? (size_t)nd : 0;
  }
  m->npts = (size_t)npoin;
  CGRID_CALL(cgrid_limit_check(CGRID_LIMIT_POINTS, m->npts, "%s:%ld: NPOIN", r->path, r->lineno));
  CGRID_CALL(cgrid_calloc(m->npts * m->dim, sizeof(double), &m->x));
  CGRID_CALL(cgrid_calloc(m->npts, sizeof(int64_t), &m->pid));
  for (size_t p = 0; p < m->npts; p++) {
    if (!next_data(r))
      return r->err ? r->err
                    : CGRID_PARSE_ERR(r, "%s:%ld: file ends after %zu of %zu points", r->path,
                                      r->lineno, p, m->npts);
    double v[5];
    const char *bad;
    int k = cgrid_parse_doubles(r->line, v, 5, &bad);
    if (k != m->dim && k != m->dim + 1)
      return CGRID_PARSE_ERR(r, "%s:%ld: expected a point '%s [id]', got '%.60s'", r->path,
                             r->lineno, m->dim == 2 ? "x y" : "x y z", r->line);
    for (int c = 0; c < m->dim; c++)
      if (!isfinite(v[c]))
        return CGRID_PARSE_ERR(r, "%s:%ld: point %zu: coordinate %d is not a finite number",
                               r->path, r->lineno, p, c + 1);
    for (int c = 0; c < m->dim; c++) m->x[p * m->dim + c] = v[c];
    m->pid[p] = k == m->dim + 1 && is_id(v[m->dim]) ? (int64_t)v[m->dim] : -1;
  }
  for (size_t q = 0; q < m->eoff[m->nelem]; q++)
    if ((size_t)m->enodes[q] >= m->npts)
      return CGRID_PARSE_ERR(r, "%s: element node %lld exceeds NPOIN= %zu", r->path,
                             (long long)m->enodes[q], m->npts);
  CGRID_CALL(count_value(r, "NMARK", &nmark, 0));
  m->nmark = (int)nmark;
  CGRID_CALL(cgrid_calloc(nmark ? nmark : 1, sizeof(cgrid_marker), &m->marks));
  for (long k = 0; k < nmark; k++) {
    cgrid_marker *mk = &m->marks[k];
    int more = next_data(r);
    if (!more && r->err) return r->err;
    if (!more || !keyword(r->line, "MARKER_TAG"))
      return CGRID_PARSE_ERR(r, "%s:%ld: expected 'MARKER_TAG= name' for marker %ld of %ld",
                             r->path, r->lineno, k + 1, nmark);
    snprintf(mk->name, sizeof mk->name, "%s", keyword(r->line, "MARKER_TAG"));
    for (char *e = mk->name + strlen(mk->name); e > mk->name && isspace((unsigned char)e[-1]);)
      *--e = '\0';
    long ne;
    CGRID_CALL(count_value(r, "MARKER_ELEMS", &ne, 0));
    mk->nelem = (size_t)ne;
    CGRID_CALL(read_elements(r, mk->nelem, m->npts, &mk->etype, &mk->eoff, &mk->enodes, NULL));
    CGRID_CALL(marker_points(mk));
  }
  /* whatever follows is kept as it is */
  size_t cap = 0, len = 0;
  while (cgrid_lines_next(r)) {
    size_t l = strlen(r->line);
    if (len + l + 2 > cap) {
      cap = 2 * (len + l + 2);
      char *t = realloc(m->tail, cap);
      if (!t) return CGRID_ERR(CGRID_ERR_OUT_OF_MEMORY, "%s: trailing text", r->path);
      m->tail = t;
    }
    memcpy(m->tail + len, r->line, l);
    len += l;
    m->tail[len++] = '\n';
    m->tail[len] = '\0';
  }
  CGRID_CALL(cgrid_lines_end(r));
  /* uniform volume/surface cells for output */
  int uniform = m->nelem > 0;
  for (size_t e = 1; e < m->nelem && uniform; e++) uniform = m->etype[e] == m->etype[0];
  if (uniform) {
    m->nper = nodes_of(m->etype[0]);
    m->ncells = m->nelem;
    CGRID_CALL(cgrid_calloc(m->nelem * m->nper, sizeof(int64_t), &m->conn));
    memcpy(m->conn, m->enodes, m->nelem * m->nper * sizeof(int64_t));
  }
  return CGRID_SUCCESS;
}

static cgrid_status read_su2(const char *path, int dim_hint, cgrid_mesh *out) {
  cgrid_lines r;
  CGRID_CALL(cgrid_lines_open(&r, path));
  struct cgrid_mesh_s *m;
  cgrid_status st = cgrid_mesh_alloc(&m, CGRID_FMT_SU2, path);
  if (!st) {
    snprintf(m->variant, sizeof m->variant, "su2");
    st = read_body(&r, m);
  }
  cgrid_lines_close(&r);
  if (st) {
    cgrid_mesh_destroy(&m);
    return st;
  }
  *out = m;
  return CGRID_SUCCESS;
}

static void write_elements(FILE *f, size_t n, const int *etype, const size_t *eoff,
                           const int64_t *enodes, const int64_t *eid) {
  for (size_t e = 0; e < n; e++) {
    fprintf(f, "%d", etype[e]);
    for (size_t q = eoff[e]; q < eoff[e + 1]; q++) fprintf(f, "\t%lld", (long long)enodes[q]);
    if (eid && eid[e] >= 0) fprintf(f, "\t%lld", (long long)eid[e]);
    fputc('\n', f);
  }
}

static cgrid_status write_su2(const struct cgrid_mesh_s *m, const double *x, int marker, FILE *f) {
  fprintf(f, "NDIME= %d\nNELEM= %zu\n", m->dim, m->nelem);
  write_elements(f, m->nelem, m->etype, m->eoff, m->enodes, m->eid);
  if (m->npoin_domain) fprintf(f, "NPOIN= %zu\t%zu\n", m->npts, m->npoin_domain);
  else fprintf(f, "NPOIN= %zu\n", m->npts);
  for (size_t p = 0; p < m->npts; p++) {
    for (int c = 0; c < m->dim; c++) fprintf(f, "\t%.17g", x[p * m->dim + c]);
    if (m->pid && m->pid[p] >= 0) fprintf(f, "\t%lld", (long long)m->pid[p]);
    fputc('\n', f);
  }
  fprintf(f, "NMARK= %d\n", m->nmark);
  for (int k = 0; k < m->nmark; k++) {
    const cgrid_marker *mk = &m->marks[k];
    fprintf(f, "MARKER_TAG= %s\nMARKER_ELEMS= %zu\n", mk->name, mk->nelem);
    write_elements(f, mk->nelem, mk->etype, mk->eoff, mk->enodes, NULL);
  }
  if (m->tail) fputs(m->tail, f);
  return CGRID_SUCCESS;
}

static cgrid_status write_su2_surface(const struct cgrid_mesh_s *m, const double *x, int marker,
                                      FILE *f) {
  CGRID_CHECK(marker < m->nmark, CGRID_ERR_INVALID_ARG, "%s: marker %d does not exist", m->path,
              marker);
  size_t n = marker >= 0 ? m->marks[marker].npts : m->npts;
  for (size_t i = 0; i < n; i++) {
    size_t p = marker >= 0 ? (size_t)m->marks[marker].pts[i] : i;
    long long gid = (m->format == CGRID_FMT_SU2_SURFACE && m->pid) ? m->pid[p] : (long long)p;
    fprintf(f, "%lld", gid);
    for (int c = 0; c < m->dim; c++) fprintf(f, "\t%.17g", x[p * m->dim + c]);
    fputc('\n', f);
  }
  return CGRID_SUCCESS;
}

static cgrid_status read_su2_surface(const char *path, int dim_hint, cgrid_mesh *out) {
  cgrid_lines r;
  CGRID_CALL(cgrid_lines_open(&r, path));
  cgrid_status st = CGRID_SUCCESS;
  size_t n = 0, cap = 0;
  double *x = NULL;
  int64_t *id = NULL;
  int dim = 0;
  while (cgrid_lines_next(&r)) {
    if (cgrid_blank_or_comment(r.line, "%#")) continue;
    double v[5];
    const char *bad;
    int k = cgrid_parse_doubles(r.line, v, 5, &bad);
    if (!dim) dim = k - 1;
    if (k < 3 || k > 4 || k - 1 != dim || !is_id(v[0])) {
      st = CGRID_PARSE_ERR(r,
                           "%s:%ld: expected 'GlobalID x y [z]' like the first line, got "
                           "'%.60s'",
                           path, r.lineno, r.line);
      goto done;
    }
    if (n == cap) {
      if ((st = cgrid_limit_check(CGRID_LIMIT_POINTS, (uint64_t)n + 1, "%s:%ld", path, r.lineno)))
        goto done;
      cap = cap ? 2 * cap : 256;
      double *nx = realloc(x, cap * 3 * sizeof(double));
      int64_t *ni = nx ? realloc(id, cap * sizeof(int64_t)) : NULL;
      if (nx) x = nx;
      if (ni) id = ni;
      if (!nx || !ni) {
        st = CGRID_ERR(CGRID_ERR_OUT_OF_MEMORY, "%s", path);
        goto done;
      }
    }
    id[n] = (int64_t)v[0];
    for (int c = 0; c < dim; c++)
      if (!isfinite(v[1 + c])) {
        st = CGRID_PARSE_ERR(r, "%s:%ld: coordinate %d is not a finite number", path, r.lineno,
                             c + 1);
        goto done;
      }
    for (int c = 0; c < dim; c++) x[n * dim + c] = v[1 + c];
    n++;
  }
  if ((st = cgrid_lines_end(&r))) goto done;
  if (!n) {
    st = CGRID_PARSE_ERR(r, "%s: no 'GlobalID x y [z]' lines", path);
    goto done;
  }
  struct cgrid_mesh_s *m;
  CGRID_TRY(st, cgrid_mesh_alloc(&m, CGRID_FMT_SU2_SURFACE, path), done);
  snprintf(m->variant, sizeof m->variant, "su2-surface");
  cgrid_mesh_set_points(m, dim, n, x);
  m->pid = id;
  x = NULL;
  id = NULL;
  *out = m;
done:
  free(x);
  free(id);
  cgrid_lines_close(&r);
  return st;
}

/* A native mesh opens with NDIME= after its comments. */
static int probe_su2(const unsigned char *head, size_t n) {
  const char *s = (const char *)head;
  while (*s == '%' || *s == ' ' || *s == '\t' || *s == '\r' || *s == '\n')
    if (*s++ == '%') s += strcspn(s, "\n");
  return !strncmp(s, "NDIME", 5);
}

const cgrid_format_ops cgrid_format_su2 = {.name = "su2",
                                           .aliases = "",
                                           .extensions = "su2",
                                           .probe = probe_su2,
                                           .read = read_su2,
                                           .write = write_su2};
const cgrid_format_ops cgrid_format_su2_surface = {.name = "su2_surface",
                                                   .aliases = "surface_file",
                                                   .extensions = "",
                                                   .read = read_su2_surface,
                                                   .write = write_su2_surface};
