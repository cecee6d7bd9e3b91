/* Case files end to end: the real SU2 mesh deformed through its airfoil
 * marker and read back, RAE 2822 as an airfoil, design-vector files, and
 * bad case files with errors that name file, line and key. */
#include <sys/stat.h>
#include <unistd.h>

#include "test_util.h"

static char dir[256];

static const char *file(const char *name, const char *text) {
  static char buf[8][600];
  static int k = 0;
  k = (k + 1) % 8;
  snprintf(buf[k], sizeof buf[k], "%s/%s", dir, name);
  if (text) {
    FILE *f = fopen(buf[k], "w");
    fputs(text, f);
    fclose(f);
  }
  return buf[k];
}

static void test_su2_roundtrip(void) {
  char text[2048];
  snprintf(text, sizeof text,
           "geometries:\n"
           "  - name: mesh\n"
           "    file: %s/mesh_NACA0012_inv.su2\n"
           "    markers: [airfoil]\n"
           "control_grids:\n"
           "  - name: box\n"
           "    dims: [21, 11]\n"
           "    box: {lo: [-0.1, -0.2], hi: [1.1, 0.2]}\n"
           "    faces:\n"
           "      jmin: {type: design, even: 6, direction: [0, 1]}\n"
           "      jmax: {type: design, even: 6, direction: [0, 1]}\n",
           CGRID_DATA_DIR);
  cgrid_case c;
  T_OK(cgrid_case_load(file("su2.yaml", text), NULL, &c));
  cgrid_model m = cgrid_case_model(c);
  T_OK(cgrid_model_build(m));
  int ndv;
  T_OK(cgrid_model_num_dvs(m, &ndv));
  T_CHECK(ndv == 12, "SU2 case has %d design variables, expected 12", ndv);
  double D[12] = {0, 0, 0, 0, 0, 0, 0.0, 0.01, 0.02, 0.02, 0.01, 0.0};
  T_OK(cgrid_model_deform(m, D, 12));
  T_OK(cgrid_case_write_outputs(c, file("out", NULL), NULL, NULL));
  cgrid_mesh a, b;
  char orig[600];
  snprintf(orig, sizeof orig, "%s/mesh_NACA0012_inv.su2", CGRID_DATA_DIR);
  T_OK(cgrid_mesh_read(orig, CGRID_FMT_SU2, 0, &a));
  T_OK(cgrid_mesh_read(file("out/mesh.su2", NULL), CGRID_FMT_SU2, 0, &b));
  cgrid_mesh_info ia, ib;
  cgrid_mesh_get_info(a, &ia);
  cgrid_mesh_get_info(b, &ib);
  T_CHECK(ia.npts == ib.npts && ia.ncells == ib.ncells && ia.nmarkers == ib.nmarkers,
          "written SU2 mesh: %zu points %zu elements %d markers vs %zu %zu %d", ib.npts,
          ib.ncells, ib.nmarkers, ia.npts, ia.ncells, ia.nmarkers);
  int k;
  size_t np;
  const int64_t *idx;
  T_OK(cgrid_mesh_find_marker(b, "airfoil", &k));
  T_OK(cgrid_mesh_marker(b, k, NULL, &np, &idx));
  T_CHECK(np == 200, "airfoil marker has %zu points after the round trip", np);
  const double *xa, *xb;
  cgrid_mesh_coords(a, &xa);
  cgrid_mesh_coords(b, &xb);
  size_t moved = 0, other_moved = 0;
  unsigned char *on = calloc(ia.npts, 1);
  for (size_t i = 0; i < np; i++) on[idx[i]] = 1;
  double maxdy = 0;
  for (size_t p = 0; p < ia.npts; p++) {
    int ch = xa[2 * p] != xb[2 * p] || xa[2 * p + 1] != xb[2 * p + 1];
    if (on[p]) {
      moved += ch;
      maxdy = fmax(maxdy, fabs(xb[2 * p + 1] - xa[2 * p + 1]));
    } else other_moved += ch;
  }
  T_CHECK(moved > 100 && other_moved == 0 && maxdy > 1e-3 && maxdy < 0.03,
          "airfoil points moved %zu (max dy %.3e), other points moved %zu", moved, maxdy,
          other_moved);
  free(on);
  cgrid_mesh_destroy(&a);
  cgrid_mesh_destroy(&b);

  /* design-vector files */
  T_OK(cgrid_model_read_dv(m, file("ok.dv", "# named\nbox.jmax.3 0.5\nbox.jmin.0 1\n"
                                            "box.jmin.1 0\nbox.jmin.2 0\nbox.jmin.3 0\nbox.jmin.4 0\n"
                                            "box.jmin.5 0\nbox.jmax.0 0\nbox.jmax.1 0\nbox.jmax.2 0\n"
                                            "box.jmax.4 0\nbox.jmax.5 0\n"), D, 12));
  T_CHECK(D[9] == 0.5 && D[0] == 1, "named DV file read wrong values");
  T_FAILS(cgrid_model_read_dv(m, file("short.dv", "1\n2\n3\n"), D, 12), CGRID_ERR_PARSE,
          "3 design values given; the model has 12");
  T_FAILS(cgrid_model_read_dv(m, file("nan.dv", "1\nnan\n"), D, 12), CGRID_ERR_NOT_FINITE,
          "nan.dv:2: design value is nan");
  T_FAILS(cgrid_model_read_dv(m, file("name.dv", "box.jmin.0 1\nbox.wing.0 2\n"), D, 12),
          CGRID_ERR_NOT_FOUND, "name.dv:2: unknown design variable 'box.wing.0'");
  cgrid_case_destroy(&c);
}

static void test_rae2822(void) {
  char text[1024];
  snprintf(text, sizeof text,
           "geometries:\n  - {name: rae, file: %s/rae2822.dat}\n"
           "control_grids:\n  - name: box\n    dims: [15, 9]\n"
           "    box: {lo: [-0.1, -0.15], hi: [1.1, 0.15]}\n"
           "    faces: {jmax: {type: design, even: 5, direction: normal}}\n", CGRID_DATA_DIR);
  cgrid_case c;
  T_OK(cgrid_case_load(file("rae.yaml", text), NULL, &c));
  cgrid_model m = cgrid_case_model(c);
  T_OK(cgrid_model_build(m));
  double D[5] = {0.01, 0.02, 0.03, 0.02, 0.01};
  T_OK(cgrid_model_deform(m, D, 5));
  T_OK(cgrid_case_write_outputs(c, file("rae_out", NULL), NULL, NULL));
  cgrid_mesh r;
  T_OK(cgrid_mesh_read(file("rae_out/rae.dat", NULL), CGRID_FMT_AUTO, 0, &r));
  cgrid_mesh_info in;
  cgrid_mesh_get_info(r, &in);
  T_CHECK(in.npts == 129 && !strcmp(in.format_name, "selig"), "RAE 2822 output: %s %zu points",
          in.format_name, in.npts);
  cgrid_mesh_destroy(&r);
  cgrid_case_destroy(&c);
}

static void bad_case(const char *name, const char *text, cgrid_status code, const char *needle) {
  cgrid_case c = NULL;
  T_FAILS(cgrid_case_load(file(name, text), NULL, &c), code, needle);
  T_CHECK(c == NULL, "%s: failed load left a case", name);
}

static void test_bad_cases(void) {
  const char *grid =
      "control_grids:\n  - name: box\n    dims: [5, 4]\n    box: {lo: [0, 0], hi: [1, 1]}\n";
  char t[2048];
  snprintf(t, sizeof t, "geometries:\n  - {name: a, naca: \"0012\"}\n%s    faces:\n"
                        "      jmin: {type: design, stations: [0.2, x]}\n", grid);
  bad_case("type.yaml", t, CGRID_ERR_PARSE,
           "type.yaml:8: control_grids[0].faces.jmin.stations[1]: expected a finite number, got 'x'");
  snprintf(t, sizeof t, "geometries:\n  - {name: a, naca: \"0012\"}\n%s    color: blue\n", grid);
  bad_case("key.yaml", t, CGRID_ERR_PARSE,
           "key.yaml:7: control_grids[0]: unknown key 'color'");
  snprintf(t, sizeof t, "geometries:\n  - {name: a, file: nowhere.dat}\n%s", grid);
  bad_case("missing.yaml", t, CGRID_ERR_IO, "missing.yaml:2: geometries[0].file: cannot open");
  snprintf(t, sizeof t, "geometries:\n  - {name: a, naca: \"0012\"}\ncontrol_grids:\n"
                        "  - name: box\n    dims: [5, -4]\n    box: {lo: [0, 0], hi: [1, 1]}\n");
  bad_case("neg.yaml", t, CGRID_ERR_PARSE,
           "neg.yaml:5: control_grids[0].dims[1]: expected an integer >= 2, got '-4'");
  bad_case("syntax.yaml", "geometries: [\n", CGRID_ERR_PARSE, "syntax.yaml:2: YAML syntax error");
  snprintf(t, sizeof t, "precision: float\ngeometries:\n  - {name: a, naca: \"0012\"}\n%s", grid);
  bad_case("prec.yaml", t, CGRID_ERR_PARSE, "precision: expected one of double, got 'float'");
  snprintf(t, sizeof t, "geometries:\n  - {name: a, naca: \"0012\"}\n%s"
                        "fixed_points:\n  - {geometry: b, indices: [1]}\n", grid);
  bad_case("fixgeo.yaml", t, CGRID_ERR_PARSE,
           "fixed_points[0].geometry: expected the name of a geometry");
  bad_case("nofile.yaml", NULL, CGRID_ERR_IO, "cannot open case file");
  snprintf(t, sizeof t, "geometries:\n  - {name: a, naca: \"0012\"}\n%s    faces:\n"
                        "      jmax: {type: design, even: 3, smoothing: true}\n", grid);
  bad_case("smooth2d.yaml", t, CGRID_ERR_INVALID_ARG, "face smoothing needs a 3-D grid");
  snprintf(t, sizeof t, "geometries:\n  - {name: a, naca: \"0012\"}\n%s    solver: {method: amg}\n",
           grid);
  bad_case("solver.yaml", t, CGRID_ERR_PARSE,
           "control_grids[0].solver.method: expected one of jacobi, sor, multigrid, got 'amg'");
  snprintf(t, sizeof t,
           "geometries:\n  - {name: a, naca: \"0012\"}\n%s    solver: {mg_omega: 2.5}\n", grid);
  bad_case("mgomega.yaml", t, CGRID_ERR_PARSE,
           "control_grids[0].solver.mg_omega: expected a relaxation factor in (0, 2)");
  snprintf(t, sizeof t,
           "geometries:\n  - {name: a, naca: \"0012\"}\n%s    solver: {mg_precision: half}\n",
           grid);
  bad_case("mgprec.yaml", t, CGRID_ERR_PARSE,
           "control_grids[0].solver.mg_precision: expected one of mixed, double, got 'half'");
}

/* ffd: blocks beside control grids; the PyGeM test through a case file */
static void test_ffd_case(void) {
  char text[1024];
  snprintf(text, sizeof text,
           "geometries:\n  - {name: sphere, file: %s/meshpoints_sphere_orig.npy}\n"
           "ffd:\n  - {name: box, prm: %s/parameters_test_ffd_sphere.prm}\n"
           "  - name: lat\n    control_points: [4, 3, 3]\n    origin: [-70, -60, -50]\n"
           "    length: [100, 100, 100]\n    basis: bspline\n    degree: 2\n",
           CGRID_DATA_DIR, CGRID_DATA_DIR);
  cgrid_case c;
  T_OK(cgrid_case_load(file("ffd.yaml", text), NULL, &c));
  cgrid_model m = cgrid_case_model(c);
  T_OK(cgrid_model_build(m));
  int ndv;
  T_OK(cgrid_model_num_dvs(m, &ndv));
  T_CHECK(ndv == 36 + 108, "FFD case: %d design variables, expected 144", ndv);
  int k;
  T_OK(cgrid_model_find_dv(m, "box.2.0.0.y", &k));
  T_CHECK(k == 12 + 8, "box.2.0.0.y is DV %d, expected 20", k);
  T_OK(cgrid_model_find_dv(m, "lat.3.2.2.z", &k));
  T_CHECK(k == 36 + 2 * 36 + 35, "lat.3.2.2.z is DV %d, expected 143", k);
  cgrid_case_destroy(&c);
}

static void test_algebraic_case(void) {
  const char *text =
      "geometries:\n  - {name: a, naca: \"0012\", points: 41}\n"
      "control_grids:\n  - name: box\n    dims: [11, 7]\n"
      "    box: {lo: [-0.25, -0.3], hi: [1.25, 0.3]}\n"
      "    algebraic:\n      - {name: pitch, kind: twist, center: [0.25, 0]}\n"
      "      - {name: lift, kind: translate, direction: [0, 1]}\n"
      "    faces: {imin: design, imax: design, jmin: design, jmax: design}\n";
  cgrid_case c;
  T_OK(cgrid_case_load(file("alg.yaml", text), NULL, &c));
  cgrid_model m = cgrid_case_model(c);
  T_OK(cgrid_model_build(m));
  int ndv, k;
  T_OK(cgrid_model_num_dvs(m, &ndv));
  T_OK(cgrid_model_find_dv(m, "lift", &k));
  T_CHECK(ndv == 2 && k == 1, "algebraic case: %d DVs, lift is %d", ndv, k);
  double D[2] = {0.0, 0.02};
  T_OK(cgrid_model_deform(m, D, 2));
  cgrid_geometry g;
  T_OK(cgrid_model_find_geometry(m, "a", &g));
  const double *x0, *x;
  cgrid_geometry_coords(g, 0, &x0, NULL);
  cgrid_geometry_coords(g, 1, &x, NULL);
  double e = 0;
  for (int p = 0; p < 41; p++) e = fmax(e, fabs(x[2 * p + 1] - x0[2 * p + 1] - 0.02));
  T_CHECK(e < 1e-11, "algebraic lift is not a translation (%.3e)", e);
  cgrid_case_destroy(&c);
}

int main(void) {
  snprintf(dir, sizeof dir, "/tmp/cgrid-case-XXXXXX");
  if (!mkdtemp(dir)) return 1;
  test_su2_roundtrip();
  test_rae2822();
  test_bad_cases();
  test_ffd_case();
  test_algebraic_case();
  char cmd[300];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  if (!t_failures && system(cmd) != 0) fprintf(stderr, "could not remove %s\n", dir);
  return t_finish("test_case");
}
