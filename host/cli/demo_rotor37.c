/* cgrid demo rotor37: NASA Rotor 37, 36 blades from the 13 measured
 * sections (data/rotor37geometry.dat) between hub and shroud
 * (data/rotor37hub-shroud.dat), one twisted control grid per blade along
 * its stagger, hub and shroud faces fixed, the design variables shared by
 * every blade on the pressure and suction sides: a row (docs/rows.md) of
 * one table solve and one interpolation launch. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli.h"
#include "demo_util.h"

#ifndef CGRID_DATA_DIR
#define CGRID_DATA_DIR "data"
#endif

#define NSEC 13
#define NJ 100             /* points per side of a section */
#define NLOOP (2 * NJ - 2) /* a section's closed loop */
#define NBLADE 36
#define GI 33 /* grid nodes: chordwise, across, spanwise */
#define GJ 9
#define GK 17

typedef struct {
  double z[NSEC][NJ], r[NSEC][NJ], t1[NSEC][NJ], t2[NSEC][NJ];
  int nh, ns;
  double zh[64], rh[64], zs[64], rs[64];
} r37_data;

/* CGRID_DATA_DIR, or $CGRID_DATA_DIR (an installed binary run elsewhere);
 * NULL with the message printed */
static FILE *open_data(const char *name, char *path, size_t cap) {
  const char *d = getenv("CGRID_DATA_DIR");
  snprintf(path, cap, "%s/%s", d && *d ? d : CGRID_DATA_DIR, name);
  FILE *f = fopen(path, "r");
  if (!f) fprintf(stderr, "cgrid demo: cannot open %s (set CGRID_DATA_DIR)\n", path);
  return f;
}

static int read_sections(r37_data *d) {
  char path[4096], line[512];
  FILE *f = open_data("rotor37geometry.dat", path, sizeof path);
  if (!f) return CLI_FAIL;
  int s = -1, j = 0, ok = 1;
  while (fgets(line, sizeof line, f)) {
    int jj;
    double z, r, a, b;
    if (strstr(line, "SURFACE NUMBER")) {
      s++;
      j = 0;
    } else if (s >= 0 && s < NSEC && sscanf(line, "%d %lf %lf %lf %lf", &jj, &z, &r, &a, &b) == 5) {
      if (j >= NJ || jj != j + 1) ok = 0;
      if (j < NJ) {
        d->z[s][j] = z;
        d->r[s][j] = r;
        d->t1[s][j] = a;
        d->t2[s][j] = b;
      }
      j++;
    }
  }
  fclose(f);
  if (!ok || s != NSEC - 1 || j != NJ) {
    fprintf(stderr, "cgrid demo: %s: expected %d sections of %d rows\n", path, NSEC, NJ);
    return CLI_USAGE;
  }
  return CLI_OK;
}

/* Table V: "Zhub", count, values; "Rhub", ...; "Zshroud"; "Rshroud" */
static int read_walls(r37_data *d) {
  char path[4096], word[64];
  FILE *f = open_data("rotor37hub-shroud.dat", path, sizeof path);
  if (!f) return CLI_FAIL;
  double *lists[4] = {d->zh, d->rh, d->zs, d->rs};
  int counts[4] = {0, 0, 0, 0}, which = -1, ok = 1;
  static const char *const names[4] = {"Zhub", "Rhub", "Zshroud", "Rshroud"};
  while (fscanf(f, "%63s", word) == 1) {
    int w = -1;
    for (int i = 0; i < 4; i++)
      if (!strcmp(word, names[i])) w = i;
    if (w >= 0) {
      int n;
      if (fscanf(f, "%d points", &n) != 1 || n < 2 || n > 64) ok = 0;
      for (int q = 0; ok && q < n; q++)
        if (fscanf(f, "%lf", &lists[w][q]) != 1) ok = 0;
      counts[w] = ok ? n : 0;
      which = w;
    }
  }
  fclose(f);
  d->nh = counts[0];
  d->ns = counts[2];
  if (!ok || which < 0 || counts[0] != counts[1] || counts[2] != counts[3] || !d->nh || !d->ns) {
    fprintf(stderr, "cgrid demo: %s: expected Zhub, Rhub, Zshroud, Rshroud lists\n", path);
    return CLI_USAGE;
  }
  return CLI_OK;
}

/* piecewise linear y(x) on increasing x, extended by the end slopes */
static double lerp(const double *x, const double *y, int n, double at) {
  int i = 0;
  while (i < n - 2 && at > x[i + 1]) i++;
  return y[i] + (y[i + 1] - y[i]) * (at - x[i]) / (x[i + 1] - x[i]);
}

/* Blade points: section s, loop point q (suction side J = 1..100, then
 * the other side back, J = 99..2), in x, y, z (cm); z is the axis. */
static void blade_points(const r37_data *d, double *x) {
  for (int s = 0; s < NSEC; s++)
    for (int q = 0; q < NLOOP; q++) {
      int j = q < NJ ? q : NLOOP - q;
      double th = q < NJ ? d->t1[s][j] : d->t2[s][j], r = d->r[s][j];
      double *p = x + 3 * (s * NLOOP + q);
      p[0] = r * cos(th);
      p[1] = r * sin(th);
      p[2] = d->z[s][j];
    }
}

static void blade_cells(int64_t *c) {
  for (int s = 0; s + 1 < NSEC; s++)
    for (int q = 0; q < NLOOP; q++) {
      int64_t a = s * NLOOP + q, b = s * NLOOP + (q + 1) % NLOOP, e = a + NLOOP, f = b + NLOOP;
      int64_t *t = c + 6 * (s * NLOOP + q);
      t[0] = a, t[1] = b, t[2] = f, t[3] = a, t[4] = f, t[5] = e;
    }
}

/* The control grid of blade 0: i along the chord (axial z, 0.3 cm beyond
 * the leading and trailing edges), j across the blade (0.09 rad about the
 * camber line theta_c(z) of the section at that span), k from 0.05 cm
 * under the hub to 0.05 cm over the shroud. */
static void blade_grid(const r37_data *d, double *gx) {
  double z0 = 1e30, z1 = -1e30;
  for (int s = 0; s < NSEC; s++) {
    z0 = fmin(z0, d->z[s][0]);
    z1 = fmax(z1, d->z[s][NJ - 1]);
  }
  z0 -= 0.3;
  z1 += 0.3;
  double cz[NSEC][NJ], ct[NSEC][NJ], frac[NSEC]; /* camber lines, span fraction */
  for (int s = 0; s < NSEC; s++) {
    for (int j = 0; j < NJ; j++) {
      cz[s][j] = d->z[s][j];
      ct[s][j] = 0.5 * (d->t1[s][j] + d->t2[s][j]);
    }
    double zm = d->z[s][NJ / 2], rh = lerp(d->zh, d->rh, d->nh, zm),
           rs = lerp(d->zs, d->rs, d->ns, zm);
    frac[s] = (d->r[s][NJ / 2] - rh) / (rs - rh);
  }
  for (int k = 0; k < GK; k++)
    for (int j = 0; j < GJ; j++)
      for (int i = 0; i < GI; i++) {
        double z = z0 + (z1 - z0) * i / (GI - 1), f = (double)k / (GK - 1);
        double rlo = lerp(d->zh, d->rh, d->nh, z) - 0.05, rhi = lerp(d->zs, d->rs, d->ns, z) + 0.05;
        double r = rlo + (rhi - rlo) * f;
        double fr = (r - lerp(d->zh, d->rh, d->nh, z)) /
                    (lerp(d->zs, d->rs, d->ns, z) - lerp(d->zh, d->rh, d->nh, z));
        int s = 0;
        while (s < NSEC - 2 && fr > frac[s + 1]) s++;
        double w = (fr - frac[s]) / (frac[s + 1] - frac[s]);
        w = w < 0 ? 0 : w > 1 ? 1 : w;
        double th = (1 - w) * lerp(cz[s], ct[s], NJ, z) + w * lerp(cz[s + 1], ct[s + 1], NJ, z);
        th += 0.09 * ((double)j / (GJ - 1) - 0.5);
        double *p = gx + 3 * (i + GI * (j + GJ * k));
        p[0] = r * cos(th);
        p[1] = r * sin(th);
        p[2] = z;
      }
}

static const char *const yaml_text =
    "# NASA Rotor 37, 36 blades: one twisted control grid per blade, one table\n"
    "# for the row (docs/rows.md). `cgrid demo rotor37 -o DIR` writes this file\n"
    "# with rotor37_blade.dat (blade points, cm) and rotor37_grid.x (the grid of\n"
    "# blade 0, Plot3D) into DIR; then: cgrid build DIR/rotor37.yaml\n"
    "geometries:\n"
    "  - {name: blade, file: rotor37_blade.dat, dim: 3}\n"
    "control_grids:\n"
    "  - name: passage\n"
    "    file: rotor37_grid.x             # 33 x 9 x 17: chord, across, span\n"
    "    stations: {i: [0.2, 0.4, 0.6, 0.8], k: [0.25, 0.5, 0.75]}\n"
    "    faces:                           # imin, imax, kmin (hub), kmax (shroud) fixed\n"
    "      jmin: {type: design, direction: normal}   # the blade's two sides\n"
    "      jmax: {type: design, direction: normal}\n"
    "    copies: {count: 36, axis: [0, 0, 1], shared: true, geometries: [blade]}\n";

/* The demo's files, declared in one output set before any work and
 * written to its temporaries: they appear together or not at all
 * (docs/output-safety.md). */
enum { R_BLADE, R_GRID, R_YAML, R_ROW_VTK, R_GRID_VTK, R_ROW_PNG, R_BLADE_PNG, R_JSON, R_NFILES };
static const char *const r_files[R_NFILES] = {
    "rotor37_blade.dat", "rotor37_grid.x",  "rotor37.yaml",      "rotor37_row.vtk",
    "rotor37_grid0.vtk", "rotor37_row.png", "rotor37_blade.png", "rotor37.json"};
typedef struct {
  cgrid_outset os;
  const char *tmp[R_NFILES];
} r37_out;

static int out_begin(r37_out *o, const char *dir) {
  char p[4200];
  int rc = cli_outset_new("demo", NULL, 0, &o->os);
  for (int f = 0; !rc && f < R_NFILES; f++) {
    snprintf(p, sizeof p, "%s/%s", dir, r_files[f]);
    cgrid_status st = cgrid_outset_add(o->os, p);
    rc = st ? cli_fail("demo", p, st) : cli_temp("demo", o->os, p, &o->tmp[f]);
  }
  return rc;
}

/* Closes f (if open) and reports a failed write of file `which`. */
static int out_close(FILE *f, int bad, const char *dir, int which) {
  int err = f ? 0 : errno;
  if (f && (ferror(f) | fclose(f))) bad = 1, err = errno;
  if (!f || bad) {
    fprintf(stderr, "cgrid demo: cannot write %s/%s: %s\n", dir, r_files[which],
            strerror(err ? err : EIO));
    return CLI_FAIL;
  }
  return CLI_OK;
}

static int write_inputs(const r37_out *o, const char *dir, const double *bx, const double *gx) {
  FILE *f = fopen(o->tmp[R_BLADE], "w");
  int bad = 0, rc;
  for (int q = 0; f && !bad && q < NSEC * NLOOP; q++)
    bad = fprintf(f, "%.17g %.17g %.17g\n", bx[3 * q], bx[3 * q + 1], bx[3 * q + 2]) < 0;
  if ((rc = out_close(f, bad, dir, R_BLADE))) return rc;
  f = fopen(o->tmp[R_GRID], "w");
  bad = f && fprintf(f, "%d %d %d\n", GI, GJ, GK) < 0;
  for (int c = 0; c < 3 && f && !bad; c++)
    for (int q = 0; q < GI * GJ * GK && !bad; q++) bad = fprintf(f, "%.17g\n", gx[3 * q + c]) < 0;
  if ((rc = out_close(f, bad, dir, R_GRID))) return rc;
  f = fopen(o->tmp[R_YAML], "w");
  return out_close(f, f && fputs(yaml_text, f) < 0, dir, R_YAML);
}

/* Largest |R_k^T u_k - u_0| component over blades and points, u the
 * displacements; *umax the largest |u_0|. */
static double blade_difference(cgrid_geometry *geom, size_t np, double *umax) {
  const double *a0, *a1;
  cgrid_geometry_coords(geom[0], 0, &a0, NULL);
  cgrid_geometry_coords(geom[0], 1, &a1, NULL);
  double d = 0;
  *umax = 0;
  for (size_t p = 0; p < np; p++) /* |u|, as the pictures' colour bars */
    *umax = fmax(*umax, hypot(hypot(a1[3 * p] - a0[3 * p], a1[3 * p + 1] - a0[3 * p + 1]),
                              a1[3 * p + 2] - a0[3 * p + 2]));
  for (int k = 1; k < NBLADE; k++) {
    const double *b0, *b1;
    cgrid_geometry_coords(geom[k], 0, &b0, NULL);
    cgrid_geometry_coords(geom[k], 1, &b1, NULL);
    double t = -2 * M_PI * k / NBLADE, c = cos(t), s = sin(t);
    for (size_t p = 0; p < np; p++) {
      double u[3] = {b1[3 * p] - b0[3 * p], b1[3 * p + 1] - b0[3 * p + 1],
                     b1[3 * p + 2] - b0[3 * p + 2]};
      double v[3] = {c * u[0] - s * u[1], s * u[0] + c * u[1], u[2]};
      for (int e = 0; e < 3; e++) d = fmax(d, fabs(v[e] - (a1[3 * p + e] - a0[3 * p + e])));
    }
  }
  return d;
}

/* The deformed row as one surface (VTK) and blade 0 with its grid: a
 * picture model each, drawn by cli_plot_model. */
static int write_pictures(cgrid_context ctx, cgrid_model m, cgrid_grid g0, cgrid_geometry *geom,
                          const int64_t *cells, size_t np, const r37_out *out) {
  int rc = CLI_OK;
  cgrid_model pm = NULL;
  double *all = NULL;
  int64_t *conn = NULL;
  const size_t nc = 2 * (NSEC - 1) * NLOOP;
  TRY("picture", cgrid_model_create(ctx, &pm));
  all = malloc(NBLADE * np * 3 * sizeof *all);
  conn = malloc(NBLADE * nc * 3 * sizeof *conn);
  if (!all || !conn) {
    fprintf(stderr, "cgrid demo: out of memory\n");
    rc = CLI_FAIL;
    goto done;
  }
  for (int k = 0; k < NBLADE; k++) {
    const double *x;
    cgrid_geometry_coords(geom[k], 1, &x, NULL);
    memcpy(all + k * np * 3, x, np * 3 * sizeof *all);
    for (size_t q = 0; q < 3 * nc; q++) conn[k * nc * 3 + q] = cells[q] + (int64_t)(k * np);
  }
  cgrid_geometry row;
  TRY("picture", cgrid_geometry_create(pm, "row", 3, NBLADE * np, all, NBLADE * np * 3, &row));
  TRY("picture", cgrid_geometry_set_cells(row, 3, NBLADE * nc, conn));
  TRY("writing rotor37_row.vtk", cgrid_write_vtk_geometry(row, 0, out->tmp[R_ROW_VTK]));
  TRY("writing rotor37_grid0.vtk", cgrid_write_vtk_grid(g0, out->tmp[R_GRID_VTK]));
  /* along the axis (z): azimuth 0, elevation 0 */
  cli_plot_opts o = {1200, 0, 0, "cgrid demo rotor37: the deformed row along the axis", 0, NULL};
  if (cli_plot_model(m, out->tmp[R_ROW_PNG], &o) != CLI_OK) rc = CLI_FAIL;
  o = (cli_plot_opts){1200, 30, 20, "cgrid demo rotor37: blade 0 and its control grid", 1, "@0"};
  if (!rc && cli_plot_model(m, out->tmp[R_BLADE_PNG], &o) != CLI_OK) rc = CLI_FAIL;
done:
  cgrid_model_destroy(&pm);
  free(all);
  free(conn);
  return rc;
}

int cli_demo_rotor37(const char *device, const char *out) {
  int rc = CLI_OK;
  cgrid_context ctx = NULL;
  cgrid_model m = NULL;
  r37_out o = {0};
  r37_data *d = calloc(1, sizeof *d);
  const size_t np = NSEC * NLOOP, nc = 2 * (NSEC - 1) * NLOOP;
  double *bx = malloc(np * 3 * sizeof *bx), *gx = malloc(GI * GJ * GK * 3 * sizeof *gx), *D = NULL;
  int64_t *cells = malloc(nc * 3 * sizeof *cells);
  if (!d || !bx || !gx || !cells) {
    fprintf(stderr, "cgrid demo: out of memory\n");
    rc = CLI_FAIL;
    goto done;
  }
  if ((rc = read_sections(d)) || (rc = read_walls(d))) goto done;
  blade_points(d, bx);
  blade_cells(cells);
  blade_grid(d, gx);
  if ((rc = out_begin(&o, out)) || (rc = write_inputs(&o, out, bx, gx))) goto done;
  double t0 = now();
  TRY("device", cgrid_context_create(device, &ctx));
  TRY("model", cgrid_model_create(ctx, &m));
  TRY("table cache", cgrid_model_set_table_cache(m, 0)); /* the solve count is the row's */
  cgrid_geometry geom[NBLADE];
  cgrid_grid grid[NBLADE];
  TRY("blade", cgrid_geometry_create(m, "blade@0", 3, np, bx, np * 3, &geom[0]));
  TRY("blade", cgrid_geometry_set_cells(geom[0], 3, nc, cells));
  const int n[3] = {GI, GJ, GK};
  TRY("control grid",
      cgrid_grid_create_coords(m, "passage@0", 3, n, gx, GI * GJ * GK * 3, &grid[0]));
  const double si[4] = {0.2, 0.4, 0.6, 0.8}, sk[3] = {0.25, 0.5, 0.75};
  TRY("stations", cgrid_grid_set_axis_stations(grid[0], 0, 4, si));
  TRY("stations", cgrid_grid_set_axis_stations(grid[0], 2, 3, sk));
  TRY("faces", cgrid_grid_set_face(grid[0], CGRID_JMIN, CGRID_FACE_DESIGN));
  TRY("faces", cgrid_grid_set_face(grid[0], CGRID_JMAX, CGRID_FACE_DESIGN));
  for (int k = 1; k < NBLADE; k++) { /* turned copies about z */
    double t = 2 * M_PI * k / NBLADE, c = cos(t), s = sin(t);
    const double R[9] = {c, -s, 0, s, c, 0, 0, 0, 1}, z[3] = {0, 0, 0};
    char name[32];
    snprintf(name, sizeof name, "blade@%d", k);
    TRY("blade copy", cgrid_geometry_copy(geom[0], name, R, z, &geom[k]));
    snprintf(name, sizeof name, "passage@%d", k);
    TRY("grid copy", cgrid_grid_copy(grid[0], name, R, z, &grid[k]));
  }
  for (int k = 0; k < NBLADE; k++) TRY("associate", cgrid_model_associate(m, grid[k], geom[k], 1));
  /* shared: passage.<face>.a.b drives point (a, b) of that face of every
   * blade (stations a along i, b along k; docs/numerics.md section 2) */
  for (int f = 0; f < 2; f++)
    for (int b = 0; b < 3; b++)
      for (int a = 0; a < 4; a++) {
        char dv[64], tg[NBLADE][64];
        const char *tp[NBLADE], *face = f ? "jmax" : "jmin";
        snprintf(dv, sizeof dv, "passage.%s.%d.%d", face, a, b);
        for (int k = 0; k < NBLADE; k++) {
          snprintf(tg[k], sizeof tg[k], "passage@%d.%s.%d.%d", k, face, a, b);
          tp[k] = tg[k];
        }
        TRY("design variables", cgrid_model_define_dv(m, dv, NBLADE, tp, NULL));
      }
  double t1 = now();
  TRY("build", cgrid_model_build(m));
  double t2 = now();
  int ndv, solved, shared;
  TRY("design variables", cgrid_model_num_dvs(m, &ndv));
  TRY("tables", cgrid_model_table_counts(m, &solved, NULL, &shared));
  D = calloc(ndv, sizeof *D);
  for (int k = 0; D && k < ndv; k++) { /* both sides out: a thicker blade mid-chord, mid-span */
    cgrid_grid g;
    double s[3];
    TRY("design variables", cgrid_model_dv_location(m, k, &g, s));
    D[k] = 0.08 * sin(M_PI * s[0]) * sin(M_PI * s[2]);
  }
  TRY("deform", cgrid_model_deform(m, D, ndv));
  double t3 = now();
  /* every blade's own points searched in its own grid (the build's copies
   * take blade 0's location by construction: this checks it) */
  size_t outside = 0;
  int64_t *cell = calloc(np ? np : 1, sizeof *cell);
  double *xi = calloc(np ? 3 * np : 1, sizeof *xi);
  cgrid_status sl = cell && xi ? CGRID_SUCCESS : CGRID_ERR_OUT_OF_MEMORY;
  for (int k = 0; k < NBLADE && !sl; k++) {
    const double *x0;
    sl = cgrid_geometry_coords(geom[k], 0, &x0, NULL);
    if (!sl) sl = cgrid_grid_locate(grid[k], np, x0, cell, xi);
    for (size_t p = 0; p < np && !sl; p++) outside += cell[p] < 0;
  }
  free(cell);
  free(xi);
  TRY("locating the blades", sl);
  double umax, diff = blade_difference(geom, np, &umax), rel = umax > 0 ? diff / umax : diff;
  if ((rc = write_pictures(ctx, m, grid[0], geom, cells, np, &o))) goto done;
  char json[1024];
  snprintf(json, sizeof json,
           "{\"demo\": \"rotor37\", \"device\": \"%s\", \"blades\": %d, \"points_per_blade\": %zu, "
           "\"grid_nodes_per_blade\": %d, \"design_variables\": %d, \"table_solves\": %d, "
           "\"tables_shared\": %d, \"context_s\": %.4f, \"build_s\": %.4f, \"deform_s\": %.5f, "
           "\"max_displacement_cm\": %.6g, \"max_blade_difference\": %.3e, "
           "\"points_outside\": %zu, \"all_inside\": %s}\n",
           cgrid_context_device_name(ctx), NBLADE, np, GI * GJ * GK, ndv, solved, shared, t1 - t0,
           t2 - t1, t3 - t2, umax, rel, outside, outside ? "false" : "true");
  FILE *f = fopen(o.tmp[R_JSON], "w");
  if ((rc = out_close(f, f && fputs(json, f) < 0, out, R_JSON))) goto done;
  printf("cgrid demo rotor37 (NASA Rotor 37, %d blades; a row: docs/rows.md)\n", NBLADE);
  printf(
      "  blades        %d x %zu points, %d sections hub to shroud; grids %dx%dx%d along the "
      "stagger\n",
      NBLADE, np, NSEC, GI, GJ, GK);
  printf("  design vars   %d, shared by every blade (pressure and suction sides)\n", ndv);
  printf("  tables        %d solved, %d shared; build %.3f s, deform %.4f s\n", solved, shared,
         t2 - t1, t3 - t2);
  printf("  blades agree  %.2e relative after turning back; %zu points outside their grid\n", rel,
         outside);
  if ((rc = cli_commit("demo", &o.os, 1))) goto done; /* lists the files */
  fputs(json, stdout);
done:
  cgrid_outset_destroy(&o.os); /* uncommitted: the temporaries go */
  cgrid_model_destroy(&m);
  cgrid_context_destroy(&ctx);
  free(d);
  free(bx);
  free(gx);
  free(D);
  free(cells);
  return rc;
}
