/* Handlers of the service-wide routes: page, OpenAPI document, health,
 * info and the design vector. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "serve.h"

static int static_text(serve_resp *r, const char *text, const char *ctype) {
  r->body = strdup(text);
  if (!r->body) return serve_error(r, 503, "out_of_memory", "no memory for the answer");
  r->len = strlen(text);
  r->status = 200;
  r->ctype = ctype;
  return 0;
}

int serve_h_page(serve_req *q, const char *name, serve_resp *r) {
  return static_text(r, serve_page_html, "text/html; charset=utf-8");
}

int serve_h_openapi(serve_req *q, const char *name, serve_resp *r) {
  return static_text(r, serve_openapi_json, "application/json");
}

int serve_h_health(serve_req *q, const char *name, serve_resp *r) {
  return serve_json(r, 200, json_pack("{s:s}", "status", "ok"));
}

/* A bound as JSON: a number, or null when infinite. */
static json_t *bound(double v) {
  return isfinite(v) ? json_real(v) : json_null();
}

int serve_h_info(serve_req *q, const char *name, serve_resp *r) {
  serve_state *s = q->s;
  json_t *grids = json_array(), *geoms = json_array(), *pss = json_array(), *dvs = json_array();
  pthread_mutex_lock(&s->dev);
  int ng = 0;
  cgrid_model_num_grids(s->m, &ng);
  for (int i = 0; i < ng; i++) {
    cgrid_grid g;
    cgrid_grid_info gi;
    if (cgrid_model_grid_at(s->m, i, &g) || cgrid_grid_get_info(g, &gi)) continue;
    json_t *dims = json_array();
    for (int a = 0; a < gi.dim; a++) json_array_append_new(dims, json_integer(gi.n[a]));
    json_array_append_new(
        grids, json_pack("{s:s,s:i,s:o,s:I,s:i}", "name", gi.name, "dim", gi.dim, "dims", dims,
                         "nodes", (json_int_t)gi.nnodes, "design_points", gi.ndesign));
  }
  for (int i = 0; i < s->ngeom_case; i++) {
    cgrid_geometry g;
    cgrid_geometry_info in;
    if (cgrid_model_geometry_at(s->m, i, &g) || cgrid_geometry_get_info(g, &in)) continue;
    json_array_append_new(geoms, json_pack("{s:s,s:I,s:i}", "name", in.name, "points",
                                           (json_int_t)in.npts, "dim", in.dim));
  }
  for (int i = 0; i < s->nps; i++) {
    cgrid_geometry_info in;
    cgrid_geometry_get_info(s->ps[i].geom, &in);
    json_array_append_new(pss, json_pack("{s:s,s:I,s:i}", "name", in.name, "points",
                                         (json_int_t)in.npts, "dim", in.dim));
  }
  for (int k = 0; k < s->ndv; k++) {
    const char *nm = "";
    double lo = -INFINITY, hi = INFINITY;
    cgrid_model_dv_name(s->m, k, &nm);
    cgrid_model_dv_bounds(s->m, k, &lo, &hi);
    json_array_append_new(
        dvs, json_pack("{s:s,s:o,s:o}", "name", nm, "lower", bound(lo), "upper", bound(hi)));
  }
  const char *dev = cgrid_context_device_name(cgrid_case_context(s->c));
  const char *backend = cgrid_context_backend(cgrid_case_context(s->c));
  double deform_s = s->deform_s;
  pthread_mutex_unlock(&s->dev);
  long rev = serve_design_current(&s->design, NULL);
  r->revision = rev;
  return serve_json(
      r, 200,
      json_pack("{s:s,s:s,s:s,s:I,s:i,s:o,s:o,s:o,s:o,s:{s:I,s:I},s:{s:I,s:I,s:f}}", "version",
                cgrid_version(), "device", dev, "backend", backend, "revision", (json_int_t)rev,
                "revisions_kept", SERVE_KEEP, "grids", grids, "geometries", geoms, "pointsets", pss,
                "design_variables", dvs, "limits", "max_body", (json_int_t)s->o.max_body,
                "max_points", (json_int_t)s->o.max_points, "stats", "requests",
                (json_int_t)atomic_load(&s->requests), "deformations",
                (json_int_t)atomic_load(&s->deforms), "deform_seconds", deform_s));
}

int serve_h_design_get(serve_req *q, const char *name, serve_resp *r) {
  serve_state *s = q->s;
  long rev;
  if (serve_revision(q, &rev, r)) return -1;
  double *D = malloc((s->ndv ? s->ndv : 1) * sizeof(double));
  if (!D) return serve_error(r, 503, "out_of_memory", "no memory for a design vector");
  if (serve_design_get(&s->design, rev, D)) {
    free(D);
    return serve_error(r, 404, "revision_not_found", "revision %ld is no longer kept", rev);
  }
  int rc = serve_array_out(q, r, NULL, "values", D, (size_t)s->ndv, 1, 1, rev);
  free(D);
  return rc;
}

/* The revision the client built on: ?if_revision= or the body's
 * "if_revision"; -1 if neither. 0 or an answer. */
static int if_revision(serve_req *q, json_t *body, long *want, serve_resp *r) {
  *want = -1;
  const char *a = serve_query(q, "if_revision");
  json_t *j = body ? json_object_get(body, "if_revision") : NULL;
  if (a && serve_parse_revision(a, want))
    return serve_error(r, 400, "bad_revision",
                       "if_revision must be a non-negative integer, got '%s'", a);
  if (j) { /* a number (integers are read as doubles): integral, 0..1e18 */
    double v = json_is_number(j) ? json_number_value(j) : -1;
    if (!(v >= 0 && v <= 1e18 && v == floor(v)))
      return serve_error(r, 400, "bad_revision", "if_revision must be a non-negative integer");
    *want = (long)v;
  }
  return 0;
}

/* The new design: "values" (whole vector) or "set" (by name, on top of
 * base). 0 or an answer. */
static int new_design(serve_req *q, json_t *body, double *D, serve_resp *r) {
  serve_state *s = q->s;
  json_t *set = body ? json_object_get(body, "set") : NULL;
  if (body && !set == !json_object_get(body, "values"))
    return serve_error(r, 422, "invalid", "the body needs exactly one of 'values' or 'set'");
  if (set) {
    if (!json_is_object(set))
      return serve_error(r, 422, "invalid", "'set' must be an object of name: value");
    const char *key;
    json_t *v;
    json_object_foreach(set, key, v) {
      int k;
      if (cgrid_model_find_dv(s->m, key, &k))
        return serve_error(r, 422, "unknown_name", "no design variable named '%s'", key);
      if (!json_is_number(v))
        return serve_error(r, 422, "invalid", "'set'.'%s' is not a number", key);
      D[k] = json_number_value(v);
    }
    return 0;
  }
  serve_array a;
  if (serve_array_in(q, body, "values", &a, r)) return -1;
  int ok = a.ndim == 1 && a.rows == (size_t)s->ndv;
  if (ok && s->ndv) memcpy(D, a.v, s->ndv * sizeof(double));
  size_t rows = a.rows;
  free(a.v);
  if (!ok)
    return serve_error(r, 422, "wrong_size", "'values' has %zu values; the model has %d", rows,
                       s->ndv);
  return 0;
}

int serve_h_design_put(serve_req *q, const char *name, serve_resp *r) {
  serve_state *s = q->s;
  json_t *body;
  if (serve_body_json(q, &body, r)) return -1;
  long want;
  double *D = malloc((s->ndv ? s->ndv : 1) * sizeof(double));
  int rc = D ? if_revision(q, body, &want, r)
             : serve_error(r, 503, "out_of_memory", "no memory for a design vector");
  if (rc) {
    free(D);
    json_decref(body);
    return rc;
  }
  /* dev, then the store: one writer at a time, and the check, the
   * validation and the publication happen on the same current revision */
  pthread_mutex_lock(&s->dev);
  long cur = serve_design_current(&s->design, D), rev = -1;
  if (want >= 0 && want != cur)
    rc = serve_error(r, 409, "stale_revision",
                     "if_revision %ld is not the current revision %ld: read the design again", want,
                     cur);
  if (!rc) rc = new_design(q, body, D, r);
  cgrid_status st = CGRID_SUCCESS;
  if (!rc) st = cgrid_model_check_bounds(s->m, D, (size_t)s->ndv);
  if (!rc && !st) {
    st = cgrid_case_check(s->c, D, (size_t)s->ndv); /* deforms: the model's state changes */
    s->model_rev = -1;
  }
  if (!rc && st) rc = serve_error(r, 422, "invalid", "%s", cgrid_last_error());
  if (!rc) rev = serve_design_push(&s->design, D);
  pthread_mutex_unlock(&s->dev);
  json_decref(body);
  if (!rc) rc = serve_array_out(q, r, NULL, "values", D, (size_t)s->ndv, 1, 1, rev);
  free(D);
  return rc;
}
