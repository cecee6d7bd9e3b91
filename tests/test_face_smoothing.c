/* Face smoothing (3-D): the tip face's edges carry the linear interpolation
 * of the design points on them, its interior satisfies the 2-D discrete
 * equation to the solver tolerance, and only perimeter points are design
 * variables; face smoothing on a 2-D grid is refused.
 *
 * On a stretched, curved face the interior follows the grid's weight rule
 * on the face nodes' 3-D coordinates: the face field equals a dense solve
 * of the face equation written here ('average': the index-space Laplacian,
 * the rule's weights otherwise) to 1e-10 of its largest value (the face
 * solve stops at relative residual 1e-13); 'fd' and 'idw' differ from the
 * index-space solution by more than 2% of it; the perimeter does not depend
 * on the rule and bounds the field (to 1e-14: the maximum principle); the
 * reference path and OpenCL agree to 1e-12. */
#include "model_fixtures.h"

/* The stretched, curved grid: x geometric in i (last/first cell 30), y
 * uniform in j, z in k plus a bend in x and a bump in y, so that kmax is a
 * curved face with strongly non-uniform spacing along i. */
enum { SI = 17, SJ = 9, SK = 5 };

static void stretched_coords(double *x) {
  const double r = pow(30.0, 1.0 / (SI - 2));
  for (int k = 0; k < SK; k++)
    for (int j = 0; j < SJ; j++)
      for (int i = 0; i < SI; i++) {
        double *p = x + 3 * (i + SI * (j + SJ * k));
        p[0] = (pow(r, i) - 1) / (pow(r, SI - 1) - 1);
        p[1] = 0.8 * j / (SJ - 1);
        p[2] = (double)k / (SK - 1) + 0.5 * p[0] * p[0] + 0.2 * sin(M_PI * p[1] / 0.8);
      }
}

/* The kmax face's z-displacement (the direction is +z) of the stretched
 * grid under weight rule w and design variables D (12 of them, made here
 * when *D is NULL), on ctx: fz[i + SI*j]. */
static void stretched_face(cgrid_context ctx, cgrid_weight w, double **D, double *fz) {
  cgrid_model m;
  T_OK(cgrid_model_create(ctx, &m));
  static double x[3 * SI * SJ * SK];
  stretched_coords(x);
  int n[3] = {SI, SJ, SK};
  cgrid_grid g;
  T_OK(cgrid_grid_create_coords(m, "bent", 3, n, x, 3 * SI * SJ * SK, &g));
  T_OK(cgrid_grid_set_weight(g, w));
  const double si[5] = {0, 0.25, 0.5, 0.75, 1}, sj[3] = {0, 0.5, 1}, sk[2] = {0, 1},
               up[3] = {0, 0, 1};
  T_OK(cgrid_grid_set_axis_stations(g, 0, 5, si));
  T_OK(cgrid_grid_set_axis_stations(g, 1, 3, sj));
  T_OK(cgrid_grid_set_axis_stations(g, 2, 2, sk));
  for (int f = CGRID_IMIN; f <= CGRID_JMAX; f++) /* the face's edges are its own */
    T_OK(cgrid_grid_set_face(g, (cgrid_face)f, CGRID_FACE_NEUMANN));
  T_OK(cgrid_grid_set_face(g, CGRID_KMAX, CGRID_FACE_DESIGN));
  T_OK(cgrid_grid_set_direction(g, CGRID_KMAX, CGRID_DIR_VECTOR, up, NULL));
  T_OK(cgrid_grid_set_face_smoothing(g, CGRID_KMAX, 1));
  double pt[3] = {0.5, 0.4, 0.8};
  cgrid_geometry geom;
  T_OK(cgrid_geometry_create(m, "p", 3, 1, pt, 3, &geom));
  T_OK(cgrid_model_associate(m, g, geom, 1));
  int ndv = fx_build(m, 1e-13);
  T_CHECK(ndv == 12, "stretched face: %d design variables, expected the 12 perimeter points", ndv);
  if (!*D) {
    *D = calloc(12, sizeof(double));
    unsigned long long seed = 7;
    for (int k = 0; k < 12; k++) (*D)[k] = t_rand(&seed) - 0.5;
  }
  T_OK(cgrid_model_deform(m, *D, ndv < 12 ? ndv : 12));
  const double *F;
  T_OK(cgrid_grid_perturbation(g, &F));
  for (int j = 0; j < SJ; j++)
    for (int i = 0; i < SI; i++) fz[i + SI * j] = F[3 * (i + SI * (j + SJ * (SK - 1))) + 2];
  cgrid_model_destroy(&m);
}

/* The face equation solved densely: interior nodes of the SI x SJ face
 * satisfy sum_n w_cn (u_c - u_n) = 0, w from rule wr on the face nodes'
 * coordinates xf (1 for average), the perimeter of fz held; u gets the
 * result (Gaussian elimination with partial pivoting). */
static void dense_face_solve(cgrid_weight wr, const double *xf, const double *fz, double *u) {
  enum { NU = (SI - 2) * (SJ - 2) };
  static double A[NU][NU + 1];
  memset(A, 0, sizeof A);
  for (int j = 1; j < SJ - 1; j++)
    for (int i = 1; i < SI - 1; i++) {
      int r = (i - 1) + (SI - 2) * (j - 1), c = i + SI * j;
      const int nb[4] = {c - 1, c + 1, c - SI, c + SI};
      for (int d = 0; d < 4; d++) {
        double d2 = 0;
        for (int q = 0; q < 3; q++) d2 += pow(xf[3 * nb[d] + q] - xf[3 * c + q], 2);
        double w = wr == CGRID_WEIGHT_FD ? 1 / d2 : wr == CGRID_WEIGHT_IDW ? 1 / sqrt(d2) : 1;
        A[r][r] += w;
        int ni = nb[d] % SI, nj = nb[d] / SI;
        if (ni == 0 || ni == SI - 1 || nj == 0 || nj == SJ - 1)
          A[r][NU] += w * fz[nb[d]];
        else
          A[r][(ni - 1) + (SI - 2) * (nj - 1)] -= w;
      }
    }
  for (int k = 0; k < NU; k++) {
    int p = k;
    for (int r = k + 1; r < NU; r++)
      if (fabs(A[r][k]) > fabs(A[p][k])) p = r;
    for (int c = 0; c <= NU; c++) {
      double t = A[k][c];
      A[k][c] = A[p][c];
      A[p][c] = t;
    }
    for (int r = k + 1; r < NU; r++) {
      double f = A[r][k] / A[k][k];
      for (int c = k; c <= NU; c++) A[r][c] -= f * A[k][c];
    }
  }
  memcpy(u, fz, sizeof(double) * SI * SJ);
  for (int k = NU - 1; k >= 0; k--) {
    double v = A[k][NU];
    for (int c = k + 1; c < NU; c++) v -= A[k][c] * u[(c % (SI - 2) + 1) + SI * (c / (SI - 2) + 1)];
    u[(k % (SI - 2) + 1) + SI * (k / (SI - 2) + 1)] = v / A[k][k];
  }
}

static double max_abs_diff(const double *a, const double *b, size_t n, double *scale) {
  double d = 0, s = 0;
  for (size_t q = 0; q < n; q++) {
    d = fmax(d, fabs(a[q] - b[q]));
    s = fmax(s, fabs(b[q]));
  }
  if (scale) *scale = s;
  return d;
}

/* The weight rule on the stretched, curved face, each rule against the
 * dense solve, and (on an OpenCL context) against the reference path. */
static void stretched_rules(cgrid_context ctx) {
  static double x[3 * SI * SJ * SK];
  stretched_coords(x);
  const double *xf = x + 3 * SI * SJ * (SK - 1); /* kmax: k = SK-1 */
  const cgrid_weight rules[3] = {CGRID_WEIGHT_AVERAGE, CGRID_WEIGHT_FD, CGRID_WEIGHT_IDW};
  const char *names[3] = {"average", "fd", "idw"};
  double *D = NULL, fz[3][SI * SJ], uavg[SI * SJ], urule[SI * SJ];
  cgrid_context ref = NULL;
  if (!strcmp(cgrid_context_backend(ctx), "opencl")) T_OK(cgrid_context_create("ref", &ref));
  for (int w = 0; w < 3; w++) {
    stretched_face(ctx, rules[w], &D, fz[w]);
    double scale;
    dense_face_solve(CGRID_WEIGHT_AVERAGE, xf, fz[w], uavg);
    dense_face_solve(rules[w], xf, fz[w], urule);
    double e = max_abs_diff(fz[w], urule, SI * SJ, &scale);
    T_CHECK(scale > 1e-2 && e <= 1e-10 * scale,
            "%s: face field vs the dense solve of its rule: %.3e (scale %.3e, tolerance 1e-10)",
            names[w], e, scale);
    double dav = max_abs_diff(fz[w], uavg, SI * SJ, NULL);
    if (rules[w] != CGRID_WEIGHT_AVERAGE)
      T_CHECK(dav > 2e-2 * scale,
              "%s: face field within %.3e of the index-space solution (scale %.3e); the rule "
              "must tell (more than 2%%)",
              names[w], dav, scale);
    double per = 0, lo = INFINITY, hi = -INFINITY, out = 0;
    for (int q = 0; q < SI * SJ; q++) /* the perimeter is the rule's data, not its result */
      if (q % SI == 0 || q % SI == SI - 1 || q / SI == 0 || q / SI == SJ - 1) {
        per = fmax(per, fabs(fz[w][q] - fz[0][q]));
        lo = fmin(lo, fz[w][q]);
        hi = fmax(hi, fz[w][q]);
      }
    for (int q = 0; q < SI * SJ; q++) out = fmax(out, fmax(fz[w][q] - hi, lo - fz[w][q]));
    T_CHECK(per == 0, "%s: the face's perimeter differs from average's by %.3e", names[w], per);
    T_CHECK(out <= 1e-14, "%s: the face field leaves its perimeter's range by %.3e", names[w], out);
    if (ref) {
      double fr[SI * SJ];
      stretched_face(ref, rules[w], &D, fr);
      double dr = max_abs_diff(fz[w], fr, SI * SJ, NULL);
      T_CHECK(dr <= 1e-12 * scale,
              "%s: OpenCL vs ref face field %.3e (scale %.3e, tolerance 1e-12)", names[w], dr,
              scale);
    }
  }
  cgrid_context_destroy(&ref);
  free(D);
}

int main(void) {
  cgrid_context ctx = t_context();
  cgrid_model m;
  T_OK(cgrid_model_create(ctx, &m));
  int n[3] = {21, 11, 11};
  double lo[3] = {-0.25, -0.3, 0}, hi[3] = {1.25, 0.3, 3}, up[3] = {0, 1, 0};
  cgrid_grid g;
  T_OK(cgrid_grid_create_box(m, "w", 3, n, lo, hi, NULL, &g));
  const double s6[6] = {0, 0.2, 0.4, 0.6, 0.8, 1}, s2[2] = {0, 1};
  T_OK(cgrid_grid_set_axis_stations(g, 0, 6, s6));
  T_OK(cgrid_grid_set_axis_stations(g, 1, 6, s6));
  T_OK(cgrid_grid_set_axis_stations(g, 2, 2, s2));
  for (int f = 0; f < 6; f++) {
    if (f == CGRID_KMIN) continue;
    T_OK(cgrid_grid_set_face(g, (cgrid_face)f, CGRID_FACE_DESIGN));
    T_OK(cgrid_grid_set_direction(g, (cgrid_face)f, CGRID_DIR_VECTOR, up, NULL));
  }
  T_OK(cgrid_grid_set_face_smoothing(g, CGRID_KMAX, 1));
  double pt[3] = {0.5, 0, 1.5};
  cgrid_geometry geom;
  T_OK(cgrid_geometry_create(m, "p", 3, 1, pt, 3, &geom));
  T_OK(cgrid_model_associate(m, g, geom, 1));
  T_OK(cgrid_model_build(m));
  int ndv;
  T_OK(cgrid_model_num_dvs(m, &ndv));
  T_CHECK(ndv == 20, "smoothed tip: %d design variables, expected the 20 perimeter points", ndv);
  double *D = calloc(ndv, sizeof(double)), s[3];
  unsigned long long seed = 12;
  for (int k = 0; k < ndv; k++) D[k] = t_rand(&seed) - 0.5;
  T_OK(cgrid_model_deform(m, D, ndv));
  const double *F;
  T_OK(cgrid_grid_perturbation(g, &F));
  /* the edge j = 0 of the tip: linear in s_i through the points (s_i, 0, 1) */
  double es[6], ev[6];
  int ne = 0;
  for (int k = 0; k < ndv; k++) {
    cgrid_grid gk;
    T_OK(cgrid_model_dv_location(m, k, &gk, s));
    if (s[1] == 0 && s[2] == 1 && ne < 6) {
      es[ne] = s[0];
      ev[ne++] = D[k];
    }
  }
  T_CHECK(ne == 6, "the tip's j = 0 edge has %d design points, expected 6", ne);
  for (int a = 0; a < ne; a++) /* by station (numbering visits faces, not stations, in order) */
    for (int b = a + 1; b < ne; b++)
      if (es[b] < es[a]) {
        double t = es[a];
        es[a] = es[b];
        es[b] = t;
        t = ev[a];
        ev[a] = ev[b];
        ev[b] = t;
      }
  double eerr = 0;
  for (int i = 0; i < 21; i++) {
    double si = i / 20.0, want = 0;
    for (int q = 0; q + 1 < ne; q++)
      if (si >= es[q] - 1e-15 && si <= es[q + 1] + 1e-15)
        want = ev[q] + (ev[q + 1] - ev[q]) * (si - es[q]) / (es[q + 1] - es[q]);
    size_t node = i + 21 * (0 + 11 * 10);
    eerr = fmax(eerr, fabs(F[3 * node + 1] - want));
  }
  T_CHECK(eerr <= 1e-14, "tip edge is not the linear interpolation of its points (%.3e)", eerr);
  /* inside the tip: the 2-D discrete equation */
  double res = 0, scale = 0;
  for (int j = 1; j < 10; j++)
    for (int i = 1; i < 20; i++) {
      size_t c = i + 21 * (j + 11 * 10);
      double avg = 0.25 * (F[3 * (c - 1) + 1] + F[3 * (c + 1) + 1] + F[3 * (c - 21) + 1] +
                           F[3 * (c + 21) + 1]);
      res = fmax(res, fabs(F[3 * c + 1] - avg));
      scale = fmax(scale, fabs(F[3 * c + 1]));
    }
  T_CHECK(scale > 1e-3 && res <= 1e-9 * scale, "tip interior residual %.3e (scale %.3e)", res,
          scale);
  free(D);
  cgrid_model_destroy(&m);
  /* 2-D: refused */
  T_OK(cgrid_model_create(ctx, &m));
  int n2[2] = {5, 5};
  double l2[2] = {0, 0}, h2[2] = {1, 1};
  T_OK(cgrid_grid_create_box(m, "flat", 2, n2, l2, h2, NULL, &g));
  T_FAILS(cgrid_grid_set_face_smoothing(g, CGRID_JMAX, 1), CGRID_ERR_INVALID_ARG,
          "face smoothing needs a 3-D grid");
  cgrid_model_destroy(&m);
  stretched_rules(ctx);
  cgrid_context_destroy(&ctx);
  return t_finish("test_face_smoothing");
}
