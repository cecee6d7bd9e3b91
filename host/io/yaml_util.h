/* Typed access to a libyaml document with errors that name the file, the
 * line and the key path ("case.yaml:14: control_grids[0].dims: ..."). */
#ifndef CGRID_YAML_UTIL_H
#define CGRID_YAML_UTIL_H

#include <yaml.h>

#include "cgrid_impl.h"

typedef struct {
  yaml_document_t doc;
  const char *file;
} cy_doc;

typedef struct {
  cy_doc *d;
  yaml_node_t *node;
  char path[256];
} cy_node;

cgrid_status cy_load(cy_doc *d, const char *file);
void cy_free(cy_doc *d);
cy_node cy_root(cy_doc *d);
int cy_line(const cy_node *n);
int cy_is_map(const cy_node *n);
int cy_is_seq(const cy_node *n);
int cy_is_scalar(const cy_node *n);
const char *cy_scalar(const cy_node *n); /* NULL unless a scalar */
/* Child by key (found = 0 when absent). */
cy_node cy_get(const cy_node *map, const char *key, int *found);
size_t cy_len(const cy_node *seq);
cy_node cy_at(const cy_node *seq, size_t i);
/* Every key of map must be in allowed (NULL-terminated). */
cgrid_status cy_keys(const cy_node *map, const char *const *allowed);
cgrid_status cy_expect(const cy_node *n, const char *what); /* error "expected what, got ..." */
cgrid_status cy_int(const cy_node *n, long min, long *v);
/* An integer in [min, max]; above max: "too large". */
cgrid_status cy_int_range(const cy_node *n, long min, long max, long *v);
cgrid_status cy_double(const cy_node *n, double *v);
cgrid_status cy_bool(const cy_node *n, int *v);
cgrid_status cy_string(const cy_node *n, const char **s);
/* A sequence of numbers of length in [nmin, nmax]; *n gets the count. */
cgrid_status cy_doubles(const cy_node *seq, double *v, int nmin, int nmax, int *n);
/* Integers in [min, INT_MAX]. */
cgrid_status cy_ints(const cy_node *seq, long *v, int nmin, int nmax, long min, int *n);
/* One of the words; *idx its position. */
cgrid_status cy_enum(const cy_node *n, const char *const *words, int *idx);

#endif
