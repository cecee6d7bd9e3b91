/* The model's hooks into MPI (host/mpi*.c). Without MPI, or with no
 * communicator of more than one rank, each hook does nothing and returns
 * its status argument, so that host/model/model.c reads the same either way. */
#ifndef CGRID_MPI_IMPL_H
#define CGRID_MPI_IMPL_H

#include "model_impl.h"

/* rank and size of the model's communicator (0 and 1 without one) */
int cgrid_par_rank(const struct cgrid_model_s *m);
int cgrid_par_size(const struct cgrid_model_s *m);
void cgrid_par_free(struct cgrid_model_s *m);
/* st agreed over the ranks: the first failing rank's status and message
 * on every rank */
cgrid_status cgrid_par_agree(struct cgrid_model_s *m, cgrid_status st);
/* *flag AND-ed over the ranks, after agreeing on st */
cgrid_status cgrid_par_all(struct cgrid_model_s *m, cgrid_status st, int *flag);
/* a[0..n) OR-ed (bytes) or summed (counts) over the ranks, after agreeing
 * on st */
cgrid_status cgrid_par_or_bytes(struct cgrid_model_s *m, cgrid_status st, unsigned char *a,
                                size_t n);
cgrid_status cgrid_par_sum_sizes(struct cgrid_model_s *m, cgrid_status st, size_t *a, size_t n);
/* a[0..n) summed over the ranks in rank order (the same bits on every
 * rank, for a given rank count), after agreeing on st */
cgrid_status cgrid_par_sum(struct cgrid_model_s *m, cgrid_status st, double *a, size_t n);
/* The table columns cols[*lo..*hi) of nnz this rank solves. */
void cgrid_par_cols(struct cgrid_model_s *m, int nnz, int *lo, int *hi);
/* After each rank solved its columns of a node-major table (nn x ncol):
 * every rank's columns to every rank; agrees on st first. */
cgrid_status cgrid_par_table_share(struct cgrid_model_s *m, cgrid_status st, double *table,
                                   size_t nn, size_t ncol, const int *cols, int nnz);
/* Keep-columns mode (docs/mpi.md): 1 when a table of this many bytes stays
 * split over the ranks (CGRID_MPI_TABLE_REPLICATE_BYTES), the same on
 * every rank; 0 without several ranks. */
int cgrid_par_keep_cols(struct cgrid_model_s *m, size_t table_bytes);
/* In place of cgrid_par_table_share in that mode: g->table (nn x ncol)
 * shrunk to this rank's solved columns cols[lo..hi) (g->keep, g->nkeep),
 * g->tf_u allocated; agrees on st first. */
cgrid_status cgrid_par_table_keep(struct cgrid_model_s *m, cgrid_status st, struct cgrid_grid_s *g,
                                  const int *cols, int nnz);
/* The full field T v of a keep-columns grid into g->tf_u: each rank's
 * columns' part, summed in rank order. */
cgrid_status cgrid_par_cols_field(struct cgrid_model_s *m, struct cgrid_grid_s *g, const double *v);
/* gcol[p] += (T^T gnode)[p] over this rank's columns, after summing
 * gnode (nnodes*dim, NULL: zero; overwritten) over the ranks in rank order;
 * agrees on st first. Every rank calls it for every keep-columns grid. */
cgrid_status cgrid_par_cols_vjp(struct cgrid_model_s *m, cgrid_status st, struct cgrid_grid_s *g,
                                double *gnode, double *gcol);
/* the largest *n over the ranks, after agreeing on st */
cgrid_status cgrid_par_max_int(struct cgrid_model_s *m, cgrid_status st, int *n);
/* host/model/fit.c for host/mpi/mpi_fit.c: how many singular values the unbounded
 * fit keeps, and the spectral part of the fit's info (VT is overwritten) */
int cgrid_fit_kept(size_t k, const double *S, const cgrid_fit_opts *o, double *rcond);
cgrid_status cgrid_fit_spectrum(size_t k, size_t n, const double *S, double *VT, double rcond,
                                int kept, cgrid_fit_info *info);
/* the distributed least-squares fit (host/mpi/mpi_fit.c) */
cgrid_status cgrid_par_fit(struct cgrid_model_s *m, struct cgrid_geometry_s *geom,
                           const double *target, size_t ntarget, const cgrid_fit_opts *opts,
                           double *D, size_t ndv, cgrid_fit_info *info);

#ifdef CGRID_HAVE_MPI
#include <mpi.h>
/* st agreed over comm, without a model (a case load) */
cgrid_status cgrid_comm_agree(MPI_Comm comm, cgrid_status st);
#endif

#endif
