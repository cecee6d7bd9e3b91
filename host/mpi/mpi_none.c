/* The model's MPI hooks in a build without MPI: one process, nothing to
 * share (host/mpi/mpi_impl.h). */
#ifndef CGRID_HAVE_MPI
#include "mpi_impl.h"

int cgrid_par_rank(const struct cgrid_model_s *m) {
  return 0;
}
int cgrid_par_size(const struct cgrid_model_s *m) {
  return 1;
}
void cgrid_par_free(struct cgrid_model_s *m) {}
cgrid_status cgrid_par_agree(struct cgrid_model_s *m, cgrid_status st) {
  return st;
}
cgrid_status cgrid_par_all(struct cgrid_model_s *m, cgrid_status st, int *flag) {
  return st;
}
cgrid_status cgrid_par_max_int(struct cgrid_model_s *m, cgrid_status st, int *n) {
  return st;
}
cgrid_status cgrid_par_or_bytes(struct cgrid_model_s *m, cgrid_status st, unsigned char *a,
                                size_t n) {
  return st;
}
cgrid_status cgrid_par_sum_sizes(struct cgrid_model_s *m, cgrid_status st, size_t *a, size_t n) {
  return st;
}
cgrid_status cgrid_par_sum(struct cgrid_model_s *m, cgrid_status st, double *a, size_t n) {
  return st;
}
void cgrid_par_cols(struct cgrid_model_s *m, int nnz, int *lo, int *hi) {
  *lo = 0;
  *hi = nnz;
}
cgrid_status cgrid_par_table_share(struct cgrid_model_s *m, cgrid_status st, double *table,
                                   size_t nn, size_t ncol, const int *cols, int nnz) {
  return st;
}
int cgrid_par_keep_cols(struct cgrid_model_s *m, size_t table_bytes) {
  return 0;
}
cgrid_status cgrid_par_table_keep(struct cgrid_model_s *m, cgrid_status st, struct cgrid_grid_s *g,
                                  const int *cols, int nnz) {
  return st ? st : CGRID_ERR(CGRID_ERR_STATE, "built without MPI");
}
cgrid_status cgrid_par_cols_field(struct cgrid_model_s *m, struct cgrid_grid_s *g,
                                  const double *v) {
  return CGRID_ERR(CGRID_ERR_STATE, "built without MPI");
}
cgrid_status cgrid_par_cols_vjp(struct cgrid_model_s *m, cgrid_status st, struct cgrid_grid_s *g,
                                double *gnode, double *gcol) {
  return st ? st : CGRID_ERR(CGRID_ERR_STATE, "built without MPI");
}
cgrid_status cgrid_par_fit(struct cgrid_model_s *m, struct cgrid_geometry_s *geom,
                           const double *target, size_t ntarget, const cgrid_fit_opts *opts,
                           double *D, size_t ndv, cgrid_fit_info *info) {
  return CGRID_ERR(CGRID_ERR_STATE, "built without MPI");
}
#else
typedef int cgrid_mpi_none_unused; /* ISO C: no empty translation unit */
#endif
