/* Column point files ("x y [z]", '#' comments, ',' or blanks between
 * numbers) and airfoil .dat files: Selig (a name line, then x y from the
 * trailing edge round the leading edge and back) and Lednicer (a name
 * line, "NU NL", then the upper and the lower surface from the leading
 * edge, blocks separated by blank lines). Points keep the file's order. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_impl.h"

static int is_count(double v) { return v >= 2 && v == floor(v) && v < 1e7; }

static cgrid_status read_points(const char *path, int dim_hint, cgrid_mesh *out) {
  cgrid_lines r;
  CGRID_CALL(cgrid_lines_open(&r, path));
  cgrid_status st = CGRID_SUCCESS;
  double *x = NULL;
  size_t n = 0, cap = 0;
  int dim = dim_hint, ncols = 0, lednicer = 0;
  long first_data = 0;
  char header[512] = "";
  double counts[2] = {0, 0};
  while (cgrid_lines_next(&r)) {
    if (cgrid_blank_or_comment(r.line, "#")) continue;
    double v[4];
    const char *bad = NULL;
    int k = cgrid_parse_doubles(r.line, v, 4, &bad);
    if (k < 0) {
      if (!first_data && !header[0]) { /* a name line before any number */
        snprintf(header, sizeof header, "%s", r.line);
        continue;
      }
      st = CGRID_PARSE_ERR(r, "%s:%ld: expected numbers (x y [z]), got '%.40s'", path, r.lineno,
                           bad);
      goto done;
    }
    if (!first_data) {
      first_data = r.lineno;
      if (k == 2 && is_count(v[0]) && is_count(v[1]) && dim_hint != 3) {
        lednicer = 1; /* "NU NL": confirmed below by the point count */
        counts[0] = v[0];
        counts[1] = v[1];
        continue;
      }
    }
    if (!ncols) {
      ncols = k;
      if (!dim) dim = k >= 3 ? 3 : 2;
      if (k < dim || k > 3) {
        st = CGRID_PARSE_ERR(r, "%s:%ld: expected %s numbers per line, got %d", path, r.lineno,
                             dim == 3 ? "3" : "2 or 3", k);
        goto done;
      }
    } else if (k != ncols) {
      st = CGRID_PARSE_ERR(r, "%s:%ld: expected %d numbers like line %ld, got %d", path, r.lineno,
                           ncols, first_data, k);
      goto done;
    }
    for (int c = 0; c < k; c++)
      if (!isfinite(v[c])) {
        st = CGRID_PARSE_ERR(r, "%s:%ld: column %d is not a finite number", path, r.lineno, c + 1);
        goto done;
      }
    if (n == cap) {
      if ((st = cgrid_limit_check(CGRID_LIMIT_POINTS, (uint64_t)n + 1, "%s:%ld", path, r.lineno)))
        goto done;
      cap = cap ? 2 * cap : 256;
      double *nx = realloc(x, cap * 3 * sizeof(double));
      if (!nx) {
        st = CGRID_ERR(CGRID_ERR_OUT_OF_MEMORY, "%s: %zu points", path, cap);
        goto done;
      }
      x = nx;
    }
    for (int c = 0; c < dim; c++) x[n * dim + c] = v[c];
    n++;
  }
  if ((st = cgrid_lines_end(&r))) goto done;
  if (lednicer && (size_t)(counts[0] + counts[1]) != n) {
    st = CGRID_PARSE_ERR(r, "%s:%ld: Lednicer counts say %g + %g points, the file has %zu", path,
                         first_data, counts[0], counts[1], n);
    goto done;
  }
  if (n == 0) {
    st = CGRID_PARSE_ERR(r, "%s: no points (expected lines of x y [z])", path);
    goto done;
  }
  struct cgrid_mesh_s *m;
  CGRID_TRY(st, cgrid_mesh_alloc(&m, header[0] || lednicer ? CGRID_FMT_AIRFOIL : CGRID_FMT_POINTS,
                                 path), done);
  snprintf(m->variant, sizeof m->variant, "%s",
           lednicer ? "lednicer" : header[0] ? "selig" : "points");
  snprintf(m->header, sizeof m->header, "%s", header);
  m->lednicer_nu = lednicer ? (int)counts[0] : 0;
  cgrid_mesh_set_points(m, dim, n, x);
  x = NULL;
  *out = m;
done:
  free(x);
  cgrid_lines_close(&r);
  return st;
}

static cgrid_status write_points(const struct cgrid_mesh_s *m, const double *x, int marker,
                                 FILE *f) {
  if (m->header[0]) fprintf(f, "%s\n", m->header);
  int led = !strcmp(m->variant, "lednicer");
  if (led) fprintf(f, "%d. %zu.\n\n", m->lednicer_nu, m->npts - m->lednicer_nu);
  for (size_t p = 0; p < m->npts; p++) {
    if (led && p == (size_t)m->lednicer_nu) fputc('\n', f);
    for (int c = 0; c < m->dim; c++) fprintf(f, c ? " %.17g" : "%.17g", x[p * m->dim + c]);
    fputc('\n', f);
  }
  return CGRID_SUCCESS;
}

/* One reader for both: a name line or Lednicer counts make an airfoil. */
const cgrid_format_ops cgrid_format_points = {.name = "points",
                                              .aliases = "xyz",
                                              .extensions = "txt pts csv",
                                              .read = read_points,
                                              .write = write_points,
                                              .flags = CGRID_FORMAT_CURVE};
const cgrid_format_ops cgrid_format_airfoil = {.name = "airfoil",
                                               .aliases = "selig lednicer dat",
                                               .extensions = "dat",
                                               .read = read_points,
                                               .write = write_points,
                                               .flags = CGRID_FORMAT_CURVE};
