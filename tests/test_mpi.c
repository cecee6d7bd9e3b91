/* Distributed model (docs/mpi.md) against the serial one, run by mpirun
 * with 1 to 4 ranks: every rank loads a case twice, whole (no
 * communicator) and as its block of every geometry (cgrid_case_load_mpi),
 * and compares the tables, its points' deformation, JVP and Jacobian rows,
 * the VJP (also bit for bit from one call to the next) and the fit. Cases:
 * tests/mpi/naca2d.yaml (2-D, fixed points) and tests/mpi/sphere3d.yaml
 * (3-D, two grids). Tolerance: 1e-12 relative to the largest value
 * compared (the tables and deformations are in fact bit-equal: the column
 * split runs every share for as many cycles as the serial solve). Run
 * again as test_mpi_cols_N with CGRID_MPI_TABLE_REPLICATE_BYTES=0: every
 * table stays split by columns, the fields and node gradients are summed
 * over the ranks, and the same results are held to the same tolerance. */
#include <mpi.h>

#include "cgrid_mpi.h"
#include "test_util.h"

#define TOL 1e-12

static int rank, size;
static int keep_cols; /* CGRID_MPI_TABLE_REPLICATE_BYTES=0 with several ranks */

static void cmp(const char *what, const char *cs, const double *a, const double *b, size_t n) {
  double d = t_max_rel_diff(a, b, n);
  T_CHECK(d <= TOL, "%s: %s on rank %d of %d differs from the serial run by %.3e (rel.)", cs, what,
          rank, size, d);
}

static void run_case(const char *file) {
  char path[4096];
  snprintf(path, sizeof path, "%s/tests/mpi/%s", CGRID_SOURCE_DIR, file);
  cgrid_case cs, cd;
  T_OK(cgrid_case_load(path, NULL, &cs));
  T_OK(cgrid_case_load_mpi(path, NULL, MPI_COMM_WORLD, &cd));
  cgrid_model ms = cgrid_case_model(cs), md = cgrid_case_model(cd);
  int r, s;
  T_OK(cgrid_model_comm_rank(md, &r, &s));
  T_CHECK(r == rank && s == size, "comm rank %d size %d", r, s);
  T_OK(cgrid_model_build(ms));
  T_OK(cgrid_model_build(md));
  int ngrids, ndv, ndv2;
  T_OK(cgrid_model_num_grids(ms, &ngrids));
  T_OK(cgrid_model_num_dvs(ms, &ndv));
  T_OK(cgrid_model_num_dvs(md, &ndv2));
  T_CHECK(ndv == ndv2, "%d and %d design variables", ndv, ndv2);
  for (int i = 0; i < ngrids; i++) { /* tables: whole on every rank */
    cgrid_grid gs, gd;
    const double *Ts, *Td;
    size_t nn;
    int nc;
    T_OK(cgrid_model_grid_at(ms, i, &gs));
    T_OK(cgrid_model_grid_at(md, i, &gd));
    T_OK(cgrid_grid_table(gs, &Ts, &nn, &nc));
    if (keep_cols) { /* split by columns: no rank holds the whole table */
      T_CHECK(cgrid_grid_table(gd, &Td, NULL, NULL) == CGRID_ERR_STATE,
              "%s: grid %d: a whole table in keep-columns mode", file, i);
      continue;
    }
    T_OK(cgrid_grid_table(gd, &Td, NULL, NULL));
    cgrid_grid_info gi;
    T_OK(cgrid_grid_get_info(gs, &gi));
    cmp("table", file, Td, Ts, nn * (size_t)nc * (size_t)gi.dim);
  }
  cgrid_geometry geos, geod;
  T_OK(cgrid_model_geometry_at(ms, 0, &geos));
  T_OK(cgrid_model_geometry_at(md, 0, &geod));
  cgrid_geometry_info is, id;
  T_OK(cgrid_geometry_get_info(geos, &is));
  T_OK(cgrid_geometry_get_info(geod, &id));
  int64_t first;
  size_t total;
  T_OK(cgrid_case_partition(cd, geod, &first, &total));
  T_CHECK(total == is.npts && first >= 0 && (size_t)first + id.npts <= total,
          "partition: first %lld, %zu of %zu points", (long long)first, id.npts, is.npts);
  size_t ns = is.npts * is.dim, nl = id.npts * id.dim, off = (size_t)first * is.dim;
  double *D = calloc(ndv, sizeof(double)), *g1 = calloc(ndv, sizeof(double)),
         *g2 = calloc(ndv, sizeof(double)), *gs = calloc(ndv, sizeof(double)),
         *u = calloc(ns, sizeof(double)), *js = calloc(ns, sizeof(double)),
         *jd = calloc(nl + 1, sizeof(double)), *Js = calloc(ns * ndv, sizeof(double)),
         *Jd = calloc(nl * ndv + 1, sizeof(double)), *Ds = calloc(ndv, sizeof(double)),
         *Dd = calloc(ndv, sizeof(double)), *target = calloc(ns, sizeof(double));
  for (int k = 0; k < ndv; k++) D[k] = 0.02 * sin(1.3 * k + 0.4) * (is.dim == 3 ? 50 : 1);
  for (size_t q = 0; q < ns; q++) u[q] = cos(0.37 * (double)q);
  /* deformation */
  const double *xs, *xd;
  T_OK(cgrid_model_deform(ms, D, ndv));
  T_OK(cgrid_model_deform(md, D, ndv));
  T_OK(cgrid_geometry_coords(geos, 1, &xs, NULL));
  T_OK(cgrid_geometry_coords(geod, 1, &xd, NULL));
  cmp("deformation", file, xd, xs + off, nl);
  memcpy(target, xs, ns * sizeof(double)); /* a shape some D makes */
  /* JVP and Jacobian rows */
  T_OK(cgrid_model_jvp(ms, geos, D, ndv, js, ns));
  T_OK(cgrid_model_jvp(md, geod, D, ndv, jd, nl));
  cmp("JVP", file, jd, js + off, nl);
  T_OK(cgrid_model_jacobian(ms, geos, Js, ns * ndv));
  T_OK(cgrid_model_jacobian(md, geod, Jd, nl * ndv));
  cmp("Jacobian rows", file, Jd, Js + off * ndv, nl * ndv);
  /* VJP: the serial one on the whole seed, the ranks' on their rows */
  const double *us = u, *ud = u + off;
  T_OK(cgrid_model_vjp(ms, 1, &geos, &us, gs, ndv));
  T_OK(cgrid_model_vjp(md, 1, &geod, &ud, g1, ndv));
  T_OK(cgrid_model_vjp(md, 1, &geod, &ud, g2, ndv));
  cmp("VJP", file, g1, gs, ndv);
  T_CHECK(!memcmp(g1, g2, ndv * sizeof(double)), "%s: VJP differs between two calls", file);
  /* the same bits on every rank */
  double *all = calloc((size_t)ndv * size, sizeof(double));
  MPI_Allgather(g1, ndv, MPI_DOUBLE, all, ndv, MPI_DOUBLE, MPI_COMM_WORLD);
  for (int q = 0; q < size; q++)
    T_CHECK(!memcmp(all + (size_t)q * ndv, g1, ndv * sizeof(double)),
            "%s: VJP of rank %d differs from rank %d's", file, q, rank);
  free(all);
  /* fit: the serial SVD of J against the ranks' TSQR */
  cgrid_fit_opts o;
  cgrid_fit_opts_default(&o);
  cgrid_fit_info fs, fd;
  T_OK(cgrid_model_fit(ms, geos, target, ns, &o, Ds, ndv, &fs));
  T_OK(cgrid_model_fit(md, geod, target + off, nl, &o, Dd, ndv, &fd));
  cmp("fit", file, Dd, Ds, ndv);
  T_CHECK(fs.rank == fd.rank && fs.kept == fd.kept, "%s: fit rank %d/%d kept %d/%d", file, fs.rank,
          fd.rank, fs.kept, fd.kept);
  T_CHECK(t_close(fs.cond, fd.cond, 1e-8, 0), "%s: condition %.17g vs %.17g", file, fs.cond,
          fd.cond);
  T_CHECK(t_close(fs.rms, fd.rms, 1e-6, 1e-12), "%s: fit rms %.17g vs %.17g", file, fs.rms, fd.rms);
  double sec;
  uint64_t bytes, calls;
  T_OK(cgrid_model_comm_stats(md, &sec, &bytes, &calls));
  T_CHECK(size == 1 || calls > 0, "no collective calls counted with %d ranks", size);
  free(D), free(g1), free(g2), free(gs), free(u), free(js), free(jd), free(Js), free(Jd);
  free(Ds), free(Dd), free(target);
  cgrid_case_destroy(&cd);
  cgrid_case_destroy(&cs);
}

int main(int argc, char **argv) {
  MPI_Init(&argc, &argv);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const char *rb = getenv("CGRID_MPI_TABLE_REPLICATE_BYTES");
  keep_cols = size > 1 && rb && !strcmp(rb, "0");
  run_case("naca2d.yaml");
  run_case("sphere3d.yaml");
  int bad = t_failures;
  MPI_Allreduce(MPI_IN_PLACE, &bad, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
  MPI_Finalize();
  return bad ? 1 : 0;
}
