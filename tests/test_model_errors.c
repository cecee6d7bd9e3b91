/* Bad model input: each a clear error that names the object. */
#include "model_fixtures.h"

int main(void) {
  cgrid_context ctx = t_context();
  cgrid_model m;
  int n[2] = {5, 4};
  double lo[2] = {0, 0}, hi[2] = {1, 1};
  cgrid_grid g, g2;
  cgrid_geometry geom;

  /* a geometry with no point inside its grid */
  T_OK(cgrid_model_create(ctx, &m));
  T_OK(cgrid_grid_create_box(m, "box", 2, n, lo, hi, NULL, &g));
  double far[4] = {5, 5, 6, 6};
  T_OK(cgrid_geometry_create(m, "faraway", 2, 2, far, 4, &geom));
  T_OK(cgrid_model_associate(m, g, geom, 1));
  T_FAILS(cgrid_model_build(m), CGRID_ERR_NO_POINTS,
          "geometry 'faraway' has no point inside control grid 'box'");
  cgrid_model_destroy(&m);

  /* a design face with zero stations */
  T_OK(cgrid_model_create(ctx, &m));
  T_OK(cgrid_grid_create_box(m, "box", 2, n, lo, hi, NULL, &g));
  T_OK(cgrid_grid_set_face(g, CGRID_JMAX, CGRID_FACE_DESIGN));
  T_FAILS(cgrid_model_build(m), CGRID_ERR_INVALID_ARG, "'box': design face jmax has zero stations");
  {
    const char *e = cgrid_last_error();
    size_t len = strlen(e);
    T_CHECK(len > 0 && e[len - 1] != ' ', "a trailing blank in: '%s'", e);
  }
  cgrid_model_destroy(&m);

  /* degenerate and folded cells */
  double x[40];
  for (int j = 0; j < 4; j++)
    for (int i = 0; i < 5; i++) {
      x[2 * (i + 5 * j)] = i;
      x[2 * (i + 5 * j) + 1] = j;
    }
  x[2 * 6] = x[2 * 7]; /* node (1,1) onto (2,1): zero-area cell */
  x[2 * 6 + 1] = x[2 * 7 + 1];
  T_OK(cgrid_model_create(ctx, &m));
  T_OK(cgrid_grid_create_coords(m, "bent", 2, n, x, 40, &g));
  T_FAILS(cgrid_model_build(m), CGRID_ERR_DEGENERATE, "control grid 'bent': cell 1 (1,0,0) at (1.75, 0.5, 0) is of zero volume");
  cgrid_model_destroy(&m);
  x[2 * 6] = 2.6; /* past its neighbour: folded */
  T_OK(cgrid_model_create(ctx, &m));
  T_OK(cgrid_grid_create_coords(m, "folded", 2, n, x, 40, &g));
  T_FAILS(cgrid_model_build(m), CGRID_ERR_DEGENERATE, "folded");
  cgrid_model_destroy(&m);

  /* duplicate names, NaN coordinates, size mismatches, bad faces */
  T_OK(cgrid_model_create(ctx, &m));
  T_OK(cgrid_grid_create_box(m, "box", 2, n, lo, hi, NULL, &g));
  T_FAILS(cgrid_grid_create_box(m, "box", 2, n, lo, hi, NULL, &g2), CGRID_ERR_DUPLICATE,
          "control grid named 'box' already exists");
  double pts[4] = {0.5, 0.5, NAN, 0.2};
  T_FAILS(cgrid_geometry_create(m, "wing", 2, 2, pts, 4, &geom), CGRID_ERR_NOT_FINITE,
          "geometry 'wing': point 1 has a NaN");
  pts[2] = 0.1;
  T_OK(cgrid_geometry_create(m, "wing", 2, 2, pts, 4, &geom));
  T_FAILS(cgrid_geometry_create(m, "wing", 2, 2, pts, 4, &geom), CGRID_ERR_DUPLICATE,
          "geometry named 'wing' already exists");
  T_FAILS(cgrid_geometry_create(m, "short", 2, 2, pts, 3, &geom), CGRID_ERR_INVALID_ARG,
          "3 coordinates given");
  x[5] = NAN;
  T_FAILS(cgrid_grid_create_coords(m, "nan", 2, n, x, 40, &g2), CGRID_ERR_NOT_FINITE,
          "control grid 'nan': node 2 has a NaN");
  T_FAILS(cgrid_grid_create_coords(m, "count", 2, n, x, 38, &g2), CGRID_ERR_INVALID_ARG,
          "38 coordinates given");
  int nbad[2] = {0, 4};
  T_FAILS(cgrid_grid_create_box(m, "zero", 2, nbad, lo, hi, NULL, &g2), CGRID_ERR_INVALID_ARG,
          "axis i has 0 nodes");
  T_FAILS(cgrid_grid_set_face(g, CGRID_KMIN, CGRID_FACE_DESIGN), CGRID_ERR_INVALID_ARG,
          "face 4 does not exist in 2-D");
  double st[2] = {0.5, 0.2};
  T_FAILS(cgrid_grid_set_face_stations(g, CGRID_JMIN, 2, st), CGRID_ERR_INVALID_ARG,
          "stations must increase");
  T_FAILS(cgrid_grid_set_axis_stations(g, 0, 2, st), CGRID_ERR_INVALID_ARG, "is 2-D");
  double zero[3] = {0, 0, 0};
  T_FAILS(cgrid_grid_set_direction(g, CGRID_JMIN, CGRID_DIR_VECTOR, zero, NULL),
          CGRID_ERR_INVALID_ARG, "finite and nonzero");
  T_FAILS(cgrid_model_num_dvs(m, &n[0]), CGRID_ERR_STATE, "not built");
  cgrid_grid found;
  T_FAILS(cgrid_model_find_grid(m, "nope", &found), CGRID_ERR_NOT_FOUND, "'nope'");
  cgrid_model_destroy(&m);
  T_CHECK(m == NULL, "destroy did not clear the handle");

  /* a non-finite VJP seed is refused with its point, whether the seed is
   * page-aligned or not (on CPU devices both are read in place, the second
   * from a storage that starts at the aligned address before it; GPUs copy
   * them); both give the same VJP */
  T_OK(cgrid_model_create(ctx, &m));
  T_OK(cgrid_grid_create_box(m, "box", 2, n, lo, hi, NULL, &g));
  T_OK(cgrid_grid_set_face_even(g, CGRID_JMAX, 3));
  enum { NS = 700 };
  double *xs = malloc(2 * NS * sizeof(double)), *plain = malloc((2 * NS + 1) * sizeof(double));
  double *aligned = aligned_alloc(4096, 4096 * ((2 * NS * sizeof(double) + 4095) / 4096));
  unsigned long long seed = 21;
  for (int i = 0; i < 2 * NS; i++) xs[i] = lo[i % 2] + (hi[i % 2] - lo[i % 2]) * t_rand(&seed);
  T_OK(cgrid_geometry_create(m, "cloud", 2, NS, xs, 2 * NS, &geom));
  T_OK(cgrid_model_associate(m, g, geom, 1));
  T_OK(cgrid_model_build(m));
  int ndv;
  T_OK(cgrid_model_num_dvs(m, &ndv));
  double out[16] = {0};
  for (int i = 0; i < 2 * NS; i++) aligned[i] = plain[i + 1] = sin(0.1 * i);
  aligned[2 * 5 + 1] = NAN;
  plain[1 + 2 * 650] = INFINITY; /* plain + 1: never page-aligned */
  const double *sa[1] = {aligned}, *sp[1] = {plain + 1};
  T_FAILS(cgrid_model_vjp(m, 1, &geom, sa, out, (size_t)ndv), CGRID_ERR_NOT_FINITE,
          "seed of geometry 'cloud' at point 5 is not finite");
  T_FAILS(cgrid_model_vjp(m, 1, &geom, sp, out, (size_t)ndv), CGRID_ERR_NOT_FINITE,
          "seed of geometry 'cloud' at point 650 is not finite");
  aligned[2 * 5 + 1] = sin(0.1 * (2 * 5 + 1));
  plain[1 + 2 * 650] = sin(0.1 * (2 * 650));
  double oa[16], op[16];
  T_OK(cgrid_model_vjp(m, 1, &geom, sa, oa, (size_t)ndv));
  T_OK(cgrid_model_vjp(m, 1, &geom, sp, op, (size_t)ndv));
  T_CHECK(!memcmp(oa, op, ndv * sizeof(double)),
          "VJP differs between a page-aligned and an unaligned seed");
  double dot = 0;
  for (int i = 0; i < ndv; i++) dot += fabs(oa[i]);
  T_CHECK(dot > 1e-3, "the VJP is empty (%.3e): the comparison would be too", dot);
  free(xs);
  free(plain);
  free(aligned);
  cgrid_model_destroy(&m);
  cgrid_context_destroy(&ctx);
  return t_finish("test_model_errors");
}
