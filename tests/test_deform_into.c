/* cgrid_model_deform_into: the bits of cgrid_model_deform + coords, written
 * into caller memory, the model's last deformation left alone, and its
 * argument errors; on a 2-D grid with an unmoved geometry and on a 3-D row
 * of copies (one stacked interpolation, turned per copy), where a
 * non-finite result is found in the pass that writes it. */
#include <stdint.h>

#include "model_fixtures.h"

#define NB 4 /* blades of the row */

typedef struct {
  cgrid_model m;
  int ndv, ng;
  cgrid_geometry g[NB + 1];
  size_t n[NB + 1];
} fixture;

static void list(fixture *f) {
  T_OK(cgrid_model_num_dvs(f->m, &f->ndv));
  T_OK(cgrid_model_num_geometries(f->m, &f->ng));
  for (int i = 0; i < f->ng; i++) {
    cgrid_geometry_info info;
    T_OK(cgrid_model_geometry_at(f->m, i, &f->g[i]));
    T_OK(cgrid_geometry_get_info(f->g[i], &info));
    f->n[i] = info.npts * info.dim;
  }
}

/* the airfoil in the Fig. 3 box, a point cloud in it and points outside */
static fixture airfoil(cgrid_context ctx) {
  fixture f;
  cgrid_grid g;
  f.m = fx_airfoil(ctx, 6, &g, NULL);
  double cloud[2 * 300], far[4] = {5, 5, 6, 6};
  for (int p = 0; p < 300; p++) {
    cloud[2 * p] = -0.2 + 1.4 * p / 299.0;
    cloud[2 * p + 1] = 0.25 * sin(0.37 * p);
  }
  cgrid_geometry c, o;
  T_OK(cgrid_geometry_create(f.m, "cloud", 2, 300, cloud, 600, &c));
  T_OK(cgrid_model_associate(f.m, g, c, 1));
  T_OK(cgrid_geometry_create(f.m, "outside", 2, 2, far, 4, &o));
  T_OK(cgrid_model_build(f.m));
  list(&f);
  return f;
}

/* NB copies of a 9x5x6 grid turned about z, each with its blade of
 * points, the design variables shared over the copies (link scale s) */
static fixture row(cgrid_context ctx, double s) {
  fixture f;
  T_OK(cgrid_model_create(ctx, &f.m));
  T_OK(cgrid_model_set_table_cache(f.m, 0));
  const int n[3] = {9, 5, 6};
  double lo[3] = {-1, 4, 0}, hi[3] = {1, 5, 2}, x[3 * 120], z[3] = {0, 0, 0};
  for (int p = 0; p < 120; p++) {
    x[3 * p] = -0.9 + 1.8 * (p % 12) / 11.0;
    x[3 * p + 1] = 4.5 + 0.1 * sin(p);
    x[3 * p + 2] = 0.1 + 1.8 * (p / 12) / 9.0;
  }
  cgrid_grid g0, g;
  cgrid_geometry b0, b;
  T_OK(cgrid_grid_create_box(f.m, "g@0", 3, n, lo, hi, NULL, &g0));
  const double st[2] = {0.35, 0.65};
  T_OK(cgrid_grid_set_axis_stations(g0, 0, 2, st));
  T_OK(cgrid_grid_set_axis_stations(g0, 2, 2, st));
  T_OK(cgrid_grid_set_face(g0, CGRID_JMIN, CGRID_FACE_DESIGN));
  T_OK(cgrid_geometry_create(f.m, "b@0", 3, 120, x, 360, &b0));
  T_OK(cgrid_model_associate(f.m, g0, b0, 1));
  for (int k = 1; k < NB; k++) {
    double t = 2 * M_PI * k / NB, R[9] = {cos(t), -sin(t), 0, sin(t), cos(t), 0, 0, 0, 1};
    char name[16];
    snprintf(name, sizeof name, "g@%d", k);
    T_OK(cgrid_grid_copy(g0, name, R, z, &g));
    snprintf(name, sizeof name, "b@%d", k);
    T_OK(cgrid_geometry_copy(b0, name, R, z, &b));
    T_OK(cgrid_model_associate(f.m, g, b, 1));
  }
  for (int q = 0; q < 4; q++) { /* design point q of every copy: one variable */
    char names[NB][64], dv[64];
    const char *tg[NB];
    for (int k = 0; k < NB; k++) {
      snprintf(names[k], sizeof names[k], "g@%d.jmin.%d.%d", k, q / 2, q % 2);
      tg[k] = names[k];
    }
    snprintf(dv, sizeof dv, "g.jmin.%d", q);
    const double sc[NB] = {s, s, s, s};
    T_OK(cgrid_model_define_dv(f.m, dv, NB, tg, sc));
  }
  T_OK(cgrid_model_build(f.m));
  list(&f);
  return f;
}

static double *copy_of(const double *x, size_t n) {
  double *c = malloc((n ? n : 1) * sizeof *c);
  memcpy(c, x, n * sizeof *c);
  return c;
}

/* grid i's perturbation of the last deformation (*n values) */
static const double *perturbation(cgrid_model m, int i, size_t *n) {
  cgrid_grid g;
  cgrid_grid_info info;
  const double *p;
  T_OK(cgrid_model_grid_at(m, i, &g));
  T_OK(cgrid_grid_get_info(g, &info));
  T_OK(cgrid_grid_perturbation(g, &p));
  *n = info.nnodes * info.dim;
  return p;
}

static void check_model(const char *what, fixture *f) {
  double *D1 = calloc(f->ndv, sizeof(double)), *D2 = calloc(f->ndv, sizeof(double));
  for (int k = 0; k < f->ndv; k++) {
    D1[k] = 0.02 * sin(1.0 + k);
    D2[k] = 0.03 * cos(0.5 + 2 * k);
  }
  T_OK(cgrid_model_deform(f->m, D1, f->ndv));
  double *x1[NB + 1], *pert1[NB + 1], *out[NB + 1];
  int ngr;
  T_OK(cgrid_model_num_grids(f->m, &ngr));
  for (int i = 0; i < f->ng; i++) {
    const double *x;
    T_OK(cgrid_geometry_coords(f->g[i], 1, &x, NULL));
    x1[i] = copy_of(x, f->n[i]);
  }
  size_t np[NB + 1];
  for (int i = 0; i < ngr; i++) {
    const double *p = perturbation(f->m, i, &np[i]);
    pert1[i] = copy_of(p, np[i]);
  }
  T_OK(cgrid_model_deform(f->m, D1, f->ndv)); /* the fields on the device only, again */
  /* outputs at page-aligned and at odd addresses (a device reads into
   * the second kind, interpolates into the first where it can) */
  double *page = aligned_alloc(4096, 8192 * (NB + 1)), *odd = malloc(8 * 4096 * (NB + 1));
  for (int i = 0; i < f->ng; i++) {
    out[i] = i % 2 ? odd + 1 + 4096 * i : page + 1024 * i;
    T_CHECK(f->n[i] <= 1024, "%s: fixture too large", what);
    for (size_t q = 0; q < f->n[i]; q++) out[i][q] = NAN; /* every value written */
  }
  T_OK(cgrid_model_deform_into(f->m, D2, f->ndv, f->ng, f->g, out, f->n));
  /* the model's last deformation is still D1's */
  for (int i = 0; i < f->ng; i++) {
    const double *x;
    T_OK(cgrid_geometry_coords(f->g[i], 1, &x, NULL));
    T_CHECK(!memcmp(x, x1[i], f->n[i] * sizeof(double)),
            "%s: deform_into changed the last deformed coordinates of geometry %d", what, i);
  }
  for (int i = 0; i < ngr; i++) {
    T_CHECK(!memcmp(perturbation(f->m, i, &np[i]), pert1[i], np[i] * sizeof(double)),
            "%s: deform_into changed the perturbation of grid %d", what, i);
    free(pert1[i]);
  }
  /* the bits of deform(D2) */
  T_OK(cgrid_model_deform(f->m, D2, f->ndv));
  for (int i = 0; i < f->ng; i++) {
    const double *x;
    T_OK(cgrid_geometry_coords(f->g[i], 1, &x, NULL));
    T_CHECK(!memcmp(x, out[i], f->n[i] * sizeof(double)),
            "%s: geometry %d: deform_into differs from deform + coords", what, i);
    T_CHECK(memcmp(x, x1[i], f->n[i] * sizeof(double)) || i == f->ng - 1,
            "%s: geometry %d did not move (the test cannot tell)", what, i);
  }
  /* one geometry alone, after the deformation of another D */
  T_OK(cgrid_model_deform(f->m, D1, f->ndv));
  int last = f->ng - 1;
  memset(out[last], 0, f->n[last] * sizeof(double));
  T_OK(cgrid_model_deform_into(f->m, D2, f->ndv, 1, &f->g[last], &out[last], &f->n[last]));
  T_OK(cgrid_model_deform(f->m, D2, f->ndv));
  const double *xl;
  T_OK(cgrid_geometry_coords(f->g[last], 1, &xl, NULL));
  T_CHECK(!memcmp(xl, out[last], f->n[last] * sizeof(double)),
          "%s: one geometry alone differs", what);
  for (int i = 0; i < f->ng; i++) free(x1[i]);
  free(page);
  free(odd);
  free(D1);
  free(D2);
}

static void check_errors(fixture *f, cgrid_context ctx) {
  double *D = calloc(f->ndv, sizeof(double)), *out[NB + 1], *buf = malloc(8192 * sizeof(double));
  size_t n[NB + 1], at = 0;
  for (int i = 0; i < f->ng; i++) {
    out[i] = buf + at;
    n[i] = f->n[i];
    at += f->n[i];
  }
  cgrid_model m = f->m;
  T_FAILS(cgrid_model_deform_into(m, D, f->ndv, f->ng, NULL, out, n), CGRID_ERR_INVALID_ARG,
          "NULL");
  T_FAILS(cgrid_model_deform_into(m, D, f->ndv, f->ng, f->g, NULL, n), CGRID_ERR_INVALID_ARG,
          "NULL");
  T_FAILS(cgrid_model_deform_into(m, D, f->ndv, f->ng, f->g, out, NULL), CGRID_ERR_INVALID_ARG,
          "NULL");
  T_FAILS(cgrid_model_deform_into(m, D, f->ndv, -1, f->g, out, n), CGRID_ERR_INVALID_ARG,
          "ngeom -1");
  T_FAILS(cgrid_model_deform_into(m, D, f->ndv + 1, f->ng, f->g, out, n), CGRID_ERR_INVALID_ARG,
          "design variables");
  n[1]--;
  T_FAILS(cgrid_model_deform_into(m, D, f->ndv, f->ng, f->g, out, n), CGRID_ERR_INVALID_ARG,
          "out[1] has");
  n[1]++;
  double *keep = out[1];
  out[1] = NULL;
  T_FAILS(cgrid_model_deform_into(m, D, f->ndv, f->ng, f->g, out, n), CGRID_ERR_INVALID_ARG,
          "out[1] (geometry");
  out[1] = out[0] + 1; /* overlaps out[0] */
  T_FAILS(cgrid_model_deform_into(m, D, f->ndv, f->ng, f->g, out, n), CGRID_ERR_INVALID_ARG,
          "out[0] and out[1]");
  out[1] = keep;
  const double *lib;
  T_OK(cgrid_geometry_coords(f->g[1], 1, &lib, NULL));
  out[1] = (double *)lib; /* the model's own array */
  T_FAILS(cgrid_model_deform_into(m, D, f->ndv, f->ng, f->g, out, n), CGRID_ERR_INVALID_ARG,
          "deformed coordinates of geometry");
  T_OK(cgrid_geometry_coords(f->g[0], 0, &lib, NULL));
  out[1] = (double *)lib + 1;
  T_FAILS(cgrid_model_deform_into(m, D, f->ndv, f->ng, f->g, out, n), CGRID_ERR_INVALID_ARG,
          "original coordinates of geometry");
  out[1] = keep;
  T_FAILS(cgrid_model_deform_into(m, out[0], f->ndv, f->ng, f->g, out, n), CGRID_ERR_INVALID_ARG,
          "overlaps the design vector");
  cgrid_geometry twice[2] = {f->g[0], f->g[0]};
  size_t n2[2] = {n[0], n[0]};
  double *o2[2] = {out[0], out[1]};
  T_FAILS(cgrid_model_deform_into(m, D, f->ndv, 2, twice, o2, n2), CGRID_ERR_INVALID_ARG,
          "listed twice");
  cgrid_model other;
  cgrid_geometry og;
  other = fx_airfoil(ctx, 4, NULL, &og);
  T_FAILS(cgrid_model_deform_into(m, D, f->ndv, 1, &og, out, n), CGRID_ERR_INVALID_ARG,
          "another model");
  T_FAILS(cgrid_model_deform_into(other, D, 8, 1, &og, out, n), CGRID_ERR_STATE, "");
  cgrid_model_destroy(&other);
  D[0] = NAN;
  T_FAILS(cgrid_model_deform_into(m, D, f->ndv, f->ng, f->g, out, n), CGRID_ERR_NOT_FINITE,
          "design variable 0");
  D[0] = 0;
  T_OK(cgrid_model_deform_into(m, D, f->ndv, 0, NULL, NULL, NULL)); /* nothing asked */
  free(D);
  free(buf);
}

/* Design values that overflow (link scale 10): the row's pass finds the
 * first bad point of the first geometry listed, turned (copy 2) or not
 * (the lead). */
static void check_overflow(fixture *f) {
  double *D = malloc(f->ndv * sizeof(double)), *o = malloc(512 * sizeof(double));
  char m1[512];
  for (int k = 0; k < f->ndv; k++) D[k] = 1.7e308;
  T_FAILS(cgrid_model_deform(f->m, D, f->ndv), CGRID_ERR_NOT_FINITE, "of geometry 'b@0'");
  snprintf(m1, sizeof m1, "%s", cgrid_last_error());
  T_FAILS(cgrid_model_deform_into(f->m, D, f->ndv, 1, &f->g[0], &o, &f->n[0]),
          CGRID_ERR_NOT_FINITE, "of geometry 'b@0'");
  const char *p1 = strstr(m1, "moves"), *p2 = strstr(cgrid_last_error(), "moves");
  T_CHECK(p1 && p2 && !strcmp(p1, p2), "deform and deform_into report other points: %s / %s", m1,
          cgrid_last_error());
  T_FAILS(cgrid_model_deform_into(f->m, D, f->ndv, 1, &f->g[2], &o, &f->n[2]),
          CGRID_ERR_NOT_FINITE, "of geometry 'b@2'");
  free(D);
  free(o);
}

int main(void) {
  cgrid_context ctx = t_context();
  fixture a = airfoil(ctx), r = row(ctx, 1), big = row(ctx, 10);
  T_CHECK(a.ng == 3 && r.ng == NB, "fixtures: %d and %d geometries", a.ng, r.ng);
  check_model("airfoil", &a);
  check_model("row", &r);
  check_errors(&a, ctx);
  check_overflow(&big);
  cgrid_model_destroy(&big.m);
  cgrid_model_destroy(&a.m);
  cgrid_model_destroy(&r.m);
  cgrid_context_destroy(&ctx);
  return t_failures ? 1 : 0;
}
