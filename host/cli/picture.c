/* The 2-D picture: contours of |perturbation| on every control grid, the
 * grid lines, every geometry before (dashed) and after (solid), axes with
 * ticks, legend and colour bar. Steps: measure, lay out, one function per
 * layer. */
#include "picture.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
  double x0, y0, s; /* world -> pixel: px = x0 + s x, py = y0 - s y (equal aspect) */
} view;

static void to_px(const view *v, double x, double y, double *px, double *py) {
  *px = v->x0 + v->s * x;
  *py = v->y0 - v->s * y;
}

/* Point i of x (2 per point) on the path: the first of a line, or the next. */
static void path_to(cairo_t *cr, const view *v, const double *x, size_t i, int first) {
  double px, py;
  to_px(v, x[2 * i], x[2 * i + 1], &px, &py);
  if (first)
    cairo_move_to(cr, px, py);
  else
    cairo_line_to(cr, px, py);
}

typedef struct {
  double lo[2], hi[2], fmax; /* world box of everything, largest |perturbation| */
} extent;

static void grow(extent *e, const double *x, size_t n) {
  for (size_t p = 0; p < n; p++)
    for (int c = 0; c < 2; c++) {
      e->lo[c] = fmin(e->lo[c], x[2 * p + c]);
      e->hi[c] = fmax(e->hi[c], x[2 * p + c]);
    }
}

/* Step 1: the box of the grids and of the geometries before and after
 * (no further than half the grids' size beyond the grids: a volume mesh's
 * far field would shrink the grids to a dot), padded by 4 %, and the
 * largest |perturbation|. */
static int measure(const cli_scene_2d *s, extent *e) {
  *e = (extent){{INFINITY, INFINITY}, {-INFINITY, -INFINITY}, 0};
  for (int i = 0; i < s->ngrids; i++) {
    cgrid_grid_info gi;
    const double *X, *F;
    if (cgrid_grid_get_info(s->grids[i], &gi) || gi.dim != 2 ||
        cgrid_grid_coords(s->grids[i], &X) || cgrid_grid_perturbation(s->grids[i], &F))
      goto bad;
    grow(e, X, gi.nnodes);
    for (size_t n = 0; n < gi.nnodes; n++) e->fmax = fmax(e->fmax, hypot(F[2 * n], F[2 * n + 1]));
  }
  extent grids = *e;
  for (int k = 0; k < s->ngeoms; k++) {
    const double *x0, *x1;
    size_t np;
    if (cgrid_geometry_coords(s->geoms[k], 0, &x0, &np) ||
        cgrid_geometry_coords(s->geoms[k], 1, &x1, NULL))
      goto bad;
    grow(e, x0, np);
    grow(e, x1, np);
  }
  for (int c = 0; c < 2 && s->ngrids; c++) { /* a far field is cut at half the grids' size */
    double half = 0.5 * (grids.hi[c] - grids.lo[c]);
    e->lo[c] = fmax(e->lo[c], grids.lo[c] - half);
    e->hi[c] = fmin(e->hi[c], grids.hi[c] + half);
  }
  if (!(e->lo[0] <= e->hi[0]) || !isfinite(e->lo[0] + e->hi[0] + e->lo[1] + e->hi[1])) {
    fprintf(stderr, "cgrid: picture: nothing to draw (no finite points)\n");
    return CLI_FAIL;
  }
  double pad = 0.04 * fmax(e->hi[0] - e->lo[0], e->hi[1] - e->lo[1]);
  if (!(pad > 0)) pad = 1;
  for (int c = 0; c < 2; c++) {
    e->lo[c] -= pad;
    e->hi[c] += pad;
  }
  return CLI_OK;
bad:
  fprintf(stderr, "cgrid: picture: needs a built, deformed 2-D model: %s\n", cgrid_last_error());
  return CLI_FAIL;
}

typedef struct {
  int W, H;
  double fs;           /* font size */
  cli_rect plot, bar;  /* the drawing and the colour bar */
  double lo[2], hi[2]; /* world box of plot (equal aspect) */
  double title_y, legend_y;
  view v;
} layout;

/* Step 2: margins from the font size, the plot as wide as the picture
 * allows at equal aspect; a flat or tall box is widened to fill it. */
static void lay_out(const cli_scene_2d *s, const extent *e, layout *L) {
  L->W = s->width;
  L->fs = fmax(10, L->W / 80.0);
  double fs = L->fs, ml = 6 * fs, mr = 9.5 * fs, bottom = 4 * fs;
  double top = (s->title ? 2.4 * fs : 0.6 * fs) + 2.2 * fs;
  double pw = L->W - ml - mr, dx = e->hi[0] - e->lo[0], dy = e->hi[1] - e->lo[1];
  double ph = fmin(fmax(pw * dy / dx, 18 * fs), 1.1 * L->W);
  double scale = fmin(pw / dx, ph / dy);
  double cx[2] = {0.5 * (e->lo[0] + e->hi[0]), 0.5 * (e->lo[1] + e->hi[1])};
  L->lo[0] = cx[0] - 0.5 * pw / scale;
  L->hi[0] = cx[0] + 0.5 * pw / scale;
  L->lo[1] = cx[1] - 0.5 * ph / scale;
  L->hi[1] = cx[1] + 0.5 * ph / scale;
  L->plot = (cli_rect){ml, top, pw, ph};
  L->bar = (cli_rect){ml + pw + 1.6 * fs, top + 1.6 * fs, 1.3 * fs, ph - 1.6 * fs};
  L->H = (int)ceil(top + ph + bottom);
  L->title_y = 0.6 * fs;
  L->legend_y = top - 1.2 * fs;
  L->v = (view){ml - scale * L->lo[0], top + scale * L->hi[1], scale};
}

/* A node index of grid gi at (i, j), wrapping periodic axes. */
static size_t node(const cgrid_grid_info *gi, int i, int j) {
  return (size_t)(i % gi->n[0]) + (size_t)gi->n[0] * (size_t)(j % gi->n[1]);
}

/* Step 3: contours of |F|, each cell split sub x sub (bilinear in position
 * and value) with sub chosen from the cell's size on screen. */
static void draw_contours(cairo_t *cr, const view *v, cgrid_grid g, double vmax) {
  cgrid_grid_info gi;
  const double *X, *F;
  cgrid_grid_get_info(g, &gi);
  cgrid_grid_coords(g, &X);
  cgrid_grid_perturbation(g, &F);
  int ci = gi.periodic[0] ? gi.n[0] : gi.n[0] - 1, cj = gi.periodic[1] ? gi.n[1] : gi.n[1] - 1;
  cairo_set_line_width(cr, 0.6);
  for (int j = 0; j < cj; j++)
    for (int i = 0; i < ci; i++) {
      size_t c[4] = {node(&gi, i, j), node(&gi, i + 1, j), node(&gi, i, j + 1),
                     node(&gi, i + 1, j + 1)};
      double size =
          v->s * fmax(hypot(X[2 * c[3]] - X[2 * c[0]], X[2 * c[3] + 1] - X[2 * c[0] + 1]),
                      hypot(X[2 * c[2]] - X[2 * c[1]], X[2 * c[2] + 1] - X[2 * c[1] + 1]));
      int sub = (int)fmin(8, fmax(1, ceil(size / 12)));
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
            to_px(v, x, y, &px[q], &py[q]);
          }
          double s = (a + 0.5) / sub, t = (b + 0.5) / sub;
          double w[4] = {(1 - s) * (1 - t), s * (1 - t), (1 - s) * t, s * t};
          for (int k = 0; k < 4; k++) val += w[k] * hypot(F[2 * c[k]], F[2 * c[k] + 1]);
          double rgb[3];
          cli_colormap(vmax > 0 ? val / vmax : 0, rgb);
          cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
          cairo_move_to(cr, px[0], py[0]);
          for (int q = 1; q < 4; q++) cairo_line_to(cr, px[q], py[q]);
          cairo_close_path(cr);
          cairo_fill_preserve(cr);
          cairo_stroke(cr); /* hide seams between sub-cells */
        }
    }
}

/* Step 4: the grid lines, both families, closed along periodic axes. */
static void draw_grid_lines(cairo_t *cr, const view *v, cgrid_grid g) {
  cgrid_grid_info gi;
  const double *X;
  cgrid_grid_get_info(g, &gi);
  cgrid_grid_coords(g, &X);
  cairo_set_source_rgba(cr, 1, 1, 1, 0.35);
  cairo_set_line_width(cr, 1.0);
  for (int pass = 0; pass < 2; pass++) {
    int lines = gi.n[1 - pass], along = gi.n[pass] + gi.periodic[pass];
    for (int l = 0; l < lines; l++) {
      for (int q = 0; q < along; q++) {
        path_to(cr, v, X, pass ? node(&gi, l, q) : node(&gi, q, l), q == 0);
      }
      cairo_stroke(cr);
    }
  }
}

/* Points without cells in an order far longer than the picture (20
 * diagonals) are a cloud, drawn as dots; otherwise a curve in point order. */
static int is_cloud(const double *x, size_t np, double diag) {
  double len = 0;
  for (size_t p = 1; p < np; p++)
    len += hypot(x[2 * p] - x[2 * p - 2], x[2 * p + 1] - x[2 * p - 1]);
  return np > 2 && len > 20 * diag;
}

typedef struct {
  double rgb[3], width;
  int dashed;
} style;

typedef struct {
  int64_t lo, hi, a, b; /* the edge's ends sorted, and as its cell runs */
} edge;

static int cmp_edge(const void *p, const void *q) {
  const edge *e = p, *f = q;
  return e->lo != f->lo ? (e->lo > f->lo) - (e->lo < f->lo) : (e->hi > f->hi) - (e->hi < f->hi);
}

/* The boundary of a mesh of ncells cells of nper points: the edges of one
 * cell only (an airfoil, a far field), on the path as chains joined where
 * they meet, so that a dash runs on along them. Nothing when out of memory. */
static void path_boundary(cairo_t *cr, const view *v, const double *x, size_t npts,
                          const int64_t *conn, size_t ncells, int nper) {
  size_t ne = ncells * (size_t)nper, nb = 0;
  edge *E = malloc((ne ? ne : 1) * sizeof *E);
  int64_t *next = malloc((npts ? npts : 1) * sizeof *next);
  char *start = calloc(npts ? npts : 1, 1);
  for (size_t e = 0; E && e < ne; e++) {
    int64_t a = conn[e], b = conn[e % nper == (size_t)nper - 1 ? e + 1 - nper : e + 1];
    E[e] = (edge){a < b ? a : b, a < b ? b : a, a, b};
  }
  if (E && next && start) {
    qsort(E, ne, sizeof *E, cmp_edge);
    for (size_t p = 0; p < npts; p++) next[p] = -1;
    for (size_t e = 0; e < ne; e++) {
      int twin = (e && !cmp_edge(&E[e], &E[e - 1])) || (e + 1 < ne && !cmp_edge(&E[e], &E[e + 1]));
      if (twin || (size_t)E[e].a >= npts || (size_t)E[e].b >= npts) continue;
      next[E[e].a] = E[e].b;
      E[nb++] = E[e];
    }
    for (size_t e = 0; e < nb; e++) start[E[e].a] = 1;
    for (size_t e = 0; e < nb; e++) start[E[e].b] = 0; /* an open chain starts where none ends */
    for (int pass = 0; pass < 2; pass++) /* open chains, then closed loops */
      for (size_t e = 0; e < nb; e++) {
        int64_t p = E[e].a;
        if (next[p] < 0 || (!pass && !start[p])) continue;
        path_to(cr, v, x, (size_t)p, 1);
        for (int64_t q; (q = next[p]) >= 0; p = q) {
          next[p] = -1;
          path_to(cr, v, x, (size_t)q, 0);
        }
      }
  }
  free(E);
  free(next);
  free(start);
}

/* A 2-D mesh's cell edges: thin, grey and translucent in one stroke (where
 * cells crowd the colour map still shows through), under its boundary. */
static void draw_mesh_edges(cairo_t *cr, const view *v, const double *x, const int64_t *conn,
                            size_t ncells, int nper) {
  for (size_t e = 0; e < ncells; e++) {
    for (int q = 0; q < nper; q++) path_to(cr, v, x, (size_t)conn[e * nper + q], q == 0);
    cairo_close_path(cr);
  }
  cairo_set_source_rgba(cr, 0.25, 0.25, 0.25, 0.3);
  cairo_set_line_width(cr, 0.4);
  cairo_stroke(cr);
}

/* Step 5: one geometry's coordinates x as its cells' edges, a curve or dots;
 * a 2-D mesh (triangles, quads) as its boundary in the geometry's style,
 * over its cell edges when deformed. */
static void draw_geometry(cairo_t *cr, const view *v, cgrid_geometry g, const double *x,
                          const style *st, double diag, double fs) {
  cgrid_geometry_info in;
  const int64_t *conn = NULL;
  cgrid_geometry_get_info(g, &in);
  if (in.nper) cgrid_geometry_get_cells(g, &in.nper, &in.ncells, &conn);
  double px, py, w = st->width;
  int dots = 0;
  if (conn && in.nper == 2) { /* segments, joined where they meet */
    for (size_t e = 0; e < in.ncells; e++) {
      if (!e || conn[2 * e - 1] != conn[2 * e]) path_to(cr, v, x, (size_t)conn[2 * e], 1);
      path_to(cr, v, x, (size_t)conn[2 * e + 1], 0);
    }
  } else if (conn && in.nper > 2) {
    if (!st->dashed) draw_mesh_edges(cr, v, x, conn, in.ncells, in.nper);
    path_boundary(cr, v, x, in.npts, conn, in.ncells, in.nper);
  } else if ((dots = is_cloud(x, in.npts, diag))) {
    for (size_t p = 0; p < in.npts; p++) {
      to_px(v, x[2 * p], x[2 * p + 1], &px, &py);
      cairo_new_sub_path(cr);
      cairo_arc(cr, px, py, 0.2 * fs, 0, 2 * M_PI);
    }
  } else
    for (size_t p = 0; p < in.npts; p++) path_to(cr, v, x, p, p == 0);
  cairo_set_source_rgb(cr, 1, 1, 1); /* a white halo */
  cairo_set_line_width(cr, w + 3);
  cairo_stroke_preserve(cr);
  cairo_set_source_rgb(cr, st->rgb[0], st->rgb[1], st->rgb[2]);
  cairo_set_line_width(cr, w);
  if (dots && !st->dashed)
    cairo_fill(cr); /* original dots hollow, deformed ones filled */
  else {
    cli_set_dash(cr, st->dashed, w);
    cairo_stroke(cr);
    cli_set_dash(cr, 0, 1);
  }
}

/* Deformed geometry k's colour; the original ones are dashed black. */
static const double deformed_rgb[4][3] = {
    {0.85, 0.1, 0.1}, {0.95, 0.45, 0.0}, {0.85, 0.2, 0.85}, {0.1, 0.75, 0.95}};
#define LEGEND_MAX 6

/* One legend entry and colour per geometry when there are at most this
 * many, else one for all of them. */
static int each_geometry(const cli_scene_2d *s) {
  return s->ngeoms > 1 && s->ngeoms <= LEGEND_MAX - 2;
}
static const double *geometry_rgb(const cli_scene_2d *s, int k) {
  return deformed_rgb[each_geometry(s) ? k % 4 : 0];
}

/* Step 6: title, and the legend: original, deformed (one entry per
 * geometry when there are several), control grid. Nothing moved (a case
 * drawn as built): the geometries once, solid, named as they are. */
static void draw_labels(cairo_t *cr, const cli_scene_2d *s, const layout *L, int moved) {
  cli_legend_entry e[LEGEND_MAX + 2];
  char names[LEGEND_MAX][64];
  int n = 0, each = each_geometry(s);
  const char *what = moved ? "deformed" : "geometry";
  if (s->ngeoms && moved) e[n++] = (cli_legend_entry){"original", {0, 0, 0, 1}, 2.0, 1, 0};
  for (int k = 0; k < (each ? s->ngeoms : s->ngeoms > 0); k++) {
    const double *c = geometry_rgb(s, k);
    cgrid_geometry_info in;
    cgrid_geometry_get_info(s->geoms[k], &in);
    if (each)
      snprintf(names[k], sizeof names[k], "%s %s", what, in.name);
    else if (s->ngeoms > 1)
      snprintf(names[k], sizeof names[k], "%s (%d geometries)", what, s->ngeoms);
    else
      snprintf(names[k], sizeof names[k], "%s", what);
    e[n++] = (cli_legend_entry){names[k], {c[0], c[1], c[2], 1}, 2.5, 0, 0};
  }
  if (s->ngrids) e[n++] = (cli_legend_entry){"control grid", {1, 1, 1, 0.8}, 1.0, 0, 1};
  cli_draw_legend(cr, L->plot.x, L->legend_y, e, n, L->fs);
  if (s->title) {
    cairo_set_font_size(cr, 1.25 * L->fs);
    cli_text(cr, L->plot.x, L->title_y, 0, 0, s->title);
    cairo_set_font_size(cr, L->fs);
  }
}

int cli_picture_scene_2d(const char *path, const cli_scene_2d *s) {
  extent e;
  layout L;
  int rc = measure(s, &e);
  if (rc) return rc;
  lay_out(s, &e, &L);
  cairo_surface_t *surf;
  cairo_t *cr = cli_canvas(L.W, L.H, L.fs, &surf);
  if (!cr) return CLI_FAIL;
  cairo_save(cr);
  cairo_rectangle(cr, L.plot.x, L.plot.y, L.plot.w, L.plot.h);
  cairo_clip(cr);
  for (int i = 0; i < s->ngrids; i++) draw_contours(cr, &L.v, s->grids[i], e.fmax);
  for (int i = 0; i < s->ngrids; i++) draw_grid_lines(cr, &L.v, s->grids[i]);
  double diag = hypot(e.hi[0] - e.lo[0], e.hi[1] - e.lo[1]);
  const int moved = e.fmax > 0; /* no perturbation anywhere: as built */
  for (int deformed = !moved; deformed < 2; deformed++)
    for (int k = 0; k < s->ngeoms; k++) {
      const double *x;
      cgrid_geometry_coords(s->geoms[k], deformed, &x, NULL);
      const double *c = geometry_rgb(s, k);
      style st = deformed ? (style){{c[0], c[1], c[2]}, 2.5, 0} : (style){{0, 0, 0}, 2.0, 1};
      draw_geometry(cr, &L.v, s->geoms[k], x, &st, diag, L.fs);
    }
  cairo_restore(cr);
  cli_draw_axes(cr, L.plot, L.lo, L.hi, "x", "y", L.fs);
  draw_labels(cr, s, &L, moved);
  cli_draw_colorbar(cr, L.bar, e.fmax, "|perturbation|", L.fs);
  return cli_canvas_finish(cr, surf, path);
}

int cli_picture_2d(const char *path, cgrid_grid g, cgrid_geometry geom, const char *title) {
  cli_scene_2d s = {1, 1, &g, &geom, title, 1200};
  return cli_picture_scene_2d(path, &s);
}
