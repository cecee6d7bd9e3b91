/* Arrays in and out: NumPy .npy (float64, little-endian, C order; what
 * np.load(io.BytesIO(body)) reads and np.save writes) or JSON lists. */
#include <ctype.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "serve.h"

char *serve_npy_encode(const double *v, size_t rows, size_t cols, int ndim, size_t *len) {
  char dict[160];
  int n = ndim == 1 ? snprintf(dict, sizeof dict,
                               "{'descr': '<f8', 'fortran_order': False, 'shape': (%zu,), }", rows)
                    : snprintf(dict, sizeof dict,
                               "{'descr': '<f8', 'fortran_order': False, 'shape': (%zu, %zu), }",
                               rows, cols);
  size_t hl = ((10 + (size_t)n + 1 + 63) / 64) * 64 - 10; /* header to a multiple of 64 */
  size_t nv = ndim == 1 ? rows : rows * cols, total = 10 + hl + nv * sizeof(double);
  char *b = malloc(total ? total : 1);
  if (!b) return NULL;
  memcpy(b, "\x93NUMPY\x01\x00", 8);
  b[8] = (char)(hl & 0xff);
  b[9] = (char)(hl >> 8);
  memset(b + 10, ' ', hl);
  memcpy(b + 10, dict, (size_t)n);
  b[10 + hl - 1] = '\n';
  if (nv) memcpy(b + 10 + hl, v, nv * sizeof(double));
  *len = total;
  return b;
}

/* Value of 'key': in a header dict, or NULL. */
static const char *dict_value(const char *h, const char *key) {
  char pat[32];
  snprintf(pat, sizeof pat, "'%s'", key);
  const char *p = strstr(h, pat);
  if (!p) return NULL;
  p += strlen(pat);
  while (*p == ' ') p++;
  if (*p != ':') return NULL;
  p++;
  while (*p == ' ') p++;
  return p;
}

int serve_npy_decode(const char *buf, size_t len, serve_array *a, char *msg, size_t nmsg) {
  memset(a, 0, sizeof *a);
  if (len < 10 || memcmp(buf, "\x93NUMPY", 6)) {
    snprintf(msg, nmsg, "not a .npy body (no \\x93NUMPY magic)");
    return -1;
  }
  int major = (unsigned char)buf[6];
  size_t hl, off;
  if (major == 1) {
    hl = (unsigned char)buf[8] | (size_t)(unsigned char)buf[9] << 8;
    off = 10;
  } else if (major == 2 || major == 3) {
    if (len < 12) {
      snprintf(msg, nmsg, ".npy header is cut");
      return -1;
    }
    hl = 0;
    for (int i = 0; i < 4; i++) hl |= (size_t)(unsigned char)buf[8 + i] << (8 * i);
    off = 12;
  } else {
    snprintf(msg, nmsg, ".npy version %d is not supported", major);
    return -1;
  }
  if (hl > 65536 || off + hl > len) {
    snprintf(msg, nmsg, ".npy header is cut or too long");
    return -1;
  }
  char h[65537];
  memcpy(h, buf + off, hl);
  h[hl] = '\0';
  const char *d = dict_value(h, "descr"), *fo = dict_value(h, "fortran_order"),
             *sh = dict_value(h, "shape");
  if (!d || strncmp(d, "'<f8'", 5)) {
    snprintf(msg, nmsg, ".npy descr must be '<f8' (little-endian float64)");
    return -1;
  }
  if (!fo || strncmp(fo, "False", 5)) {
    snprintf(msg, nmsg, ".npy must be in C order (fortran_order False)");
    return -1;
  }
  if (!sh || *sh != '(') {
    snprintf(msg, nmsg, ".npy header has no shape");
    return -1;
  }
  size_t dims[2] = {0, 0};
  int nd = 0;
  const char *p = sh + 1;
  for (;;) {
    while (*p == ' ') p++;
    if (*p == ')') break;
    if (!isdigit((unsigned char)*p) || nd == 2) {
      snprintf(msg, nmsg, ".npy shape must have 1 or 2 dimensions of plain sizes");
      return -1;
    }
    char *end;
    unsigned long long v = strtoull(p, &end, 10);
    if (v > ((size_t)1 << 40)) {
      snprintf(msg, nmsg, ".npy shape is too large");
      return -1;
    }
    dims[nd++] = (size_t)v;
    p = end;
    while (*p == ' ') p++;
    if (*p == ',') p++;
  }
  if (nd == 0) {
    snprintf(msg, nmsg, ".npy shape must have 1 or 2 dimensions");
    return -1;
  }
  size_t nv = nd == 1 ? dims[0] : dims[0] * dims[1];
  if (len - off - hl != nv * sizeof(double)) {
    snprintf(msg, nmsg, ".npy data has %zu bytes; shape needs %zu", len - off - hl,
             nv * sizeof(double));
    return -1;
  }
  a->v = malloc(nv ? nv * sizeof(double) : 1);
  if (!a->v) {
    snprintf(msg, nmsg, "out of memory");
    return -1;
  }
  if (nv) memcpy(a->v, buf + off + hl, nv * sizeof(double));
  a->ndim = nd;
  a->rows = dims[0];
  a->cols = nd == 2 ? dims[1] : 1;
  return 0;
}

static int is_npy_type(const char *ct) {
  return ct && !strncasecmp(ct, "application/x-npy", 17);
}

static int is_json_type(const char *ct) {
  return ct && !strncasecmp(ct, "application/json", 16);
}

int serve_body_json(const serve_req *q, json_t **out, serve_resp *r) {
  *out = NULL;
  const char *ct = serve_header(q, MHD_HTTP_HEADER_CONTENT_TYPE);
  if (is_npy_type(ct)) return 0;
  if (!is_json_type(ct))
    return serve_error(r, 415, "unsupported_media_type",
                       "Content-Type must be application/json or application/x-npy, got '%s'",
                       ct ? ct : "(none)");
  json_error_t e;
  /* integers as doubles: any JSON number is a value (if_revision checks its own) */
  *out = json_loadb(q->body ? q->body : "", q->len,
                    JSON_REJECT_DUPLICATES | JSON_DECODE_INT_AS_REAL, &e);
  if (!*out)
    return serve_error(r, 400, "malformed_json", "line %d, column %d: %s", e.line, e.column,
                       e.text);
  if (!json_is_object(*out)) {
    json_decref(*out);
    *out = NULL;
    return serve_error(r, 400, "malformed_json", "the body must be a JSON object");
  }
  return 0;
}

/* A JSON list of numbers, or of rows of equal length, into a. */
static int json_to_array(json_t *j, const char *key, serve_array *a, serve_resp *r) {
  if (!json_is_array(j)) return serve_error(r, 422, "invalid", "'%s' must be a list", key);
  size_t n = json_array_size(j);
  int nested = n > 0 && json_is_array(json_array_get(j, 0));
  size_t cols = nested ? json_array_size(json_array_get(j, 0)) : 1;
  if (nested && (cols < 1 || cols > 3))
    return serve_error(r, 422, "invalid", "'%s': rows must have 1 to 3 values", key);
  a->v = malloc((n * cols > 0 ? n * cols : 1) * sizeof(double));
  if (!a->v) return serve_error(r, 503, "out_of_memory", "no memory for '%s'", key);
  a->rows = n;
  a->cols = cols;
  a->ndim = nested ? 2 : 1;
  for (size_t i = 0; i < n; i++) {
    json_t *row = json_array_get(j, i);
    if (nested && (!json_is_array(row) || json_array_size(row) != cols))
      return serve_error(r, 422, "invalid", "'%s'[%zu] must be a list of %zu numbers", key, i,
                         cols);
    for (size_t c = 0; c < cols; c++) {
      json_t *x = nested ? json_array_get(row, c) : row;
      if (!json_is_number(x))
        return serve_error(r, 422, "invalid", "'%s'[%zu] is not a number", key, i);
      a->v[i * cols + c] = json_number_value(x);
    }
  }
  return 0;
}

int serve_array_in(const serve_req *q, json_t *json, const char *key, serve_array *a,
                   serve_resp *r) {
  memset(a, 0, sizeof *a);
  int st;
  if (!json) {
    char msg[256];
    if (serve_npy_decode(q->body ? q->body : "", q->len, a, msg, sizeof msg))
      return serve_error(r, 400, "malformed_npy", "%s", msg);
    st = 0;
  } else {
    json_t *j = json_object_get(json, key);
    if (!j) return serve_error(r, 422, "invalid", "the body needs '%s'", key);
    st = json_to_array(j, key, a, r);
  }
  size_t nv = a->rows * a->cols;
  for (size_t i = 0; i < nv && !st; i++)
    if (!isfinite(a->v[i]))
      st = serve_error(r, 422, "not_finite", "'%s' value %zu is NaN or infinite", key, i);
  if (st) {
    free(a->v);
    a->v = NULL;
  }
  return st;
}

int serve_array_out(const serve_req *q, serve_resp *r, json_t *obj, const char *key,
                    const double *v, size_t rows, size_t cols, int ndim, long revision) {
  r->revision = revision;
  if (serve_wants_npy(q)) {
    json_decref(obj);
    free(r->body);
    r->body = serve_npy_encode(v, rows, cols, ndim, &r->len);
    if (!r->body) return serve_error(r, 503, "out_of_memory", "no memory for the answer");
    r->status = 200;
    r->ctype = "application/x-npy";
    return 0;
  }
  json_t *list = json_array();
  for (size_t i = 0; i < rows && list; i++) {
    if (ndim == 1) {
      json_array_append_new(list, json_real(v[i]));
      continue;
    }
    json_t *row = json_array();
    for (size_t c = 0; c < cols; c++) json_array_append_new(row, json_real(v[i * cols + c]));
    json_array_append_new(list, row);
  }
  if (!obj) obj = json_object();
  if (revision >= 0) json_object_set_new(obj, "revision", json_integer(revision));
  json_object_set_new(obj, key, list);
  return serve_json(r, 200, obj);
}
