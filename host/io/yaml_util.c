/* libyaml document helpers: every error names file:line: key path. */
#include "yaml_util.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

/* The first document of the stream, composed from libyaml's events here
 * rather than by yaml_parser_load: the nesting depth is capped as the
 * events arrive (libyaml's own composer takes minutes on a deeply nested
 * file of a few hundred kilobytes). Nodes keep their start marks for the
 * line numbers of messages; aliases refer to their anchored node. */
typedef struct {
  int node, is_map, key; /* key: a mapping's pending key node (0: none) */
} frame;

typedef struct {
  yaml_document_t *doc;
  frame *stack;
  int depth, max_depth;
  struct {
    char *name;
    int node;
  } * anchors;
  size_t nanchors;
} composer;

/* Attach node id to the open collection (or make it the root). */
static int attach(composer *c, int id) {
  if (!c->depth) return 1;
  frame *f = &c->stack[c->depth - 1];
  if (!f->is_map) return yaml_document_append_sequence_item(c->doc, f->node, id);
  if (!f->key) {
    f->key = id;
    return 1;
  }
  int ok = yaml_document_append_mapping_pair(c->doc, f->node, f->key, id);
  f->key = 0;
  return ok;
}

static int remember(composer *c, const yaml_char_t *anchor, int id) {
  if (!anchor) return 1;
  void *grown = realloc(c->anchors, (c->nanchors + 1) * sizeof *c->anchors);
  if (!grown) return 0;
  c->anchors = grown;
  c->anchors[c->nanchors].name = strdup((const char *)anchor);
  c->anchors[c->nanchors].node = id;
  return c->anchors[c->nanchors++].name != NULL;
}

static void set_mark(yaml_document_t *doc, int id, yaml_mark_t m) {
  doc->nodes.start[id - 1].start_mark = m;
}

/* One event; 1 to go on, 0 done (the document ended), -1 error (st set). */
static int compose_event(composer *c, yaml_event_t *e, const char *file, cgrid_status *st) {
  int id = 0;
  size_t line = e->start_mark.line + 1;
  switch (e->type) {
    case YAML_SCALAR_EVENT:
      id = yaml_document_add_scalar(c->doc, NULL, e->data.scalar.value, (int)e->data.scalar.length,
                                    e->data.scalar.style);
      if (id) set_mark(c->doc, id, e->start_mark);
      if (!id || !remember(c, e->data.scalar.anchor, id) || !attach(c, id)) break;
      return 1;
    case YAML_SEQUENCE_START_EVENT:
    case YAML_MAPPING_START_EVENT: {
      if (c->depth >= c->max_depth) {
        *st = CGRID_ERR(CGRID_ERR_PARSE, "%s:%zu: lists and mappings nested deeper than %d levels",
                        file, line, c->max_depth);
        return -1;
      }
      int map = e->type == YAML_MAPPING_START_EVENT;
      id = map ? yaml_document_add_mapping(c->doc, NULL, e->data.mapping_start.style)
               : yaml_document_add_sequence(c->doc, NULL, e->data.sequence_start.style);
      if (id) set_mark(c->doc, id, e->start_mark);
      const yaml_char_t *anchor =
          map ? e->data.mapping_start.anchor : e->data.sequence_start.anchor;
      if (!id || !remember(c, anchor, id) || !attach(c, id)) break;
      frame f = {id, map, 0};
      c->stack[c->depth++] = f;
      return 1;
    }
    case YAML_SEQUENCE_END_EVENT:
    case YAML_MAPPING_END_EVENT:
      c->depth--;
      return 1;
    case YAML_ALIAS_EVENT:
      for (size_t i = c->nanchors; i-- > 0;)
        if (!strcmp(c->anchors[i].name, (const char *)e->data.alias.anchor))
          id = c->anchors[i].node;
      if (!id) {
        *st = CGRID_ERR(CGRID_ERR_PARSE, "%s:%zu: alias '*%.60s' names no anchor before it", file,
                        line, (const char *)e->data.alias.anchor);
        return -1;
      }
      if (!attach(c, id)) break;
      return 1;
    case YAML_DOCUMENT_END_EVENT:
    case YAML_STREAM_END_EVENT:
      return 0;
    default: /* stream and document start */
      return 1;
  }
  *st = CGRID_ERR(CGRID_ERR_OUT_OF_MEMORY, "%s:%zu: out of memory composing the YAML document",
                  file, line);
  return -1;
}

static cgrid_status compose(yaml_parser_t *p, yaml_document_t *doc, const char *file) {
  composer c = {doc, NULL, 0, cgrid_max_depth(), NULL, 0};
  cgrid_status st = CGRID_SUCCESS;
  if (!yaml_document_initialize(doc, NULL, NULL, NULL, 1, 1))
    return CGRID_ERR(CGRID_ERR_OUT_OF_MEMORY, "%s: cannot start a YAML document", file);
  CGRID_TRY(st, cgrid_calloc((size_t)c.max_depth, sizeof *c.stack, &c.stack), done);
  for (int more = 1; more > 0;) {
    yaml_event_t e;
    if (!yaml_parser_parse(p, &e)) {
      st = CGRID_ERR(CGRID_ERR_PARSE, "%s:%zu: YAML syntax error: %s%s%s", file,
                     p->problem_mark.line + 1, p->problem ? p->problem : "unknown",
                     p->context ? " " : "", p->context ? p->context : "");
      break;
    }
    more = compose_event(&c, &e, file, &st);
    yaml_event_delete(&e);
  }
done:
  for (size_t i = 0; i < c.nanchors; i++) free(c.anchors[i].name);
  free(c.anchors);
  free(c.stack);
  if (st) yaml_document_delete(doc);
  return st;
}

cgrid_status cy_load(cy_doc *d, const char *file) {
  memset(d, 0, sizeof *d);
  d->file = file;
  FILE *f = fopen(file, "rb");
  CGRID_CHECK(f != NULL, CGRID_ERR_IO, "cannot open case file '%s': %s", file, strerror(errno));
  struct stat sb; /* a folder opens on Linux, and reads as an "input error" */
  if (fstat(fileno(f), &sb) == 0 && S_ISDIR(sb.st_mode)) {
    fclose(f);
    return CGRID_ERR(CGRID_ERR_INVALID_ARG, "%s: is a directory, expected a case file (.yaml)", file);
  }
  yaml_parser_t p;
  yaml_parser_initialize(&p);
  yaml_parser_set_input_file(&p, f);
  cgrid_status st = compose(&p, &d->doc, file);
  if (!st && !yaml_document_get_root_node(&d->doc)) {
    yaml_document_delete(&d->doc);
    st = CGRID_ERR(CGRID_ERR_PARSE, "%s: the case file is empty", file);
  }
  yaml_parser_delete(&p);
  fclose(f);
  if (st) memset(&d->doc, 0, sizeof d->doc);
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
  if (n->node->type == YAML_SEQUENCE_NODE) {
    size_t len = (size_t)(n->node->data.sequence.items.top - n->node->data.sequence.items.start);
    if (!len) return "an empty list";
    snprintf(buf, cap, "a list of %zu", len);
    return buf;
  }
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

cgrid_status cy_int_range(const cy_node *n, long min, long max, long *v) {
  const char *s = cy_scalar(n);
  char *end;
  errno = 0;
  long x = s ? strtol(s, &end, 10) : 0;
  int whole = s && end != s && !*end;
  if (whole && ((errno == ERANGE && x == LONG_MAX) || (!errno && x > max)))
    return CGRID_ERR(CGRID_ERR_INVALID_ARG, "%s:%d: %s: %.40s is too large (at most %ld)",
                     n->d->file, cy_line(n), n->path, s, max);
  if (!whole || errno || x < min) {
    char what[64];
    snprintf(what, sizeof what, min == 1 ? "a positive integer" : "an integer >= %ld", min);
    return cy_expect(n, what);
  }
  *v = x;
  return CGRID_SUCCESS;
}

cgrid_status cy_int(const cy_node *n, long min, long *v) {
  return cy_int_range(n, min, LONG_MAX, v);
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
  if (cy_is_seq(seq) && ((int)len < nmin || (int)len > nmax)) /* "got 3 numbers" */
    return CGRID_ERR(CGRID_ERR_PARSE, "%s:%d: %s: expected %s, got %zu number%s", seq->d->file,
                     cy_line(seq), seq->path, what, len, len == 1 ? "" : "s");
  if (!cy_is_seq(seq)) return cy_expect(seq, what);
  for (size_t i = 0; i < len; i++) {
    cy_node it = cy_at(seq, i);
    CGRID_CALL(cy_double(&it, &v[i]));
  }
  if (n) *n = (int)len;
  return CGRID_SUCCESS;
}

cgrid_status cy_ints(const cy_node *seq, long *v, int nmin, int nmax, long min, int *n) {
  char what[64];
  snprintf(what, sizeof what,
           nmin == nmax ? "a list of %d integers" : "a list of %d to %d integers", nmin, nmax);
  size_t len = cy_len(seq);
  if (!cy_is_seq(seq) || (int)len < nmin || (int)len > nmax) return cy_expect(seq, what);
  for (size_t i = 0; i < len; i++) {
    cy_node it = cy_at(seq, i);
    CGRID_CALL(cy_int_range(&it, min, INT_MAX, &v[i]));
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
