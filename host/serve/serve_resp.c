/* Answers: JSON bodies, errors {"error":{"code","message"}}, request
 * headers and query arguments. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "serve.h"

int serve_json(serve_resp *r, unsigned status, json_t *obj) {
  char *s = obj ? json_dumps(obj, JSON_COMPACT | JSON_REAL_PRECISION(17)) : NULL;
  json_decref(obj);
  if (!s) {
    r->status = 500;
    r->body = strdup("{\"error\":{\"code\":\"internal\",\"message\":\"out of memory\"}}");
    r->len = r->body ? strlen(r->body) : 0;
    r->ctype = "application/json";
    return -1;
  }
  free(r->body);
  r->status = status;
  r->body = s;
  r->len = strlen(s);
  r->ctype = "application/json";
  return status < 400 ? 0 : -1;
}

int serve_error(serve_resp *r, unsigned status, const char *code, const char *fmt, ...) {
  char msg[1024];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  r->revision = -1;
  serve_json(r, status, json_pack("{s:{s:s,s:s}}", "error", "code", code, "message", msg));
  return -1;
}

int serve_lib_error(serve_resp *r, cgrid_status st) {
  switch (st) {
    case CGRID_ERR_INVALID_ARG:
    case CGRID_ERR_NOT_FINITE:
    case CGRID_ERR_NO_POINTS:
    case CGRID_ERR_DEGENERATE:
      return serve_error(r, 422, "invalid", "%s", cgrid_last_error());
    case CGRID_ERR_DUPLICATE:
      return serve_error(r, 409, "duplicate", "%s", cgrid_last_error());
    case CGRID_ERR_NOT_FOUND:
      return serve_error(r, 422, "unknown_name", "%s", cgrid_last_error());
    case CGRID_ERR_OUT_OF_MEMORY:
      return serve_error(r, 503, "out_of_memory", "%s", cgrid_last_error());
    default:
      return serve_error(r, 500, "internal", "%s: %s", cgrid_status_name(st), cgrid_last_error());
  }
}

const char *serve_header(const serve_req *q, const char *name) {
  return MHD_lookup_connection_value(q->conn, MHD_HEADER_KIND, name);
}

const char *serve_query(const serve_req *q, const char *name) {
  return MHD_lookup_connection_value(q->conn, MHD_GET_ARGUMENT_KIND, name);
}

int serve_wants_npy(const serve_req *q) {
  const char *a = serve_header(q, MHD_HTTP_HEADER_ACCEPT);
  return a && strstr(a, "application/x-npy") != NULL;
}
