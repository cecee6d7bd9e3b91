/* The design store: the last SERVE_KEEP design vectors, by revision. A
 * reader copies one whole vector under the lock, so no one sees a
 * half-written design or a mix of revisions. */
#include <ctype.h>
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "serve.h"

int serve_design_init(serve_design *d, int ndv) {
  d->ndv = ndv;
  d->rev = 0;
  d->ring = calloc((size_t)SERVE_KEEP * (ndv ? ndv : 1), sizeof(double));
  if (!d->ring) return -1;
  return pthread_mutex_init(&d->mu, NULL) ? -1 : 0;
}

void serve_design_free(serve_design *d) {
  free(d->ring);
  d->ring = NULL;
  pthread_mutex_destroy(&d->mu);
}

static double *slot(serve_design *d, long rev) {
  return d->ring + (size_t)(rev % SERVE_KEEP) * d->ndv;
}

long serve_design_current(serve_design *d, double *D) {
  pthread_mutex_lock(&d->mu);
  long rev = d->rev;
  if (D && d->ndv) memcpy(D, slot(d, rev), d->ndv * sizeof(double));
  pthread_mutex_unlock(&d->mu);
  return rev;
}

int serve_design_get(serve_design *d, long rev, double *D) {
  pthread_mutex_lock(&d->mu);
  int ok = rev >= 0 && rev <= d->rev && rev > d->rev - SERVE_KEEP;
  if (ok && d->ndv) memcpy(D, slot(d, rev), d->ndv * sizeof(double));
  pthread_mutex_unlock(&d->mu);
  return ok ? 0 : -1;
}

long serve_design_push(serve_design *d, const double *D) {
  pthread_mutex_lock(&d->mu);
  long rev = d->rev + 1;
  if (d->ndv) memcpy(slot(d, rev), D, d->ndv * sizeof(double));
  d->rev = rev; /* published whole, under the lock */
  pthread_mutex_unlock(&d->mu);
  return rev;
}

/* A revision number: plain decimal digits, at most 18. */
int serve_parse_revision(const char *s, long *rev) {
  size_t n = strlen(s);
  if (n == 0 || n > 18) return -1;
  for (size_t i = 0; i < n; i++)
    if (!isdigit((unsigned char)s[i])) return -1;
  *rev = strtol(s, NULL, 10);
  return 0;
}

int serve_revision(serve_req *q, long *rev, serve_resp *r) {
  serve_state *s = q->s;
  const char *a = serve_query(q, "revision");
  long cur = serve_design_current(&s->design, NULL);
  if (!a) {
    *rev = cur;
    return 0;
  }
  if (serve_parse_revision(a, rev))
    return serve_error(r, 400, "bad_revision", "revision must be a non-negative integer, got '%s'",
                       a);
  if (*rev > cur || *rev <= cur - SERVE_KEEP)
    return serve_error(r, 404, "revision_not_found",
                       "revision %ld is not kept: the current one is %ld and the last %d are kept",
                       *rev, cur, SERVE_KEEP);
  return 0;
}

int serve_deform_at(serve_state *s, long rev, serve_resp *r) {
  if (s->model_rev == rev) return 0;
  double *D = malloc((s->ndv ? s->ndv : 1) * sizeof(double));
  if (!D) return serve_error(r, 503, "out_of_memory", "no memory for a design vector");
  if (serve_design_get(&s->design, rev, D)) {
    free(D);
    return serve_error(r, 404, "revision_not_found", "revision %ld is no longer kept", rev);
  }
  struct timespec t0, t1;
  clock_gettime(CLOCK_MONOTONIC, &t0);
  cgrid_status st = cgrid_model_deform(s->m, D, (size_t)s->ndv);
  clock_gettime(CLOCK_MONOTONIC, &t1);
  s->deform_s += (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
  atomic_fetch_add(&s->deforms, 1);
  free(D);
  s->model_rev = st ? -1 : rev;
  return st ? serve_lib_error(r, st) : 0;
}
