/* Table-free mode: deform, JVP, VJP and the Jacobian equal table mode to
 * 1e-8 on a 2-D case (fd weights, a Neumann face, fixed points) and a 3-D
 * case (two grids sharing a linked variable, an FFD lattice on the same
 * points); the VJP is bit-identical across runs and passes the dot-product
 * test; a memory cap makes AUTO pick table-free; on OpenCL the VJP matches
 * the reference path. */
#include "model_fixtures.h"

typedef struct {
  cgrid_model m;
  cgrid_geometry geom;
  cgrid_grid grid;
  size_t rows;
  int ndv;
} setup;

static setup make_2d(cgrid_context ctx, cgrid_table_mode mode, uint64_t cap) {
  setup s;
  s.m = fx_airfoil_grid(ctx, 41, 21, 8, &s.grid, &s.geom);
  T_OK(cgrid_grid_set_weight(s.grid, CGRID_WEIGHT_FD));
  T_OK(cgrid_grid_set_face(s.grid, CGRID_IMIN, CGRID_FACE_NEUMANN));
  int64_t held[3] = {0, 100, 200}; /* trailing edge and leading edge held */
  T_OK(cgrid_model_fix_points(s.m, s.geom, 3, held));
  T_OK(cgrid_model_set_table_mode(s.m, mode, cap));
  T_OK(cgrid_model_build(s.m));
  s.rows = 201 * 2;
  T_OK(cgrid_model_num_dvs(s.m, &s.ndv));
  return s;
}

static setup make_3d(cgrid_context ctx, cgrid_table_mode mode, uint64_t cap) {
  setup s;
  enum { NP = 300 };
  double x[3 * NP];
  fx_box_points(NP, x);
  T_OK(cgrid_model_create(ctx, &s.m));
  T_OK(cgrid_geometry_create(s.m, "pts", 3, NP, x, 3 * NP, &s.geom));
  int na[3] = {13, 11, 9}, nb[3] = {11, 9, 9};
  double loa[3] = {0, 0, 0}, hia[3] = {1, 1, 1}, lob[3] = {0.5, 0, 0}, hib[3] = {1.5, 1, 1};
  cgrid_grid B;
  T_OK(cgrid_grid_create_box(s.m, "A", 3, na, loa, hia, NULL, &s.grid));
  T_OK(cgrid_grid_create_box(s.m, "B", 3, nb, lob, hib, NULL, &B));
  const double s3[2] = {0.3, 0.7};
  for (int a = 0; a < 3; a++) {
    T_OK(cgrid_grid_set_axis_stations(s.grid, a, 2, s3));
    T_OK(cgrid_grid_set_axis_stations(B, a, 2, s3));
  }
  T_OK(cgrid_grid_set_face(s.grid, CGRID_JMAX, CGRID_FACE_DESIGN));
  T_OK(cgrid_grid_set_face(s.grid, CGRID_KMIN, CGRID_FACE_NEUMANN));
  T_OK(cgrid_grid_set_face(B, CGRID_IMAX, CGRID_FACE_DESIGN));
  T_OK(cgrid_grid_set_weight(B, CGRID_WEIGHT_IDW));
  T_OK(cgrid_model_associate(s.m, s.grid, s.geom, 1));
  T_OK(cgrid_model_associate(s.m, B, s.geom, 1));
  const char *t[2] = {"A.jmax.0.0", "B.imax.1.1"};
  double sc[2] = {1.0, -0.5};
  T_OK(cgrid_model_define_dv(s.m, "shared", 2, t, sc));
  int n[3] = {3, 3, 2};
  double o[3] = {0.2, 0.1, 0.0}, L[3] = {1.0, 0.8, 1.0}, rot[3] = {5, 10, 15};
  cgrid_ffd f;
  T_OK(cgrid_ffd_create(s.m, "lat", n, o, L, rot, &f));
  T_OK(cgrid_model_associate_ffd(s.m, f, s.geom));
  cgrid_solve_opts so;
  cgrid_solve_opts_default(&so);
  so.rtol = 1e-13;
  T_OK(cgrid_model_set_solve_opts(s.m, &so));
  T_OK(cgrid_model_set_table_mode(s.m, mode, cap));
  T_OK(cgrid_model_build(s.m));
  s.rows = NP * 3;
  T_OK(cgrid_model_num_dvs(s.m, &s.ndv));
  return s;
}

static double rel_diff(const double *a, const double *b, size_t n) {
  return t_max_rel_diff(a, b, n);
}

/* Deformed coordinates, JVP, VJP and Jacobian of s for fixed vectors. */
typedef struct {
  double *x, *jv, *g, *J;
} products;

static products run(setup *s) {
  products p;
  size_t nd = (size_t)s->ndv;
  double *D = malloc(nd * sizeof(double)), *v = malloc(nd * sizeof(double));
  double *u = malloc(s->rows * sizeof(double));
  unsigned long long seed = 99;
  for (size_t k = 0; k < nd; k++) {
    D[k] = 0.05 * (t_rand(&seed) - 0.5);
    v[k] = t_rand(&seed) - 0.5;
  }
  for (size_t r = 0; r < s->rows; r++) u[r] = t_rand(&seed) - 0.5;
  p.x = malloc(s->rows * sizeof(double));
  p.jv = malloc(s->rows * sizeof(double));
  p.g = malloc(nd * sizeof(double));
  p.J = malloc(s->rows * nd * sizeof(double));
  T_OK(cgrid_model_deform(s->m, D, nd));
  const double *x;
  T_OK(cgrid_geometry_coords(s->geom, 1, &x, NULL));
  memcpy(p.x, x, s->rows * sizeof(double));
  T_OK(cgrid_model_jvp(s->m, s->geom, v, nd, p.jv, s->rows));
  const double *seeds[1] = {u};
  T_OK(cgrid_model_vjp(s->m, 1, &s->geom, seeds, p.g, nd));
  T_OK(cgrid_model_jacobian(s->m, s->geom, p.J, s->rows * nd));
  /* dot-product test on these vectors */
  double lhs = fx_dot(u, p.jv, s->rows), rhs = fx_dot(p.g, v, nd), sc = 0;
  for (size_t r = 0; r < s->rows; r++) sc += fabs(u[r] * p.jv[r]);
  T_CHECK(fabs(lhs - rhs) <= 1e-10 * sc, "dot-product test: <u,Jv> %.15e, <J^T u,v> %.15e", lhs,
          rhs);
  double *g2 = malloc(nd * sizeof(double));
  T_OK(cgrid_model_vjp(s->m, 1, &s->geom, seeds, g2, nd));
  T_CHECK(!memcmp(g2, p.g, nd * sizeof(double)), "VJP differs between two runs");
  free(g2);
  free(D);
  free(v);
  free(u);
  return p;
}

static void free_products(products *p) {
  free(p->x);
  free(p->jv);
  free(p->g);
  free(p->J);
}

static void compare(const char *what, setup (*make)(cgrid_context, cgrid_table_mode, uint64_t),
                    cgrid_context ctx, cgrid_context ref) {
  setup st = make(ctx, CGRID_TABLE_ON, 0), sf = make(ctx, CGRID_TABLE_FREE, 0);
  int tf;
  T_OK(cgrid_grid_table_free(st.grid, &tf));
  T_CHECK(tf == 0, "%s: table mode runs table-free", what);
  T_OK(cgrid_grid_table_free(sf.grid, &tf));
  T_CHECK(tf == 1, "%s: table-free mode has a table", what);
  const double *T;
  T_FAILS(cgrid_grid_table(sf.grid, &T, NULL, NULL), CGRID_ERR_STATE, "table-free");
  products pt = run(&st), pf = run(&sf);
  const double *x0;
  T_OK(cgrid_geometry_coords(st.geom, 0, &x0, NULL));
  double *dx = malloc(st.rows * 2 * sizeof(double)), *dxf = dx + st.rows;
  for (size_t r = 0; r < st.rows; r++) {
    dx[r] = pt.x[r] - x0[r];
    dxf[r] = pf.x[r] - x0[r];
  }
  double e[4] = {rel_diff(dxf, dx, st.rows), rel_diff(pf.jv, pt.jv, st.rows),
                 rel_diff(pf.g, pt.g, (size_t)st.ndv),
                 rel_diff(pf.J, pt.J, st.rows * (size_t)st.ndv)};
  static const char *const names[4] = {"displacement", "JVP", "VJP", "Jacobian"};
  for (int k = 0; k < 4; k++)
    T_CHECK(e[k] <= 1e-8, "%s: table-free %s differs from table mode by %.3e", what, names[k],
            e[k]);
  printf("%s, %d DVs: table-free vs table: displacement %.2e, JVP %.2e, VJP %.2e, J %.2e\n", what,
         st.ndv, e[0], e[1], e[2], e[3]);
  /* AUTO under a 1 KiB cap: table-free, the same answers */
  setup sa = make(ctx, CGRID_TABLE_AUTO, 1024);
  T_OK(cgrid_grid_table_free(sa.grid, &tf));
  T_CHECK(tf == 1, "%s: a 1 KiB cap did not make AUTO table-free", what);
  products pa = run(&sa);
  T_CHECK(!memcmp(pa.g, pf.g, (size_t)st.ndv * sizeof(double)),
          "%s: AUTO table-free VJP differs from FREE", what);
  setup sd = make(ctx, CGRID_TABLE_AUTO, 0);
  T_OK(cgrid_grid_table_free(sd.grid, &tf));
  T_CHECK(tf == 0, "%s: a small table went table-free under the default cap", what);
  if (ref) { /* OpenCL against the reference path: the same sums, possibly other cycle counts */
    setup sr = make(ref, CGRID_TABLE_FREE, 0);
    products pr = run(&sr);
    double d = rel_diff(pf.g, pr.g, (size_t)st.ndv);
    T_CHECK(d <= 1e-9, "%s: table-free VJP, OpenCL vs reference: %.3e", what, d);
    printf("%s: table-free VJP OpenCL vs reference %.2e\n", what, d);
    free_products(&pr);
    cgrid_model_destroy(&sr.m);
  }
  free(dx);
  free_products(&pt);
  free_products(&pf);
  free_products(&pa);
  cgrid_model_destroy(&st.m);
  cgrid_model_destroy(&sf.m);
  cgrid_model_destroy(&sa.m);
  cgrid_model_destroy(&sd.m);
}

int main(void) {
  cgrid_context ctx = t_context(), ref = NULL;
  if (strcmp(cgrid_context_backend(ctx), "ref")) T_OK(cgrid_context_create("ref", &ref));
  compare("2-D airfoil 41x21", make_2d, ctx, ref);
  compare("3-D two grids + link + FFD", make_3d, ctx, ref);
  T_FAILS(cgrid_model_set_table_mode(NULL, CGRID_TABLE_FREE, 0), CGRID_ERR_INVALID_ARG, "NULL");
  cgrid_context_destroy(&ref);
  cgrid_context_destroy(&ctx);
  return t_finish("test_table_free");
}
