/* The route table: the one list of what the service answers (docs/openapi.json
 * describes the same routes; a test compares them). */
#include <string.h>

#include "serve.h"

const serve_route serve_routes[] = {
    {"GET", "/", serve_h_page},
    {"GET", "/v1/openapi.json", serve_h_openapi},
    {"GET", "/v1/health", serve_h_health},
    {"GET", "/v1/info", serve_h_info},
    {"GET", "/v1/design", serve_h_design_get},
    {"PUT", "/v1/design", serve_h_design_put},
    {"GET", "/v1/geometries/{name}/points", serve_h_geom_points},
    {"POST", "/v1/geometries/{name}/jvp", serve_h_geom_jvp},
    {"POST", "/v1/geometries/{name}/vjp", serve_h_geom_vjp},
    {"GET", "/v1/geometries/{name}/jacobian", serve_h_geom_jacobian},
    {"POST", "/v1/pointsets", serve_h_ps_create},
    {"GET", "/v1/pointsets/{name}/points", serve_h_ps_points},
    {"POST", "/v1/pointsets/{name}/jvp", serve_h_ps_jvp},
    {"POST", "/v1/pointsets/{name}/vjp", serve_h_ps_vjp},
    {"GET", "/v1/pointsets/{name}/jacobian", serve_h_ps_jacobian},
    {"GET", "/v1/grids/{name}/nodes", serve_h_grid_nodes},
};
const size_t serve_nroutes = sizeof serve_routes / sizeof serve_routes[0];

int serve_valid_name(const char *s) {
  size_t n = strlen(s);
  if (n == 0 || n > SERVE_NAME_MAX) return 0;
  for (size_t i = 0; i < n; i++) {
    char c = s[i];
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
          c == '-' || c == '.'))
      return 0;
  }
  return 1;
}

/* Does url match pattern? The {name} segment is copied into name. */
static int match(const char *pattern, const char *url, char *name, size_t nname, int *bad_name) {
  const char *p = pattern, *u = url;
  while (*p && *u) {
    if (!strncmp(p, "{name}", 6)) {
      const char *end = strchr(u, '/');
      size_t n = end ? (size_t)(end - u) : strlen(u);
      if (n == 0) return 0;
      if (n >= nname) {
        *bad_name = 1;
        n = nname - 1;
      }
      memcpy(name, u, n);
      name[n] = '\0';
      if (!serve_valid_name(name)) *bad_name = 1;
      p += 6;
      u += end ? (size_t)(end - u) : strlen(u);
      continue;
    }
    if (*p != *u) return 0;
    p++;
    u++;
  }
  return !*p && !*u;
}

int serve_dispatch(serve_req *q, serve_resp *r) {
  char name[256] = "", allow[64] = "";
  for (size_t i = 0; i < serve_nroutes; i++) {
    int bad = 0;
    name[0] = '\0';
    if (!match(serve_routes[i].path, q->url, name, sizeof name, &bad)) continue;
    if (strcmp(serve_routes[i].method, q->method)) {
      if (!strstr(allow, serve_routes[i].method)) {
        if (*allow) strcat(allow, ", ");
        strcat(allow, serve_routes[i].method);
      }
      continue;
    }
    if (bad)
      return serve_error(r, 404, "not_found",
                         "no such name: names have 1 to %d letters, digits, '_', '-' or '.'",
                         SERVE_NAME_MAX);
    return serve_routes[i].fn(q, name, r);
  }
  if (*allow) {
    static __thread char allow_kept[64];
    strcpy(allow_kept, allow);
    r->allow = allow_kept;
    return serve_error(r, 405, "method_not_allowed", "%s %s: the path takes %s", q->method, q->url,
                       allow);
  }
  return serve_error(r, 404, "no_route", "no route %s %s (see /v1/openapi.json)", q->method,
                     q->url);
}
