/* The format table: every file format the library reads or writes, one
 * line each, in the order of cgrid_format. A format's entry (its name,
 * extensions, probe, reader and writer) lives in its own io_*.c file. */
#include <stdio.h>
#include <string.h>
#include <strings.h>

#include "mesh_impl.h"

#define CGRID_FORMAT_LIST(X)               \
  X(POINTS, cgrid_format_points)           \
  X(AIRFOIL, cgrid_format_airfoil)         \
  X(PLOT3D, cgrid_format_plot3d)           \
  X(STL, cgrid_format_stl)                 \
  X(SU2, cgrid_format_su2)                 \
  X(SU2_SURFACE, cgrid_format_su2_surface) \
  X(CGNS, cgrid_format_cgns)               \
  X(NPY, cgrid_format_npy)                 \
  X(VTK, cgrid_format_vtk)

#define DECLARE(id, entry) extern const cgrid_format_ops entry;
CGRID_FORMAT_LIST(DECLARE)
#undef DECLARE

static const cgrid_format_ops *const builtin[] = {
#define ENTRY(id, entry) [CGRID_FMT_##id] = &entry,
    CGRID_FORMAT_LIST(ENTRY)
#undef ENTRY
};
#define NBUILTIN ((int)(sizeof builtin / sizeof builtin[0]))

#define MAX_ADDED 8
static const cgrid_format_ops *added[MAX_ADDED];
static int nadded;

int cgrid_format_end(void) {
  return NBUILTIN + nadded;
}

const cgrid_format_ops *cgrid_format_get(cgrid_format id) {
  if ((int)id > 0 && (int)id < NBUILTIN) return builtin[id];
  if ((int)id >= NBUILTIN && (int)id < NBUILTIN + nadded) return added[id - NBUILTIN];
  return NULL;
}

unsigned cgrid_format_flags(cgrid_format id) {
  const cgrid_format_ops *f = cgrid_format_get(id);
  return f ? f->flags : 0;
}

/* Whether w is one of the blank-separated words of list (any case). */
static int has_word(const char *list, const char *w) {
  size_t n = strlen(w);
  if (!list || !n) return 0;
  for (const char *p = list; *p;) {
    size_t k = strcspn(p, " ");
    if (k == n && !strncasecmp(p, w, n)) return 1;
    p += k;
    p += strspn(p, " ");
  }
  return 0;
}

static int named(const cgrid_format_ops *f, const char *n) {
  return !strcasecmp(f->name, n) || has_word(f->aliases, n);
}

cgrid_format cgrid_format_from_name(const char *n) {
  if (!n) return CGRID_FMT_AUTO;
  for (int id = 1; id < cgrid_format_end(); id++)
    if (cgrid_format_get(id) && named(cgrid_format_get(id), n)) return (cgrid_format)id;
  return CGRID_FMT_AUTO;
}

cgrid_format cgrid_format_from_extension(const char *ext) {
  for (int id = 1; id < cgrid_format_end(); id++)
    if (cgrid_format_get(id) && has_word(cgrid_format_get(id)->extensions, ext))
      return (cgrid_format)id;
  return CGRID_FMT_AUTO;
}

static const char *ext_of(const char *path) {
  const char *slash = strrchr(path, '/'), *dot = strrchr(path, '.');
  return (dot && (!slash || dot > slash)) ? dot + 1 : "";
}

static cgrid_format probe(const char *path) {
  unsigned char head[513];
  FILE *f = fopen(path, "rb");
  if (!f) return CGRID_FMT_AUTO; /* the reader says why */
  size_t n = fread(head, 1, sizeof head - 1, f);
  fclose(f);
  head[n] = '\0';
  for (int id = 1; id < cgrid_format_end(); id++) {
    const cgrid_format_ops *o = cgrid_format_get(id);
    if (o && o->probe && o->read && o->probe(head, n)) return (cgrid_format)id;
  }
  return CGRID_FMT_AUTO;
}

cgrid_format cgrid_format_detect(const char *path) {
  const char *e = ext_of(path);
  cgrid_format f = cgrid_format_from_extension(e);
  if (f == CGRID_FMT_AUTO) f = cgrid_format_from_name(e);
  if (f == CGRID_FMT_AUTO) f = probe(path);
  return f == CGRID_FMT_AUTO ? CGRID_FMT_POINTS : f;
}

const char *cgrid_format_readable_names(char *buf, size_t size) {
  int last = 0;
  for (int id = 1; id < cgrid_format_end(); id++)
    if (cgrid_format_get(id) && cgrid_format_get(id)->read) last = id;
  size_t used = 0;
  buf[0] = '\0';
  for (int id = 1, k = 0; id < cgrid_format_end() && used < size; id++) {
    const cgrid_format_ops *f = cgrid_format_get(id);
    if (!f || !f->read) continue;
    const char *sep = !k++ ? "" : id == last ? " or " : ", ";
    used += (size_t)snprintf(buf + used, size - used, "%s%s", sep, f->name);
  }
  return buf;
}

static int clashes(const cgrid_format_ops *a, const cgrid_format_ops *b) {
  char w[64];
  for (const char *lists[2] = {a->aliases, a->extensions}, **l = lists; l < lists + 2; l++)
    for (const char *p = *l ? *l : ""; *p;) {
      size_t k = strcspn(p, " ");
      snprintf(w, sizeof w, "%.*s", (int)k, p);
      if (named(b, w) || has_word(b->extensions, w)) return 1;
      p += k;
      p += strspn(p, " ");
    }
  return named(b, a->name) || has_word(b->extensions, a->name);
}

cgrid_status cgrid_format_add(const cgrid_format_ops *ops, cgrid_format *id) {
  CGRID_CHECK(ops && ops->name && id, CGRID_ERR_INVALID_ARG, "format entry, name or id is NULL");
  CGRID_CHECK(ops->read || ops->write || ops->write_file, CGRID_ERR_INVALID_ARG,
              "format '%s' neither reads nor writes", ops->name);
  CGRID_CHECK(!(ops->write && ops->write_file), CGRID_ERR_INVALID_ARG,
              "format '%s': write or write_file, not both", ops->name);
  CGRID_CHECK(nadded < MAX_ADDED, CGRID_ERR_INVALID_ARG, "format '%s': more than %d added formats",
              ops->name, MAX_ADDED);
  for (int k = 1; k < cgrid_format_end(); k++) {
    const cgrid_format_ops *o = cgrid_format_get(k);
    CGRID_CHECK(!o || !clashes(ops, o), CGRID_ERR_DUPLICATE,
                "format '%s': a name or extension of it is format '%s''s", ops->name, o->name);
  }
  added[nadded] = ops;
  *id = (cgrid_format)(NBUILTIN + nadded++);
  return CGRID_SUCCESS;
}
