/* The interpolation's x_out by non-temporal (streaming) stores, the
 * default for large outputs of points in the user's order (here forced at
 * every size: cgrid_interp.plain_stores = -1), gives the bits of ordinary
 * stores (plain_stores = 1): 3-D box and tube (periodic axis) grids,
 * point counts around the 8-point groups, the runs and the threads'
 * blocks, points outside the grid included; also written in place
 * (x_out = x_in) and, on the reference path, into an array that does not
 * start on a cache line. */
#include "model_fixtures.h"
#include "model_impl.h"

/* x_out of the interpolation of m's first association, stores as plain
 * says (cgrid_interp.plain_stores) */
static void interp(cgrid_model m, int plain, const cgrid_buf *in, cgrid_buf *out, double *host) {
  const cgrid_backend *b = m->ctx->backend;
  cgrid_assoc *a = &m->assoc[0];
  a->ip.plain_stores = plain;
  T_OK(b->interp(m->ctx, &a->ip, &a->g->dfield, in, out));
  a->ip.plain_stores = 0;
  T_OK(b->buf_read(m->ctx, out, host));
}

static void check(cgrid_context ctx, int tube, size_t np) {
  cgrid_model m;
  cgrid_grid g;
  T_OK(cgrid_model_create(ctx, &m));
  const double c[3] = {0, 0, 0}, lo[3] = {-1, -1, 0}, hi[3] = {1, 1, 1};
  if (tube)
    T_OK(cgrid_grid_create_tube(m, "g", 16, 5, 6, c, 0.5, 1.0, 0.0, 1.0, &g));
  else
    T_OK(cgrid_grid_create_box(m, "g", 3, (int[]){9, 7, 6}, lo, hi, NULL, &g));
  T_OK(cgrid_grid_set_face_even(g, CGRID_JMAX, 4));
  T_OK(cgrid_grid_set_face_even(g, CGRID_KMIN, 3));
  double *x = malloc(3 * np * sizeof(double));
  unsigned long long seed = 3 + np;
  for (size_t i = 0; i < 3 * np; i++) /* about a tenth outside the grid */
    x[i] = i % 3 == 2 ? -0.05 + 1.1 * t_rand(&seed) : -1.1 + 2.2 * t_rand(&seed);
  cgrid_geometry geom;
  T_OK(cgrid_geometry_create(m, "pts", 3, np, x, 3 * np, &geom));
  T_OK(cgrid_model_associate(m, g, geom, 1));
  int keep = ctx->sort_points;
  ctx->sort_points = 0; /* slots are points: the streamed case */
  T_OK(cgrid_model_build(m));
  ctx->sort_points = keep;
  int ndv;
  T_OK(cgrid_model_num_dvs(m, &ndv));
  double *D = calloc(ndv, sizeof(double));
  for (int k = 0; k < ndv; k++) D[k] = 0.05 * (t_rand(&seed) - 0.5);
  T_OK(cgrid_model_deform(m, D, ndv)); /* the field */
  cgrid_assoc *a = &m->assoc[0];
  T_CHECK(!a->ip.sorted && a->ip.base == !tube, "tube %d, %zu points: sorted %d base %d", tube, np,
          a->ip.sorted, a->ip.base);
  size_t bytes = 3 * np * sizeof(double);
  double *plain = malloc(bytes), *nt = malloc(bytes), *inplace = malloc(bytes);
  const cgrid_buf *x_in = cgrid_assoc_base(a, &geom->dx0);
  interp(m, 1, x_in, &geom->dx, plain);
  interp(m, -1, x_in, &geom->dx, nt);
  size_t moved = 0;
  for (size_t i = 0; i < 3 * np; i++) moved += plain[i] != x[i];
  T_CHECK(np < 100 || moved > np, "tube %d, %zu points: %zu coordinates moved: not a real case", tube, np,
          moved);
  T_CHECK(!memcmp(plain, nt, bytes), "tube %d, %zu points: streamed x_out differs (%.3e)", tube,
          np, t_max_rel_diff(plain, nt, 3 * np));
  const cgrid_backend *b = ctx->backend;
  cgrid_buf io = {0};
  T_OK(b->buf_alloc(ctx, &io, bytes, x));
  interp(m, -1, &io, &io, inplace);
  T_CHECK(!memcmp(plain, inplace, bytes), "tube %d, %zu points: in place x_out differs (%.3e)",
          tube, np, t_max_rel_diff(plain, inplace, 3 * np));
  b->buf_free(ctx, &io);
  if (!strcmp(cgrid_context_backend(ctx), "ref")) { /* an array 8 bytes past a line */
    double *room = NULL;
    T_CHECK(!posix_memalign((void **)&room, 64, bytes + 64), "posix_memalign");
    cgrid_buf off = {.bytes = bytes, .p = room + 1};
    interp(m, -1, x_in, &off, nt);
    T_CHECK(!memcmp(plain, nt, bytes), "tube %d, %zu points: x_out off a line differs (%.3e)",
            tube, np, t_max_rel_diff(plain, nt, 3 * np));
    free(room);
  }
  free(plain);
  free(nt);
  free(inplace);
  free(D);
  free(x);
  cgrid_model_destroy(&m);
}

int main(void) {
  cgrid_context ctx = t_context();
  /* 1..17: partial and whole 8-point groups; 700: one run; 70001: many
   * runs and, on the reference path, threads' blocks of 4096 */
  const size_t counts[] = {1, 7, 8, 9, 17, 700, 70001};
  for (int tube = 0; tube < 2; tube++)
    for (size_t i = 0; i < sizeof counts / sizeof counts[0]; i++) check(ctx, tube, counts[i]);
  cgrid_context_destroy(&ctx);
  return t_finish("test_interp_stream");
}
