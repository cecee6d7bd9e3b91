/* Case files: the `copies:` block of a control grid (case_copies.c), a
 * row of rotated copies of the grid and of its geometries. */
#ifndef CGRID_CASE_COPIES_H
#define CGRID_CASE_COPIES_H

#include "yaml_util.h"

/* The grid's name as the case creates it: "<name>@0" when n has copies. */
void cgrid_case_grid_name(const cy_node *n, const char *name, char *out, size_t cap);
/* Make the copies of g (already "<name>@0", fully set up) that the block
 * cp asks for, with their geometries and, when shared, the linked
 * variables "<name>.<face>...". */
cgrid_status cgrid_case_copies(cgrid_case c, const cy_node *cp, cgrid_grid g, const char *name);
/* case.c: rename the case geometry `name` to "<name>@0" and add the
 * copies "<name>@k" at R[9k], t[3k] (k = 1..count-1); out[k] the copies. */
cgrid_status cgrid_case_geometry_copies(cgrid_case c, const char *name, int count, const double *R,
                                        const double *t, cgrid_geometry *out);
/* Rename a geometry of the model (before the build). */
void cgrid_case_geometry_rename(cgrid_geometry geom, const char *name);
/* 1 when the default association should skip this pair: copies of one
 * block with other indices. */
int cgrid_case_pair_apart(cgrid_grid g, cgrid_geometry geom);
/* A geometry copied by a grid's copies: the number of copies and the grid's
 * name as the case file gives it (without "@0"); 0 if it is no copy. */
int cgrid_case_copies_of(cgrid_model m, cgrid_geometry geom, char *grid, size_t cap);

#endif
