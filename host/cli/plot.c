/* Pictures of a whole model (cli.h: cli_plot_model). */
#include <stdio.h>

#include "cli.h"

int cli_plot_model(cgrid_model m, const char *png, const cli_plot_opts *opts) {
  cgrid_grid g;
  cgrid_geometry geom;
  cgrid_grid_info gi;
  cgrid_status st = cgrid_model_grid_at(m, 0, &g);
  if (!st) st = cgrid_model_geometry_at(m, 0, &geom);
  if (!st) st = cgrid_grid_get_info(g, &gi);
  if (st) return cli_fail("plot", "model", st);
  if (gi.dim != 2) {
    fprintf(stderr, "cgrid plot: pictures of 3-D models are not available\n");
    return CLI_FAIL;
  }
  return cli_picture_2d(png, g, geom, opts && opts->title ? opts->title : "");
}
