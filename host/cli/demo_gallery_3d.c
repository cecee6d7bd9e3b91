/* Gallery demos in 3-D: a NACA 0012 wing with a rib-and-spar structure of
 * its own (paper Figs. 15/16) and a manifold whose walls stay planar across
 * the depth (Fig. 17). No flow solver here: each design vector is a set
 * value of the kind the paper's optimizations reached, not an optimum. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "demo_gallery.h"

/* A 3-D picture by cli_plot_model into DIR/FILE when it can draw one; a
 * note when it cannot (the demo goes on). */
static int plot_3d(gal_out *o, cgrid_model m, const char *dir, const char *file,
                   const char *title) {
  char tmpl[] = "/tmp/cgrid-demo-XXXXXX", path[4096];
  int fd = mkstemp(tmpl);
  if (fd < 0) return CLI_OK;
  close(fd);
  cli_plot_opts po = {.title = title, .azimuth = -60, .elevation = 25};
  int rc = cli_plot_model(m, tmpl, &po);
  if (rc) {
    printf("note: no 3-D picture (%s not written): this build draws 2-D models only\n", file);
    unlink(tmpl);
    return CLI_OK;
  }
  const char *tmp;
  FILE *in = fopen(tmpl, "rb"), *out = NULL;
  if (!(rc = gal_extra(o, dir, file, path, sizeof path, &tmp)) && in && (out = fopen(tmp, "wb"))) {
    char buf[65536];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, in)) > 0)
      if (fwrite(buf, 1, n, out) != n) rc = CLI_FAIL;
  } else if (!rc)
    rc = CLI_FAIL;
  if (in) fclose(in);
  if (out && fclose(out)) rc = CLI_FAIL;
  unlink(tmpl);
  if (rc) fprintf(stderr, "cgrid demo: cannot write %s: %s\n", path, strerror(errno));
  return rc;
}

/* ---- wing --------------------------------------------------------------- */

enum { NS = 61, NZ = 11, NHALF = 30 }; /* section points (upper 0..30), sections */
static const double SPAN = 3.0;

/* The structure: ribs at every other section (columns at the skin's x
 * stations in 0.1..0.9) and two spars (x nearest 0.25 and 0.7) at every
 * section, each column at fractions 0.15..0.85 of the local thickness.
 * skin_at[q] is the upper-surface index of structure point q's column, sec[q]
 * its section. Returns the count (x NULL: count only). */
static size_t structure(const double *af, double *x, int *skin_at, int *sec) {
  int spar[2] = {0, 0};
  for (int p = 1; p < NHALF; p++)
    for (int s = 0; s < 2; s++)
      if (fabs(af[2 * p] - (s ? 0.7 : 0.25)) < fabs(af[2 * spar[s]] - (s ? 0.7 : 0.25)))
        spar[s] = p;
  size_t q = 0;
  for (int k = 0; k < NZ; k++)
    for (int p = 1; p < NHALF; p++) {
      int rib = k % 2 == 0 && af[2 * p] >= 0.1 && af[2 * p] <= 0.9;
      if (!rib && p != spar[0] && p != spar[1]) continue;
      for (int t = 0; t < 5; t++, q++) {
        if (!x) continue;
        double f = 0.15 + 0.175 * t, yu = af[2 * p + 1], yl = af[2 * (NS - 1 - p) + 1];
        x[3 * q] = af[2 * p];
        x[3 * q + 1] = yl + f * (yu - yl);
        x[3 * q + 2] = SPAN * k / (NZ - 1);
        skin_at[q] = p;
        sec[q] = k;
      }
    }
  return q;
}

int demo_wing(const char *device, const char *out) {
  int rc = CLI_OK;
  cgrid_context ctx = NULL;
  cgrid_model m = NULL;
  gal_out o = {0};
  double af[2 * NS], *skin = calloc(3 * NS * NZ, sizeof(double)), *st = NULL, *D = NULL;
  int *skin_at = NULL, *sec = NULL;
  TRY("airfoil", cgrid_naca4("0012", NS, af));
  size_t nst = structure(af, NULL, NULL, NULL);
  st = calloc(3 * nst, sizeof(double));
  skin_at = calloc(nst, sizeof(int));
  sec = calloc(nst, sizeof(int));
  if (!skin || !st || !skin_at || !sec) {
    rc = cli_fail("demo", "memory", CGRID_ERR_OUT_OF_MEMORY);
    goto done;
  }
  structure(af, st, skin_at, sec);
  for (int k = 0; k < NZ; k++)
    for (int p = 0; p < NS; p++) {
      double *x = skin + 3 * (p + NS * k);
      x[0] = af[2 * p], x[1] = af[2 * p + 1], x[2] = SPAN * k / (NZ - 1);
    }
  TRY("device", cgrid_context_create(device, &ctx));
  TRY("model", cgrid_model_create(ctx, &m));
  cgrid_geometry gs, gt;
  TRY("skin", cgrid_geometry_create(m, "skin", 3, NS * NZ, skin, 3 * NS * NZ, &gs));
  TRY("structure", cgrid_geometry_create(m, "structure", 3, nst, st, 3 * nst, &gt));
  /* 21x11x11 control grid, 6x6x2 design grid, root fixed, face smoothing
   * on the tip plane */
  int n[3] = {21, 11, 11};
  const double lo[3] = {-0.25, -0.3, 0}, hi[3] = {1.25, 0.3, SPAN}, up[3] = {0, 1, 0};
  const double s6[6] = {0, 0.2, 0.4, 0.6, 0.8, 1}, s2[2] = {0, 1};
  cgrid_grid g;
  TRY("grid", cgrid_grid_create_box(m, "wing_box", 3, n, lo, hi, NULL, &g));
  TRY("stations", cgrid_grid_set_axis_stations(g, 0, 6, s6));
  TRY("stations", cgrid_grid_set_axis_stations(g, 1, 6, s6));
  TRY("stations", cgrid_grid_set_axis_stations(g, 2, 2, s2));
  const cgrid_face design[3] = {CGRID_JMIN, CGRID_JMAX, CGRID_KMAX};
  for (int f = 0; f < 3; f++) {
    TRY("faces", cgrid_grid_set_face(g, design[f], CGRID_FACE_DESIGN));
    TRY("faces", cgrid_grid_set_direction(g, design[f], CGRID_DIR_VECTOR, up, NULL));
  }
  TRY("face smoothing", cgrid_grid_set_face_smoothing(g, CGRID_KMAX, 1));
  TRY("associate", cgrid_model_associate(m, g, gs, 1));
  TRY("associate", cgrid_model_associate(m, g, gt, 1));
  cgrid_solve_opts so;
  cgrid_solve_opts_default(&so);
  so.rtol = 1e-12;
  TRY("solver", cgrid_model_set_solve_opts(m, &so));
  TRY("build", cgrid_model_build(m));
  int ndv;
  TRY("design variables", cgrid_model_num_dvs(m, &ndv));
  /* camber: upper and lower tip lines lifted alike, aft-loaded (the paper's
   * optimum was aft-cambered), up to 0.06 */
  D = calloc(ndv, sizeof(double));
  for (int k = 0; k < ndv && D; k++) {
    cgrid_grid gk;
    double s[3];
    TRY("design variables", cgrid_model_dv_location(m, k, &gk, s));
    D[k] = 0.06 * sin(M_PI * s[0]) * (0.5 + s[0]) / 1.2;
  }
  TRY("deform", cgrid_model_deform(m, D, ndv));
  const double *xs, *xt;
  TRY("coordinates", cgrid_geometry_coords(gs, 1, &xs, NULL));
  TRY("coordinates", cgrid_geometry_coords(gt, 1, &xt, NULL));
  /* inside the skin: each structure point between the deformed upper and
   * lower skin points of its column (same x and z: the design moves y only) */
  double excursion = -INFINITY, xmove = 0;
  size_t outside = 0;
  for (size_t q = 0; q < nst; q++) {
    int p = skin_at[q], k = sec[q];
    double yu = xs[3 * (p + NS * k) + 1], yl = xs[3 * (NS - 1 - p + NS * k) + 1], y = xt[3 * q + 1];
    double e = fmax(y - yu, yl - y); /* > 0: outside */
    excursion = fmax(excursion, e);
    outside += e > 0;
    xmove = fmax(xmove, fabs(xt[3 * q] - st[3 * q]) + fabs(xt[3 * q + 2] - st[3 * q + 2]));
  }
  /* camber linear from root to tip: section k's change is s_k times the tip's */
  double lin = 0, tipmax = 0, rootmax = 0, camber[NZ];
  for (int k = 0; k < NZ; k++) {
    camber[k] = 0;
    for (int p = 0; p < NS; p++) {
      double d = xs[3 * (p + NS * k) + 1] - skin[3 * (p + NS * k) + 1];
      double dt = xs[3 * (p + NS * (NZ - 1)) + 1] - skin[3 * (p + NS * (NZ - 1)) + 1];
      lin = fmax(lin, fabs(d - (double)k / (NZ - 1) * dt));
      if (k == 0) rootmax = fmax(rootmax, fabs(d));
      if (k == NZ - 1) tipmax = fmax(tipmax, fabs(d));
    }
    /* mean camber change at mid-chord-ish: the largest of (du + dl) / 2 */
    for (int p = 1; p < NHALF; p++)
      camber[k] = fmax(camber[k], 0.5 * (xs[3 * (p + NS * k) + 1] - skin[3 * (p + NS * k) + 1] +
                                         xs[3 * (NS - 1 - p + NS * k) + 1] -
                                         skin[3 * (NS - 1 - p + NS * k) + 1]));
  }
  if ((rc = gal_begin(&o, "wing", out)) ||
      (rc = gal_points(&o, out, "wing_skin.pts", skin, NS * NZ, 3,
                       "cgrid demo wing: NACA 0012 skin, 11 sections over span 3")) ||
      (rc = gal_points(&o, out, "wing_structure.pts", st, nst, 3,
                       "cgrid demo wing: ribs and spars inside the skin")))
    goto done;
  char dvp[4096];
  const char *dvt;
  if ((rc = gal_extra(&o, out, "wing.dv", dvp, sizeof dvp, &dvt))) goto done;
  if (cli_write_dv(dvt, m, D, "cgrid demo wing: camber on the tip's upper and lower lines")) {
    fprintf(stderr, "cgrid demo: cannot write %s: %s\n", dvp, strerror(errno));
    rc = CLI_FAIL;
    goto done;
  }
  /* the section picture: root, mid-span and tip sections with the ribs */
  gal_curve c[6];
  static const double section_rgb[3][3] = {{0.85, 0.1, 0.1}, {0.1, 0.6, 0.2}, {0.15, 0.3, 0.9}};
  static size_t idx[3][NS], ribs[3][400];
  size_t nrib[3] = {0, 0, 0};
  for (int s = 0; s < 3; s++) {
    int k = s * (NZ - 1) / 2;
    for (int p = 0; p < NS; p++) idx[s][p] = p + (size_t)NS * k;
    for (size_t q = 0; q < nst && nrib[s] < 400; q++)
      if (sec[q] == k) ribs[s][nrib[s]++] = q;
    c[2 * s] = (gal_curve){.x0 = skin,
                           .x1 = xs,
                           .dim = 3,
                           .a = 0,
                           .b = 1,
                           .line = 1,
                           .n = NS,
                           .idx = idx[s],
                           .rgb = section_rgb[s]};
    c[2 * s + 1] =
        (gal_curve){.x0 = st, .x1 = xt, .dim = 3, .a = 0, .b = 1, .n = nrib[s], .idx = ribs[s]};
  }
  char title[200];
  snprintf(title, sizeof title,
           "cgrid demo wing: root, mid-span and tip sections; %zu structure points, %zu outside",
           nst, outside);
  if ((rc = gal_picture_curves(o.png_tmp, title,
                               "dashed: original; deformed skin at the root (red), mid-span "
                               "(green), tip (blue): camber grows linearly to the tip; dots: "
                               "ribs and spars",
                               6, c)))
    goto done;
  if ((rc = plot_3d(&o, m, out, "wing_3d.png", "cgrid demo wing"))) goto done;
  json_t *cam = json_array();
  for (int k = 0; k < NZ; k++) json_array_append_new(cam, json_real(camber[k]));
  json_t *j = json_pack(
      "{s:s,s:s,s:s,s:[i,i,i],s:[i,i,i],s:s,s:i,s:i,s:i,s:f,s:f,s:f,s:o,s:{s:i,s:i,s:f,s:b,s:f}}",
      "demo", "wing", "paper", "Figs. 15, 16", "device", cgrid_context_device_name(ctx), "grid", 21,
      11, 11, "design_grid", 6, 6, 2, "face_smoothing", "kmax (tip)", "design_variables", ndv,
      "skin_points", NS * NZ, "sections", NZ, "tip_max_change", tipmax, "root_max_change", rootmax,
      "camber_linearity_deviation", lin, "camber_by_section", cam, "structure", "points", (int)nst,
      "outside_skin", (int)outside, "largest_excursion", excursion, "inside_skin", outside == 0,
      "largest_x_z_move", xmove);
  rc = gal_finish(&o, j);
done:
  gal_end(&o);
  free(skin);
  free(st);
  free(D);
  free(skin_at);
  free(sec);
  cgrid_model_destroy(&m);
  cgrid_context_destroy(&ctx);
  return rc;
}

/* ---- manifold ----------------------------------------------------------- */

enum { WX = 41, WZ = 5, NBLK = 4, BLK = 32, NWALL = 7 };

/* The manifold's points: the lower (y = 0) and upper (y = 1) walls, WX x WZ
 * each over x 0..4, z 0..0.5, then the outlines of NBLK blocks between the
 * channels (x +-0.2 about 0.8 k, y 0.3..0.7) on the front and rear planes. */
static size_t manifold_points(double *x) {
  size_t q = 0;
  for (int w = 0; w < 2; w++)
    for (int k = 0; k < WZ; k++)
      for (int i = 0; i < WX; i++, q++) {
        x[3 * q] = 4.0 * i / (WX - 1);
        x[3 * q + 1] = w;
        x[3 * q + 2] = 0.5 * k / (WZ - 1);
      }
  for (int z = 0; z < 2; z++)
    for (int b = 0; b < NBLK; b++)
      for (int e = 0; e < BLK; e++, q++) {
        int side = e / 8;
        double t = (e % 8) / 8.0, cx = 0.8 * (b + 1);
        const double c[5][2] = {{-0.2, 0.3}, {0.2, 0.3}, {0.2, 0.7}, {-0.2, 0.7}, {-0.2, 0.3}};
        x[3 * q] = cx + c[side][0] + t * (c[side + 1][0] - c[side][0]);
        x[3 * q + 1] = c[side][1] + t * (c[side + 1][1] - c[side][1]);
        x[3 * q + 2] = 0.5 * z;
      }
  return q;
}

typedef struct {
  double planarity, wall_max, D[2 * NWALL];
  int ndv;
} manifold_result;

/* smoothing 1: the paper's set-up (front and rear faces smoothed, the rear
 * face's variables copied onto the front by linking); 0: the front and rear
 * faces bilinear from the design grid instead. */
static cgrid_status manifold(cgrid_context ctx, int smoothing, const double *x0, size_t np,
                             manifold_result *r, cgrid_model *keep) {
  cgrid_model m;
  cgrid_status st = cgrid_model_create(ctx, &m);
  if (st) return st;
  cgrid_geometry geom;
  cgrid_grid g;
  int n[3] = {41, 13, 5};
  const double lo[3] = {0, -0.1, 0}, hi[3] = {4, 1.1, 0.5}, up[3] = {0, 1, 0};
  double si[NWALL + 2];
  const double s2[2] = {0, 1};
  for (int a = 0; a < NWALL + 2; a++) si[a] = a / (NWALL + 1.0);
  st = cgrid_geometry_create(m, "manifold", 3, np, x0, 3 * np, &geom);
  if (!st) st = cgrid_grid_create_box(m, "box", 3, n, lo, hi, NULL, &g);
  if (!st) st = cgrid_grid_set_axis_stations(g, 0, NWALL + 2, si);
  if (!st) st = cgrid_grid_set_axis_stations(g, 1, 2, s2);
  if (!st) st = cgrid_grid_set_axis_stations(g, 2, 2, s2);
  const cgrid_face faces[4] = {CGRID_JMIN, CGRID_JMAX, CGRID_KMIN, CGRID_KMAX};
  for (int f = 0; f < 4 && !st; f++) {
    st = cgrid_grid_set_face(g, faces[f], CGRID_FACE_DESIGN);
    if (!st) st = cgrid_grid_set_direction(g, faces[f], CGRID_DIR_VECTOR, up, NULL);
    if (!st && f >= 2 && smoothing) st = cgrid_grid_set_face_smoothing(g, faces[f], 1);
  }
  /* seven variables per wall, each the front and rear design point alike */
  for (int w = 0; w < 2 && !st; w++)
    for (int a = 1; a <= NWALL && !st; a++) {
      char name[32], t0[48], t1[48];
      snprintf(name, sizeof name, "%s.%d", w ? "upper" : "lower", a);
      snprintf(t0, sizeof t0, "box.%s.%d.0", w ? "jmax" : "jmin", a);
      snprintf(t1, sizeof t1, "box.%s.%d.1", w ? "jmax" : "jmin", a);
      const char *t[2] = {t0, t1};
      st = cgrid_model_define_dv(m, name, 2, t, NULL);
    }
  if (!st) st = cgrid_model_associate(m, g, geom, 1);
  cgrid_solve_opts so;
  cgrid_solve_opts_default(&so);
  so.rtol = 1e-12;
  if (!st) st = cgrid_model_set_solve_opts(m, &so);
  if (!st) st = cgrid_model_build(m);
  if (!st) st = cgrid_model_num_dvs(m, &r->ndv);
  double D[2 * NWALL];
  /* the lower wall bulges up before the last channels, the upper wall down
   * after the first ones (a set value, not an optimum) */
  for (int a = 1; a <= NWALL; a++) {
    double s = a / (NWALL + 1.0);
    D[a - 1] = 0.15 * sin(M_PI * s) * (1.3 - s);
    D[NWALL + a - 1] = -0.15 * sin(M_PI * s) * (0.3 + s);
  }
  if (!st && r->ndv != 2 * NWALL) st = CGRID_ERR_INVALID_ARG;
  if (!st) st = cgrid_model_deform(m, D, 2 * NWALL);
  memcpy(r->D, D, sizeof D);
  const double *x1;
  if (!st) st = cgrid_geometry_coords(geom, 1, &x1, NULL);
  if (!st) {
    /* planar across the depth: at each x, the wall's points at every z
     * moved alike */
    r->planarity = r->wall_max = 0;
    for (int w = 0; w < 2; w++)
      for (int i = 0; i < WX; i++) {
        double lo_ = INFINITY, hi_ = -INFINITY;
        for (int k = 0; k < WZ; k++) {
          size_t q = i + WX * (k + WZ * w);
          double d = x1[3 * q + 1] - x0[3 * q + 1];
          lo_ = fmin(lo_, d), hi_ = fmax(hi_, d);
          r->wall_max = fmax(r->wall_max, fabs(d));
        }
        r->planarity = fmax(r->planarity, hi_ - lo_);
      }
  }
  return gal_keep(&m, keep, st);
}

int demo_manifold(const char *device, const char *out) {
  int rc = CLI_OK;
  cgrid_context ctx = NULL;
  cgrid_model m = NULL;
  gal_out o = {0};
  static double x0[3 * (2 * WX * WZ + 2 * NBLK * BLK)];
  size_t np = manifold_points(x0);
  TRY("device", cgrid_context_create(device, &ctx));
  manifold_result fixed, smooth;
  TRY("without face smoothing", manifold(ctx, 0, x0, np, &fixed, NULL));
  TRY("face smoothing", manifold(ctx, 1, x0, np, &smooth, &m));
  cgrid_geometry geom;
  const double *x1;
  TRY("geometry", cgrid_model_geometry_at(m, 0, &geom));
  TRY("coordinates", cgrid_geometry_coords(geom, 1, &x1, NULL));
  if ((rc = gal_begin(&o, "manifold", out)) ||
      (rc = gal_points(&o, out, "manifold.pts", x0, np, 3,
                       "cgrid demo manifold: lower and upper walls, channel blocks")))
    goto done;
  char dvp[4096];
  const char *dvt;
  if ((rc = gal_extra(&o, out, "manifold.dv", dvp, sizeof dvp, &dvt))) goto done;
  if (cli_write_dv(dvt, m, smooth.D, "cgrid demo manifold: the walls' design")) {
    fprintf(stderr, "cgrid demo: cannot write %s: %s\n", dvp, strerror(errno));
    rc = CLI_FAIL;
    goto done;
  }
  /* front view (z = 0): both walls and the blocks' outlines */
  static size_t wall[2][WX], blk[NBLK][BLK + 1];
  gal_curve c[2 + NBLK];
  for (int w = 0; w < 2; w++) {
    for (int i = 0; i < WX; i++) wall[w][i] = i + (size_t)WX * WZ * w;
    c[w] = (gal_curve){
        .x0 = x0, .x1 = x1, .dim = 3, .a = 0, .b = 1, .line = 1, .n = WX, .idx = wall[w]};
  }
  for (int b = 0; b < NBLK; b++) {
    for (int e = 0; e <= BLK; e++) blk[b][e] = 2 * WX * WZ + (size_t)BLK * b + e % BLK;
    c[2 + b] = (gal_curve){
        .x0 = x0, .x1 = x1, .dim = 3, .a = 0, .b = 1, .line = 1, .n = BLK + 1, .idx = blk[b]};
  }
  char title[200];
  snprintf(title, sizeof title,
           "cgrid demo manifold: front view; walls planar across the depth to %.1e",
           smooth.planarity);
  if ((rc = gal_picture_curves(o.png_tmp, title,
                               "dashed: original walls and channel blocks; red: deformed (7 + 7 "
                               "variables, front and rear faces smoothed)",
                               2 + NBLK, c)))
    goto done;
  if ((rc = plot_3d(&o, m, out, "manifold_3d.png", "cgrid demo manifold"))) goto done;
  json_t *j = json_pack(
      "{s:s,s:s,s:s,s:[i,i,i],s:i,s:s,s:f,s:f,s:b,s:{s:s,s:f}}", "demo", "manifold", "paper",
      "Fig. 17", "device", cgrid_context_device_name(ctx), "grid", 41, 13, 5, "design_variables",
      smooth.ndv, "set_up",
      "7 + 7 vertical variables on the lower and upper faces, each driving the front and rear "
      "design point; front and rear faces smoothed",
      "wall_max_move", smooth.wall_max, "planarity_deviation", smooth.planarity, "planar",
      smooth.planarity <= 1e-9 * smooth.wall_max, "without_face_smoothing", "set_up",
      "the same variables, front and rear faces bilinear from the design grid",
      "planarity_deviation", fixed.planarity);
  rc = gal_finish(&o, j);
done:
  gal_end(&o);
  cgrid_model_destroy(&m);
  cgrid_context_destroy(&ctx);
  return rc;
}
