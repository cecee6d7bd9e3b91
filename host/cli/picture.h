/* Pictures with cairo: the drawing helpers shared by the 2-D picture
 * (picture.c) and the 3-D view (plot_3d.c), and their entry points. Pixel
 * units, y down; everything is drawn on a white canvas. */
#ifndef CGRID_CLI_PICTURE_H
#define CGRID_CLI_PICTURE_H

#include <cairo.h>
#include <stddef.h>

#include "cli.h"

/* Perceptually ordered map (viridis), t clamped to [0, 1]. */
void cli_colormap(double t, double *rgb);

/* Ticks at the multiples of 1, 2 or 5 x 10^k in [lo, hi], about n of them. */
typedef struct {
  double first, step;
  int count;
} cli_ticks;
cli_ticks cli_ticks_nice(double lo, double hi, int n);
/* v as a tick label with as many decimals as step needs ("-0" is "0"). */
void cli_tick_label(double v, double step, char *buf, size_t n);

typedef struct {
  double x, y, w, h;
} cli_rect;

/* Text with its extents' point (ax, ay) at (x, y): 0 left/top, 0.5 centre,
 * 1 right/bottom. Returns its width. */
double cli_text(cairo_t *cr, double x, double y, double ax, double ay, const char *s);
/* A white canvas w x h with the sans-serif font at size fs; NULL (message
 * printed) when cairo cannot make it. */
cairo_t *cli_canvas(int w, int h, double fs, cairo_surface_t **surf);
/* Write and destroy the picture: CLI_OK, or CLI_FAIL with a message. */
int cli_canvas_finish(cairo_t *cr, cairo_surface_t *surf, const char *path);
/* surf as a PNG at path (an output set's temporary); a failure says
 * "cgrid <command>: cannot write <target>: <strerror>". 0 or CLI_FAIL. */
int cli_write_png(cairo_surface_t *surf, const char *path);

/* Frame around r with outward ticks and numbers at the bottom (x from lo[0]
 * to hi[0]) and left (y from lo[1] to hi[1], up), and the axis labels. */
void cli_draw_axes(cairo_t *cr, cli_rect r, const double *lo, const double *hi, const char *xlabel,
                   const char *ylabel, double fs);
/* Vertical colour bar in r, 0 at the bottom to vmax at the top, with ticks,
 * numbers, "max" above it and label written upwards at its right. */
void cli_draw_colorbar(cairo_t *cr, cli_rect r, double vmax, const char *label, double fs);

/* A legend entry: a line sample (solid or dashed, with a white halo) drawn
 * over a colour-map swatch when swatch is 1. */
typedef struct {
  const char *label;
  double rgba[4], width;
  int dashed, swatch;
} cli_legend_entry;
/* A row of entries from (x, y) (its vertical middle) to the right. */
void cli_draw_legend(cairo_t *cr, double x, double y, const cli_legend_entry *e, int n, double fs);
/* Dash pattern of the "original" curves, scaled to the line width. */
void cli_set_dash(cairo_t *cr, int dashed, double width);

/* 2-D picture of grids (contours of |perturbation| and grid lines) and
 * geometries (original dashed, deformed solid), with axes, legend and
 * colour bar. Every grid must be built and deformed. */
typedef struct {
  int ngrids, ngeoms;
  const cgrid_grid *grids;
  const cgrid_geometry *geoms;
  const char *title; /* NULL: none */
  int width;         /* pixels */
} cli_scene_2d;
int cli_picture_scene_2d(const char *path, const cli_scene_2d *s);
/* 3-D view of every 3-D grid and geometry of m (plot_3d.c). */
int cli_picture_3d(const char *path, cgrid_model m, const cli_plot_opts *o);

#endif
