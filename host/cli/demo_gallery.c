/* Shared helpers of the gallery demos: the output set of a demo's files, the
 * JSON summary, section pictures of 3-D models, the embedded data files. */
#include "demo_gallery.h"

#include <cairo.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "picture.h"

int gal_begin(gal_out *o, const char *name, const char *dir) {
  memset(o, 0, sizeof *o);
  o->name = name;
  snprintf(o->png, sizeof o->png, "%s/%s.png", dir, name);
  snprintf(o->json, sizeof o->json, "%s/%s.json", dir, name);
  int rc = cli_outset_new("demo", NULL, 0, &o->os);
  if (rc) return rc;
  cgrid_status st = cgrid_outset_add(o->os, o->png);
  if (!st) st = cgrid_outset_add(o->os, o->json);
  if (st) return cli_fail("demo", dir, st);
  if ((rc = cli_temp("demo", o->os, o->png, &o->png_tmp))) return rc;
  return cli_temp("demo", o->os, o->json, &o->json_tmp);
}

int gal_extra(gal_out *o, const char *dir, const char *file, char *path, size_t n,
              const char **tmp) {
  snprintf(path, n, "%s/%s", dir, file);
  cgrid_status st = cgrid_outset_add(o->os, path);
  if (st) return cli_fail("demo", path, st);
  return cli_temp("demo", o->os, path, tmp);
}

int gal_points(gal_out *o, const char *dir, const char *file, const double *x, size_t n, int dim,
               const char *comment) {
  char path[4096];
  const char *tmp;
  int rc = gal_extra(o, dir, file, path, sizeof path, &tmp);
  if (rc) return rc;
  FILE *f = fopen(tmp, "w");
  int bad = !f || fprintf(f, "# %s\n", comment) < 0;
  for (size_t p = 0; p < n && !bad; p++)
    for (int c = 0; c < dim && !bad; c++)
      bad = fprintf(f, c + 1 < dim ? "%.17g " : "%.17g\n", x[(size_t)dim * p + c]) < 0;
  if (f && fclose(f)) bad = 1;
  if (bad) fprintf(stderr, "cgrid demo: cannot write %s: %s\n", path, strerror(errno));
  return bad ? CLI_FAIL : CLI_OK;
}

int gal_finish(gal_out *o, json_t *summary) {
  char *text = json_dumps(summary, JSON_INDENT(2) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(10));
  json_decref(summary);
  if (!text) {
    fprintf(stderr, "cgrid demo: %s: cannot format the summary\n", o->name);
    return CLI_FAIL;
  }
  FILE *f = fopen(o->json_tmp, "w");
  int bad = !f || fputs(text, f) < 0 || fputc('\n', f) < 0;
  if (f && fclose(f)) bad = 1;
  if (bad) {
    fprintf(stderr, "cgrid demo: cannot write %s: %s\n", o->json, strerror(errno));
    free(text);
    return CLI_FAIL;
  }
  printf("%s\n", text);
  free(text);
  return cli_commit("demo", &o->os, 1);
}

void gal_end(gal_out *o) {
  cgrid_outset_destroy(&o->os);
}

cgrid_status gal_keep(cgrid_model *m, cgrid_model *keep, cgrid_status st) {
  if (!st && keep)
    *keep = *m;
  else
    cgrid_model_destroy(m);
  return st;
}

int gal_parse_points(const char *text, double **xy, size_t *n) {
  size_t cap = 256, k = 0;
  double *a = malloc(2 * cap * sizeof(double));
  for (const char *s = text; a && *s;) {
    double x, y;
    char tail;
    const char *e = strchr(s, '\n');
    size_t len = e ? (size_t)(e - s) : strlen(s);
    char line[256];
    snprintf(line, sizeof line, "%.*s", (int)(len < 255 ? len : 255), s);
    if (sscanf(line, "%lf %lf %c", &x, &y, &tail) == 2) {
      if (k == cap) {
        double *b = realloc(a, 4 * cap * sizeof(double));
        if (!b) break;
        a = b;
        cap *= 2;
      }
      a[2 * k] = x;
      a[2 * k + 1] = y;
      k++;
    }
    s += len + (e != NULL);
  }
  if (!a || k < 3) {
    free(a);
    fprintf(stderr, "cgrid demo: an embedded airfoil file has no points\n");
    return CLI_FAIL;
  }
  *xy = a;
  *n = k;
  return CLI_OK;
}

/* Point p of curve c, original (def 0) or deformed. */
static void curve_point(const gal_curve *c, size_t p, int def, double *u, double *v) {
  size_t q = c->idx ? c->idx[p] : p;
  const double *x = (def ? c->x1 : c->x0) + (size_t)c->dim * q;
  *u = x[c->a];
  *v = x[c->b];
}

static void stroke_curve(cairo_t *cr, const gal_curve *c, int def, double sx, double ox,
                         double oy) {
  for (size_t p = 0; p < c->n; p++) {
    double u, v;
    curve_point(c, p, def, &u, &v);
    double px = ox + sx * u, py = oy - sx * v;
    if (!c->line) {
      cairo_arc(cr, px, py, def ? 2.2 : 1.6, 0, 2 * M_PI);
      cairo_fill(cr);
    } else if (p == 0)
      cairo_move_to(cr, px, py);
    else
      cairo_line_to(cr, px, py);
  }
  if (c->line) cairo_stroke(cr);
}

int gal_picture_curves(const char *path, const char *title, const char *legend, int ncurves,
                       const gal_curve *c) {
  double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
  for (int i = 0; i < ncurves; i++)
    for (size_t p = 0; p < c[i].n; p++)
      for (int d = 0; d < 2; d++) {
        double u, v;
        curve_point(&c[i], p, d, &u, &v);
        lo[0] = fmin(lo[0], u), hi[0] = fmax(hi[0], u);
        lo[1] = fmin(lo[1], v), hi[1] = fmax(hi[1], v);
      }
  for (int d = 0; d < 2; d++) { /* a margin of 3 % of the larger extent */
    double pad = 0.03 * fmax(fmax(hi[0] - lo[0], hi[1] - lo[1]), 1e-12);
    lo[d] -= pad, hi[d] += pad;
  }
  /* equal axes in a frame at most 1090 x 700 pixels, numbers left and below */
  const int W = 1200;
  const double fs = 15, left = 90, top = 50;
  double sx = (W - left - 20) / (hi[0] - lo[0]);
  if (sx * (hi[1] - lo[1]) > 700) sx = 700 / (hi[1] - lo[1]);
  cli_rect r = {left, top, sx * (hi[0] - lo[0]), sx * (hi[1] - lo[1])};
  int H = (int)ceil(r.y + r.h + 4.2 * fs + 30);
  cairo_surface_t *surf;
  cairo_t *cr = cli_canvas(W, H, fs, &surf);
  if (!cr) return CLI_FAIL;
  const double ox = r.x - sx * lo[0], oy = r.y + sx * hi[1];
  const double dash[2] = {6, 4};
  cairo_save(cr);
  cairo_rectangle(cr, r.x, r.y, r.w, r.h);
  cairo_clip(cr);
  for (int i = 0; i < ncurves; i++) {
    if (!c[i].no_original) {
      cairo_set_line_width(cr, 1.5);
      cairo_set_dash(cr, dash, c[i].line ? 2 : 0, 0);
      if (c[i].line)
        cairo_set_source_rgb(cr, 0, 0, 0);
      else
        cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
      stroke_curve(cr, &c[i], 0, sx, ox, oy);
      cairo_set_dash(cr, NULL, 0, 0);
    }
    cairo_set_line_width(cr, c[i].width > 0 ? c[i].width : 2.0);
    if (c[i].rgb)
      cairo_set_source_rgb(cr, c[i].rgb[0], c[i].rgb[1], c[i].rgb[2]);
    else if (c[i].line)
      cairo_set_source_rgb(cr, 0.85, 0.1, 0.1);
    else
      cairo_set_source_rgb(cr, 0.1, 0.3, 0.85);
    stroke_curve(cr, &c[i], 1, sx, ox, oy);
  }
  cairo_restore(cr);
  static const char *const axis[3] = {"x", "y", "z"};
  cli_draw_axes(cr, r, lo, hi, axis[c[0].a], axis[c[0].b], fs);
  cairo_set_font_size(cr, 17);
  cli_text(cr, left, 16, 0, 0, title);
  cairo_set_font_size(cr, fs);
  cli_text(cr, left, H - 12, 0, 1, legend);
  return cli_canvas_finish(cr, surf, path);
}
