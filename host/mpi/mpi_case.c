/* Case files over MPI: every rank loads the case with its own partition of
 * the geometries, and the ranks agree on the outcome (docs/mpi.md). */
#ifdef CGRID_HAVE_MPI
#include <stdio.h>

#include "cgrid_mpi.h"
#include "mpi_impl.h"

cgrid_status cgrid_case_load_mpi(const char *path, const char *device, MPI_Comm comm,
                                 cgrid_case *c) {
  CGRID_CHECK(path && c, CGRID_ERR_INVALID_ARG, "case path or output is NULL");
  *c = NULL;
  int rank, size;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  char dev[256];
  cgrid_status st = CGRID_SUCCESS;
  if (device && *device)
    st = cgrid_mpi_device(device, comm, dev, sizeof dev);
  else /* the case's own device key when $CGRID_DEVICE is not set */
    st = cgrid_mpi_device(NULL, comm, dev, sizeof dev);
  if (!st) st = cgrid_case_load_part(path, *dev ? dev : NULL, rank, size, c);
  st = cgrid_comm_agree(comm, st); /* a rank that failed fails every rank */
  if (!st) st = cgrid_comm_agree(comm, cgrid_model_set_comm(cgrid_case_model(*c), comm));
  if (st) cgrid_case_destroy(c);
  return st;
}

cgrid_status cgrid_case_partition(cgrid_case c, cgrid_geometry geom, int64_t *first,
                                  size_t *total) {
  CGRID_CHECK(first && total, CGRID_ERR_INVALID_ARG, "output is NULL");
  int part;
  CGRID_CALL(cgrid_case_part_of(c, geom, &part, first, total));
  cgrid_geometry_info in;
  CGRID_CALL(cgrid_geometry_get_info(geom, &in));
  if (part == 1) return CGRID_SUCCESS;
  *first = part ? -1 : 0;
  *total = in.npts;
  if (!part) return CGRID_SUCCESS;
  uint64_t n = in.npts;
  cgrid_model m = cgrid_case_model(c);
  size_t nn = (size_t)n;
  CGRID_CALL(cgrid_par_sum_sizes(m, CGRID_SUCCESS, &nn, 1));
  *total = nn;
  return CGRID_SUCCESS;
}
#else
typedef int cgrid_mpi_case_unused; /* ISO C: no empty translation unit */
#endif
