/* cgrid fit: the design vector that best matches target coordinates. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

int cli_fit(int argc, char **argv) {
  const char *case_path = NULL, *target = NULL, *out = "fit-out", *device = NULL, *v;
  int in_place = 0;
  cgrid_fit_opts o;
  cgrid_fit_opts_default(&o);
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
      printf("usage: cgrid fit CASE --target GEOMETRY=FILE [-o DIR] [--tikhonov W] [--bounds]\n"
             "                 [--curve] [--in-place]\n\n"
             "Finds the design vector whose deformation of GEOMETRY best matches the points of\n"
             "FILE (same point count and order; any readable format), point to point, in the\n"
             "least-squares sense, with an optional Tikhonov weight W on |D|^2 and the case's\n"
             "design-variable bounds (--bounds). LAPACK without bounds, NLopt with them.\n"
             "--curve: FILE is sampled differently (a 2-D polyline in point order, a 3-D\n"
             "point cloud) and the distance of every point to it is minimized.\n"
             "Writes DIR/fit.dv (name value) and the fitted geometries, all files or none\n"
             "(docs/output-safety.md; an input file among them is refused with exit 2\n"
             "unless --in-place); prints the objective before and after and the RMS\n"
             "gradient.\n");
      return CLI_OK;
    }
    if ((v = cli_opt(argc, argv, &i, "--target"))) target = v;
    else if ((v = cli_opt(argc, argv, &i, "-o")) || (v = cli_opt(argc, argv, &i, "--output"))) out = v;
    else if ((v = cli_opt(argc, argv, &i, "--device"))) device = v;
    else if ((v = cli_opt(argc, argv, &i, "--tikhonov"))) o.tikhonov = atof(v);
    else if (!strcmp(argv[i], "--bounds")) o.bounds = 1;
    else if (!strcmp(argv[i], "--curve")) o.curve = 1;
    else if (!strcmp(argv[i], "--in-place")) in_place = 1;
    else if (argv[i][0] == '-') {
      fprintf(stderr, "cgrid fit: unknown option '%s'\n", argv[i]);
      return CLI_USAGE;
    } else case_path = argv[i];
  }
  const char *eq = target ? strchr(target, '=') : NULL;
  if (!case_path || !eq || eq == target || !eq[1]) {
    fprintf(stderr, "cgrid fit: needs CASE and --target GEOMETRY=FILE (see cgrid fit --help)\n");
    return CLI_USAGE;
  }
  char gname[128];
  snprintf(gname, sizeof gname, "%.*s", (int)(eq - target), target);
  int rc = CLI_OK;
  cgrid_case c = NULL;
  cgrid_outset os = NULL;
  cgrid_mesh t = NULL;
  double *D = NULL;
  cgrid_geometry geom;
  char path[4200];
  snprintf(path, sizeof path, "%s/fit.dv", out);
  cgrid_status st = cgrid_case_load(case_path, device, &c);
  cgrid_model m = c ? cgrid_case_model(c) : NULL;
  if (st) {
    rc = cli_fail("fit", NULL, st);
    goto done;
  }
  if ((rc = cli_outset_new("fit", c, in_place, &os))) goto done;
  if (!(st = cgrid_outset_add_input(os, eq + 1)) && !(st = cgrid_outset_add(os, path)))
    st = cgrid_case_declare_outputs(c, out, os);
  if (st) {
    rc = cli_fail("fit", out, st);
    goto done;
  }
  st = cgrid_model_build(m);
  if (!st) st = cgrid_model_find_geometry(m, gname, &geom);
  cgrid_geometry_info gi;
  if (!st) st = cgrid_geometry_get_info(geom, &gi);
  if (!st) st = cgrid_mesh_read(eq + 1, CGRID_FMT_AUTO, gi.dim, &t);
  if (st) {
    rc = cli_fail("fit", NULL, st);
    goto done;
  }
  cgrid_mesh_info ti;
  const double *tx;
  cgrid_mesh_get_info(t, &ti);
  cgrid_mesh_coords(t, &tx);
  if ((!o.curve && ti.npts != gi.npts) || ti.dim != gi.dim) {
    fprintf(stderr, "cgrid fit: target %s has %zu %d-D points; geometry '%s' has %zu %d-D points "
            "(point-to-point fitting needs the same points; --curve fits the distance to it)\n", eq + 1, ti.npts, ti.dim, gname,
            gi.npts, gi.dim);
    rc = CLI_USAGE;
    goto done;
  }
  int ndv;
  cgrid_model_num_dvs(m, &ndv);
  D = calloc(ndv ? ndv : 1, sizeof(double));
  cgrid_fit_info fi;
  st = cgrid_model_fit(m, geom, tx, ti.npts * ti.dim, &o, D, ndv, &fi);
  if (!st) st = cgrid_model_deform(m, D, ndv);
  char comment[512];
  snprintf(comment, sizeof comment, "cgrid fit of %s to %s", gname, eq + 1);
  const char *tmp;
  if (!st && (rc = cli_temp("fit", os, path, &tmp))) goto done;
  if (!st && cli_write_dv(tmp, m, D, comment)) {
    fprintf(stderr, "cgrid fit: cannot write %s: %s\n", path, strerror(errno));
    rc = CLI_FAIL;
    goto done;
  }
  if (!st) st = cgrid_case_write_into(c, out, os);
  if (st) {
    rc = cli_fail("fit", out, st);
    goto done;
  }
  if ((rc = cli_commit("fit", &os, 0))) goto done;
  printf("fit %s to %s: %d design variables%s%s\n", gname, eq + 1, ndv,
         o.bounds ? ", bounded" : "", o.tikhonov > 0 ? ", Tikhonov" : "");
  printf("  objective %.6e -> %.6e; RMS distance %.4e -> %.4e; RMS gradient %.2e\n", fi.obj0,
         fi.obj, fi.rms0, fi.rms, fi.rms_grad);
  printf("  wrote %s and the fitted geometries in %s\n", path, out);
done:
  free(D);
  cgrid_mesh_destroy(&t);
  cgrid_outset_destroy(&os);
  cgrid_case_destroy(&c);
  return rc;
}
