/* The control-grid model end to end (docs/numerics.md sections 2, 3, 5, 6) on the
 * backend chosen by $CGRID_DEVICE. */
#include "model_fixtures.h"

static cgrid_solve_opts tight(void) {
  cgrid_solve_opts o;
  cgrid_solve_opts_default(&o);
  o.rtol = 1e-13;
  return o;
}

/* A uniform design vector with one common direction on every face of a
 * closed grid moves every inside point by exactly that vector; points
 * outside every grid do not move at all. */
static void test_uniform_translation(cgrid_context ctx) {
  for (int dim = 2; dim <= 3; dim++) {
    cgrid_model m;
    T_OK(cgrid_model_create(ctx, &m));
    int n[3] = {9, 7, 5};
    double lo[3] = {0, 0, 0}, hi[3] = {1, 0.5, 0.4}, v[3] = {3, 4, dim == 3 ? 12 : 0};
    double len = dim == 3 ? 13.0 : 5.0;
    cgrid_grid g;
    T_OK(cgrid_grid_create_box(m, "box", dim, n, lo, hi, NULL, &g));
    const double st[3] = {0, 0.5, 1};
    for (int f = 0; f < 2 * dim; f++) {
      T_OK(cgrid_grid_set_face(g, (cgrid_face)f, CGRID_FACE_DESIGN));
      T_OK(cgrid_grid_set_direction(g, (cgrid_face)f, CGRID_DIR_VECTOR, v, NULL));
      if (dim == 2) T_OK(cgrid_grid_set_face_stations(g, (cgrid_face)f, 3, st));
    }
    for (int a = 0; a < dim && dim == 3; a++) T_OK(cgrid_grid_set_axis_stations(g, a, 3, st));
    const size_t np = 60;
    double x[180];
    unsigned long long seed = 11;
    for (size_t p = 0; p < np; p++)
      for (int c = 0; c < dim; c++) /* the last 10 points lie outside */
        x[p * dim + c] = p < 50 ? lo[c] + (hi[c] - lo[c]) * t_rand(&seed) : 2.0 + t_rand(&seed);
    cgrid_geometry geom;
    T_OK(cgrid_geometry_create(m, "pts", dim, np, x, np * dim, &geom));
    T_OK(cgrid_model_associate(m, g, geom, 1));
    cgrid_solve_opts o = tight();
    T_OK(cgrid_model_set_solve_opts(m, &o));
    T_OK(cgrid_model_build(m));
    int ndv;
    T_OK(cgrid_model_num_dvs(m, &ndv));
    double *D = calloc(ndv, sizeof(double));
    for (int k = 0; k < ndv; k++) D[k] = len;
    T_OK(cgrid_model_deform(m, D, ndv));
    const double *xn;
    T_OK(cgrid_geometry_coords(geom, 1, &xn, NULL));
    double err = 0;
    int moved_outside = 0;
    for (size_t p = 0; p < np; p++)
      for (int c = 0; c < dim; c++) {
        if (p < 50) err = fmax(err, fabs(xn[p * dim + c] - x[p * dim + c] - v[c]));
        else moved_outside |= xn[p * dim + c] != x[p * dim + c];
      }
    T_CHECK(err <= 1e-11, "%d-D: uniform design vector: error %.3e > 1e-11", dim, err);
    T_CHECK(!moved_outside, "%d-D: a point outside every grid moved", dim);
    cgrid_location_report r;
    T_OK(cgrid_model_location_report(m, g, geom, &r));
    T_CHECK(r.inside + r.on_face == 50 && r.outside == 10, "%d-D: located %zu+%zu, outside %zu",
            dim, r.inside, r.on_face, r.outside);
    free(D);
    cgrid_model_destroy(&m);
  }
}

/* Linearity, table columns = unit deformations = JVPs, dot-product test,
 * JVP against central differences, VJP reproducible. */
static void test_linear_products(cgrid_context ctx) {
  cgrid_grid g;
  cgrid_geometry geom;
  cgrid_model m = fx_airfoil(ctx, 8, &g, &geom);
  T_OK(cgrid_model_build(m));
  int ndv;
  T_OK(cgrid_model_num_dvs(m, &ndv));
  T_CHECK(ndv == 16, "airfoil model has %d design variables, expected 16", ndv);
  const char *nm;
  T_OK(cgrid_model_dv_name(m, 0, &nm));
  T_CHECK(!strcmp(nm, "box.jmin.0"), "first DV is named '%s', expected box.jmin.0", nm);
  T_OK(cgrid_model_dv_name(m, 15, &nm));
  T_CHECK(!strcmp(nm, "box.jmax.7"), "last DV is named '%s', expected box.jmax.7", nm);
  const size_t np = 201, nv = 402;
  const double *x0, *xn;
  T_OK(cgrid_geometry_coords(geom, 0, &x0, NULL));
  double D1[16], D2[16], Dc[16], d1[402], d2[402], dc[402], a = 0.7, b = -1.9;
  unsigned long long seed = 5;
  for (int k = 0; k < 16; k++) {
    D1[k] = 0.05 * (t_rand(&seed) - 0.5);
    D2[k] = 0.05 * (t_rand(&seed) - 0.5);
    Dc[k] = a * D1[k] + b * D2[k];
  }
  double *outs[3] = {d1, d2, dc}, *Ds[3] = {D1, D2, Dc};
  for (int r = 0; r < 3; r++) {
    T_OK(cgrid_model_deform(m, Ds[r], 16));
    T_OK(cgrid_geometry_coords(geom, 1, &xn, NULL));
    for (size_t i = 0; i < nv; i++) outs[r][i] = xn[i] - x0[i];
  }
  double lin = 0, scale = 0;
  for (size_t i = 0; i < nv; i++) {
    lin = fmax(lin, fabs(dc[i] - (a * d1[i] + b * d2[i])));
    scale = fmax(scale, fabs(dc[i]));
  }
  T_CHECK(scale > 1e-4, "deformation is too small to test (%.3e)", scale);
  T_CHECK(lin <= 1e-12 * scale, "linearity error %.3e > 1e-12 x %.3e", lin, scale);

  /* table column k == deformation for e_k == JVP(e_k), on the host */
  const double *T;
  size_t nn;
  int ncol;
  T_OK(cgrid_grid_table(g, &T, &nn, &ncol));
  int64_t cell[201];
  double xi[402], jv[402], col[402];
  T_OK(cgrid_grid_locate(g, np, x0, cell, xi));
  for (int k = 0; k < 16; k += 5) {
    double e[16] = {0};
    e[k] = 1;
    T_OK(cgrid_model_deform(m, e, 16));
    T_OK(cgrid_geometry_coords(geom, 1, &xn, NULL));
    T_OK(cgrid_model_jvp(m, geom, e, 16, jv, nv));
    double dcol = 0, djv = 0;
    for (size_t p = 0; p < np; p++) {
      col[2 * p] = col[2 * p + 1] = 0;
      if (cell[p] < 0) continue;
      int ci = cell[p] % 20, cj = cell[p] / 20;
      double w[4] = {(1 - xi[2 * p]) * (1 - xi[2 * p + 1]), xi[2 * p] * (1 - xi[2 * p + 1]),
                     (1 - xi[2 * p]) * xi[2 * p + 1], xi[2 * p] * xi[2 * p + 1]};
      for (int q = 0; q < 4; q++) {
        size_t node = (ci + (q & 1)) + 21 * (cj + (q >> 1));
        for (int c = 0; c < 2; c++) col[2 * p + c] += w[q] * T[(node * ncol + k) * 2 + c];
      }
    }
    for (size_t i = 0; i < nv; i++) {
      dcol = fmax(dcol, fabs((xn[i] - x0[i]) - col[i]));
      djv = fmax(djv, fabs(jv[i] - col[i]));
    }
    T_CHECK(dcol <= 1e-14, "DV %d: deformation for e_k vs table column: %.3e", k, dcol);
    T_CHECK(djv <= 1e-15, "DV %d: JVP(e_k) vs table column: %.3e", k, djv);
  }

  /* dot-product test and central differences */
  double u[402], jtu[16], jtu2[16], v[16], Jv[402];
  for (size_t i = 0; i < nv; i++) u[i] = t_rand(&seed) - 0.5;
  for (int k = 0; k < 16; k++) v[k] = t_rand(&seed) - 0.5;
  const double *useed[1] = {u};
  cgrid_geometry gs[1] = {geom};
  T_OK(cgrid_model_vjp(m, 1, gs, useed, jtu, 16));
  T_OK(cgrid_model_vjp(m, 1, gs, useed, jtu2, 16));
  T_CHECK(!memcmp(jtu, jtu2, sizeof jtu), "VJP differs between two runs");
  T_OK(cgrid_model_jvp(m, geom, v, 16, Jv, nv));
  double lhs = fx_dot(u, Jv, nv), rhs = fx_dot(jtu, v, 16);
  T_CHECK(fabs(lhs - rhs) <= 1e-12 * fmax(fabs(lhs), 1e-300),
          "dot-product test: <u,Jv> %.17g vs <J^T u,v> %.17g", lhs, rhs);
  double h = 1e-3, Dp[16], Dm[16], fd[402], xp[402];
  for (int k = 0; k < 16; k++) {
    Dp[k] = D1[k] + h * v[k];
    Dm[k] = D1[k] - h * v[k];
  }
  T_OK(cgrid_model_deform(m, Dp, 16));
  T_OK(cgrid_geometry_coords(geom, 1, &xn, NULL));
  memcpy(xp, xn, sizeof xp);
  T_OK(cgrid_model_deform(m, Dm, 16));
  T_OK(cgrid_geometry_coords(geom, 1, &xn, NULL));
  double efd = 0, sj = 0;
  for (size_t i = 0; i < nv; i++) {
    fd[i] = (xp[i] - xn[i]) / (2 * h);
    efd = fmax(efd, fabs(fd[i] - Jv[i]));
    sj = fmax(sj, fabs(Jv[i]));
  }
  T_CHECK(efd <= 1e-8 * sj, "JVP vs central difference: %.3e (scale %.3e)", efd, sj);
  T_FAILS(cgrid_model_deform(m, D1, 15), CGRID_ERR_INVALID_ARG, "has 15 values");
  D1[3] = NAN;
  T_FAILS(cgrid_model_deform(m, D1, 16), CGRID_ERR_NOT_FINITE, "design variable 3 (box.jmin.3)");
  cgrid_model_destroy(&m);
}

/* Located points map back to themselves: strongly twisted 3-D grid and a
 * curvilinear periodic O-grid. */
static void test_location_roundtrip(cgrid_context ctx) {
  cgrid_model m;
  T_OK(cgrid_model_create(ctx, &m));
  int n2[2] = {7, 6};
  double base[84];
  for (int j = 0; j < 6; j++)
    for (int i = 0; i < 7; i++) {
      base[2 * (i + 7 * j)] = i * 0.2 + 0.05 * j * j;
      base[2 * (i + 7 * j) + 1] = j * 0.15 + 0.03 * sin(2.0 * i);
    }
  double sweep[3] = {0.3, -0.2, 1.5}, center[2] = {0.6, 0.4};
  cgrid_grid tw, og;
  T_OK(cgrid_grid_create_extrude(m, "twisted", n2, base, 84, 6, sweep, 75.0, center, &tw));
  const int ni = 32, nj = 6;
  double ring[2 * 32 * 6];
  for (int j = 0; j < nj; j++)
    for (int i = 0; i < ni; i++) {
      double th = 2 * M_PI * i / ni, r = 1.0 + 0.2 * j + 0.05 * cos(3 * th);
      ring[2 * (i + ni * j)] = r * cos(th) * 1.3;
      ring[2 * (i + ni * j) + 1] = r * sin(th);
    }
  int no[2] = {ni, nj};
  T_OK(cgrid_grid_create_coords(m, "ogrid", 2, no, ring, sizeof ring / sizeof ring[0], &og));
  T_OK(cgrid_grid_set_periodic(og, 0));
  cgrid_grid grids[2] = {tw, og};
  unsigned long long seed = 99;
  for (int q = 0; q < 2; q++) {
    cgrid_grid_info info;
    T_OK(cgrid_grid_get_info(grids[q], &info));
    int dim = info.dim, nc[3];
    size_t ncell = 1;
    for (int a = 0; a < 3; a++) {
      nc[a] = a < dim ? (info.periodic[a] ? info.n[a] : info.n[a] - 1) : 1;
      ncell *= nc[a];
    }
    enum { NP = 2000 };
    static int64_t cell[NP], cell2[NP];
    static double xi[3 * NP], x[3 * NP], xi2[3 * NP], x2[3 * NP];
    for (int p = 0; p < NP; p++) {
      cell[p] = (int64_t)(t_rand(&seed) * ncell);
      for (int a = 0; a < dim; a++) xi[p * dim + a] = t_rand(&seed);
    }
    T_OK(cgrid_grid_map(grids[q], NP, cell, xi, x));
    T_OK(cgrid_grid_locate(grids[q], NP, x, cell2, xi2));
    int missing = 0;
    for (int p = 0; p < NP; p++) missing += cell2[p] < 0;
    T_CHECK(missing == 0, "grid %d: %d of %d interior points not located", q, missing, NP);
    T_OK(cgrid_grid_map(grids[q], NP, cell2, xi2, x2));
    double err = 0;
    for (int i = 0; i < NP * dim; i++) err = fmax(err, fabs(x2[i] - x[i]));
    T_CHECK(err <= 1e-12, "grid %d: located point maps back with error %.3e > 1e-12", q, err);
    /* the bins are coarser for fewer points; the answer must not change:
     * 16 of the points and 16 grid nodes (ties between cells: the lowest
     * cell wins) located one at a time against all at once */
    static double xn[3 * 32];
    int64_t c1;
    double t1[3];
    memcpy(xn, x, 16 * dim * sizeof(double));
    for (int p = 0; p < 16; p++) { /* nodes: corner 0 of cells spread over the grid */
      int64_t cc = (int64_t)(p * (ncell / 16));
      double z[3] = {0, 0, 0};
      T_OK(cgrid_grid_map(grids[q], 1, &cc, z, xn + (16 + p) * dim));
    }
    T_OK(cgrid_grid_locate(grids[q], 32, xn, cell2, xi2));
    int differ = 0;
    for (int p = 0; p < 32; p++) {
      T_OK(cgrid_grid_locate(grids[q], 1, xn + p * dim, &c1, t1));
      differ += c1 != cell2[p] || memcmp(t1, xi2 + p * dim, dim * sizeof(double)) != 0;
    }
    T_CHECK(differ == 0, "grid %d: %d of 32 points located differently alone than together", q,
            differ);
  }
  cgrid_model_destroy(&m);
}

/* Boundary data: linear (2-D) and bilinear (3-D) functions of the station
 * parameters are reproduced exactly on face nodes; the shared-node rule. */
static void test_boundary_assembly(cgrid_context ctx) {
  cgrid_model m;
  T_OK(cgrid_model_create(ctx, &m));
  int n[2] = {11, 6};
  double lo[2] = {0, 0}, hi[2] = {2, 1}, up[3] = {0, 1, 0}, right[3] = {1, 0, 0};
  cgrid_grid g;
  T_OK(cgrid_grid_create_box(m, "g", 2, n, lo, hi, NULL, &g));
  const double sj[4] = {0, 0.3, 0.55, 1}, sc[2] = {0, 1};
  T_OK(cgrid_grid_set_face(g, CGRID_JMIN, CGRID_FACE_DESIGN));
  T_OK(cgrid_grid_set_face_stations(g, CGRID_JMIN, 4, sj));
  T_OK(cgrid_grid_set_direction(g, CGRID_JMIN, CGRID_DIR_VECTOR, up, NULL));
  T_OK(cgrid_grid_set_face(g, CGRID_IMIN, CGRID_FACE_DESIGN));
  T_OK(cgrid_grid_set_face_stations(g, CGRID_IMIN, 2, sc));
  T_OK(cgrid_grid_set_direction(g, CGRID_IMIN, CGRID_DIR_VECTOR, right, NULL));
  double pts[4] = {0.5, 0.5, 1.5, 0.25};
  cgrid_geometry geom;
  T_OK(cgrid_geometry_create(m, "p", 2, 2, pts, 4, &geom));
  T_OK(cgrid_model_associate(m, g, geom, 1));
  T_OK(cgrid_model_build(m));
  int ndv;
  T_OK(cgrid_model_num_dvs(m, &ndv));
  /* imin: (0,0); (0,1) lies on the fixed jmax face. jmin: (0,0) shared,
   * 0.3, 0.55; (1,0) lies on the fixed imax face. */
  T_CHECK(ndv == 3, "expected 3 design variables, got %d", ndv);
  const char *want[3] = {"g.imin.0", "g.jmin.1", "g.jmin.2"};
  for (int k = 0; k < ndv && k < 3; k++) {
    const char *nm;
    T_OK(cgrid_model_dv_name(m, k, &nm));
    T_CHECK(!strcmp(nm, want[k]), "DV %d is '%s', expected '%s'", k, nm, want[k]);
  }
  /* linear in s along jmin: f(s) = 0.4 - 0.4 s vanishes at the fixed end */
  double D[3] = {0.4, 0.4 - 0.4 * 0.3, 0.4 - 0.4 * 0.55};
  T_OK(cgrid_model_deform(m, D, 3));
  const double *f;
  T_OK(cgrid_grid_perturbation(g, &f));
  double err = 0;
  for (int i = 1; i < 10; i++) {
    double s = i / 10.0;
    err = fmax(err, fabs(f[2 * i + 1] - (0.4 - 0.4 * s)));
    err = fmax(err, fabs(f[2 * i]));
  }
  T_CHECK(err <= 1e-15, "jmin face: linear station data not reproduced (%.3e)", err);
  /* corner (0,0): mean of imin (1,0)*0.4 and jmin (0,1)*0.4 */
  T_CHECK(fabs(f[0] - 0.2) <= 1e-15 && fabs(f[1] - 0.2) <= 1e-15,
          "shared corner is (%.17g, %.17g), expected (0.2, 0.2)", f[0], f[1]);
  T_CHECK(f[2 * 10] == 0 && f[2 * 10 + 1] == 0, "corner on the fixed imax face is not zero");
  cgrid_model_destroy(&m);

  /* 3-D: bilinear data on jmin; an edge shared by imin and jmin */
  T_OK(cgrid_model_create(ctx, &m));
  int n3[3] = {9, 6, 7};
  double lo3[3] = {0, 0, 0}, hi3[3] = {1, 1, 1};
  T_OK(cgrid_grid_create_box(m, "w", 3, n3, lo3, hi3, NULL, &g));
  const double si[3] = {0, 0.4, 1}, sk[3] = {0, 0.5, 1};
  T_OK(cgrid_grid_set_axis_stations(g, 0, 3, si));
  T_OK(cgrid_grid_set_axis_stations(g, 1, 2, sc));
  T_OK(cgrid_grid_set_axis_stations(g, 2, 3, sk));
  T_OK(cgrid_grid_set_face(g, CGRID_JMIN, CGRID_FACE_DESIGN));
  T_OK(cgrid_grid_set_face(g, CGRID_IMIN, CGRID_FACE_DESIGN));
  T_OK(cgrid_grid_set_direction(g, CGRID_JMIN, CGRID_DIR_VECTOR, up, NULL));
  T_OK(cgrid_grid_set_direction(g, CGRID_IMIN, CGRID_DIR_VECTOR, right, NULL));
  double p3[3] = {0.5, 0.5, 0.5};
  T_OK(cgrid_geometry_create(m, "p", 3, 1, p3, 3, &geom));
  T_OK(cgrid_model_associate(m, g, geom, 1));
  T_OK(cgrid_model_build(m));
  T_OK(cgrid_model_num_dvs(m, &ndv));
  /* imin: (0, s_j in {0,1}, s_k = 0.5): (0,1,.5) lies on fixed jmax -> 1 DV;
   * jmin: (s_i in {0,.4}, 0, .5) -> (0,0,.5) shared + (.4,0,.5) -> 2 DVs */
  T_CHECK(ndv == 2, "3-D: expected 2 design variables, got %d", ndv);
  double D3[2] = {0, 0};
  int kshared, kmid;
  T_OK(cgrid_model_find_dv(m, "w.imin.0.1", &kshared));
  T_OK(cgrid_model_find_dv(m, "w.jmin.1.1", &kmid));
  D3[kshared] = 1.0;
  D3[kmid] = 1.6;
  T_OK(cgrid_model_deform(m, D3, 2));
  T_OK(cgrid_grid_perturbation(g, &f));
  /* along jmin at k = 3 (s_k = 0.5): magnitude linear in s_i between
   * stations (0 -> 1.0, 0.4 -> 1.6, 1 -> 0 (fixed imax)) */
  err = 0;
  for (int i = 1; i < 8; i++) {
    double s = i / 8.0, mag = s <= 0.4 ? 1.0 + 1.5 * s : 1.6 * (1 - s) / 0.6;
    size_t node = i + 9 * (0 + 6 * 3);
    err = fmax(err, fabs(f[3 * node + 1] - mag));
  }
  T_CHECK(err <= 1e-14, "3-D jmin face: bilinear data not reproduced (%.3e)", err);
  /* edge (0,0,k): mean of imin (1,0,0) and jmin (0,1,0) magnitudes; at
   * k=3 both faces give 1.0, at k=1 (s_k = 1/6) both give 1/3 */
  size_t e3 = 9 * 6 * 3, e1 = 9 * 6 * 1;
  T_CHECK(fabs(f[3 * e3] - 0.5) <= 1e-15 && fabs(f[3 * e3 + 1] - 0.5) <= 1e-15,
          "edge node k=3 is (%.17g, %.17g), expected (0.5, 0.5)", f[3 * e3], f[3 * e3 + 1]);
  T_CHECK(fabs(f[3 * e1] - 1.0 / 6) <= 1e-15 && fabs(f[3 * e1 + 1] - 1.0 / 6) <= 1e-15,
          "edge node k=1 is (%.17g, %.17g), expected (1/6, 1/6)", f[3 * e1], f[3 * e1 + 1]);
  cgrid_model_destroy(&m);
}

/* Directions: outward normal and tangent of a bent grid face, normal of
 * the nearest geometry point; ties on shared cell faces. */
static void test_directions_and_ties(cgrid_context ctx) {
  cgrid_model m;
  T_OK(cgrid_model_create(ctx, &m));
  const int ni = 7, nj = 5;
  double x[2 * 7 * 5];
  for (int j = 0; j < nj; j++)
    for (int i = 0; i < ni; i++) { /* a sheared box: jmax slopes at 45 degrees */
      x[2 * (i + ni * j)] = i * 0.5;
      x[2 * (i + ni * j) + 1] = j * 0.5 + (j == nj - 1 ? 0.5 * i : 0.1 * i * j / (nj - 1) * 5);
    }
  int n[2] = {ni, nj};
  cgrid_grid g;
  T_OK(cgrid_grid_create_coords(m, "sheared", 2, n, x, sizeof x / sizeof x[0], &g));
  T_OK(cgrid_grid_set_face(g, CGRID_JMAX, CGRID_FACE_DESIGN));
  const double mid[1] = {0.5};
  T_OK(cgrid_grid_set_face_stations(g, CGRID_JMAX, 1, mid));
  T_OK(cgrid_grid_set_direction(g, CGRID_JMAX, CGRID_DIR_NORMAL, NULL, NULL));
  T_OK(cgrid_grid_set_face(g, CGRID_JMIN, CGRID_FACE_DESIGN));
  T_OK(cgrid_grid_set_face_stations(g, CGRID_JMIN, 1, mid));
  T_OK(cgrid_grid_set_direction(g, CGRID_JMIN, CGRID_DIR_TANGENT_A, NULL, NULL));
  /* two points: one on the face shared by cells 1 and 2 (x = 1.0), one
   * on the node shared by cells 0, 1, 6, 7 */
  double pts[4] = {1.0, 0.3, 0.5, 0.5 + 0.1 * 1 * 1 / 4.0 * 5};
  cgrid_geometry geom;
  T_OK(cgrid_geometry_create(m, "p", 2, 2, pts, 4, &geom));
  T_OK(cgrid_model_associate(m, g, geom, 1));
  T_OK(cgrid_model_build(m));
  int64_t cell[2];
  double xi[4];
  T_OK(cgrid_grid_locate(g, 2, pts, cell, xi));
  T_CHECK(cell[0] == 1 && fabs(xi[0] - 1.0) < 1e-12, "tie on a shared face: cell %lld xi %.17g",
          (long long)cell[0], xi[0]);
  T_CHECK(cell[1] == 0, "tie on a shared node: cell %lld, expected 0", (long long)cell[1]);
  double D[2] = {1.0, 1.0};
  T_OK(cgrid_model_deform(m, D, 2));
  const double *f;
  T_OK(cgrid_grid_perturbation(g, &f));
  size_t top = 3 + (size_t)ni * (nj - 1), bot = 3;
  double r2 = sqrt(0.5);
  T_CHECK(fabs(f[2 * top] + r2) < 1e-14 && fabs(f[2 * top + 1] - r2) < 1e-14,
          "outward normal of the 45-degree face is (%.17g, %.17g), expected (-0.7071, 0.7071)",
          f[2 * top], f[2 * top + 1]);
  T_CHECK(fabs(f[2 * bot] - 1.0) < 1e-14 && fabs(f[2 * bot + 1]) < 1e-14,
          "tangent_a of jmin is (%.17g, %.17g), expected (1, 0)", f[2 * bot], f[2 * bot + 1]);
  cgrid_model_destroy(&m);

  /* geometry_normal: a circle inside a box; jmax's direction at each node
   * is the outward normal of the nearest circle point */
  T_OK(cgrid_model_create(ctx, &m));
  enum { NC = 721 };
  double circ[2 * NC];
  for (int p = 0; p < NC; p++) {
    double th = 2 * M_PI * p / (NC - 1);
    circ[2 * p] = 0.3 * cos(th);
    circ[2 * p + 1] = 0.3 * sin(th);
  }
  circ[2 * (NC - 1)] = circ[0]; /* exactly closed */
  circ[2 * (NC - 1) + 1] = circ[1];
  T_OK(cgrid_geometry_create(m, "circle", 2, NC, circ, 2 * NC, &geom));
  int nb[2] = {9, 9};
  double lo[2] = {-1, -1}, hi[2] = {1, 1};
  T_OK(cgrid_grid_create_box(m, "box", 2, nb, lo, hi, NULL, &g));
  T_OK(cgrid_grid_set_face(g, CGRID_JMAX, CGRID_FACE_DESIGN));
  T_OK(cgrid_grid_set_face_stations(g, CGRID_JMAX, 1, mid));
  T_OK(cgrid_grid_set_direction(g, CGRID_JMAX, CGRID_DIR_GEOMETRY_NORMAL, NULL, "circle"));
  T_OK(cgrid_model_associate(m, g, geom, 1));
  T_OK(cgrid_model_build(m));
  T_OK(cgrid_model_deform(m, D, 1));
  T_OK(cgrid_grid_perturbation(g, &f));
  double worst = 0;
  for (int i = 1; i < 8; i++) { /* node (i, 8): direction of the radius to it */
    size_t node = i + 9 * 8;
    double px = -1 + 0.25 * i, py = 1, r = hypot(px, py), mag = hypot(f[2 * node], f[2 * node + 1]);
    double cosang = (f[2 * node] * px + f[2 * node + 1] * py) / (r * mag);
    worst = fmax(worst, 1 - cosang);
  }
  T_CHECK(worst < 1e-4, "geometry_normal is off the circle's outward radius: 1-cos = %.3e", worst);
  cgrid_model_destroy(&m);
}

/* Linking: a linked variable equals the sum of the unlinked columns with
 * its scale factors; one variable shared by two grids; bounds. */
static void test_linking(cgrid_context ctx) {
  cgrid_geometry geom, geom2;
  cgrid_model plain = fx_airfoil(ctx, 4, NULL, &geom), linked = fx_airfoil(ctx, 4, NULL, &geom2);
  const char *t[3] = {"box.jmin.1", "box.jmax.1", "box.jmax.2"};
  double sc[3] = {1.0, -1.0, 0.5};
  T_OK(cgrid_model_define_dv(linked, "camber", 3, t, sc));
  T_OK(cgrid_model_set_dv_bounds(linked, "camber", -0.1, 0.1));
  T_OK(cgrid_model_build(plain));
  T_OK(cgrid_model_build(linked));
  int n1, n2, k;
  T_OK(cgrid_model_num_dvs(plain, &n1));
  T_OK(cgrid_model_num_dvs(linked, &n2));
  T_CHECK(n1 == 8 && n2 == 6, "linking: %d and %d design variables, expected 8 and 6", n1, n2);
  T_OK(cgrid_model_find_dv(linked, "camber", &k));
  T_CHECK(k == 0, "the linked variable is number %d, expected 0", k);
  double Dp[8] = {0}, Dl[6] = {0};
  Dp[1] = 0.03 * 1.0;  /* box.jmin.1 */
  Dp[5] = 0.03 * -1.0; /* box.jmax.1 */
  Dp[6] = 0.03 * 0.5;  /* box.jmax.2 */
  Dl[0] = 0.03;
  T_OK(cgrid_model_deform(plain, Dp, 8));
  T_OK(cgrid_model_deform(linked, Dl, 6));
  const double *a, *b;
  T_OK(cgrid_geometry_coords(geom, 1, &a, NULL));
  T_OK(cgrid_geometry_coords(geom2, 1, &b, NULL));
  double d = 0;
  for (int i = 0; i < 402; i++) d = fmax(d, fabs(a[i] - b[i]));
  T_CHECK(d <= 1e-15, "linked DV vs scaled sum of unlinked columns: %.3e", d);
  /* the VJP of the linked DV is the scaled sum of the unlinked VJPs */
  double u[402], gp[8], gl[6];
  for (int i = 0; i < 402; i++) u[i] = sin(0.1 * i);
  const double *seeds[1] = {u};
  T_OK(cgrid_model_vjp(plain, 1, &geom, seeds, gp, 8));
  T_OK(cgrid_model_vjp(linked, 1, &geom2, seeds, gl, 6));
  double want = gp[1] - gp[5] + 0.5 * gp[6];
  T_CHECK(fabs(gl[0] - want) <= 1e-13 * fabs(want), "linked VJP %.17g vs %.17g", gl[0], want);
  double lo, hi;
  T_OK(cgrid_model_dv_bounds(linked, 0, &lo, &hi));
  T_CHECK(lo == -0.1 && hi == 0.1, "bounds read back as [%g, %g]", lo, hi);
  Dl[0] = 0.2;
  T_FAILS(cgrid_model_check_bounds(linked, Dl, 6), CGRID_ERR_INVALID_ARG,
          "camber = 0.2 is outside its bounds");
  cgrid_model_destroy(&plain);
  cgrid_model_destroy(&linked);

  /* an unknown target */
  cgrid_model bad = fx_airfoil(ctx, 4, NULL, NULL);
  const char *nowhere[1] = {"box.kmax.9"};
  T_OK(cgrid_model_define_dv(bad, "x", 1, nowhere, NULL));
  T_FAILS(cgrid_model_build(bad), CGRID_ERR_NOT_FOUND, "'x' links to 'box.kmax.9'");
  cgrid_model_destroy(&bad);

  /* one design vector shared by two grids (a row of two "blades") */
  cgrid_model m;
  T_OK(cgrid_model_create(ctx, &m));
  double af[2 * 41], af2[2 * 41];
  T_OK(cgrid_naca4("0012", 41, af));
  for (int i = 0; i < 41; i++) {
    af2[2 * i] = af[2 * i] + 3.0;
    af2[2 * i + 1] = af[2 * i + 1];
  }
  cgrid_geometry b1, b2;
  T_OK(cgrid_geometry_create(m, "blade1", 2, 41, af, 82, &b1));
  T_OK(cgrid_geometry_create(m, "blade2", 2, 41, af2, 82, &b2));
  int n[2] = {11, 7};
  double lo1[2] = {-0.25, -0.3}, hi1[2] = {1.25, 0.3}, lo2[2] = {2.75, -0.3}, hi2[2] = {4.25, 0.3},
         up[3] = {0, 1, 0};
  cgrid_grid g1, g2;
  T_OK(cgrid_grid_create_box(m, "g1", 2, n, lo1, hi1, NULL, &g1));
  T_OK(cgrid_grid_create_box(m, "g2", 2, n, lo2, hi2, NULL, &g2));
  for (int q = 0; q < 2; q++) {
    cgrid_grid g = q ? g2 : g1;
    T_OK(cgrid_grid_set_face_even(g, CGRID_JMAX, 3));
    T_OK(cgrid_grid_set_direction(g, CGRID_JMAX, CGRID_DIR_VECTOR, up, NULL));
  }
  T_OK(cgrid_model_associate(m, g1, b1, 1));
  T_OK(cgrid_model_associate(m, g2, b2, 1));
  for (int s = 0; s < 3; s++) {
    char name[16], ta[32], tb[32];
    snprintf(name, sizeof name, "row.%d", s);
    snprintf(ta, sizeof ta, "g1.jmax.%d", s);
    snprintf(tb, sizeof tb, "g2.jmax.%d", s);
    const char *tt[2] = {ta, tb};
    T_OK(cgrid_model_define_dv(m, name, 2, tt, NULL));
  }
  T_OK(cgrid_model_build(m));
  T_OK(cgrid_model_num_dvs(m, &k));
  T_CHECK(k == 3, "two blades share %d design variables, expected 3", k);
  double D[3] = {0.01, 0.03, -0.02};
  T_OK(cgrid_model_deform(m, D, 3));
  const double *y1, *y2;
  T_OK(cgrid_geometry_coords(b1, 1, &y1, NULL));
  T_OK(cgrid_geometry_coords(b2, 1, &y2, NULL));
  d = 0;
  for (int i = 0; i < 41; i++)
    d = fmax(d, fabs((y1[2 * i + 1] - af[2 * i + 1]) - (y2[2 * i + 1] - af2[2 * i + 1])));
  T_CHECK(d <= 1e-12, "blades sharing a design vector deform differently (%.3e)", d);
  cgrid_model_destroy(&m);
}

int main(void) {
  cgrid_context ctx = t_context();
  test_linking(ctx);
  test_directions_and_ties(ctx);
  test_uniform_translation(ctx);
  test_linear_products(ctx);
  test_location_roundtrip(ctx);
  test_boundary_assembly(ctx);
  cgrid_context_destroy(&ctx);
  return t_finish("test_model");
}
