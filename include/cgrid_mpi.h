/* cgrid with MPI: a model spread over the ranks of a communicator
 * (docs/mpi.md). Include this header, not only cgrid.h, to use it; the
 * library has these functions when it was built with CGRID_WITH_MPI (the
 * macro CGRID_HAVE_MPI is then defined by the build).
 *
 * Distribution: every rank holds its own points of every geometry (the
 * geometry is the union of the ranks' points) and the whole of every
 * control grid and its table. Deformation, JVP and the Jacobian are local
 * (a rank gets its own points, its own rows); the VJP sums the ranks'
 * partial gradients in rank order; the tables are solved column-split over
 * the ranks and shared. A table of at least CGRID_MPI_TABLE_REPLICATE_BYTES
 * (default 64 MiB; 0: every table) is not shared but kept by columns: then
 * deformation, JVP and the Jacobian also communicate (the ranks' partial
 * fields summed in rank order) and cgrid_grid_table refuses. Calls that
 * communicate (build, VJP, fit, the MPI case load; deformation, JVP and
 * Jacobian in that mode) are collective: every rank of the communicator
 * makes them, in the same order. An error on one rank inside such a call is returned on
 * every rank, with the failing rank and its message. */
#ifndef CGRID_MPI_H
#define CGRID_MPI_H

#include <mpi.h>

#include "cgrid.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Spread model m over comm (duplicated; the caller keeps comm). Before
 *  cgrid_model_prepare / cgrid_model_build. With one rank the model works
 *  exactly as without a communicator. */
CGRID_EXPORT cgrid_status cgrid_model_set_comm(cgrid_model m, MPI_Comm comm);
/** Rank and size of the model's communicator (0 and 1 without one). */
CGRID_EXPORT cgrid_status cgrid_model_comm_rank(cgrid_model m, int *rank, int *size);
/** Communication the model has done so far: seconds spent in MPI calls,
 *  bytes this rank sent, and the number of collective calls. */
CGRID_EXPORT cgrid_status cgrid_model_comm_stats(cgrid_model m, double *seconds, uint64_t *bytes,
                                                 uint64_t *calls);
/** A device name for this rank: spec (NULL: $CGRID_DEVICE, then "") with
 *  "%l" replaced by the node-local rank (MPI_Comm_split_type shared) and
 *  "%r" by the rank in comm. A result that is a plain number is taken
 *  modulo the number of OpenCL devices (round robin over a node's GPUs).
 *  Collective. */
CGRID_EXPORT cgrid_status cgrid_mpi_device(const char *spec, MPI_Comm comm, char *out, size_t n);
/** cgrid_case_load on every rank of comm (collective): the device through
 *  cgrid_mpi_device, the model spread over comm, and every geometry
 *  partitioned (its `partition:` key; default `block` with several ranks).
 *  A failure on any rank (e.g. a partition file it cannot open) fails the
 *  load on every rank, with that rank's message. */
CGRID_EXPORT cgrid_status cgrid_case_load_mpi(const char *path, const char *device, MPI_Comm comm,
                                              cgrid_case *c);
/** Where this rank's points of geom sit in the whole geometry: a block
 *  partition gives *first, the index of its first point among all points
 *  (they are consecutive), and *total, the geometry's point count; a
 *  partition by files (each rank its own file) gives *first = -1 and
 *  *total = the sum of the ranks' counts. Collective. */
CGRID_EXPORT cgrid_status cgrid_case_partition(cgrid_case c, cgrid_geometry geom, int64_t *first,
                                               size_t *total);

#ifdef __cplusplus
}
#endif
#endif /* CGRID_MPI_H */
