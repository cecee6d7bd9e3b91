/* Internals of meshes read from files (layer 1: formats). */
#ifndef CGRID_MESH_IMPL_H
#define CGRID_MESH_IMPL_H

#include <stdio.h>

#include "cgrid_impl.h"

typedef struct {
  char name[128];
  size_t nelem;
  int *etype;      /* VTK/SU2 element type per element */
  size_t *eoff;    /* nelem+1 offsets into enodes */
  int64_t *enodes;
  size_t npts;     /* unique points of the marker, ascending */
  int64_t *pts;
} cgrid_marker;

struct cgrid_mesh_s {
  cgrid_format format;
  char variant[32];     /* format_name */
  char header[512];     /* airfoil name line, STL solid name, ... */
  char path[4096];      /* where it was read from (CGNS writes back a copy) */
  int dim;
  size_t npts;
  double *x;
  /* uniform cells for normals/output */
  int nper;
  size_t ncells;
  int64_t *conn;
  /* general elements (SU2) */
  size_t nelem;
  int *etype;
  size_t *eoff;
  int64_t *enodes;
  int64_t *eid;         /* trailing element ids as read (-1 none) */
  int64_t *pid;         /* trailing point ids as read (-1 none) */
  size_t npoin_domain;  /* SU2 "NPOIN= n ndomain" second number, 0 none */
  int nmark;
  cgrid_marker *marks;
  /* structured blocks (Plot3D, CGNS structured zones) */
  int nblocks;
  int (*bdims)[3];
  int *iblank;          /* npts, NULL if none */
  int lednicer_nu;      /* Lednicer: points on the upper surface */
  char *tail;           /* SU2: text after the markers, kept verbatim */
  size_t npy_header;    /* NPY: header length as read (kept when writing) */
  int (*cgz)[3];        /* CGNS: base, zone, coordinate data type per block */
};

/* A line reader that counts lines and strips CR. */
typedef struct {
  FILE *f;
  const char *path;
  char *line;
  size_t cap;
  long lineno;
  long size; /* bytes in the file: no count in it can exceed this */
  cgrid_status err; /* why the reading stopped early (a line too long, a NUL byte) */
  char buf[16384];  /* read ahead */
  size_t bpos, blen;
} cgrid_lines;
cgrid_status cgrid_lines_open(cgrid_lines *r, const char *path);
/* Next line; 0 at end of file or on an error (r->err). */
int cgrid_lines_next(cgrid_lines *r);
/* After the last line: r->err, or CGRID_ERR_IO on a read error. */
cgrid_status cgrid_lines_end(const cgrid_lines *r);
void cgrid_lines_close(cgrid_lines *r);
/* Parse up to max doubles from s; returns the count, -1 on a bad token
 * (*bad points at it). */
int cgrid_parse_doubles(const char *s, double *v, int max, const char **bad);
int cgrid_blank_or_comment(const char *s, const char *comment_chars);

/* Cells as VTK cells (types 1 vertex, 3 line, 4 poly-line, 5 triangle,
 * 9 quad, 10 tetra, 12 hexahedron, 13 wedge, 14 pyramid, 7 polygon). */
typedef struct {
  size_t n;
  int *type;
  size_t *off; /* n+1 */
  int64_t *conn;
} cgrid_cellset;
/* SU2 elements, else uniform cells, else structured blocks as quads/hexes
 * (Plot3D; any_blocks: CGNS zones too), else lines (a 2-D curve) or
 * vertices. Free with cgrid_cellset_free, also after a failure. */
cgrid_status cgrid_mesh_cellset(const struct cgrid_mesh_s *m, int any_blocks, cgrid_cellset *c);
/* n cells of nper points each (2: lines, 3: triangles, 4: quads, 8: hexes). */
cgrid_status cgrid_cellset_uniform(cgrid_cellset *c, int nper, size_t n, const int64_t *conn);
/* Points without cells: curve != 0: npts-1 lines through them in order. */
cgrid_status cgrid_cellset_points(cgrid_cellset *c, size_t npts, int curve);
void cgrid_cellset_free(cgrid_cellset *c);

cgrid_status cgrid_mesh_alloc(cgrid_mesh *out, cgrid_format fmt, const char *path);
cgrid_status cgrid_mesh_set_points(struct cgrid_mesh_s *m, int dim, size_t npts, double *x);

/* ---- the format table: one entry per format, in its io_*.c file;
 * formats.c lists them all (docs/contributing.md) ---------------------- */
enum {
  CGRID_FORMAT_CURVE = 1,      /* 2-D points without cells are a curve in file order */
  CGRID_FORMAT_BLOCK_CELLS = 2 /* its structured blocks are its cells (quads, hexes) */
};
typedef struct {
  const char *name;       /* for cgrid_format_from_name, `format:` and messages */
  const char *aliases;    /* other names, blank-separated ("": none) */
  const char *extensions; /* file extensions that select it, blank-separated, no dot */
  /* 1 if a file whose extension selects no format is of this one, from its
   * first n bytes (NUL-terminated; NULL: never guessed from content) */
  int (*probe)(const unsigned char *head, size_t n);
  /* NULL: write only. A mesh allocated with CGRID_FMT_AUTO becomes this
   * format's. */
  cgrid_status (*read)(const char *path, int dim_hint, cgrid_mesh *out);
  /* into an open temporary that cgrid_mesh_write_as renames when it
   * succeeds; marker: SU2 surface files (-1: all points) */
  cgrid_status (*write)(const struct cgrid_mesh_s *m, const double *x, int marker, FILE *f);
  /* or to the path itself, atomically (formats whose library opens the
   * file); at most one of write and write_file */
  cgrid_status (*write_file)(const struct cgrid_mesh_s *m, const double *x, const char *path);
  unsigned flags; /* CGRID_FORMAT_* */
} cgrid_format_ops;

/* Entry of format id, NULL if none. Ids run from 1 to cgrid_format_end()-1. */
const cgrid_format_ops *cgrid_format_get(cgrid_format id);
int cgrid_format_end(void);
/* The format an extension (no dot) selects, else CGRID_FMT_AUTO. */
cgrid_format cgrid_format_from_extension(const char *ext);
/* What cgrid_mesh_read with CGRID_FMT_AUTO reads path as: its extension,
 * else a format's name as extension, else the first probe that says yes,
 * else points. */
cgrid_format cgrid_format_detect(const char *path);
/* "points, airfoil, ... or npy": the names of the formats that read. */
const char *cgrid_format_readable_names(char *buf, size_t size);
/* Flags of format id (0 if none). */
unsigned cgrid_format_flags(cgrid_format id);
/* A format beyond the built-in list, for programs and tests that embed
 * the library; ops stays borrowed. Not thread-safe: before reading any
 * file. A name, alias or extension that is taken fails DUPLICATE. */
cgrid_status cgrid_format_add(const cgrid_format_ops *ops, cgrid_format *id);

/* Legacy ASCII UNSTRUCTURED_GRID of points x (npts*dim) with the point
 * vectors "displacement" = x - x0. */
void cgrid_vtk_legacy(FILE *f, const char *title, int dim, size_t npts, const double *x,
                      const double *x0, const cgrid_cellset *c);

#define CGRID_PARSE_ERR(r, ...) \
  cgrid_error_set(CGRID_ERR_PARSE, __FILE__, __LINE__, __func__, __VA_ARGS__)

#endif
