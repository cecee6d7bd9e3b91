/* Handlers of geometries, point sets and grids: points at a revision, the
 * products (JVP, VJP, Jacobian: independent of the design, the deformation
 * being linear in it) and point-set registration. */
#include <stdlib.h>
#include <string.h>

#include "serve.h"

#define SERVE_MAX_JACOBIAN ((size_t)1 << 27) /* entries (1 GiB) */

/* The geometry (pointset 0) or point set (1) named `name`; caller holds dev. */
static int find(serve_state *s, const char *name, int pointset, cgrid_geometry *g, serve_resp *r) {
  if (pointset) {
    for (int i = 0; i < s->nps; i++)
      if (!strcmp(s->ps[i].name, name)) {
        *g = s->ps[i].geom;
        return 0;
      }
  } else
    for (int i = 0; i < s->ngeom_case; i++) {
      cgrid_geometry_info in;
      if (!cgrid_model_geometry_at(s->m, i, g) && !cgrid_geometry_get_info(*g, &in) &&
          !strcmp(in.name, name))
        return 0;
    }
  return serve_error(r, 404, "not_found", "no %s named '%s'", pointset ? "point set" : "geometry",
                     name);
}

/* The geometry or point set and its sizes (dev taken and released). */
static int target(serve_state *s, const char *name, int ps, cgrid_geometry *g,
                  cgrid_geometry_info *in, serve_resp *r) {
  pthread_mutex_lock(&s->dev);
  int rc = find(s, name, ps, g, r);
  if (!rc) cgrid_geometry_get_info(*g, in);
  pthread_mutex_unlock(&s->dev); /* the geometry stays: nothing is ever removed */
  return rc;
}

/* The route handlers of both kinds: /v1/geometries/... and /v1/pointsets/... */
#define SERVE_BOTH(op)                                                   \
  int serve_h_geom_##op(serve_req *q, const char *name, serve_resp *r) { \
    return op(q, name, 0, r);                                            \
  }                                                                      \
  int serve_h_ps_##op(serve_req *q, const char *name, serve_resp *r) {   \
    return op(q, name, 1, r);                                            \
  }

/* Answer with n x dim values read under dev: .npy straight from x (one
 * copy), JSON from a copy made before dev is released. Releases dev. */
static int out_locked(serve_req *q, serve_resp *r, const char *key, const double *x, size_t n,
                      size_t dim, int ndim, long rev) {
  serve_state *s = q->s;
  if (serve_wants_npy(q)) {
    int rc = serve_array_out(q, r, NULL, key, x, n, dim, ndim, rev);
    pthread_mutex_unlock(&s->dev);
    return rc;
  }
  size_t nv = ndim == 1 ? n : n * dim;
  double *copy = malloc((nv ? nv : 1) * sizeof(double));
  if (copy && nv) memcpy(copy, x, nv * sizeof(double));
  pthread_mutex_unlock(&s->dev);
  if (!copy) return serve_error(r, 503, "out_of_memory", "no memory for the answer");
  int rc = serve_array_out(q, r, NULL, key, copy, n, dim, ndim, rev);
  free(copy);
  return rc;
}

static int points(serve_req *q, const char *name, int ps, serve_resp *r) {
  serve_state *s = q->s;
  long rev;
  if (serve_revision(q, &rev, r)) return -1;
  cgrid_geometry g;
  const double *x;
  size_t n;
  cgrid_geometry_info in;
  pthread_mutex_lock(&s->dev);
  if (find(s, name, ps, &g, r) || serve_deform_at(s, rev, r)) {
    pthread_mutex_unlock(&s->dev);
    return -1;
  }
  cgrid_geometry_get_info(g, &in);
  cgrid_geometry_coords(g, 1, &x, &n);
  return out_locked(q, r, "points", x, n, (size_t)in.dim, 2, rev);
}

SERVE_BOTH(points)

/* The array of a product's body with the expected shape: n values (cols
 * 0) or n x cols. 0 or an answer. */
static int product_in(serve_req *q, const char *key, size_t n, size_t cols, serve_array *a,
                      serve_resp *r) {
  json_t *body;
  if (serve_body_json(q, &body, r)) return -1;
  int rc = serve_array_in(q, body, key, a, r);
  json_decref(body);
  if (rc) return rc;
  int ok = cols ? a->ndim == 2 && a->rows == n && a->cols == cols : a->ndim == 1 && a->rows == n;
  if (ok) return 0;
  size_t rows = a->rows, c = a->cols;
  int nd = a->ndim;
  free(a->v);
  a->v = NULL;
  if (cols)
    return serve_error(r, 422, "wrong_size", "'%s' is %zu x %zu; it must be %zu x %zu", key, rows,
                       nd == 2 ? c : 1, n, cols);
  return serve_error(r, 422, "wrong_size", "'%s' has %zu values; the model has %zu", key,
                     nd == 1 ? rows : rows * c, n);
}

static int jvp(serve_req *q, const char *name, int ps, serve_resp *r) {
  serve_state *s = q->s;
  cgrid_geometry g;
  cgrid_geometry_info in;
  serve_array v;
  if (target(s, name, ps, &g, &in, r) || product_in(q, "vector", (size_t)s->ndv, 0, &v, r))
    return -1;
  size_t nout = in.npts * in.dim;
  double *out = malloc(nout * sizeof(double));
  pthread_mutex_lock(&s->dev);
  cgrid_status st =
      out ? cgrid_model_jvp(s->m, g, v.v, (size_t)s->ndv, out, nout) : CGRID_ERR_OUT_OF_MEMORY;
  pthread_mutex_unlock(&s->dev);
  free(v.v);
  int rc = st ? serve_lib_error(r, st)
              : serve_array_out(q, r, NULL, "jvp", out, in.npts, (size_t)in.dim, 2, -1);
  free(out);
  return rc;
}

SERVE_BOTH(jvp)

static int vjp(serve_req *q, const char *name, int ps, serve_resp *r) {
  serve_state *s = q->s;
  cgrid_geometry g;
  cgrid_geometry_info in;
  serve_array u;
  if (target(s, name, ps, &g, &in, r) || product_in(q, "seed", in.npts, (size_t)in.dim, &u, r))
    return -1;
  double *out = malloc((s->ndv ? s->ndv : 1) * sizeof(double));
  const double *seeds[1] = {u.v};
  pthread_mutex_lock(&s->dev);
  cgrid_status st =
      out ? cgrid_model_vjp(s->m, 1, &g, seeds, out, (size_t)s->ndv) : CGRID_ERR_OUT_OF_MEMORY;
  pthread_mutex_unlock(&s->dev);
  free(u.v);
  int rc = st ? serve_lib_error(r, st)
              : serve_array_out(q, r, NULL, "gradient", out, (size_t)s->ndv, 1, 1, -1);
  free(out);
  return rc;
}

SERVE_BOTH(vjp)

static int jacobian(serve_req *q, const char *name, int ps, serve_resp *r) {
  serve_state *s = q->s;
  cgrid_geometry g;
  cgrid_geometry_info in;
  if (target(s, name, ps, &g, &in, r)) return -1;
  size_t rows = in.npts * in.dim, n = rows * (size_t)s->ndv;
  if (n > SERVE_MAX_JACOBIAN)
    return serve_error(r, 413, "too_large",
                       "the Jacobian of '%s' has %zu x %d entries, more than %zu: use vjp or jvp",
                       name, rows, s->ndv, SERVE_MAX_JACOBIAN);
  double *J = malloc((n ? n : 1) * sizeof(double));
  pthread_mutex_lock(&s->dev);
  cgrid_status st = J ? cgrid_model_jacobian(s->m, g, J, n) : CGRID_ERR_OUT_OF_MEMORY;
  pthread_mutex_unlock(&s->dev);
  int rc = st ? serve_lib_error(r, st)
              : serve_array_out(q, r, NULL, "jacobian", J, rows, (size_t)s->ndv, 2, -1);
  free(J);
  return rc;
}

SERVE_BOTH(jacobian)

/* Grid names of a point set: JSON list or ?grids=a,b; none: every grid. */
static int grid_list(serve_req *q, json_t *body, cgrid_grid *grids, int *ng, serve_resp *r) {
  serve_state *s = q->s;
  int total = 0;
  cgrid_model_num_grids(s->m, &total);
  *ng = 0;
  json_t *j = body ? json_object_get(body, "grids") : NULL;
  const char *a = serve_query(q, "grids");
  char buf[1024] = "";
  if (j && !json_is_array(j)) return serve_error(r, 422, "invalid", "'grids' must be a list");
  if (!j && a) snprintf(buf, sizeof buf, "%s", a);
  size_t n = j ? json_array_size(j) : 0;
  char *save = NULL, *tok = j ? NULL : strtok_r(buf, ",", &save);
  for (size_t i = 0; j ? i < n : tok != NULL; i++) {
    const char *nm = j ? json_string_value(json_array_get(j, i)) : tok;
    if (!nm) return serve_error(r, 422, "invalid", "'grids'[%zu] is not a string", i);
    if (*ng >= total)
      return serve_error(r, 422, "invalid", "more grids listed than the model's %d", total);
    if (cgrid_model_find_grid(s->m, nm, &grids[*ng]))
      return serve_error(r, 422, "unknown_name", "no control grid named '%s'", nm);
    for (int k = 0; k < *ng; k++)
      if (grids[k] == grids[*ng])
        return serve_error(r, 422, "invalid", "grid '%s' is listed twice", nm);
    ++*ng;
    if (!j) tok = strtok_r(NULL, ",", &save);
  }
  return 0;
}

int serve_h_ps_create(serve_req *q, const char *unused, serve_resp *r) {
  serve_state *s = q->s;
  json_t *body;
  if (serve_body_json(q, &body, r)) return -1;
  const char *name =
      body ? json_string_value(json_object_get(body, "name")) : serve_query(q, "name");
  char nm[SERVE_NAME_MAX + 1];
  if (!name || !serve_valid_name(name)) {
    json_decref(body);
    return serve_error(r, 422, "invalid",
                       "a point set needs a 'name' of 1 to %d letters, digits, '_', '-' or '.'",
                       SERVE_NAME_MAX);
  }
  snprintf(nm, sizeof nm, "%s", name);
  serve_array a;
  int rc = serve_array_in(q, body, "points", &a, r);
  if (!rc && (a.ndim != 2 || a.cols < 2 || a.cols > 3 || a.rows == 0)) {
    rc = serve_error(r, 422, "wrong_size", "'points' must be n x 2 or n x 3 (n >= 1)");
    free(a.v);
  }
  if (rc) {
    json_decref(body);
    return rc;
  }
  int ngr = 0;
  cgrid_model_num_grids(s->m, &ngr);
  cgrid_grid *grids = calloc(ngr ? ngr : 1, sizeof *grids);
  int ng = 0;
  cgrid_geometry g = NULL, other;
  pthread_mutex_lock(&s->dev);
  if (!grids) rc = serve_error(r, 503, "out_of_memory", "no memory");
  if (!rc) rc = grid_list(q, body, grids, &ng, r);
  if (!rc && (s->ps_points + a.rows > s->o.max_points))
    rc = serve_error(r, 413, "too_many_points",
                     "%zu points are registered; %zu more exceed --max-points %zu", s->ps_points,
                     a.rows, s->o.max_points);
  if (!rc && !cgrid_model_find_geometry(s->m, nm, &other))
    rc = serve_error(r, 409, "duplicate", "a geometry or point set named '%s' exists", nm);
  serve_pointset *grown = rc ? NULL : realloc(s->ps, (s->nps + 1) * sizeof *s->ps);
  if (!rc && !grown) rc = serve_error(r, 503, "out_of_memory", "no memory");
  if (grown) s->ps = grown;
  cgrid_status st = CGRID_SUCCESS;
  if (!rc)
    st = cgrid_model_add_points(s->m, nm, (int)a.cols, a.rows, a.v, a.rows * a.cols, ng, grids, &g);
  if (!rc && st) rc = serve_lib_error(r, st);
  json_t *located = json_object();
  if (!rc) {
    snprintf(s->ps[s->nps].name, sizeof s->ps[0].name, "%s", nm);
    s->ps[s->nps++].geom = g;
    s->ps_points += a.rows;
    s->model_rev = -1; /* its deformed coordinates are the original ones */
    int total = 0;
    cgrid_model_num_grids(s->m, &total);
    for (int i = 0; i < total; i++) {
      cgrid_grid gr;
      cgrid_grid_info gi;
      cgrid_location_report rep;
      if (cgrid_model_grid_at(s->m, i, &gr) || cgrid_grid_get_info(gr, &gi) ||
          cgrid_model_location_report(s->m, gr, g, &rep))
        continue;
      json_object_set_new(located, gi.name,
                          json_pack("{s:I,s:I,s:I}", "inside", (json_int_t)rep.inside, "on_face",
                                    (json_int_t)rep.on_face, "outside", (json_int_t)rep.outside));
    }
  }
  pthread_mutex_unlock(&s->dev);
  free(grids);
  free(a.v);
  json_decref(body);
  if (rc) {
    json_decref(located);
    return rc;
  }
  return serve_json(r, 201,
                    json_pack("{s:s,s:I,s:i,s:o}", "name", nm, "points", (json_int_t)a.rows, "dim",
                              (int)a.cols, "located", located));
}

int serve_h_grid_nodes(serve_req *q, const char *name, serve_resp *r) {
  serve_state *s = q->s;
  long rev;
  if (serve_revision(q, &rev, r)) return -1;
  cgrid_grid g;
  cgrid_grid_info gi;
  const double *x, *f;
  pthread_mutex_lock(&s->dev);
  int rc = cgrid_model_find_grid(s->m, name, &g)
               ? serve_error(r, 404, "not_found", "no control grid named '%s'", name)
               : serve_deform_at(s, rev, r);
  cgrid_status st = CGRID_SUCCESS;
  if (!rc) st = cgrid_grid_get_info(g, &gi);
  if (!rc && !st) st = cgrid_grid_coords(g, &x);
  if (!rc && !st) st = cgrid_grid_perturbation(g, &f);
  if (!rc && st) rc = serve_lib_error(r, st);
  size_t n = rc ? 0 : gi.nnodes, dim = rc ? 0 : (size_t)gi.dim;
  double *both = rc ? NULL : malloc((n * 2 * dim > 0 ? n * 2 * dim : 1) * sizeof(double));
  if (!rc && !both) rc = serve_error(r, 503, "out_of_memory", "no memory");
  for (size_t i = 0; i < n && !rc; i++) { /* rows: node coordinates, then perturbation */
    memcpy(both + i * 2 * dim, x + i * dim, dim * sizeof(double));
    memcpy(both + i * 2 * dim + dim, f + i * dim, dim * sizeof(double));
  }
  pthread_mutex_unlock(&s->dev);
  if (rc) return rc;
  json_t *dims = json_array();
  for (int a = 0; a < gi.dim; a++) json_array_append_new(dims, json_integer(gi.n[a]));
  rc = serve_array_out(q, r, json_pack("{s:s,s:o}", "name", name, "dims", dims), "nodes", both, n,
                       2 * dim, 2, rev);
  free(both);
  return rc;
}
