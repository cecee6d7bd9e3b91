/* cgrid check / build / deform: the case-file commands. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

typedef struct {
  int tty;
  char stage[64];
  int last_pct;
} progress;

/* A bar on a terminal, a line per 10 % otherwise. */
static void on_progress(const char *stage, double frac, void *user) {
  progress *p = user;
  int pct = (int)floor(100 * frac + 0.5);
  if (strcmp(p->stage, stage)) {
    snprintf(p->stage, sizeof p->stage, "%s", stage);
    p->last_pct = -100;
  }
  if (p->tty) {
    int w = 30, fill = pct * w / 100;
    fprintf(stderr, "\r  table %-16s [%.*s%*s] %3d%%", stage, fill,
            "##############################", w - fill, "", pct);
    if (pct >= 100) fputc('\n', stderr);
  } else if (pct >= p->last_pct + 10 || (pct == 100 && p->last_pct != 100)) {
    fprintf(stderr, "  table %s: %d%%\n", stage, pct);
    p->last_pct = pct;
  }
  fflush(stderr);
}

typedef struct {
  const char *cmd, *case_path, *device, *dv, *out;
  int in_place;
  int allow_inverted;
} args;

/* want_dv: 0 neither, 1 --dv, -o and --allow-inverted (deform), 2 --dv only (check) */
static int parse(int argc, char **argv, args *a, int want_dv, const char *help) {
  const char *v;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
      fputs(help, stdout);
      return -1;
    }
    if ((v = cli_opt(argc, argv, &i, "--device"))) a->device = v;
    else if (want_dv && (v = cli_opt(argc, argv, &i, "--dv"))) a->dv = v;
    else if (want_dv == 1 &&
             ((v = cli_opt(argc, argv, &i, "-o")) || (v = cli_opt(argc, argv, &i, "--output"))))
      a->out = v;
    else if (want_dv == 1 && !strcmp(argv[i], "--in-place")) a->in_place = 1;
    else if (want_dv == 1 && !strcmp(argv[i], "--allow-inverted"))
      a->allow_inverted = 1;
    else if (argv[i][0] == '-') {
      fprintf(stderr, "cgrid %s: unknown option '%s' (see cgrid %s --help)\n", a->cmd, argv[i],
              a->cmd);
      return CLI_USAGE;
    } else if (!a->case_path) a->case_path = argv[i];
    else {
      fprintf(stderr, "cgrid %s: unexpected argument '%s'\n", a->cmd, argv[i]);
      return CLI_USAGE;
    }
  }
  if (!a->case_path) {
    fprintf(stderr, "cgrid %s: missing CASE file (see cgrid %s --help)\n", a->cmd, a->cmd);
    return CLI_USAGE;
  }
  return 0;
}

int cli_check(int argc, char **argv) {
  args a = {.cmd = "check"};
  int rc = parse(argc, argv, &a, 2,
                 "usage: cgrid check CASE [--dv FILE] [--device D]\n\nValidates the case file, "
                 "lists the design-variable names (a line per face or\nlattice index; more than 12 "
                 "as ranges, e.g. box.jmin.{0, 2..29}), locates every\ngeometry point and reports "
                 "per grid and geometry: points inside, on a face and\noutside, fixed nodes, design "
                 "variables and the table size. Warns about points\nthat nothing moves (outside "
                 "every grid and FFD box that moves them; not for\na geometry held with 'moves: "
                 "false'), and nearly degenerate cells.\nWith --dv it also builds the tables and "
                 "reports, per mesh with elements, the\nelement quality at the design vector D and "
                 "the largest step t (up to 100)\nsuch that t D inverts no element (exact: "
                 "deformation is linear in D).\nExit 0: valid; 2: bad input; 1: failure.\n");
  if (rc) return rc < 0 ? CLI_OK : rc;
  cgrid_case c;
  cgrid_status st = cgrid_case_load(a.case_path, a.device, &c);
  if (st) return cli_fail("check", NULL, st);
  cgrid_model m = cgrid_case_model(c);
  if ((st = cgrid_model_prepare(m))) {
    rc = cli_fail("check", a.case_path, st);
    cgrid_case_destroy(&c);
    return rc;
  }
  int ngrids, ngeoms, ndv, warnings = 0;
  cgrid_model_num_grids(m, &ngrids);
  cgrid_model_num_geometries(m, &ngeoms);
  cgrid_model_num_dvs(m, &ndv);
  printf("case %s: %d control grid(s), %d geometr%s, %d design variables, device %s\n",
         a.case_path, ngrids, ngeoms, ngeoms == 1 ? "y" : "ies", ndv,
         cgrid_context_device_name(cgrid_case_context(c)));
  cli_print_dv_names(stdout, m, 78);
  size_t table_bytes = 0;
  for (int i = 0; i < ngrids; i++) {
    cgrid_grid g;
    cgrid_grid_info gi;
    cgrid_model_grid_at(m, i, &g);
    cgrid_grid_get_info(g, &gi);
    size_t bytes = gi.nnodes * (size_t)gi.ndesign * gi.dim * sizeof(double);
    double q;
    size_t worst;
    cgrid_grid_quality(g, &q, &worst);
    int tfree = 0, copies = 0;
    cgrid_grid_table_free(g, &tfree);
    cgrid_grid src = g;
    cgrid_grid_table_source(g, &src);
    for (int j = i + 1; j < ngrids && src == g; j++) { /* a row's first grid: its copies */
      cgrid_grid o, os;
      cgrid_model_grid_at(m, j, &o);
      copies += cgrid_grid_table_source(o, &os) == CGRID_SUCCESS && os == g;
    }
    char table[160];
    if (src != g) { /* one table a row, counted once */
      cgrid_grid_info si;
      cgrid_grid_get_info(src, &si);
      snprintf(table, sizeof table, "table shared with %s", si.name);
    } else {
      table_bytes += bytes;
      snprintf(table, sizeof table, "table %zu bytes%s", bytes, tfree ? " (runs table-free)" : "");
    }
    printf("  grid %s: %dx%d%s%.0d nodes, %d design points, %s, worst cell %zu "
           "(Jacobian ratio %.3f)\n", gi.name, gi.n[0], gi.n[1], gi.dim == 3 ? "x" : "",
           gi.dim == 3 ? gi.n[2] : 0, gi.ndesign, table, worst, q);
    if (copies)
      printf("  row %s: %d grids (%d copies), one shared table of %zu bytes\n", gi.name,
             copies + 1, copies, bytes);
    if (q < 0.05) {
      printf("  warning: grid %s: cell %zu is nearly degenerate (smallest/largest corner "
             "Jacobian %.3g < 0.05)\n", gi.name, worst, q);
      warnings++;
    }
    for (int k = 0; k < ngeoms; k++) {
      cgrid_geometry geom;
      cgrid_model_geometry_at(m, k, &geom);
      cgrid_location_report r;
      if (cgrid_model_location_report(m, g, geom, &r) != CGRID_SUCCESS) continue;
      cgrid_geometry_info in;
      cgrid_geometry_get_info(geom, &in);
      printf("    geometry %s: %zu inside, %zu on a face, %zu outside; %zu fixed nodes\n", in.name,
             r.inside, r.on_face, r.outside, r.fixed_nodes);
    }
  }
  for (int k = 0; k < ngeoms; k++) {
    cgrid_geometry geom;
    cgrid_model_geometry_at(m, k, &geom);
    cgrid_geometry_info in;
    cgrid_geometry_get_info(geom, &in);
    size_t un;
    int held = 0; /* moves: false everywhere: the user's choice, no warning */
    cgrid_model_unmoved_points(m, geom, &un);
    cgrid_model_geometry_held(m, geom, &held);
    if (un && !held) {
      printf(
          "  warning: geometry %s: %zu of %zu points lie outside every grid and FFD box "
          "that moves it and do not move (right for a far field beyond a grid's fixed faces; "
          "else let a grid or box hold them)\n",
          in.name, un, in.npts);
      warnings++;
    }
  }
  for (int i = 0; i < ngrids; i++) { /* a copy (grid@k) that holds no point moves nothing */
    cgrid_grid g;
    cgrid_grid_info gi;
    cgrid_model_grid_at(m, i, &g);
    cgrid_grid_get_info(g, &gi);
    const char *at = strrchr(gi.name, '@');
    size_t held = 0;
    for (int k = 0; k < ngeoms && at; k++) {
      cgrid_geometry geom;
      cgrid_location_report r;
      cgrid_model_geometry_at(m, k, &geom);
      if (cgrid_model_location_report(m, g, geom, &r) == CGRID_SUCCESS) held += r.inside + r.on_face;
    }
    if (at && !held) {
      printf("  warning: copy '%s' carries no geometry, so it moves nothing (turn geometries with "
             "it by 'copies: {geometries: [...]}')\n", gi.name);
      warnings++;
    }
  }
  unsigned char *blocked = calloc(ndv ? ndv : 1, 1);
  size_t nblocked = 0;
  if (blocked && cgrid_model_blocked_dvs(m, blocked, ndv, &nblocked) == CGRID_SUCCESS && nblocked) {
    printf("  warning: %zu design variable(s) move no point: fixed nodes (fixed faces or fixed "
           "points) cut them off from every geometry they should move:", nblocked);
    for (int k = 0, shown = 0; k < ndv && shown < 12; k++)
      if (blocked[k]) {
        const char *nm;
        cgrid_model_dv_name(m, k, &nm);
        printf(" %s", nm);
        shown++;
      }
    printf("%s\n", nblocked > 12 ? " ..." : "");
    warnings++;
  }
  free(blocked);
  if (a.dv && (rc = cli_check_dv(c, a.dv, &warnings))) {
    cgrid_case_destroy(&c);
    return rc;
  }
  printf("tables: %zu bytes in all; %d warning(s)\n", table_bytes, warnings);
  cgrid_case_destroy(&c);
  return CLI_OK;
}

static cgrid_case load(const args *a, int *rc) {
  cgrid_case c;
  cgrid_status st = cgrid_case_load(a->case_path, a->device, &c);
  if (st) *rc = cli_fail(a->cmd, NULL, st);
  return st ? NULL : c;
}

/* Build a loaded case with progress; 0 or the exit code (c destroyed). */
static int build(const args *a, cgrid_case *c, double *t_build) {
  progress p = {isatty(2), "", -100};
  cgrid_model m = cgrid_case_model(*c);
  cgrid_model_set_progress(m, on_progress, &p);
  double t0 = now();
  cgrid_status st = cgrid_model_build(m);
  *t_build = now() - t0;
  cgrid_model_set_progress(m, NULL, NULL);
  if (!st) return CLI_OK;
  int rc = cli_fail(a->cmd, a->case_path, st);
  cgrid_case_destroy(c);
  return rc;
}

/* Load and build a case with progress; NULL on failure (rc set). */
static cgrid_case load_built(const args *a, int *rc, double *t_build) {
  cgrid_case c = load(a, rc);
  if (c && (*rc = build(a, &c, t_build))) return NULL;
  return c;
}

int cli_build(int argc, char **argv) {
  args a = {.cmd = "build"};
  int rc = parse(argc, argv, &a, 0,
                 "usage: cgrid build CASE [--device D]\n\nBuilds the sensitivity tables of every "
                 "control grid (one batched smoothing\nsolve per grid), with a progress bar on a "
                 "terminal and plain lines otherwise.\n");
  if (rc) return rc < 0 ? CLI_OK : rc;
  double tb;
  cgrid_case c = load_built(&a, &rc, &tb);
  if (!c) return rc;
  int ndv, ng;
  cgrid_model mm = cgrid_case_model(c);
  cgrid_model_num_dvs(mm, &ndv);
  printf("built %s: %d design variables in %.3f s on %s\n", a.case_path, ndv, tb,
         cgrid_context_device_name(cgrid_case_context(c)));
  int ngrid;
  cgrid_model_num_grids(mm, &ngrid);
  for (int i = 0; i < ngrid; i++) { /* which grids run without a table */
    cgrid_grid g;
    cgrid_grid_info gi;
    int tf = 0;
    cgrid_model_grid_at(mm, i, &g);
    cgrid_grid_get_info(g, &gi);
    cgrid_grid_table_free(g, &tf);
    if (tf) printf("  grid %s: table-free (one solve per deform, one adjoint solve per VJP)\n", gi.name);
  }
  /* bounds helper: how far each variable can move any point per unit */
  cgrid_model_num_geometries(mm, &ng);
  double *reach = calloc(ndv ? ndv : 1, sizeof(double)), *best = calloc(ndv ? ndv : 1, sizeof(double));
  for (int k = 0; k < ng && reach && best; k++) {
    cgrid_geometry geom;
    cgrid_model_geometry_at(mm, k, &geom);
    if (cgrid_model_dv_reach(mm, geom, reach, ndv) != CGRID_SUCCESS) break;
    for (int q = 0; q < ndv; q++)
      if (reach[q] > best[q]) best[q] = reach[q];
  }
  if (best && ndv) {
    printf("largest point displacement per unit change (for choosing bounds):\n");
    for (int q = 0; q < ndv; q++) {
      const char *nm;
      cgrid_model_dv_name(mm, q, &nm);
      printf("  %-28s %.6g\n", nm, best[q]);
    }
  }
  free(reach);
  free(best);
  cgrid_case_destroy(&c);
  return CLI_OK;
}

/* The output set of deform: the case's inputs and the DV file against every
 * file it would write into a->out, refused before any work on a clash. */
static int declare_outputs(const args *a, cgrid_case c, cgrid_outset *os) {
  int rc = cli_outset_new(a->cmd, c, a->in_place, os);
  if (rc) return rc;
  cgrid_status st = cgrid_outset_add_input(*os, a->dv);
  if (!st) st = cgrid_case_declare_outputs(c, a->out, *os);
  if (!st) return CLI_OK;
  cgrid_outset_destroy(os);
  return cli_fail(a->cmd, a->out, st);
}

/* Every output to a temporary, then all renamed at once (or none). */
static int write_outputs(const args *a, cgrid_case c, cgrid_outset *os) {
  cgrid_status st = cgrid_case_write_into(c, a->out, *os);
  if (!st) return cli_commit(a->cmd, os, 1);
  cgrid_outset_destroy(os);
  return cli_fail(a->cmd, a->out, st);
}

int cli_deform(int argc, char **argv) {
  args a = {.cmd = "deform"};
  int rc = parse(argc, argv, &a, 1,
                 "usage: cgrid deform CASE --dv FILE -o DIR [--allow-inverted] [--in-place]\n"
                 "                    [--device D]\n\n"
                 "Builds the tables, applies the design vector in FILE (one value per line, or\n"
                 "'name value' per line; '#' comments) and writes every deformed geometry in\nits "
                 "input format and as VTK, plus every control grid with its perturbation,\ninto "
                 "DIR: all files or none (docs/output-safety.md). An output that is an\ninput file "
                 "(case, geometry, grid, .prm, DV file) is refused with exit 2\nbefore any work, "
                 "unless --in-place.\n\nEvery element of every mesh is checked "
                 "first: its signed area or volume at\neach corner, deformed over original. An "
                 "element whose sign flips (ratio <= 0)\nis an error (exit 2) that names the "
                 "geometry, the element, its place and the\nratio, and nothing is written; "
                 "--allow-inverted writes anyway with a warning.\n");
  if (rc) return rc < 0 ? CLI_OK : rc;
  if (!a.dv || !a.out) {
    fprintf(stderr, "cgrid deform: needs --dv FILE and -o DIR (see cgrid deform --help)\n");
    return CLI_USAGE;
  }
  struct stat sb;
  if (stat(a.out, &sb) == 0 && !S_ISDIR(sb.st_mode)) {
    fprintf(stderr, "cgrid deform: -o %s: not a folder (deform writes a folder of files)\n", a.out);
    return CLI_USAGE;
  }
  double tb = 0, td = 0;
  cgrid_outset os = NULL;
  cgrid_case c = load(&a, &rc);
  if (!c) return rc;
  double *D = NULL;
  cgrid_model m = cgrid_case_model(c);
  int ndv = 0;
  if (!(rc = declare_outputs(&a, c, &os))) { /* names and bounds need no table */
    cgrid_status st = cgrid_model_prepare(m);
    if (st) rc = cli_fail("deform", a.case_path, st);
  }
  if (!rc) {
    cgrid_model_num_dvs(m, &ndv);
    D = calloc(ndv ? ndv : 1, sizeof(double));
    cgrid_status st = D ? cgrid_model_read_dv(m, a.dv, D, ndv) : CGRID_ERR_OUT_OF_MEMORY;
    if (!st) st = cgrid_model_check_bounds(m, D, ndv);
    if (st) rc = cli_fail("deform", a.dv, st);
  }
  if (!rc && (rc = build(&a, &c, &tb))) { /* c destroyed */
    cgrid_outset_destroy(&os);
    free(D);
    return rc;
  }
  if (!rc) {
    cgrid_status st = cgrid_case_check(c, D, ndv);
    double t0 = now();
    if (!st) st = cgrid_model_deform(m, D, ndv);
    td = now() - t0;
    if (st) rc = cli_fail("deform", a.dv, st);
  }
  if (!rc) rc = cli_mesh_quality(c, "deform", a.allow_inverted); /* before any file is written */
  if (!rc) rc = write_outputs(&a, c, &os);
  if (!rc) /* only once every file is in place */
    printf("deformed %s with %s: %d design variables; build %.3f s, deform %.4f s\n",
           a.case_path, a.dv, ndv, tb, td);
  cgrid_outset_destroy(&os);
  free(D);
  cgrid_case_destroy(&c);
  return rc;
}
