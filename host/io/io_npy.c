/* NumPy .npy arrays (format versions 1 and 2): little-endian float64,
 * C order, shape (n, 2) or (n, 3). The header is a Python dict literal;
 * only its three standard keys are read. */
#include <errno.h>
#include <limits.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "mesh_impl.h"

static const char *dict_value(const char *h, const char *key) {
  const char *p = strstr(h, key);
  if (!p) return NULL;
  p = strchr(p + strlen(key), ':');
  if (!p) return NULL;
  p++;
  while (*p == ' ') p++;
  return p;
}

static cgrid_status read_npy(const char *path, int dim_hint, cgrid_mesh *out) {
  FILE *f = fopen(path, "rb");
  CGRID_CHECK(f != NULL, CGRID_ERR_IO, "cannot open '%s'", path);
  unsigned char pre[12];
  cgrid_status st = CGRID_SUCCESS;
  char *hdr = NULL;
  double *x = NULL;
  if (fread(pre, 1, 10, f) != 10 || memcmp(pre, "\x93NUMPY", 6) != 0) {
    st = CGRID_ERR(CGRID_ERR_PARSE, "%s: not a .npy file (no \\x93NUMPY magic)", path);
    goto done;
  }
  size_t hlen;
  if (pre[6] == 1) hlen = pre[8] | (pre[9] << 8);
  else if (pre[6] == 2 || pre[6] == 3) {
    if (fread(pre + 10, 1, 2, f) != 2) {
      st = CGRID_ERR(CGRID_ERR_PARSE, "%s: truncated header", path);
      goto done;
    }
    hlen = pre[8] | (pre[9] << 8) | ((size_t)pre[10] << 16) | ((size_t)pre[11] << 24);
  } else {
    st = CGRID_ERR(CGRID_ERR_PARSE, "%s: unknown .npy version %d", path, pre[6]);
    goto done;
  }
  if (hlen > 1 << 20 || !(hdr = calloc(hlen + 1, 1)) || fread(hdr, 1, hlen, f) != hlen) {
    st = CGRID_ERR(CGRID_ERR_PARSE, "%s: truncated or oversized header (%zu bytes)", path, hlen);
    goto done;
  }
  const char *descr = dict_value(hdr, "'descr'"), *fo = dict_value(hdr, "'fortran_order'"),
             *shape = dict_value(hdr, "'shape'");
  if (!descr || strncmp(descr, "'<f8'", 5) || !fo || strncmp(fo, "False", 5) || !shape) {
    st = CGRID_ERR(CGRID_ERR_PARSE, "%s: expected a little-endian float64 C-order array "
                   "('<f8', fortran_order False), header: %.120s", path, hdr);
    goto done;
  }
  char *end;
  errno = 0;
  unsigned long long un = shape[0] == '(' && shape[1] != '-' ? strtoull(shape + 1, &end, 10) : 0;
  long n = -1, d = -1;
  if (un && errno != ERANGE && sscanf(end, ", %ld)", &d) == 1 && (d == 2 || d == 3))
    n = un > (unsigned long long)LONG_MAX ? LONG_MAX : (long)un;
  if (n < 1) {
    st = CGRID_ERR(CGRID_ERR_PARSE,
                   "%s: expected shape (n, 2) or (n, 3) with n >= 1, header: "
                   "%.120s",
                   path, hdr);
    goto done;
  }
  CGRID_TRY(
      st, cgrid_limit_check(CGRID_LIMIT_POINTS, (uint64_t)n, "%s: shape (%llu, %ld)", path, un, d),
      done);
  long at = ftell(f), size = -1;
  if (at >= 0 && fseek(f, 0, SEEK_END) == 0) size = ftell(f);
  if (size < 0 || fseek(f, at, SEEK_SET) != 0) {
    st = CGRID_ERR(CGRID_ERR_IO, "%s: cannot find the file's size", path);
    goto done;
  }
  if ((uint64_t)(size - at) < (uint64_t)n * d * sizeof(double)) {
    st = CGRID_ERR(CGRID_ERR_PARSE,
                   "%s: shape (%ld, %ld) needs %llu bytes of data, the file has "
                   "%ld after its header: truncated",
                   path, n, d, (unsigned long long)n * d * sizeof(double), size - at);
    goto done;
  }
  CGRID_TRY(st, cgrid_calloc((size_t)n * d, sizeof(double), &x), done);
  size_t m_hdr = (size_t)at, got = fread(x, sizeof(double), (size_t)n * d, f);
  if (got != (size_t)n * d) {
    st = CGRID_ERR(CGRID_ERR_PARSE, "%s: %zu of %ld values present: truncated", path, got, n * d);
    goto done;
  }
  size_t bad;
  if (!cgrid_all_finite(x, (size_t)n * d, &bad)) {
    st = CGRID_ERR(CGRID_ERR_PARSE, "%s: row %zu (byte offset %zu) is not finite", path, bad / d,
                   (size_t)m_hdr + bad * sizeof(double));
    goto done;
  }
  struct cgrid_mesh_s *m;
  CGRID_TRY(st, cgrid_mesh_alloc(&m, CGRID_FMT_NPY, path), done);
  snprintf(m->variant, sizeof m->variant, "npy");
  cgrid_mesh_set_points(m, (int)d, (size_t)n, x);
  m->npy_header = (pre[6] == 1 ? 10 : 12) + hlen;
  x = NULL;
  *out = m;
done:
  free(hdr);
  free(x);
  fclose(f);
  return st;
}

/* Header of a (rows, cols) float64 C-order array, ending on a 64-byte
 * boundary (numpy today) or at keep bytes (the length of a file read, as
 * older numpy aligned to 16). */
static void npy_header(FILE *f, size_t rows, size_t cols, size_t keep) {
  char dict[160];
  int n = snprintf(dict, sizeof dict,
                   "{'descr': '<f8', 'fortran_order': False, 'shape': (%zu, %zu), }", rows, cols);
  int total = 10 + n + 1, pad = (64 - total % 64) % 64;
  if (keep >= (size_t)total && keep < 65536 && keep % 16 == 0) pad = (int)keep - total;
  uint16_t hlen = (uint16_t)(n + pad + 1);
  fwrite("\x93NUMPY\x01\x00", 1, 8, f);
  fputc(hlen & 0xff, f);
  fputc(hlen >> 8, f);
  fwrite(dict, 1, n, f);
  for (int i = 0; i < pad; i++) fputc(' ', f);
  fputc('\n', f);
}

static cgrid_status write_npy_mesh(const struct cgrid_mesh_s *m, const double *x, int marker,
                                   FILE *f) {
  npy_header(f, m->npts, (size_t)m->dim, m->npy_header);
  fwrite(x, sizeof(double), m->npts * m->dim, f);
  return CGRID_SUCCESS;
}

cgrid_status cgrid_write_npy(const char *path, size_t rows, size_t cols, const double *a) {
  CGRID_CHECK(path && (a || !rows || !cols), CGRID_ERR_INVALID_ARG, "path or data is NULL");
  cgrid_atomic_file af;
  CGRID_CALL(cgrid_atomic_open(&af, path));
  npy_header(af.f, rows, cols, 0);
  fwrite(a, sizeof(double), rows * cols, af.f);
  return cgrid_atomic_close(&af, 1);
}

static int probe_npy(const unsigned char *head, size_t n) {
  return n >= 6 && !memcmp(head, "\x93NUMPY", 6);
}

const cgrid_format_ops cgrid_format_npy = {.name = "npy",
                                           .aliases = "",
                                           .extensions = "npy",
                                           .probe = probe_npy,
                                           .read = read_npy,
                                           .write = write_npy_mesh};
