/* The cgrid command: subcommands share these helpers. Front end: uses the
 * public API only. Exit codes: 0 success, 1 runtime failure, 2 bad usage or
 * bad input, 77 not available here. */
#ifndef CGRID_CLI_H
#define CGRID_CLI_H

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
int cli_jacobian(int argc, char **argv);
int cli_vjp(int argc, char **argv);
int cli_fit(int argc, char **argv);
int cli_serve(int argc, char **argv); /* host/serve/ */
/* PNG of a deformed 2-D model: contours of |perturbation|, geometry before
 * (dashed) and after (red). */
int cli_picture_2d(const char *path, cgrid_grid g, cgrid_geometry geom, const char *title);

/* Print "cgrid <cmd>: <what>: <last error>" and map the status to an exit
 * code (2 for bad input, 1 otherwise). */
int cli_fail(const char *cmd, const char *what, cgrid_status st);
/* Write D as a design-vector file ("name value" lines, a comment line
 * first), temp file + rename. 0 on success. */
int cli_write_dv(const char *path, cgrid_model m, const double *D, const char *comment);
/* Value of "--name VALUE" / "--name=VALUE" at argv[*i]; advances *i. */
const char *cli_opt(int argc, char **argv, int *i, const char *name);

#endif
