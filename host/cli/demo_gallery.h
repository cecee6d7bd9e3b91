/* The paper's gallery as built-in demos (cgrid demo NAME): shared helpers.
 * Each demo writes DIR/NAME.png and DIR/NAME.json (the summary, also
 * printed) through one output set, so its files appear together or not at
 * all. */
#ifndef CGRID_DEMO_GALLERY_H
#define CGRID_DEMO_GALLERY_H

#include <jansson.h>

#include "cli.h"
#include "demo_util.h" /* TRY: a failed library call, its message, exit code, done */

typedef struct {
  const char *name;
  cgrid_outset os;
  char png[4096], json[4096];
  const char *png_tmp, *json_tmp;
} gal_out;

/* *keep = *m when st is success and keep is given, else *m destroyed;
 * returns st. */
cgrid_status gal_keep(cgrid_model *m, cgrid_model *keep, cgrid_status st);

/* Declares DIR/NAME.png and DIR/NAME.json. 0 or the exit code. */
int gal_begin(gal_out *o, const char *name, const char *dir);
/* Declares DIR/FILE as another output; *tmp is where to write it. */
int gal_extra(gal_out *o, const char *dir, const char *file, char *path, size_t n,
              const char **tmp);
/* Writes n points of dim-D coordinates x as "x y [z]" lines (a comment
 * first) to DIR/FILE, an output of the set: the geometry a case file can
 * read. 0 or the exit code. */
int gal_points(gal_out *o, const char *dir, const char *file, const double *x, size_t n, int dim,
               const char *comment);
/* Writes the summary (stolen) to NAME.json, prints it, commits every file
 * and lists them. 0 or the exit code. */
int gal_finish(gal_out *o, json_t *summary);
/* Aborts an unfinished set (safe after gal_finish). */
void gal_end(gal_out *o);

/* A point set drawn in a section picture: components (a, b) of points
 * idx[0..n-1] (all n points from 0 when idx is NULL) of dim-D coordinates,
 * original and deformed. line: 1 joins them in order, 0 draws dots. */
typedef struct {
  const double *x0, *x1;
  int dim, a, b, line;
  size_t n;
  const size_t *idx;
  const double *rgb; /* colour of the deformed one (NULL: red lines, blue dots) */
  int no_original;   /* 1: only the deformed one is drawn */
  double width;      /* line width of the deformed one (0: 2) */
} gal_curve;
/* PNG of curves, 1200 pixels wide, the original dashed black (dots grey),
 * the deformed red (dots blue), on equal axes with ticks, numbers and the
 * components' names (c[0].a, c[0].b); title on top, legend below. */
int gal_picture_curves(const char *path, const char *title, const char *legend, int ncurves,
                       const gal_curve *c);

/* The demos, one per function (demo.c's table). */
int demo_rae2822(const char *device, const char *out);
int demo_fig4(const char *device, const char *out);
int demo_fig5(const char *device, const char *out);
int demo_fig6(const char *device, const char *out);
int demo_ffd_vs_cgrid(const char *device, const char *out);
int demo_wing(const char *device, const char *out);
int demo_manifold(const char *device, const char *out);

/* Data files of the repository's data/ folder, embedded at build time. */
extern const char gal_naca0012_dat[];
extern const char gal_rae2822_dat[];
/* Parses "x y" lines of an embedded airfoil file (other lines skipped)
 * into a new array of 2*n values. 0 or the exit code. */
int gal_parse_points(const char *text, double **xy, size_t *n);

#endif
