/* The 3-D view (picture.h: cli_picture_3d): an orthographic projection of
 * every 3-D geometry as it is now (surface cells filled with two-sided
 * Lambert shading, segments, point clouds as dots) coloured by
 * |displacement|, and optionally the lines on the control grids' faces;
 * everything sorted back to front (painter's algorithm), with an axis triad
 * and a colour bar. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "picture.h"

/* Screen axes right r and up u, c towards the viewer, l towards the light. */
typedef struct {
  double r[3], u[3], c[3], l[3];
} camera;

static double dot3(const double *a, const double *b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* y is up: azimuth turns the viewer about y from +z towards +x, elevation
 * raises it above the x-z plane. The light comes from over the viewer's
 * left shoulder. */
static camera make_camera(double az_deg, double el_deg) {
  double a = az_deg * M_PI / 180, e = el_deg * M_PI / 180;
  camera k = {{cos(a), 0, -sin(a)},
              {-sin(e) * sin(a), cos(e), -sin(e) * cos(a)},
              {cos(e) * sin(a), sin(e), cos(e) * cos(a)},
              {0, 0, 0}};
  double n = 0;
  for (int i = 0; i < 3; i++) n += pow(k.l[i] = k.c[i] + 0.8 * k.u[i] - 0.6 * k.r[i], 2);
  for (int i = 0; i < 3; i++) k.l[i] /= sqrt(n);
  return k;
}

/* A geometry or a grid: its points, their screen coordinates (x, y right
 * and up, depth towards the viewer) and, for geometries, |displacement|. */
typedef struct {
  const double *x; /* now: deformed geometry, grid nodes */
  double *p, *d;   /* 3 per point; 1 per point (geometries) */
  size_t n;
  int nper; /* cells: 2 segments, 3 triangles, 4 quads; else dots */
  size_t ncells;
  const int64_t *conn;
  cgrid_grid_info gi; /* grids */
  int is_grid;
} source;

typedef struct {
  double depth;
  int32_t src, kind; /* FACE, SEGMENT, DOT, GRID_LINE */
  int64_t a, b;      /* cell, point, or a grid segment's two nodes */
} prim;
enum { FACE, SEGMENT, DOT, GRID_LINE };

typedef struct {
  source *s;
  int ns, ngeoms;
  double dmax, lo[2], hi[2]; /* screen box */
  prim *pr;
  size_t npr, cap;
} scene;

static void scene_free(scene *sc) {
  for (int i = 0; i < sc->ns; i++) {
    free(sc->s[i].p);
    free(sc->s[i].d);
  }
  free(sc->s);
  free(sc->pr);
}

static int oom(void) {
  fprintf(stderr, "cgrid: picture: out of memory\n");
  return CLI_FAIL;
}

/* Step 1: every 3-D geometry (with |x - x0|) and, when asked for or when
 * there is no geometry, every 3-D grid. */
/* A name kept by the options' `only` suffix. */
static int wanted(const char *name, const char *only) {
  size_t n = name ? strlen(name) : 0, k = only ? strlen(only) : 0;
  return !only || (n >= k && !strcmp(name + n - k, only));
}

static int gather(cgrid_model m, int grids, const char *only, scene *sc) {
  int ng = 0, ngr = 0;
  cgrid_model_num_geometries(m, &ng);
  cgrid_model_num_grids(m, &ngr);
  if (!(sc->s = calloc((size_t)ng + ngr + 1, sizeof(source)))) return oom();
  for (int k = 0; k < ng; k++) {
    cgrid_geometry g;
    cgrid_geometry_info in;
    const double *x0;
    source *s = &sc->s[sc->ns];
    if (cgrid_model_geometry_at(m, k, &g) || cgrid_geometry_get_info(g, &in)) goto bad;
    if (in.dim != 3 || !wanted(in.name, only)) continue;
    if (cgrid_geometry_coords(g, 0, &x0, NULL) || cgrid_geometry_coords(g, 1, &s->x, &s->n))
      goto bad;
    cgrid_geometry_get_cells(g, &s->nper, &s->ncells, &s->conn);
    if (!s->conn || s->nper < 2 || s->nper > 4) s->nper = 0;
    if (!(s->d = malloc((s->n ? s->n : 1) * sizeof(double)))) return oom();
    sc->ns++;
    for (size_t p = 0; p < s->n; p++) {
      const double *a = s->x + 3 * p, *b = x0 + 3 * p;
      s->d[p] = sqrt(pow(a[0] - b[0], 2) + pow(a[1] - b[1], 2) + pow(a[2] - b[2], 2));
      if (s->d[p] > sc->dmax) sc->dmax = s->d[p];
    }
  }
  sc->ngeoms = sc->ns;
  for (int i = 0; i < ngr && (grids || !sc->ngeoms); i++) {
    cgrid_grid g;
    source *s = &sc->s[sc->ns];
    if (cgrid_model_grid_at(m, i, &g) || cgrid_grid_get_info(g, &s->gi)) goto bad;
    if (s->gi.dim != 3 || !wanted(s->gi.name, only)) continue;
    if (cgrid_grid_coords(g, &s->x)) goto bad;
    s->n = s->gi.nnodes;
    s->is_grid = 1;
    sc->ns++;
  }
  if (sc->ns) return CLI_OK;
  fprintf(stderr, "cgrid: picture: the model has no 3-D geometry or grid\n");
  return CLI_FAIL;
bad:
  fprintf(stderr, "cgrid: picture: needs a built 3-D model: %s\n", cgrid_last_error());
  return CLI_FAIL;
}

/* Step 2: screen coordinates of every point, and their box. */
static int project(scene *sc, const camera *k) {
  sc->lo[0] = sc->lo[1] = INFINITY;
  sc->hi[0] = sc->hi[1] = -INFINITY;
  for (int i = 0; i < sc->ns; i++) {
    source *s = &sc->s[i];
    if (!(s->p = malloc((s->n ? s->n : 1) * 3 * sizeof(double)))) return oom();
    for (size_t q = 0; q < s->n; q++) {
      const double *x = s->x + 3 * q;
      double *p = s->p + 3 * q;
      p[0] = dot3(x, k->r);
      p[1] = dot3(x, k->u);
      p[2] = dot3(x, k->c);
      for (int c = 0; c < 2; c++) {
        sc->lo[c] = fmin(sc->lo[c], p[c]);
        sc->hi[c] = fmax(sc->hi[c], p[c]);
      }
    }
  }
  if (sc->lo[0] <= sc->hi[0] && isfinite(sc->lo[0] + sc->hi[0] + sc->lo[1] + sc->hi[1]))
    return CLI_OK;
  fprintf(stderr, "cgrid: picture: nothing to draw (no finite points)\n");
  return CLI_FAIL;
}

static int add(scene *sc, double depth, int src, int kind, int64_t a, int64_t b) {
  if (sc->npr == sc->cap) {
    size_t cap = sc->cap ? 2 * sc->cap : 4096;
    prim *np = realloc(sc->pr, cap * sizeof(prim));
    if (!np) return -1;
    sc->pr = np;
    sc->cap = cap;
  }
  sc->pr[sc->npr++] = (prim){depth, src, kind, a, b};
  return 0;
}

/* Grid i's segments on its faces: node a to its neighbour along axis ax,
 * where a lies on a face across another, non-periodic axis. */
static int add_grid_lines(scene *sc, int i) {
  const source *s = &sc->s[i];
  const int *n = s->gi.n, *per = s->gi.periodic;
  size_t stride[3] = {1, (size_t)n[0], (size_t)n[0] * n[1]};
  for (int kk = 0; kk < n[2]; kk++)
    for (int j = 0; j < n[1]; j++)
      for (int ii = 0; ii < n[0]; ii++) {
        int idx[3] = {ii, j, kk};
        size_t a = ii + stride[1] * j + stride[2] * kk;
        for (int ax = 0; ax < 3; ax++) {
          int on_face = 0;
          for (int b = 0; b < 3; b++)
            on_face |= b != ax && !per[b] && (idx[b] == 0 || idx[b] == n[b] - 1);
          if (!on_face || (idx[ax] + 1 >= n[ax] && !per[ax]) || n[ax] < 2) continue;
          size_t nb = idx[ax] + 1 < n[ax] ? a + stride[ax] : a - stride[ax] * (size_t)(n[ax] - 1);
          double depth = 0.5 * (s->p[3 * a + 2] + s->p[3 * nb + 2]);
          if (add(sc, depth, i, GRID_LINE, (int64_t)a, (int64_t)nb)) return oom();
        }
      }
  return CLI_OK;
}

/* Step 3: every cell, segment, dot and grid segment with its mean depth. */
static int collect(scene *sc) {
  for (int i = 0; i < sc->ns; i++) {
    const source *s = &sc->s[i];
    if (s->is_grid) {
      if (add_grid_lines(sc, i)) return CLI_FAIL;
      continue;
    }
    if (!s->nper)
      for (size_t q = 0; q < s->n; q++)
        if (add(sc, s->p[3 * q + 2], i, DOT, (int64_t)q, 0)) return oom();
    for (size_t e = 0; s->nper && e < s->ncells; e++) {
      double depth = 0;
      for (int q = 0; q < s->nper; q++) depth += s->p[3 * s->conn[e * s->nper + q] + 2];
      if (add(sc, depth / s->nper, i, s->nper == 2 ? SEGMENT : FACE, (int64_t)e, 0)) return oom();
    }
  }
  return CLI_OK;
}

static int by_depth(const void *a, const void *b) {
  double da = ((const prim *)a)->depth, db = ((const prim *)b)->depth;
  return (da > db) - (da < db);
}

typedef struct {
  int W, H;
  double fs, s, ox, oy; /* screen -> pixel: px = ox + s x, py = oy - s y */
  cli_rect plot, bar;
} layout;

/* Step 4: the drawing as wide as the picture allows, at most 0.9 W tall. */
static void lay_out(const scene *sc, int width, int title, layout *L) {
  L->W = width;
  L->fs = fmax(10, width / 80.0);
  double fs = L->fs, ml = 2 * fs, mr = 9.5 * fs, top = (title ? 2.6 : 1.0) * fs + fs,
         bottom = 5 * fs;
  double ex = sc->hi[0] - sc->lo[0], ey = sc->hi[1] - sc->lo[1], e = fmax(ex, ey);
  if (!(e > 0)) e = 1;
  ex += 0.06 * e;
  ey += 0.06 * e;
  double pw = width - ml - mr;
  L->s = fmin(pw / ex, 0.9 * width / ey);
  double ph = fmax(L->s * ey, 20 * fs);
  L->plot = (cli_rect){ml, top, pw, ph};
  L->bar = (cli_rect){ml + pw + 1.6 * fs, top + 1.6 * fs, 1.3 * fs, ph - 1.6 * fs};
  L->H = (int)ceil(top + ph + bottom);
  L->ox = ml + 0.5 * pw - L->s * 0.5 * (sc->lo[0] + sc->hi[0]);
  L->oy = top + 0.5 * ph + L->s * 0.5 * (sc->lo[1] + sc->hi[1]);
}

/* Colour of a value, dimmed by shade; a model that did not move is grey. */
static void paint(cairo_t *cr, const scene *sc, double d, double shade) {
  double rgb[3] = {0.78, 0.78, 0.8};
  if (sc->dmax > 0) cli_colormap(d / sc->dmax, rgb);
  cairo_set_source_rgb(cr, shade * rgb[0], shade * rgb[1], shade * rgb[2]);
}

/* Two-sided Lambert shade of a face from its deformed corners. */
static double lambert(const source *s, const int64_t *v, const camera *k) {
  const double *a = s->x + 3 * v[0], *b = s->x + 3 * v[1], *c = s->x + 3 * v[2];
  const double *d = s->nper == 4 ? s->x + 3 * v[3] : a; /* quads: the diagonals */
  double e1[3], e2[3], nrm[3];
  for (int i = 0; i < 3; i++) {
    e1[i] = c[i] - a[i];
    e2[i] = s->nper == 4 ? d[i] - b[i] : b[i] - a[i];
  }
  nrm[0] = e1[1] * e2[2] - e1[2] * e2[1];
  nrm[1] = e1[2] * e2[0] - e1[0] * e2[2];
  nrm[2] = e1[0] * e2[1] - e1[1] * e2[0];
  double len = sqrt(dot3(nrm, nrm));
  return 0.3 + 0.7 * (len > 0 ? fabs(dot3(nrm, k->l)) / len : 0.5);
}

/* Corner weights at face coordinates (u, w): bilinear on a quad (corners
 * 0 1 2 3 counter-clockwise from (0, 0)), barycentric on a triangle. */
static void weights(int nper, double u, double w, double *wt) {
  if (nper == 4) {
    wt[0] = (1 - u) * (1 - w), wt[1] = u * (1 - w), wt[2] = u * w, wt[3] = (1 - u) * w;
  } else {
    wt[0] = 1 - u - w, wt[1] = u, wt[2] = w;
  }
}

/* Piece (a, b) of a face split sub x sub, in face coordinates times sub: a
 * quad's cell, or a triangle's upward piece (flip 0) or the downward one
 * between two upward ones (flip 1). Returns the number of corners. */
static int piece(int nper, int a, int b, int flip, double uw[4][2]) {
  static const int quad[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  static const int tri[2][3][2] = {{{0, 0}, {1, 0}, {0, 1}}, {{1, 0}, {1, 1}, {0, 1}}};
  int n = nper == 4 ? 4 : 3;
  for (int q = 0; q < n; q++) {
    const int *o = nper == 4 ? quad[q] : tri[flip][q];
    uw[q][0] = a + o[0];
    uw[q][1] = b + o[1];
  }
  return n;
}

/* One face: corners v (3 or 4) at one shade; a face larger than 16 pixels
 * on screen is split into up to 8 x 8 pieces so that its colour follows its
 * corners' values. */
static void draw_face(cairo_t *cr, const scene *sc, const layout *L, const source *s,
                      const int64_t *v, double shade) {
  double px[4], py[4], d[4], size = 0, uw[4][2], wt[4];
  for (int i = 0; i < s->nper; i++) {
    px[i] = L->ox + L->s * s->p[3 * v[i]];
    py[i] = L->oy - L->s * s->p[3 * v[i] + 1];
    d[i] = s->d[v[i]];
  }
  for (int i = 0; i < s->nper; i++)
    size = fmax(size, hypot(px[i] - px[(i + 1) % s->nper], py[i] - py[(i + 1) % s->nper]));
  int sub = sc->dmax > 0 ? (int)fmin(8, fmax(1, ceil(size / 16))) : 1;
  cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE); /* no seams between faces; see render */
  for (int b = 0; b < sub; b++)
    for (int a = 0; a < (s->nper == 4 ? sub : sub - b); a++)
      for (int flip = 0; flip < (s->nper == 3 && a + b + 1 < sub ? 2 : 1); flip++) {
        int nc = piece(s->nper, a, b, flip, uw);
        double val = 0;
        for (int q = 0; q < nc; q++) {
          double x = 0, y = 0, dq = 0;
          weights(s->nper, uw[q][0] / sub, uw[q][1] / sub, wt);
          for (int i = 0; i < s->nper; i++) {
            x += wt[i] * px[i];
            y += wt[i] * py[i];
            dq += wt[i] * d[i];
          }
          val += dq / nc; /* the piece's colour: the mean of its corners' */
          if (q == 0)
            cairo_move_to(cr, x, y);
          else
            cairo_line_to(cr, x, y);
        }
        cairo_close_path(cr);
        paint(cr, sc, val, shade);
        cairo_fill(cr);
      }
  cairo_set_antialias(cr, CAIRO_ANTIALIAS_DEFAULT);
}

/* Step 5: the primitives back to front. */
static void draw_prims(cairo_t *cr, const scene *sc, const layout *L, const camera *k) {
  double dot = fmax(2, 0.22 * L->fs);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  for (size_t q = 0; q < sc->npr; q++) {
    const prim *pr = &sc->pr[q];
    const source *s = &sc->s[pr->src];
#define PX(i) (L->ox + L->s * s->p[3 * (i)]), (L->oy - L->s * s->p[3 * (i) + 1])
    if (pr->kind == DOT) {
      paint(cr, sc, s->d[pr->a], 1);
      cairo_rectangle(cr, L->ox + L->s * s->p[3 * pr->a] - 0.5 * dot,
                      L->oy - L->s * s->p[3 * pr->a + 1] - 0.5 * dot, dot, dot);
      cairo_fill(cr);
    } else if (pr->kind == GRID_LINE) {
      cairo_set_source_rgba(cr, 0.2, 0.2, 0.25, 0.45);
      cairo_set_line_width(cr, 0.7);
      cairo_move_to(cr, PX(pr->a));
      cairo_line_to(cr, PX(pr->b));
      cairo_stroke(cr);
    } else if (pr->kind == SEGMENT) {
      const int64_t *v = s->conn + 2 * pr->a;
      paint(cr, sc, 0.5 * (s->d[v[0]] + s->d[v[1]]), 1);
      cairo_set_line_width(cr, 1.5);
      cairo_move_to(cr, PX(v[0]));
      cairo_line_to(cr, PX(v[1]));
      cairo_stroke(cr);
    } else
      draw_face(cr, sc, L, s, s->conn + pr->a * s->nper, lambert(s, s->conn + pr->a * s->nper, k));
#undef PX
  }
}

/* Where axis a's label goes from the triad's centre: 1.3 times its arrow;
 * an arrow shorter than 0.4 of its length (the axis towards the viewer)
 * has its label 1.1 fs away, opposite the other two arrows. */
static void label_offset(const camera *k, int a, double len, double fs, double *ox, double *oy) {
  double dx = k->r[a] * len, dy = -k->u[a] * len;
  if (hypot(dx, dy) >= 0.4 * len) {
    *ox = 1.3 * dx;
    *oy = 1.3 * dy;
    return;
  }
  double sx = 0, sy = 0;
  for (int b = 0; b < 3; b++)
    if (b != a) {
      sx -= k->r[b];
      sy += k->u[b];
    }
  double n = hypot(sx, sy);
  *ox = n > 1e-9 ? 1.1 * fs * sx / n : -0.8 * fs;
  *oy = n > 1e-9 ? 1.1 * fs * sy / n : -0.8 * fs;
}

/* Step 6: x, y, z as the view turns them, the farthest first, moved up
 * and right as far as its arrows and labels need to stay 0.3 fs inside the
 * picture (an axis pointing straight down or left: from above or below). */
static void draw_triad(cairo_t *cr, const layout *L, const camera *k) {
  static const double rgb[3][3] = {{0.8, 0.1, 0.1}, {0.1, 0.55, 0.1}, {0.1, 0.2, 0.85}};
  double len = 2.0 * L->fs, down = 0, left = 0, lx[3], ly[3];
  cairo_font_extents_t fe;
  cairo_font_extents(cr, &fe);
  for (int a = 0; a < 3; a++) {
    char name[2] = {(char)('x' + a), 0};
    cairo_text_extents_t te;
    cairo_text_extents(cr, name, &te);
    label_offset(k, a, len, L->fs, &lx[a], &ly[a]);
    down = fmax(down, fmax(-k->u[a] * len, ly[a] + 0.5 * (fe.ascent + fe.descent)));
    left = fmax(left, fmax(-k->r[a] * len, -lx[a] + 0.5 * te.x_advance));
  }
  double cx = fmax(L->plot.x + 2.5 * L->fs, 0.3 * L->fs + left);
  double cy = fmin(L->H - 2.6 * L->fs, L->H - 0.3 * L->fs - down);
  int order[3] = {0, 1, 2};
  for (int a = 0; a < 3; a++)
    for (int b = a + 1; b < 3; b++)
      if (k->c[order[b]] < k->c[order[a]]) {
        int t = order[a];
        order[a] = order[b];
        order[b] = t;
      }
  cairo_set_line_width(cr, 2);
  for (int q = 0; q < 3; q++) {
    int a = order[q];
    cairo_set_source_rgb(cr, rgb[a][0], rgb[a][1], rgb[a][2]);
    cairo_move_to(cr, cx, cy);
    cairo_line_to(cr, cx + k->r[a] * len, cy - k->u[a] * len);
    cairo_stroke(cr);
    char name[2] = {(char)('x' + a), 0};
    cli_text(cr, cx + lx[a], cy + ly[a], 0.5, 0.5, name);
  }
}

/* The drawing, faces filled without antialiasing (antialiased edges of
 * neighbouring faces leave seams) at twice the size, then scaled down onto
 * the picture, which smooths the edges (at most 3000 pixels wide; wider
 * pictures are drawn at their own size). */
static int render(cairo_t *cr, const scene *sc, const layout *L, const camera *k) {
  int ss = L->W <= 3000 ? 2 : 1;
  cairo_surface_t *layer = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, ss * L->W, ss * L->H);
  cairo_t *lc = cairo_create(layer);
  cairo_scale(lc, ss, ss);
  draw_prims(lc, sc, L, k);
  cairo_status_t cs = cairo_status(lc);
  cairo_destroy(lc);
  if (cs == CAIRO_STATUS_SUCCESS) {
    cairo_save(cr);
    cairo_scale(cr, 1.0 / ss, 1.0 / ss);
    cairo_set_source_surface(cr, layer, 0, 0);
    cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_GOOD);
    cairo_paint(cr);
    cairo_restore(cr);
  } else
    fprintf(stderr, "cgrid: picture of %dx%d pixels: %s\n", ss * L->W, ss * L->H,
            cairo_status_to_string(cs));
  cairo_surface_destroy(layer);
  return cs == CAIRO_STATUS_SUCCESS ? CLI_OK : CLI_FAIL;
}

int cli_picture_3d(const char *path, cgrid_model m, const cli_plot_opts *o) {
  scene sc = {0};
  layout L;
  camera k = make_camera(o->azimuth, o->elevation);
  int rc = gather(m, o->grids, o->only, &sc);
  if (!rc) rc = project(&sc, &k);
  if (!rc) rc = collect(&sc);
  if (rc) {
    scene_free(&sc);
    return rc;
  }
  qsort(sc.pr, sc.npr, sizeof(prim), by_depth);
  lay_out(&sc, o->width, o->title != NULL, &L);
  cairo_surface_t *surf;
  cairo_t *cr = cli_canvas(L.W, L.H, L.fs, &surf);
  if (!cr) {
    scene_free(&sc);
    return CLI_FAIL;
  }
  rc = render(cr, &sc, &L, &k);
  if (rc) {
    cairo_destroy(cr);
    cairo_surface_destroy(surf);
    scene_free(&sc);
    return rc;
  }
  draw_triad(cr, &L, &k);
  cairo_set_source_rgb(cr, 0, 0, 0);
  char cap[128];
  snprintf(cap, sizeof cap, "azimuth %g\xc2\xb0, elevation %g\xc2\xb0; orthographic, y up",
           o->azimuth, o->elevation);
  cli_text(cr, L.plot.x + L.plot.w, L.H - 1.2 * L.fs, 1, 1, cap);
  if (o->title) {
    cairo_set_font_size(cr, 1.25 * L.fs);
    cli_text(cr, L.plot.x, 0.6 * L.fs, 0, 0, o->title);
    cairo_set_font_size(cr, L.fs);
  }
  cli_draw_colorbar(cr, L.bar, sc.dmax, "|displacement|", L.fs);
  scene_free(&sc);
  return cli_canvas_finish(cr, surf, path);
}
