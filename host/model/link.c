/* Design variables: linking (L, design point -> design variables with
 * scales) and bounds. Default: one variable per design point. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model_impl.h"

cgrid_status cgrid_model_define_dv(cgrid_model m, const char *name, int n,
                                   const char *const *targets, const double *scales) {
  CGRID_CHECK(m && name && *name && n >= 1 && targets, CGRID_ERR_INVALID_ARG,
              "a linked design variable needs a name and at least one target");
  CGRID_CHECK(!m->prepared, CGRID_ERR_STATE, "model is built; define design variables before");
  CGRID_CHECK(strlen(name) < 2 * CGRID_NAME_MAX, CGRID_ERR_INVALID_ARG, "name '%s' is too long",
              name);
  for (int i = 0; i < m->ndef; i++)
    CGRID_CHECK(strcmp(m->defs[i].name, name), CGRID_ERR_DUPLICATE,
                "design variable '%s' is defined twice", name);
  cgrid_dvdef *d = realloc(m->defs, (m->ndef + 1) * sizeof *d);
  CGRID_CHECK(d != NULL, CGRID_ERR_OUT_OF_MEMORY, "growing the design variable list");
  m->defs = d;
  d = &m->defs[m->ndef];
  memset(d, 0, sizeof *d);
  CGRID_CALL(cgrid_calloc(n, sizeof *d->targets, &d->targets));
  cgrid_status st = cgrid_calloc(n, sizeof(double), &d->scale);
  if (st) {
    free(d->targets);
    return st;
  }
  m->ndef++;
  snprintf(d->name, sizeof d->name, "%s", name);
  d->n = n;
  for (int i = 0; i < n; i++) {
    CGRID_CHECK(targets[i] && strlen(targets[i]) < sizeof d->targets[0], CGRID_ERR_INVALID_ARG,
                "design variable '%s': target %d is empty or too long", name, i);
    snprintf(d->targets[i], sizeof d->targets[0], "%s", targets[i]);
    d->scale[i] = scales ? scales[i] : 1.0;
    CGRID_CHECK(isfinite(d->scale[i]), CGRID_ERR_NOT_FINITE,
                "design variable '%s': scale of target '%s' is not finite", name, targets[i]);
  }
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_set_dv_bounds(cgrid_model m, const char *name, double lo, double hi) {
  CGRID_CHECK(m && name, CGRID_ERR_INVALID_ARG, "model or name is NULL");
  CGRID_CHECK(!m->prepared, CGRID_ERR_STATE, "model is built; set bounds before building");
  CGRID_CHECK(!(lo > hi) && !isnan(lo) && !isnan(hi), CGRID_ERR_INVALID_ARG,
              "bounds of '%s': lower %g above upper %g (or NaN)", name, lo, hi);
  cgrid_bound *b = realloc(m->bounds, (m->nbound + 1) * sizeof *b);
  CGRID_CHECK(b != NULL, CGRID_ERR_OUT_OF_MEMORY, "growing the bounds");
  m->bounds = b;
  snprintf(b[m->nbound].name, sizeof b[0].name, "%s", name);
  b[m->nbound].lo = lo;
  b[m->nbound].hi = hi;
  m->nbound++;
  return CGRID_SUCCESS;
}

void cgrid_dp_name(const struct cgrid_grid_s *g, int p, char *out, size_t cap) {
  const cgrid_dpoint *d = &g->dp[p];
  if (d->face == -1) snprintf(out, cap, "%s", g->alg_name[d->st[0]]);
  else if (d->face == -2) snprintf(out, cap, "%s", g->int_name[d->st[0]]);
  else if (g->dim == 2) snprintf(out, cap, "%s.%s.%d", g->name, cgrid_face_name(d->face), d->st[0]);
  else snprintf(out, cap, "%s.%s.%d.%d", g->name, cgrid_face_name(d->face), d->st[0], d->st[1]);
}

/* After the grids are numbered (g->dv0 = first design point) and before
 * the FFDs append theirs: design variables, names, L, bounds. */
cgrid_status cgrid_link_prepare(struct cgrid_model_s *m) {
  cgrid_link_free(m);
  int ndp = m->ndp_total;
  char(*names)[2 * CGRID_NAME_MAX];
  CGRID_CALL(cgrid_calloc(ndp ? ndp : 1, sizeof *names, &names));
  for (int i = 0; i < m->ngrids; i++)
    for (int p = 0; p < m->grids[i]->ndp; p++)
      cgrid_dp_name(m->grids[i], p, names[m->grids[i]->dv0 + p], sizeof names[0]);
  int *refs = NULL, *own = NULL;
  cgrid_status st = cgrid_calloc(ndp ? ndp : 1, sizeof(int), &refs);
  if (!st) st = cgrid_calloc(ndp ? ndp : 1, sizeof(int), &own);
  size_t nlinks = 0;
  /* resolve every target by name */
  int **tid = NULL;
  if (!st) st = cgrid_calloc(m->ndef ? m->ndef : 1, sizeof(int *), &tid);
  for (int k = 0; k < m->ndef && !st; k++) {
    st = cgrid_calloc(m->defs[k].n, sizeof(int), &tid[k]);
    for (int t = 0; t < m->defs[k].n && !st; t++) {
      int hit = -1;
      for (int q = 0; q < ndp && hit < 0; q++)
        if (!strcmp(names[q], m->defs[k].targets[t])) hit = q;
      if (hit < 0)
        st = CGRID_ERR(CGRID_ERR_NOT_FOUND, "design variable '%s' links to '%s', which is no "
                       "design point of any grid (e.g. '%s')", m->defs[k].name,
                       m->defs[k].targets[t], ndp ? names[0] : "none");
      else {
        tid[k][t] = hit;
        refs[hit]++;
        nlinks++;
      }
    }
  }
  int ndv = m->ndef;
  for (int q = 0; q < ndp && !st; q++) {
    own[q] = refs[q] ? -1 : ndv++;
    nlinks += !refs[q];
  }
  if (!st) st = cgrid_calloc(ndp + 1, sizeof(size_t), &m->lptr);
  if (!st) st = cgrid_calloc(nlinks ? nlinks : 1, sizeof(int), &m->lk);
  if (!st) st = cgrid_calloc(nlinks ? nlinks : 1, sizeof(double), &m->ls);
  if (!st) st = cgrid_calloc(ndp ? ndp : 1, sizeof(double), &m->vdp);
  if (!st) {
    for (int q = 0; q < ndp; q++) m->lptr[q + 1] = m->lptr[q] + (refs[q] ? refs[q] : 1);
    size_t *fill = calloc(ndp ? ndp : 1, sizeof(size_t));
    if (!fill) st = CGRID_ERR(CGRID_ERR_OUT_OF_MEMORY, "link table");
    for (int k = 0; k < m->ndef && !st; k++) /* links in DV order per design point */
      for (int t = 0; t < m->defs[k].n; t++) {
        int q = tid[k][t];
        size_t e = m->lptr[q] + fill[q]++;
        m->lk[e] = k;
        m->ls[e] = m->defs[k].scale[t];
      }
    for (int q = 0; q < ndp && !st; q++)
      if (own[q] >= 0) {
        m->lk[m->lptr[q]] = own[q];
        m->ls[m->lptr[q]] = 1.0;
      }
    free(fill);
  }
  m->ndv = ndv;
  /* names: defined, then own; FFD names are added by the model */
  if (!st) {
    free(m->dv_names);
    m->dv_names = NULL;
    int nffd_dv = 0;
    for (int i = 0; i < m->nffd; i++) nffd_dv += (int)(3 * cgrid_ffd_ncp(m->ffds[i]));
    st = cgrid_calloc(ndv + nffd_dv + 1, sizeof *m->dv_names, &m->dv_names);
  }
  for (int k = 0; k < m->ndef && !st; k++)
    snprintf(m->dv_names[k], sizeof m->dv_names[0], "%s", m->defs[k].name);
  for (int q = 0; q < ndp && !st; q++)
    if (own[q] >= 0) snprintf(m->dv_names[own[q]], sizeof m->dv_names[0], "%s", names[q]);
  for (int k = 0; k < m->ndef && !st; k++) /* a defined name may not shadow a default one */
    for (int q = 0; q < ndp && !st; q++)
      if (own[q] >= 0 && !strcmp(m->defs[k].name, names[q]))
        st = CGRID_ERR(CGRID_ERR_DUPLICATE, "linked design variable '%s' has the name of an "
                       "unlinked design point", m->defs[k].name);
  for (int k = 0; tid && k < m->ndef; k++) free(tid[k]);
  free(tid);
  free(refs);
  free(own);
  free(names);
  return st;
}

void cgrid_link_free(struct cgrid_model_s *m) {
  free(m->lptr);
  free(m->lk);
  free(m->ls);
  free(m->vdp);
  free(m->dv_lo);
  free(m->dv_hi);
  m->lptr = NULL;
  m->lk = NULL;
  m->ls = NULL;
  m->vdp = m->dv_lo = m->dv_hi = NULL;
}

void cgrid_link_values(const struct cgrid_model_s *m, const double *D, double *vdp) {
  for (int q = 0; q < m->ndp_total; q++) {
    double v = 0;
    for (size_t e = m->lptr[q]; e < m->lptr[q + 1]; e++) v += m->ls[e] * D[m->lk[e]];
    vdp[q] = v;
  }
}

void cgrid_link_transpose(const struct cgrid_model_s *m, int dp0, int n, const double *g,
                          double *out) {
  for (int p = 0; p < n; p++)
    for (size_t e = m->lptr[dp0 + p]; e < m->lptr[dp0 + p + 1]; e++)
      out[m->lk[e]] += m->ls[e] * g[p];
}

/* Bounds by name, resolved once every name is known. */
cgrid_status cgrid_link_bounds(struct cgrid_model_s *m);
cgrid_status cgrid_link_bounds(struct cgrid_model_s *m) {
  CGRID_CALL(cgrid_calloc(m->ndv ? m->ndv : 1, sizeof(double), &m->dv_lo));
  CGRID_CALL(cgrid_calloc(m->ndv ? m->ndv : 1, sizeof(double), &m->dv_hi));
  for (int k = 0; k < m->ndv; k++) {
    m->dv_lo[k] = -INFINITY;
    m->dv_hi[k] = INFINITY;
  }
  for (int b = 0; b < m->nbound; b++) {
    int k = -1;
    for (int i = 0; i < m->ndv && k < 0; i++)
      if (!strcmp(m->dv_names[i], m->bounds[b].name)) k = i;
    CGRID_CHECK(k >= 0, CGRID_ERR_NOT_FOUND, "bounds given for '%s', which is no design variable",
                m->bounds[b].name);
    m->dv_lo[k] = m->bounds[b].lo;
    m->dv_hi[k] = m->bounds[b].hi;
  }
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_dv_bounds(cgrid_model m, int k, double *lo, double *hi) {
  CGRID_CHECK(m && m->prepared && m->dv_lo, CGRID_ERR_STATE, "model is not built");
  CGRID_CHECK(k >= 0 && k < m->ndv && lo && hi, CGRID_ERR_INVALID_ARG,
              "design variable %d out of range 0..%d", k, m->ndv - 1);
  *lo = m->dv_lo[k];
  *hi = m->dv_hi[k];
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_check_bounds(cgrid_model m, const double *D, size_t ndv) {
  CGRID_CHECK(m && m->prepared && m->dv_lo, CGRID_ERR_STATE, "model is not built");
  CGRID_CHECK(D && ndv == (size_t)m->ndv, CGRID_ERR_INVALID_ARG,
              "design vector has %zu values; the model has %d", ndv, m->ndv);
  for (int k = 0; k < m->ndv; k++)
    CGRID_CHECK(D[k] >= m->dv_lo[k] && D[k] <= m->dv_hi[k], CGRID_ERR_INVALID_ARG,
                "design variable %s = %g is outside its bounds [%g, %g]", m->dv_names[k], D[k],
                m->dv_lo[k], m->dv_hi[k]);
  return CGRID_SUCCESS;
}
