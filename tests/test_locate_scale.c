/* Point location at scale: the default search (cells dropped by their box
 * and slab filter before Newton) gives the reference scan's answer (every
 * candidate of the point's bin by in_cell, ascending) for 10^5 points in a
 * 21x11x11 grid twisted by 30 degrees and for points in periodic 2-D and
 * 3-D grids: inside cells, on shared faces, edges and nodes (ties: the
 * lowest cell index), off them by 4e-11 in xi (inside in_cell's 1e-10
 * tolerance) and outside, in the user's order and in three shuffled
 * orders, on one thread and on all, and for a prefix short enough to be
 * visited in the user's order (longer inputs are visited in Morton order).
 * Cells are compared exactly and local coordinates bit for bit:
 * both searches accept a cell by the same in_cell on the same corners, so
 * any difference in xi is a defect, not rounding. */
#include "../bench/twisted_grid.h"
#include "model_impl.h"
#include "test_util.h"
#ifdef _OPENMP
#include <omp.h>
#endif

enum { NTWIST = 100000, NPER = 20000 };

static void shuffle(size_t *perm, size_t n, unsigned long long *seed) {
  for (size_t i = 0; i < n; i++) perm[i] = i;
  for (size_t i = n - 1; i > 0; i--) {
    size_t j = (size_t)(t_rand(seed) * (double)(i + 1));
    size_t t = perm[i];
    perm[i] = perm[j];
    perm[j] = t;
  }
}

/* np points: 70% inside random cells, 15% on cell faces, edges and nodes
 * (each xi component 0, 1, -4e-11 or 1 + 4e-11 with probability 1/5 each), 15% uniform in the
 * grid's box widened by a tenth on each side (some outside every cell). c0/xi0: the cell and xi a
 * point was made from (-1 for the uniform ones). */
static void make_points(cgrid_grid g, size_t np, unsigned long long seed, double *x, int64_t *c0,
                        double *xi0) {
  int dim = g->dim, nc[3];
  size_t ncell = cgrid_grid_ncells(g, nc);
  double lo[3], hi[3];
  for (int a = 0; a < dim; a++) lo[a] = hi[a] = g->x[a];
  for (size_t n = 0; n < g->nnodes; n++)
    for (int a = 0; a < dim; a++) {
      lo[a] = fmin(lo[a], g->x[n * dim + a]);
      hi[a] = fmax(hi[a], g->x[n * dim + a]);
    }
  for (size_t p = 0; p < np; p++) {
    double u = t_rand(&seed);
    c0[p] = (int64_t)(t_rand(&seed) * (double)ncell);
    for (int a = 0; a < dim; a++) {
      /* on a face, or just off it within in_cell's 1e-10 tolerance in xi */
      static const double face[5] = {0.0, 1.0, -4e-11, 1 + 4e-11, -1};
      double v = t_rand(&seed), f = face[(int)(t_rand(&seed) * 5)];
      xi0[p * dim + a] = u < 0.7 ? v : u < 0.85 ? (f >= -1e-10 ? f : v) : 0;
    }
    if (u >= 0.85) {
      c0[p] = -1;
      for (int a = 0; a < dim; a++) {
        double w = hi[a] - lo[a];
        x[p * dim + a] = lo[a] - 0.1 * w + 1.2 * w * t_rand(&seed);
      }
    } else {
      T_OK(cgrid_grid_map(g, 1, c0 + p, xi0 + p * dim, x + p * dim));
    }
  }
}

static void check_grid(cgrid_grid g, size_t np, const char *what) {
  int dim = g->dim;
  double *x = malloc(np * dim * sizeof(double)), *xi0 = malloc(np * dim * sizeof(double));
  double *xr = malloc(np * dim * sizeof(double)), *xs = malloc(np * dim * sizeof(double));
  double *xis = malloc(np * dim * sizeof(double)), *xid = malloc(np * dim * sizeof(double));
  int64_t *c0 = malloc(np * sizeof(int64_t)), *cr = malloc(np * sizeof(int64_t));
  int64_t *cs = malloc(np * sizeof(int64_t)), *cd = malloc(np * sizeof(int64_t));
  size_t *perm = malloc(np * sizeof(size_t));
  T_CHECK(x && xi0 && xr && xs && xis && xid && c0 && cr && cs && cd && perm, "out of memory");
  make_points(g, np, 17, x, c0, xi0);
  cgrid_location_report rr, rd;
  T_OK(cgrid_locate_points_ref(g, np, x, cr, xr, &rr));

  /* the reference itself: interior points are found in their own cell at
   * their own xi (1e-9: Newton's answer, well inside its 1e-11 residual of
   * the diagonal for these cells), and ties went to a lower cell */
  size_t bad = 0, lower = 0, ties = 0;
  for (size_t p = 0; p < np; p++) {
    if (c0[p] < 0) continue;
    int interior = 1, tie = 0;
    for (int a = 0; a < dim; a++) {
      double v = xi0[p * dim + a];
      interior &= v > 0.01 && v < 0.99;
      tie |= v <= 0.0 || v >= 1.0;
    }
    if (interior) {
      int ok = cr[p] == c0[p];
      for (int a = 0; a < dim && ok; a++) ok = fabs(xr[p * dim + a] - xi0[p * dim + a]) < 1e-9;
      bad += !ok;
    }
    if (tie) {
      ties++;
      lower += cr[p] >= 0 && cr[p] < c0[p];
      bad += cr[p] < 0 || cr[p] > c0[p];
    }
  }
  T_CHECK(bad == 0, "%s: %zu points not in their own (or a lower, for ties) cell", what, bad);
  T_CHECK(lower > ties / 10, "%s: only %zu of %zu points on faces went to a lower cell", what,
          lower, ties);
  T_CHECK(rr.outside > np / 50 && rr.outside < np / 5, "%s: %zu of %zu points outside", what,
          rr.outside, np);

  unsigned long long seed = 99;
  for (int order = 0; order < 4; order++) {
    if (order == 0) {
      for (size_t i = 0; i < np; i++) perm[i] = i;
    } else {
      shuffle(perm, np, &seed);
    }
    for (size_t i = 0; i < np; i++) memcpy(xs + i * dim, x + perm[i] * dim, dim * sizeof(double));
    T_OK(cgrid_locate_points(g, np, xs, cs, xis, &rd));
    size_t dcell = 0, dxi = 0;
    for (size_t i = 0; i < np; i++) {
      size_t p = perm[i];
      dcell += cs[i] != cr[p];
      dxi += memcmp(xis + i * dim, xr + p * dim, dim * sizeof(double)) != 0;
    }
    T_CHECK(dcell == 0 && dxi == 0, "%s, order %d: %zu cells and %zu xi differ from the scan", what,
            order, dcell, dxi);
    T_CHECK(rd.inside == rr.inside && rd.on_face == rr.on_face && rd.outside == rr.outside,
            "%s, order %d: report %zu/%zu/%zu, scan %zu/%zu/%zu", what, order, rd.inside,
            rd.on_face, rd.outside, rr.inside, rr.on_face, rr.outside);
  }
  /* a prefix too short to be sorted for the visit (the user's order), and
   * the whole set on one thread: the same answers */
  size_t nsmall = np < 5000 ? np : 5000;
  T_OK(cgrid_locate_points(g, nsmall, x, cs, xis, &rd));
  T_CHECK(
      !memcmp(cs, cr, nsmall * sizeof(int64_t)) && !memcmp(xis, xr, nsmall * dim * sizeof(double)),
      "%s: %zu points in the user's order differ from the scan", what, nsmall);
#ifdef _OPENMP
  int nthreads = omp_get_max_threads();
  omp_set_num_threads(1);
  T_OK(cgrid_locate_points(g, np, x, cs, xis, &rd));
  omp_set_num_threads(nthreads);
  T_CHECK(!memcmp(cs, cr, np * sizeof(int64_t)) && !memcmp(xis, xr, np * dim * sizeof(double)),
          "%s: one thread differs from the scan", what);
#endif
  /* the public call is the default search */
  T_OK(cgrid_grid_locate(g, np, x, cd, xid));
  T_CHECK(!memcmp(cd, cr, np * sizeof(int64_t)) && !memcmp(xid, xr, np * dim * sizeof(double)),
          "%s: cgrid_grid_locate differs from the scan", what);
  free(x);
  free(xi0);
  free(xr);
  free(xs);
  free(xis);
  free(xid);
  free(c0);
  free(cr);
  free(cs);
  free(cd);
  free(perm);
}

int main(void) {
  cgrid_context ctx;
  T_OK(cgrid_context_create("ref", &ctx));
  cgrid_model m;
  T_OK(cgrid_model_create(ctx, &m));
  double c[3] = {0.3, -0.2, 0};
  cgrid_grid tw, ann, tube;
  T_OK(twisted_grid_create(m, "twisted", &tw));
  T_OK(cgrid_grid_create_annulus(m, "annulus", 24, 6, c, 0.5, 1.0, &ann));
  T_OK(cgrid_grid_create_tube(m, "tube", 16, 5, 6, c, 0.5, 1.0, 0.0, 1.0, &tube));
  T_OK(cgrid_grid_check_cells(tw));
  check_grid(tw, NTWIST, "twisted 21x11x11");
  check_grid(ann, NPER, "annulus 24x6");
  check_grid(tube, NPER, "tube 16x5x6");
  cgrid_model_destroy(&m);
  cgrid_context_destroy(&ctx);
  return t_finish("test_locate_scale");
}
