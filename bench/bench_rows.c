/* Rows (docs/rows.md): a 36-blade row of 33x9x17 grids, 2574 points a
 * blade, 24 shared design variables (the size of cgrid demo rotor37).
 * JSON lines, medians of $CGRID_BENCH_SAMPLES fresh builds, the cases taken
 * in turns (each sample of every case, then the next) so they share the load:
 *   build    one blade; the row (copies, one table); the row as 36
 *            independent grids with links (CGRID_ROWS=0); the point
 *            location (cgrid_model_prepare) is timed apart;
 *   deform   points/s of the row, of one grid holding the same points, of
 *            the 36 independent grids (taken in turns, medians); the same
 *            for a VJP with every geometry seeded;
 * $CGRID_BENCH_CPU_TIME=1 times the deformations and VJPs by the calling
 * thread's CPU time (with OMP_NUM_THREADS=1: the time not descheduled on a
 * loaded machine).
 * Usage: bench_rows [blades] (default 36); $CGRID_DEVICE picks the device. */
#include <math.h>

#include "bench_util.h"

#define GI 33
#define GJ 9
#define GK 17
#define NPB 2574 /* points a blade */

static int nblades = 36;

/* blade 0's grid: a box at radius 20..25 along y, twisted about the span */
static void grid_nodes(double *x) {
  for (int k = 0; k < GK; k++)
    for (int j = 0; j < GJ; j++)
      for (int i = 0; i < GI; i++) {
        double u = (double)i / (GI - 1) - 0.5, v = (double)j / (GJ - 1) - 0.5,
               w = (double)k / (GK - 1);
        double tw = 0.6 * (w - 0.5), cx = 4.6 * u, cy = 1.6 * v;
        double *p = x + 3 * (i + GI * (j + GJ * k));
        p[0] = cos(tw) * cx - sin(tw) * cy;
        p[1] = 20 + 5 * w;
        p[2] = sin(tw) * cx + cos(tw) * cy;
      }
}

/* points of the blade sheet inside that grid; off shifts them across (one
 * grid holding every blade's points) */
static void blade_points(double *x, double off) {
  for (int q = 0; q < NPB; q++) {
    double u = (q % 198) / 197.0 - 0.5, w = 0.02 + 0.96 * (q / 198) / 12.0;
    double tw = 0.6 * (w - 0.5), cx = 4.0 * u, cy = 0.2 * cos(3.1 * u) - 0.1 + off;
    x[3 * q] = cos(tw) * cx - sin(tw) * cy;
    x[3 * q + 1] = 20 + 5 * w;
    x[3 * q + 2] = sin(tw) * cx + cos(tw) * cy;
  }
}

static void rot_z(int k, int n, double *R) {
  double t = 2 * M_PI * k / n, c = cos(t), s = sin(t);
  const double M[9] = {c, -s, 0, s, c, 0, 0, 0, 1};
  memcpy(R, M, sizeof M);
}

static void check(cgrid_status st, const char *what) {
  if (st) {
    fprintf(stderr, "bench_rows: %s: %s\n", what, cgrid_last_error());
    exit(1);
  }
}

/* blades grids (as copies), each with its blade; one point set holding
 * every blade's points when merged; shared: links over the blades */
static cgrid_model make(cgrid_context ctx, int blades, int merged) {
  cgrid_model m;
  check(cgrid_model_create(ctx, &m), "model");
  check(cgrid_model_set_table_cache(m, 0), "cache");
  double *gx = malloc(GI * GJ * GK * 3 * sizeof *gx), *bx = malloc(NPB * 3 * sizeof *bx);
  grid_nodes(gx);
  const int n[3] = {GI, GJ, GK};
  const double si[4] = {0.2, 0.4, 0.6, 0.8}, sk[3] = {0.25, 0.5, 0.75}, z[3] = {0, 0, 0};
  cgrid_grid g0, g;
  cgrid_geometry b0, b;
  check(cgrid_grid_create_coords(m, "g@0", 3, n, gx, GI * GJ * GK * 3, &g0), "grid");
  check(cgrid_grid_set_axis_stations(g0, 0, 4, si), "stations");
  check(cgrid_grid_set_axis_stations(g0, 2, 3, sk), "stations");
  check(cgrid_grid_set_face(g0, CGRID_JMIN, CGRID_FACE_DESIGN), "face");
  check(cgrid_grid_set_face(g0, CGRID_JMAX, CGRID_FACE_DESIGN), "face");
  if (merged) { /* one grid, every blade's points (shifted across) */
    double *all = malloc((size_t)nblades * NPB * 3 * sizeof *all);
    for (int k = 0; k < nblades; k++) blade_points(all + (size_t)k * NPB * 3, 0.5 * k / nblades);
    check(cgrid_geometry_create(m, "b@0", 3, (size_t)nblades * NPB, all, (size_t)nblades * NPB * 3,
                                &b0),
          "points");
    free(all);
  } else {
    blade_points(bx, 0);
    check(cgrid_geometry_create(m, "b@0", 3, NPB, bx, NPB * 3, &b0), "points");
  }
  check(cgrid_model_associate(m, g0, b0, 1), "associate");
  for (int k = 1; k < blades; k++) {
    double R[9];
    char name[32];
    rot_z(k, blades, R);
    snprintf(name, sizeof name, "g@%d", k);
    check(cgrid_grid_copy(g0, name, R, z, &g), "grid copy");
    snprintf(name, sizeof name, "b@%d", k);
    check(cgrid_geometry_copy(b0, name, R, z, &b), "points copy");
    check(cgrid_model_associate(m, g, b, 1), "associate");
  }
  for (int f = 0; blades > 1 && f < 2; f++) /* shared variables */
    for (int bb = 0; bb < 3; bb++)
      for (int a = 0; a < 4; a++) {
        char dv[64], (*tg)[64] = malloc(blades * sizeof *tg);
        const char **tp = malloc(blades * sizeof *tp), *face = f ? "jmax" : "jmin";
        snprintf(dv, sizeof dv, "g.%s.%d.%d", face, a, bb);
        for (int k = 0; k < blades; k++) {
          snprintf(tg[k], sizeof tg[k], "g@%d.%s.%d.%d", k, face, a, bb);
          tp[k] = tg[k];
        }
        check(cgrid_model_define_dv(m, dv, blades, tp, NULL), "links");
        free(tg);
        free(tp);
      }
  free(gx);
  free(bx);
  return m;
}

typedef struct {
  double prepare, build, deform, vjp;
  int solved, ndv;
  size_t points;
  cgrid_model m; /* the last build, kept for the deformation timings */
} sample;

typedef struct {
  int blades, merged, rows;
} spec;

/* Fresh builds taken in turns across the cases (sample r of every case,
 * then r + 1), medians; each case keeps its last model. */
static void measure(cgrid_context ctx, const spec *sp, sample **c, int nc) {
  int ns = b_samples();
  double *tp = calloc((size_t)ns * nc, sizeof *tp), *tb = calloc((size_t)ns * nc, sizeof *tb);
  for (int r = 0; r < ns; r++)
    for (int i = 0; i < nc; i++) {
      setenv("CGRID_ROWS", sp[i].rows ? "1" : "0", 1);
      cgrid_model_destroy(&c[i]->m);
      c[i]->m = make(ctx, sp[i].blades, sp[i].merged);
      double t0 = b_now();
      check(cgrid_model_prepare(c[i]->m), "prepare");
      double t1 = b_now();
      check(cgrid_model_build(c[i]->m), "build");
      tp[(size_t)i * ns + r] = t1 - t0;
      tb[(size_t)i * ns + r] = b_now() - t1;
      unsetenv("CGRID_ROWS");
    }
  for (int i = 0; i < nc; i++) {
    check(cgrid_model_num_dvs(c[i]->m, &c[i]->ndv), "dvs");
    check(cgrid_model_table_counts(c[i]->m, &c[i]->solved, NULL, NULL), "counts");
    c[i]->prepare = b_median(tp + (size_t)i * ns, ns);
    c[i]->build = b_median(tb + (size_t)i * ns, ns);
    c[i]->points = (size_t)(sp[i].merged ? nblades : sp[i].blades) * NPB;
  }
  free(tp);
  free(tb);
}

/* The clock of the deformation timings: wall, or the thread's CPU time. */
static double t_now(void) {
  static int cpu = -1;
  if (cpu < 0) cpu = getenv("CGRID_BENCH_CPU_TIME") && atoi(getenv("CGRID_BENCH_CPU_TIME"));
  if (!cpu) return b_now();
  struct timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

/* One VJP of m with every geometry seeded by its original coordinates. */
static void vjp_all(cgrid_model m, int ndv) {
  int ng;
  check(cgrid_model_num_geometries(m, &ng), "geometries");
  cgrid_geometry *g = malloc(ng * sizeof *g);
  const double **u = malloc(ng * sizeof *u);
  double *out = malloc(ndv * sizeof *out);
  for (int i = 0; i < ng; i++) {
    check(cgrid_model_geometry_at(m, i, &g[i]), "geometry");
    check(cgrid_geometry_coords(g[i], 0, &u[i], NULL), "coords");
  }
  check(cgrid_model_vjp(m, ng, g, u, out, ndv), "vjp");
  free(g);
  free(u);
  free(out);
}

/* Deformation (and VJP) timings taken in turns, so that every case sees
 * the same load: 8 rounds per sample, the median per case. */
static void time_deforms(sample **c, int nc) {
  int nr = 8 * b_samples();
  double *t = calloc((size_t)nr * nc, sizeof *t), *tv = calloc((size_t)nr * nc, sizeof *tv);
  for (int i = 0; i < nc; i++) {
    double *D = calloc(c[i]->ndv, sizeof *D);
    for (int k = 0; k < c[i]->ndv; k++) D[k] = 0.01 * sin(1.0 + k);
    check(cgrid_model_deform(c[i]->m, D, c[i]->ndv), "deform"); /* warm */
    free(D);
  }
  for (int r = 0; r < nr; r++)
    for (int i = 0; i < nc; i++) {
      double *D = calloc(c[i]->ndv, sizeof *D);
      for (int k = 0; k < c[i]->ndv; k++) D[k] = 0.01 * sin(1.0 + k + r);
      double a = t_now();
      check(cgrid_model_deform(c[i]->m, D, c[i]->ndv), "deform");
      double b = t_now();
      vjp_all(c[i]->m, c[i]->ndv);
      t[(size_t)i * nr + r] = b - a;
      tv[(size_t)i * nr + r] = t_now() - b;
      free(D);
    }
  for (int i = 0; i < nc; i++) {
    c[i]->deform = b_median(t + (size_t)i * nr, nr);
    c[i]->vjp = b_median(tv + (size_t)i * nr, nr);
  }
  free(t);
  free(tv);
}

static void line(const char *what, const sample *s) {
  printf(
      "{\"bench\":\"rows\",\"case\":\"%s\",\"points\":%zu,\"table_solves\":%d,\"prepare_s\":%.5f,"
      "\"build_s\":%.5f,\"deform_s\":%.6f,\"points_per_s\":%.4g,\"vjp_s\":%.6f}\n",
      what, s->points, s->solved, s->prepare, s->build, s->deform, s->points / s->deform, s->vjp);
  fflush(stdout);
}

int main(int argc, char **argv) {
  if (argc > 1) nblades = atoi(argv[1]);
  if (nblades < 2) nblades = 36;
  cgrid_context ctx;
  check(cgrid_context_create(NULL, &ctx), "context");
  b_print_device(ctx);
  sample one = {0}, row = {0}, sep = {0}, merged = {0};
  sample *all[4] = {&one, &row, &sep, &merged};
  const spec sp[4] = {{1, 0, 1}, {nblades, 0, 1}, {nblades, 0, 0}, {1, 1, 1}};
  measure(ctx, sp, all, 4);
  time_deforms(all, 4);
  line("one blade", &one);
  line("row (copies)", &row);
  line("row as independent grids", &sep);
  line("one grid, same points", &merged);
  printf(
      "{\"bench\":\"rows\",\"blades\":%d,\"build_row_over_one\":%.3f,"
      "\"deform_rate_row_over_one_grid\":%.3f,\"vjp_rate_row_over_one_grid\":%.3f,"
      "\"build_speedup_over_independent\":%.2f,\"deform_speedup_over_independent\":%.2f}\n",
      nblades, row.build / one.build, (row.points / row.deform) / (merged.points / merged.deform),
      merged.vjp / row.vjp, sep.build / row.build, sep.deform / row.deform);
  for (int i = 0; i < 4; i++) cgrid_model_destroy(&all[i]->m);
  cgrid_context_destroy(&ctx);
  return 0;
}
