/* cgrid serve CASE: flags, the security rules of the listening address,
 * start-up, and the drain on SIGTERM / SIGINT. */
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "../cli/cli.h"
#include "serve.h"

static const char *help =
    "usage: cgrid serve CASE [options]\n"
    "\n"
    "The deformation service: builds CASE once and keeps its grids, tables and\n"
    "device buffers resident; aero, structure and optimizer processes share one\n"
    "design vector over HTTP/1.1 (routes under /v1, described by GET\n"
    "/v1/openapi.json; a page at /). Arrays travel as .npy (application/x-npy,\n"
    "np.load(io.BytesIO(body))) or JSON lists, by Accept and Content-Type.\n"
    "Every PUT /v1/design makes a revision; the last 64 stay answerable with\n"
    "?revision=R. Prints 'listening on URL' when ready; SIGTERM or SIGINT let\n"
    "the requests in flight finish, then it exits 0 (during the build, once the\n"
    "build is done).\n"
    "\n"
    "address and security:\n"
    "  --host ADDR          numeric IPv4/IPv6 address (default 127.0.0.1)\n"
    "  --port N             TCP port (default 8750; 0: a free one, printed)\n"
    "  --unix PATH          listen on a Unix socket (mode 0600) instead of TCP\n"
    "  --token-file FILE    clients send 'Authorization: Bearer <first line>'\n"
    "                       (16 to 511 characters; compared in constant time)\n"
    "  --tls-cert FILE      PEM certificate: HTTPS (GnuTLS), with --tls-key\n"
    "  --tls-key FILE       PEM private key\n"
    "  --insecure           allow a token without TLS on an address other than\n"
    "                       127.0.0.1\n"
    "  Any address other than 127.0.0.1 (and a Unix socket) needs --token-file\n"
    "  and TLS (or --insecure); without a token the service refuses to start.\n"
    "\n"
    "limits:\n"
    "  --max-body BYTES     largest request body (default 67108864 = 64 MiB): 413\n"
    "  --max-points N       points of all registered point sets together\n"
    "                       (default 10000000): 413\n"
    "  --max-connections N  open connections at once (default 64)\n"
    "  --threads N          request threads (default 4)\n"
    "  --request-timeout S  a request must arrive whole within S seconds of the\n"
    "                       connection opening or of its previous answer, else\n"
    "                       the connection is cut (default 30)\n"
    "  --idle-timeout S     a connection without traffic either way for S seconds\n"
    "                       is closed, also one whose client stops reading its\n"
    "                       answer (default 15)\n"
    "  --drain-timeout S    on SIGTERM, wait at most S seconds for requests in\n"
    "                       flight (default 10)\n"
    "\n"
    "  --device D           device (index, cpu, gpu, ref, part of a name)\n"
    "  --routes             print the routes (METHOD PATH) and exit\n"
    "\n"
    "Errors are {\"error\":{\"code\":..., \"message\":...}} with status 400 (malformed),\n"
    "401 (token), 404 (no such name, route or revision), 405, 409 (stale\n"
    "if_revision, duplicate name), 413 (limits), 415 (content type), 422 (wrong\n"
    "sizes, NaN, unknown design variable, bounds), 503 (shutting down, memory).\n"
    "Exit codes: 0 after a drain, 2 bad flags or case, 1 other failures.\n";

static int num(const char *flag, const char *v, unsigned long long lo, unsigned long long hi,
               unsigned long long *out) {
  char *end;
  errno = 0;
  unsigned long long x = strtoull(v, &end, 10);
  if (errno || end == v || *end || *v == '-' || x < lo || x > hi) {
    fprintf(stderr, "cgrid serve: %s expects an integer in %llu..%llu, got '%s'\n", flag, lo, hi,
            v);
    return -1;
  }
  *out = x;
  return 0;
}

static int parse(int argc, char **argv, serve_opts *o, int *routes) {
  const char *v;
  for (int i = 1; i < argc; i++) {
    unsigned long long x = 0;
    int bad = 0;
    if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
      fputs(help, stdout);
      return -1;
    }
    if (!strcmp(argv[i], "--routes"))
      *routes = 1;
    else if (!strcmp(argv[i], "--insecure"))
      o->insecure = 1;
    else if ((v = cli_opt(argc, argv, &i, "--device")))
      o->device = v;
    else if ((v = cli_opt(argc, argv, &i, "--host")))
      o->host = v;
    else if ((v = cli_opt(argc, argv, &i, "--unix")))
      o->unix_path = v;
    else if ((v = cli_opt(argc, argv, &i, "--token-file")))
      o->token_file = v;
    else if ((v = cli_opt(argc, argv, &i, "--tls-cert")))
      o->tls_cert = v;
    else if ((v = cli_opt(argc, argv, &i, "--tls-key")))
      o->tls_key = v;
    else if ((v = cli_opt(argc, argv, &i, "--port"))) {
      bad = num("--port", v, 0, 65535, &x);
      o->port = (int)x;
    } else if ((v = cli_opt(argc, argv, &i, "--max-body"))) {
      bad = num("--max-body", v, 1, (unsigned long long)1 << 34, &x);
      o->max_body = x;
    } else if ((v = cli_opt(argc, argv, &i, "--max-points"))) {
      bad = num("--max-points", v, 1, (unsigned long long)1 << 31, &x);
      o->max_points = x;
    } else if ((v = cli_opt(argc, argv, &i, "--max-connections"))) {
      bad = num("--max-connections", v, 1, 100000, &x);
      o->max_conn = (unsigned)x;
    } else if ((v = cli_opt(argc, argv, &i, "--threads"))) {
      bad = num("--threads", v, 1, 256, &x);
      o->threads = (unsigned)x;
    } else if ((v = cli_opt(argc, argv, &i, "--request-timeout"))) {
      bad = num("--request-timeout", v, 1, 86400, &x);
      o->request_timeout = (unsigned)x;
    } else if ((v = cli_opt(argc, argv, &i, "--idle-timeout"))) {
      bad = num("--idle-timeout", v, 1, 86400, &x);
      o->idle_timeout = (unsigned)x;
    } else if ((v = cli_opt(argc, argv, &i, "--drain-timeout"))) {
      bad = num("--drain-timeout", v, 0, 86400, &x);
      o->drain_timeout = (unsigned)x;
    } else if (argv[i][0] == '-') {
      fprintf(stderr, "cgrid serve: unknown option '%s' (see cgrid serve --help)\n", argv[i]);
      return CLI_USAGE;
    } else if (!o->case_path)
      o->case_path = argv[i];
    else {
      fprintf(stderr, "cgrid serve: unexpected argument '%s'\n", argv[i]);
      return CLI_USAGE;
    }
    if (bad) return CLI_USAGE;
  }
  if (!*routes && !o->case_path) {
    fprintf(stderr, "cgrid serve: needs CASE (see cgrid serve --help)\n");
    return CLI_USAGE;
  }
  return 0;
}

/* The rules of the address: a token and TLS off 127.0.0.1. */
static int security(serve_state *s, char **cert, char **key) {
  serve_opts *o = &s->o;
  int local = o->unix_path || !strcmp(o->host, "127.0.0.1");
  if (!o->tls_cert != !o->tls_key) {
    fprintf(stderr, "cgrid serve: --tls-cert and --tls-key go together\n");
    return CLI_USAGE;
  }
  if (!local && !o->token_file) {
    fprintf(stderr,
            "cgrid serve: refusing to listen on %s without --token-file (only 127.0.0.1 and "
            "Unix sockets may go without)\n",
            o->host);
    return CLI_USAGE;
  }
  if (!local && !o->tls_cert && !o->insecure) {
    fprintf(stderr,
            "cgrid serve: refusing to send the token in clear on %s: give --tls-cert and "
            "--tls-key, or --insecure\n",
            o->host);
    return CLI_USAGE;
  }
  if (o->tls_cert && MHD_is_feature_supported(MHD_FEATURE_TLS) != MHD_YES) {
    fprintf(stderr, "cgrid serve: this libmicrohttpd has no TLS support\n");
    return CLI_FAIL;
  }
  if (o->token_file) {
    size_t n;
    struct stat st;
    char *t = serve_read_file(o->token_file, 4096, &n);
    if (!t) return CLI_USAGE;
    t[strcspn(t, "\r\n")] = '\0';
    n = strlen(t);
    if (n < 16 || n >= sizeof s->token) {
      fprintf(stderr, "cgrid serve: the token in '%s' must have 16 to %zu characters\n",
              o->token_file, sizeof s->token - 1);
      free(t);
      return CLI_USAGE;
    }
    memcpy(s->token, t, n + 1);
    s->token_len = n;
    memset(t, 0, n);
    free(t);
    if (!stat(o->token_file, &st) && (st.st_mode & 077))
      fprintf(stderr, "cgrid serve: warning: '%s' is readable by others (chmod 600)\n",
              o->token_file);
  }
  if (o->tls_cert) {
    size_t n;
    *cert = serve_read_file(o->tls_cert, 1 << 20, &n);
    *key = *cert ? serve_read_file(o->tls_key, 1 << 20, &n) : NULL;
    if (!*key) return CLI_USAGE;
  }
  return 0;
}

/* Load and build the case, and the design store (revision 0: zeros). */
static int load(serve_state *s) {
  cgrid_status st = cgrid_case_load(s->o.case_path, s->o.device, &s->c);
  if (!st) st = cgrid_model_build(cgrid_case_model(s->c));
  if (st) return cli_fail("serve", NULL, st);
  s->m = cgrid_case_model(s->c);
  cgrid_model_num_dvs(s->m, &s->ndv);
  cgrid_model_num_geometries(s->m, &s->ngeom_case);
  s->model_rev = -1;
  if (serve_design_init(&s->design, s->ndv) || pthread_mutex_init(&s->dev, NULL) ||
      pthread_mutex_init(&s->conn_mu, NULL)) {
    fprintf(stderr, "cgrid serve: out of memory\n");
    return CLI_FAIL;
  }
  return 0;
}

/* Wait for a signal, then drain: no new connections, requests in flight
 * finish (at most drain_timeout), then stop. */
static void run_until_signal(serve_state *s, struct MHD_Daemon *d, const sigset_t *set) {
  int sig = 0;
  sigwait(set, &sig);
  fprintf(stderr, "cgrid serve: %s: draining %d request(s)\n", sig == SIGINT ? "SIGINT" : "SIGTERM",
          atomic_load(&s->inflight));
  atomic_store(&s->draining, 1);
  int lfd = (int)MHD_quiesce_daemon(d);
  struct timespec t = {0, 10 * 1000 * 1000};
  for (unsigned i = 0; i < 100u * s->o.drain_timeout && atomic_load(&s->inflight) > 0; i++)
    nanosleep(&t, NULL);
  serve_http_stop(s, d);
  if (lfd >= 0) close(lfd);
}

int cli_serve(int argc, char **argv) {
  serve_state *s = calloc(1, sizeof *s);
  if (!s) return CLI_FAIL;
  serve_opts *o = &s->o;
  o->host = "127.0.0.1";
  o->port = 8750;
  o->max_body = (size_t)64 << 20;
  o->max_points = 10000000;
  o->max_conn = 64;
  o->threads = 4;
  o->request_timeout = 30;
  o->idle_timeout = 15;
  o->drain_timeout = 10;
  int routes = 0, rc = parse(argc, argv, o, &routes), port = o->port, fd = -1;
  char *cert = NULL, *key = NULL;
  struct MHD_Daemon *d = NULL;
  if (rc || routes) {
    for (size_t i = 0; routes && !rc && i < serve_nroutes; i++)
      printf("%s %s\n", serve_routes[i].method, serve_routes[i].path);
    free(s);
    return rc < 0 ? CLI_OK : rc;
  }
  /* signals go to sigwait only: blocked before any thread starts (the
   * device's and OpenMP's during the build, the daemon's), which inherit
   * the mask; a thread without it would take SIGTERM and end the process */
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  pthread_sigmask(SIG_BLOCK, &set, NULL);
  signal(SIGPIPE, SIG_IGN);
  if ((rc = security(s, &cert, &key)) || (rc = load(s))) goto done;
  json_object_seed(0); /* jansson's hash seed, once, before the threads */
  if ((fd = serve_listen(o, &port)) < 0) {
    rc = CLI_FAIL;
    goto done;
  }
  d = serve_http_start(s, fd, cert, key);
  if (!d) {
    serve_http_stop(s, NULL);
    fprintf(stderr, "cgrid serve: the HTTP daemon did not start\n");
    rc = CLI_FAIL;
    goto done;
  }
  const char *scheme = cert ? "https" : "http";
  if (o->unix_path)
    printf("cgrid serve: listening on unix:%s\n", o->unix_path);
  else if (strchr(o->host, ':'))
    printf("cgrid serve: listening on %s://[%s]:%d\n", scheme, o->host, port);
  else
    printf("cgrid serve: listening on %s://%s:%d\n", scheme, o->host, port);
  printf("cgrid serve: %s, %s; case %s, %d design variables, device %s\n",
         s->token_len ? "bearer token required" : "no token (local only)",
         cert          ? "TLS"
         : o->insecure ? "no TLS (--insecure)"
                       : "no TLS",
         o->case_path, s->ndv, cgrid_context_device_name(cgrid_case_context(s->c)));
  fflush(stdout);
  run_until_signal(s, d, &set);
  fd = -1; /* closed by the drain */
  printf("cgrid serve: stopped\n");
  rc = CLI_OK;
done:
  if (fd >= 0) close(fd);
  if (o->unix_path && !rc) unlink(o->unix_path);
  free(cert);
  free(key);
  if (s->design.ring) serve_design_free(&s->design);
  free(s->ps);
  cgrid_case_destroy(&s->c);
  memset(s->token, 0, sizeof s->token);
  free(s);
  return rc;
}
