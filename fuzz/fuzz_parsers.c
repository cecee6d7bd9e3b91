/* libFuzzer harnesses for every text (and binary) parser: the bytes go to
 * a scratch file and through the reader; any crash, leak or sanitizer
 * report is a bug. Built once per target of fuzz/targets.txt with
 * -DFUZZ_TARGET="name" -DFUZZ_<NAME>: yaml, dv, prm, or a format name. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cgrid.h"

static char path[256];

static const char *scratch(const uint8_t *data, size_t size, const char *ext) {
  if (!path[0]) snprintf(path, sizeof path, "/tmp/cgrid-fuzz-%d.%s", (int)getpid(), ext);
  FILE *f = fopen(path, "wb");
  if (!f) abort();
  fwrite(data, 1, size, f);
  fclose(f);
  return path;
}

#if defined(FUZZ_YAML) || defined(FUZZ_DV) || defined(FUZZ_PRM)
static cgrid_context ctx;
#endif
#ifdef FUZZ_DV
static cgrid_model model;
static void setup_model(void) {
  cgrid_context_create("ref", &ctx);
  cgrid_model_create(ctx, &model);
  double af[2 * 41];
  cgrid_naca4("0012", 41, af);
  cgrid_geometry g;
  cgrid_geometry_create(model, "a", 2, 41, af, 82, &g);
  int n[2] = {5, 4};
  double lo[2] = {-0.5, -0.5}, hi[2] = {1.5, 0.5};
  cgrid_grid grid;
  cgrid_grid_create_box(model, "box", 2, n, lo, hi, NULL, &grid);
  cgrid_grid_set_face_even(grid, CGRID_JMAX, 3);
  cgrid_model_associate(model, grid, g, 1);
  if (cgrid_model_prepare(model)) abort();
}
#endif

static void read_mesh(const uint8_t *data, size_t size, cgrid_format fmt, const char *ext) {
  cgrid_mesh m = NULL;
  if (cgrid_mesh_read(scratch(data, size, ext), fmt, 0, &m) == CGRID_SUCCESS) {
    cgrid_mesh_info in;
    cgrid_mesh_get_info(m, &in);
    if (in.npts == 0) abort(); /* a successful read has points */
  }
  cgrid_mesh_destroy(&m);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
#if defined(FUZZ_PRM)
  if (!ctx && cgrid_context_create("ref", &ctx)) abort();
  cgrid_model m = NULL;
  if (cgrid_model_create(ctx, &m)) abort();
  double mu[3 * 8];
  cgrid_ffd f;
  cgrid_ffd_read_prm(m, "box", scratch(data, size, "prm"), &f, NULL, 0);
  cgrid_ffd_read_prm(m, "box2", path, &f, mu, sizeof mu / sizeof mu[0]);
  cgrid_model_destroy(&m);
#elif defined(FUZZ_YAML)
  cgrid_case c = NULL;
  if (cgrid_case_load(scratch(data, size, "yaml"), "ref", &c) == CGRID_SUCCESS)
    cgrid_model_prepare(cgrid_case_model(c));
  cgrid_case_destroy(&c);
#elif defined(FUZZ_DV)
  if (!model) setup_model();
  double D[8];
  int ndv = 0;
  cgrid_model_num_dvs(model, &ndv);
  cgrid_model_read_dv(model, scratch(data, size, "dv"), D, (size_t)ndv);
#elif defined(FUZZ_TARGET) /* a file format of the table, by its name */
  static cgrid_format fmt;
  if (!fmt && (fmt = cgrid_format_from_name(FUZZ_TARGET)) == CGRID_FMT_AUTO) abort();
  read_mesh(data, size, fmt, FUZZ_TARGET);
#else
#error "define FUZZ_TARGET (fuzz/targets.txt)"
#endif
  return 0;
}
