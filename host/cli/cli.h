/* The cgrid command: subcommands share these helpers. Front end: uses the
 * public API only. Exit codes: 0 success, 1 runtime failure, 2 bad usage or
 * bad input, 77 not available here. */
#ifndef CGRID_CLI_H
#define CGRID_CLI_H

#include <stdio.h>

#include "cgrid.h"

#define CLI_OK 0
#define CLI_FAIL 1
#define CLI_USAGE 2

int cli_info(int argc, char **argv);
int cli_demo(int argc, char **argv);
int cli_check(int argc, char **argv);
int cli_build(int argc, char **argv);
int cli_deform(int argc, char **argv);
int cli_ffd(int argc, char **argv);
int cli_cache(int argc, char **argv);
int cli_cache_warm(int argc, char **argv); /* argv[1] is "warm" */
int cli_jacobian(int argc, char **argv);
int cli_vjp(int argc, char **argv);
int cli_fit(int argc, char **argv);
int cli_serve(int argc, char **argv); /* host/serve/ */
int cli_plot(int argc, char **argv);
/* under mpirun (mpi_cmds.c, with MPI): launched by it, and the commands */
int cli_mpi_launched(void);
int cli_mpi_main(int argc, char **argv);
/* PNG of a deformed 2-D model: contours of |perturbation|, geometry before
 * (dashed) and after (red), axes, legend and colour bar (picture.c). */
int cli_picture_2d(const char *path, cgrid_grid g, cgrid_geometry geom, const char *title);

/* A built-in demo (demo.c's table): writes into out, returns the exit code. */
typedef struct {
  const char *name;
  int (*run)(const char *device, const char *out);
  const char *help; /* lines after the first indented to column 12 */
} cli_demo_entry;

/* Picture of a model's grids and geometries (plot.c) as they are now (after
 * the last cgrid_model_deform, or as built): 2-D models drawn with axes,
 * ticks, labels, legend and a colour bar of |perturbation|; 3-D models as an
 * orthographic shaded view coloured by displacement. opts NULL: defaults. */
typedef struct {
  int width;                 /* pixels, 0: 1200 */
  double azimuth, elevation; /* degrees, 3-D views */
  const char *title;         /* NULL: none */
  int grids;                 /* 1: draw the control grids' lines */
  const char *only;          /* NULL: everything; else only the grid and the
                                geometry of this name suffix (3-D: "@0") */
} cli_plot_opts;
int cli_plot_model(cgrid_model m, const char *png, const cli_plot_opts *opts);
/* The default 3-D view (degrees): a wing or a blade row seen from above one side. */
#define CLI_PLOT_AZIMUTH 35
#define CLI_PLOT_ELEVATION 25
/* cgrid demo rotor37 (demo_rotor37.c): NASA Rotor 37, a 36-blade row. */
int cli_demo_rotor37(const char *device, const char *out);

/* Element quality of every mesh the case deformed (quality.c): a line per
 * mesh; an inverted element is an error naming geometry, element, place
 * and ratio (CLI_USAGE), or a warning with allow_inverted. */
int cli_mesh_quality(cgrid_case c, const char *cmd, int allow_inverted);
/* cgrid check --dv: build, deform by the file's vector and report per mesh
 * the largest step t D before the first inversion; counts warnings. */
int cli_check_dv(cgrid_case c, const char *dv, int *warnings);

/* The running command's name ("plot"), for messages from shared helpers. */
extern const char *cli_command;
/* The file an output set's temporary (DIR/.cgrid-tmp.PID.NAME) stands for
 * (DIR/NAME), for messages; any other path as it is. Static storage. */
const char *cli_target(const char *path);
/* Print "cgrid <cmd>: <what>: <last error>" and map the status to an exit
 * code (2 for bad input, 1 otherwise). */
int cli_fail(const char *cmd, const char *what, cgrid_status st);
/* Write D as a design-vector file ("name value" lines, a comment line
 * first) to path (an output set's temporary). 0 on success. */
int cli_write_dv(const char *path, cgrid_model m, const double *D, const char *comment);
/* Every command's output set (docs/output-safety.md): a new set holding the
 * case's input files (c may be NULL), the temporary of a declared output,
 * and the commit (listing "  wrote PATH" when list is 1; destroys the set).
 * 0 or the exit code, the message printed. */
int cli_outset_new(const char *cmd, cgrid_case c, int in_place, cgrid_outset *os);
int cli_temp(const char *cmd, cgrid_outset os, const char *path, const char **tmp);
int cli_commit(const char *cmd, cgrid_outset *os, int list);
/* The design-variable names, a line per group (a grid's face, an FFD
 * lattice's first index, a linked name's stem) wrapped at width columns; a
 * group of more than CLI_DV_GROUP_MAX names as "first .. last (count)". */
#define CLI_DV_GROUP_MAX 12
void cli_print_dv_names(FILE *out, cgrid_model m, int width);
/* Value of "--name VALUE" / "--name=VALUE" at argv[*i]; advances *i.
 * argv[0] is the command's name. A missing value (the end of the line or
 * another "--" option next) or an option given twice (-o and --output are
 * one) prints "cgrid <argv[0]>: <name>: ..." and exits with CLI_USAGE. */
const char *cli_opt(int argc, char **argv, int *i, const char *name);

#endif
