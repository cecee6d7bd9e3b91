/* cgrid cache warm: every kernel program of a device built and written to
 * the kernel-binary cache, then small models deformed on the device so
 * that the driver compiles what their launches need (PoCL specializes each
 * kernel to its work-group size at the first launch and keeps the result
 * in its own cache). A later run then compiles nothing. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

/* A box grid with design faces and random points in it: built (tables on
 * the device), deformed, and its reverse product taken. dim 2: faces jmin
 * and jmax with nvar design points each (2*nvar table columns, blocked
 * cycles from 8, float corrections from 32); dim 3: 6x6 on kmax. */
static cgrid_status warm_model(cgrid_context ctx, int dim, int nvar) {
  cgrid_model m = NULL;
  cgrid_status st = cgrid_model_create(ctx, &m);
  int n[3] = {21, 11, 11};
  double lo[3] = {-0.25, -0.3, 0}, hi[3] = {1.25, 0.3, 1}, up[3] = {0, 1, 0};
  const double s6[6] = {0, .2, .4, .6, .8, 1}, s2[2] = {0, 1};
  cgrid_grid g;
  cgrid_geometry geom;
  enum { NPTS = 256 };
  double x[3 * NPTS], *D = NULL, *grad = NULL, *seed = NULL;
  unsigned long long r = 1;
  for (int i = 0; i < NPTS * dim; i++) { /* inside the box, off the faces */
    r = r * 6364136223846793005ULL + 1442695040888963407ULL;
    int c = i % dim;
    x[i] = lo[c] + (hi[c] - lo[c]) * (0.05 + 0.9 * (double)(r >> 11) / 9007199254740992.0);
  }
  if (!st) st = cgrid_model_set_table_cache(m, 0); /* its tables are of no use later */
  if (!st) st = cgrid_grid_create_box(m, "box", dim, n, lo, hi, NULL, &g);
  if (!st && dim == 2) st = cgrid_grid_set_face_even(g, CGRID_JMIN, nvar);
  if (!st && dim == 2) st = cgrid_grid_set_face_even(g, CGRID_JMAX, nvar);
  if (!st && dim == 3) st = cgrid_grid_set_axis_stations(g, 0, 6, s6);
  if (!st && dim == 3) st = cgrid_grid_set_axis_stations(g, 1, 6, s6);
  if (!st && dim == 3) st = cgrid_grid_set_axis_stations(g, 2, 2, s2);
  if (!st && dim == 3) st = cgrid_grid_set_face(g, CGRID_KMAX, CGRID_FACE_DESIGN);
  for (int f = 0; f < 2 * dim && !st; f++)
    st = cgrid_grid_set_direction(g, (cgrid_face)f, CGRID_DIR_VECTOR, up, NULL);
  if (!st) st = cgrid_geometry_create(m, "points", dim, NPTS, x, (size_t)NPTS * dim, &geom);
  if (!st) st = cgrid_model_associate(m, g, geom, 1);
  if (!st) st = cgrid_model_build(m);
  int ndv = 0;
  if (!st) st = cgrid_model_num_dvs(m, &ndv);
  if (!st && !((D = calloc(ndv, sizeof *D)) && (grad = calloc(ndv, sizeof *grad)) &&
               (seed = calloc((size_t)NPTS * dim, sizeof *seed))))
    st = CGRID_ERR_OUT_OF_MEMORY;
  for (int k = 0; k < ndv && !st; k++) D[k] = 0.01 * sin(k + 1.0);
  for (int i = 0; i < NPTS * dim && seed; i++) seed[i] = 1.0;
  if (!st) st = cgrid_model_deform(m, D, ndv);
  const double *u[1] = {seed};
  if (!st) st = cgrid_model_vjp(m, 1, &geom, u, grad, ndv);
  free(D);
  free(grad);
  free(seed);
  cgrid_model_destroy(&m);
  return st;
}

int cli_cache_warm(int argc, char **argv) {
  const char *device = NULL, *v;
  for (int i = 2; i < argc; i++) {
    if ((v = cli_opt(argc, argv, &i, "--device")))
      device = v;
    else {
      fprintf(stderr, "cgrid cache warm: unknown option '%s' (see cgrid cache --help)\n", argv[i]);
      return CLI_USAGE;
    }
  }
  setenv("CGRID_HOST_TABLES", "0", 1); /* the models' tables on the device too */
  cgrid_context ctx;
  cgrid_status st = cgrid_context_create(device, &ctx);
  if (st) return cli_fail("cache warm", "device", st);
  if (!strcmp(cgrid_context_backend(ctx), "ref")) {
    printf("cgrid cache warm: %s has no kernels to build\n", cgrid_context_device_name(ctx));
    cgrid_context_destroy(&ctx);
    return CLI_OK;
  }
  int np = 0;
  const char *what = "building the kernels";
  st = cgrid_context_build_kernels(ctx, &np);
  /* blocked double cycles (16 columns), float corrections (32), 3-D */
  static const int runs[3][2] = {{2, 8}, {2, 16}, {3, 0}};
  for (int k = 0; k < 3 && !st; k++) {
    what = "warm-up model";
    st = warm_model(ctx, runs[k][0], runs[k][1]);
  }
  cgrid_kernel_cache_stats cs = {0};
  if (!st) st = cgrid_context_kernel_cache_stats(ctx, &cs);
  int rc = st ? cli_fail("cache warm", what, st) : CLI_OK;
  if (!rc)
    printf("cgrid cache warm: %d programs for %s (%d built, %d already cached, %d written)\n", np,
           cgrid_context_device_name(ctx), cs.misses, cs.hits, cs.written);
  cgrid_context_destroy(&ctx);
  return rc;
}
