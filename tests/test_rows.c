/* Rows (docs/rows.md): a `copies:` row against the same row written as N
 * separate grids (with links for the shared variables), with row sharing
 * on and off; deformation, JVP and VJP agree to 1e-12 (relative to the
 * largest value), the row solves one table and the table cache holds one
 * entry for it. */
#include <dirent.h>
#include <stdint.h>
#include <sys/stat.h>
#include <unistd.h>

#include "model_impl.h" /* which associations took a copied location */
#include "test_util.h"

#define NB 6
#define TOL 1e-12
static char dir[256];

static const char *path_of(const char *name) {
  static char p[4][512];
  static int i;
  i = (i + 1) % 4;
  snprintf(p[i], sizeof p[i], "%s/%s", dir, name);
  return p[i];
}

static void write_file(const char *name, const char *text) {
  FILE *f = fopen(path_of(name), "w");
  if (!f || fputs(text, f) < 0 || fclose(f)) {
    fprintf(stderr, "cannot write %s\n", path_of(name));
    exit(1);
  }
}

/* the blade: a curved sheet of points inside the grid box */
#define NP 60
static void blade(double *x) {
  for (int p = 0; p < NP; p++) {
    double u = (p % 10) / 9.0, v = (p / 10) / 5.0;
    x[3 * p] = 1.1 + 0.8 * u;
    x[3 * p + 1] = 0.1 * sin(3.0 * u) - 0.05 + 0.02 * v;
    x[3 * p + 2] = 0.1 + 0.8 * v;
  }
}

static void rot_z(double deg, double *R) {
  double a = deg * M_PI / 180, c = cos(a), s = sin(a);
  double M[9] = {c, -s, 0, s, c, 0, 0, 0, 1};
  memcpy(R, M, sizeof M);
}

static void turn(const double *R, const double *x, double *y) {
  for (int r = 0; r < 3; r++) y[r] = R[3 * r] * x[0] + R[3 * r + 1] * x[1] + R[3 * r + 2] * x[2];
}

static const char *case_text(int shared) {
  static char t[4096];
  snprintf(t, sizeof t,
           "solver: {rtol: 1.0e-13}\n"
           "geometries:\n"
           "  - {name: blade, file: blade.dat, dim: 3}\n"
           "control_grids:\n"
           "  - name: row\n"
           "    dims: [9, 5, 6]\n"
           "    box: {lo: [1.0, -0.2, 0.0], hi: [2.0, 0.2, 1.0]}\n"
           "    weights: idw\n"
           "    stations: {i: [0.25, 0.5, 0.75], j: [0, 1], k: [0.3, 0.7]}\n"
           "    faces:\n"
           "      jmin: {type: design, direction: normal}\n"
           "      jmax: {type: design, direction: [0.3, 1, 0.2]}\n"
           "    copies: {count: %d, axis: [0, 0, 1], shared: %s, geometries: [blade]}\n",
           NB, shared ? "true" : "false");
  return t;
}

/* The same row by hand: N grids and geometries at 360 k / N about z. */
static cgrid_model separate(cgrid_context ctx, int shared, cgrid_geometry *geoms) {
  cgrid_model m;
  T_OK(cgrid_model_create(ctx, &m));
  T_OK(cgrid_model_set_table_cache(m, 0)); /* the solve counts are the build's */
  cgrid_solve_opts o;
  cgrid_solve_opts_default(&o);
  o.rtol = 1e-13;
  T_OK(cgrid_model_set_solve_opts(m, &o));
  const int n[3] = {9, 5, 6};
  double x0[NP * 3], *gx = malloc(9 * 5 * 6 * 3 * sizeof(double));
  blade(x0);
  const double si[3] = {0.25, 0.5, 0.75}, sj[2] = {0, 1}, sk[2] = {0.3, 0.7};
  cgrid_grid g[NB];
  for (int k = 0; k < NB; k++) {
    double R[9], y[NP * 3], v0[3] = {0.3, 1, 0.2}, v[3];
    rot_z(360.0 * k / NB, R);
    for (int p = 0; p < NP; p++) turn(R, x0 + 3 * p, y + 3 * p);
    for (int c = 0; c < 9 * 5 * 6; c++) {
      int i = c % 9, j = (c / 9) % 5, kk = c / 45;
      double a[3] = {1.0 + i / 8.0, -0.2 + 0.4 * j / 4.0, kk / 5.0};
      turn(R, a, gx + 3 * c);
    }
    char name[32];
    snprintf(name, sizeof name, "blade@%d", k);
    T_OK(cgrid_geometry_create(m, name, 3, NP, y, NP * 3, &geoms[k]));
    snprintf(name, sizeof name, "row@%d", k);
    T_OK(cgrid_grid_create_coords(m, name, 3, n, gx, 9 * 5 * 6 * 3, &g[k]));
    T_OK(cgrid_grid_set_weight(g[k], CGRID_WEIGHT_IDW));
    T_OK(cgrid_grid_set_axis_stations(g[k], 0, 3, si));
    T_OK(cgrid_grid_set_axis_stations(g[k], 1, 2, sj));
    T_OK(cgrid_grid_set_axis_stations(g[k], 2, 2, sk));
    T_OK(cgrid_grid_set_face(g[k], CGRID_JMIN, CGRID_FACE_DESIGN));
    T_OK(cgrid_grid_set_face(g[k], CGRID_JMAX, CGRID_FACE_DESIGN));
    turn(R, v0, v);
    T_OK(cgrid_grid_set_direction(g[k], CGRID_JMAX, CGRID_DIR_VECTOR, v, NULL));
    T_OK(cgrid_model_associate(m, g[k], geoms[k], 1));
  }
  free(gx);
  if (shared) { /* one variable per design point of row@0, linked to every copy */
    T_OK(cgrid_model_prepare(m));
    int ndv;
    T_OK(cgrid_model_num_dvs(m, &ndv));
    int ndp = ndv / NB;
    /* names of row@0's points: row@0.<face>.a.b -> row.<face>.a.b */
    char names[64][64];
    for (int p = 0; p < ndp; p++) {
      const char *nm;
      T_OK(cgrid_model_dv_name(m, p, &nm));
      snprintf(names[p], sizeof names[p], "%s", nm + strlen("row@0"));
    }
    cgrid_model_destroy(&m);
    T_CHECK(ndp <= 64, "%d design points", ndp);
    cgrid_model mm = separate(ctx, 0, geoms); /* rebuilt with the links */
    for (int p = 0; p < ndp; p++) {
      char dv[80], tg[NB][80];
      const char *tp[NB];
      snprintf(dv, sizeof dv, "row%s", names[p]);
      for (int k = 0; k < NB; k++) {
        snprintf(tg[k], sizeof tg[k], "row@%d%s", k, names[p]);
        tp[k] = tg[k];
      }
      T_OK(cgrid_model_define_dv(mm, dv, NB, tp, NULL));
    }
    return mm;
  }
  return m;
}

typedef struct {
  int ndv;
  double *x, *jv, *vj; /* NB*NP*3, NB*NP*3, ndv */
  double *pert;        /* the last grid's perturbation after the deformation */
  double *disp;        /* NB*NP*3: the deformed points less the given ones */
  int solved, shared;
  int took;            /* associations that took a source's point location */
} result;

/* deform, JVP of every blade and one VJP with every blade seeded */
static result run(cgrid_model m, cgrid_geometry *geoms) {
  result r;
  T_OK(cgrid_model_build(m));
  T_OK(cgrid_model_num_dvs(m, &r.ndv));
  T_OK(cgrid_model_table_counts(m, &r.solved, NULL, &r.shared));
  double *D = calloc(r.ndv, sizeof *D), *u[NB];
  r.x = calloc(NB * NP * 3, sizeof(double));
  r.jv = calloc(NB * NP * 3, sizeof(double));
  r.vj = calloc(r.ndv, sizeof(double));
  for (int k = 0; k < r.ndv; k++) D[k] = 0.01 * sin(1.0 + 0.7 * k);
  r.disp = calloc(NB * NP * 3, sizeof(double));
  r.took = 0;
  for (int i = 0; i < m->nassoc; i++) r.took += m->assoc[i].loc_src >= 0;
  T_OK(cgrid_model_deform(m, D, r.ndv));
  for (int b = 0; b < NB; b++) {
    const double *x, *x0;
    T_OK(cgrid_geometry_coords(geoms[b], 1, &x, NULL));
    T_OK(cgrid_geometry_coords(geoms[b], 0, &x0, NULL));
    memcpy(r.x + b * NP * 3, x, NP * 3 * sizeof(double));
    for (int q = 0; q < NP * 3; q++) r.disp[b * NP * 3 + q] = x[q] - x0[q];
  }
  cgrid_grid last;
  const double *f;
  char gname[32];
  snprintf(gname, sizeof gname, "row@%d", NB - 1);
  T_OK(cgrid_model_find_grid(m, gname, &last));
  T_OK(cgrid_grid_perturbation(last, &f));
  r.pert = malloc(9 * 5 * 6 * 3 * sizeof(double));
  memcpy(r.pert, f, 9 * 5 * 6 * 3 * sizeof(double));
  for (int k = 0; k < r.ndv; k++) D[k] = cos(0.3 * k);
  for (int b = 0; b < NB; b++) {
    T_OK(cgrid_model_jvp(m, geoms[b], D, r.ndv, r.jv + b * NP * 3, NP * 3));
    u[b] = malloc(NP * 3 * sizeof(double));
    for (int q = 0; q < NP * 3; q++) u[b][q] = sin(0.1 * q + b);
  }
  T_OK(cgrid_model_vjp(m, NB, geoms, (const double *const *)u, r.vj, r.ndv));
  for (int b = 0; b < NB; b++) free(u[b]);
  free(D);
  return r;
}

static void compare(const char *what, const result *a, const result *b) {
  T_CHECK(a->ndv == b->ndv, "%s: %d vs %d design variables", what, a->ndv, b->ndv);
  if (a->ndv != b->ndv) return;
  double dx = t_max_rel_diff(a->x, b->x, NB * NP * 3),
         dj = t_max_rel_diff(a->jv, b->jv, NB * NP * 3), dv = t_max_rel_diff(a->vj, b->vj, a->ndv);
  T_CHECK(dx <= TOL, "%s: deformed points differ by %.3e relative (tol %g)", what, dx, TOL);
  T_CHECK(dj <= TOL, "%s: JVPs differ by %.3e relative (tol %g)", what, dj, TOL);
  T_CHECK(dv <= TOL, "%s: VJPs differ by %.3e relative (tol %g)", what, dv, TOL);
  double dp = t_max_rel_diff(a->pert, b->pert, 9 * 5 * 6 * 3);
  T_CHECK(dp <= TOL, "%s: the last grid's perturbations differ by %.3e relative (tol %g)", what, dp,
          TOL);
}

static void release(result *r) {
  free(r->disp);
  free(r->x);
  free(r->jv);
  free(r->vj);
  free(r->pert);
}

static result from_case(int shared, int cache) {
  cgrid_case c;
  write_file("row.yaml", case_text(shared));
  T_OK(cgrid_case_load(path_of("row.yaml"), NULL, &c));
  cgrid_model m = cgrid_case_model(c);
  T_OK(cgrid_model_set_table_cache(m, cache));
  cgrid_geometry g[NB];
  for (int k = 0; k < NB; k++) {
    char name[32];
    snprintf(name, sizeof name, "blade@%d", k);
    T_OK(cgrid_model_find_geometry(m, name, &g[k]));
  }
  result r = run(m, g);
  cgrid_case_destroy(&c);
  return r;
}

static result from_api(cgrid_context ctx, int shared, int rows) {
  setenv("CGRID_ROWS", rows ? "1" : "0", 1);
  cgrid_geometry g[NB];
  cgrid_model m = separate(ctx, shared, g);
  result r = run(m, g);
  cgrid_model_destroy(&m);
  unsetenv("CGRID_ROWS");
  return r;
}

static int count_entries(const char *folder) {
  DIR *d = opendir(folder);
  int n = 0;
  struct dirent *e;
  while (d && (e = readdir(d)))
    if (strstr(e->d_name, ".tbl")) n++;
  if (d) closedir(d);
  return n;
}

/* Copies by the API (cgrid_grid_copy, cgrid_geometry_copy), copy `bump`'s
 * points moved off the rotation after copying (-1: none): every copy but
 * that one takes the lead's location, and each association's cells and
 * local coordinates are those a search of its own points gives. */
static void copies_locate(cgrid_context ctx, int bump) {
  cgrid_model m;
  T_OK(cgrid_model_create(ctx, &m));
  const int n[3] = {9, 5, 6};
  double x0[NP * 3], gx[9 * 5 * 6 * 3];
  blade(x0);
  for (int c = 0; c < 9 * 5 * 6; c++) {
    double a[3] = {1.0 + (c % 9) / 8.0, -0.2 + 0.4 * ((c / 9) % 5) / 4.0, (c / 45) / 5.0};
    memcpy(gx + 3 * c, a, sizeof a);
  }
  cgrid_grid g[NB];
  cgrid_geometry b[NB];
  T_OK(cgrid_grid_create_coords(m, "row@0", 3, n, gx, sizeof gx / sizeof gx[0], &g[0]));
  const double si[3] = {0.25, 0.5, 0.75}, sk[2] = {0.3, 0.7};
  T_OK(cgrid_grid_set_axis_stations(g[0], 0, 3, si));
  T_OK(cgrid_grid_set_axis_stations(g[0], 2, 2, sk));
  T_OK(cgrid_grid_set_face(g[0], CGRID_JMIN, CGRID_FACE_DESIGN));
  T_OK(cgrid_geometry_create(m, "blade@0", 3, NP, x0, NP * 3, &b[0]));
  T_OK(cgrid_model_associate(m, g[0], b[0], 1));
  const double z[3] = {0, 0, 0.25};
  for (int k = 1; k < NB; k++) {
    double R[9];
    char name[32];
    rot_z(360.0 * k / NB, R);
    snprintf(name, sizeof name, "row@%d", k);
    T_OK(cgrid_grid_copy(g[0], name, R, z, &g[k]));
    snprintf(name, sizeof name, "blade@%d", k);
    T_OK(cgrid_geometry_copy(b[0], name, R, z, &b[k]));
    T_OK(cgrid_model_associate(m, g[k], b[k], 1));
  }
  if (bump > 0) b[bump]->x0[3 * 7 + 2] += 1e-3; /* a per-blade change (internal) */
  T_OK(cgrid_model_prepare(m));
  for (int k = 0; k < NB; k++) {
    const cgrid_assoc *a = &m->assoc[k];
    int want = k == 0 || k == bump ? -1 : 0;
    T_CHECK(a->loc_src == want, "copy %d (bump %d): location taken from %d, expected %d", k, bump,
            a->loc_src, want);
    int64_t cell[NP];
    double xi[NP * 3];
    T_OK(cgrid_grid_locate(g[k], NP, b[k]->x0, cell, xi));
    double dx = 0;
    int same = 1;
    for (int p = 0; p < NP; p++) {
      same &= cell[p] == a->cell[p];
      for (int c = 0; c < 3; c++) dx = fmax(dx, fabs(xi[3 * p + c] - a->xi[3 * p + c]));
    }
    T_CHECK(same && dx <= 1e-12, "copy %d (bump %d): cells %s, local coordinates %.3e apart", k,
            bump, same ? "equal" : "differ", dx);
  }
  cgrid_model_destroy(&m);
}

/* The row moved as a whole, x -> M x + u (M a proper rotation about a
 * tilted axis): each copy's motion is conjugated, R M R^T and its shift,
 * so the moved row is the rigid motion of the row at M = I. `nb` grids,
 * node 157 (interior) moved by bump along x, the jmax direction's x by
 * dirt (boundary data alone); the deformation's
 * displacements turned back by M^T into back[nb*NP*3]. */
static cgrid_kernel_cache_stats moved_row(cgrid_context ctx, const double *M, const double *u,
                                          int nb, double bump, double dirt, double *back) {
  cgrid_model m;
  T_OK(cgrid_model_create(ctx, &m));
  T_OK(cgrid_model_set_table_cache(m, 1));
  cgrid_solve_opts o;
  cgrid_solve_opts_default(&o);
  o.rtol = 1e-13;
  T_OK(cgrid_model_set_solve_opts(m, &o));
  const int n[3] = {9, 5, 6};
  double x0[NP * 3], y[NP * 3], gx[9 * 5 * 6 * 3];
  blade(x0);
  for (int p = 0; p < NP; p++) {
    turn(M, x0 + 3 * p, y + 3 * p);
    for (int c = 0; c < 3; c++) y[3 * p + c] += u[c];
  }
  for (int c = 0; c < 9 * 5 * 6; c++) {
    double a[3] = {1.0 + (c % 9) / 8.0, -0.2 + 0.4 * ((c / 9) % 5) / 4.0, (c / 45) / 5.0};
    turn(M, a, gx + 3 * c);
    for (int d = 0; d < 3; d++) gx[3 * c + d] += u[d];
  }
  gx[3 * 157] += bump;
  cgrid_grid g[NB];
  cgrid_geometry b[NB];
  const double si[3] = {0.25, 0.5, 0.75}, sj[2] = {0, 1}, sk[2] = {0.3, 0.7}, v0[3] = {0.3, 1, 0.2};
  double v[3];
  T_OK(cgrid_grid_create_coords(m, "row@0", 3, n, gx, sizeof gx / sizeof gx[0], &g[0]));
  T_OK(cgrid_grid_set_weight(g[0], CGRID_WEIGHT_IDW));
  T_OK(cgrid_grid_set_axis_stations(g[0], 0, 3, si));
  T_OK(cgrid_grid_set_axis_stations(g[0], 1, 2, sj));
  T_OK(cgrid_grid_set_axis_stations(g[0], 2, 2, sk));
  T_OK(cgrid_grid_set_face(g[0], CGRID_JMIN, CGRID_FACE_DESIGN));
  T_OK(cgrid_grid_set_face(g[0], CGRID_JMAX, CGRID_FACE_DESIGN));
  const double vd[3] = {v0[0] + dirt, v0[1], v0[2]};
  turn(M, vd, v);
  T_OK(cgrid_grid_set_direction(g[0], CGRID_JMAX, CGRID_DIR_VECTOR, v, NULL));
  T_OK(cgrid_geometry_create(m, "blade@0", 3, NP, y, NP * 3, &b[0]));
  T_OK(cgrid_model_associate(m, g[0], b[0], 1));
  for (int k = 1; k < nb; k++) {
    double Z[9], R[9], t[3], MZ[9];
    rot_z(360.0 * k / NB, Z);
    for (int i = 0; i < 3; i++) /* R = M Z M^T, t = u - R u */
      for (int j = 0; j < 3; j++) {
        MZ[3 * i + j] = 0;
        for (int q = 0; q < 3; q++) MZ[3 * i + j] += M[3 * i + q] * Z[3 * q + j];
      }
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) {
        R[3 * i + j] = 0;
        for (int q = 0; q < 3; q++) R[3 * i + j] += MZ[3 * i + q] * M[3 * j + q];
      }
    turn(R, u, t);
    for (int c = 0; c < 3; c++) t[c] = u[c] - t[c];
    char name[32];
    snprintf(name, sizeof name, "row@%d", k);
    T_OK(cgrid_grid_copy(g[0], name, R, t, &g[k]));
    snprintf(name, sizeof name, "blade@%d", k);
    T_OK(cgrid_geometry_copy(b[0], name, R, t, &b[k]));
    T_OK(cgrid_model_associate(m, g[k], b[k], 1));
  }
  T_OK(cgrid_model_build(m));
  int ndv;
  T_OK(cgrid_model_num_dvs(m, &ndv));
  double *D = calloc(ndv, sizeof *D);
  for (int k = 0; k < ndv; k++) D[k] = 0.01 * sin(1.0 + 0.7 * k);
  T_OK(cgrid_model_deform(m, D, ndv));
  free(D);
  for (int k = 0; k < nb; k++) {
    const double *x, *xo;
    T_OK(cgrid_geometry_coords(b[k], 1, &x, NULL));
    T_OK(cgrid_geometry_coords(b[k], 0, &xo, NULL));
    for (int p = 0; p < NP; p++) {
      double d[3] = {x[3 * p] - xo[3 * p], x[3 * p + 1] - xo[3 * p + 1], x[3 * p + 2] - xo[3 * p + 2]};
      for (int r = 0; r < 3; r++) /* M^T d */
        back[(k * NP + p) * 3 + r] = M[r] * d[0] + M[3 + r] * d[1] + M[6 + r] * d[2];
    }
  }
  cgrid_kernel_cache_stats st;
  T_OK(cgrid_model_table_cache_stats(m, &st));
  cgrid_model_destroy(&m);
  return st;
}

/* The table cache keys a row on its grid in its own node frame: the row
 * moved rigidly as a whole, or one grid alone moved, loads the entry (and
 * deforms as the row at rest, turned); a real change of the grid misses. */
static void cache_motion(cgrid_context ctx, const char *cache) {
  char cmd[400];
  snprintf(cmd, sizeof cmd, "rm -rf %s/*.tbl", cache);
  if (system(cmd)) fprintf(stderr, "could not empty %s\n", cache);
  const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, z[3] = {0, 0, 0};
  double M[9], M2[9], u[3] = {3.5, -20.25, 7.0}, u2[3] = {-1, 2, 0.5};
  { /* 40 degrees about (1, 2, 2)/3, and 110 about (0, 1, 0) */
    const double a[3] = {1 / 3.0, 2 / 3.0, 2 / 3.0}, w = 40 * M_PI / 180, c = cos(w), s = sin(w);
    const double k = 1 - c;
    double R[9] = {c + a[0] * a[0] * k,        a[0] * a[1] * k - a[2] * s, a[0] * a[2] * k + a[1] * s,
                   a[1] * a[0] * k + a[2] * s, c + a[1] * a[1] * k,        a[1] * a[2] * k - a[0] * s,
                   a[2] * a[0] * k - a[1] * s, a[2] * a[1] * k + a[0] * s, c + a[2] * a[2] * k};
    memcpy(M, R, sizeof R);
    const double w2 = 110 * M_PI / 180;
    double R2[9] = {cos(w2), 0, sin(w2), 0, 1, 0, -sin(w2), 0, cos(w2)};
    memcpy(M2, R2, sizeof R2);
  }
  double *rest = malloc(NB * NP * 3 * sizeof(double)), *moved = malloc(NB * NP * 3 * sizeof(double));
  cgrid_kernel_cache_stats st = moved_row(ctx, I, z, NB, 0, 0, rest);
  T_CHECK(st.misses == 1 && st.written == 1 && st.hits == 0, "row at rest: misses %d written %d",
          st.misses, st.written);
  st = moved_row(ctx, M, u, NB, 0, 0, moved);
  T_CHECK(st.hits == 1 && st.misses == 0 && st.written == 0,
          "the row moved as a whole: hits %d misses %d written %d (expected a load)", st.hits,
          st.misses, st.written);
  double d = t_max_rel_diff(moved, rest, NB * NP * 3);
  T_CHECK(d <= 1e-12, "moved row's displacements turned back differ by %.3e relative", d);
  st = moved_row(ctx, M2, u2, 1, 0, 0, moved);
  T_CHECK(st.hits == 1 && st.misses == 0, "one grid moved alone: hits %d misses %d", st.hits,
          st.misses);
  d = t_max_rel_diff(moved, rest, NP * 3);
  T_CHECK(d <= 1e-12, "one moved grid's displacements turned back differ by %.3e relative", d);
  st = moved_row(ctx, M, u, NB, 1e-14, 0, moved); /* within 1e-12 of the grid: the same grid */
  T_CHECK(st.hits == 1, "a 1e-14 change: hits %d (expected a load)", st.hits);
  st = moved_row(ctx, M, u, NB, 0, 1e-9, moved); /* the boundary data alone */
  T_CHECK(st.hits == 0 && st.written == 1,
          "a 1e-9 change of a direction: hits %d written %d (expected a miss)", st.hits, st.written);
  st = moved_row(ctx, M, u, NB, 1e-9, 0, moved); /* a real change, beyond 1e-12 */
  T_CHECK(st.hits == 0 && st.written == 1, "a 1e-9 change: hits %d written %d (expected a miss)",
          st.hits, st.written);
  st = moved_row(ctx, I, z, NB, 1e-3, 0, moved);
  T_CHECK(st.hits == 0 && st.written == 1, "a 1e-3 change: hits %d written %d (expected a miss)",
          st.hits, st.written);
  free(rest);
  free(moved);
}

int main(void) {
  snprintf(dir, sizeof dir, "/tmp/cgrid_rows_%d", (int)getpid());
  mkdir(dir, 0755);
  double x[NP * 3];
  blade(x);
  char text[NP * 80] = "", line[80];
  for (int p = 0; p < NP; p++) {
    snprintf(line, sizeof line, "%.17g %.17g %.17g\n", x[3 * p], x[3 * p + 1], x[3 * p + 2]);
    strcat(text, line);
  }
  write_file("blade.dat", text);
  cgrid_context ctx = t_context();
  for (int shared = 1; shared >= 0; shared--) {
    result a = from_case(shared, 0), on = from_api(ctx, shared, 1), off = from_api(ctx, shared, 0);
    T_CHECK(a.solved == 1 && a.shared == NB - 1, "copies (shared %d): %d solves, %d shared tables",
            shared, a.solved, a.shared);
    T_CHECK(on.solved == 1 && on.shared == NB - 1,
            "separate grids, rows found (shared %d): %d solves, %d shared", shared, on.solved,
            on.shared);
    T_CHECK(off.solved == NB && off.shared == 0, "CGRID_ROWS=0 (shared %d): %d solves, %d shared",
            shared, off.solved, off.shared);
    compare(shared ? "copies vs separate grids, shared" : "copies vs separate grids, own", &a,
            &off);
    compare(shared ? "found row vs separate grids, shared" : "found row vs separate grids, own",
            &on, &off);
    release(&a);
    release(&on);
    release(&off);
  }
  /* copies take the lead's point location: the deformation of a search of
   * every copy's own points to 1e-13 of the displacement */
  {
    result took = from_case(1, 0);
    setenv("CGRID_LOCATE_COPIES", "0", 1);
    result own = from_case(1, 0);
    unsetenv("CGRID_LOCATE_COPIES");
    T_CHECK(took.took == NB - 1 && own.took == 0, "locations taken: %d and %d (expected %d, 0)",
            took.took, own.took, NB - 1);
    double d = t_max_rel_diff(took.disp, own.disp, NB * NP * 3);
    T_CHECK(d <= 1e-13, "taken vs searched location: displacements %.3e apart (relative)", d);
    release(&took);
    release(&own);
    result sep = from_api(ctx, 1, 1); /* grids and points of their own: each searched */
    T_CHECK(sep.took == 0, "separate grids: %d locations taken, expected 0", sep.took);
    release(&sep);
    copies_locate(ctx, -1);
    copies_locate(ctx, 2);
  }
  /* the table cache: the whole row is one entry */
  char cache[300];
  snprintf(cache, sizeof cache, "%s/cache", dir);
  mkdir(cache, 0755);
  setenv("CGRID_TABLE_CACHE_DIR", cache, 1);
  result c1 = from_case(1, 1);
  int entries = count_entries(cache);
  T_CHECK(entries == 1, "the row's table cache holds %d entries, expected 1", entries);
  release(&c1);
  cache_motion(ctx, cache);
  cgrid_context_destroy(&ctx);
  char cmd[400];
  snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
  if (system(cmd)) fprintf(stderr, "could not remove %s\n", dir);
  return t_failures ? 1 : 0;
}
