/* Points sorted by cell (CGRID_SORT_POINTS=1) give the same bits as the
 * user's order (=0): deformation, JVP and VJP, on 2-D and 3-D grids with and
 * without a periodic axis (each interpolation kernel), points outside the
 * grid included; the output keeps the user's order. The automatic rule
 * sorts a shuffled cloud in a grid whose field outgrows a cache, and
 * neither the same cloud in lattice order nor any cloud in a small grid. */
#include "model_fixtures.h"
#include "model_impl.h"

typedef struct {
  double *x, *jv, *vjp;
  size_t n;
  int ndv, sorted;
} result;

enum { NPTS = 700 };

/* kind 0: 3-D box, 1: 3-D tube (periodic i), 2: 2-D box, 3: 2-D annulus */
static cgrid_model make(cgrid_context ctx, int kind, cgrid_geometry *geom) {
  cgrid_model m;
  cgrid_grid g;
  T_OK(cgrid_model_create(ctx, &m));
  int dim = kind < 2 ? 3 : 2;
  const double c[3] = {0, 0, 0}, lo[3] = {-1, -1, 0}, hi[3] = {1, 1, 1}, st[3] = {2.0, 1.0, 0.5};
  if (kind == 0) T_OK(cgrid_grid_create_box(m, "g", 3, (int[]){9, 7, 6}, lo, hi, st, &g));
  if (kind == 1) T_OK(cgrid_grid_create_tube(m, "g", 16, 5, 6, c, 0.5, 1.0, 0.0, 1.0, &g));
  if (kind == 2) T_OK(cgrid_grid_create_box(m, "g", 2, (int[]){11, 7}, lo, hi, st, &g));
  if (kind == 3) T_OK(cgrid_grid_create_annulus(m, "g", 24, 6, c, 0.5, 1.0, &g));
  T_OK(cgrid_grid_set_face_even(g, CGRID_JMAX, 4));
  if (dim == 3) T_OK(cgrid_grid_set_face_even(g, CGRID_KMIN, 3));
  static double x[3 * NPTS];
  unsigned long long seed = 11 + kind;
  for (int i = 0; i < dim * NPTS; i++) /* about a tenth outside the grid */
    x[i] = (i % dim == 2 ? -0.05 : -1.1) + (i % dim == 2 ? 1.1 : 2.2) * t_rand(&seed);
  T_OK(cgrid_geometry_create(m, "pts", dim, NPTS, x, (size_t)dim * NPTS, geom));
  T_OK(cgrid_model_associate(m, g, *geom, 1));
  T_OK(cgrid_model_build(m));
  return m;
}

static result run(cgrid_context ctx, int kind) {
  cgrid_geometry geom;
  cgrid_model m = make(ctx, kind, &geom);
  result r = {.n = (size_t)(kind < 2 ? 3 : 2) * NPTS, .sorted = m->assoc[0].ip.sorted};
  T_OK(cgrid_model_num_dvs(m, &r.ndv));
  r.x = calloc(r.n, sizeof(double));
  r.jv = calloc(r.n, sizeof(double));
  r.vjp = calloc(r.ndv, sizeof(double));
  double *D = calloc(r.ndv, sizeof(double)), *u = calloc(r.n, sizeof(double));
  unsigned long long seed = 5;
  for (int k = 0; k < r.ndv; k++) D[k] = 0.05 * (t_rand(&seed) - 0.5);
  for (size_t i = 0; i < r.n; i++) u[i] = t_rand(&seed) - 0.5;
  T_OK(cgrid_model_deform(m, D, r.ndv));
  const double *xd;
  T_OK(cgrid_geometry_coords(geom, 1, &xd, NULL));
  memcpy(r.x, xd, r.n * sizeof(double));
  T_OK(cgrid_model_jvp(m, geom, D, r.ndv, r.jv, r.n));
  const double *seeds[1] = {u};
  T_OK(cgrid_model_vjp(m, 1, &geom, seeds, r.vjp, r.ndv));
  /* points outside every cell keep their coordinates exactly */
  const double *x0;
  T_OK(cgrid_geometry_coords(geom, 0, &x0, NULL));
  size_t outside = 0, moved = 0;
  for (size_t p = 0; p < NPTS; p++) {
    int same = !memcmp(x0 + p * (r.n / NPTS), r.x + p * (r.n / NPTS), r.n / NPTS * sizeof(double));
    if (m->assoc[0].cell[p] < 0) {
      outside++;
      T_CHECK(same, "kind %d: point %zu outside the grid moved", kind, p);
    } else
      moved += !same;
  }
  T_CHECK(outside > 0 && moved > NPTS / 3, "kind %d: %zu outside, %zu moved: not a real case", kind,
          outside, moved);
  free(D);
  free(u);
  cgrid_model_destroy(&m);
  return r;
}

static cgrid_context context_sorting(const char *mode) {
  if (mode)
    setenv("CGRID_SORT_POINTS", mode, 1);
  else
    unsetenv("CGRID_SORT_POINTS");
  return t_context();
}

/* Whether the automatic rule sorts npts points of a n^3 unit box, in
 * lattice order or shuffled. */
static int auto_sorts(cgrid_context ctx, int n, int shuffled) {
  cgrid_model m;
  cgrid_grid g;
  T_OK(cgrid_model_create(ctx, &m));
  const double lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
  T_OK(cgrid_grid_create_box(m, "g", 3, (int[]){n, n, n}, lo, hi, NULL, &g));
  T_OK(cgrid_grid_set_face_even(g, CGRID_KMAX, 1));
  enum { S = 30 };
  static double x[3 * S * S * S];
  size_t np = 0;
  for (int k = 0; k < S; k++)
    for (int j = 0; j < S; j++)
      for (int i = 0; i < S; i++, np++) {
        x[3 * np] = (i + 0.5) / S;
        x[3 * np + 1] = (j + 0.5) / S;
        x[3 * np + 2] = (k + 0.5) / S;
      }
  unsigned long long seed = 9;
  for (size_t p = np - 1; shuffled && p > 0; p--) { /* Fisher-Yates */
    size_t q = (size_t)(t_rand(&seed) * (p + 1));
    double t[3];
    memcpy(t, x + 3 * p, sizeof t);
    memcpy(x + 3 * p, x + 3 * q, sizeof t);
    memcpy(x + 3 * q, t, sizeof t);
  }
  cgrid_geometry geom;
  T_OK(cgrid_geometry_create(m, "pts", 3, np, x, 3 * np, &geom));
  T_OK(cgrid_model_associate(m, g, geom, 1));
  T_OK(cgrid_model_build(m));
  int sorted = m->assoc[0].ip.sorted;
  cgrid_model_destroy(&m);
  return sorted;
}

int main(void) {
  cgrid_context user = context_sorting("0"), cells = context_sorting("1");
  static const char *const names[4] = {"3-D box", "3-D tube", "2-D box", "2-D annulus"};
  for (int kind = 0; kind < 4; kind++) {
    result a = run(user, kind), b = run(cells, kind);
    T_CHECK(!a.sorted && b.sorted, "%s: sorted flags %d/%d, expected 0/1", names[kind], a.sorted,
            b.sorted);
    int before = t_failures;
    T_CHECK(!memcmp(a.x, b.x, a.n * sizeof(double)), "%s: sorted deformation differs (%.3e)",
            names[kind], t_max_rel_diff(a.x, b.x, a.n));
    T_CHECK(!memcmp(a.jv, b.jv, a.n * sizeof(double)), "%s: sorted JVP differs (%.3e)", names[kind],
            t_max_rel_diff(a.jv, b.jv, a.n));
    T_CHECK(!memcmp(a.vjp, b.vjp, a.ndv * sizeof(double)), "%s: sorted VJP differs (%.3e)",
            names[kind], t_max_rel_diff(a.vjp, b.vjp, a.ndv));
    if (t_failures == before)
      printf("%s: %d DVs, sorted = user order, bit for bit\n", names[kind], a.ndv);
    result *rs[2] = {&a, &b};
    for (int i = 0; i < 2; i++) {
      free(rs[i]->x);
      free(rs[i]->jv);
      free(rs[i]->vjp);
    }
  }
  cgrid_context_destroy(&user);
  cgrid_context_destroy(&cells);

  cgrid_context aut = context_sorting(NULL);
  /* 61^3 nodes: a 5.4 MB field; 9^3: 17 KB */
  int big_lattice = auto_sorts(aut, 61, 0), big_shuffled = auto_sorts(aut, 61, 1),
      small_shuffled = auto_sorts(aut, 9, 1);
  T_CHECK(!big_lattice && big_shuffled && !small_shuffled,
          "automatic rule: 61^3 lattice order %d, 61^3 shuffled %d, 9^3 shuffled %d "
          "(expected 0 1 0)",
          big_lattice, big_shuffled, small_shuffled);
  cgrid_context_destroy(&aut);
  return t_finish("test_point_order");
}
