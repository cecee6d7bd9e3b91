/* cgrid ffd: apply a PyGeM parameter file to a point file, as PyGeM's FFD
 * would, with cgrid's FFD (same numbers, side by side with control grids). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

int cli_ffd(int argc, char **argv) {
  const char *prm = NULL, *pts = NULL, *out = NULL, *device = NULL, *v;
  int in_place = 0;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
      printf("usage: cgrid ffd PRM POINTS -o OUT [--device D] [--in-place]\n\n"
             "Applies the displacements of a PyGeM FFD parameter file (.prm) to the points\n"
             "of POINTS (.npy, point columns, STL, SU2, ...) and writes OUT in the format of\n"
             "its extension (the input's format if they match). Reports lattice folding.\n"
             "OUT is written to a temporary and renamed; PRM or POINTS as OUT is refused\n"
             "(exit 2) unless --in-place.\n");
      return CLI_OK;
    }
    if ((v = cli_opt(argc, argv, &i, "-o")) || (v = cli_opt(argc, argv, &i, "--output"))) out = v;
    else if ((v = cli_opt(argc, argv, &i, "--device"))) device = v;
    else if (!strcmp(argv[i], "--in-place")) in_place = 1;
    else if (argv[i][0] == '-') {
      fprintf(stderr, "cgrid ffd: unknown option '%s'\n", argv[i]);
      return CLI_USAGE;
    } else if (!prm) prm = argv[i];
    else if (!pts) pts = argv[i];
    else {
      fprintf(stderr, "cgrid ffd: unexpected argument '%s'\n", argv[i]);
      return CLI_USAGE;
    }
  }
  if (!prm || !pts || !out) {
    fprintf(stderr, "cgrid ffd: needs PRM, POINTS and -o OUT (see cgrid ffd --help)\n");
    return CLI_USAGE;
  }
  cgrid_outset os = NULL;
  int rc = cli_outset_new("ffd", NULL, in_place, &os);
  if (rc) return rc;
  cgrid_status st = cgrid_outset_add_input(os, prm);
  if (!st) st = cgrid_outset_add_input(os, pts);
  if (!st) st = cgrid_outset_add(os, out);
  if (st) {
    cgrid_outset_destroy(&os);
    return cli_fail("ffd", out, st);
  }
  cgrid_context ctx = NULL;
  cgrid_model m = NULL;
  cgrid_mesh mesh = NULL;
  double *mu = NULL;
  st = cgrid_mesh_read(pts, CGRID_FMT_AUTO, 3, &mesh);
  cgrid_mesh_info in;
  const double *x = NULL;
  if (!st) {
    cgrid_mesh_get_info(mesh, &in);
    cgrid_mesh_coords(mesh, &x);
    if (in.dim != 3) st = CGRID_ERR_INVALID_ARG;
  }
  if (st) {
    rc = st == CGRID_ERR_INVALID_ARG && mesh ? (fprintf(stderr, "cgrid ffd: %s is %d-D; FFD "
                                                        "needs 3-D points\n", pts, in.dim), CLI_USAGE)
                                             : cli_fail("ffd", NULL, st);
    goto done;
  }
  cgrid_geometry geom;
  cgrid_ffd f;
  int ndv = 0;
  if (!(st = cgrid_context_create(device, &ctx)) && !(st = cgrid_model_create(ctx, &m)) &&
      !(st = cgrid_geometry_create(m, "points", 3, in.npts, x, 3 * in.npts, &geom)) &&
      !(st = cgrid_ffd_read_prm(m, "ffd", prm, &f, NULL, 0)) &&
      !(st = cgrid_model_associate_ffd(m, f, geom)) && !(st = cgrid_model_build(m)) &&
      !(st = cgrid_model_num_dvs(m, &ndv))) {
    mu = calloc(ndv, sizeof(double));
    cgrid_ffd fdummy;
    cgrid_model scratch;
    /* the displacements: read the .prm again into the DV vector */
    st = cgrid_model_create(ctx, &scratch);
    if (!st) st = cgrid_ffd_read_prm(scratch, "ffd", prm, &fdummy, mu, (size_t)ndv);
    cgrid_model_destroy(&scratch);
  }
  if (!st) st = cgrid_model_deform(m, mu, ndv);
  const double *xn = NULL;
  if (!st) st = cgrid_geometry_coords(geom, 1, &xn, NULL);
  const char *tmp;
  if (!st) st = cgrid_outset_temp(os, out, &tmp);
  if (!st) {
    const char *dot = strrchr(out, '.');
    cgrid_format fo = cgrid_format_from_name(dot ? dot + 1 : "");
    cgrid_format fi = cgrid_format_from_name(strrchr(pts, '.') ? strrchr(pts, '.') + 1 : "");
    st = (fo == CGRID_FMT_AUTO || fo == fi) ? cgrid_mesh_write(mesh, xn, tmp)
                                            : cgrid_mesh_write_as(mesh, xn, fo, -1, tmp);
  }
  if (st) {
    rc = cli_fail("ffd", NULL, st);
    goto done;
  }
  if ((rc = cli_commit("ffd", &os, 0))) goto done;
  size_t nneg, moved = 0;
  double loc[3], mind;
  cgrid_ffd_folding(f, mu, ndv, &nneg, loc, &mind);
  for (size_t p = 0; p < in.npts; p++)
    moved += xn[3 * p] != x[3 * p] || xn[3 * p + 1] != x[3 * p + 1] || xn[3 * p + 2] != x[3 * p + 2];
  printf("ffd: %zu of %zu points moved, written to %s on %s\n", moved, in.npts, out,
         cgrid_context_device_name(ctx));
  if (nneg)
    printf("warning: the deformed lattice folds at %zu sample points (first at u = %.3f %.3f "
           "%.3f; smallest Jacobian ratio %.3g)\n", nneg, loc[0], loc[1], loc[2], mind);
  else printf("lattice: no folding (smallest Jacobian ratio %.3g)\n", mind);
done:
  cgrid_outset_destroy(&os);
  free(mu);
  cgrid_mesh_destroy(&mesh);
  cgrid_model_destroy(&m);
  cgrid_context_destroy(&ctx);
  return rc;
}
