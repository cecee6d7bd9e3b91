/* libmicrohttpd glue: receive a request (body within --max-body), check the
 * token, dispatch, answer with the status, type and Cgrid-Revision header;
 * count requests in flight for the drain; cut connections whose request
 * has not arrived whole within --request-timeout (libmicrohttpd's own
 * timeout is an idle one, which a client sending a byte a second never
 * reaches). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>

#include "serve.h"

/* A connection, for the request timeout. */
struct serve_conn {
  serve_conn *next, *prev;
  int fd;
  double since; /* connection opened, or its last answer sent */
  int busy;     /* the request is whole: being answered or sent */
  int cut;
};

static double now_s(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

static void on_connection(void *cls, struct MHD_Connection *c, void **socket_context,
                          enum MHD_ConnectionNotificationCode code) {
  serve_state *s = cls;
  if (code == MHD_CONNECTION_NOTIFY_STARTED) {
    serve_conn *e = calloc(1, sizeof *e);
    const union MHD_ConnectionInfo *ci =
        MHD_get_connection_info(c, MHD_CONNECTION_INFO_CONNECTION_FD);
    *socket_context = e;
    if (!e) return;
    e->fd = ci ? ci->connect_fd : -1;
    e->since = now_s();
    pthread_mutex_lock(&s->conn_mu);
    e->next = s->conns;
    if (s->conns) s->conns->prev = e;
    s->conns = e;
    pthread_mutex_unlock(&s->conn_mu);
  } else if (code == MHD_CONNECTION_NOTIFY_CLOSED && *socket_context) {
    /* before libmicrohttpd closes the socket: the watchdog never touches a
     * descriptor number that was reused */
    serve_conn *e = *socket_context;
    pthread_mutex_lock(&s->conn_mu);
    if (e->prev)
      e->prev->next = e->next;
    else
      s->conns = e->next;
    if (e->next) e->next->prev = e->prev;
    pthread_mutex_unlock(&s->conn_mu);
    free(e);
    *socket_context = NULL;
  }
}

static void conn_state(serve_state *s, struct MHD_Connection *c, int busy) {
  const union MHD_ConnectionInfo *ci =
      MHD_get_connection_info(c, MHD_CONNECTION_INFO_SOCKET_CONTEXT);
  serve_conn *e = ci ? ci->socket_context : NULL;
  if (!e) return;
  pthread_mutex_lock(&s->conn_mu);
  e->busy = busy;
  if (!busy) e->since = now_s();
  pthread_mutex_unlock(&s->conn_mu);
}

/* Watchdog: shut down the sockets of requests that are late. */
static void *watchdog(void *arg) {
  serve_state *s = arg;
  while (!atomic_load(&s->draining)) {
    struct timespec t = {0, 200 * 1000 * 1000};
    nanosleep(&t, NULL);
    double now = now_s();
    pthread_mutex_lock(&s->conn_mu);
    for (serve_conn *e = s->conns; e; e = e->next)
      if (!e->busy && !e->cut && e->fd >= 0 && now - e->since > s->o.request_timeout) {
        shutdown(e->fd, SHUT_RDWR); /* libmicrohttpd sees the end and closes it */
        e->cut = 1;
      }
    pthread_mutex_unlock(&s->conn_mu);
  }
  return NULL;
}

/* Bearer token, compared in time that depends on the token's length only. */
static int authorized(const serve_state *s, struct MHD_Connection *c) {
  if (!s->token_len) return 1;
  const char *h = MHD_lookup_connection_value(c, MHD_HEADER_KIND, MHD_HTTP_HEADER_AUTHORIZATION);
  if (!h || strncmp(h, "Bearer ", 7)) return 0;
  h += 7;
  size_t n = strlen(h);
  volatile unsigned char diff = n != s->token_len;
  for (size_t i = 0; i < s->token_len; i++) diff |= (unsigned char)(s->token[i] ^ h[i < n ? i : 0]);
  return diff == 0;
}

static enum MHD_Result answer(struct MHD_Connection *c, serve_resp *r) {
  struct MHD_Response *resp =
      MHD_create_response_from_buffer(r->len, r->body ? r->body : "", MHD_RESPMEM_MUST_FREE);
  if (!resp) {
    free(r->body);
    return MHD_NO;
  }
  r->body = NULL;
  MHD_add_response_header(resp, MHD_HTTP_HEADER_CONTENT_TYPE, r->ctype ? r->ctype : "text/plain");
  MHD_add_response_header(resp, "X-Content-Type-Options", "nosniff");
  MHD_add_response_header(resp, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
  if (r->revision >= 0) {
    char rev[32];
    snprintf(rev, sizeof rev, "%ld", r->revision);
    MHD_add_response_header(resp, "Cgrid-Revision", rev);
  }
  if (r->allow) MHD_add_response_header(resp, MHD_HTTP_HEADER_ALLOW, r->allow);
  if (r->status == 401) MHD_add_response_header(resp, MHD_HTTP_HEADER_WWW_AUTHENTICATE, "Bearer");
  enum MHD_Result ok = MHD_queue_response(c, r->status, resp);
  MHD_destroy_response(resp);
  return ok;
}

/* An early answer: the request is not read further. */
static enum MHD_Result refuse(struct MHD_Connection *c, unsigned status, const char *code,
                              const char *msg) {
  serve_resp r = {0};
  serve_error(&r, status, code, "%s", msg);
  return answer(c, &r);
}

static enum MHD_Result on_request(void *cls, struct MHD_Connection *c, const char *url,
                                  const char *method, const char *version, const char *upload,
                                  size_t *upload_size, void **con_cls) {
  serve_state *s = cls;
  serve_req *q = *con_cls;
  if (!q) { /* headers are in */
    q = calloc(1, sizeof *q);
    if (!q) return MHD_NO;
    q->s = s;
    q->conn = c;
    q->method = method;
    q->url = url;
    *con_cls = q;
    atomic_fetch_add(&s->inflight, 1);
    q->started = 1; /* until the checks pass: a refused request is answered once */
    if (atomic_load(&s->draining))
      return refuse(c, 503, "shutting_down", "the service is shutting down");
    if (!authorized(s, c))
      return refuse(c, 401, "unauthorized", "a valid 'Authorization: Bearer' token is needed");
    const char *cl =
        MHD_lookup_connection_value(c, MHD_HEADER_KIND, MHD_HTTP_HEADER_CONTENT_LENGTH);
    if (cl && strtoull(cl, NULL, 10) > s->o.max_body) {
      char msg[160];
      snprintf(msg, sizeof msg, "the body has %s bytes; --max-body is %zu", cl, s->o.max_body);
      return refuse(c, 413, "body_too_large", msg);
    }
    q->started = 0;
    return MHD_YES;
  }
  if (*upload_size) { /* a piece of the body */
    size_t n = *upload_size;
    *upload_size = 0;
    if (q->started) return MHD_YES; /* refused already: the body is dropped */
    if (q->too_big || q->len + n > s->o.max_body) {
      /* chunked, without a length: libmicrohttpd answers only after the
       * body, so it is read and dropped (--request-timeout bounds it) */
      q->too_big = 1;
      return MHD_YES;
    }
    if (q->len + n > q->cap) {
      size_t cap = q->cap ? q->cap : 4096;
      while (cap < q->len + n) cap *= 2;
      char *b = realloc(q->body, cap);
      if (!b) return MHD_NO;
      q->body = b;
      q->cap = cap;
    }
    memcpy(q->body + q->len, upload, n);
    q->len += n;
    return MHD_YES;
  }
  if (q->started) return MHD_YES;
  q->started = 1;
  conn_state(s, c, 1);
  serve_resp r = {0};
  r.revision = -1;
  if (q->too_big)
    serve_error(&r, 413, "body_too_large", "the body is larger than --max-body %zu", s->o.max_body);
  else
    serve_dispatch(q, &r);
  atomic_fetch_add(&s->requests, 1);
  return answer(c, &r);
}

static void on_completed(void *cls, struct MHD_Connection *c, void **con_cls,
                         enum MHD_RequestTerminationCode toe) {
  serve_state *s = cls;
  serve_req *q = *con_cls;
  if (!q) return;
  conn_state(s, c, 0);
  free(q->body);
  free(q);
  *con_cls = NULL;
  atomic_fetch_sub(&s->inflight, 1);
}

static void log_mhd(void *cls, const char *fmt, va_list ap) {
  fputs("cgrid serve: ", stderr);
  vfprintf(stderr, fmt, ap);
}

struct MHD_Daemon *serve_http_start(serve_state *s, int fd, const char *cert, const char *key) {
  if (pthread_create(&s->watchdog, NULL, watchdog, s)) return NULL;
  s->has_watchdog = 1;
  unsigned flags = MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_ITC | MHD_USE_ERROR_LOG;
  if (cert) flags |= MHD_USE_TLS;
  struct MHD_OptionItem tls[] = {
      {cert ? MHD_OPTION_HTTPS_MEM_CERT : MHD_OPTION_END, 0, (void *)cert},
      {key ? MHD_OPTION_HTTPS_MEM_KEY : MHD_OPTION_END, 0, (void *)key},
      {MHD_OPTION_END, 0, NULL}};
  return MHD_start_daemon(
      flags, 0, NULL, NULL, on_request, s, MHD_OPTION_EXTERNAL_LOGGER, log_mhd, NULL,
      MHD_OPTION_LISTEN_SOCKET, fd, MHD_OPTION_THREAD_POOL_SIZE, s->o.threads,
      MHD_OPTION_CONNECTION_LIMIT, s->o.max_conn, MHD_OPTION_CONNECTION_TIMEOUT, s->o.idle_timeout,
      MHD_OPTION_CONNECTION_MEMORY_LIMIT, (size_t)128 * 1024, MHD_OPTION_NOTIFY_COMPLETED,
      on_completed, s, MHD_OPTION_NOTIFY_CONNECTION, on_connection, s, MHD_OPTION_ARRAY, tls,
      MHD_OPTION_END);
}

void serve_http_stop(serve_state *s, struct MHD_Daemon *d) {
  atomic_store(&s->draining, 1);
  if (d) MHD_stop_daemon(d);
  if (s->has_watchdog) pthread_join(s->watchdog, NULL);
  s->has_watchdog = 0;
}
