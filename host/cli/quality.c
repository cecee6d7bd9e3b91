/* Element quality of the meshes a case deforms: the gate of cgrid deform
 * (no output with an inverted element) and the step report of
 * cgrid check --dv. */
#include <stdio.h>
#include <stdlib.h>

#include "cli.h"

#define CHECK_MAX_STEP 100.0 /* how far cgrid check --dv follows t D */

static void print_where(FILE *f, int64_t elem, const char *kind, const double *w, int dim) {
  fprintf(f, "element %lld (%s) near (%.6g, %.6g", (long long)elem, kind, w[0], w[1]);
  if (dim == 3) fprintf(f, ", %.6g", w[2]);
  fputc(')', f);
}

/* Geometry k of the case: its name and its mesh's quality. */
static cgrid_status quality_at(cgrid_case c, int k, double max_step, cgrid_geometry_info *in,
                               cgrid_mesh_quality_info *q) {
  cgrid_geometry geom;
  cgrid_model_geometry_at(cgrid_case_model(c), k, &geom);
  cgrid_geometry_get_info(geom, in);
  return cgrid_case_mesh_quality(c, geom, max_step, q);
}

int cli_mesh_quality(cgrid_case c, const char *cmd, int allow_inverted) {
  cgrid_model m = cgrid_case_model(c);
  int ngeoms, rc = CLI_OK;
  cgrid_model_num_geometries(m, &ngeoms);
  for (int k = 0; k < ngeoms; k++) {
    cgrid_geometry_info in;
    cgrid_mesh_quality_info q;
    cgrid_status st = quality_at(c, k, 0, &in, &q);
    if (st) return cli_fail(cmd, in.name, st);
    if (!q.nelem) continue;
    if (!q.ninverted) {
      printf(
          "  geometry %s: %zu elements, none inverted; worst deformed/original measure %.4g "
          "(element %lld)\n",
          in.name, q.nelem, q.worst, (long long)q.worst_elem);
      continue;
    }
    fprintf(stderr, "cgrid %s: %sgeometry '%s': %zu of %zu elements inverted; the worst, ", cmd,
            allow_inverted ? "warning: " : "", in.name, q.ninverted, q.nelem);
    print_where(stderr, q.worst_elem, q.worst_kind, q.where, in.dim);
    fprintf(stderr, ", has deformed/original signed measure %.4g; %s\n", q.worst,
            allow_inverted ? "writing anyway (--allow-inverted)"
                           : "no output written (--allow-inverted writes anyway)");
    if (!allow_inverted) rc = CLI_USAGE;
  }
  return rc;
}

int cli_check_dv(cgrid_case c, const char *dv, int *warnings) {
  cgrid_model m = cgrid_case_model(c);
  int ndv, ngeoms;
  cgrid_model_num_dvs(m, &ndv);
  cgrid_model_num_geometries(m, &ngeoms);
  double *D = calloc(ndv ? ndv : 1, sizeof(double));
  cgrid_status st = D ? cgrid_model_build(m) : CGRID_ERR_OUT_OF_MEMORY;
  if (!st) st = cgrid_model_read_dv(m, dv, D, ndv);
  if (!st) st = cgrid_model_deform(m, D, ndv);
  free(D);
  if (st) return cli_fail("check", dv, st);
  printf("design vector %s (steps t along t D, deformation being linear in D):\n", dv);
  for (int k = 0; k < ngeoms; k++) {
    cgrid_geometry_info in;
    cgrid_mesh_quality_info q;
    if ((st = quality_at(c, k, CHECK_MAX_STEP, &in, &q))) return cli_fail("check", in.name, st);
    if (!q.nelem) {
      printf("    geometry %s: no elements to rate (curves and point sets have none)\n", in.name);
      continue;
    }
    printf(
        "    geometry %s: at t = 1 worst deformed/original measure %.4g, %zu of %zu elements "
        "inverted; ",
        in.name, q.worst, q.ninverted, q.nelem);
    if (q.step_elem < 0) {
      printf("no element inverts for t up to %g\n", CHECK_MAX_STEP);
      continue;
    }
    printf("the first inverts at t = %.6g: ", q.step);
    print_where(stdout, q.step_elem, q.step_kind, q.step_where, in.dim);
    printf("\n");
    if (q.ninverted) {
      printf("  warning: geometry %s: the design vector inverts %zu element(s), the worst ",
             in.name, q.ninverted);
      print_where(stdout, q.worst_elem, q.worst_kind, q.where, in.dim);
      printf(" (deformed/original %.4g); cgrid deform refuses it\n", q.worst);
      (*warnings)++;
    }
  }
  return CLI_OK;
}
