/* cgrid serve: the deformation service. One case, built once, answers
 * over HTTP (libmicrohttpd, JSON through jansson, arrays also as .npy).
 * Front end: the library's public API only. Threads: libmicrohttpd's pool
 * receives and answers; every library call holds `dev` (a context is
 * one-thread-at-a-time); the design store has its own lock. */
#ifndef CGRID_SERVE_H
#define CGRID_SERVE_H

#include <jansson.h>
#include <microhttpd.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stddef.h>

#include "cgrid.h"

#define SERVE_KEEP 64     /* design vectors kept (revisions answerable) */
#define SERVE_NAME_MAX 63 /* names of point sets (and path segments) */

/* Flags and limits (defaults in serve_main.c, documented by --help). */
typedef struct {
  const char *case_path, *device, *host, *unix_path;
  const char *token_file, *tls_cert, *tls_key;
  int port, insecure;
  size_t max_body, max_points;
  unsigned max_conn, threads, request_timeout, idle_timeout, drain_timeout;
} serve_opts;

/* Design store: the last SERVE_KEEP design vectors by revision. */
typedef struct {
  pthread_mutex_t mu;
  int ndv;
  long rev;     /* current revision (0: the zero design at start) */
  double *ring; /* SERVE_KEEP * ndv, revision r at slot r % SERVE_KEEP */
} serve_design;

typedef struct {
  char name[SERVE_NAME_MAX + 1];
  cgrid_geometry geom;
} serve_pointset;

typedef struct serve_conn serve_conn;

typedef struct {
  serve_opts o;
  cgrid_case c;
  cgrid_model m;
  int ndv, ngeom_case; /* geometries 0..ngeom_case-1 are the case's */
  pthread_mutex_t dev; /* every library call */
  long model_rev;      /* revision the model's deformed coordinates hold; -1 none */
  serve_design design;
  serve_pointset *ps; /* under dev */
  int nps;
  size_t ps_points;
  char token[512];
  size_t token_len; /* 0: no token */
  atomic_int draining, inflight;
  atomic_long deforms, requests; /* deformations done, requests answered */
  double deform_s;                /* time in cgrid_model_deform (under dev) */
  pthread_mutex_t conn_mu;       /* the connection list of the request timeout */
  serve_conn *conns;
  pthread_t watchdog;
  int has_watchdog;
} serve_state;

/* A request being received. */
typedef struct {
  serve_state *s;
  struct MHD_Connection *conn;
  const char *method, *url;
  char *body;
  size_t len, cap;
  int too_big, started;
} serve_req;

/* An answer: status, body (malloc'd, owned), type, revision (-1: none). */
typedef struct {
  unsigned status;
  char *body;
  size_t len;
  const char *ctype;
  long revision;
  const char *allow; /* 405: the methods the path takes */
} serve_resp;

/* serve_resp.c: answers */
int serve_error(serve_resp *r, unsigned status, const char *code, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
/* JSON body from obj (stolen); 17 significant digits. */
int serve_json(serve_resp *r, unsigned status, json_t *obj);
/* The last library error as an answer: bad input 422, else 500. */
int serve_lib_error(serve_resp *r, cgrid_status st);
const char *serve_header(const serve_req *q, const char *name);
const char *serve_query(const serve_req *q, const char *name);
/* 1 if the client asked for .npy (Accept). */
int serve_wants_npy(const serve_req *q);

/* serve_array.c: arrays in and out */
typedef struct {
  double *v; /* owned */
  size_t rows, cols;
  int ndim; /* 1: rows values (cols 1); 2: rows x cols */
} serve_array;
/* The request's array: the whole body as .npy, or key of a JSON object
 * (parsed into *json, may be NULL). Checks finiteness. 0 or an answer. */
int serve_array_in(const serve_req *q, json_t *json, const char *key, serve_array *a,
                   serve_resp *r);
/* Answer with an array: .npy if asked for, else JSON obj (stolen, may be
 * NULL) with key: the values (nested lists when ndim 2). */
int serve_array_out(const serve_req *q, serve_resp *r, json_t *obj, const char *key,
                    const double *v, size_t rows, size_t cols, int ndim, long revision);
char *serve_npy_encode(const double *v, size_t rows, size_t cols, int ndim, size_t *len);
/* 0 ok; -1 malformed (msg says why) */
int serve_npy_decode(const char *buf, size_t len, serve_array *a, char *msg, size_t nmsg);
/* JSON body of the request: 0 (and *out, NULL if the body is .npy), or an answer. */
int serve_body_json(const serve_req *q, json_t **out, serve_resp *r);

/* serve_design.c */
int serve_design_init(serve_design *d, int ndv);
void serve_design_free(serve_design *d);
long serve_design_current(serve_design *d, double *D);
/* 0: copied; -1: revision not kept */
int serve_design_get(serve_design *d, long rev, double *D);
long serve_design_push(serve_design *d, const double *D);
/* Plain decimal digits (at most 18) into *rev: 0, or -1. */
int serve_parse_revision(const char *s, long *rev);
/* The revision asked for (?revision=R, else the current one): 0 or an answer. */
int serve_revision(serve_req *q, long *rev, serve_resp *r);
/* Make the model hold revision rev's deformation (caller holds dev). */
int serve_deform_at(serve_state *s, long rev, serve_resp *r);

/* serve_routes.c */
typedef int (*serve_handler)(serve_req *q, const char *name, serve_resp *r);
typedef struct {
  const char *method, *path; /* "{name}" matches one path segment */
  serve_handler fn;
} serve_route;
extern const serve_route serve_routes[];
extern const size_t serve_nroutes;
int serve_dispatch(serve_req *q, serve_resp *r);
int serve_valid_name(const char *s);

/* serve_handlers.c, serve_geom.c */
int serve_h_page(serve_req *q, const char *name, serve_resp *r);
int serve_h_openapi(serve_req *q, const char *name, serve_resp *r);
int serve_h_health(serve_req *q, const char *name, serve_resp *r);
int serve_h_info(serve_req *q, const char *name, serve_resp *r);
int serve_h_design_get(serve_req *q, const char *name, serve_resp *r);
int serve_h_design_put(serve_req *q, const char *name, serve_resp *r);
int serve_h_geom_points(serve_req *q, const char *name, serve_resp *r);
int serve_h_ps_points(serve_req *q, const char *name, serve_resp *r);
int serve_h_geom_jvp(serve_req *q, const char *name, serve_resp *r);
int serve_h_ps_jvp(serve_req *q, const char *name, serve_resp *r);
int serve_h_geom_vjp(serve_req *q, const char *name, serve_resp *r);
int serve_h_ps_vjp(serve_req *q, const char *name, serve_resp *r);
int serve_h_geom_jacobian(serve_req *q, const char *name, serve_resp *r);
int serve_h_ps_jacobian(serve_req *q, const char *name, serve_resp *r);
int serve_h_ps_create(serve_req *q, const char *name, serve_resp *r);
int serve_h_grid_nodes(serve_req *q, const char *name, serve_resp *r);

/* serve_http.c: the daemon (and the request-timeout watchdog, joined by
 * serve_http_stop) */
void serve_http_stop(serve_state *s, struct MHD_Daemon *d);
struct MHD_Daemon *serve_http_start(serve_state *s, int listen_fd, const char *cert,
                                    const char *key);
/* serve_net.c: listening socket (TCP or Unix), token and files */
int serve_listen(const serve_opts *o, int *port_out);
char *serve_read_file(const char *path, size_t max, size_t *len);

/* serve_assets.c (generated): the OpenAPI document and the page */
extern const char serve_openapi_json[];
extern const char serve_page_html[];

#endif
