/* libyaml document helpers: every error names file:line: key path. */
#include "yaml_util.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

cgrid_status cy_load(cy_doc *d, const char *file) {
  memset(d, 0, sizeof *d);
  d->file = file;
  FILE *f = fopen(file, "rb");
  CGRID_CHECK(f != NULL, CGRID_ERR_IO, "cannot open case file '%s': %s", file, strerror(errno));
  yaml_parser_t p;
  yaml_parser_initialize(&p);
  yaml_parser_set_input_file(&p, f);
  int ok = yaml_parser_load(&p, &d->doc);
  cgrid_status st = CGRID_SUCCESS;
  if (!ok)
    st = CGRID_ERR(CGRID_ERR_PARSE, "%s:%zu: YAML syntax error: %s%s%s", file,
                   p.problem_mark.line + 1, p.problem ? p.problem : "unknown",
                   p.context ? " " : "", p.context ? p.context : "");
  else if (!yaml_document_get_root_node(&d->doc)) {
    yaml_document_delete(&d->doc);
    st = CGRID_ERR(CGRID_ERR_PARSE, "%s: the case file is empty", file);
    ok = 0;
  }
  yaml_parser_delete(&p);
  fclose(f);
  if (!ok) memset(&d->doc, 0, sizeof d->doc);
  return st;
}

void cy_free(cy_doc *d) {
  if (d->doc.nodes.start) yaml_document_delete(&d->doc);
}

cy_node cy_root(cy_doc *d) {
  cy_node n = {d, yaml_document_get_root_node(&d->doc), ""};
  return n;
}

int cy_line(const cy_node *n) { return n->node ? (int)n->node->start_mark.line + 1 : 0; }
int cy_is_map(const cy_node *n) { return n->node && n->node->type == YAML_MAPPING_NODE; }
int cy_is_seq(const cy_node *n) { return n->node && n->node->type == YAML_SEQUENCE_NODE; }
int cy_is_scalar(const cy_node *n) { return n->node && n->node->type == YAML_SCALAR_NODE; }

const char *cy_scalar(const cy_node *n) {
  return cy_is_scalar(n) ? (const char *)n->node->data.scalar.value : NULL;
}

static void join(char *out, size_t cap, const char *base, const char *key) {
  snprintf(out, cap, "%s%s%s", base, *base ? "." : "", key);
}

cy_node cy_get(const cy_node *map, const char *key, int *found) {
  cy_node r = {map->d, NULL, ""};
  join(r.path, sizeof r.path, map->path, key);
  if (found) *found = 0;
  if (!cy_is_map(map)) return r;
  for (yaml_node_pair_t *p = map->node->data.mapping.pairs.start;
       p < map->node->data.mapping.pairs.top; p++) {
    yaml_node_t *k = yaml_document_get_node(&map->d->doc, p->key);
    if (k && k->type == YAML_SCALAR_NODE && !strcmp((const char *)k->data.scalar.value, key)) {
      r.node = yaml_document_get_node(&map->d->doc, p->value);
      if (found) *found = 1;
      return r;
    }
  }
  return r;
}

size_t cy_len(const cy_node *seq) {
  return cy_is_seq(seq) ? (size_t)(seq->node->data.sequence.items.top -
                                   seq->node->data.sequence.items.start)
                        : 0;
}

cy_node cy_at(const cy_node *seq, size_t i) {
  cy_node r = {seq->d, NULL, ""};
  snprintf(r.path, sizeof r.path, "%s[%zu]", seq->path, i);
  if (i < cy_len(seq))
    r.node = yaml_document_get_node(&seq->d->doc, seq->node->data.sequence.items.start[i]);
  return r;
}

static const char *describe(const cy_node *n, char *buf, size_t cap) {
  if (!n->node) return "nothing";
  if (n->node->type == YAML_MAPPING_NODE) return "a mapping";
  if (n->node->type == YAML_SEQUENCE_NODE) return "a list";
  snprintf(buf, cap, "'%.60s'", (const char *)n->node->data.scalar.value);
  return buf;
}

cgrid_status cy_expect(const cy_node *n, const char *what) {
  char buf[80];
  return CGRID_ERR(CGRID_ERR_PARSE, "%s:%d: %s: expected %s, got %s", n->d->file, cy_line(n),
                   n->path, what, describe(n, buf, sizeof buf));
}

cgrid_status cy_keys(const cy_node *map, const char *const *allowed) {
  if (!cy_is_map(map)) return cy_expect(map, "a mapping");
  for (yaml_node_pair_t *p = map->node->data.mapping.pairs.start;
       p < map->node->data.mapping.pairs.top; p++) {
    yaml_node_t *k = yaml_document_get_node(&map->d->doc, p->key);
    const char *key = k && k->type == YAML_SCALAR_NODE ? (const char *)k->data.scalar.value : "?";
    int ok = 0;
    for (int i = 0; allowed[i] && !ok; i++) ok = !strcmp(allowed[i], key);
    if (!ok) {
      char list[512] = "";
      size_t used = 0;
      for (int i = 0; allowed[i] && used < sizeof list; i++)
        used += snprintf(list + used, sizeof list - used, "%s%s", i ? ", " : "", allowed[i]);
      return CGRID_ERR(CGRID_ERR_PARSE, "%s:%zu: %s: unknown key '%s' (expected one of: %s)",
                       map->d->file, k ? k->start_mark.line + 1 : 0,
                       map->path[0] ? map->path : "top level", key, list);
    }
  }
  return CGRID_SUCCESS;
}

cgrid_status cy_int(const cy_node *n, long min, long *v) {
  const char *s = cy_scalar(n);
  char *end;
  errno = 0;
  long x = s ? strtol(s, &end, 10) : 0;
  if (!s || end == s || *end || errno || x < min) {
    char what[64];
    snprintf(what, sizeof what, min == 1 ? "a positive integer" : "an integer >= %ld", min);
    return cy_expect(n, what);
  }
  *v = x;
  return CGRID_SUCCESS;
}

cgrid_status cy_double(const cy_node *n, double *v) {
  const char *s = cy_scalar(n);
  char *end;
  double x = s ? strtod(s, &end) : 0;
  if (!s || end == s || *end || !isfinite(x)) return cy_expect(n, "a finite number");
  *v = x;
  return CGRID_SUCCESS;
}

cgrid_status cy_bool(const cy_node *n, int *v) {
  const char *s = cy_scalar(n);
  if (s && (!strcasecmp(s, "true") || !strcasecmp(s, "yes") || !strcmp(s, "1"))) *v = 1;
  else if (s && (!strcasecmp(s, "false") || !strcasecmp(s, "no") || !strcmp(s, "0"))) *v = 0;
  else return cy_expect(n, "true or false");
  return CGRID_SUCCESS;
}

cgrid_status cy_string(const cy_node *n, const char **s) {
  *s = cy_scalar(n);
  if (!*s || !**s) return cy_expect(n, "a non-empty string");
  return CGRID_SUCCESS;
}

cgrid_status cy_doubles(const cy_node *seq, double *v, int nmin, int nmax, int *n) {
  char what[64];
  snprintf(what, sizeof what, nmin == nmax ? "a list of %d numbers" : "a list of %d to %d numbers",
           nmin, nmax);
  size_t len = cy_len(seq);
  if (!cy_is_seq(seq) || (int)len < nmin || (int)len > nmax) return cy_expect(seq, what);
  for (size_t i = 0; i < len; i++) {
    cy_node it = cy_at(seq, i);
    CGRID_CALL(cy_double(&it, &v[i]));
  }
  if (n) *n = (int)len;
  return CGRID_SUCCESS;
}

cgrid_status cy_ints(const cy_node *seq, long *v, int nmin, int nmax, long min, int *n) {
  char what[64];
  snprintf(what, sizeof what, nmin == nmax ? "a list of %d integers" : "a list of %d to %d integers",
           nmin, nmax);
  size_t len = cy_len(seq);
  if (!cy_is_seq(seq) || (int)len < nmin || (int)len > nmax) return cy_expect(seq, what);
  for (size_t i = 0; i < len; i++) {
    cy_node it = cy_at(seq, i);
    CGRID_CALL(cy_int(&it, min, &v[i]));
  }
  if (n) *n = (int)len;
  return CGRID_SUCCESS;
}

cgrid_status cy_enum(const cy_node *n, const char *const *words, int *idx) {
  const char *s = cy_scalar(n);
  for (int i = 0; s && words[i]; i++)
    if (!strcmp(s, words[i])) {
      *idx = i;
      return CGRID_SUCCESS;
    }
  char what[256] = "one of ";
  size_t used = strlen(what);
  for (int i = 0; words[i] && used < sizeof what; i++)
    used += snprintf(what + used, sizeof what - used, "%s%s", i ? ", " : "", words[i]);
  return cy_expect(n, what);
}
