/* Meshes read from files: the common object, format dispatch, accessors. */
#include <ctype.h>
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "mesh_impl.h"

cgrid_status cgrid_mesh_alloc(cgrid_mesh *out, cgrid_format fmt, const char *path) {
  struct cgrid_mesh_s *m;
  CGRID_CALL(cgrid_calloc(1, sizeof *m, &m));
  m->format = fmt;
  snprintf(m->path, sizeof m->path, "%s", path ? path : "");
  *out = m;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_mesh_set_points(struct cgrid_mesh_s *m, int dim, size_t npts, double *x) {
  free(m->x);
  m->dim = dim;
  m->npts = npts;
  m->x = x;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_mesh_destroy(cgrid_mesh *mp) {
  if (!mp || !*mp) return CGRID_SUCCESS;
  struct cgrid_mesh_s *m = *mp;
  for (int i = 0; i < m->nmark; i++) {
    free(m->marks[i].etype);
    free(m->marks[i].eoff);
    free(m->marks[i].enodes);
    free(m->marks[i].pts);
  }
  free(m->marks);
  free(m->x);
  free(m->conn);
  free(m->etype);
  free(m->eoff);
  free(m->enodes);
  free(m->eid);
  free(m->pid);
  free(m->bdims);
  free(m->iblank);
  free(m->tail);
  free(m->cgz);
  free(m);
  *mp = NULL;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_mesh_read(const char *path, cgrid_format fmt, int dim_hint, cgrid_mesh *out) {
  CGRID_CHECK(path && out, CGRID_ERR_INVALID_ARG, "path or output handle is NULL");
  *out = NULL;
  CGRID_CHECK(dim_hint == 0 || dim_hint == 2 || dim_hint == 3, CGRID_ERR_INVALID_ARG,
              "%s: dimension hint must be 0, 2 or 3, got %d", path, dim_hint);
  CGRID_CALL(cgrid_regular_file("", path));
  if (fmt == CGRID_FMT_AUTO) fmt = cgrid_format_detect(path);
  const cgrid_format_ops *f = cgrid_format_get(fmt);
  CGRID_CHECK(f, CGRID_ERR_INVALID_ARG, "%s: unknown format %d", path, (int)fmt);
  CGRID_CHECK(f->read, CGRID_ERR_INVALID_ARG, "%s: cannot read this format (%s is output only)",
              path, f->name);
  CGRID_CALL(f->read(path, dim_hint, out));
  if ((*out)->format == CGRID_FMT_AUTO) (*out)->format = fmt;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_mesh_get_info(cgrid_mesh m, cgrid_mesh_info *in) {
  CGRID_CHECK(m && in, CGRID_ERR_INVALID_ARG, "mesh or output is NULL");
  in->format_name = m->variant;
  in->dim = m->dim;
  in->npts = m->npts;
  in->nper = m->conn ? m->nper : 0;
  in->ncells = m->conn ? m->ncells : 0;
  in->nmarkers = m->nmark;
  in->nblocks = m->nblocks;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_mesh_coords(cgrid_mesh m, const double **x) {
  CGRID_CHECK(m && x, CGRID_ERR_INVALID_ARG, "mesh or output is NULL");
  *x = m->x;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_mesh_cells(cgrid_mesh m, int *nper, size_t *ncells, const int64_t **conn) {
  CGRID_CHECK(m && nper && ncells && conn, CGRID_ERR_INVALID_ARG, "NULL argument");
  *nper = m->conn ? m->nper : 0;
  *ncells = m->conn ? m->ncells : 0;
  *conn = m->conn;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_mesh_marker(cgrid_mesh m, int i, const char **name, size_t *npts,
                               const int64_t **idx) {
  CGRID_CHECK(m && i >= 0 && i < m->nmark, CGRID_ERR_INVALID_ARG, "marker %d out of range 0..%d",
              i, m ? m->nmark - 1 : -1);
  if (name) *name = m->marks[i].name;
  if (npts) *npts = m->marks[i].npts;
  if (idx) *idx = m->marks[i].pts;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_mesh_find_marker(cgrid_mesh m, const char *name, int *i) {
  CGRID_CHECK(m && name && i, CGRID_ERR_INVALID_ARG, "NULL argument");
  for (int k = 0; k < m->nmark; k++)
    if (!strcmp(m->marks[k].name, name)) {
      *i = k;
      return CGRID_SUCCESS;
    }
  char list[1024] = "";
  size_t used = 0;
  for (int k = 0; k < m->nmark && used < sizeof list; k++)
    used += snprintf(list + used, sizeof list - used, "%s%s", k ? ", " : "", m->marks[k].name);
  return CGRID_ERR(CGRID_ERR_NOT_FOUND, "%s: no marker '%s' (markers: %s)", m->path, name,
                   m->nmark ? list : "none");
}

cgrid_status cgrid_mesh_write_as(cgrid_mesh m, const double *x, cgrid_format fmt, int marker,
                                 const char *path) {
  CGRID_CHECK(m && path, CGRID_ERR_INVALID_ARG, "mesh or path is NULL");
  if (!x) x = m->x;
  size_t bad;
  CGRID_CHECK(cgrid_all_finite(x, m->npts * m->dim, &bad), CGRID_ERR_NOT_FINITE,
              "%s: point %zu to write is not finite", path, bad / m->dim);
  const cgrid_format_ops *f = cgrid_format_get(fmt);
  CGRID_CHECK(f && (f->write || f->write_file), CGRID_ERR_INVALID_ARG,
              "%s: cannot write format %d%s%s", path, (int)fmt, f ? " " : "", f ? f->name : "");
  if (f->write_file) return f->write_file(m, x, path);
  cgrid_atomic_file af;
  CGRID_CALL(cgrid_atomic_open(&af, path));
  cgrid_status st = f->write(m, x, marker, af.f);
  cgrid_status cst = cgrid_atomic_close(&af, st == CGRID_SUCCESS);
  return st ? st : cst;
}

cgrid_status cgrid_mesh_write(cgrid_mesh m, const double *x, const char *path) {
  CGRID_CHECK(m != NULL, CGRID_ERR_INVALID_ARG, "mesh is NULL");
  return cgrid_mesh_write_as(m, x, m->format, -1, path);
}

/* ---- text helpers ------------------------------------------------------ */
cgrid_status cgrid_lines_open(cgrid_lines *r, const char *path) {
  memset(r, 0, sizeof *r);
  r->path = path;
  r->f = fopen(path, "rb");
  CGRID_CHECK(r->f != NULL, CGRID_ERR_IO, "cannot open '%s': %s", path, strerror(errno));
  if (fseek(r->f, 0, SEEK_END) == 0) r->size = ftell(r->f);
  rewind(r->f);
  return CGRID_SUCCESS;
}

/* A line of at most cgrid_max_line() bytes and without NUL bytes (which
 * would end the string early: "0.\0 1" would read as 0); either stops
 * the reading with r->err set. */
int cgrid_lines_next(cgrid_lines *r) {
  if (r->err) return 0;
  size_t n = 0, max = (size_t)cgrid_max_line();
  int nul = 0, got = 0;
  for (;;) { /* by chunks of the stream's buffer: memchr, not a call a byte */
    if (r->bpos == r->blen) {
      r->blen = fread(r->buf, 1, sizeof r->buf, r->f);
      r->bpos = 0;
      if (!r->blen) break;
    }
    const char *at = r->buf + r->bpos, *nl = memchr(at, '\n', r->blen - r->bpos);
    size_t seg = nl ? (size_t)(nl - at) : r->blen - r->bpos;
    got = 1;
    if (n + seg + 1 > r->cap) {
      size_t cap = 2 * (n + seg + 1);
      if (n + seg + 1 > max) {
        r->err = CGRID_ERR(CGRID_ERR_PARSE, "%s:%ld: line longer than %zu bytes (a binary file, "
                           "or no line breaks?)", r->path, r->lineno + 1, max);
        return 0;
      }
      char *grown = realloc(r->line, cap < max ? cap : max);
      if (!grown) {
        r->err = CGRID_ERR(CGRID_ERR_OUT_OF_MEMORY, "%s:%ld: a line of %zu bytes", r->path,
                           r->lineno + 1, cap);
        return 0;
      }
      r->line = grown;
      r->cap = cap < max ? cap : max;
    }
    nul |= memchr(at, '\0', seg) != NULL;
    memcpy(r->line + n, at, seg);
    n += seg;
    r->bpos += seg + (nl != NULL);
    if (nl) break;
  }
  if (!got) return 0;
  r->lineno++;
  r->line[n] = '\0';
  while (n > 0 && r->line[n - 1] == '\r') r->line[--n] = '\0';
  if (nul) {
    r->err = CGRID_ERR(CGRID_ERR_PARSE, "%s:%ld: a NUL byte in the line (a binary file?)", r->path,
                       r->lineno);
    return 0;
  }
  return 1;
}

cgrid_status cgrid_lines_end(const cgrid_lines *r) {
  if (r->err) return r->err;
  if (ferror(r->f))
    return CGRID_ERR(CGRID_ERR_IO, "%s: read error after line %ld", r->path, r->lineno);
  return CGRID_SUCCESS;
}

void cgrid_lines_close(cgrid_lines *r) {
  if (r->f) fclose(r->f);
  free(r->line);
  r->f = NULL;
  r->line = NULL;
}

int cgrid_parse_doubles(const char *s, double *v, int max, const char **bad) {
  int n = 0;
  while (*s) {
    while (*s == ' ' || *s == '\t' || *s == ',' || *s == ';') s++;
    if (!*s) break;
    char *end;
    errno = 0;
    double d = strtod(s, &end);
    if (end == s || errno == ERANGE || (*end && !strchr(" \t,;", *end))) {
      if (bad) *bad = s;
      return -1;
    }
    if (n < max) v[n] = d;
    n++;
    s = end;
  }
  return n;
}

int cgrid_blank_or_comment(const char *s, const char *cc) {
  while (*s == ' ' || *s == '\t') s++;
  return *s == '\0' || (cc && strchr(cc, *s));
}

cgrid_status cgrid_mesh_block_dims(cgrid_mesh m, int b, int *dims) {
  CGRID_CHECK(m && dims && b >= 0 && b < m->nblocks && m->bdims, CGRID_ERR_INVALID_ARG,
              "block %d out of range (the mesh has %d)", b, m ? m->nblocks : 0);
  memcpy(dims, m->bdims[b], 3 * sizeof(int));
  return CGRID_SUCCESS;
}

const char *cgrid_mesh_path(cgrid_mesh m) { return m ? m->path : ""; }
