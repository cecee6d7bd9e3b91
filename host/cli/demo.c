/* cgrid demo: the built-in cases. naca0012 is the paper's Fig. 3 set-up. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "cli.h"
#include "demo_gallery.h"
#include "demo_util.h"

static int demo_naca0012(const char *device, const char *out) {
  int rc = CLI_OK;
  cgrid_context ctx = NULL;
  cgrid_model m = NULL;
  cgrid_outset os = NULL;
  double t0 = now();
  TRY("device", cgrid_context_create(device, &ctx));
  double t_ctx = now();
  TRY("model", cgrid_model_create(ctx, &m));
  const int npts = 201, nvar = 8;
  double af[402];
  TRY("airfoil", cgrid_naca4("0012", npts, af));
  cgrid_geometry geom;
  TRY("geometry", cgrid_geometry_create(m, "airfoil", 2, npts, af, 2 * npts, &geom));
  int n[2] = {21, 11};
  double lo[2] = {-0.25, -0.3}, hi[2] = {1.25, 0.3}, up[3] = {0, 1, 0};
  cgrid_grid g;
  TRY("control grid", cgrid_grid_create_box(m, "box", 2, n, lo, hi, NULL, &g));
  TRY("jmin", cgrid_grid_set_face_even(g, CGRID_JMIN, nvar));
  TRY("jmax", cgrid_grid_set_face_even(g, CGRID_JMAX, nvar));
  TRY("jmin direction", cgrid_grid_set_direction(g, CGRID_JMIN, CGRID_DIR_VECTOR, up, NULL));
  TRY("jmax direction", cgrid_grid_set_direction(g, CGRID_JMAX, CGRID_DIR_VECTOR, up, NULL));
  TRY("associate", cgrid_model_associate(m, g, geom, 1));
  double t1 = now();
  TRY("build", cgrid_model_build(m));
  double t2 = now();
  int ndv;
  TRY("design variables", cgrid_model_num_dvs(m, &ndv));
  /* the example design vector: the upper face lifts more than the lower
   * one, so the airfoil gains camber and some thickness */
  double D[16];
  for (int k = 0; k < ndv; k++) {
    double s = (k % nvar + 1.0) / (nvar + 1);
    D[k] = (k < nvar ? 0.03 : 0.06) * sin(M_PI * s) * (1 - 0.5 * s);
  }
  TRY("deform", cgrid_model_deform(m, D, ndv));
  double t3 = now();
  const double *x0, *x1;
  TRY("coordinates", cgrid_geometry_coords(geom, 0, &x0, NULL));
  TRY("coordinates", cgrid_geometry_coords(geom, 1, &x1, NULL));
  double dmax = 0, xat = 0, tmax0 = 0, tmax1 = 0;
  for (int p = 0; p < npts; p++) {
    double d = hypot(x1[2 * p] - x0[2 * p], x1[2 * p + 1] - x0[2 * p + 1]);
    if (d > dmax) {
      dmax = d;
      xat = x0[2 * p];
    }
    if (p > 0 && p < npts / 2) { /* thickness: upper point i vs its lower mirror */
      tmax0 = fmax(tmax0, x0[2 * p + 1] - x0[2 * (npts - 1 - p) + 1]);
      tmax1 = fmax(tmax1, x1[2 * p + 1] - x1[2 * (npts - 1 - p) + 1]);
    }
  }
  cgrid_location_report rep;
  TRY("report", cgrid_model_location_report(m, g, geom, &rep));
  char p_orig[4096], p_def[4096], p_grid[4096], p_png[4096];
  snprintf(p_orig, sizeof p_orig, "%s/airfoil_original.vtk", out);
  snprintf(p_def, sizeof p_def, "%s/airfoil_deformed.vtk", out);
  snprintf(p_grid, sizeof p_grid, "%s/control_grid.vtk", out);
  snprintf(p_png, sizeof p_png, "%s/naca0012.png", out);
  const char *tmp[4], *paths[4] = {p_orig, p_def, p_grid, p_png};
  TRY("output set", cgrid_outset_create(&os));
  for (int i = 0; i < 4; i++) TRY("output", cgrid_outset_add(os, paths[i]));
  for (int i = 0; i < 4; i++) TRY("output", cgrid_outset_temp(os, paths[i], &tmp[i]));
  TRY("writing VTK", cgrid_write_vtk_geometry(geom, 0, tmp[0]));
  TRY("writing VTK", cgrid_write_vtk_geometry(geom, 1, tmp[1]));
  TRY("writing VTK", cgrid_write_vtk_grid(g, tmp[2]));
  rc =
      cli_picture_2d(tmp[3], g, geom,
                     "cgrid demo: NACA 0012 in a 21x11 control grid, 16 vertical design variables");
  if (rc || (rc = cli_commit("demo", &os, 0))) goto done;
  const char *first, *last;
  TRY("names", cgrid_model_dv_name(m, 0, &first));
  TRY("names", cgrid_model_dv_name(m, ndv - 1, &last));
  printf("cgrid demo naca0012 (Anderson et al. 2009, Fig. 3)\n");
  printf("  device        %s (%s backend)\n", cgrid_context_device_name(ctx),
         cgrid_context_backend(ctx));
  printf(
      "  geometry      NACA 0012, %d points, closed trailing edge: %zu inside, %zu on a face,"
      " %zu outside\n",
      npts, rep.inside, rep.on_face, rep.outside);
  printf(
      "  control grid  21x11 box [-0.25,1.25]x[-0.3,0.3]; imin, imax fixed; jmin, jmax design,"
      " direction (0,1)\n");
  printf("  design vars   %d (%s .. %s), stations l/9, ends held\n", ndv, first, last);
  printf("  max change    %.4f at x = %.3f; thickness %.4f -> %.4f\n", dmax, xat, tmax0, tmax1);
  printf("  times         context %.3f s, table build %.3f s, deform %.4f s\n", t_ctx - t0, t2 - t1,
         t3 - t2);
  printf("  wrote         %s\n                %s\n                %s\n                %s\n", p_orig,
         p_def, p_grid, p_png);
done:
  cgrid_outset_destroy(&os);
  cgrid_model_destroy(&m);
  cgrid_context_destroy(&ctx);
  return rc;
}

/* The built-in demos: one line each (name, function, help lines). */
static const cli_demo_entry demos[] = {
    {"naca0012", demo_naca0012,
     "the paper's Fig. 3: NACA 0012 in a 21x11 control grid, vertical\n"
     "            design variables on the lower and upper faces; writes VTK files\n"
     "            and a PNG picture to DIR (default demo-out)"},
    {"rae2822", demo_rae2822,
     "the paper's Fig. 10: NACA 0012 (data/naca0012.dat) fitted to RAE 2822,\n"
     "            23+23 vertical variables; the gallery demos write DIR/NAME.png\n"
     "            and DIR/NAME.json (printed too), docs/gallery.md"},
    {"fig4", demo_fig4,
     "the paper's Fig. 4: the lower surface to a target, the upper surface\n"
     "            held by the cost function; grid heights 0.1 to 0.5"},
    {"fig5", demo_fig5,
     "the paper's Fig. 5: as fig4, the upper surface held by internal\n"
     "            boundary conditions (it moves by exactly 0)"},
    {"fig6", demo_fig6,
     "the paper's Fig. 6a: blocking in one grid (cgrid_model_blocked_dvs),\n"
     "            remedied by a grid per airfoil"},
    {"ffd-vs-cgrid", demo_ffd_vs_cgrid,
     "\n            FFD and a control grid with as many variables make the same\n"
     "            large deformation: the FFD mesh folds, the control grid's not"},
    {"wing", demo_wing,
     "the paper's Figs. 15/16: a NACA 0012 wing and its rib-and-spar\n"
     "            structure, camber linear to the tip, structure inside the skin"},
    {"manifold", demo_manifold, "the paper's Fig. 17: manifold walls planar across the depth"},
    {"rotor37", cli_demo_rotor37,
     "NASA Rotor 37: 36 blades, one control grid each, one shared table;\n"
     "            writes rotor37.json, VTK, PNG and a case file to DIR"},
};
#define NDEMOS (sizeof demos / sizeof demos[0])

int cli_demo(int argc, char **argv) {
  const char *name = "naca0012", *out = "demo-out", *device = NULL, *v;
  int named = 0;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
      printf(
          "usage: cgrid demo [NAME] [-o DIR] [--device D]\n\n"
          "Built-in demos (default naca0012):\n");
      for (size_t k = 0; k < NDEMOS; k++) /* a long name: its help from the next line */
        printf("  %-9s%s%s\n", demos[k].name, demos[k].help[0] == '\n' ? "" : " ", demos[k].help);
      return CLI_OK;
    }
    if ((v = cli_opt(argc, argv, &i, "-o")) || (v = cli_opt(argc, argv, &i, "--output")))
      out = v;
    else if ((v = cli_opt(argc, argv, &i, "--device")))
      device = v;
    else if (argv[i][0] == '-') {
      fprintf(stderr, "cgrid demo: unknown option '%s' (see cgrid demo --help)\n", argv[i]);
      return CLI_USAGE;
    } else if (named) {
      fprintf(stderr, "cgrid demo: one demo at a time: got '%s' and '%s' (see cgrid demo --help)\n",
              name, argv[i]);
      return CLI_USAGE;
    } else
      name = argv[i], named = 1;
  }
  for (size_t k = 0; k < NDEMOS; k++)
    if (!strcmp(name, demos[k].name)) return demos[k].run(device, out);
  fprintf(stderr, "cgrid demo: unknown demo '%s'; available:", name);
  for (size_t k = 0; k < NDEMOS; k++) fprintf(stderr, " %s", demos[k].name);
  fprintf(stderr, "\n");
  return CLI_USAGE;
}
