/* Drawing helpers shared by the pictures (picture.h): colour map, ticks,
 * text, axes, colour bar, legend, canvas and PNG output. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "picture.h"

/* viridis at five stops, linear in between */
static const double viridis[5][3] = {{0.267, 0.005, 0.329},
                                     {0.229, 0.322, 0.546},
                                     {0.128, 0.567, 0.551},
                                     {0.369, 0.789, 0.383},
                                     {0.993, 0.906, 0.144}};

void cli_colormap(double t, double *rgb) {
  t = t < 0 || t != t ? 0 : t > 1 ? 1 : t;
  double s = t * 4;
  int i = s >= 4 ? 3 : (int)s;
  double f = s - i;
  for (int c = 0; c < 3; c++) rgb[c] = viridis[i][c] * (1 - f) + viridis[i + 1][c] * f;
}

cli_ticks cli_ticks_nice(double lo, double hi, int n) {
  cli_ticks t = {lo, 1, 1};
  if (!(hi > lo) || n < 1) return t;
  double raw = (hi - lo) / n, p = pow(10, floor(log10(raw))), m = raw / p;
  t.step = (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
  t.first = ceil(lo / t.step - 1e-9) * t.step;
  t.count = (int)floor((hi - t.first) / t.step + 1e-9) + 1;
  return t;
}

void cli_tick_label(double v, double step, char *buf, size_t n) {
  if (fabs(v) < 1e-9 * step) v = 0; /* no "-0" */
  int dec = (int)-floor(log10(step) + 1e-9);
  if (dec < 0) dec = 0;
  if (dec > 6 || fabs(v) >= 1e6)
    snprintf(buf, n, "%.3g", v);
  else
    snprintf(buf, n, "%.*f", dec, v);
}

double cli_text(cairo_t *cr, double x, double y, double ax, double ay, const char *s) {
  cairo_text_extents_t te;
  cairo_font_extents_t fe;
  cairo_text_extents(cr, s, &te);
  cairo_font_extents(cr, &fe);
  cairo_move_to(cr, x - ax * te.x_advance, y + fe.ascent - ay * (fe.ascent + fe.descent));
  cairo_show_text(cr, s);
  return te.x_advance;
}

cairo_t *cli_canvas(int w, int h, double fs, cairo_surface_t **surf) {
  *surf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, w, h);
  cairo_status_t cs = cairo_surface_status(*surf);
  if (cs != CAIRO_STATUS_SUCCESS) {
    fprintf(stderr, "cgrid %s: picture of %dx%d pixels: %s\n", cli_command, w, h,
            cairo_status_to_string(cs));
    cairo_surface_destroy(*surf);
    *surf = NULL;
    return NULL;
  }
  cairo_t *cr = cairo_create(*surf);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, fs);
  return cr;
}

int cli_write_png(cairo_surface_t *surf, const char *path) {
  errno = 0;
  cairo_status_t cs = cairo_surface_write_to_png(surf, path);
  if (cs == CAIRO_STATUS_SUCCESS) return CLI_OK;
  /* cairo's "error while writing to output stream" hides the reason: errno has it */
  fprintf(stderr, "cgrid %s: cannot write %s: %s\n", cli_command, cli_target(path),
          cs == CAIRO_STATUS_WRITE_ERROR && errno ? strerror(errno) : cairo_status_to_string(cs));
  return CLI_FAIL;
}

int cli_canvas_finish(cairo_t *cr, cairo_surface_t *surf, const char *path) {
  cairo_status_t cs = cairo_status(cr);
  cairo_destroy(cr);
  int rc = CLI_OK;
  if (cs == CAIRO_STATUS_SUCCESS) rc = cli_write_png(surf, path);
  else {
    fprintf(stderr, "cgrid %s: picture %s: %s\n", cli_command, cli_target(path),
            cairo_status_to_string(cs));
    rc = CLI_FAIL;
  }
  cairo_surface_destroy(surf);
  return rc;
}

/* One axis's ticks and numbers: along the bottom (vertical 0) or the left
 * edge of r; the widest number's width. */
static double axis_ticks(cairo_t *cr, cli_rect r, double lo, double hi, int vertical, double fs) {
  double len = vertical ? r.h : r.w, widest = 0, tick = 0.4 * fs;
  int n = (int)fmax(3, len / (8 * fs));
  cli_ticks t = cli_ticks_nice(lo, hi, n);
  if (t.count < 3) t = cli_ticks_nice(lo, hi, 2 * n); /* a short axis */
  char buf[32];
  for (int k = 0; k < t.count; k++) {
    double v = t.first + k * t.step, f = (v - lo) / (hi - lo);
    cli_tick_label(v, t.step, buf, sizeof buf);
    if (vertical) {
      double py = r.y + r.h * (1 - f);
      cairo_move_to(cr, r.x, py);
      cairo_line_to(cr, r.x - tick, py);
      cairo_stroke(cr);
      widest = fmax(widest, cli_text(cr, r.x - tick - 0.3 * fs, py, 1, 0.5, buf));
    } else {
      double px = r.x + r.w * f;
      cairo_move_to(cr, px, r.y + r.h);
      cairo_line_to(cr, px, r.y + r.h + tick);
      cairo_stroke(cr);
      cli_text(cr, px, r.y + r.h + tick + 0.2 * fs, 0.5, 0, buf);
    }
  }
  return widest;
}

void cli_draw_axes(cairo_t *cr, cli_rect r, const double *lo, const double *hi, const char *xlabel,
                   const char *ylabel, double fs) {
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1);
  cairo_rectangle(cr, r.x, r.y, r.w, r.h);
  cairo_stroke(cr);
  axis_ticks(cr, r, lo[0], hi[0], 0, fs);
  double widest = axis_ticks(cr, r, lo[1], hi[1], 1, fs);
  cli_text(cr, r.x + 0.5 * r.w, r.y + r.h + 1.9 * fs, 0.5, 0, xlabel);
  cli_text(cr, r.x - 0.7 * fs - widest - 0.6 * fs, r.y + 0.5 * r.h, 1, 0.5, ylabel);
}

void cli_draw_colorbar(cairo_t *cr, cli_rect r, double vmax, const char *label, double fs) {
  cairo_pattern_t *grad = cairo_pattern_create_linear(0, r.y + r.h, 0, r.y);
  for (int k = 0; k < 5; k++)
    cairo_pattern_add_color_stop_rgb(grad, k / 4.0, viridis[k][0], viridis[k][1], viridis[k][2]);
  cairo_rectangle(cr, r.x, r.y, r.w, r.h);
  cairo_set_source(cr, grad);
  cairo_fill(cr);
  cairo_pattern_destroy(grad);
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1);
  cairo_rectangle(cr, r.x, r.y, r.w, r.h);
  cairo_stroke(cr);
  cli_ticks t = cli_ticks_nice(0, vmax, 5);
  double tick = 0.4 * fs, widest = 0;
  char buf[48];
  for (int k = 0; k < t.count; k++) {
    double v = t.first + k * t.step, py = r.y + r.h * (vmax > 0 ? 1 - v / vmax : 1);
    cairo_move_to(cr, r.x + r.w, py);
    cairo_line_to(cr, r.x + r.w + tick, py);
    cairo_stroke(cr);
    cli_tick_label(v, t.step, buf, sizeof buf);
    widest = fmax(widest, cli_text(cr, r.x + r.w + tick + 0.3 * fs, py, 0, 0.5, buf));
  }
  snprintf(buf, sizeof buf, "max %.3g", vmax);
  cli_text(cr, r.x, r.y - 0.4 * fs, 0, 1, buf);
  cairo_save(cr); /* the label upwards, right of the numbers */
  cairo_translate(cr, r.x + r.w + tick + 0.6 * fs + widest + 0.3 * fs, r.y + 0.5 * r.h);
  cairo_rotate(cr, -M_PI / 2);
  cli_text(cr, 0, 0, 0.5, 0, label);
  cairo_restore(cr);
}

void cli_set_dash(cairo_t *cr, int dashed, double width) {
  double dash[2] = {4 * width, 2.5 * width};
  cairo_set_dash(cr, dash, dashed ? 2 : 0, 0);
}

void cli_draw_legend(cairo_t *cr, double x, double y, const cli_legend_entry *e, int n, double fs) {
  double len = 2.6 * fs;
  for (int k = 0; k < n; k++) {
    if (e[k].swatch) {
      double rgb[3];
      cli_colormap(0.35, rgb);
      cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
      cairo_rectangle(cr, x, y - 0.45 * fs, len, 0.9 * fs);
      cairo_fill(cr);
    }
    cairo_move_to(cr, x + 0.15 * fs, y);
    cairo_line_to(cr, x + len - 0.15 * fs, y);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_set_line_width(cr, e[k].width + 3);
    if (!e[k].swatch) cairo_stroke_preserve(cr);
    cli_set_dash(cr, e[k].dashed, e[k].width);
    cairo_set_source_rgba(cr, e[k].rgba[0], e[k].rgba[1], e[k].rgba[2], e[k].rgba[3]);
    cairo_set_line_width(cr, e[k].width);
    cairo_stroke(cr);
    cli_set_dash(cr, 0, 1);
    cairo_set_source_rgb(cr, 0, 0, 0);
    x += len + 0.5 * fs;
    x += cli_text(cr, x, y, 0, 0.5, e[k].label) + 1.6 * fs;
  }
}
