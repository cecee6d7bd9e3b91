/* The model over MPI ranks (docs/mpi.md): one JSON line per measurement.
 *   mpirun -n P bench_mpi weak   NPTS NV   points and design variables per rank fixed
 *   mpirun -n P bench_mpi strong NPTS NV   totals fixed, split over the ranks
 * A 2-D box grid (65 x 65 nodes) with NV evenly spaced design variables on
 * each of its two design faces per rank (weak) or in all (strong); each
 * rank's points lie at random in the grid. Reported: the table build, one
 * deform, one VJP (medians over $CGRID_BENCH_SAMPLES), and of the VJP the
 * time in MPI calls and the bytes a rank sends: the gradient of ndv values,
 * whatever the number of points. "oversubscribed": more ranks than cores. */
#include <mpi.h>
#include <unistd.h>

#include "bench_util.h"
#include "cgrid_mpi.h"

#define OK(call)                                                         \
  do {                                                                   \
    cgrid_status s_ = (call);                                            \
    if (s_) {                                                            \
      fprintf(stderr, "bench_mpi: %s: %s\n", #call, cgrid_last_error()); \
      MPI_Abort(MPI_COMM_WORLD, 1);                                      \
    }                                                                    \
  } while (0)

int main(int argc, char **argv) {
  MPI_Init(&argc, &argv);
  int rank, size;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  const char *mode = argc > 1 ? argv[1] : "weak";
  long npts = argc > 2 ? atol(argv[2]) : 20000, nv = argc > 3 ? atol(argv[3]) : 16;
  int weak = strcmp(mode, "strong") != 0;
  long my_pts = weak ? npts : npts / size + (rank < npts % size);
  int face_nv = (int)(weak ? nv * size : nv);
  char dev[64];
  OK(cgrid_mpi_device(NULL, MPI_COMM_WORLD, dev, sizeof dev));
  cgrid_context ctx;
  OK(cgrid_context_create(*dev ? dev : NULL, &ctx));
  cgrid_model m;
  OK(cgrid_model_create(ctx, &m));
  OK(cgrid_model_set_comm(m, MPI_COMM_WORLD));
  OK(cgrid_model_set_table_cache(m, 0));
  int n[2] = {65, 65};
  double lo[2] = {0, 0}, hi[2] = {1, 1};
  cgrid_grid g;
  OK(cgrid_grid_create_box(m, "box", 2, n, lo, hi, NULL, &g));
  OK(cgrid_grid_set_face_even(g, CGRID_JMIN, face_nv));
  OK(cgrid_grid_set_face_even(g, CGRID_JMAX, face_nv));
  double *x = malloc(2 * my_pts * sizeof(double)), *u = malloc(2 * my_pts * sizeof(double));
  srand(1234 + rank);
  for (long p = 0; p < 2 * my_pts; p++) {
    x[p] = 0.01 + 0.98 * rand() / (double)RAND_MAX;
    u[p] = rand() / (double)RAND_MAX - 0.5;
  }
  cgrid_geometry geom;
  OK(cgrid_geometry_create(m, "points", 2, (size_t)my_pts, x, 2 * (size_t)my_pts, &geom));
  OK(cgrid_model_associate(m, g, geom, 1));
  MPI_Barrier(MPI_COMM_WORLD);
  double t0 = MPI_Wtime(), c0;
  OK(cgrid_model_build(m));
  double build = MPI_Wtime() - t0, build_comm;
  OK(cgrid_model_comm_stats(m, &build_comm, NULL, NULL));
  int ndv;
  OK(cgrid_model_num_dvs(m, &ndv));
  double *D = calloc(ndv, sizeof(double)), *grad = calloc(ndv, sizeof(double));
  for (int k = 0; k < ndv; k++) D[k] = 0.001 * (k % 7);
  const int ns = b_samples();
  double td[64], tv[64], tc[64];
  uint64_t b0, b1;
  const double *uu = u;
  for (int s = 0; s < ns && s < 64; s++) {
    MPI_Barrier(MPI_COMM_WORLD);
    t0 = MPI_Wtime();
    OK(cgrid_model_deform(m, D, ndv));
    td[s] = MPI_Wtime() - t0;
    MPI_Barrier(MPI_COMM_WORLD);
    OK(cgrid_model_comm_stats(m, &c0, &b0, NULL));
    t0 = MPI_Wtime();
    OK(cgrid_model_vjp(m, 1, &geom, &uu, grad, ndv));
    tv[s] = MPI_Wtime() - t0;
    double c1;
    OK(cgrid_model_comm_stats(m, &c1, &b1, NULL));
    tc[s] = c1 - c0;
  }
  int nsm = ns < 64 ? ns : 64;
  double vjp = b_median(tv, nsm), comm = b_median(tc, nsm), def = b_median(td, nsm);
  /* the slowest rank's times */
  double t[4] = {build, def, vjp, comm};
  MPI_Allreduce(MPI_IN_PLACE, t, 4, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  long cores = sysconf(_SC_NPROCESSORS_ONLN);
  long total_pts = my_pts;
  MPI_Allreduce(MPI_IN_PLACE, &total_pts, 1, MPI_LONG, MPI_SUM, MPI_COMM_WORLD);
  if (rank == 0)
    printf(
        "{\"bench\": \"mpi\", \"mode\": \"%s\", \"ranks\": %d, \"cores\": %ld, "
        "\"oversubscribed\": %s, \"device\": \"%s\", \"points\": %ld, \"points_per_rank\": %ld, "
        "\"ndv\": %d, \"build_s\": %.4f, \"build_comm_s\": %.4f, \"deform_s\": %.6f, "
        "\"vjp_s\": %.6f, \"vjp_comm_s\": %.6f, \"vjp_comm_bytes\": %llu, \"samples\": %d}\n",
        mode, size, cores, size > cores ? "true" : "false", cgrid_context_device_name(ctx),
        total_pts, my_pts, ndv, t[0], build_comm, t[1], t[2], t[3], (unsigned long long)(b1 - b0),
        nsm);
  free(x), free(u), free(D), free(grad);
  cgrid_model_destroy(&m);
  cgrid_context_destroy(&ctx);
  MPI_Finalize();
  return 0;
}
