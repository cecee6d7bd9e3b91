/* Element quality: the signed measure of every element kind the readers
 * keep (SU2 triangles, quads, tetrahedra, hexahedra, prisms, pyramids; STL
 * facets; Plot3D and CGNS structured cells) under affine maps, whose
 * ratio is det A at every corner, and under flips; the corner rule (a
 * quad folded at one corner with a positive total area); the exact step
 * along x0 + t (x - x0); and the SU2 case through the model: moving only
 * the wall inverts trailing-edge triangles, moving every point does not.
 * Tolerances: ratios and simple-root steps to 1e-12 relative (a few
 * roundings of O(1) numbers; the step is bisected to 1e-15); a root of
 * multiplicity k only to eps^(1/k), where the polynomial is O(eps). */
#include <cgnslib.h>
#include <unistd.h>

#include "test_util.h"

static char dir[256];

static const char *path_of(const char *name) {
  static char buf[4][512];
  static int k = 0;
  k = (k + 1) % 4;
  snprintf(buf[k], sizeof buf[k], "%s/%s", dir, name);
  return buf[k];
}

static cgrid_mesh read_text(const char *name, const char *text, int dim_hint) {
  const char *p = path_of(name);
  FILE *f = fopen(p, "w");
  fputs(text, f);
  fclose(f);
  cgrid_mesh m;
  T_OK(cgrid_mesh_read(p, CGRID_FMT_AUTO, dim_hint, &m));
  return m;
}

/* x' = A x + b for every point */
static double *affine(cgrid_mesh m, const double *A, const double *b, size_t *n) {
  cgrid_mesh_info in;
  const double *x;
  cgrid_mesh_get_info(m, &in);
  cgrid_mesh_coords(m, &x);
  int d = in.dim;
  *n = in.npts * d;
  double *y = calloc(*n, sizeof(double));
  for (size_t p = 0; p < in.npts; p++)
    for (int r = 0; r < d; r++) {
      double s = b[r];
      for (int c = 0; c < d; c++) s += A[r * d + c] * x[p * d + c];
      y[p * d + r] = s;
    }
  return y;
}

static double det(const double *A, int d) {
  if (d == 2) return A[0] * A[3] - A[1] * A[2];
  return A[0] * (A[4] * A[8] - A[5] * A[7]) - A[1] * (A[3] * A[8] - A[5] * A[6]) +
         A[2] * (A[3] * A[7] - A[4] * A[6]);
}

/* Every rated element of m (want: that many) has ratio det A under x ->
 * A x + b, and -1 under a mirror, which inverts all of them. */
static void check_affine(cgrid_mesh m, const char *what, size_t want) {
  cgrid_mesh_info in;
  cgrid_mesh_get_info(m, &in);
  int d = in.dim;
  static const double A2[4] = {2, 0.3, 0.1, 1.5}, F2[4] = {1, 0, 0, -1};
  static const double A3[9] = {1.2, 0.1, 0, 0, 0.9, 0.2, 0.1, 0, 1.1},
                      F3[9] = {1, 0, 0, 0, 1, 0, 0, 0, -1};
  static const double b[3] = {0.3, -0.7, 2};
  const double *A = d == 2 ? A2 : A3, *F = d == 2 ? F2 : F3;
  size_t n;
  cgrid_mesh_quality_info q;
  double *y = affine(m, A, b, &n);
  T_OK(cgrid_mesh_quality(m, y, n, 0, &q));
  T_CHECK(q.nelem == want && q.ninverted == 0 && q.ndegenerate == 0,
          "%s: %zu rated (want %zu), %zu inverted, %zu degenerate", what, q.nelem, want,
          q.ninverted, q.ndegenerate);
  T_CHECK(t_close(q.worst, det(A, d), 1e-12, 0), "%s: ratio %.17g under A, det A = %.17g", what,
          q.worst, det(A, d));
  free(y);
  y = affine(m, F, b, &n);
  T_OK(cgrid_mesh_quality(m, y, n, 0, &q));
  T_CHECK(q.nelem == want && q.ninverted == want && t_close(q.worst, -1, 1e-12, 0) &&
              q.worst_elem >= 0 && q.worst_kind[0],
          "%s flipped: %zu of %zu inverted, worst %.17g (want all, -1)", what, q.ninverted, q.nelem,
          q.worst);
  free(y);
  const double *x;
  cgrid_mesh_coords(m, &x);
  T_OK(cgrid_mesh_quality(m, x, n, 0, &q)); /* itself: 1 */
  T_CHECK(q.ninverted == 0 && q.worst == 1, "%s against itself: worst %.17g", what, q.worst);
}

static void test_su2_2d(void) {
  /* a right triangle and, apart from it, a unit square */
  cgrid_mesh m = read_text("two.su2",
                           "NDIME= 2\nNELEM= 2\n5 0 1 2 0\n9 3 4 5 6 1\nNPOIN= 7\n"
                           "0 0 0\n1 0 1\n0 1 2\n2 0 3\n3 0 4\n3 1 5\n2 1 6\nNMARK= 0\n",
                           0);
  check_affine(m, "SU2 triangle + quad", 2);
  /* the square folded at one corner: node 5 (3,1) to (2.2,0.2), past the
   * diagonal. Its total area stays positive (0.2), but corner 5 (edges to
   * nodes 6 and 4) has det((-0.2,0.8), (0.8,-0.2)) = -0.6 against 1 */
  const double *x;
  cgrid_mesh_coords(m, &x);
  double y[14];
  memcpy(y, x, sizeof y);
  y[10] = 2.2;
  y[11] = 0.2;
  cgrid_mesh_quality_info q;
  T_OK(cgrid_mesh_quality(m, y, 14, 0, &q));
  T_CHECK(q.ninverted == 1 && q.worst_elem == 1 && t_close(q.worst, -0.6, 1e-12, 0) &&
              !strcmp(q.worst_kind, "quadrilateral"),
          "folded quad: %zu inverted, worst %.17g at %lld (%s), want -0.6 at 1", q.ninverted,
          q.worst, (long long)q.worst_elem, q.worst_kind);
  T_CHECK(t_close(q.where[0], 2.5, 1e-12, 0) && t_close(q.where[1], 0.5, 1e-12, 0),
          "folded quad centroid (%g, %g), want the original (2.5, 0.5)", q.where[0], q.where[1]);
  /* steps: the triangle's apex (0,1) -> (0,-1): area 1 - 2t, first zero at
   * 0.5; both legs mirrored (a half turn): area (1 - 2t)^2, flat at 0.5 (a
   * double root) and not inverted at t = 1 */
  memcpy(y, x, sizeof y);
  y[5] = -1;
  T_OK(cgrid_mesh_quality(m, y, 14, 10, &q));
  T_CHECK(t_close(q.step, 0.5, 1e-12, 0) && q.step_elem == 0 && q.ninverted == 1 &&
              t_close(q.worst, -1, 1e-12, 0),
          "linear step %.17g at %lld, want 0.5 at 0 (worst %.17g)", q.step, (long long)q.step_elem,
          q.worst);
  T_OK(cgrid_mesh_quality(m, y, 14, 0.3, &q));
  T_CHECK(q.step == 0.3 && q.step_elem == -1, "step capped at 0.3: %.17g at %lld", q.step,
          (long long)q.step_elem);
  memcpy(y, x, sizeof y);
  y[2] = -1;
  y[5] = -1;
  T_OK(cgrid_mesh_quality(m, y, 14, 10, &q));
  /* a double root is found to sqrt(eps): p is O(eps) within 1e-8 of it */
  T_CHECK(t_close(q.step, 0.5, 1e-7, 0) && q.step <= 0.5 && q.ninverted == 0 &&
              t_close(q.worst, 1, 1e-12, 0),
          "double-root step %.17g, want 0.5 (%zu inverted at t = 1, worst %.17g)", q.step,
          q.ninverted, q.worst);
  /* a coordinate that is not finite counts as inverted and stays the worst */
  memcpy(y, x, sizeof y);
  y[0] = NAN;
  T_OK(cgrid_mesh_quality(m, y, 14, 0, &q));
  T_CHECK(q.ninverted == 1 && isnan(q.worst) && q.worst_elem == 0,
          "NaN point: %zu inverted, worst %g at %lld", q.ninverted, q.worst,
          (long long)q.worst_elem);
  /* a flat triangle in the original is not rated */
  cgrid_mesh f =
      read_text("flat.su2", "NDIME= 2\nNELEM= 1\n5 0 1 2\nNPOIN= 3\n0 0\n1 0\n2 0\nNMARK= 0\n", 0);
  cgrid_mesh_coords(f, &x);
  T_OK(cgrid_mesh_quality(f, x, 6, 0, &q));
  T_CHECK(q.nelem == 0 && q.ndegenerate == 1, "flat triangle: %zu rated %zu degenerate", q.nelem,
          q.ndegenerate);
  T_FAILS(cgrid_mesh_quality(f, x, 5, 0, &q), CGRID_ERR_INVALID_ARG, "5 coordinates");
  T_FAILS(cgrid_mesh_quality(f, x, 6, -1, &q), CGRID_ERR_INVALID_ARG, "max_step");
  cgrid_mesh_destroy(&f);
  cgrid_mesh_destroy(&m);
}

/* Node `node` of 3-D mesh m moved to `to`: element `elem` (`kind`) alone
 * is inverted, with ratio `want`. */
static void moved_node(cgrid_mesh m, int node, const double *to, int64_t elem, const char *kind,
                       double want) {
  const double *x;
  cgrid_mesh_info in;
  cgrid_mesh_coords(m, &x);
  cgrid_mesh_get_info(m, &in);
  double *y = malloc(in.npts * 3 * sizeof(double));
  memcpy(y, x, in.npts * 3 * sizeof(double));
  memcpy(y + 3 * node, to, 3 * sizeof(double));
  cgrid_mesh_quality_info q;
  T_OK(cgrid_mesh_quality(m, y, in.npts * 3, 0, &q));
  T_CHECK(q.ninverted == 1 && q.worst_elem == elem && t_close(q.worst, want, 1e-12, 0) &&
              !strcmp(q.worst_kind, kind),
          "node %d moved: worst %.17g at %lld (%s), want %.17g at %lld (%s)", node, q.worst,
          (long long)q.worst_elem, q.worst_kind, want, (long long)elem, kind);
  free(y);
}

static void test_su2_3d(void) {
  /* a tetrahedron, a hexahedron, a prism and a pyramid side by side */
  cgrid_mesh m = read_text("solid.su2",
                           "NDIME= 3\nNELEM= 4\n"
                           "10 0 1 2 3\n"
                           "12 4 5 6 7 8 9 10 11\n"
                           "13 12 13 14 15 16 17\n"
                           "14 18 19 20 21 22\n"
                           "NPOIN= 23\n"
                           "0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
                           "2 0 0\n3 0 0\n3 1 0\n2 1 0\n2 0 1\n3 0 1\n3 1 1\n2 1 1\n"
                           "4 0 0\n5 0 0\n4 1 0\n4 0 1\n5 0 1\n4 1 1\n"
                           "6 0 0\n7 0 0\n7 1 0\n6 1 0\n6.5 0.5 1\n"
                           "NMARK= 0\n",
                           0);
  check_affine(m, "SU2 tetrahedron + hexahedron + prism + pyramid", 4);
  const double *x;
  cgrid_mesh_coords(m, &x);
  double y[69];
  cgrid_mesh_quality_info q;
  /* the pyramid's apex from height 1 to -0.5 through its base: every base
   * corner's volume goes with the height, ratio -0.5 */
  moved_node(m, 22, (const double[3]){6.5, 0.5, -0.5}, 3, "pyramid", -0.5);
  /* the hexahedron's corner (3,1,1) pulled in to (2.3,0.3,0.3): its own
   * corner tetrahedron (edges to (3,0,1), (2,1,1), (3,1,0)) goes from 1 to
   * det((0.7,-0.3,0.7), (-0.3,0.7,0.7), (0.7,0.7,-0.3)) = -1.1, the three
   * corners next to it to 0.3 */
  moved_node(m, 10, (const double[3]){2.3, 0.3, 0.3}, 1, "hexahedron", -1.1);
  /* the prism's top corner (5,0,1) to (4.3,0.3,0.3): its corner (edges to
   * (4,0,1), (4,1,1), (5,0,0)) goes from 1 to -0.4 */
  moved_node(m, 16, (const double[3]){4.3, 0.3, 0.3}, 2, "prism", -0.4);
  /* the tetrahedron mirrored through its vertex 0: volume (1 - 2t)^3,
   * a cubic root at 0.5; lowering its top 0.2: 1 - 0.2 t, root at 5 */
  memcpy(y, x, sizeof y);
  for (int k = 0; k < 12; k++) y[k] = -x[k];
  T_OK(cgrid_mesh_quality(m, y, 69, 10, &q));
  /* a triple root to eps^(1/3), 1e-5 */
  T_CHECK(t_close(q.step, 0.5, 1e-5, 0) && q.step <= 0.5 && q.step_elem == 0 &&
              t_close(q.worst, -1, 1e-12, 0),
          "cubic step %.17g at %lld (worst %.17g)", q.step, (long long)q.step_elem, q.worst);
  memcpy(y, x, sizeof y);
  y[11] = 0.8;
  T_OK(cgrid_mesh_quality(m, y, 69, 10, &q));
  T_CHECK(t_close(q.step, 5, 1e-12, 0) && q.ninverted == 0 && t_close(q.worst, 0.8, 1e-12, 0),
          "linear 3-D step %.17g (worst %.17g)", q.step, q.worst);
  cgrid_mesh_destroy(&m);
  /* surface elements in 3-D: a triangle and a quad in the plane z = 0;
   * affine maps of the plane rate as in 2-D */
  m = read_text("skin.su2",
                "NDIME= 3\nNELEM= 2\n5 0 1 2\n9 1 3 4 2\nNPOIN= 5\n"
                "0 0 0\n1 0 0\n0 1 0\n2 0 0\n2 1 0\nNMARK= 0\n",
                0);
  cgrid_mesh_coords(m, &x);
  static const double A[9] = {2, 0.3, 0, 0.1, 1.5, 0, 0, 0, 7}; /* z scaling: no effect */
  static const double F[9] = {-1, 0, 0, 0, 1, 0, 0, 0, 1}, b[3] = {1, 2, 3};
  size_t n;
  double *z = affine(m, A, b, &n);
  T_OK(cgrid_mesh_quality(m, z, n, 0, &q));
  T_CHECK(q.nelem == 2 && t_close(q.worst, 2.97, 1e-12, 0),
          "surface in 3-D: %zu rated, ratio %.17g (want 2 and 2.97)", q.nelem, q.worst);
  free(z);
  z = affine(m, F, b, &n);
  T_OK(cgrid_mesh_quality(m, z, n, 0, &q));
  T_CHECK(q.ninverted == 2 && t_close(q.worst, -1, 1e-12, 0),
          "surface mirrored in its plane: %zu inverted, worst %.17g", q.ninverted, q.worst);
  free(z);
  cgrid_mesh_destroy(&m);
}

static void test_stl_plot3d_cgns(void) {
  /* STL facets: a tetrahedron's skin, rated by area along the original
   * normal */
  cgrid_mesh m =
      read_text("tet.stl",
                "solid t\n"
                "facet normal 0 0 -1\nouter loop\nvertex 0 0 0\nvertex 0 1 0\nvertex 1 0 0\n"
                "endloop\nendfacet\n"
                "facet normal 0 -1 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 0 1\n"
                "endloop\nendfacet\n"
                "facet normal -1 0 0\nouter loop\nvertex 0 0 0\nvertex 0 0 1\nvertex 0 1 0\n"
                "endloop\nendfacet\n"
                "facet normal 1 1 1\nouter loop\nvertex 1 0 0\nvertex 0 1 0\nvertex 0 0 1\n"
                "endloop\nendfacet\n"
                "endsolid t\n",
                0);
  /* scaled by 2 about a moved origin: every facet's area 4 times */
  static const double S2[9] = {2, 0, 0, 0, 2, 0, 0, 0, 2}, b[3] = {5, 0, 0};
  size_t n;
  cgrid_mesh_quality_info q;
  double *y = affine(m, S2, b, &n);
  T_OK(cgrid_mesh_quality(m, y, n, 0, &q));
  T_CHECK(q.nelem == 4 && q.ninverted == 0 && t_close(q.worst, 4, 1e-12, 0),
          "STL scaled: %zu facets rated, worst %.17g (want 4 and 4)", q.nelem, q.worst);
  free(y);
  /* the apex (0,0,1) pushed through the base to (0,0,-1): the two facets
   * in the planes x = 0 and y = 0 turn over (-1), the slanted one has
   * normal (-1,-1,1) against (1,1,1) (-1/3), the base stays */
  const double *x;
  cgrid_mesh_coords(m, &x);
  cgrid_mesh_info in;
  cgrid_mesh_get_info(m, &in);
  y = malloc(in.npts * 3 * sizeof(double));
  memcpy(y, x, in.npts * 3 * sizeof(double));
  for (size_t p = 0; p < in.npts; p++)
    if (x[3 * p + 2] == 1) y[3 * p + 2] = -1;
  T_OK(cgrid_mesh_quality(m, y, in.npts * 3, 0, &q));
  T_CHECK(q.nelem == 4 && q.ninverted == 3 && t_close(q.worst, -1, 1e-12, 0) &&
              !strcmp(q.worst_kind, "triangle"),
          "STL apex through the base: %zu of %zu inverted, worst %.17g (want 3 of 4, -1)",
          q.ninverted, q.nelem, q.worst);
  free(y);
  cgrid_mesh_destroy(&m);
  /* Plot3D: a 2-D block of 3 x 2 nodes (2 quads), a 3-D block of 2 x 2 x 3
   * (2 hexahedra) */
  m = read_text("q.x", "3 2\n0 1 2 0 1 2\n0 0 0 1 1 1\n", 2);
  check_affine(m, "Plot3D 2-D block", 2);
  cgrid_mesh_destroy(&m);
  m = read_text("h.x",
                "2 2 3\n0 1 0 1 0 1 0 1 0 1 0 1\n0 0 1 1 0 0 1 1 0 0 1 1\n"
                "0 0 0 0 1 1 1 1 2 2 2 2\n",
                3);
  check_affine(m, "Plot3D 3-D block", 2);
  cgrid_mesh_destroy(&m);
  /* CGNS: a structured zone (one hexahedron) is rated, an unstructured
   * zone (no connectivity is read) is not */
  const char *p = path_of("z.cgns");
  int fn, B, Z, C, S;
  T_CHECK(cg_open(p, CG_MODE_WRITE, &fn) == CG_OK, "cg_open: %s", cg_get_error());
  cg_base_write(fn, "b", 3, 3, &B);
  cgsize_t s1[9] = {2, 2, 2, 1, 1, 1, 0, 0, 0}, s2[3] = {4, 1, 0};
  double hx[8] = {0, 1, 0, 1, 0, 1, 0, 1}, hy[8] = {0, 0, 1, 1, 0, 0, 1, 1},
         hz[8] = {0, 0, 0, 0, 1, 1, 1, 1};
  cg_zone_write(fn, B, "block", s1, CGNS_ENUMV(Structured), &Z);
  cg_coord_write(fn, B, Z, CGNS_ENUMV(RealDouble), "CoordinateX", hx, &C);
  cg_coord_write(fn, B, Z, CGNS_ENUMV(RealDouble), "CoordinateY", hy, &C);
  cg_coord_write(fn, B, Z, CGNS_ENUMV(RealDouble), "CoordinateZ", hz, &C);
  double tx[4] = {0, 1, 0, 0}, ty[4] = {0, 0, 1, 0}, tz[4] = {0, 0, 0, 1};
  cg_zone_write(fn, B, "tet", s2, CGNS_ENUMV(Unstructured), &Z);
  cg_coord_write(fn, B, Z, CGNS_ENUMV(RealDouble), "CoordinateX", tx, &C);
  cg_coord_write(fn, B, Z, CGNS_ENUMV(RealDouble), "CoordinateY", ty, &C);
  cg_coord_write(fn, B, Z, CGNS_ENUMV(RealDouble), "CoordinateZ", tz, &C);
  cgsize_t conn[4] = {1, 2, 3, 4};
  cg_section_write(fn, B, Z, "cells", CGNS_ENUMV(TETRA_4), 1, 1, 0, conn, &S);
  cg_close(fn);
  T_OK(cgrid_mesh_read(p, CGRID_FMT_CGNS, 0, &m));
  check_affine(m, "CGNS structured zone", 1);
  cgrid_mesh_destroy(&m);
}

/* The SU2 mesh through the model: its wall alone moved up near the
 * trailing edge leaves the next triangles behind (7 inverted); the whole
 * mesh moved by a grid with fixed outer faces keeps every element. */
static void test_su2_case(void) {
  char text[3072];
  snprintf(text, sizeof text,
           "geometries:\n"
           "  - {name: wall, file: %s/mesh_NACA0012_inv.su2, markers: [airfoil]}\n"
           "control_grids:\n"
           "  - name: box\n"
           "    dims: [21, 11]\n"
           "    box: {lo: [-0.1, -0.2], hi: [1.1, 0.2]}\n"
           "    faces:\n"
           "      jmin: {type: design, even: 6, direction: [0, 1]}\n"
           "      jmax: {type: design, even: 6, direction: [0, 1]}\n",
           CGRID_DATA_DIR);
  const char *p = path_of("wall.yaml");
  FILE *f = fopen(p, "w");
  fputs(text, f);
  fclose(f);
  cgrid_case c;
  T_OK(cgrid_case_load(p, NULL, &c));
  cgrid_model m = cgrid_case_model(c);
  T_OK(cgrid_model_build(m));
  double D[12] = {0, 0, 0, 0, 0, 0, 0.0, 0.01, 0.02, 0.02, 0.01, 0.0};
  T_OK(cgrid_model_deform(m, D, 12));
  cgrid_geometry g;
  T_OK(cgrid_model_geometry_at(m, 0, &g));
  cgrid_mesh_quality_info q;
  T_OK(cgrid_case_mesh_quality(c, g, 10, &q));
  T_CHECK(q.nelem == 10216 && q.ninverted == 7 && q.worst < -2 && q.where[0] > 0.99 && q.step < 1,
          "wall only: %zu of %zu inverted, worst %g near x = %g, step %g (want 7 of 10216, "
          "< -2 near the trailing edge, step < 1)",
          q.ninverted, q.nelem, q.worst, q.where[0], q.step);
  cgrid_case_destroy(&c);

  snprintf(text, sizeof text, "%s/examples/su2_naca0012.yaml", CGRID_SOURCE_DIR);
  T_OK(cgrid_case_load(text, NULL, &c));
  m = cgrid_case_model(c);
  T_OK(cgrid_model_build(m));
  int ndv;
  cgrid_model_num_dvs(m, &ndv);
  double *E = calloc(ndv, sizeof(double));
  snprintf(text, sizeof text, "%s/examples/su2_naca0012.dv", CGRID_SOURCE_DIR);
  T_OK(cgrid_model_read_dv(m, text, E, ndv));
  T_OK(cgrid_model_deform(m, E, ndv));
  T_OK(cgrid_model_geometry_at(m, 0, &g));
  cgrid_geometry_info in;
  cgrid_geometry_get_info(g, &in);
  T_OK(cgrid_case_mesh_quality(c, g, 100, &q));
  /* the step is where the worst element's area, a quadratic in t,
   * vanishes: well past the design vector */
  T_CHECK(in.npts == 5233 && q.nelem == 10216 && q.ninverted == 0 && q.worst > 0.5 && q.step > 2 &&
              q.step < 100,
          "move: all: %zu points, %zu of %zu inverted, worst %g, step %g", in.npts, q.ninverted,
          q.nelem, q.worst, q.step);
  /* past the step, the same element is inverted */
  for (int k = 0; k < ndv; k++) E[k] *= q.step * (1 + 1e-6);
  int64_t first = q.step_elem;
  T_OK(cgrid_model_deform(m, E, ndv));
  T_OK(cgrid_case_mesh_quality(c, g, 0, &q));
  T_CHECK(q.ninverted >= 1 && q.worst_elem == first && q.worst <= 0,
          "just past the step: %zu inverted, worst %g at %lld (step element %lld)", q.ninverted,
          q.worst, (long long)q.worst_elem, (long long)first);
  free(E);
  cgrid_case_destroy(&c);
}

int main(void) {
  snprintf(dir, sizeof dir, "/tmp/cgrid-quality-XXXXXX");
  if (!mkdtemp(dir)) return 1;
  test_su2_2d();
  test_su2_3d();
  test_stl_plot3d_cgns();
  test_su2_case();
  char cmd[300];
  snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
  if (system(cmd)) return 1;
  return t_failures ? 1 : 0;
}
