/* cgrid serve under load: C clients at once, each R requests for the
 * deformed points of a registered point set of P points as .npy (the
 * revisions asked for rotate, so nearly every request deforms), against
 * the same deformation done in process (cgrid_model_deform + copying the
 * points out) in the same run. JSON lines.
 *
 * usage: bench_serve [CGRID [CASE]]  (defaults: the build's cgrid and
 *        examples/naca0012.yaml); $BENCH_SERVE_CLIENTS (8),
 *        $BENCH_SERVE_REQUESTS (500), $BENCH_SERVE_POINTS (100000). */
#include <errno.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include "bench_util.h"

#define NREV 64 /* revisions kept by the service: a request rarely finds its deformation done */

static int port, requests;
static size_t npts;

typedef struct {
  int id, errors;
  double *lat;
} client;

static int env_int(const char *name, int def) {
  const char *e = getenv(name);
  return e && atoi(e) > 0 ? atoi(e) : def;
}

static int connect_local(void) {
  int fd = socket(AF_INET, SOCK_STREAM, 0), one = 1;
  struct sockaddr_in a = {0};
  a.sin_family = AF_INET;
  a.sin_port = htons((uint16_t)port);
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (fd < 0 || connect(fd, (struct sockaddr *)&a, sizeof a)) {
    if (fd >= 0) close(fd);
    return -1;
  }
  setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  return fd;
}

static int send_all(int fd, const char *b, size_t n) {
  while (n) {
    ssize_t w = send(fd, b, n, MSG_NOSIGNAL);
    if (w <= 0) return -1;
    b += w;
    n -= (size_t)w;
  }
  return 0;
}

/* One request on a kept-alive connection: status, body into *body (grown). */
static int http(int fd, const char *head, const char *body, size_t nbody, char **buf, size_t *cap,
                size_t *nout) {
  if (send_all(fd, head, strlen(head)) || (nbody && send_all(fd, body, nbody))) return -1;
  size_t have = 0, hend = 0;
  for (;;) { /* headers */
    if (have + 65536 > *cap) {
      *cap = 2 * (have + 65536);
      *buf = realloc(*buf, *cap);
    }
    ssize_t r = recv(fd, *buf + have, *cap - have - 1, 0);
    if (r <= 0) return -1;
    have += (size_t)r;
    (*buf)[have] = '\0';
    char *e = strstr(*buf, "\r\n\r\n");
    if (e) {
      hend = (size_t)(e - *buf) + 4;
      break;
    }
  }
  int status = atoi(*buf + 9);
  char *cl = strstr(*buf, "Content-Length:"); /* as libmicrohttpd writes it */
  size_t len = cl ? strtoull(cl + 15, NULL, 10) : 0;
  if (hend + len + 1 > *cap) {
    *cap = hend + len + 1;
    *buf = realloc(*buf, *cap);
  }
  while (have < hend + len) {
    ssize_t r = recv(fd, *buf + have, hend + len - have, 0);
    if (r <= 0) return -1;
    have += (size_t)r;
  }
  memmove(*buf, *buf + hend, len);
  *nout = len;
  return status;
}

static void *run_client(void *arg) {
  client *c = arg;
  int fd = connect_local();
  char *buf = NULL, head[256];
  size_t cap = 0, n;
  size_t want = npts * 2 * sizeof(double);
  unsigned long long rnd = 77 + (unsigned long long)c->id;
  for (int i = 0; i < requests; i++) {
    rnd = rnd * 6364136223846793005ULL + 1442695040888963407ULL;
    snprintf(head, sizeof head,
             "GET /v1/pointsets/bench/points?revision=%d HTTP/1.1\r\nHost: b\r\n"
             "Accept: application/x-npy\r\n\r\n",
             1 + (int)((rnd >> 33) % NREV));
    double t0 = b_now();
    int st = fd < 0 ? -1 : http(fd, head, NULL, 0, &buf, &cap, &n);
    c->lat[i] = b_now() - t0;
    if (st != 200 || n < want || memcmp(buf, "\x93NUMPY", 6)) {
      c->errors++;
      if (fd >= 0) close(fd);
      fd = connect_local();
    }
  }
  if (fd >= 0) close(fd);
  free(buf);
  return NULL;
}

static void points(size_t n, double *x) {
  unsigned long long s = 12345;
  for (size_t p = 0; p < n; p++) { /* inside the naca0012 case's box */
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    x[2 * p] = -0.24 + 1.48 * (double)(s >> 11) / 9007199254740992.0;
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    x[2 * p + 1] = -0.29 + 0.58 * (double)(s >> 11) / 9007199254740992.0;
  }
}

static void design(int r, int ndv, double *D) {
  for (int k = 0; k < ndv; k++) D[k] = 0.001 * (r + 1) * ((k % 5) - 2);
}

/* Start the service: its pid, and the port it printed. */
static pid_t start_server(const char *cgrid, const char *case_path, int clients) {
  int pfd[2];
  if (pipe(pfd)) return -1;
  pid_t pid = fork();
  if (pid == 0) {
    dup2(pfd[1], 1);
    close(pfd[0]);
    char threads[16];
    snprintf(threads, sizeof threads, "%d", clients);
    execl(cgrid, cgrid, "serve", case_path, "--port", "0", "--threads", threads, (char *)NULL);
    _exit(127);
  }
  close(pfd[1]);
  FILE *f = fdopen(pfd[0], "r");
  char line[512];
  port = 0;
  while (f && fgets(line, sizeof line, f)) {
    char *p = strstr(line, "127.0.0.1:");
    if (p) {
      port = atoi(p + 10);
      break;
    }
  }
  return port ? pid : -1; /* the pipe stays open: the server may print more */
}

int main(int argc, char **argv) {
  /* both sides the same OpenMP policy (inherited by the service): spinning
   * idle workers make the numbers noise */
  setenv("OMP_WAIT_POLICY", "passive", 0);
  const char *cgrid = argc > 1 ? argv[1] : CGRID_CLI;
  const char *case_path = argc > 2 ? argv[2] : CGRID_SOURCE_DIR "/examples/naca0012.yaml";
  int clients = env_int("BENCH_SERVE_CLIENTS", 8);
  requests = env_int("BENCH_SERVE_REQUESTS", 500);
  npts = (size_t)env_int("BENCH_SERVE_POINTS", 100000);
  double *x = malloc(npts * 2 * sizeof(double)), *copy = malloc(npts * 2 * sizeof(double));

  /* in process: the same case, the same point set, the same rotation */
  cgrid_case c;
  if (cgrid_case_load(case_path, NULL, &c) || cgrid_model_build(cgrid_case_model(c))) {
    fprintf(stderr, "bench_serve: %s\n", cgrid_last_error());
    return 1;
  }
  cgrid_model m = cgrid_case_model(c);
  b_print_device(cgrid_case_context(c));
  int ndv;
  cgrid_model_num_dvs(m, &ndv);
  points(npts, x);
  cgrid_geometry ps;
  if (cgrid_model_add_points(m, "bench", 2, npts, x, 2 * npts, 0, NULL, &ps)) {
    fprintf(stderr, "bench_serve: %s\n", cgrid_last_error());
    return 1;
  }
  double D[NREV][256];
  for (int r = 0; r < NREV; r++) design(r, ndv, D[r]);
  int iters = 4 * requests;
  double t0 = b_now();
  for (int i = 0; i < iters; i++) {
    const double *xd;
    cgrid_model_deform(m, D[i % NREV], (size_t)ndv);
    cgrid_geometry_coords(ps, 1, &xd, NULL);
    memcpy(copy, xd, npts * 2 * sizeof(double));
  }
  double t_in = b_now() - t0, rate_in = iters / t_in;
  const char *omp = getenv("OMP_NUM_THREADS"); /* both sides; it matters on a loaded machine */
  printf(
      "{\"bench\":\"serve_inprocess\",\"points\":%zu,\"iterations\":%d,"
      "\"ms_per_deform\":%.4f,\"per_s\":%.1f,\"omp_num_threads\":\"%s\"}\n",
      npts, iters, 1e3 * t_in / iters, rate_in, omp ? omp : "default");
  fflush(stdout);
  cgrid_case_destroy(&c);

  /* the service */
  pid_t pid = start_server(cgrid, case_path, clients);
  if (pid < 0) {
    fprintf(stderr, "bench_serve: %s serve did not start\n", cgrid);
    return 1;
  }
  int fd = connect_local(), errors = 0;
  char *buf = NULL, head[512];
  size_t cap = 0, n;
  /* the point set as .npy, written by the library */
  char tmp[] = "/tmp/bench_serve_XXXXXX";
  int tfd = mkstemp(tmp);
  if (tfd >= 0) close(tfd);
  size_t nb = 0;
  char *body = NULL;
  FILE *tf = tfd >= 0 && !cgrid_write_npy(tmp, npts, 2, x) ? fopen(tmp, "rb") : NULL;
  if (tf) {
    fseek(tf, 0, SEEK_END);
    nb = (size_t)ftell(tf);
    rewind(tf);
    body = malloc(nb);
    if (!body || fread(body, 1, nb, tf) != nb) nb = 0;
    fclose(tf);
  }
  remove(tmp);
  snprintf(
      head, sizeof head,
      "POST /v1/pointsets?name=bench HTTP/1.1\r\nHost: b\r\nContent-Type: application/x-npy\r\n"
      "Content-Length: %zu\r\n\r\n",
      nb);
  errors += http(fd, head, body, nb, &buf, &cap, &n) != 201;
  for (int r = 0; r < NREV; r++) {
    char json[8192];
    int o = snprintf(json, sizeof json, "{\"values\":[");
    for (int k = 0; k < ndv; k++)
      o += snprintf(json + o, sizeof json - o, "%s%.17g", k ? "," : "", D[r][k]);
    o += snprintf(json + o, sizeof json - o, "]}");
    snprintf(head, sizeof head,
             "PUT /v1/design HTTP/1.1\r\nHost: b\r\nContent-Type: application/json\r\n"
             "Content-Length: %d\r\n\r\n",
             o);
    errors += http(fd, head, json, (size_t)o, &buf, &cap, &n) != 200;
  }
  close(fd);
  client *cl = calloc(clients, sizeof *cl);
  pthread_t *th = calloc(clients, sizeof *th);
  t0 = b_now();
  for (int i = 0; i < clients; i++) {
    cl[i].id = i;
    cl[i].lat = calloc(requests, sizeof(double));
    pthread_create(&th[i], NULL, run_client, &cl[i]);
  }
  for (int i = 0; i < clients; i++) pthread_join(th[i], NULL);
  double t_srv = b_now() - t0;
  int total = clients * requests;
  double *lat = malloc(total * sizeof(double));
  for (int i = 0; i < clients; i++) {
    memcpy(lat + (size_t)i * requests, cl[i].lat, requests * sizeof(double));
    errors += cl[i].errors;
  }
  qsort(lat, total, sizeof(double), b_cmp);
  double rate = total / t_srv;
  long deforms = -1; /* the service's count, to show the requests did deform */
  double deform_s = 0;
  fd = connect_local();
  if (fd >= 0 &&
      http(fd, "GET /v1/info HTTP/1.1\r\nHost: b\r\n\r\n", NULL, 0, &buf, &cap, &n) == 200) {
    buf[n < cap ? n : cap - 1] = '\0';
    char *d = strstr(buf, "\"deformations\":");
    if (d) deforms = atol(d + 15);
    d = strstr(buf, "\"deform_seconds\":");
    if (d) deform_s = atof(d + 17);
  }
  if (fd >= 0) close(fd);
  printf(
      "{\"bench\":\"serve\",\"clients\":%d,\"requests\":%d,\"points\":%zu,\"errors\":%d,"
      "\"deformations\":%ld,\"service_ms_per_deform\":%.4f,\"p50_ms\":%.3f,\"p99_ms\":%.3f,\"req_"
      "per_s\":%.1f,"
      "\"ratio_to_inprocess\":%.3f}\n",
      clients, total, npts, errors, deforms, deforms > 0 ? 1e3 * deform_s / deforms : 0.0,
      1e3 * lat[total / 2], 1e3 * lat[(size_t)(0.99 * total)], rate, rate / rate_in);
  kill(pid, SIGTERM);
  int ws;
  waitpid(pid, &ws, 0);
  for (int i = 0; i < clients; i++) free(cl[i].lat);
  free(cl);
  free(th);
  free(lat);
  free(body);
  free(buf);
  free(x);
  free(copy);
  return errors || !WIFEXITED(ws) || WEXITSTATUS(ws) ? 1 : 0;
}
