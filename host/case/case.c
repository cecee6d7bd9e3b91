/* Case files (YAML through libyaml): what to load, how to set up the
 * control grids, and where the results go. A front end over the public
 * API; the schema is in docs/case-file.md. */
#include <errno.h>
#include <libgen.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "case_copies.h"
#include "mesh_impl.h"
#include "yaml_util.h"

typedef struct {
  char name[64];
  cgrid_mesh mesh;  /* NULL for generated geometries */
  cgrid_geometry geom;
  int64_t *map;     /* geometry point i is mesh point map[i]; NULL: identity */
  char ext[16];     /* extension of the input file */
  int part;         /* with several ranks: 1 a block of the points, 2 a file per rank */
  int64_t first;    /* block: the index of this rank's first point among all */
  size_t total;     /* block: the point count of the whole geometry */
  int copy_of;      /* a row copy: 1 + the index of the geometry it turns, else 0 */
  double copy_R[9], copy_t[3]; /* a row copy: x' = R x + t of that geometry's points */
} case_geom;

typedef struct {
  cgrid_geometry geom;
  size_t na, nb;
  int64_t *a, *b;
  double at_least;
  int line;
} case_gap;

struct cgrid_case_s {
  int ngaps;
  case_gap *gaps;
  char path[4096], dir[4096];
  cgrid_context ctx;
  cgrid_model model;
  cgrid_solve_opts solver; /* the case's, the base of per-grid settings */
  int ngeoms;
  case_geom *geoms;
  int vtk;
  int ninputs;
  char **inputs; /* every file read, for the callers' output sets */
  int rank, nranks; /* cgrid_case_load_mpi: this process's part (0 and 1 otherwise) */
};

#define CTX(n, call)                                                                  \
  do {                                                                                \
    cgrid_status s_ = (call);                                                         \
    if (s_) return cgrid_error_push(s_, "%s:%d: %s", (n)->d->file, cy_line(n), (n)->path); \
  } while (0)

static cgrid_status add_input(cgrid_case c, const char *path) {
  char **grown = realloc(c->inputs, (c->ninputs + 1) * sizeof *grown);
  CGRID_CHECK(grown != NULL, CGRID_ERR_OUT_OF_MEMORY, "case inputs");
  c->inputs = grown;
  CGRID_CHECK((grown[c->ninputs] = strdup(path)) != NULL, CGRID_ERR_OUT_OF_MEMORY, "case inputs");
  c->ninputs++;
  return CGRID_SUCCESS;
}

/* The path of a file the case names, recorded as one of its inputs. */
static cgrid_status resolve(cgrid_case c, const char *file, char *out, size_t cap) {
  if (file[0] == '/') snprintf(out, cap, "%s", file);
  else snprintf(out, cap, "%s/%s", c->dir, file);
  return add_input(c, out);
}

static cgrid_status load_solver(const cy_node *n, cgrid_solve_opts *o) {
  static const char *const keys[] = {"method", "rtol",    "max_iters", "check_every",  "omega",
                                     "mg_pre", "mg_post", "mg_omega",  "mg_precision", NULL};
  CGRID_CALL(cy_keys(n, keys));
  int f;
  cy_node v = cy_get(n, "method", &f);
  if (f) {
    static const char *const methods[] = {"jacobi", "sor", "multigrid", NULL};
    int idx;
    CGRID_CALL(cy_enum(&v, methods, &idx));
    o->solver = (cgrid_solver)idx;
  }
  v = cy_get(n, "rtol", &f);
  if (f) {
    CGRID_CALL(cy_double(&v, &o->rtol));
    if (o->rtol <= 0 || o->rtol >= 1) return cy_expect(&v, "a tolerance in (0, 1)");
  }
  double *om[2] = {&o->omega, &o->mg_omega};
  static const char *const omk[2] = {"omega", "mg_omega"};
  for (int k = 0; k < 2; k++) {
    v = cy_get(n, omk[k], &f);
    if (!f) continue;
    CGRID_CALL(cy_double(&v, om[k]));
    if (*om[k] <= 0 || *om[k] >= 2) return cy_expect(&v, "a relaxation factor in (0, 2)");
  }
  v = cy_get(n, "mg_precision", &f);
  if (f) {
    static const char *const prec[] = {"mixed", "double", NULL};
    int idx;
    CGRID_CALL(cy_enum(&v, prec, &idx));
    o->mg_f32 = idx ? -1 : 1;
  }
  long l;
  v = cy_get(n, "max_iters", &f);
  if (f) {
    CGRID_CALL(cy_int_range(&v, 1, INT_MAX, &l));
    o->max_iters = (int)l;
  }
  v = cy_get(n, "check_every", &f);
  if (f) {
    CGRID_CALL(cy_int_range(&v, 1, INT_MAX, &l));
    o->check_every = (int)l;
  }
  int *mg[2] = {&o->mg_pre, &o->mg_post};
  static const char *const mgk[2] = {"mg_pre", "mg_post"};
  for (int k = 0; k < 2; k++) {
    v = cy_get(n, mgk[k], &f);
    if (!f) continue;
    CGRID_CALL(cy_int(&v, 0, &l));
    if (l > 32) return cy_expect(&v, "0 to 32 sweeps");
    *mg[k] = (int)l;
  }
  return CGRID_SUCCESS;
}

/* table: {mode: auto|table|free, memory_cap: bytes} */
static cgrid_status load_table(const cy_node *n, cgrid_model m) {
  static const char *const keys[] = {"mode", "memory_cap", NULL};
  CGRID_CALL(cy_keys(n, keys));
  int f, idx = 0;
  cy_node v = cy_get(n, "mode", &f);
  if (f) {
    static const char *const modes[] = {"auto", "table", "free", NULL};
    CGRID_CALL(cy_enum(&v, modes, &idx));
  }
  long cap = 0;
  v = cy_get(n, "memory_cap", &f);
  if (f) CGRID_CALL(cy_int(&v, 1, &cap));
  return cgrid_model_set_table_mode(m, (cgrid_table_mode)idx, (uint64_t)cap);
}

static int cmp64(const void *a, const void *b) {
  int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
  return (x > y) - (x < y);
}

/* Points of the named markers (sorted, unique): g->map, *count. */
static cgrid_status marker_subset(case_geom *g, const cy_node *markers, size_t *count) {
  size_t nm = cy_len(markers), total = 0;
  if (!cy_is_seq(markers) || nm == 0) return cy_expect(markers, "a list of marker names");
  int *ids;
  CGRID_CALL(cgrid_calloc(nm, sizeof(int), &ids));
  for (size_t i = 0; i < nm; i++) {
    cy_node it = cy_at(markers, i);
    const char *name;
    cgrid_status st = cy_string(&it, &name);
    if (!st) st = cgrid_mesh_find_marker(g->mesh, name, &ids[i]);
    if (st) {
      free(ids);
      return cgrid_error_push(st, "%s:%d: %s", it.d->file, cy_line(&it), it.path);
    }
    size_t np;
    cgrid_mesh_marker(g->mesh, ids[i], NULL, &np, NULL);
    total += np;
  }
  CGRID_CALL(cgrid_calloc(total ? total : 1, sizeof(int64_t), &g->map));
  size_t n = 0;
  for (size_t i = 0; i < nm; i++) {
    size_t np;
    const int64_t *idx;
    cgrid_mesh_marker(g->mesh, ids[i], NULL, &np, &idx);
    memcpy(g->map + n, idx, np * sizeof(int64_t));
    n += np;
  }
  free(ids);
  qsort(g->map, n, sizeof(int64_t), cmp64);
  size_t u = 0;
  for (size_t i = 0; i < n; i++)
    if (!u || g->map[i] != g->map[u - 1]) g->map[u++] = g->map[i];
  *count = u;
  return CGRID_SUCCESS;
}

/* partition: block | {files: "name_%d.ext"}; with several ranks the
 * default is block. A file pattern holds one %d, the rank. */
static cgrid_status load_partition(cgrid_case c, const cy_node *n, case_geom *g, char *file,
                                   size_t cap) {
  int f;
  cy_node v = cy_get(n, "partition", &f);
  g->part = c->nranks > 1;
  if (!f) return CGRID_SUCCESS;
  if (cy_is_map(&v)) {
    static const char *const keys[] = {"files", NULL};
    CGRID_CALL(cy_keys(&v, keys));
    cy_node pf = cy_get(&v, "files", &f);
    const char *pat;
    if (!f) return cy_expect(&v, "{files: \"name_%d.ext\"}");
    CGRID_CALL(cy_string(&pf, &pat));
    const char *pc = strchr(pat, '%');
    if (!pc || pc[1] != 'd' || strchr(pc + 2, '%'))
      return cy_expect(&pf, "a file name with one %d (the rank), e.g. mesh_%d.su2");
    snprintf(file, cap, "%.*s%d%s", (int)(pc - pat), pat, c->rank, pc + 2);
    g->part = 2;
    return CGRID_SUCCESS;
  }
  static const char *const words[] = {"block", NULL};
  int idx;
  CGRID_CALL(cy_enum(&v, words, &idx));
  g->part = c->nranks > 1 ? 1 : 0;
  return CGRID_SUCCESS;
}

/* A block partition: this rank's consecutive share of the points *x
 * (npts of them, through g->map where that is set). */
static cgrid_status block_of(cgrid_case c, case_geom *g, const double **x, size_t *npts, int dim) {
  size_t lo = *npts * (size_t)c->rank / (size_t)c->nranks,
         hi = *npts * (size_t)(c->rank + 1) / (size_t)c->nranks;
  g->first = (int64_t)lo;
  g->total = *npts;
  if (g->map)
    memmove(g->map, g->map + lo, (hi - lo) * sizeof(int64_t));
  else if (g->mesh) { /* the mesh file keeps every point: a map to this rank's */
    CGRID_CALL(cgrid_calloc(hi - lo + 1, sizeof(int64_t), &g->map));
    for (size_t i = lo; i < hi; i++) g->map[i - lo] = (int64_t)i;
  } else
    *x += lo * (size_t)dim; /* generated: its points themselves */
  *npts = hi - lo;
  return CGRID_SUCCESS;
}

static cgrid_status load_geometry(cgrid_case c, const cy_node *n, case_geom *g) {
  static const char *const keys[] = {"name", "file", "format", "markers",   "move",
                                     "dim",  "naca", "points", "partition", NULL};
  CGRID_CALL(cy_keys(n, keys));
  int f, ffile, fnaca, fmk, fmove;
  cy_node v = cy_get(n, "name", &f);
  const char *name;
  if (!f) return cy_expect(n, "a geometry with a 'name'");
  CGRID_CALL(cy_string(&v, &name));
  snprintf(g->name, sizeof g->name, "%s", name);
  cy_node file = cy_get(n, "file", &ffile), naca = cy_get(n, "naca", &fnaca);
  char part_file[4096];
  CGRID_CALL(load_partition(c, n, g, part_file, sizeof part_file));
  if (g->part == 2) {
    if (ffile || fnaca) return cy_expect(n, "no 'file' or 'naca' with 'partition: {files: ...}'");
    ffile = 1; /* this rank's file */
  }
  if (ffile == fnaca) return cy_expect(n, "exactly one of 'file' or 'naca'");
  /* move: all (every point of the file) or markers (only the listed
   * markers' points); the default follows whether 'markers' is given */
  cy_node mk = cy_get(n, "markers", &fmk), mv = cy_get(n, "move", &fmove);
  if (fmove) {
    static const char *const moves[] = {"all", "markers", NULL};
    int only_markers;
    CGRID_CALL(cy_enum(&mv, moves, &only_markers));
    if (only_markers && !fmk)
      return cy_expect(&mv, "'move: markers' together with a 'markers: [...]' list");
    if (!only_markers && fmk)
      return cy_expect(&mk, "no 'markers' with 'move: all' (every point moves; drop one of them)");
  }
  if (fnaca && fmk) return cy_expect(&mk, "no 'markers' on a generated airfoil");
  int dim = 2;
  size_t npts = 0;
  const double *x = NULL;
  double *gen = NULL;
  if (fnaca) {
    const char *digits;
    long np = 201;
    CGRID_CALL(cy_string(&naca, &digits));
    v = cy_get(n, "points", &f);
    if (f) CGRID_CALL(cy_int_range(&v, 5, INT_MAX, &np));
    CTX(&v, cgrid_limit_check(CGRID_LIMIT_POINTS, (uint64_t)np, "geometry '%s'", g->name));
    CGRID_CALL(cgrid_calloc(2 * (size_t)np, sizeof(double), &gen));
    cgrid_status st = cgrid_naca4(digits, (int)np, gen);
    if (st) {
      free(gen);
      return cgrid_error_push(st, "%s:%d: %s", naca.d->file, cy_line(&naca), naca.path);
    }
    npts = (size_t)np;
    x = gen;
    snprintf(g->ext, sizeof g->ext, "dat");
  } else {
    const char *fname = part_file, *fmtname = NULL;
    if (g->part != 2) CGRID_CALL(cy_string(&file, &fname));
    v = cy_get(n, "format", &f);
    cgrid_format fmt = CGRID_FMT_AUTO;
    if (f) {
      CGRID_CALL(cy_string(&v, &fmtname));
      if (strcmp(fmtname, "auto") && ((fmt = cgrid_format_from_name(fmtname)) == CGRID_FMT_AUTO ||
                                      !cgrid_format_get(fmt)->read)) { /* unknown, or output only */
        char names[256], want[300];
        snprintf(want, sizeof want, "auto, %s", cgrid_format_readable_names(names, sizeof names));
        return cy_expect(&v, want);
      }
    }
    long d = 0;
    v = cy_get(n, "dim", &f);
    if (f) {
      CGRID_CALL(cy_int(&v, 2, &d));
      if (d > 3) return cy_expect(&v, "2 or 3");
    }
    char path[4300];
    CGRID_CALL(resolve(c, fname, path, sizeof path));
    if (g->part == 2) { /* the partition file of this rank: the error names it and the rank */
      cy_node pn = cy_get(n, "partition", NULL);
      cgrid_status ps = cgrid_mesh_read(path, fmt, (int)d, &g->mesh);
      if (ps)
        return cgrid_error_push(ps, "%s:%d: %s: the partition file of rank %d of %d", pn.d->file,
                                cy_line(&pn), pn.path, c->rank, c->nranks);
    } else
      CTX(&file, cgrid_mesh_read(path, fmt, (int)d, &g->mesh));
    const char *dot = strrchr(fname, '.');
    snprintf(g->ext, sizeof g->ext, "%s", dot && !strchr(dot, '/') ? dot + 1 : "dat");
    cgrid_mesh_info in;
    cgrid_mesh_get_info(g->mesh, &in);
    dim = in.dim;
    cgrid_mesh_coords(g->mesh, &x);
    npts = in.npts;
    if (fmk) CGRID_CALL(marker_subset(g, &mk, &npts));
  }
  if (g->part == 1) CGRID_CALL(block_of(c, g, &x, &npts, dim));
  double *sub = NULL;
  if (g->map) {
    CGRID_CALL(cgrid_calloc(npts * dim, sizeof(double), &sub));
    for (size_t i = 0; i < npts; i++) memcpy(sub + i * dim, x + g->map[i] * dim, dim * sizeof(double));
    x = sub;
  }
  cgrid_status st = cgrid_geometry_create(c->model, g->name, dim, npts, x, npts * dim, &g->geom);
  if (!st && g->mesh && !g->map) { /* the file's own cells, for normals and output */
    int nper;
    size_t nc;
    const int64_t *conn;
    cgrid_mesh_cells(g->mesh, &nper, &nc, &conn);
    if (conn && nper >= 2 && nper <= 4) st = cgrid_geometry_set_cells(g->geom, nper, nc, conn);
  }
  free(gen);
  free(sub);
  if (st) return cgrid_error_push(st, "%s:%d: %s", n->d->file, cy_line(n), n->path);
  return CGRID_SUCCESS;
}

static const char *const face_words[] = {"imin", "imax", "jmin", "jmax", "kmin", "kmax", NULL};

/* A design face without design points (no 'even', no or empty 'stations',
 * no grid stations in 3-D): an error here, at the face's line, unless the
 * grid's algebraic variables move it (stations_elsewhere). */
static cgrid_status need_stations(const cy_node *n, int stations_elsewhere) {
  if (stations_elsewhere) return CGRID_SUCCESS;
  return CGRID_ERR(CGRID_ERR_INVALID_ARG,
                   "%s:%d: %s: a design face needs design points: add 'even: N' or 'stations: "
                   "[...]' (e.g. {type: design, even: 8, direction: [0, 1]}), got none",
                   n->d->file, cy_line(n), n->path);
}

static cgrid_status load_face(cgrid_grid g, int dim, int face, const cy_node *n,
                              int stations_elsewhere) {
  static const char *const types[] = {"fixed", "design", "neumann", NULL};
  int t, f;
  if (cy_is_scalar(n)) {
    CGRID_CALL(cy_enum(n, types, &t));
    if (t == CGRID_FACE_DESIGN) CGRID_CALL(need_stations(n, stations_elsewhere));
    CTX(n, cgrid_grid_set_face(g, (cgrid_face)face, (cgrid_face_type)t));
    return CGRID_SUCCESS;
  }
  static const char *const keys[] = {"type", "stations", "even", "direction", "smoothing", NULL};
  CGRID_CALL(cy_keys(n, keys));
  cy_node v = cy_get(n, "type", &f);
  if (!f) return cy_expect(n, "a face with a 'type' (fixed, design or neumann)");
  CGRID_CALL(cy_enum(&v, types, &t));
  cy_node st = cy_get(n, "stations", &f);
  if (f) {
    if (dim == 3)
      return cy_expect(&st, "no per-face stations on a 3-D grid (use the grid's 'stations: "
                            "{i: [...], j: [...], k: [...]}')");
    double s[4096];
    int ns;
    if (cy_len(&st) == 0 && cy_is_seq(&st)) ns = 0;
    else CGRID_CALL(cy_doubles(&st, s, 1, 4096, &ns));
    CTX(&st, cgrid_grid_set_face_stations(g, (cgrid_face)face, ns, s));
  }
  int has_st;
  cy_get(n, "stations", &has_st);
  cy_node ev = cy_get(n, "even", &f);
  if (f && has_st) return cy_expect(&ev, "either 'stations' or 'even' on a face, not both");
  if (t == CGRID_FACE_DESIGN && !f && !(has_st && cy_len(&st) > 0))
    CGRID_CALL(need_stations(n, stations_elsewhere));
  if (f) {
    long k;
    CGRID_CALL(cy_int_range(&ev, 1, INT_MAX, &k));
    CTX(&ev, cgrid_grid_set_face_even(g, (cgrid_face)face, (int)k));
  }
  CTX(n, cgrid_grid_set_face(g, (cgrid_face)face, (cgrid_face_type)t));
  cy_node sm = cy_get(n, "smoothing", &f);
  if (f) {
    int on;
    CGRID_CALL(cy_bool(&sm, &on));
    CTX(&sm, cgrid_grid_set_face_smoothing(g, (cgrid_face)face, on));
  }
  cy_node dir = cy_get(n, "direction", &f);
  if (f) {
    if (cy_is_seq(&dir)) {
      double vec[3] = {0, 0, 0};
      CGRID_CALL(cy_doubles(&dir, vec, dim, dim, NULL));
      CTX(&dir, cgrid_grid_set_direction(g, (cgrid_face)face, CGRID_DIR_VECTOR, vec, NULL));
    } else if (cy_is_map(&dir)) {
      static const char *const dk[] = {"geometry_normal", NULL};
      CGRID_CALL(cy_keys(&dir, dk));
      cy_node gn = cy_get(&dir, "geometry_normal", NULL);
      const char *geo;
      CGRID_CALL(cy_string(&gn, &geo));
      CTX(&gn, cgrid_grid_set_direction(g, (cgrid_face)face, CGRID_DIR_GEOMETRY_NORMAL, NULL, geo));
    } else {
      static const char *const words[] = {"normal", "tangent_a", "tangent_b", NULL};
      int w;
      CGRID_CALL(cy_enum(&dir, words, &w));
      CTX(&dir, cgrid_grid_set_direction(g, (cgrid_face)face, (cgrid_direction)(w + 1), NULL, NULL));
    }
  }
  return CGRID_SUCCESS;
}

static cgrid_status load_box(const cy_node *b, int dim, double *lo, double *hi, double *stretch,
                             int *has_stretch) {
  static const char *const keys[] = {"lo", "hi", "stretch", NULL};
  CGRID_CALL(cy_keys(b, keys));
  int f;
  cy_node v = cy_get(b, "lo", &f);
  if (!f) return cy_expect(b, "a box with 'lo' and 'hi'");
  CGRID_CALL(cy_doubles(&v, lo, dim, dim, NULL));
  v = cy_get(b, "hi", &f);
  if (!f) return cy_expect(b, "a box with 'lo' and 'hi'");
  CGRID_CALL(cy_doubles(&v, hi, dim, dim, NULL));
  v = cy_get(b, "stretch", has_stretch);
  if (*has_stretch) CGRID_CALL(cy_doubles(&v, stretch, dim, dim, NULL));
  return CGRID_SUCCESS;
}

/* algebraic: {name, kind, direction|axis, center, ramp: {direction, from, to}} */
static cgrid_status load_algebraic(cgrid_grid g, int dim, const cy_node *n) {
  static const char *const keys[] = {"name", "kind", "direction", "axis", "center", "ramp", NULL};
  CGRID_CALL(cy_keys(n, keys));
  int f;
  cy_node v = cy_get(n, "name", &f);
  const char *name;
  if (!f) return cy_expect(n, "an algebraic design variable with a 'name' and a 'kind'");
  CGRID_CALL(cy_string(&v, &name));
  static const char *const kinds[] = {"translate", "twist", "shear", "scale", NULL};
  int kind;
  v = cy_get(n, "kind", &f);
  if (!f) return cy_expect(n, "a 'kind' (translate, twist, shear, scale)");
  CGRID_CALL(cy_enum(&v, kinds, &kind));
  cgrid_algebraic_dv a;
  memset(&a, 0, sizeof a);
  a.kind = (cgrid_algebraic)kind;
  a.v[2] = 1; /* default axis z */
  v = cy_get(n, kind == CGRID_ALG_TWIST ? "axis" : "direction", &f);
  if (f) CGRID_CALL(cy_doubles(&v, a.v, dim, dim, NULL));
  else if (kind == CGRID_ALG_TRANSLATE || kind == CGRID_ALG_SHEAR)
    return cy_expect(n, "a 'direction' for translate and shear");
  if (dim == 2) a.v[2] = kind == CGRID_ALG_TWIST ? 1 : 0; /* 2-D twists turn about z */
  if (dim == 2 && kind == CGRID_ALG_TWIST) a.v[0] = a.v[1] = 0;
  v = cy_get(n, "center", &f);
  if (f) CGRID_CALL(cy_doubles(&v, a.c, dim, dim, NULL));
  cy_node r = cy_get(n, "ramp", &f);
  if (f) {
    static const char *const rk[] = {"direction", "from", "to", NULL};
    CGRID_CALL(cy_keys(&r, rk));
    cy_node d = cy_get(&r, "direction", NULL), a0 = cy_get(&r, "from", NULL),
            a1 = cy_get(&r, "to", NULL);
    CGRID_CALL(cy_doubles(&d, a.s, dim, dim, NULL));
    CGRID_CALL(cy_double(&a0, &a.s0));
    CGRID_CALL(cy_double(&a1, &a.s1));
  }
  CTX(n, cgrid_grid_add_algebraic_dv(g, name, &a));
  return CGRID_SUCCESS;
}

/* annulus: an O-grid (2-D) or a tube (3-D with z: [z0, z1]); i is periodic */
static cgrid_status load_annulus(cgrid_case c, const cy_node *n, const cy_node *ann,
                                 const char *name, cgrid_grid *g, int *dim) {
  static const char *const ak[] = {"center", "r_in", "r_out", "z", NULL};
  CGRID_CALL(cy_keys(ann, ak));
  int f;
  cy_node dn = cy_get(n, "dims", &f);
  if (!f) return cy_expect(n, "'dims' [n_theta, n_r] or [n_theta, n_r, n_z] with 'annulus'");
  long d[3];
  int nd;
  CGRID_CALL(cy_ints(&dn, d, 2, 3, 2, &nd));
  double ctr[2] = {0, 0}, rin = 0, rout = 0, z[2] = {0, 1};
  cy_node v = cy_get(ann, "center", &f);
  if (f) CGRID_CALL(cy_doubles(&v, ctr, 2, 2, NULL));
  v = cy_get(ann, "r_in", &f);
  if (!f) return cy_expect(ann, "'r_in' and 'r_out'");
  CGRID_CALL(cy_double(&v, &rin));
  v = cy_get(ann, "r_out", &f);
  if (!f) return cy_expect(ann, "'r_in' and 'r_out'");
  CGRID_CALL(cy_double(&v, &rout));
  v = cy_get(ann, "z", &f);
  if (f) CGRID_CALL(cy_doubles(&v, z, 2, 2, NULL));
  *dim = nd;
  CTX(n, cgrid_grid_create_tube(c->model, name, (int)d[0], (int)d[1], nd == 3 ? (int)d[2] : 0, ctr,
                                rin, rout, z[0], z[1], g));
  return CGRID_SUCCESS;
}

/* extrude: a 2-D box swept (and twisted) into 3-D */
static cgrid_status load_extrude(cgrid_case c, const cy_node *n, const cy_node *ext,
                                 const char *name, const int *dims, cgrid_grid *g) {
  static const char *const ek[] = {"base", "sweep", "twist", "center", NULL};
  CGRID_CALL(cy_keys(ext, ek));
  int f, hs;
  double lo[3], hi[3], stretch[3];
  cy_node base = cy_get(ext, "base", &f);
  if (!f) return cy_expect(ext, "'base: {lo: [x, y], hi: [x, y]}'");
  CGRID_CALL(load_box(&base, 2, lo, hi, stretch, &hs));
  int n2[2] = {dims[0], dims[1]};
  double *b2;
  CGRID_CALL(cgrid_calloc((size_t)n2[0] * n2[1] * 2, sizeof(double), &b2));
  for (int j = 0; j < n2[1]; j++)
    for (int i = 0; i < n2[0]; i++) {
      b2[2 * (i + n2[0] * j)] = lo[0] + (hi[0] - lo[0]) * i / (n2[0] - 1);
      b2[2 * (i + n2[0] * j) + 1] = lo[1] + (hi[1] - lo[1]) * j / (n2[1] - 1);
    }
  double sweep[3] = {0, 0, 1}, twist = 0, center[2] = {0, 0};
  cy_node v = cy_get(ext, "sweep", &f);
  cgrid_status st = f ? cy_doubles(&v, sweep, 3, 3, NULL) : CGRID_SUCCESS;
  v = cy_get(ext, "twist", &f);
  if (!st && f) st = cy_double(&v, &twist);
  v = cy_get(ext, "center", &f);
  if (!st && f) st = cy_doubles(&v, center, 2, 2, NULL);
  if (!st)
    st = cgrid_grid_create_extrude(c->model, name, n2, b2, (size_t)n2[0] * n2[1] * 2, dims[2],
                                   sweep, twist, center, g);
  free(b2);
  if (st) return cgrid_error_push(st, "%s:%d: %s", n->d->file, cy_line(n), n->path);
  return CGRID_SUCCESS;
}

/* box or extrude: both take 'dims' */
static cgrid_status load_box_grid(cgrid_case c, const cy_node *n, const cy_node *box,
                                  const cy_node *ext, const char *name, cgrid_grid *g, int *dim) {
  int f;
  cy_node dn = cy_get(n, "dims", &f);
  if (!f) return cy_expect(n, "'dims' (node counts per axis) with 'box' or 'extrude'");
  long d[3];
  int nd;
  CGRID_CALL(cy_ints(&dn, d, 2, 3, 2, &nd));
  int dims[3] = {(int)d[0], (int)d[1], nd == 3 ? (int)d[2] : 1};
  if (!box) {
    if (nd != 3) return cy_expect(&dn, "3 node counts for an extruded grid");
    *dim = 3;
    return load_extrude(c, n, ext, name, dims, g);
  }
  double lo[3], hi[3], stretch[3];
  int hs;
  *dim = nd;
  CGRID_CALL(load_box(box, nd, lo, hi, stretch, &hs));
  CTX(n, cgrid_grid_create_box(c->model, name, nd, dims, lo, hi, hs ? stretch : NULL, g));
  return CGRID_SUCCESS;
}

/* file: node coordinates of a single-block Plot3D grid */
static cgrid_status load_grid_file(cgrid_case c, const cy_node *file, const char *name,
                                   cgrid_grid *g, int *dim) {
  const char *fname;
  CGRID_CALL(cy_string(file, &fname));
  char path[4300];
  CGRID_CALL(resolve(c, fname, path, sizeof path));
  cgrid_mesh mesh;
  CTX(file, cgrid_mesh_read(path, CGRID_FMT_PLOT3D, 0, &mesh));
  cgrid_mesh_info in;
  cgrid_mesh_get_info(mesh, &in);
  const double *x;
  cgrid_mesh_coords(mesh, &x);
  int dims[3] = {0, 0, 0};
  cgrid_status st = CGRID_SUCCESS;
  if (in.nblocks != 1)
    st = cy_expect(file, "a single-block Plot3D grid");
  else {
    st = cgrid_mesh_block_dims(mesh, 0, dims);
  }
  *dim = in.dim;
  if (!st) st = cgrid_grid_create_coords(c->model, name, in.dim, dims, x, in.npts * in.dim, g);
  if (!st && (st = cgrid_grid_check(*g))) /* folded cells: name the file */
    cgrid_error_push(st, "%s", path);
  cgrid_mesh_destroy(&mesh);
  if (st) return cgrid_error_push(st, "%s:%d: %s", file->d->file, cy_line(file), file->path);
  return CGRID_SUCCESS;
}

/* periodic axes, weight rule, the grid's own solver settings, 3-D stations */
static cgrid_status load_grid_settings(cgrid_case c, const cy_node *n, cgrid_grid g, int dim) {
  int f;
  cy_node v = cy_get(n, "periodic", &f);
  if (f) {
    if (!cy_is_seq(&v)) return cy_expect(&v, "a list of axes (i, j, k)");
    for (size_t i = 0; i < cy_len(&v); i++) {
      cy_node a = cy_at(&v, i);
      static const char *const axes[] = {"i", "j", "k", NULL};
      int ax;
      CGRID_CALL(cy_enum(&a, axes, &ax));
      CTX(&a, cgrid_grid_set_periodic(g, ax));
    }
  }
  v = cy_get(n, "weights", &f);
  if (f) {
    int wi;
    CGRID_CALL(cy_enum(&v, cgrid_weight_names(), &wi));
    CTX(&v, cgrid_grid_set_weight(g, (cgrid_weight)wi));
  }
  v = cy_get(n, "solver", &f);
  if (f) { /* this grid's own solver settings, on top of the case's */
    cgrid_solve_opts o = c->solver;
    CGRID_CALL(load_solver(&v, &o));
    CTX(&v, cgrid_grid_set_solve_opts(g, &o));
  }
  v = cy_get(n, "stations", &f);
  if (f) {
    if (dim != 3) return cy_expect(&v, "per-face 'stations' on a 2-D grid, not grid stations");
    static const char *const axes[] = {"i", "j", "k", NULL};
    CGRID_CALL(cy_keys(&v, axes));
    for (int a = 0; a < 3; a++) {
      int fa;
      cy_node s = cy_get(&v, axes[a], &fa);
      if (!fa) continue;
      double st[4096];
      int ns = 0;
      if (cy_len(&s) > 0 || !cy_is_seq(&s)) CGRID_CALL(cy_doubles(&s, st, 1, 4096, &ns));
      CTX(&s, cgrid_grid_set_axis_stations(g, a, ns, st));
    }
  }
  return CGRID_SUCCESS;
}

/* interior design variables: {name, nodes: [[i, j(, k)], ...], direction} */
static cgrid_status load_interior(cgrid_grid g, int dim, const cy_node *it) {
  cgrid_grid_info gi;
  cgrid_grid_get_info(g, &gi);
  static const char *const ik[] = {"name", "nodes", "direction", NULL};
  CGRID_CALL(cy_keys(it, ik));
  cy_node nm = cy_get(it, "name", NULL), nodes = cy_get(it, "nodes", NULL),
          dn = cy_get(it, "direction", NULL);
  const char *iname;
  double dir[3] = {0, 0, 0};
  CGRID_CALL(cy_string(&nm, &iname));
  CGRID_CALL(cy_doubles(&dn, dir, dim, dim, NULL));
  size_t nn = cy_len(&nodes);
  if (!cy_is_seq(&nodes) || !nn) return cy_expect(&nodes, "a list of [i, j(, k)] node indices");
  int64_t *idx = calloc(nn, sizeof *idx);
  cgrid_status st = idx ? CGRID_SUCCESS : CGRID_ERR_OUT_OF_MEMORY;
  for (size_t q = 0; q < nn && !st; q++) {
    cy_node nq = cy_at(&nodes, q);
    long ijk[3] = {0, 0, 0};
    st = cy_ints(&nq, ijk, dim, dim, 0, NULL);
    for (int a = 0; a < dim && !st; a++)
      if (ijk[a] >= gi.n[a]) st = cy_expect(&nq, "node indices inside the grid");
    if (!st) idx[q] = ijk[0] + (int64_t)gi.n[0] * (ijk[1] + (int64_t)gi.n[1] * ijk[2]);
  }
  if (!st) st = cgrid_grid_add_interior_dv(g, iname, nn, idx, dir);
  free(idx);
  if (st) return cgrid_error_push(st, "%s:%d: %s", it->d->file, cy_line(it), it->path);
  return CGRID_SUCCESS;
}

/* algebraic and interior variables, then the faces */
static cgrid_status load_grid_design(const cy_node *n, cgrid_grid g, int dim) {
  int f;
  cy_node v = cy_get(n, "algebraic", &f);
  if (f) {
    if (!cy_is_seq(&v)) return cy_expect(&v, "a list of algebraic design variables");
    for (size_t i = 0; i < cy_len(&v); i++) {
      cy_node it = cy_at(&v, i);
      CGRID_CALL(load_algebraic(g, dim, &it));
    }
  }
  v = cy_get(n, "interior", &f);
  if (f) {
    if (!cy_is_seq(&v)) return cy_expect(&v, "a list of interior design variables");
    for (size_t i = 0; i < cy_len(&v); i++) {
      cy_node it = cy_at(&v, i);
      CGRID_CALL(load_interior(g, dim, &it));
    }
  }
  int alg, gst;
  cy_node av = cy_get(n, "algebraic", &alg);
  cy_get(n, "stations", &gst); /* 3-D: the grid's stations serve every face */
  int elsewhere = (alg && cy_len(&av) > 0) || (dim == 3 && gst);
  v = cy_get(n, "faces", &f);
  if (f) {
    CGRID_CALL(cy_keys(&v, face_words));
    for (int face = 0; face < 6; face++) {
      int fa;
      cy_node fn = cy_get(&v, face_words[face], &fa);
      if (fa) CGRID_CALL(load_face(g, dim, face, &fn, elsewhere));
    }
  }
  return CGRID_SUCCESS;
}

static cgrid_status load_grid(cgrid_case c, const cy_node *n) {
  static const char *const keys[] = {"name",    "dims",      "box",      "file",   "extrude",
                                     "annulus", "periodic",  "weights",  "solver", "stations",
                                     "faces",   "algebraic", "interior", "copies", NULL};
  CGRID_CALL(cy_keys(n, keys));
  int f, fb, ff, fe, fan;
  cy_node v = cy_get(n, "name", &f);
  const char *name;
  if (!f) return cy_expect(n, "a control grid with a 'name'");
  CGRID_CALL(cy_string(&v, &name));
  char gname[72];
  cgrid_case_grid_name(n, name, gname, sizeof gname);
  cy_node cp = cy_get(n, "copies", &f);
  if (f && strlen(name) > 50) return cy_expect(&v, "a name of at most 50 characters with 'copies'");
  cy_node box = cy_get(n, "box", &fb), file = cy_get(n, "file", &ff),
          ext = cy_get(n, "extrude", &fe), ann = cy_get(n, "annulus", &fan);
  if (fb + ff + fe + fan != 1)
    return cy_expect(n, "exactly one of 'box', 'file', 'extrude' or 'annulus'");
  cgrid_grid g = NULL;
  int dim = 0;
  if (fan)
    CGRID_CALL(load_annulus(c, n, &ann, gname, &g, &dim));
  else if (fb || fe)
    CGRID_CALL(load_box_grid(c, n, fb ? &box : NULL, &ext, gname, &g, &dim));
  else
    CGRID_CALL(load_grid_file(c, &file, gname, &g, &dim));
  CGRID_CALL(load_grid_settings(c, n, g, dim));
  CGRID_CALL(load_grid_design(n, g, dim));
  if (f) CGRID_CALL(cgrid_case_copies(c, &cp, g, name)); /* a row: host/case/case_copies.c */
  return CGRID_SUCCESS;
}

cgrid_status cgrid_case_geometry_copies(cgrid_case c, const char *name, int count, const double *R,
                                        const double *t, cgrid_geometry *out) {
  int gi = -1;
  for (int i = 0; i < c->ngeoms && gi < 0; i++)
    if (!strcmp(c->geoms[i].name, name)) gi = i;
  if (gi < 0) return CGRID_ERR_NOT_FOUND;
  case_geom *grown = realloc(c->geoms, (c->ngeoms + count - 1) * sizeof *grown);
  CGRID_CHECK(grown != NULL, CGRID_ERR_OUT_OF_MEMORY, "geometry copies");
  c->geoms = grown;
  snprintf(c->geoms[gi].name, sizeof c->geoms[gi].name, "%s@0", name);
  cgrid_case_geometry_rename(c->geoms[gi].geom, c->geoms[gi].name);
  out[0] = c->geoms[gi].geom;
  for (int k = 1; k < count; k++) { /* written as copy @0 is (each_output) */
    case_geom *g = &c->geoms[c->ngeoms];
    memset(g, 0, sizeof *g);
    snprintf(g->name, sizeof g->name, "%s@%d", name, k);
    snprintf(g->ext, sizeof g->ext, "%s", c->geoms[gi].mesh ? c->geoms[gi].ext : "dat");
    g->copy_of = gi + 1;
    memcpy(g->copy_R, R + 9 * k, sizeof g->copy_R);
    memcpy(g->copy_t, t + 3 * k, sizeof g->copy_t);
    CGRID_CALL(cgrid_geometry_copy(out[0], g->name, R + 9 * k, t + 3 * k, &g->geom));
    out[k] = g->geom;
    c->ngeoms++;
  }
  return CGRID_SUCCESS;
}

static cgrid_status find_geom(cgrid_case c, const cy_node *n, case_geom **out);

/* design_variables: linked variables (link: design points with scales) and
 * bounds (lower/upper) on any variable by name. */
static cgrid_status load_dv(cgrid_case c, const cy_node *n) {
  static const char *const keys[] = {"name", "link", "lower", "upper", NULL};
  CGRID_CALL(cy_keys(n, keys));
  int f, fl, fu;
  cy_node v = cy_get(n, "name", &f);
  const char *name;
  if (!f) return cy_expect(n, "a design variable with a 'name'");
  CGRID_CALL(cy_string(&v, &name));
  cy_node link = cy_get(n, "link", &f);
  if (f) {
    size_t nl = cy_len(&link);
    if (!cy_is_seq(&link) || nl == 0) return cy_expect(&link, "a list of design points");
    const char **targets = calloc(nl, sizeof *targets);
    double *scale = calloc(nl, sizeof *scale);
    cgrid_status st = targets && scale ? CGRID_SUCCESS : CGRID_ERR_OUT_OF_MEMORY;
    for (size_t i = 0; i < nl && !st; i++) {
      cy_node it = cy_at(&link, i);
      scale[i] = 1.0;
      if (cy_is_scalar(&it)) st = cy_string(&it, &targets[i]);
      else {
        static const char *const lk[] = {"dv", "scale", NULL};
        st = cy_keys(&it, lk);
        cy_node t = cy_get(&it, "dv", &f), sc = cy_get(&it, "scale", &fu);
        if (!st && !f) st = cy_expect(&it, "'dv: NAME' (and an optional 'scale')");
        if (!st) st = cy_string(&t, &targets[i]);
        if (!st && fu) st = cy_double(&sc, &scale[i]);
      }
    }
    if (!st) st = cgrid_model_define_dv(c->model, name, (int)nl, targets, scale);
    free(targets);
    free(scale);
    if (st) return cgrid_error_push(st, "%s:%d: %s", n->d->file, cy_line(n), n->path);
  }
  double lo = -INFINITY, hi = INFINITY;
  cy_node l = cy_get(n, "lower", &fl), u = cy_get(n, "upper", &fu);
  if (fl) CGRID_CALL(cy_double(&l, &lo));
  if (fu) CGRID_CALL(cy_double(&u, &hi));
  if (fl || fu) CTX(n, cgrid_model_set_dv_bounds(c->model, name, lo, hi));
  return CGRID_SUCCESS;
}

/* ffd: a PyGeM .prm or the box given here; moves the listed geometries
 * (default: every 3-D geometry). */
static cgrid_status load_ffd(cgrid_case c, const cy_node *n) {
  static const char *const keys[] = {"name", "prm", "control_points", "origin", "length",
                                     "rotation", "basis", "degree", "geometries", NULL};
  CGRID_CALL(cy_keys(n, keys));
  int f;
  cy_node v = cy_get(n, "name", &f);
  const char *name;
  if (!f) return cy_expect(n, "an FFD lattice with a 'name'");
  CGRID_CALL(cy_string(&v, &name));
  cgrid_ffd ffd;
  cy_node prm = cy_get(n, "prm", &f);
  if (f) {
    const char *file;
    char path[4300];
    CGRID_CALL(cy_string(&prm, &file));
    CGRID_CALL(resolve(c, file, path, sizeof path));
    CTX(&prm, cgrid_ffd_read_prm(c->model, name, path, &ffd, NULL, 0));
  } else {
    long cp[3];
    double o[3], L[3], rot[3] = {0, 0, 0};
    cy_node a = cy_get(n, "control_points", &f);
    if (!f) return cy_expect(n, "'prm' or 'control_points', 'origin' and 'length'");
    CGRID_CALL(cy_ints(&a, cp, 3, 3, 2, NULL));
    a = cy_get(n, "origin", &f);
    if (!f) return cy_expect(n, "an 'origin'");
    CGRID_CALL(cy_doubles(&a, o, 3, 3, NULL));
    a = cy_get(n, "length", &f);
    if (!f) return cy_expect(n, "a 'length'");
    CGRID_CALL(cy_doubles(&a, L, 3, 3, NULL));
    a = cy_get(n, "rotation", &f);
    if (f) CGRID_CALL(cy_doubles(&a, rot, 3, 3, NULL));
    int ncp[3] = {(int)cp[0], (int)cp[1], (int)cp[2]};
    CTX(n, cgrid_ffd_create(c->model, name, ncp, o, L, rot, &ffd));
  }
  v = cy_get(n, "basis", &f);
  int b = CGRID_FFD_BERNSTEIN, fd;
  static const char *const bases[] = {"bernstein", "bspline", NULL};
  if (f) CGRID_CALL(cy_enum(&v, bases, &b));
  cy_node dn = cy_get(n, "degree", &fd);
  if (fd && b != CGRID_FFD_BSPLINE)
    return CGRID_ERR(CGRID_ERR_PARSE, "%s:%d: %s: a degree needs 'basis: bspline' (%s)", dn.d->file,
                     cy_line(&dn), dn.path, "Bernstein has degree n-1 per axis");
  if (fd && cy_is_seq(&dn)) { /* one per axis, exact */
    long d[3];
    CGRID_CALL(cy_ints(&dn, d, 3, 3, 1, NULL));
    int di[3] = {(int)d[0], (int)d[1], (int)d[2]};
    CTX(&dn, cgrid_ffd_set_bspline_degrees(ffd, di));
  } else if (f) { /* one for all axes, clamped to n-1 per axis */
    long deg = 2;
    if (fd) CGRID_CALL(cy_int_range(&dn, 1, INT_MAX, &deg));
    CTX(&v, cgrid_ffd_set_basis(ffd, (cgrid_ffd_basis)b, (int)deg));
  }
  cy_node gl = cy_get(n, "geometries", &f);
  for (int k = 0; k < c->ngeoms; k++) {
    cgrid_geometry_info in;
    cgrid_geometry_get_info(c->geoms[k].geom, &in);
    int use = !f && in.dim == 3;
    for (size_t i = 0; f && i < cy_len(&gl); i++) {
      cy_node it = cy_at(&gl, i);
      case_geom *cg;
      CGRID_CALL(find_geom(c, &it, &cg));
      use |= cg == &c->geoms[k];
    }
    if (use) CTX(n, cgrid_model_associate_ffd(c->model, ffd, c->geoms[k].geom));
  }
  return CGRID_SUCCESS;
}

static cgrid_status find_geom(cgrid_case c, const cy_node *n, case_geom **out) {
  const char *name;
  *out = NULL; /* defined on every path, as the optimizer cannot tell cy_expect fails */
  CGRID_CALL(cy_string(n, &name));
  for (int i = 0; i < c->ngeoms; i++)
    if (!strcmp(c->geoms[i].name, name)) {
      *out = &c->geoms[i];
      return CGRID_SUCCESS;
    }
  char at0[80], grid[64];
  snprintf(at0, sizeof at0, "%.60s@0", name);
  for (int i = 0; i < c->ngeoms; i++) { /* the original of copied geometries: say so */
    int count = strcmp(c->geoms[i].name, at0) ? 0
                : cgrid_case_copies_of(c->model, c->geoms[i].geom, grid, sizeof grid);
    if (count > 1)
      return CGRID_ERR(CGRID_ERR_PARSE,
                       "%s:%d: %s: expected the name of a geometry defined under 'geometries', "
                       "got '%s', which the copies of grid '%s' renamed %s@0..%s@%d",
                       n->d->file, cy_line(n), n->path, name, grid, name, name, count - 1);
  }
  return cy_expect(n, "the name of a geometry defined under 'geometries'");
}

static cgrid_status load_assoc(cgrid_case c, const cy_node *n) {
  static const char *const keys[] = {"grid", "geometry", "moves", NULL};
  CGRID_CALL(cy_keys(n, keys));
  int f1, f2, f3;
  cy_node gn = cy_get(n, "grid", &f1), gm = cy_get(n, "geometry", &f2), mv = cy_get(n, "moves", &f3);
  if (!f1 || !f2) return cy_expect(n, "'grid' and 'geometry'");
  const char *gname;
  CGRID_CALL(cy_string(&gn, &gname));
  cgrid_grid g;
  CTX(&gn, cgrid_model_find_grid(c->model, gname, &g));
  case_geom *cg;
  CGRID_CALL(find_geom(c, &gm, &cg));
  int moves = 1;
  if (f3) CGRID_CALL(cy_bool(&mv, &moves));
  CTX(n, cgrid_model_associate(c->model, g, cg->geom, moves));
  return CGRID_SUCCESS;
}

/* Fixed points (internal boundary conditions): indices, a range, a
 * marker, a box, or the points near a point. */
/* The geometry a `fixed:` entry selects from, and its original points. */
typedef struct {
  const case_geom *cg;
  cgrid_geometry_info in;
  const double *x;
} fixed_geom;

static cgrid_status select_all(const fixed_geom *G, const cy_node *v, unsigned char *sel) {
  int all;
  cgrid_status st = cy_bool(v, &all);
  for (size_t p = 0; p < G->in.npts && !st && all; p++) sel[p] = 1;
  return st;
}

static cgrid_status select_indices(const fixed_geom *G, const cy_node *v, unsigned char *sel) {
  cgrid_status st = CGRID_SUCCESS;
  for (size_t i = 0; i < cy_len(v) && !st; i++) {
    cy_node it = cy_at(v, i);
    long k;
    st = cy_int(&it, 0, &k);
    if (!st && (size_t)k >= G->in.npts) st = cy_expect(&it, "a point index of the geometry");
    if (!st) sel[k] = 1;
  }
  if (!st && !cy_is_seq(v)) st = cy_expect(v, "a list of point indices");
  return st;
}

static cgrid_status select_range(const fixed_geom *G, const cy_node *v, unsigned char *sel) {
  long r[2];
  cgrid_status st = cy_ints(v, r, 2, 2, 0, NULL);
  if (!st && (r[1] < r[0] || (size_t)r[1] >= G->in.npts))
    st = cy_expect(v, "[first, last] point indices, first <= last < point count");
  for (long k = r[0]; !st && k <= r[1]; k++) sel[k] = 1;
  return st;
}

static cgrid_status select_marker(const fixed_geom *G, const cy_node *v, unsigned char *sel) {
  const case_geom *cg = G->cg;
  const char *mname;
  int mi;
  cgrid_status st = cy_string(v, &mname);
  if (!st && !cg->mesh) st = cy_expect(v, "a marker of a geometry read from a mesh file");
  if (!st) st = cgrid_mesh_find_marker(cg->mesh, mname, &mi);
  if (st) return st;
  size_t np;
  const int64_t *idx;
  cgrid_mesh_marker(cg->mesh, mi, NULL, &np, &idx);
  for (size_t i = 0; i < np; i++) { /* mesh point -> geometry point */
    if (!cg->map)
      sel[idx[i]] = 1;
    else {
      int64_t *hit = bsearch(&idx[i], cg->map, G->in.npts, sizeof(int64_t), cmp64);
      if (hit) sel[hit - cg->map] = 1;
    }
  }
  return CGRID_SUCCESS;
}

static cgrid_status select_box(const fixed_geom *G, const cy_node *v, unsigned char *sel) {
  const int dim = G->in.dim;
  double lo[3], hi[3], sx[3];
  int hs;
  cgrid_status st = load_box(v, dim, lo, hi, sx, &hs);
  for (size_t p = 0; p < G->in.npts && !st; p++) {
    int inside = 1;
    for (int d = 0; d < dim; d++)
      inside &= G->x[p * dim + d] >= lo[d] && G->x[p * dim + d] <= hi[d];
    sel[p] |= inside;
  }
  return st;
}

static cgrid_status select_near(const fixed_geom *G, const cy_node *v, unsigned char *sel) {
  static const char *const nk[] = {"point", "radius", NULL};
  const int dim = G->in.dim;
  double pt[3], r = 0;
  cgrid_status st = cy_keys(v, nk);
  cy_node pn = cy_get(v, "point", NULL), rn = cy_get(v, "radius", NULL);
  if (!st) st = cy_doubles(&pn, pt, dim, dim, NULL);
  if (!st) st = cy_double(&rn, &r);
  for (size_t p = 0; p < G->in.npts && !st; p++) {
    double d2 = 0;
    for (int d = 0; d < dim; d++) d2 += pow(G->x[p * dim + d] - pt[d], 2);
    sel[p] |= d2 <= r * r;
  }
  return st;
}

/* The selections of a `fixed:` entry, applied in this order; the points
 * fixed are their union. */
static const struct {
  const char *key;
  cgrid_status (*select)(const fixed_geom *G, const cy_node *v, unsigned char *sel);
} fixed_selections[] = {{"all", select_all},     {"indices", select_indices},
                        {"range", select_range}, {"marker", select_marker},
                        {"box", select_box},     {"near", select_near}};

/* Fix the selected points (a warning when there are none). */
static cgrid_status fix_selected(cgrid_case c, const cy_node *n, const fixed_geom *G,
                                 const unsigned char *sel) {
  size_t count = 0;
  for (size_t p = 0; p < G->in.npts; p++) count += sel[p];
  if (!count && c->nranks == 1) /* a rank's own part may well hold none */
    fprintf(stderr, "cgrid: warning: %s:%d: %s selects no point of geometry '%s'\n", n->d->file,
            cy_line(n), n->path, G->in.name);
  int64_t *idx = NULL;
  CGRID_CALL(cgrid_calloc(count ? count : 1, sizeof(int64_t), &idx));
  size_t k = 0;
  for (size_t p = 0; p < G->in.npts; p++)
    if (sel[p]) idx[k++] = (int64_t)p;
  cgrid_status st = cgrid_model_fix_points(c->model, G->cg->geom, count, idx);
  free(idx);
  return st;
}

static cgrid_status load_fixed(cgrid_case c, const cy_node *n) {
  static const char *const keys[] = {"geometry", "all",  "indices", "range",
                                     "marker",   "box",  "near",    NULL};
  CGRID_CALL(cy_keys(n, keys));
  int f;
  cy_node gn = cy_get(n, "geometry", &f);
  if (!f) return cy_expect(n, "a 'geometry' and a selection");
  case_geom *cg;
  CGRID_CALL(find_geom(c, &gn, &cg));
  fixed_geom G = {.cg = cg};
  cgrid_geometry_get_info(cg->geom, &G.in);
  cgrid_geometry_coords(cg->geom, 0, &G.x, NULL);
  unsigned char *sel;
  CGRID_CALL(cgrid_calloc(G.in.npts, 1, &sel));
  cgrid_status st = CGRID_SUCCESS;
  int any = 0;
  for (size_t i = 0; i < sizeof fixed_selections / sizeof fixed_selections[0] && !st; i++) {
    cy_node v = cy_get(n, fixed_selections[i].key, &f);
    if (!f) continue;
    any = 1;
    st = fixed_selections[i].select(&G, &v, sel);
  }
  if (!st && !any) st = cy_expect(n, "a selection: all, indices, range, marker, box or near");
  if (!st) st = fix_selected(c, n, &G, sel);
  free(sel);
  return st;
}

/* A subset of points: {range: [a, b]} or {indices: [...]} */
static cgrid_status load_subset(const cy_node *n, size_t npts, size_t *count, int64_t **idx) {
  static const char *const keys[] = {"range", "indices", NULL};
  CGRID_CALL(cy_keys(n, keys));
  int fr, fi;
  cy_node r = cy_get(n, "range", &fr), ix = cy_get(n, "indices", &fi);
  if (fr == fi) return cy_expect(n, "one of 'range: [first, last]' or 'indices: [...]'");
  if (fr) {
    long ab[2];
    CGRID_CALL(cy_ints(&r, ab, 2, 2, 0, NULL));
    if (ab[1] < ab[0] || (size_t)ab[1] >= npts) return cy_expect(&r, "first <= last < point count");
    *count = (size_t)(ab[1] - ab[0] + 1);
    CGRID_CALL(cgrid_calloc(*count, sizeof(int64_t), idx));
    for (size_t q = 0; q < *count; q++) (*idx)[q] = ab[0] + (int64_t)q;
    return CGRID_SUCCESS;
  }
  size_t n2 = cy_len(&ix);
  if (!cy_is_seq(&ix) || !n2) return cy_expect(&ix, "a list of point indices");
  CGRID_CALL(cgrid_calloc(n2, sizeof(int64_t), idx));
  for (size_t q = 0; q < n2; q++) {
    cy_node it = cy_at(&ix, q);
    long v;
    CGRID_CALL(cy_int(&it, 0, &v));
    if ((size_t)v >= npts) return cy_expect(&it, "a point index of the geometry");
    (*idx)[q] = v;
  }
  *count = n2;
  return CGRID_SUCCESS;
}

/* checks: - {min_gap: {geometry, a: subset, b: subset, at_least: d}} */
static cgrid_status load_gap(cgrid_case c, const cy_node *n) {
  static const char *const keys[] = {"min_gap", NULL}, *const gk[] = {"geometry", "a", "b",
                                                                     "at_least", NULL};
  CGRID_CALL(cy_keys(n, keys));
  int f;
  cy_node g = cy_get(n, "min_gap", &f);
  if (!f) return cy_expect(n, "a 'min_gap' check");
  CGRID_CALL(cy_keys(&g, gk));
  cy_node gn = cy_get(&g, "geometry", NULL), a = cy_get(&g, "a", NULL), b = cy_get(&g, "b", NULL),
          al = cy_get(&g, "at_least", NULL);
  case_geom *cg;
  CGRID_CALL(find_geom(c, &gn, &cg));
  cgrid_geometry_info in;
  cgrid_geometry_get_info(cg->geom, &in);
  case_gap *ng = realloc(c->gaps, (c->ngaps + 1) * sizeof *ng);
  CGRID_CHECK(ng != NULL, CGRID_ERR_OUT_OF_MEMORY, "growing checks");
  c->gaps = ng;
  case_gap *gp = &c->gaps[c->ngaps++];
  memset(gp, 0, sizeof *gp);
  gp->geom = cg->geom;
  gp->line = cy_line(n);
  CGRID_CALL(load_subset(&a, in.npts, &gp->na, &gp->a));
  CGRID_CALL(load_subset(&b, in.npts, &gp->nb, &gp->b));
  CGRID_CALL(cy_double(&al, &gp->at_least));
  return CGRID_SUCCESS;
}

cgrid_status cgrid_case_check(cgrid_case c, const double *D, size_t ndv) {
  CGRID_CHECK(c != NULL, CGRID_ERR_INVALID_ARG, "case is NULL");
  for (int i = 0; i < c->ngaps; i++) {
    case_gap *g = &c->gaps[i];
    double gap;
    CGRID_CALL(cgrid_model_min_gap(c->model, g->geom, g->na, g->a, g->nb, g->b, D, ndv, &gap));
    CGRID_CHECK(gap >= g->at_least, CGRID_ERR_INVALID_ARG,
                "%s:%d: checks[%d]: the gap is %.6g after the design vector, below at_least %g",
                c->path, g->line, i, gap, g->at_least);
  }
  return CGRID_SUCCESS;
}

/* precision, device, solver and table: the context and the model. */
static cgrid_status load_settings(cgrid_case c, const cy_node *root, const char *device) {
  int f;
  cy_node v = cy_get(root, "precision", &f);
  if (f) {
    static const char *const p[] = {"double", NULL};
    CGRID_CALL(cy_enum(&v, p, &f));
  }
  const char *dev = device;
  v = cy_get(root, "device", &f);
  if (f && !(dev && *dev)) { /* the file's key, blamed at its line */
    CGRID_CALL(cy_string(&v, &dev));
    CTX(&v, cgrid_context_create(dev, &c->ctx));
  } else /* the caller's argument or CGRID_DEVICE: the message says which */
    CGRID_CALL(cgrid_context_create(dev, &c->ctx));
  CGRID_CALL(cgrid_model_create(c->ctx, &c->model));
  cgrid_solve_opts o;
  cgrid_solve_opts_default(&o);
  o.fail_unconverged = cgrid_allow_unconverged() ? -1 : 1; /* an inexact table is bad input */
  v = cy_get(root, "solver", &f);
  if (f) CGRID_CALL(load_solver(&v, &o));
  CGRID_CALL(cgrid_model_set_solve_opts(c->model, &o));
  c->solver = o;
  v = cy_get(root, "table", &f);
  if (f) CGRID_CALL(load_table(&v, c->model));
  return CGRID_SUCCESS;
}

static cgrid_status load_geometries(cgrid_case c, const cy_node *root) {
  int f;
  cy_node gs = cy_get(root, "geometries", &f);
  if (!f || !cy_is_seq(&gs) || cy_len(&gs) == 0) return cy_expect(&gs, "a list of geometries");
  CGRID_CALL(cgrid_calloc(cy_len(&gs), sizeof(case_geom), &c->geoms));
  for (size_t i = 0; i < cy_len(&gs); i++) {
    cy_node it = cy_at(&gs, i);
    c->ngeoms++;
    CGRID_CALL(load_geometry(c, &it, &c->geoms[i]));
  }
  return CGRID_SUCCESS;
}

/* Each entry of a list, by load; what: the message when it is no list. */
static cgrid_status load_each(cgrid_case c, const cy_node *list, const char *what,
                              cgrid_status (*load)(cgrid_case c, const cy_node *n)) {
  if (!cy_is_seq(list)) return cy_expect(list, what);
  for (size_t i = 0; i < cy_len(list); i++) {
    cy_node it = cy_at(list, i);
    CGRID_CALL(load(c, &it));
  }
  return CGRID_SUCCESS;
}

/* Without `associations`: every geometry in every grid of its dimension
 * (a copy of a row: only its own copies of the row's geometries). */
static cgrid_status associate_default(cgrid_case c) {
  int ngrids = 0;
  cgrid_model_num_grids(c->model, &ngrids);
  for (int i = 0; i < ngrids; i++) {
    cgrid_grid g;
    cgrid_model_grid_at(c->model, i, &g);
    cgrid_grid_info gi;
    cgrid_grid_get_info(g, &gi);
    for (int k = 0; k < c->ngeoms; k++) {
      cgrid_geometry_info in;
      cgrid_geometry_get_info(c->geoms[k].geom, &in);
      if (in.dim == gi.dim && !cgrid_case_pair_apart(g, c->geoms[k].geom))
        CGRID_CALL(cgrid_model_associate_if_inside(c->model, g, c->geoms[k].geom));
    }
  }
  return CGRID_SUCCESS;
}

static cgrid_status load_outputs(cgrid_case c, const cy_node *root) {
  int f;
  c->vtk = 1;
  cy_node out = cy_get(root, "outputs", &f);
  if (f) {
    static const char *const ok[] = {"vtk", NULL};
    CGRID_CALL(cy_keys(&out, ok));
    cy_node v = cy_get(&out, "vtk", &f);
    if (f) CGRID_CALL(cy_bool(&v, &c->vtk));
  }
  return CGRID_SUCCESS;
}

/* The case file's sections in the order they depend on each other:
 * settings, geometries, grids and lattices, design variables,
 * associations, fixed points, checks, outputs. */
static cgrid_status load_body(cgrid_case c, cy_doc *d, const char *device) {
  cy_node root = cy_root(d);
  static const char *const keys[] = {"device",
                                     "precision",
                                     "solver",
                                     "geometries",
                                     "control_grids",
                                     "ffd",
                                     "design_variables",
                                     "associations",
                                     "fixed_points",
                                     "checks",
                                     "outputs",
                                     "table",
                                     NULL};
  CGRID_CALL(cy_keys(&root, keys));
  CGRID_CALL(load_settings(c, &root, device));
  CGRID_CALL(load_geometries(c, &root));
  int fg, fd, f;
  cy_node grids = cy_get(&root, "control_grids", &fg), ffds = cy_get(&root, "ffd", &fd);
  if (!fg && !fd) return cy_expect(&root, "a list of control grids (or 'ffd' lattices)");
  if (fg)
    CGRID_CALL(load_each(c, &grids, "a list of control grids (or 'ffd' lattices)", load_grid));
  if (fd) CGRID_CALL(load_each(c, &ffds, "a list of FFD lattices", load_ffd));
  cy_node v = cy_get(&root, "design_variables", &f);
  if (f) CGRID_CALL(load_each(c, &v, "a list of design variables", load_dv));
  v = cy_get(&root, "associations", &f);
  if (f)
    CGRID_CALL(load_each(c, &v, "a list of {grid, geometry[, moves]}", load_assoc));
  else if (fg)
    CGRID_CALL(associate_default(c));
  v = cy_get(&root, "fixed_points", &f);
  if (f) CGRID_CALL(load_each(c, &v, "a list of fixed-point selections", load_fixed));
  v = cy_get(&root, "checks", &f);
  if (f) CGRID_CALL(load_each(c, &v, "a list of checks", load_gap));
  return load_outputs(c, &root);
}

cgrid_status cgrid_case_load(const char *path, const char *device, cgrid_case *out) {
  return cgrid_case_load_part(path, device, 0, 1, out);
}

cgrid_status cgrid_case_load_part(const char *path, const char *device, int rank, int nranks,
                                  cgrid_case *out) {
  CGRID_CHECK(path && out, CGRID_ERR_INVALID_ARG, "case path or output is NULL");
  *out = NULL;
  struct cgrid_case_s *c;
  CGRID_CALL(cgrid_calloc(1, sizeof *c, &c));
  c->rank = rank;
  c->nranks = nranks;
  snprintf(c->path, sizeof c->path, "%s", path);
  char tmp[4096];
  snprintf(tmp, sizeof tmp, "%s", path);
  snprintf(c->dir, sizeof c->dir, "%s", dirname(tmp));
  cy_doc d;
  cgrid_status st = add_input(c, path);
  if (!st)
    st = cy_load(&d, path);
  else
    memset(&d, 0, sizeof d);
  if (!st) st = load_body(c, &d, device);
  cy_free(&d);
  if (st) {
    cgrid_case_destroy(&c);
    return st;
  }
  *out = c;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_case_destroy(cgrid_case *cp) {
  if (!cp || !*cp) return CGRID_SUCCESS;
  struct cgrid_case_s *c = *cp;
  for (int i = 0; i < c->ngeoms; i++) {
    cgrid_mesh_destroy(&c->geoms[i].mesh);
    free(c->geoms[i].map);
  }
  free(c->geoms);
  for (int i = 0; i < c->ngaps; i++) {
    free(c->gaps[i].a);
    free(c->gaps[i].b);
  }
  free(c->gaps);
  for (int i = 0; i < c->ninputs; i++) free(c->inputs[i]);
  free(c->inputs);
  cgrid_model_destroy(&c->model);
  cgrid_context_destroy(&c->ctx);
  free(c);
  *cp = NULL;
  return CGRID_SUCCESS;
}

cgrid_model cgrid_case_model(cgrid_case c) { return c ? c->model : NULL; }

cgrid_status cgrid_case_part_of(cgrid_case c, cgrid_geometry geom, int *part, int64_t *first,
                                size_t *total) {
  CGRID_CHECK(c && geom, CGRID_ERR_INVALID_ARG, "case or geometry is NULL");
  for (int i = 0; i < c->ngeoms; i++)
    if (c->geoms[i].geom == geom) {
      *part = c->geoms[i].part;
      *first = c->geoms[i].first;
      *total = c->geoms[i].total;
      return CGRID_SUCCESS;
    }
  return CGRID_ERR(CGRID_ERR_NOT_FOUND, "%s: the geometry is not one of this case's", c->path);
}
cgrid_context cgrid_case_context(cgrid_case c) { return c ? c->ctx : NULL; }

cgrid_status cgrid_case_num_inputs(cgrid_case c, int *n) {
  CGRID_CHECK(c && n, CGRID_ERR_INVALID_ARG, "case or result is NULL");
  *n = c->ninputs;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_case_input(cgrid_case c, int i, const char **path) {
  CGRID_CHECK(c && path && i >= 0 && i < c->ninputs, CGRID_ERR_INVALID_ARG, "input %d of %d", i,
              c ? c->ninputs : 0);
  *path = c->inputs[i];
  return CGRID_SUCCESS;
}

/* The mesh file a geometry is written as: its own, or for a row copy of a
 * geometry read whole from one, the source's, turned; NULL: none. */
static const case_geom *mesh_source(const cgrid_case c, const case_geom *g) {
  if (!g->copy_of) return g->mesh ? g : NULL;
  const case_geom *s = &c->geoms[g->copy_of - 1];
  return s->mesh && !s->part ? s : NULL;
}

/* The whole mesh of g (its source's, turned, for a row copy) with the
 * deformed geometry points put back (a marker subset leaves every other
 * point where the file has it). */
static cgrid_status mesh_coords_of(const case_geom *g, const case_geom *src, double **full,
                                   size_t *n) {
  cgrid_mesh_info mi;
  cgrid_mesh_get_info(src->mesh, &mi);
  cgrid_geometry_info in;
  cgrid_geometry_get_info(g->geom, &in);
  const double *x0, *x;
  cgrid_mesh_coords(src->mesh, &x0);
  cgrid_geometry_coords(g->geom, 1, &x, NULL);
  CGRID_CALL(cgrid_calloc(mi.npts * mi.dim, sizeof(double), full));
  memcpy(*full, x0, mi.npts * mi.dim * sizeof(double));
  for (size_t p = 0; g->copy_of && p < mi.npts; p++) { /* as cgrid_geometry_copy turns them */
    double a[3] = {0, 0, 0}, *y = *full + p * mi.dim;
    memcpy(a, y, mi.dim * sizeof(double));
    for (int d = 0; d < mi.dim; d++)
      y[d] = g->copy_R[3 * d] * a[0] + g->copy_R[3 * d + 1] * a[1] + g->copy_R[3 * d + 2] * a[2] +
             g->copy_t[d];
  }
  for (size_t p = 0; p < in.npts; p++)
    memcpy(*full + (src->map ? (size_t)src->map[p] : p) * mi.dim, x + p * mi.dim,
           mi.dim * sizeof(double));
  if (n) *n = mi.npts * mi.dim;
  return CGRID_SUCCESS;
}

/* A generated geometry: a plain point file (Selig layout for a 2-D curve). */
static cgrid_status write_generated(const case_geom *g, const char *path) {
  cgrid_geometry_info in;
  const double *x;
  cgrid_geometry_get_info(g->geom, &in);
  cgrid_geometry_coords(g->geom, 1, &x, NULL);
  cgrid_atomic_file af;
  CGRID_CALL(cgrid_atomic_open(&af, path));
  fprintf(af.f, "%s\n", in.name);
  for (size_t p = 0; p < in.npts; p++) {
    for (int d = 0; d < in.dim; d++) fprintf(af.f, d ? " %.17g" : "%.17g", x[p * in.dim + d]);
    fputc('\n', af.f);
  }
  return cgrid_atomic_close(&af, 1);
}

/* The outputs in order: per geometry its file and VTK, then every grid.
 * write = 0 declares each in os, 1 writes each to its temporary. */
static cgrid_status each_output(cgrid_case c, const char *dir, cgrid_outset os, int write) {
  CGRID_CHECK(c && dir && os, CGRID_ERR_INVALID_ARG, "case, folder or output set is NULL");
  int ngrids;
  CGRID_CALL(cgrid_model_num_grids(c->model, &ngrids));
  char path[4400];
  const char *tmp;
  const case_geom *src;
  for (int i = 0; i < c->ngeoms + ngrids; i++) {
    case_geom *g = i < c->ngeoms ? &c->geoms[i] : NULL;
    cgrid_grid grid = NULL;
    cgrid_grid_info gi;
    if (!g) {
      CGRID_CALL(cgrid_model_grid_at(c->model, i - c->ngeoms, &grid));
      CGRID_CALL(cgrid_grid_get_info(grid, &gi));
    }
    if (!g && c->rank > 0) continue; /* with MPI: the grids (the same on every rank) once */
    for (int vtk = 0; vtk < (g && c->vtk && g->part != 1 ? 2 : 1); vtk++) {
      if (!g)
        snprintf(path, sizeof path, "%s/grid_%s.vtk", dir, gi.name);
      else if (g->part) /* with MPI: a file per rank (a block: its points as .npy) */
        snprintf(path, sizeof path, "%s/%s.%d.%s", dir, g->name, c->rank,
                 vtk ? "vtk" : g->part == 1 ? "npy" : g->ext);
      else
        snprintf(path, sizeof path, "%s/%s.%s", dir, g->name, vtk ? "vtk" : g->ext);
      if (!write) {
        CGRID_CALL(cgrid_outset_add(os, path));
        continue;
      }
      CGRID_CALL(cgrid_outset_temp(os, path, &tmp));
      if (!g)
        CGRID_CALL(cgrid_write_vtk_grid(grid, tmp));
      else if (g->part == 1) {
        cgrid_geometry_info in;
        const double *x;
        cgrid_geometry_get_info(g->geom, &in);
        cgrid_geometry_coords(g->geom, 1, &x, NULL);
        CGRID_CALL(cgrid_write_npy(tmp, in.npts, (size_t)in.dim, x));
      } else if (!(src = mesh_source(c, g)) && vtk)
        CGRID_CALL(cgrid_write_vtk_geometry(g->geom, 1, tmp));
      else if (!src)
        CGRID_CALL(write_generated(g, tmp));
      else {
        double *full;
        CGRID_CALL(mesh_coords_of(g, src, &full, NULL));
        cgrid_status st = vtk ? cgrid_mesh_write_as(src->mesh, full, CGRID_FMT_VTK, -1, tmp)
                              : cgrid_mesh_write(src->mesh, full, tmp);
        free(full);
        CGRID_CALL(st);
      }
    }
  }
  return CGRID_SUCCESS;
}

cgrid_status cgrid_case_declare_outputs(cgrid_case c, const char *dir, cgrid_outset os) {
  return each_output(c, dir, os, 0);
}

cgrid_status cgrid_case_write_into(cgrid_case c, const char *dir, cgrid_outset os) {
  return each_output(c, dir, os, 1);
}

cgrid_status cgrid_case_mesh_quality(cgrid_case c, cgrid_geometry geom, double max_step,
                                     cgrid_mesh_quality_info *q) {
  CGRID_CHECK(c && geom && q, CGRID_ERR_INVALID_ARG, "case, geometry or output is NULL");
  const case_geom *g = NULL;
  for (int i = 0; i < c->ngeoms && !g; i++)
    if (c->geoms[i].geom == geom) g = &c->geoms[i];
  CGRID_CHECK(g != NULL, CGRID_ERR_NOT_FOUND, "%s: the geometry is not one of this case's",
              c->path);
  if (!g->mesh) { /* generated: no elements */
    cgrid_mesh_quality_reset(q, max_step);
    return CGRID_SUCCESS;
  }
  double *full;
  size_t n;
  CGRID_CALL(mesh_coords_of(g, g, &full, &n));
  cgrid_status st = cgrid_mesh_quality(g->mesh, full, n, max_step, q);
  free(full);
  return st;
}

cgrid_status cgrid_case_write_outputs(cgrid_case c, const char *dir,
                                      void (*written)(const char *path, void *user), void *user) {
  CGRID_CHECK(c && dir, CGRID_ERR_INVALID_ARG, "case or folder is NULL");
  cgrid_outset os;
  CGRID_CALL(cgrid_outset_create(&os));
  cgrid_status st = CGRID_SUCCESS;
  for (int i = 0; i < c->ninputs && !st; i++) st = cgrid_outset_add_input(os, c->inputs[i]);
  if (!st) st = cgrid_case_declare_outputs(c, dir, os);
  if (!st) st = cgrid_case_write_into(c, dir, os);
  if (!st) st = cgrid_outset_commit(os);
  size_t n = 0;
  const char *p;
  if (!st && written && !cgrid_outset_num(os, &n))
    for (size_t i = 0; i < n; i++)
      if (!cgrid_outset_path(os, i, &p)) written(p, user);
  cgrid_outset_destroy(&os);
  return st;
}
