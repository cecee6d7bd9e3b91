/* cgrid fit: the design vector that best matches target coordinates. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

/* A finite number >= 0 (below 1 when below1) for option opt; 0 when it is. */
static int parse_number(const char *v, const char *opt, int below1, double *x) {
  char *end;
  *x = strtod(v, &end);
  if (end == v || *end || !isfinite(*x) || *x < 0 || (below1 && *x >= 1)) {
    fprintf(stderr, "cgrid fit: %s expects a number %s, got '%s'\n", opt,
            below1 ? "in [0, 1)" : ">= 0", v);
    return 1;
  }
  return 0;
}

/* The fit's numbers: what was solved, J's rank and condition, the answer's
 * size beside the target's; a rank-deficient J is a warning naming the
 * variables that span its null space. */
static void print_report(cgrid_model m, const char *gname, const char *file, int ndv,
                         const cgrid_fit_opts *o, const cgrid_fit_info *fi) {
  char how[128];
  if (o->bounds)
    snprintf(how, sizeof how, "bounded (NLopt L-BFGS, no truncation)%s",
             o->tikhonov > 0 ? ", Tikhonov" : "");
  else if (o->tikhonov > 0 && o->rcond == CGRID_FIT_RCOND_AUTO)
    snprintf(how, sizeof how, "Tikhonov, no truncation");
  else
    snprintf(how, sizeof how, "%s SVD, singular values <= %g sigma_max dropped%s",
             o->rcond == 0 ? "untruncated" : "truncated", fi->rcond_used,
             o->tikhonov > 0 ? ", Tikhonov" : "");
  printf("fit %s to %s: %d design variables; %s\n", gname, file, ndv, how);
  printf(
      "  Jacobian: rank %d of %d (singular values > %g sigma_max = %.3e); condition %.3e "
      "over all, %.3e over the %d kept\n",
      fi->rank, ndv, CGRID_FIT_EPS_RANK, fi->sigma_max, fi->cond, fi->cond_kept, fi->kept);
  printf("  objective %.6e -> %.6e; RMS distance %.4e -> %.4e; RMS gradient %.2e\n", fi->obj0,
         fi->obj, fi->rms0, fi->rms, fi->rms_grad);
  printf("  max |D| %.4e; largest target displacement %.4e\n", fi->max_abs_d, fi->target_scale);
  if (fi->kept < fi->rank)
    printf("  dropped %d nonzero singular values (<= %.3e sigma_max; --rcond 0 keeps them)\n",
           fi->rank - fi->kept, fi->rcond_used);
  if (fi->nnull <= 0) return;
  fflush(stdout); /* the warning after the numbers it is about */
  fprintf(stderr,
          "cgrid fit: warning: Jacobian rank %d < %d design variables: %d directions of D "
          "move no point of '%s'; fixing these at 0 leaves none:",
          fi->rank, ndv, fi->nnull, gname);
  int nl = fi->nnull < CGRID_FIT_NULL_LIST ? fi->nnull : CGRID_FIT_NULL_LIST;
  for (int i = 0; i < nl; i++) {
    const char *name = "?";
    cgrid_model_dv_name(m, fi->null_dv[i], &name);
    fprintf(stderr, "%s %s", i ? "," : "", name);
  }
  if (fi->nnull > nl) fprintf(stderr, " (and %d more)", fi->nnull - nl);
  fprintf(stderr, "\n");
}

int cli_fit(int argc, char **argv) {
  const char *case_path = NULL, *target = NULL, *out = "fit-out", *device = NULL, *v;
  int in_place = 0;
  cgrid_fit_opts o;
  cgrid_fit_opts_default(&o);
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
      printf(
          "usage: cgrid fit CASE --target GEOMETRY=FILE [-o DIR] [--rcond R] [--tikhonov W]\n"
          "                 [--bounds] [--curve] [--in-place]\n\n"
          "Finds the design vector whose deformation of GEOMETRY best matches the points of\n"
          "FILE (same point count and order; any readable format), point to point, in the\n"
          "least-squares sense. The deformation is linear in D: this is the SVD of the\n"
          "Jacobian J (LAPACK dgesvd), D the minimum-norm answer on the kept singular values.\n"
          "--rcond R: drop singular values <= R sigma_max (a truncated SVD; R in [0, 1),\n"
          "  default %g: a direction that moves the geometry a thousandth as much as the\n"
          "  strongest one would need D a thousand times its effect). R = 0 keeps all\n"
          "  nonzero ones (> %g sigma_max): the unregularized answer, which may be huge,\n"
          "  and the one that meets a target made exactly by some D.\n"
          "--tikhonov W: minimize |x - target|^2 + W |D|^2; no truncation unless --rcond.\n"
          "--bounds: keep the case's design-variable bounds (NLopt L-BFGS on the full\n"
          "  quadratic, no truncation: give finite bounds or --tikhonov).\n"
          "--curve: FILE is sampled differently (a 2-D polyline in point order, a 3-D\n"
          "  point cloud) and the distance of every point to it is minimized.\n"
          "Prints J's numerical rank (singular values > %g sigma_max), its condition number\n"
          "over all and over the kept singular values, the objective, the RMS distance before\n"
          "and after, the RMS gradient, and max |D| beside the largest target displacement\n"
          "(max over points of |target - original|). Warns when the rank is below the number\n"
          "of variables and names variables spanning the null space (column-pivoted QR of\n"
          "its singular vectors: fixing those at 0 leaves no null direction).\n"
          "Writes DIR/fit.dv (name value) and the fitted geometries, all files or none\n"
          "(docs/output-safety.md; an input file among them is refused with exit 2\n"
          "unless --in-place).\n",
          CGRID_FIT_RCOND, CGRID_FIT_EPS_RANK, CGRID_FIT_EPS_RANK);
      return CLI_OK;
    }
    if ((v = cli_opt(argc, argv, &i, "--target"))) target = v;
    else if ((v = cli_opt(argc, argv, &i, "-o")) || (v = cli_opt(argc, argv, &i, "--output"))) out = v;
    else if ((v = cli_opt(argc, argv, &i, "--device"))) device = v;
    else if ((v = cli_opt(argc, argv, &i, "--tikhonov"))) {
      if (parse_number(v, "--tikhonov", 0, &o.tikhonov)) return CLI_USAGE;
    } else if ((v = cli_opt(argc, argv, &i, "--rcond"))) {
      if (parse_number(v, "--rcond", 1, &o.rcond)) return CLI_USAGE;
    } else if (!strcmp(argv[i], "--bounds")) o.bounds = 1;
    else if (!strcmp(argv[i], "--curve")) o.curve = 1;
    else if (!strcmp(argv[i], "--in-place")) in_place = 1;
    else if (argv[i][0] == '-') {
      fprintf(stderr, "cgrid fit: unknown option '%s'\n", argv[i]);
      return CLI_USAGE;
    } else case_path = argv[i];
  }
  if (o.bounds && o.rcond != CGRID_FIT_RCOND_AUTO) {
    fprintf(stderr, "cgrid fit: --rcond truncates the unbounded solve; --bounds has none\n");
    return CLI_USAGE;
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
  print_report(m, gname, eq + 1, ndv, &o, &fi);
  printf("  wrote %s and the fitted geometries in %s\n", path, out);
done:
  free(D);
  cgrid_mesh_destroy(&t);
  cgrid_outset_destroy(&os);
  cgrid_case_destroy(&c);
  return rc;
}
