/* cgrid plot: a picture of a case, as built or deformed by a design
 * vector; and cli_plot_model (cli.h), the picture of a whole model. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <time.h>

#include "picture.h"

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

/* A 2-D model's picture: its 2-D grids and geometries. */
static int plot_2d(cgrid_model m, const char *png, const cli_plot_opts *o) {
  int ng = 0, nk = 0, rc = CLI_OK;
  cgrid_model_num_grids(m, &ng);
  cgrid_model_num_geometries(m, &nk);
  cgrid_grid *grids = calloc(ng + 1, sizeof *grids);
  cgrid_geometry *geoms = calloc(nk + 1, sizeof *geoms);
  cli_scene_2d s = {0, 0, grids, geoms, o->title, o->width};
  for (int i = 0; grids && i < ng; i++) {
    cgrid_grid_info gi;
    if (!cgrid_model_grid_at(m, i, &grids[s.ngrids]) &&
        !cgrid_grid_get_info(grids[s.ngrids], &gi) && gi.dim == 2)
      s.ngrids++;
  }
  for (int k = 0; geoms && k < nk; k++) {
    cgrid_geometry_info in;
    if (!cgrid_model_geometry_at(m, k, &geoms[s.ngeoms]) &&
        !cgrid_geometry_get_info(geoms[s.ngeoms], &in) && in.dim == 2)
      s.ngeoms++;
  }
  if (!grids || !geoms) {
    fprintf(stderr, "cgrid: picture: out of memory\n");
    rc = CLI_FAIL;
  } else
    rc = cli_picture_scene_2d(png, &s);
  free(grids);
  free(geoms);
  return rc;
}

/* 3-D when any grid or geometry is. */
static int model_dim(cgrid_model m) {
  int ng = 0, nk = 0;
  cgrid_model_num_grids(m, &ng);
  cgrid_model_num_geometries(m, &nk);
  for (int i = 0; i < ng; i++) {
    cgrid_grid g;
    cgrid_grid_info gi;
    if (!cgrid_model_grid_at(m, i, &g) && !cgrid_grid_get_info(g, &gi) && gi.dim == 3) return 3;
  }
  for (int k = 0; k < nk; k++) {
    cgrid_geometry g;
    cgrid_geometry_info in;
    if (!cgrid_model_geometry_at(m, k, &g) && !cgrid_geometry_get_info(g, &in) && in.dim == 3)
      return 3;
  }
  return 2;
}

int cli_plot_model(cgrid_model m, const char *png, const cli_plot_opts *opts) {
  cli_plot_opts o = {0, CLI_PLOT_AZIMUTH, CLI_PLOT_ELEVATION, NULL, 0, NULL};
  if (opts) o = *opts;
  if (o.width <= 0) o.width = 1200;
  return model_dim(m) == 3 ? cli_picture_3d(png, m, &o) : plot_2d(m, png, &o);
}

#define STR_(x) #x
#define STR(x) STR_(x)
static const char help[] =
    "usage: cgrid plot CASE [--dv FILE] -o FILE.png [--azimuth DEG] [--elevation DEG]\n"
    "                  [--width PX] [--grids] [--title TEXT] [--device D]\n"
    "\n"
    "Loads and builds the case, deforms it by the design vector in FILE (read as\n"
    "cgrid deform reads it: one value per line, or 'name value' per line, '#'\n"
    "comments; bounds checked, the case's checks: not) or, without --dv, draws\n"
    "it as built, and writes a PNG picture of every control grid and geometry.\n"
    "A case with any 3-D grid or geometry is drawn in 3-D (its 2-D parts left\n"
    "out), else in 2-D. Colours: viridis from 0 to the largest value, whose\n"
    "scale the colour bar at the right gives.\n"
    "\n"
    "2-D: contours of |perturbation| on every control grid with its grid lines,\n"
    "every geometry before (dashed black) and after (solid colour), axes x and\n"
    "y at equal scale with ticks and numbers, a legend and a colour bar of\n"
    "|perturbation|. Curves are drawn in point order, segment cells as\n"
    "segments, a mesh of triangles or quads as its boundary over its cell edges\n"
    "(thin, grey, translucent: the contours show through), and point sets\n"
    "without cells that do not form a curve as dots.\n"
    "\n"
    "3-D: an orthographic view with y up; surface cells (triangles, quads)\n"
    "filled with Lambert shading and sorted back to front (painter's\n"
    "algorithm), segment cells as lines, points without such cells as dots, all\n"
    "coloured by |displacement| (grey when nothing moved), a colour bar of\n"
    "|displacement|, an axis triad and the view's angles.\n"
    "\n"
    "options:\n"
    "  -o, --output FILE.png  the picture (refused with exit 2 if it is an input\n"
    "                       file of the case or the --dv file; written as a whole\n"
    "                       or not at all, docs/output-safety.md)\n"
    "  --dv FILE            design vector (default: none, the case as built)\n"
    "  --azimuth DEG        3-D: viewer turned about y from +z towards +x\n"

    "                       (default " STR(CLI_PLOT_AZIMUTH) "; 0 with elevation 0 looks along -z,\n"
    "                       x right, y up, as 2-D pictures do)\n"
    "  --elevation DEG      3-D: viewer raised above the x-z plane, -90..90\n"
    "                       (default " STR(CLI_PLOT_ELEVATION) "; 90 looks straight down)\n"
    "                       A 2-D case ignores --azimuth and --elevation, with a\n"
    "                       warning on stderr.\n"
    "  --width PX           picture width, 200..8000 (default 1200); the height\n"
    "                       follows the drawing's shape, text scales with it\n"
    "  --grids              3-D: also the lines on every control grid's faces\n"
    "                       (2-D pictures always show the grid lines)\n"
    "  --title TEXT         title line (default: the case and the --dv file)\n"
    "  --device D           as for every command; $CGRID_DEVICE otherwise\n"
    "\n"
    "Prints the time of build and deform and of the picture, then the file.\n"
    "Exit 0: written; 2: bad option, case or design vector, or an output that\n"
    "is an input; 1: failure (device, disk). More in docs/plot.md.\n";

typedef struct {
  const char *case_path, *dv, *out, *device, *title;
  cli_plot_opts o;
  int view_set[2]; /* --azimuth, --elevation given */
} pargs;

/* A number in [lo, hi] for option opt; 0 or CLI_USAGE with a message. */
static int number(const char *opt, const char *v, double lo, double hi, double *out) {
  char *end;
  double x = strtod(v, &end);
  if (end != v && !*end && isfinite(x) && x >= lo && x <= hi) {
    *out = x;
    return 0;
  }
  fprintf(stderr, "cgrid plot: %s: expected a number in [%g, %g], got '%s'\n", opt, lo, hi, v);
  return CLI_USAGE;
}

static int parse(int argc, char **argv, pargs *a) {
  const char *v;
  double w = 1200;
  int rc = 0;
  for (int i = 1; i < argc && !rc; i++) {
    if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
      fputs(help, stdout);
      return -1;
    }
    if ((v = cli_opt(argc, argv, &i, "--device")))
      a->device = v;
    else if ((v = cli_opt(argc, argv, &i, "--dv")))
      a->dv = v;
    else if ((v = cli_opt(argc, argv, &i, "-o")) || (v = cli_opt(argc, argv, &i, "--output")))
      a->out = v;
    else if ((v = cli_opt(argc, argv, &i, "--title")))
      a->title = v;
    else if ((v = cli_opt(argc, argv, &i, "--azimuth"))) {
      rc = number("--azimuth", v, -3600, 3600, &a->o.azimuth);
      a->view_set[0] = 1;
    } else if ((v = cli_opt(argc, argv, &i, "--elevation"))) {
      rc = number("--elevation", v, -90, 90, &a->o.elevation);
      a->view_set[1] = 1;
    }
    else if ((v = cli_opt(argc, argv, &i, "--width"))) {
      if (!(rc = number("--width", v, 200, 8000, &w)) && w != floor(w)) {
        fprintf(stderr, "cgrid plot: --width: expected a whole number of pixels, got '%s'\n", v);
        rc = CLI_USAGE;
      }
    } else if (!strcmp(argv[i], "--grids"))
      a->o.grids = 1;
    else if (argv[i][0] == '-') {
      fprintf(stderr, "cgrid plot: unknown option '%s' (see cgrid plot --help)\n", argv[i]);
      return CLI_USAGE;
    } else if (!a->case_path)
      a->case_path = argv[i];
    else {
      fprintf(stderr, "cgrid plot: unexpected argument '%s'\n", argv[i]);
      return CLI_USAGE;
    }
  }
  if (rc) return rc;
  a->o.width = (int)w;
  size_t n = a->out ? strlen(a->out) : 0;
  if (!a->case_path || !a->out) {
    fprintf(stderr, "cgrid plot: needs CASE and -o FILE.png (see cgrid plot --help)\n");
    return CLI_USAGE;
  }
  if (n < 5 || strcasecmp(a->out + n - 4, ".png")) {
    fprintf(stderr, "cgrid plot: -o %s: the picture is a PNG file; name it FILE.png\n", a->out);
    return CLI_USAGE;
  }
  return 0;
}

/* Deform m by the --dv file, or by zeros (the model as built). */
static int deform(cgrid_model m, const char *dv) {
  int ndv = 0;
  cgrid_model_num_dvs(m, &ndv);
  double *D = calloc(ndv ? ndv : 1, sizeof(double));
  cgrid_status st = D ? CGRID_SUCCESS : CGRID_ERR_OUT_OF_MEMORY;
  if (!st && dv) st = cgrid_model_read_dv(m, dv, D, ndv);
  if (!st && dv) st = cgrid_model_check_bounds(m, D, ndv);
  if (!st) st = cgrid_model_deform(m, D, ndv);
  free(D);
  return st ? cli_fail("plot", dv ? dv : "deform", st) : CLI_OK;
}

int cli_plot(int argc, char **argv) {
  pargs a = {.o = {1200, CLI_PLOT_AZIMUTH, CLI_PLOT_ELEVATION, NULL, 0, NULL}};
  int rc = parse(argc, argv, &a);
  if (rc) return rc < 0 ? CLI_OK : rc;
  char title[1024];
  snprintf(title, sizeof title, "%s, %s%s", a.case_path, a.dv ? "deformed by " : "as built",
           a.dv ? a.dv : "");
  a.o.title = a.title ? a.title : title;
  cgrid_case c;
  cgrid_outset os = NULL;
  const char *tmp;
  cgrid_status st = cgrid_case_load(a.case_path, a.device, &c);
  if (st) return cli_fail("plot", NULL, st);
  cgrid_model m = cgrid_case_model(c);
  if (!(rc = cli_outset_new("plot", c, 0, &os))) { /* refuse a clash before any work */
    st = a.dv ? cgrid_outset_add_input(os, a.dv) : CGRID_SUCCESS;
    if (!st) st = cgrid_outset_add(os, a.out);
    if (st) rc = cli_fail("plot", a.out, st);
  }
  double t0 = now();
  if (!rc && (st = cgrid_model_build(m))) rc = cli_fail("plot", a.case_path, st);
  if (!rc) rc = deform(m, a.dv);
  double t1 = now();
  if (!rc && (a.view_set[0] || a.view_set[1]) && model_dim(m) == 2)
    fprintf(stderr, "cgrid plot: warning: %s%s%s ignored: %s is a 2-D case, drawn in the x-y plane\n",
            a.view_set[0] ? "--azimuth" : "", a.view_set[0] && a.view_set[1] ? " and " : "",
            a.view_set[1] ? "--elevation" : "", a.case_path);
  if (!rc) rc = cli_temp("plot", os, a.out, &tmp);
  if (!rc) rc = cli_plot_model(m, tmp, &a.o);
  if (!rc)
    printf("plotted %s: build and deform %.3f s, picture %.3f s\n", a.case_path, t1 - t0,
           now() - t1);
  if (!rc) rc = cli_commit("plot", &os, 1);
  cgrid_outset_destroy(&os);
  cgrid_case_destroy(&c);
  return rc;
}
