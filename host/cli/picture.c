/* Pictures with cairo: perturbation contours of a 2-D control grid with
 * the original and deformed geometry over them. */
#include <cairo.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"

/* A perceptually ordered map (viridis stops). */
static void colormap(double t, double *rgb) {
  static const double stops[5][3] = {{0.267, 0.005, 0.329}, {0.229, 0.322, 0.546},
                                     {0.128, 0.567, 0.551}, {0.369, 0.789, 0.383},
                                     {0.993, 0.906, 0.144}};
  t = t < 0 ? 0 : t > 1 ? 1 : t;
  double s = t * 4;
  int i = s >= 4 ? 3 : (int)s;
  double f = s - i;
  for (int c = 0; c < 3; c++) rgb[c] = stops[i][c] * (1 - f) + stops[i + 1][c] * f;
}

typedef struct {
  double x0, y0, sx, sy; /* world -> pixel */
} view;

static void to_px(const view *v, double x, double y, double *px, double *py) {
  *px = v->x0 + v->sx * x;
  *py = v->y0 - v->sy * y;
}

static void draw_curve(cairo_t *cr, const view *v, const double *x, size_t n) {
  for (size_t p = 0; p < n; p++) {
    double px, py;
    to_px(v, x[2 * p], x[2 * p + 1], &px, &py);
    if (p == 0) cairo_move_to(cr, px, py);
    else cairo_line_to(cr, px, py);
  }
  cairo_stroke(cr);
}

int cli_picture_2d(const char *path, cgrid_grid g, cgrid_geometry geom, const char *title) {
  cgrid_grid_info gi;
  const double *X, *F, *x0, *x1;
  size_t np;
  if (cgrid_grid_get_info(g, &gi) || gi.dim != 2 || cgrid_grid_coords(g, &X) ||
      cgrid_grid_perturbation(g, &F) || cgrid_geometry_coords(geom, 0, &x0, &np) ||
      cgrid_geometry_coords(geom, 1, &x1, NULL)) {
    fprintf(stderr, "cgrid: picture: needs a built, deformed 2-D model: %s\n", cgrid_last_error());
    return CLI_FAIL;
  }
  double lo[2] = {X[0], X[1]}, hi[2] = {X[0], X[1]}, fmax_ = 0;
  for (size_t n = 0; n < gi.nnodes; n++) {
    for (int c = 0; c < 2; c++) {
      lo[c] = fmin(lo[c], X[2 * n + c]);
      hi[c] = fmax(hi[c], X[2 * n + c]);
    }
    fmax_ = fmax(fmax_, hypot(F[2 * n], F[2 * n + 1]));
  }
  const int W = 1400, plot_w = 1200, margin = 60;
  double scale = plot_w / (hi[0] - lo[0]);
  int plot_h = (int)ceil(scale * (hi[1] - lo[1])), H = plot_h + 2 * margin + 40;
  view v = {margin - scale * lo[0], margin + 30 + scale * hi[1], scale, scale};
  cairo_surface_t *surf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H);
  cairo_t *cr = cairo_create(surf);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  /* contours: each cell split 8x8, bilinear in position and value */
  const int sub = 8, ni = gi.n[0], nj = gi.n[1];
  for (int j = 0; j + 1 < nj; j++)
    for (int i = 0; i + 1 < ni; i++) {
      size_t c[4] = {i + (size_t)ni * j, i + 1 + (size_t)ni * j, i + (size_t)ni * (j + 1),
                     i + 1 + (size_t)ni * (j + 1)};
      for (int b = 0; b < sub; b++)
        for (int a = 0; a < sub; a++) {
          double px[4], py[4], val = 0;
          for (int q = 0; q < 4; q++) {
            double s = (a + (q == 1 || q == 2)) / (double)sub, t = (b + (q >= 2)) / (double)sub;
            double w[4] = {(1 - s) * (1 - t), s * (1 - t), (1 - s) * t, s * t}, x = 0, y = 0;
            for (int k = 0; k < 4; k++) {
              x += w[k] * X[2 * c[k]];
              y += w[k] * X[2 * c[k] + 1];
            }
            to_px(&v, x, y, &px[q], &py[q]);
          }
          double s = (a + 0.5) / sub, t = (b + 0.5) / sub;
          double w[4] = {(1 - s) * (1 - t), s * (1 - t), (1 - s) * t, s * t};
          for (int k = 0; k < 4; k++) val += w[k] * hypot(F[2 * c[k]], F[2 * c[k] + 1]);
          double rgb[3];
          colormap(fmax_ > 0 ? val / fmax_ : 0, rgb);
          cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
          cairo_move_to(cr, px[0], py[0]);
          for (int q = 1; q < 4; q++) cairo_line_to(cr, px[q], py[q]);
          cairo_close_path(cr);
          cairo_fill_preserve(cr);
          cairo_set_line_width(cr, 0.6);
          cairo_stroke(cr); /* hide seams between sub-cells */
        }
    }
  /* control grid lines */
  cairo_set_source_rgba(cr, 1, 1, 1, 0.35);
  cairo_set_line_width(cr, 1.0);
  for (int pass = 0; pass < 2; pass++)
    for (int l = 0; l < (pass ? ni : nj); l++) {
      for (int q = 0; q < (pass ? nj : ni); q++) {
        size_t n = pass ? l + (size_t)ni * q : q + (size_t)ni * l;
        double px, py;
        to_px(&v, X[2 * n], X[2 * n + 1], &px, &py);
        if (q == 0) cairo_move_to(cr, px, py);
        else cairo_line_to(cr, px, py);
      }
      cairo_stroke(cr);
    }
  /* geometry: original dashed black, deformed solid red */
  double dash[2] = {8, 5};
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 2.0);
  cairo_set_dash(cr, dash, 2, 0);
  draw_curve(cr, &v, x0, np);
  cairo_set_dash(cr, NULL, 0, 0);
  cairo_set_source_rgb(cr, 0.85, 0.1, 0.1);
  cairo_set_line_width(cr, 2.5);
  draw_curve(cr, &v, x1, np);
  /* title and colour bar */
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 20);
  cairo_move_to(cr, margin, 34);
  cairo_show_text(cr, title);
  int bar_y = H - margin + 10;
  for (int k = 0; k < 400; k++) {
    double rgb[3];
    colormap(k / 399.0, rgb);
    cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
    cairo_rectangle(cr, margin + k, bar_y, 1, 16);
    cairo_fill(cr);
  }
  char label[128];
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_font_size(cr, 15);
  snprintf(label, sizeof label, "|perturbation|: 0 .. %.4g   (dashed: original, red: deformed)",
           fmax_);
  cairo_move_to(cr, margin + 410, bar_y + 13);
  cairo_show_text(cr, label);
  cairo_destroy(cr);
  cairo_status_t cs = cairo_surface_write_to_png(surf, path); /* an output set's temporary */
  cairo_surface_destroy(surf);
  if (cs != CAIRO_STATUS_SUCCESS) {
    fprintf(stderr, "cgrid: cannot write %s: %s\n", path, cairo_status_to_string(cs));
    return CLI_FAIL;
  }
  return CLI_OK;
}
