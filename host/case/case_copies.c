/* Case files: `copies:` on a control grid (docs/case-file.md, docs/rows.md).
 * count rotated copies of the grid about an axis, named <grid>@k (k = 0 is
 * the grid as given), with rotated copies of the listed geometries; with
 * `shared: true` one design variable drives the same design point of
 * every copy. */
#include "case_copies.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model_impl.h"

void cgrid_case_grid_name(const cy_node *n, const char *name, char *out, size_t cap) {
  int f;
  cy_get(n, "copies", &f);
  snprintf(out, cap, f ? "%s@0" : "%s", name);
}

void cgrid_case_geometry_rename(cgrid_geometry geom, const char *name) {
  snprintf(geom->name, sizeof geom->name, "%s", name);
}

int cgrid_case_pair_apart(cgrid_grid g, cgrid_geometry geom) {
  return cgrid_copies_apart(g, geom);
}

int cgrid_case_copies_of(cgrid_model m, cgrid_geometry geom, char *grid, size_t cap) {
  int count = 0;
  grid[0] = '\0';
  for (int i = 0; i < m->ngrids && geom->copy_set; i++)
    if (m->grids[i]->copy_set == geom->copy_set) {
      count++;
      if (m->grids[i]->copy_k == 0) {
        const char *nm = m->grids[i]->name, *at = strrchr(nm, '@');
        snprintf(grid, cap, "%.*s", at ? (int)(at - nm) : (int)strlen(nm), nm);
      }
    }
  return count;
}

/* R x + t turns x by angle (radians) about the unit axis through o. */
static void rotation(const double *a, const double *o, double angle, double *R, double *t) {
  double c = cos(angle), s = sin(angle), k = 1 - c;
  const double x = a[0], y = a[1], z = a[2];
  const double M[9] = {c + x * x * k,     x * y * k - z * s, x * z * k + y * s,
                       y * x * k + z * s, c + y * y * k,     y * z * k - x * s,
                       z * x * k - y * s, z * y * k + x * s, c + z * z * k};
  memcpy(R, M, sizeof M);
  for (int r = 0; r < 3; r++)
    t[r] = o[r] - (R[3 * r] * o[0] + R[3 * r + 1] * o[1] + R[3 * r + 2] * o[2]);
}

typedef struct {
  long count;
  int shared;
  double *R, *t; /* count motions */
} copies_spec;

static cgrid_status parse_motions(const cy_node *n, int dim, copies_spec *cp) {
  static const char *const keys[] = {"count",  "axis",       "origin", "angles",
                                     "shared", "geometries", NULL};
  CGRID_CALL(cy_keys(n, keys));
  int f;
  cy_node v = cy_get(n, "count", &f);
  if (!f) return cy_expect(n, "copies with a 'count' (2 or more)");
  CGRID_CALL(cy_int_range(&v, 2, 100000, &cp->count));
  double axis[3] = {0, 0, 1}, origin[3] = {0, 0, 0};
  v = cy_get(n, "axis", &f);
  if (f && dim == 2) return cy_expect(&v, "no 'axis' on a 2-D grid (copies turn about z)");
  if (f) CGRID_CALL(cy_doubles(&v, axis, 3, 3, NULL));
  double na = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  if (!(na > 0) || !isfinite(na)) return cy_expect(&v, "a finite nonzero axis vector");
  for (int c = 0; c < 3; c++) axis[c] /= na;
  v = cy_get(n, "origin", &f);
  if (f) CGRID_CALL(cy_doubles(&v, origin, dim, dim, NULL));
  cp->shared = 1;
  v = cy_get(n, "shared", &f);
  if (f) CGRID_CALL(cy_bool(&v, &cp->shared));
  CGRID_CALL(cgrid_calloc((size_t)cp->count * 12, sizeof(double), &cp->R));
  cp->t = cp->R + 9 * cp->count;
  double *ang;
  CGRID_CALL(cgrid_calloc((size_t)cp->count, sizeof(double), &ang));
  for (long k = 0; k < cp->count; k++) ang[k] = 360.0 * k / cp->count; /* the pitch */
  cy_node an = cy_get(n, "angles", &f);
  cgrid_status st = CGRID_SUCCESS;
  if (f) {
    int na2 = 0;
    st = cy_doubles(&an, ang, (int)cp->count, (int)cp->count, &na2);
    if (!st && ang[0] != 0)
      st = cy_expect(&an, "angles in degrees whose first is 0 (copy @0 is the grid as given)");
    for (long k = 1; k < cp->count && !st; k++) /* two copies in one place: modulo 360 */
      for (long j = 0; j < k && !st; j++) {
        double d = fmod(fabs(ang[k] - ang[j]), 360.0);
        if (d < 1e-9 || 360.0 - d < 1e-9) {
          cy_node ak = cy_at(&an, (size_t)k);
          st = CGRID_ERR(CGRID_ERR_PARSE,
                         "%s:%d: %s: expected angles apart modulo 360, got %g for copies @%ld "
                         "and @%ld (one place)", ak.d->file, cy_line(&ak), an.path, ang[k], j, k);
        }
      }
  }
  for (long k = 0; k < cp->count && !st; k++)
    rotation(axis, origin, ang[k] * M_PI / 180.0, cp->R + 9 * k, cp->t + 3 * k);
  free(ang);
  return st;
}

/* Copy k's names: algebraic and interior variables "<base>@k". */
static void name_variables(struct cgrid_grid_s *g, char (*base)[2 * CGRID_NAME_MAX], long k) {
  for (int i = 0; i < g->nalg; i++)
    snprintf(g->alg_name[i], sizeof g->alg_name[i], "%.100s@%ld", base[i], k);
  for (int i = 0; i < g->nint; i++)
    snprintf(g->int_name[i], sizeof g->int_name[i], "%.100s@%ld", base[g->nalg + i], k);
}

/* geometry_normal directions that name a copied geometry name its copy. */
static void name_direction_geometries(struct cgrid_grid_s *g, const cy_node *geoms, long k) {
  for (int f = 0; f < 6; f++) {
    if (g->dir[f] != CGRID_DIR_GEOMETRY_NORMAL) continue;
    for (size_t i = 0; i < cy_len(geoms); i++) {
      cy_node it = cy_at(geoms, i);
      const char *gn = cy_scalar(&it);
      size_t l = gn ? strlen(gn) : 0;
      if (gn && !strncmp(g->dirgeom[f], gn, l) && (!g->dirgeom[f][l] || g->dirgeom[f][l] == '@'))
        snprintf(g->dirgeom[f], sizeof g->dirgeom[f], "%.50s@%ld", gn, k);
    }
  }
}

/* shared: design variable "<name><suffix>" (or the variable's base name)
 * drives design point p of every copy. */
static cgrid_status define_shared(cgrid_case c, const cy_node *n, struct cgrid_grid_s *g,
                                  const char *name, long count, char (*base)[2 * CGRID_NAME_MAX]) {
  cgrid_status st = cgrid_design_number(g);
  if (st) return cgrid_error_push(st, "%s:%d: %s", n->d->file, cy_line(n), n->path);
  char(*tg)[2 * CGRID_NAME_MAX];
  const char **tp;
  CGRID_CALL(cgrid_calloc((size_t)count, sizeof *tg, &tg));
  st = cgrid_calloc((size_t)count, sizeof *tp, &tp);
  for (int p = 0; p < g->ndp && !st; p++) {
    char dp[2 * CGRID_NAME_MAX], shared[2 * CGRID_NAME_MAX];
    cgrid_dp_name(g, p, dp, sizeof dp);
    const cgrid_dpoint *d = &g->dp[p];
    const char *stem = d->face == -1   ? base[d->st[0]]
                       : d->face == -2 ? base[g->nalg + d->st[0]]
                                       : NULL;
    const char *suffix = dp + strlen(name) + 2; /* after "<name>@0" */
    if (stem)
      snprintf(shared, sizeof shared, "%s", stem);
    else
      snprintf(shared, sizeof shared, "%.60s%.60s", name, suffix);
    for (long k = 0; k < count; k++) {
      if (stem)
        snprintf(tg[k], sizeof tg[k], "%.100s@%ld", stem, k);
      else
        snprintf(tg[k], sizeof tg[k], "%.50s@%ld%.60s", name, k, suffix);
      tp[k] = tg[k];
    }
    st = cgrid_model_define_dv(cgrid_case_model(c), shared, (int)count, tp, NULL);
    if (st) cgrid_error_push(st, "%s:%d: %s.shared", n->d->file, cy_line(n), n->path);
  }
  free(tg);
  free(tp);
  return st;
}

cgrid_status cgrid_case_copies(cgrid_case c, const cy_node *n, cgrid_grid g, const char *name) {
  copies_spec cp = {0, 0, NULL, NULL};
  cgrid_status st = parse_motions(n, g->dim, &cp);
  cgrid_model m = cgrid_case_model(c);
  const int tag = ++m->ncopy_sets;
  g->copy_set = tag;
  g->copy_k = 0;
  int f;
  cy_node geoms = cy_get(n, "geometries", &f);
  if (!st && f && !cy_is_seq(&geoms)) st = cy_expect(&geoms, "a list of geometry names");
  cgrid_geometry *gc = NULL;
  if (!st) st = cgrid_calloc((size_t)cp.count, sizeof *gc, &gc);
  for (size_t i = 0; f && !st && i < cy_len(&geoms); i++) {
    cy_node it = cy_at(&geoms, i);
    const char *gn;
    st = cy_string(&it, &gn);
    if (!st && strlen(gn) > 50) st = cy_expect(&it, "a geometry name of at most 50 characters");
    if (!st) st = cgrid_case_geometry_copies(c, gn, (int)cp.count, cp.R, cp.t, gc);
    if (st == CGRID_ERR_NOT_FOUND)
      st = cy_expect(&it, "the name of a geometry defined under 'geometries'");
    else if (st)
      cgrid_error_push(st, "%s:%d: %s", it.d->file, cy_line(&it), it.path);
    for (long k = 0; k < cp.count && !st; k++) {
      gc[k]->copy_set = tag;
      gc[k]->copy_k = (int)k;
    }
  }
  char(*base)[2 * CGRID_NAME_MAX] = NULL;
  if (!st) st = cgrid_calloc((size_t)(g->nalg + g->nint + 1), sizeof *base, &base);
  for (int i = 0; !st && i < g->nalg; i++) snprintf(base[i], sizeof base[i], "%s", g->alg_name[i]);
  for (int i = 0; !st && i < g->nint; i++)
    snprintf(base[g->nalg + i], sizeof base[i], "%s", g->int_name[i]);
  if (!st) {
    name_variables(g, base, 0);
    if (f) name_direction_geometries(g, &geoms, 0);
  }
  for (long k = 1; k < cp.count && !st; k++) {
    char cn[CGRID_NAME_MAX];
    snprintf(cn, sizeof cn, "%.50s@%ld", name, k);
    cgrid_grid ck;
    st = cgrid_grid_copy(g, cn, cp.R + 9 * k, cp.t + 3 * k, &ck);
    if (st) {
      cgrid_error_push(st, "%s:%d: %s", n->d->file, cy_line(n), n->path);
      break;
    }
    ck->copy_set = tag;
    ck->copy_k = (int)k;
    name_variables(ck, base, k);
    if (f) name_direction_geometries(ck, &geoms, k);
  }
  if (!st && cp.shared) st = define_shared(c, n, g, name, cp.count, base);
  free(base);
  free(gc);
  free(cp.R);
  return st;
}
