/* A file format in one file: the vertices of Wavefront OBJ files ("v x y
 * [z]" lines; faces and everything else are skipped), read and written.
 * The test suite builds it into test_format_example, which adds it to the
 * format table with cgrid_format_add; a built-in format is the same file
 * under host/io/ and one line in host/io/formats.c. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_impl.h"

static cgrid_status read_obj(const char *path, int dim_hint, cgrid_mesh *out) {
  cgrid_lines r;
  CGRID_CALL(cgrid_lines_open(&r, path));
  cgrid_status st = CGRID_SUCCESS;
  double *x = NULL, v[4];
  size_t n = 0, cap = 0;
  int dim = dim_hint;
  while (!st && cgrid_lines_next(&r)) {
    if (r.line[0] != 'v' || r.line[1] != ' ') continue; /* not a vertex */
    const char *bad = NULL;
    int k = cgrid_parse_doubles(r.line + 2, v, 4, &bad);
    if (!dim) dim = k;
    int finite = 1;
    for (int c = 0; c < k && c < 4; c++) finite &= isfinite(v[c]) != 0;
    if (k != dim || (dim != 2 && dim != 3) || !finite) {
      st = CGRID_PARSE_ERR(r, "%s:%ld: expected 'v x y [z]' like the first vertex, got '%.40s'",
                           path, r.lineno, r.line);
      break;
    }
    if (n == cap) { /* grow, within the limit on points read */
      st = cgrid_limit_check(CGRID_LIMIT_POINTS, (uint64_t)n + 1, "%s:%ld", path, r.lineno);
      double *nx = st ? NULL : realloc(x, (cap = cap ? 2 * cap : 64) * 3 * sizeof(double));
      if (!st && !nx) st = CGRID_ERR(CGRID_ERR_OUT_OF_MEMORY, "%s: %zu points", path, cap);
      if (st) break;
      x = nx;
    }
    for (int c = 0; c < dim; c++) x[n * dim + c] = v[c];
    n++;
  }
  if (!st) st = cgrid_lines_end(&r);
  if (!st && !n) st = CGRID_PARSE_ERR(r, "%s: no 'v x y [z]' lines", path);
  struct cgrid_mesh_s *m = NULL; /* CGRID_FMT_AUTO: the format that read it */
  if (!st) st = cgrid_mesh_alloc(&m, CGRID_FMT_AUTO, path);
  if (!st) {
    snprintf(m->variant, sizeof m->variant, "obj");
    cgrid_mesh_set_points(m, dim, n, x);
    x = NULL;
    *out = m;
  }
  free(x);
  cgrid_lines_close(&r);
  return st;
}

/* Into a temporary that the library renames once this succeeds. */
static cgrid_status write_obj(const struct cgrid_mesh_s *m, const double *x, int marker, FILE *f) {
  fprintf(f, "# %zu vertices\n", m->npts);
  for (size_t p = 0; p < m->npts; p++) {
    fputc('v', f);
    for (int c = 0; c < m->dim; c++) fprintf(f, " %.17g", x[p * m->dim + c]);
    fputc('\n', f);
  }
  return CGRID_SUCCESS;
}

/* Files without the extension: an OBJ file opens with comments and vertices. */
static int probe_obj(const unsigned char *head, size_t n) {
  const char *s = (const char *)head;
  while (*s == '#') s += strcspn(s, "\n") + (s[strcspn(s, "\n")] != '\0');
  return s[0] == 'v' && s[1] == ' ';
}

const cgrid_format_ops cgrid_format_obj = {.name = "obj",
                                           .aliases = "wavefront",
                                           .extensions = "obj",
                                           .probe = probe_obj,
                                           .read = read_obj,
                                           .write = write_obj};
