/* Sizes from input are checked before allocation: node counts given to the
 * API, NPY shapes, CGNS zone sizes and Plot3D block sizes at 1e9, 2^32+21
 * and 2^63 fail with a bad-input status and "too large" (or the file's own
 * bound) in under 1 s each, and the process stays under 200 MB of peak
 * RSS (getrusage). Non-finite coordinates name the file and the record. */
#include <cgnslib.h>
#include <stdint.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include "test_util.h"

static char dir[] = "/tmp/cgrid-limits-XXXXXX";
static const char *tmp(const char *name) {
  static char buf[4][512];
  static int k;
  k = (k + 1) % 4;
  snprintf(buf[k], sizeof buf[k], "%s/%s", dir, name);
  return buf[k];
}

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

static const uint64_t sizes[3] = {1000000000ull, 4294967317ull, 9223372036854775808ull};

/* A read of a file that must fail fast with code and needle. */
static void read_fails(const char *path, cgrid_format fmt, cgrid_status code, const char *needle) {
  cgrid_mesh m = NULL;
  double t0 = now();
  T_FAILS(cgrid_mesh_read(path, fmt, 0, &m), code, needle);
  double dt = now() - t0;
  T_CHECK(dt < 1.0, "reading %s took %.3f s (limit 1 s)", path, dt);
  T_CHECK(m == NULL, "a failed read returned a mesh");
}

static void test_api_nodes(void) {
  cgrid_context ctx = t_context();
  cgrid_model m;
  T_OK(cgrid_model_create(ctx, &m));
  double lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
  cgrid_grid g;
  /* 2^16 x 2^16 = 2^32 nodes wraps a 32-bit count to 0; 2^21 cubed to 2^63 */
  int n2[2] = {1 << 16, 1 << 16}, n3[3] = {1 << 21, 1 << 21, 1 << 21}, n1e9[3] = {1000, 1000, 1000};
  double t0 = now();
  T_FAILS(cgrid_grid_create_box(m, "a", 2, n2, lo, hi, NULL, &g), CGRID_ERR_INVALID_ARG,
          "4294967296 nodes is too large (limit 268435456 nodes");
  T_FAILS(cgrid_grid_create_box(m, "b", 3, n3, lo, hi, NULL, &g), CGRID_ERR_INVALID_ARG,
          "9223372036854775808 nodes is too large");
  T_FAILS(cgrid_grid_create_box(m, "c", 3, n1e9, lo, hi, NULL, &g), CGRID_ERR_INVALID_ARG,
          "control grid 'c' (1000x1000x1000): 1000000000 nodes is too large");
  T_CHECK(now() - t0 < 1.0, "three refused grids took %.3f s (limit 1 s)", now() - t0);
  /* the limits are settable: a 5x5 grid over a limit of 20 nodes fails */
  cgrid_limits l0, l;
  T_OK(cgrid_limits_get(&l0));
  T_CHECK(l0.max_nodes == (1u << 28) && l0.max_points == (1u << 28) && l0.max_depth == 64 &&
              l0.max_line == (1u << 24) && !l0.allow_unconverged,
          "default limits %llu %llu %llu %d", (unsigned long long)l0.max_nodes,
          (unsigned long long)l0.max_points, (unsigned long long)l0.max_line, l0.max_depth);
  l = l0;
  l.max_nodes = 20;
  T_OK(cgrid_limits_set(&l));
  int n5[2] = {5, 5};
  T_FAILS(cgrid_grid_create_box(m, "d", 2, n5, lo, hi, NULL, &g), CGRID_ERR_INVALID_ARG,
          "25 nodes is too large (limit 20 nodes");
  T_OK(cgrid_limits_set(&l0));
  T_OK(cgrid_grid_create_box(m, "d", 2, n5, lo, hi, NULL, &g));
  /* even: a table of 1e9 columns is refused; more variables than the
   * face's 5 nodes is a rank-deficient set-up, allowed */
  T_FAILS(cgrid_grid_set_face_even(g, CGRID_JMIN, 1000000000), CGRID_ERR_INVALID_ARG,
          "face jmin: 1000000000 design variables (a table column of 25 nodes each)");
  T_OK(cgrid_grid_set_face_even(g, CGRID_JMIN, 7));
  cgrid_model_destroy(&m);
  cgrid_context_destroy(&ctx);
}

static void write_npy(const char *path, const char *shape, size_t data_bytes) {
  char d[256];
  int n = snprintf(d, sizeof d, "{'descr': '<f8', 'fortran_order': False, 'shape': %s, }", shape);
  while ((10 + n + 1) % 64) d[n++] = ' ';
  d[n++] = '\n';
  FILE *f = fopen(path, "wb");
  fwrite("\x93NUMPY\x01\x00", 1, 8, f);
  fputc(n & 0xff, f);
  fputc(n >> 8, f);
  fwrite(d, 1, n, f);
  for (size_t i = 0; i < data_bytes; i++) fputc(0, f);
  fclose(f);
}

static void test_npy(void) {
  for (int k = 0; k < 3; k++) {
    char shape[64], needle[96];
    snprintf(shape, sizeof shape, "(%llu, 3)", (unsigned long long)sizes[k]);
    write_npy(tmp("big.npy"), shape, 48);
    snprintf(needle, sizeof needle, "big.npy: shape %s: ", shape);
    read_fails(tmp("big.npy"), CGRID_FMT_NPY, CGRID_ERR_INVALID_ARG, needle);
    T_CHECK(strstr(cgrid_last_error(), "is too large"), "npy %s: %s", shape, cgrid_last_error());
  }
  /* under the limit, but more than the file holds */
  write_npy(tmp("short.npy"), "(1000, 3)", 48);
  read_fails(tmp("short.npy"), CGRID_FMT_NPY, CGRID_ERR_PARSE,
             "shape (1000, 3) needs 24000 bytes of data, the file has 48");
  /* a NaN names the row and its byte: a 128-byte header, then value 4 */
  write_npy(tmp("nan.npy"), "(2, 3)", 0);
  FILE *f = fopen(tmp("nan.npy"), "ab");
  double v[6] = {0, 0, 0, 1, NAN, 1};
  fwrite(v, sizeof v[0], 6, f);
  fclose(f);
  read_fails(tmp("nan.npy"), CGRID_FMT_NPY, CGRID_ERR_PARSE, "nan.npy: row 1 (byte offset 160)");
}

/* A CGNS file with one structured 2-D zone of ni x nj vertices: coordinates
 * written for the small zone, none for a huge one (only its size). */
static void write_cgns(const char *path, cgsize_t ni, cgsize_t nj, int nan) {
  int fn, B, Z, C;
  T_CHECK(cg_open(path, CG_MODE_WRITE, &fn) == CG_OK, "cg_open: %s", cg_get_error());
  cg_base_write(fn, "Base", 2, 2, &B);
  cgsize_t s[6] = {ni, nj, ni - 1, nj - 1, 0, 0};
  T_CHECK(cg_zone_write(fn, B, "big", s, CGNS_ENUMV(Structured), &Z) == CG_OK, "cg_zone_write: %s",
          cg_get_error());
  if ((size_t)ni * nj <= 4) {
    double x[4] = {0, 1, 0, 1}, y[4] = {0, 0, 1, 1};
    if (nan) y[3] = NAN;
    cg_coord_write(fn, B, Z, CGNS_ENUMV(RealDouble), "CoordinateX", x, &C);
    cg_coord_write(fn, B, Z, CGNS_ENUMV(RealDouble), "CoordinateY", y, &C);
  }
  cg_close(fn);
}

static void test_cgns(void) {
  /* cgsize_t is 32 bits in Debian's libcgns: 1e9 as 40000 x 25000 */
  write_cgns(tmp("big.cgns"), 40000, 25000, 0);
  read_fails(tmp("big.cgns"), CGRID_FMT_CGNS, CGRID_ERR_INVALID_ARG,
             "big.cgns: base 1 zone 'big': 1000000000 points is too large");
  write_cgns(tmp("mid.cgns"), 10000, 10000, 0); /* under the limit: the file's size */
  read_fails(tmp("mid.cgns"), CGRID_FMT_CGNS, CGRID_ERR_PARSE,
             "zone 'big' claims 100000000 vertices, more than the");
  write_cgns(tmp("nan.cgns"), 2, 2, 1);
  read_fails(tmp("nan.cgns"), CGRID_FMT_CGNS, CGRID_ERR_PARSE,
             "nan.cgns: base 1 zone 'big': CoordinateY of vertex 4 is not finite");
}

static void test_plot3d(void) {
  /* raw binary: one 2-D block of n x 11 (int32 sizes, 2^32+21 wraps to 21) */
  for (int k = 0; k < 3; k++) {
    FILE *f = fopen(tmp("big.x"), "wb");
    int32_t d[2] = {(int32_t)(uint32_t)sizes[k], 11};
    fwrite(d, 4, 2, f);
    double z[8] = {0};
    fwrite(z, 8, 8, f);
    fclose(f);
    read_fails(tmp("big.x"), CGRID_FMT_PLOT3D, CGRID_ERR_PARSE, "big.x: 72 bytes fit no binary");
  }
  /* ASCII: any number of values a line, 200 of them on one line */
  FILE *f = fopen(tmp("wide.x"), "w");
  fprintf(f, "10 10\n");
  for (int v = 0; v < 200; v++) fprintf(f, "%d ", v < 100 ? v % 10 : v / 10 - 10);
  fputc('\n', f);
  fclose(f);
  cgrid_mesh m = NULL;
  T_OK(cgrid_mesh_read(tmp("wide.x"), CGRID_FMT_PLOT3D, 0, &m));
  cgrid_mesh_info in;
  T_OK(cgrid_mesh_get_info(m, &in));
  T_CHECK(in.npts == 100 && in.dim == 2, "wide Plot3D: %zu points in %d-D", in.npts, in.dim);
  cgrid_mesh_destroy(&m);
  /* the fuzzer's input ";\n," (no number at all) */
  f = fopen(tmp("semi.x"), "w");
  fputs(";\n,", f);
  fclose(f);
  read_fails(tmp("semi.x"), CGRID_FMT_PLOT3D, CGRID_ERR_PARSE, "0 numbers fit no Plot3D layout");
  /* an iblank too large for an int */
  f = fopen(tmp("ib.x"), "w");
  fputs("1 1\n0\n0\n1e300\n", f);
  fclose(f);
  read_fails(tmp("ib.x"), CGRID_FMT_PLOT3D, CGRID_ERR_PARSE, "iblank of node 0 is 1e+300");
}

int main(void) {
  if (!mkdtemp(dir)) return 1;
  test_api_nodes();
  test_npy();
  test_cgns();
  test_plot3d();
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  T_CHECK(ru.ru_maxrss < 200 * 1024, "peak RSS %ld KB (limit 200 MB)", ru.ru_maxrss);
  printf("peak RSS %ld KB\n", ru.ru_maxrss);
  char cmd[600];
  snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
  if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", dir);
  return t_finish("test_limits");
}
