/* Free-form deformation: PyGeM's own sphere test reproduced to 1e-10,
 * partition of unity for both bases, JVP/VJP against differences and each
 * other, lattice folding, and FFD beside a control grid in one model. */
#include <unistd.h>

#include "model_fixtures.h"

static cgrid_model sphere_model(cgrid_context ctx, cgrid_geometry *geom, cgrid_ffd *ffd, double *mu,
                                size_t nmu) {
  char path[600];
  cgrid_model m;
  T_OK(cgrid_model_create(ctx, &m));
  snprintf(path, sizeof path, "%s/meshpoints_sphere_orig.npy", CGRID_DATA_DIR);
  cgrid_mesh mesh;
  T_OK(cgrid_mesh_read(path, CGRID_FMT_NPY, 0, &mesh));
  const double *x;
  cgrid_mesh_coords(mesh, &x);
  T_OK(cgrid_geometry_create(m, "sphere", 3, 7200, x, 21600, geom));
  cgrid_mesh_destroy(&mesh);
  snprintf(path, sizeof path, "%s/parameters_test_ffd_sphere.prm", CGRID_DATA_DIR);
  T_OK(cgrid_ffd_read_prm(m, "ffd", path, ffd, mu, nmu));
  T_OK(cgrid_model_associate_ffd(m, *ffd, *geom));
  T_OK(cgrid_model_build(m));
  return m;
}

static void test_pygem(cgrid_context ctx) {
  cgrid_geometry geom;
  cgrid_ffd ffd;
  double mu[36];
  cgrid_model m = sphere_model(ctx, &geom, &ffd, mu, 36);
  int ndv;
  T_OK(cgrid_model_num_dvs(m, &ndv));
  T_CHECK(ndv == 36, "3x2x2 lattice: %d design variables, expected 36", ndv);
  const char *nm;
  T_OK(cgrid_model_dv_name(m, 8, &nm));
  T_CHECK(!strcmp(nm, "ffd.2.0.0.x") && mu[8] == 0.8 && mu[12 + 8] == -0.5 && mu[24 + 8] == -1.0,
          "prm displacement of control point (2,0,0) read as %s = (%g, %g, %g)", nm, mu[8],
          mu[20], mu[32]);
  T_OK(cgrid_model_deform(m, mu, 36));
  char path[600];
  snprintf(path, sizeof path, "%s/meshpoints_sphere_mod.npy", CGRID_DATA_DIR);
  cgrid_mesh want;
  T_OK(cgrid_mesh_read(path, CGRID_FMT_NPY, 0, &want));
  const double *xw, *xn, *x0;
  cgrid_mesh_coords(want, &xw);
  T_OK(cgrid_geometry_coords(geom, 1, &xn, NULL));
  T_OK(cgrid_geometry_coords(geom, 0, &x0, NULL));
  double err = 0, dmax = 0;
  size_t moved = 0;
  for (size_t i = 0; i < 7200; i++) {
    double d = 0;
    for (int c = 0; c < 3; c++) {
      err = fmax(err, fabs(xn[3 * i + c] - xw[3 * i + c]));
      d += pow(xn[3 * i + c] - x0[3 * i + c], 2);
    }
    moved += d > 0;
    dmax = fmax(dmax, sqrt(d));
  }
  T_CHECK(err <= 1e-10, "PyGeM sphere: max |cgrid - mod.npy| = %.3e > 1e-10", err);
  /* the data README's count; its "28.2 units" is the largest single
   * coordinate change (the vector length is 31.2) */
  double cmax = 0;
  for (size_t i = 0; i < 21600; i++) cmax = fmax(cmax, fabs(xn[i] - x0[i]));
  T_CHECK(moved == 3932 && fabs(cmax - 28.2) < 0.05, "PyGeM sphere: %zu points moved (3932), "
          "largest coordinate change %.3f (28.2)", moved, cmax);
  printf("PyGeM sphere: max |cgrid - mod.npy| = %.3e, %zu points moved, max %.4f\n", err, moved,
         dmax);
  /* folding: the prm's displacement does not fold; a huge one does */
  size_t nneg;
  double loc[3], mind;
  T_OK(cgrid_ffd_folding(ffd, mu, 36, &nneg, loc, &mind));
  T_CHECK(nneg == 0 && mind > 0, "prm lattice reported folded (%zu samples, min det %.3g)", nneg,
          mind);
  double big[36] = {0};
  big[8] = -3.0; /* control point (2,0,0) pulled far back past (0,0,0) */
  T_OK(cgrid_ffd_folding(ffd, big, 36, &nneg, loc, &mind));
  T_CHECK(nneg > 0 && mind < 0, "a folded lattice was not detected (min det %.3g)", mind);
  cgrid_mesh_destroy(&want);
  cgrid_model_destroy(&m);
}

/* Zero displacements: bit-identical; the same displacement at every
 * control point: a translation of every inside point; both bases. */
static void test_partition(cgrid_context ctx) {
  for (int basis = 0; basis < 2; basis++) {
    cgrid_model m;
    T_OK(cgrid_model_create(ctx, &m));
    enum { NP = 400 };
    double x[3 * NP];
    unsigned long long seed = 21;
    for (int i = 0; i < 3 * NP; i++) x[i] = 3.0 * t_rand(&seed) - 1.0;
    cgrid_geometry geom;
    T_OK(cgrid_geometry_create(m, "cloud", 3, NP, x, 3 * NP, &geom));
    int n[3] = {5, 4, 6};
    double o[3] = {-0.5, -0.2, 0.1}, L[3] = {2.0, 1.5, 1.2}, rot[3] = {20, -10, 35};
    cgrid_ffd f;
    T_OK(cgrid_ffd_create(m, "lat", n, o, L, rot, &f));
    if (basis) T_OK(cgrid_ffd_set_basis(f, CGRID_FFD_BSPLINE, 2));
    T_OK(cgrid_model_associate_ffd(m, f, geom));
    T_OK(cgrid_model_build(m));
    int ndv;
    T_OK(cgrid_model_num_dvs(m, &ndv));
    double *D = calloc(ndv, sizeof(double));
    T_OK(cgrid_model_deform(m, D, ndv));
    const double *xn;
    T_OK(cgrid_geometry_coords(geom, 1, &xn, NULL));
    T_CHECK(!memcmp(xn, x, sizeof x), "basis %d: zero displacements moved a point", basis);
    /* physical v = R diag(L) mu  =>  mu = diag(1/L) R^T v: use the box axes */
    double v[3] = {0.3, -0.7, 0.25}, a = 20 * M_PI / 180, b = -10 * M_PI / 180,
           c = 35 * M_PI / 180;
    double Rx[9] = {1, 0, 0, 0, cos(a), -sin(a), 0, sin(a), cos(a)},
           Ry[9] = {cos(b), 0, sin(b), 0, 1, 0, -sin(b), 0, cos(b)},
           Rz[9] = {cos(c), -sin(c), 0, sin(c), cos(c), 0, 0, 0, 1}, T1[9], R[9];
    for (int i = 0; i < 9; i++) T1[i] = R[i] = 0;
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++)
        for (int k = 0; k < 3; k++) T1[3 * i + j] += Rx[3 * i + k] * Ry[3 * k + j];
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++)
        for (int k = 0; k < 3; k++) R[3 * i + j] += T1[3 * i + k] * Rz[3 * k + j];
    int ncp = 120;
    for (int q = 0; q < ncp; q++)
      for (int cc = 0; cc < 3; cc++) {
        double s = 0;
        for (int r = 0; r < 3; r++) s += R[3 * r + cc] * v[r];
        D[cc * ncp + q] = s / L[cc];
      }
    T_OK(cgrid_model_deform(m, D, ndv));
    T_OK(cgrid_geometry_coords(geom, 1, &xn, NULL));
    double err = 0;
    int inside = 0, outside_moved = 0;
    for (int p = 0; p < NP; p++) {
      double d[3] = {x[3 * p] - o[0], x[3 * p + 1] - o[1], x[3 * p + 2] - o[2]}, u[3];
      int in = 1;
      for (int cc = 0; cc < 3; cc++) {
        u[cc] = (R[cc] * d[0] + R[3 + cc] * d[1] + R[6 + cc] * d[2]) / L[cc];
        in &= u[cc] >= 0 && u[cc] <= 1;
      }
      inside += in;
      for (int cc = 0; cc < 3; cc++) {
        double dx = xn[3 * p + cc] - x[3 * p + cc];
        if (in) err = fmax(err, fabs(dx - v[cc]));
        else outside_moved |= dx != 0;
      }
    }
    T_CHECK(inside > 20, "basis %d: only %d points inside the box", basis, inside);
    T_CHECK(err <= 1e-12, "basis %d: uniform displacement is not a translation (%.3e)", basis, err);
    T_CHECK(!outside_moved, "basis %d: a point outside the box moved", basis);

    /* JVP vs central differences, dot-product test, reproducible VJP */
    double *vv = calloc(ndv, sizeof(double)), *jtu = calloc(ndv, sizeof(double)),
           *jtu2 = calloc(ndv, sizeof(double)), jv[3 * NP], u[3 * NP], xp[3 * NP];
    for (int k = 0; k < ndv; k++) vv[k] = t_rand(&seed) - 0.5;
    for (int i = 0; i < 3 * NP; i++) u[i] = t_rand(&seed) - 0.5;
    T_OK(cgrid_model_jvp(m, geom, vv, ndv, jv, 3 * NP));
    const double *seeds[1] = {u};
    T_OK(cgrid_model_vjp(m, 1, &geom, seeds, jtu, ndv));
    T_OK(cgrid_model_vjp(m, 1, &geom, seeds, jtu2, ndv));
    T_CHECK(!memcmp(jtu, jtu2, ndv * sizeof(double)), "basis %d: VJP differs run to run", basis);
    double lhs = fx_dot(u, jv, 3 * NP), rhs = fx_dot(jtu, vv, ndv);
    T_CHECK(fabs(lhs - rhs) <= 1e-12 * fabs(lhs), "basis %d: dot-product test %.17g vs %.17g",
            basis, lhs, rhs);
    double h = 1e-4, efd = 0, sj = 0;
    for (int k = 0; k < ndv; k++) D[k] = h * vv[k];
    T_OK(cgrid_model_deform(m, D, ndv));
    T_OK(cgrid_geometry_coords(geom, 1, &xn, NULL));
    memcpy(xp, xn, sizeof xp);
    for (int k = 0; k < ndv; k++) D[k] = -h * vv[k];
    T_OK(cgrid_model_deform(m, D, ndv));
    T_OK(cgrid_geometry_coords(geom, 1, &xn, NULL));
    for (int i = 0; i < 3 * NP; i++) {
      efd = fmax(efd, fabs((xp[i] - xn[i]) / (2 * h) - jv[i]));
      sj = fmax(sj, fabs(jv[i]));
    }
    T_CHECK(efd <= 1e-8 * sj, "basis %d: JVP vs central difference %.3e (scale %.3e)", basis, efd,
            sj);
    free(vv);
    free(jtu);
    free(jtu2);
    free(D);
    cgrid_model_destroy(&m);
  }
}

/* Closed forms of the clamped uniform B-spline bases the per-axis degrees
 * select on n = p + 1 (Bernstein) and on n = 3, p = 1 (hat functions). */
static double bern(int p, int i, double t) {
  double c = 1;
  for (int k = 0; k < i; k++) c = c * (p - k) / (k + 1);
  return c * pow(t, i) * pow(1 - t, p - i);
}
static double hat3(int j, double t) { /* knots 0 0 .5 1 1 */
  return j == 0 ? fmax(0, 1 - 2 * t) : j == 2 ? fmax(0, 2 * t - 1) : 1 - fabs(2 * t - 1);
}

/* B-spline degrees per axis [3, 1, 2] on a 4x3x3 lattice, from the API and
 * from a case file: deformation, VJP and Jacobian against the closed
 * forms; a scalar degree clamped to n-1 per axis; bad degrees refused. */
static void test_degrees(cgrid_context ctx) {
  enum { NP = 300, NCP = 36, NDV = 3 * NCP };
  int n[3] = {4, 3, 3}, deg[3] = {3, 1, 2};
  double o[3] = {0.5, -1, 2}, L[3] = {2, 1, 0.5}, x[3 * NP], u[3 * NP], D[NDV], seed_u[3 * NP];
  unsigned long long seed = 5;
  for (int p = 0; p < NP; p++)
    for (int c = 0; c < 3; c++) {
      u[3 * p + c] = t_rand(&seed);
      x[3 * p + c] = o[c] + L[c] * u[3 * p + c];
    }
  for (int k = 0; k < NDV; k++) D[k] = 0.2 * (t_rand(&seed) - 0.5);
  for (int i = 0; i < 3 * NP; i++) seed_u[i] = t_rand(&seed) - 0.5;
  /* expected: dx_c = L_c sum_q B_q(u) D[c*ncp + q]; VJP_c,q = L_c sum_p B_q(u_p) s_pc */
  static double B[NP][NCP], want_x[3 * NP], want_g[NDV];
  memset(want_g, 0, sizeof want_g);
  for (int p = 0; p < NP; p++)
    for (int q = 0; q < NCP; q++) {
      const double *up = u + 3 * p;
      B[p][q] = bern(3, q / 9, up[0]) * hat3((q / 3) % 3, up[1]) * bern(2, q % 3, up[2]);
    }
  for (int p = 0; p < NP; p++)
    for (int c = 0; c < 3; c++) {
      double s = 0;
      for (int q = 0; q < NCP; q++) {
        s += B[p][q] * D[c * NCP + q];
        want_g[c * NCP + q] += L[c] * B[p][q] * seed_u[3 * p + c];
      }
      want_x[3 * p + c] = x[3 * p + c] + L[c] * s;
    }
  char path[300];
  snprintf(path, sizeof path, "/tmp/cgrid-deg-%d.npy", (int)getpid());
  T_OK(cgrid_write_npy(path, NP, 3, x));
  char ypath[300], text[1024];
  snprintf(ypath, sizeof ypath, "/tmp/cgrid-deg-%d.yaml", (int)getpid());
  snprintf(text, sizeof text,
           "geometries:\n  - {name: cloud, file: %s}\nffd:\n  - name: lat\n"
           "    control_points: [4, 3, 3]\n    origin: [0.5, -1, 2]\n    length: [2, 1, 0.5]\n"
           "    basis: bspline\n    degree: [3, 1, 2]\n",
           path);
  FILE *fy = fopen(ypath, "w");
  fputs(text, fy);
  fclose(fy);
  for (int from_case = 0; from_case < 2; from_case++) {
    cgrid_model m;
    cgrid_case cs = NULL;
    cgrid_geometry geom;
    if (from_case) {
      T_OK(cgrid_case_load(ypath, NULL, &cs));
      m = cgrid_case_model(cs);
      T_OK(cgrid_model_find_geometry(m, "cloud", &geom));
    } else {
      cgrid_ffd f;
      T_OK(cgrid_model_create(ctx, &m));
      T_OK(cgrid_geometry_create(m, "cloud", 3, NP, x, 3 * NP, &geom));
      T_OK(cgrid_ffd_create(m, "lat", n, o, L, NULL, &f));
      T_OK(cgrid_ffd_set_bspline_degrees(f, deg));
      T_OK(cgrid_model_associate_ffd(m, f, geom));
    }
    T_OK(cgrid_model_build(m));
    int ndv;
    T_OK(cgrid_model_num_dvs(m, &ndv));
    T_CHECK(ndv == NDV, "degrees [3,1,2]: %d design variables, expected %d", ndv, NDV);
    T_OK(cgrid_model_deform(m, D, NDV));
    const double *xn;
    T_OK(cgrid_geometry_coords(geom, 1, &xn, NULL));
    double ex = 0, eg = 0, ej = 0, sg = 0;
    for (int i = 0; i < 3 * NP; i++) ex = fmax(ex, fabs(xn[i] - want_x[i]));
    double g[NDV] = {0};
    const double *seeds[1] = {seed_u};
    T_OK(cgrid_model_vjp(m, 1, &geom, seeds, g, NDV));
    for (int k = 0; k < NDV; k++) {
      eg = fmax(eg, fabs(g[k] - want_g[k]));
      sg = fmax(sg, fabs(want_g[k]));
    }
    double *J = malloc(sizeof(double) * 3 * NP * NDV);
    T_OK(cgrid_model_jacobian(m, geom, J, (size_t)3 * NP * NDV));
    for (int p = 0; p < NP; p++)
      for (int c = 0; c < 3; c++)
        for (int k = 0; k < NDV; k++) {
          double w = k / NCP == c ? L[c] * B[p][k % NCP] : 0;
          ej = fmax(ej, fabs(J[(3 * p + c) * NDV + k] - w));
        }
    free(J);
    T_CHECK(ex <= 1e-14, "degrees [3,1,2]%s: deformation off the closed form by %.3e > 1e-14",
            from_case ? " (case file)" : "", ex);
    T_CHECK(eg <= 1e-13 * sg, "degrees [3,1,2]%s: VJP off by %.3e > 1e-13 x %.3g",
            from_case ? " (case file)" : "", eg, sg);
    T_CHECK(ej <= 1e-14, "degrees [3,1,2]%s: Jacobian off by %.3e > 1e-14",
            from_case ? " (case file)" : "", ej);
    if (cs)
      cgrid_case_destroy(&cs);
    else
      cgrid_model_destroy(&m);
  }
  /* a degree without the B-spline basis is a mistake, not silently dropped */
  snprintf(text, sizeof text,
           "geometries:\n  - {name: cloud, file: %s}\nffd:\n  - name: lat\n"
           "    control_points: [4, 3, 3]\n    origin: [0.5, -1, 2]\n    length: [2, 1, 0.5]\n"
           "    degree: 2\n",
           path);
  fy = fopen(ypath, "w");
  fputs(text, fy);
  fclose(fy);
  cgrid_case bad_case = NULL;
  T_FAILS(cgrid_case_load(ypath, NULL, &bad_case), CGRID_ERR_PARSE,
          ":8: ffd[0].degree: a degree needs 'basis: bspline'");
  remove(ypath);
  remove(path);

  /* scalar degree 2 on 3x2x2: clamped to [2,1,1], i.e. Bernstein on every axis */
  int n2[3] = {3, 2, 2};
  double xb[2][3 * NP], D2[36];
  for (int k = 0; k < 36; k++) D2[k] = 0.2 * (t_rand(&seed) - 0.5);
  for (int basis = 0; basis < 2; basis++) {
    cgrid_model m;
    cgrid_geometry geom;
    cgrid_ffd f;
    T_OK(cgrid_model_create(ctx, &m));
    T_OK(cgrid_geometry_create(m, "cloud", 3, NP, x, 3 * NP, &geom));
    T_OK(cgrid_ffd_create(m, "lat", n2, o, L, NULL, &f));
    if (basis) T_OK(cgrid_ffd_set_basis(f, CGRID_FFD_BSPLINE, 2));
    T_OK(cgrid_model_associate_ffd(m, f, geom));
    T_OK(cgrid_model_build(m));
    T_OK(cgrid_model_deform(m, D2, 36));
    const double *xn;
    T_OK(cgrid_geometry_coords(geom, 1, &xn, NULL));
    memcpy(xb[basis], xn, sizeof xb[basis]);
    cgrid_model_destroy(&m);
  }
  double eb = 0;
  for (int i = 0; i < 3 * NP; i++) eb = fmax(eb, fabs(xb[0][i] - xb[1][i]));
  T_CHECK(eb <= 1e-14, "B-spline degree 2 clamped on 3x2x2 vs Bernstein: %.3e > 1e-14", eb);

  cgrid_model m;
  cgrid_ffd f;
  T_OK(cgrid_model_create(ctx, &m));
  T_OK(cgrid_ffd_create(m, "lat", n2, o, L, NULL, &f));
  T_FAILS(cgrid_ffd_set_basis(f, CGRID_FFD_BSPLINE, 0), CGRID_ERR_INVALID_ARG,
          "B-spline degree 0 must be >= 1");
  int bad[3] = {2, 2, 1};
  T_FAILS(cgrid_ffd_set_bspline_degrees(f, bad), CGRID_ERR_INVALID_ARG,
          "degree 2 on axis 1 must be 1..1");
  cgrid_model_destroy(&m);
}

static void test_bad_input(cgrid_context ctx) {
  cgrid_model m;
  T_OK(cgrid_model_create(ctx, &m));
  int n[3] = {3, 1, 2};
  double o[3] = {0, 0, 0}, L[3] = {1, 1, 1};
  cgrid_ffd f;
  T_FAILS(cgrid_ffd_create(m, "bad", n, o, L, NULL, &f), CGRID_ERR_INVALID_ARG,
          "1 control points on axis 1");
  n[1] = 2;
  T_OK(cgrid_ffd_create(m, "ok", n, o, L, NULL, &f));
  T_OK(cgrid_ffd_set_basis(f, CGRID_FFD_BSPLINE, 2)); /* clamped to 1 on the 2-point axes */
  char p[300];
  snprintf(p, sizeof p, "/tmp/cgrid-bad-%d.prm", (int)getpid());
  FILE *fp = fopen(p, "w");
  fprintf(fp, "[Box info]\nn control points x: 2\nn control points y: 2\nn control points z: 2\n"
              "[Parameters weights]\nparameter x: 0 0 0 0.5\n  5 0 0 1.0\n");
  fclose(fp);
  T_FAILS(cgrid_ffd_read_prm(m, "p", p, &f, NULL, 0), CGRID_ERR_PARSE, ":7: 'parameter x' rows");
  remove(p);
  cgrid_model_destroy(&m);
}

int main(void) {
  cgrid_context ctx = t_context();
  test_pygem(ctx);
  test_partition(ctx);
  test_degrees(ctx);
  test_bad_input(ctx);
  cgrid_context_destroy(&ctx);
  return t_finish("test_ffd");
}
