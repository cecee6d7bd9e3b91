/* Gallery demos in 2-D: NACA 0012 fitted to RAE 2822 (paper Fig. 10), the
 * inverse design of a lower surface with the upper surface held by the cost
 * function (Fig. 4) or by internal boundary conditions (Fig. 5), and
 * blocking with its remedy (Fig. 6a and section II). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "demo_gallery.h"

/* A box grid [lo,hi] of ni x nj nodes, nvar vertical design variables
 * evenly on jmin and on jmax (ends held by the fixed imin, imax). */
static cgrid_status vertical_box(cgrid_model m, const char *name, int ni, int nj, const double *lo,
                                 const double *hi, int nlo, int nhi, cgrid_grid *g) {
  int n[2] = {ni, nj};
  const double up[3] = {0, 1, 0};
  cgrid_status st = cgrid_grid_create_box(m, name, 2, n, lo, hi, NULL, g);
  if (!st && nlo) st = cgrid_grid_set_face_even(*g, CGRID_JMIN, nlo);
  if (!st && nhi) st = cgrid_grid_set_face_even(*g, CGRID_JMAX, nhi);
  if (!st && nlo) st = cgrid_grid_set_direction(*g, CGRID_JMIN, CGRID_DIR_VECTOR, up, NULL);
  if (!st && nhi) st = cgrid_grid_set_direction(*g, CGRID_JMAX, CGRID_DIR_VECTOR, up, NULL);
  return st;
}

static cgrid_status tight_solve(cgrid_model m) {
  cgrid_solve_opts o;
  cgrid_solve_opts_default(&o);
  o.rtol = 1e-11;
  return cgrid_model_set_solve_opts(m, &o);
}

/* Largest distance a point in [p0, p1) moved in the last deform. */
static double moved(cgrid_geometry geom, size_t p0, size_t p1) {
  const double *x0, *x1;
  if (cgrid_geometry_coords(geom, 0, &x0, NULL) || cgrid_geometry_coords(geom, 1, &x1, NULL))
    return NAN;
  double d = 0;
  for (size_t p = p0; p < p1; p++)
    d = fmax(d, hypot(x1[2 * p] - x0[2 * p], x1[2 * p + 1] - x0[2 * p + 1]));
  return d;
}

static json_t *fit_json(const cgrid_fit_info *fi) {
  return json_pack("{s:f,s:f,s:f,s:i,s:i,s:f}", "rms_before", fi->rms0, "rms_after", fi->rms,
                   "reduction", fi->rms > 0 ? fi->rms0 / fi->rms : INFINITY, "rank", fi->rank,
                   "kept", fi->kept, "max_abs_d", fi->max_abs_d);
}

/* ---- rae2822: NACA 0012 fitted to RAE 2822, 23 + 23 variables ---------- */

int demo_rae2822(const char *device, const char *out) {
  int rc = CLI_OK;
  cgrid_context ctx = NULL;
  cgrid_model m = NULL;
  gal_out o = {0};
  double *af = NULL, *rae = NULL, *D = NULL;
  size_t naf, nrae;
  if ((rc = gal_parse_points(gal_naca0012_dat, &af, &naf)) ||
      (rc = gal_parse_points(gal_rae2822_dat, &rae, &nrae)))
    goto done;
  TRY("device", cgrid_context_create(device, &ctx));
  TRY("model", cgrid_model_create(ctx, &m));
  cgrid_geometry geom;
  TRY("geometry", cgrid_geometry_create(m, "naca0012", 2, naf, af, 2 * naf, &geom));
  cgrid_grid g;
  /* a grid hugging the airfoil: 23 stations 0.05 apart over the chord */
  const double lo[2] = {-0.1, -0.1}, hi[2] = {1.1, 0.1};
  TRY("control grid", vertical_box(m, "box", 81, 21, lo, hi, 23, 23, &g));
  TRY("associate", cgrid_model_associate(m, g, geom, 1));
  TRY("solver", tight_solve(m));
  TRY("build", cgrid_model_build(m));
  int ndv;
  TRY("design variables", cgrid_model_num_dvs(m, &ndv));
  D = calloc(ndv, sizeof(double));
  cgrid_fit_opts fo;
  cgrid_fit_opts_default(&fo);
  fo.curve = 1; /* 160 points against 129: distance to the target curve */
  cgrid_fit_info fi;
  TRY("fit", cgrid_model_fit(m, geom, rae, 2 * nrae, &fo, D, ndv, &fi));
  TRY("deform", cgrid_model_deform(m, D, ndv));
  char dvp[4096];
  const char *dvt;
  if ((rc = gal_begin(&o, "rae2822", out)) ||
      (rc = gal_extra(&o, out, "rae2822.dv", dvp, sizeof dvp, &dvt)))
    goto done;
  if (cli_write_dv(dvt, m, D, "cgrid demo rae2822: NACA 0012 fitted to RAE 2822")) {
    fprintf(stderr, "cgrid demo: cannot write %s: %s\n", dvp, strerror(errno));
    rc = CLI_FAIL;
    goto done;
  }
  if ((rc = cli_picture_2d(o.png_tmp, g, geom,
                           "cgrid demo rae2822: NACA 0012 fitted to RAE 2822, 23+23 variables")))
    goto done;
  json_t *j = json_pack("{s:s,s:s,s:s,s:i,s:i,s:[i,i],s:i}", "demo", "rae2822", "paper", "Fig. 10",
                        "device", cgrid_context_device_name(ctx), "points", (int)naf,
                        "target_points", (int)nrae, "grid", 81, 21, "design_variables", ndv);
  json_object_set_new(j, "fit", fit_json(&fi));
  json_object_set_new(j, "iterations", json_integer(fi.iterations));
  rc = gal_finish(&o, j);
done:
  gal_end(&o);
  free(af);
  free(rae);
  free(D);
  cgrid_model_destroy(&m);
  cgrid_context_destroy(&ctx);
  return rc;
}

/* ---- fig4 / fig5: inverse design of the lower surface ------------------- */

enum { NAF = 201, NUP = 101 }; /* points 0..100: trailing edge, upper surface, leading edge */

/* The target: the lower surface (points 101..199) moved by six sine modes
 * of fixed random amplitudes plus a little white noise (fixed seed). */
static void lower_target(const double *af, double *target) {
  memcpy(target, af, 2 * NAF * sizeof(double));
  unsigned long long s = 4;
#define GAL_RAND() ((s = s * 6364136223846793005ULL + 1442695040888963407ULL) >> 11) * 0x1p-53
  double amp[6];
  for (int k = 0; k < 6; k++) amp[k] = 0.004 * (GAL_RAND() - 0.5) / (k + 1);
  for (int p = NUP; p < NAF - 1; p++) {
    double dy = 0.0002 * (GAL_RAND() - 0.5);
    for (int k = 0; k < 6; k++) dy += amp[k] * sin((k + 1) * M_PI * af[2 * p]);
    target[2 * p + 1] += dy;
  }
#undef GAL_RAND
}

typedef struct {
  double rms0, rms, held_moved;
  cgrid_fit_info fi;
} lower_result;

/* One inverse design on a 201x81 grid of half-height h, 32 + 32 vertical
 * variables; held: the upper surface by internal boundary conditions (else
 * only by the cost). Keeps the model in *keep (NULL: destroyed). */
static cgrid_status lower_design(cgrid_context ctx, double h, int held, const double *af,
                                 const double *target, lower_result *r, cgrid_model *keep,
                                 double **Dout) {
  cgrid_model m;
  cgrid_geometry geom;
  cgrid_grid g;
  const double lo[2] = {-0.25, -h}, hi[2] = {1.25, h};
  int64_t up[NUP];
  for (int i = 0; i < NUP; i++) up[i] = i;
  double D[64];
  cgrid_status st = cgrid_model_create(ctx, &m);
  if (st) return st;
  st = cgrid_geometry_create(m, "airfoil", 2, NAF, af, 2 * NAF, &geom);
  if (!st) st = vertical_box(m, "box", 201, 81, lo, hi, 32, 32, &g);
  if (!st) st = cgrid_model_associate(m, g, geom, 1);
  if (!st && held) st = cgrid_model_fix_points(m, geom, NUP, up);
  if (!st) st = tight_solve(m);
  if (!st) st = cgrid_model_build(m);
  cgrid_fit_opts fo;
  cgrid_fit_opts_default(&fo);
  if (!st) st = cgrid_model_fit(m, geom, target, 2 * NAF, &fo, D, 64, &r->fi);
  if (!st) st = cgrid_model_deform(m, D, 64);
  if (!st) {
    r->rms0 = r->fi.rms0;
    r->rms = r->fi.rms;
    r->held_moved = moved(geom, 0, NUP);
    if (Dout && (*Dout = malloc(sizeof D))) memcpy(*Dout, D, sizeof D);
  }
  return gal_keep(&m, keep, st);
}

static int demo_lower(const char *device, const char *out, int held) {
  const char *name = held ? "fig5" : "fig4";
  int rc = CLI_OK;
  cgrid_context ctx = NULL;
  cgrid_model m = NULL;
  gal_out o = {0};
  double af[2 * NAF], target[2 * NAF], *D = NULL;
  json_t *heights = NULL;
  TRY("airfoil", cgrid_naca4("0012", NAF, af));
  lower_target(af, target);
  TRY("device", cgrid_context_create(device, &ctx));
  /* half-heights 0.1 .. 0.5 (paper: "very little effect"); 0.3 is the one shown */
  lower_result main_r = {0}; /* set at k = 3, which every successful run reaches */
  double worst_held = 0;
  heights = json_array();
  for (int k = 1; k <= 5; k++) {
    lower_result r;
    TRY("inverse design",
        lower_design(ctx, 0.1 * k, held, af, target, &r, k == 3 ? &m : NULL, k == 3 ? &D : NULL));
    if (k == 3) main_r = r;
    worst_held = fmax(worst_held, r.held_moved);
    json_array_append_new(
        heights, json_pack("{s:f,s:f,s:f,s:f,s:i}", "half_height", 0.1 * k, "rms_before", r.rms0,
                           "rms_after", r.rms, "held_moved", r.held_moved, "kept", r.fi.kept));
  }
  cgrid_grid g;
  cgrid_geometry geom;
  TRY("grid", cgrid_model_grid_at(m, 0, &g));
  TRY("geometry", cgrid_model_geometry_at(m, 0, &geom));
  char tp[4096], dp[4096], title[160];
  const char *tt, *dt;
  char tname[64], dname[64];
  snprintf(tname, sizeof tname, "%s_target.dat", name);
  snprintf(dname, sizeof dname, "%s.dv", name);
  if ((rc = gal_begin(&o, name, out)) || (rc = gal_extra(&o, out, tname, tp, sizeof tp, &tt)) ||
      (rc = gal_extra(&o, out, dname, dp, sizeof dp, &dt)))
    goto done;
  FILE *f = fopen(tt, "w");
  if (f) {
    fprintf(f, "# %s target: NACA 0012, lower surface moved (cgrid demo %s)\n", name, name);
    for (int p = 0; p < NAF; p++) fprintf(f, "%.17g %.17g\n", target[2 * p], target[2 * p + 1]);
  }
  if (!f || fclose(f) || cli_write_dv(dt, m, D, "cgrid demo: the fitted design vector")) {
    fprintf(stderr, "cgrid demo: cannot write %s or %s: %s\n", tp, dp, strerror(errno));
    rc = CLI_FAIL;
    goto done;
  }
  snprintf(title, sizeof title, "cgrid demo %s: lower surface to a target, upper surface held %s",
           name, held ? "by internal boundary conditions" : "by the cost function");
  if ((rc = cli_picture_2d(o.png_tmp, g, geom, title))) goto done;
  json_t *j = json_pack("{s:s,s:s,s:s,s:s,s:[i,i],s:f,s:i}", "demo", name, "paper",
                        held ? "Fig. 5" : "Fig. 4", "device", cgrid_context_device_name(ctx),
                        "upper_surface", held ? "internal boundary conditions" : "cost function",
                        "grid", 201, 81, "half_height", 0.3, "design_variables", 64);
  json_object_set_new(j, "fit", fit_json(&main_r.fi));
  json_object_set_new(j, "held_moved", json_real(main_r.held_moved));
  json_object_set_new(j, "held_moved_exactly_zero", json_boolean(main_r.held_moved == 0));
  json_object_set_new(j, "heights", heights);
  heights = NULL;
  json_object_set_new(j, "heights_held_moved_max", json_real(worst_held));
  rc = gal_finish(&o, j);
done:
  json_decref(heights);
  gal_end(&o);
  free(D);
  cgrid_model_destroy(&m);
  cgrid_context_destroy(&ctx);
  return rc;
}

int demo_fig4(const char *device, const char *out) {
  return demo_lower(device, out, 0);
}
int demo_fig5(const char *device, const char *out) {
  return demo_lower(device, out, 1);
}

/* ---- fig6: blocking and its remedy -------------------------------------- */

enum { NCH = 101, NCH_HALF = 50 }; /* airfoil points; 0..50 upper, 50..100 lower */

typedef struct {
  size_t nblocked;
  int ndv;
  double inner_moved, outer_moved;
} channel_result;

/* Two NACA 0012 airfoils spanning a channel (chord = the grid's width) at
 * y = +-0.25, their outer surfaces held by internal boundary conditions.
 * separate = 0: one 21x11 grid over both, 8 + 8 vertical variables on its
 * outer faces (blocked); 1: a grid per airfoil from the channel's middle out,
 * the 8 variables of each on its face in the middle (the remedy). Every
 * variable is set to 0.02 and the surfaces' movement measured. */
static cgrid_status channel(cgrid_context ctx, int separate, channel_result *r, cgrid_model *keep) {
  cgrid_model m;
  cgrid_status st = cgrid_model_create(ctx, &m);
  if (st) return st;
  double af[2 * NCH], xy[2][2 * NCH];
  cgrid_geometry geom[2];
  st = cgrid_naca4("0012", NCH, af);
  for (int a = 0; a < 2 && !st; a++) {
    for (int p = 0; p < NCH; p++) {
      xy[a][2 * p] = af[2 * p];
      xy[a][2 * p + 1] = af[2 * p + 1] + (a ? -0.25 : 0.25);
    }
    st = cgrid_geometry_create(m, a ? "bottom" : "top", 2, NCH, xy[a], 2 * NCH, &geom[a]);
  }
  int64_t upper[NCH_HALF + 1], lower[NCH_HALF + 1];
  for (int i = 0; i <= NCH_HALF; i++) upper[i] = i, lower[i] = NCH_HALF + i;
  if (!st) st = cgrid_model_fix_points(m, geom[0], NCH_HALF + 1, upper);
  if (!st) st = cgrid_model_fix_points(m, geom[1], NCH_HALF + 1, lower);
  cgrid_grid g[2];
  if (!separate) {
    const double lo[2] = {0, -0.5}, hi[2] = {1, 0.5};
    if (!st) st = vertical_box(m, "channel", 21, 11, lo, hi, 8, 8, &g[0]);
    for (int a = 0; a < 2 && !st; a++) st = cgrid_model_associate(m, g[0], geom[a], 1);
  } else {
    const double lo0[2] = {0, 0}, hi0[2] = {1, 0.5}, lo1[2] = {0, -0.5}, hi1[2] = {1, 0};
    if (!st) st = vertical_box(m, "upper", 21, 6, lo0, hi0, 8, 0, &g[0]);
    if (!st) st = vertical_box(m, "lower", 21, 6, lo1, hi1, 0, 8, &g[1]);
    for (int a = 0; a < 2 && !st; a++) st = cgrid_model_associate(m, g[a], geom[a], 1);
  }
  if (!st) st = tight_solve(m);
  if (!st) st = cgrid_model_build(m);
  if (!st) st = cgrid_model_num_dvs(m, &r->ndv);
  unsigned char blocked[32];
  double D[32];
  if (!st && r->ndv > 32) st = CGRID_ERR_INVALID_ARG;
  if (!st) st = cgrid_model_blocked_dvs(m, blocked, r->ndv, &r->nblocked);
  for (int k = 0; k < r->ndv; k++) D[k] = 0.02;
  if (!st) st = cgrid_model_deform(m, D, r->ndv);
  if (!st) {
    /* inner: the top airfoil's lower surface, the bottom one's upper */
    r->inner_moved = fmax(moved(geom[0], NCH_HALF + 1, NCH - 1), moved(geom[1], 1, NCH_HALF));
    r->outer_moved = fmax(moved(geom[0], 0, NCH_HALF + 1), moved(geom[1], NCH_HALF, NCH));
  }
  return gal_keep(&m, keep, st);
}

int demo_fig6(const char *device, const char *out) {
  int rc = CLI_OK;
  cgrid_context ctx = NULL;
  cgrid_model m = NULL;
  gal_out o = {0};
  TRY("device", cgrid_context_create(device, &ctx));
  channel_result one, two;
  TRY("one grid", channel(ctx, 0, &one, NULL));
  TRY("a grid per airfoil", channel(ctx, 1, &two, &m));
  if ((rc = gal_begin(&o, "fig6", out))) goto done;
  gal_curve c[2];
  for (int a = 0; a < 2; a++) {
    cgrid_geometry geom;
    TRY("geometry", cgrid_model_geometry_at(m, a, &geom));
    c[a] = (gal_curve){.dim = 2, .a = 0, .b = 1, .line = 1, .n = NCH};
    TRY("coordinates", cgrid_geometry_coords(geom, 0, &c[a].x0, NULL));
    TRY("coordinates", cgrid_geometry_coords(geom, 1, &c[a].x1, NULL));
    if ((rc = gal_points(&o, out, a ? "fig6_bottom.dat" : "fig6_top.dat", c[a].x0, NCH, 2,
                         "cgrid demo fig6: NACA 0012 in a channel")))
      goto done;
  }
  char title[200];
  snprintf(title, sizeof title,
           "cgrid demo fig6: one grid: %zu of %d variables blocked; a grid per airfoil: %zu of %d",
           one.nblocked, one.ndv, two.nblocked, two.ndv);
  if ((rc = gal_picture_curves(o.png_tmp, title,
                               "dashed: original; red: a grid per airfoil, every variable 0.02; "
                               "outer surfaces held",
                               2, c)))
    goto done;
  json_t *j = json_pack(
      "{s:s,s:s,s:s,s:{s:s,s:i,s:i,s:f,s:f},s:{s:s,s:i,s:i,s:f,s:f}}", "demo", "fig6", "paper",
      "Fig. 6a, section II (blocking)", "device", cgrid_context_device_name(ctx), "blocked",
      "layout", "one 21x11 grid over both airfoils, variables on its outer faces",
      "design_variables", one.ndv, "blocked_variables", (int)one.nblocked, "inner_moved",
      one.inner_moved, "outer_moved", one.outer_moved, "remedy", "layout",
      "a 21x6 grid per airfoil, variables on the face in the channel's middle", "design_variables",
      two.ndv, "blocked_variables", (int)two.nblocked, "inner_moved", two.inner_moved,
      "outer_moved", two.outer_moved);
  rc = gal_finish(&o, j);
done:
  gal_end(&o);
  cgrid_model_destroy(&m);
  cgrid_context_destroy(&ctx);
  return rc;
}
