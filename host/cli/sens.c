/* cgrid jacobian / cgrid vjp: sensitivities of a case's geometry. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

typedef struct {
  const char *cmd, *case_path, *device, *out, *geometry, *seed, *format;
  int in_place;
} sargs;

static int parse(int argc, char **argv, sargs *a, const char *help) {
  const char *v;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
      fputs(help, stdout);
      return -1;
    }
    if ((v = cli_opt(argc, argv, &i, "--device"))) a->device = v;
    else if ((v = cli_opt(argc, argv, &i, "-o")) || (v = cli_opt(argc, argv, &i, "--output")))
      a->out = v;
    else if ((v = cli_opt(argc, argv, &i, "--geometry"))) a->geometry = v;
    else if ((v = cli_opt(argc, argv, &i, "--seed"))) a->seed = v;
    else if ((v = cli_opt(argc, argv, &i, "--format"))) a->format = v;
    else if (!strcmp(argv[i], "--in-place"))
      a->in_place = 1;
    else if (argv[i][0] == '-') {
      fprintf(stderr, "cgrid %s: unknown option '%s'\n", a->cmd, argv[i]);
      return CLI_USAGE;
    } else if (!a->case_path) a->case_path = argv[i];
    else {
      fprintf(stderr, "cgrid %s: unexpected argument '%s'\n", a->cmd, argv[i]);
      return CLI_USAGE;
    }
  }
  if (!a->case_path || !a->out) {
    fprintf(stderr, "cgrid %s: needs CASE and -o FILE (see cgrid %s --help)\n", a->cmd, a->cmd);
    return CLI_USAGE;
  }
  return 0;
}

/* The Jacobian's format: --format, else by -o's extension; 0 or the exit
 * code of an unknown one (printed). */
static int jacobian_format(const sargs *a, const char **out) {
  const char *fmt = a->format;
  if (!fmt) {
    const char *dot = strrchr(a->out, '.'), *slash = strrchr(a->out, '/');
    if (dot && slash > dot) dot = NULL;
    fmt = !dot ? "" : !strcmp(dot, ".npy") ? "npy" : !strcmp(dot, ".csv") ? "csv"
          : !strcmp(dot, ".coo") ? "sparse" : "";
    if (!*fmt) {
      fprintf(stderr, "cgrid jacobian: -o %s: expected a name ending in .npy, .csv or .coo (or "
              "--format npy, csv or sparse), got %s%s%s\n", a->out, dot ? "'" : "no extension",
              dot ? dot : "", dot ? "'" : "");
      return CLI_USAGE;
    }
  } else if (strcmp(fmt, "npy") && strcmp(fmt, "csv") && strcmp(fmt, "sparse")) {
    fprintf(stderr, "cgrid jacobian: --format: expected npy, csv or sparse, got '%s'\n", fmt);
    return CLI_USAGE;
  }
  *out = fmt;
  return CLI_OK;
}

/* Load; declare the output against the case's inputs (and the seed) before
 * any work; the Jacobian's format (fmt not NULL); build; pick the geometry
 * (the only one, or --geometry). */
static int setup(const sargs *a, cgrid_case *c, cgrid_outset *os, cgrid_geometry *geom,
                 const char **fmt) {
  cgrid_status st = cgrid_case_load(a->case_path, a->device, c);
  if (st) return cli_fail(a->cmd, NULL, st);
  int rc = cli_outset_new(a->cmd, *c, a->in_place, os);
  if (rc) return rc;
  if (a->seed) st = cgrid_outset_add_input(*os, a->seed);
  if (!st) st = cgrid_outset_add(*os, a->out);
  if (st) return cli_fail(a->cmd, a->out, st);
  const char *tmp; /* a clash found only by the temporary (new/../input) comes first */
  if (fmt && ((rc = cli_temp(a->cmd, *os, a->out, &tmp)) || (rc = jacobian_format(a, fmt))))
    return rc;
  if ((st = cgrid_model_build(cgrid_case_model(*c)))) return cli_fail(a->cmd, NULL, st);
  cgrid_model m = cgrid_case_model(*c);
  int ng;
  cgrid_model_num_geometries(m, &ng);
  if (a->geometry) st = cgrid_model_find_geometry(m, a->geometry, geom);
  else if (ng == 1) st = cgrid_model_geometry_at(m, 0, geom);
  else {
    fprintf(stderr, "cgrid %s: the case has %d geometries; pick one with --geometry NAME\n",
            a->cmd, ng);
    return CLI_USAGE;
  }
  if (st) return cli_fail(a->cmd, NULL, st);
  return CLI_OK;
}

int cli_jacobian(int argc, char **argv) {
  sargs a = {"jacobian", NULL, NULL, NULL, NULL, NULL, NULL, 0};
  int rc = parse(argc, argv, &a,
                 "usage: cgrid jacobian CASE -o FILE [--geometry NAME] [--format F]\n\n"
                 "Writes dx/dD of a geometry, one row per point coordinate (point-major), one\n"
                 "column per design variable. Formats (by --format or the extension): npy\n"
                 "(.npy, NumPy float64 matrix), csv (.csv, with DV names), sparse (.coo: 'row\n"
                 "col value' for the nonzeros only, for points few variables touch); any other\n"
                 "extension without --format is refused (exit 2) before any work. Written to a\n"
                 "temporary and renamed (docs/output-safety.md); an input file as FILE is\n"
                 "refused (exit 2) unless --in-place.\n");
  if (rc) return rc < 0 ? CLI_OK : rc;
  cgrid_case c = NULL;
  cgrid_outset os = NULL;
  cgrid_geometry geom;
  const char *fmt = NULL;
  if ((rc = setup(&a, &c, &os, &geom, &fmt))) {
    cgrid_outset_destroy(&os);
    cgrid_case_destroy(&c);
    return rc;
  }
  cgrid_model m = cgrid_case_model(c);
  cgrid_geometry_info in;
  cgrid_geometry_get_info(geom, &in);
  int ndv;
  cgrid_model_num_dvs(m, &ndv);
  size_t rows = in.npts * in.dim, n = rows * (size_t)ndv;
  double *J = calloc(n ? n : 1, sizeof(double));
  cgrid_status st = J ? cgrid_model_jacobian(m, geom, J, n) : CGRID_ERR_OUT_OF_MEMORY;
  size_t nnz = 0;
  for (size_t i = 0; i < n; i++) nnz += J[i] != 0;
  const char *tmp = NULL;
  if (!st && (rc = cli_temp("jacobian", os, a.out, &tmp))) st = CGRID_ERR_WRITE;
  if (!st && !strcmp(fmt, "npy"))
    st = cgrid_write_npy(tmp, rows, (size_t)ndv, J);
  else if (!st && (!strcmp(fmt, "csv") || !strcmp(fmt, "sparse"))) {
    FILE *f = fopen(tmp, "w");
    if (!f)
      st = CGRID_ERR_WRITE;
    else {
      int csv = !strcmp(fmt, "csv");
      if (csv) fprintf(f, "row,point,component");
      else fprintf(f, "# cgrid Jacobian of %s: rows %zu cols %d nnz %zu (0-based row col value)\n# columns:",
                   in.name, rows, ndv, nnz);
      for (int k = 0; k < ndv; k++) {
        const char *nm;
        cgrid_model_dv_name(m, k, &nm);
        fprintf(f, csv ? ",%s" : " %s", nm);
      }
      fputc('\n', f);
      for (size_t r = 0; r < rows; r++) {
        if (csv) fprintf(f, "%zu,%zu,%c", r, r / in.dim, "xyz"[r % in.dim]);
        for (int k = 0; k < ndv; k++) {
          double v = J[r * ndv + k];
          if (csv) fprintf(f, ",%.17g", v);
          else if (v != 0) fprintf(f, "%zu %d %.17g\n", r, k, v);
        }
        if (csv) fputc('\n', f);
      }
      int bad = ferror(f);
      bad |= fclose(f) != 0;
      if (bad) st = CGRID_ERR_WRITE;
    }
    if (st) {
      fprintf(stderr, "cgrid jacobian: cannot write %s: %s\n", a.out, strerror(errno));
      rc = CLI_FAIL;
    }
  }
  if (!st && !rc) rc = cli_commit("jacobian", &os, 0);
  if (st && !rc) rc = cli_fail("jacobian", a.out, st);
  if (!rc)
    printf("jacobian of %s: %zu x %d, %zu nonzeros (%.1f %%), written to %s\n", in.name, rows, ndv,
           nnz, n ? 100.0 * nnz / n : 0.0, a.out);
  free(J);
  cgrid_outset_destroy(&os);
  cgrid_case_destroy(&c);
  return rc;
}

int cli_vjp(int argc, char **argv) {
  sargs a = {"vjp", NULL, NULL, NULL, NULL, NULL, NULL, 0};
  int rc = parse(argc, argv, &a,
                 "usage: cgrid vjp CASE --seed FILE -o FILE [--geometry NAME]\n\n"
                 "Reverse product dF/dD = J^T dF/dx for an adjoint solver: the seed has one\n"
                 "'dF/dx dF/dy [dF/dz]' row per geometry point ('#' comments); the output has\n"
                 "one 'name value' line per design variable (a design-vector file), written\n"
                 "to a temporary and renamed; an input file as FILE is refused (exit 2)\n"
                 "unless --in-place.\n");
  if (rc) return rc < 0 ? CLI_OK : rc;
  if (!a.seed) {
    fprintf(stderr, "cgrid vjp: needs --seed FILE\n");
    return CLI_USAGE;
  }
  cgrid_case c = NULL;
  cgrid_outset os = NULL;
  cgrid_geometry geom;
  if ((rc = setup(&a, &c, &os, &geom, NULL))) {
    cgrid_outset_destroy(&os);
    cgrid_case_destroy(&c);
    return rc;
  }
  cgrid_model m = cgrid_case_model(c);
  cgrid_geometry_info in;
  cgrid_geometry_get_info(geom, &in);
  cgrid_mesh seed = NULL;
  cgrid_status st = cgrid_mesh_read(a.seed, CGRID_FMT_POINTS, in.dim, &seed);
  cgrid_mesh_info si;
  const double *u = NULL;
  if (!st) {
    cgrid_mesh_get_info(seed, &si);
    cgrid_mesh_coords(seed, &u);
    if (si.npts != in.npts || si.dim != in.dim) {
      fprintf(stderr, "cgrid vjp: %s has %zu rows of %d values; geometry '%s' needs %zu rows of %d\n",
              a.seed, si.npts, si.dim, in.name, in.npts, in.dim);
      cgrid_mesh_destroy(&seed);
      cgrid_outset_destroy(&os);
      cgrid_case_destroy(&c);
      return CLI_USAGE;
    }
  }
  int ndv;
  cgrid_model_num_dvs(m, &ndv);
  double *g = calloc(ndv ? ndv : 1, sizeof(double));
  if (!st) st = cgrid_model_vjp(m, 1, &geom, &u, g, ndv);
  if (!st) {
    char comment[512];
    snprintf(comment, sizeof comment, "cgrid vjp: dF/dD for %s from %s", in.name, a.seed);
    const char *tmp;
    rc = cli_temp("vjp", os, a.out, &tmp);
    if (!rc && cli_write_dv(tmp, m, g, comment)) {
      fprintf(stderr, "cgrid vjp: cannot write %s: %s\n", a.out, strerror(errno));
      rc = CLI_FAIL;
    }
    if (!rc && !(rc = cli_commit("vjp", &os, 0)))
      printf("vjp of %s: %d design variables written to %s\n", in.name, ndv, a.out);
  } else rc = cli_fail("vjp", NULL, st);
  free(g);
  cgrid_outset_destroy(&os);
  cgrid_mesh_destroy(&seed);
  cgrid_case_destroy(&c);
  return rc;
}
