/* The model over an MPI communicator: agreement on errors, deterministic
 * sums, the column split of the tables (docs/mpi.md). Every collective
 * here carries the callers' status, so that a rank that failed still
 * takes part and every rank returns the first failing rank's error. */
#ifdef CGRID_HAVE_MPI
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cgrid_mpi.h"
#include "mpi_impl.h"

struct cgrid_par_s {
  MPI_Comm comm;
  int rank, size;
  int rot;             /* rank that gets the next grid's first column chunk */
  cgrid_status failed; /* a collective call failed (par_ints) */
  double seconds;      /* in MPI calls */
  uint64_t bytes, calls;
};

#define PAR(m) ((m)->par && (m)->par->size > 1 ? (m)->par : NULL)
#define TIMED(p, nbytes, call)        \
  do {                                \
    double t_ = MPI_Wtime();          \
    call;                             \
    (p)->seconds += MPI_Wtime() - t_; \
    (p)->bytes += (uint64_t)(nbytes); \
    (p)->calls++;                     \
  } while (0)

cgrid_status cgrid_model_set_comm(cgrid_model m, MPI_Comm comm) {
  CGRID_CHECK(m != NULL, CGRID_ERR_INVALID_ARG, "model is NULL");
  CGRID_CHECK(!m->prepared, CGRID_ERR_STATE, "model is prepared; set its communicator before");
  int init = 0;
  MPI_Initialized(&init);
  CGRID_CHECK(init, CGRID_ERR_STATE, "MPI is not initialized (call MPI_Init first)");
  struct cgrid_par_s *p;
  CGRID_CALL(cgrid_calloc(1, sizeof *p, &p));
  if (MPI_Comm_dup(comm, &p->comm) != MPI_SUCCESS) {
    free(p);
    return CGRID_ERR(CGRID_ERR_INVALID_ARG, "MPI_Comm_dup of the model's communicator failed");
  }
  MPI_Comm_rank(p->comm, &p->rank);
  MPI_Comm_size(p->comm, &p->size);
  cgrid_par_free(m);
  m->par = p;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_comm_rank(cgrid_model m, int *rank, int *size) {
  CGRID_CHECK(m && rank && size, CGRID_ERR_INVALID_ARG, "model or output is NULL");
  *rank = cgrid_par_rank(m);
  *size = cgrid_par_size(m);
  return CGRID_SUCCESS;
}

cgrid_status cgrid_model_comm_stats(cgrid_model m, double *seconds, uint64_t *bytes,
                                    uint64_t *calls) {
  CGRID_CHECK(m != NULL, CGRID_ERR_INVALID_ARG, "model is NULL");
  if (seconds) *seconds = m->par ? m->par->seconds : 0;
  if (bytes) *bytes = m->par ? m->par->bytes : 0;
  if (calls) *calls = m->par ? m->par->calls : 0;
  return CGRID_SUCCESS;
}

int cgrid_par_rank(const struct cgrid_model_s *m) {
  return m->par ? m->par->rank : 0;
}
int cgrid_par_size(const struct cgrid_model_s *m) {
  return m->par ? m->par->size : 1;
}

void cgrid_par_free(struct cgrid_model_s *m) {
  if (!m->par) return;
  int fin = 0;
  MPI_Finalized(&fin);
  if (!fin) MPI_Comm_free(&m->par->comm);
  free(m->par);
  m->par = NULL;
}

/* The one collective every hook starts with: each rank's status and one
 * value to every rank (all[2r], all[2r+1]). A rank that failed still calls
 * it, wherever it was, so the ranks meet here; the first failing rank then
 * sends its message and every rank returns it. After a failure the model's
 * communicator stays failed: later hooks return at once, without
 * communicating, so that ranks that learnt of it at different hooks do not
 * wait for one another. */
static cgrid_status par_ints(struct cgrid_par_s *p, cgrid_status st, int v, int **all) {
  *all = NULL;
  if (p->failed) return st ? st : CGRID_ERR(p->failed, "an earlier collective call failed");
  int mine[2] = {(int)st, v}, *a = malloc(2 * (size_t)p->size * sizeof(int));
  if (!a) MPI_Abort(p->comm, 1); /* cannot take part: end every rank, never a hang */
  TIMED(p, sizeof mine, MPI_Allgather(mine, 2, MPI_INT, a, 2, MPI_INT, p->comm));
  int r = 0;
  while (r < p->size && !a[2 * r]) r++;
  if (r == p->size) {
    *all = a;
    return CGRID_SUCCESS;
  }
  char msg[1024];
  snprintf(msg, sizeof msg, "%s", cgrid_last_error());
  TIMED(p, sizeof msg, MPI_Bcast(msg, (int)sizeof msg, MPI_CHAR, r, p->comm));
  p->failed = (cgrid_status)a[2 * r];
  free(a);
  if (st) return st; /* its own message stands */
  return CGRID_ERR(p->failed, "rank %d of %d failed: %s", r, p->size, msg);
}

static cgrid_status par_agree(struct cgrid_par_s *p, cgrid_status st) {
  int *all;
  st = par_ints(p, st, 0, &all);
  free(all);
  return st;
}

cgrid_status cgrid_comm_agree(MPI_Comm comm, cgrid_status st) {
  struct cgrid_par_s p = {.comm = comm};
  MPI_Comm_rank(comm, &p.rank);
  MPI_Comm_size(comm, &p.size);
  return p.size > 1 ? par_agree(&p, st) : st;
}

cgrid_status cgrid_par_agree(struct cgrid_model_s *m, cgrid_status st) {
  struct cgrid_par_s *p = PAR(m);
  return p ? par_agree(p, st) : st;
}

/* the values of every rank combined: and (op 0) or max (op 1) */
static cgrid_status par_combine(struct cgrid_par_s *p, cgrid_status st, int op, int *v) {
  int *all;
  CGRID_CALL(par_ints(p, st, *v, &all));
  int out = all[1];
  for (int r = 1; r < p->size; r++)
    out = op ? (all[2 * r + 1] > out ? all[2 * r + 1] : out) : out && all[2 * r + 1];
  free(all);
  *v = out;
  return CGRID_SUCCESS;
}

cgrid_status cgrid_par_all(struct cgrid_model_s *m, cgrid_status st, int *flag) {
  struct cgrid_par_s *p = PAR(m);
  *flag = *flag != 0;
  return p ? par_combine(p, st, 0, flag) : st;
}

cgrid_status cgrid_par_max_int(struct cgrid_model_s *m, cgrid_status st, int *n) {
  struct cgrid_par_s *p = PAR(m);
  return p ? par_combine(p, st, 1, n) : st;
}

cgrid_status cgrid_par_or_bytes(struct cgrid_model_s *m, cgrid_status st, unsigned char *a,
                                size_t n) {
  struct cgrid_par_s *p = PAR(m);
  if (!p || (st = par_agree(p, st))) return st;
  CGRID_CHECK(n < (size_t)1 << 31, CGRID_ERR_INVALID_ARG, "%zu flags exceed one MPI message", n);
  TIMED(p, n, MPI_Allreduce(MPI_IN_PLACE, a, (int)n, MPI_UNSIGNED_CHAR, MPI_BOR, p->comm));
  return CGRID_SUCCESS;
}

cgrid_status cgrid_par_sum_sizes(struct cgrid_model_s *m, cgrid_status st, size_t *a, size_t n) {
  struct cgrid_par_s *p = PAR(m);
  if (!p || (st = par_agree(p, st))) return st;
  uint64_t *v;
  CGRID_CALL(cgrid_calloc(n ? n : 1, sizeof *v, &v));
  for (size_t i = 0; i < n; i++) v[i] = a[i];
  TIMED(p, n * 8, MPI_Allreduce(MPI_IN_PLACE, v, (int)n, MPI_UINT64_T, MPI_SUM, p->comm));
  for (size_t i = 0; i < n; i++) a[i] = (size_t)v[i];
  free(v);
  return CGRID_SUCCESS;
}

/* Every rank's a to every rank, then summed in rank order: MPI_SUM would
 * leave the order to the library. */
cgrid_status cgrid_par_sum(struct cgrid_model_s *m, cgrid_status st, double *a, size_t n) {
  struct cgrid_par_s *p = PAR(m);
  if (!p || (st = par_agree(p, st))) return st;
  double *all;
  CGRID_CHECK(n < (size_t)1 << 31, CGRID_ERR_INVALID_ARG, "%zu values exceed one MPI message", n);
  st = cgrid_calloc(n * (size_t)p->size + 1, sizeof(double), &all);
  if ((st = par_agree(p, st))) return st;
  TIMED(p, n * sizeof(double),
        MPI_Allgather(a, (int)n, MPI_DOUBLE, all, (int)n, MPI_DOUBLE, p->comm));
  for (size_t i = 0; i < n; i++) {
    double s = all[i];
    for (int r = 1; r < p->size; r++) s += all[r * n + i];
    a[i] = s;
  }
  free(all);
  return CGRID_SUCCESS;
}

/* Rank r's chunk of nnz equal-cost columns: equal shares, the extra
 * columns of one grid on the ranks after those that had the last grid's. */
static void chunk(const struct cgrid_par_s *p, int r, int nnz, int *lo, int *hi) {
  int q = (r - p->rot + p->size) % p->size, base = nnz / p->size, rem = nnz % p->size;
  *lo = q * base + (q < rem ? q : rem);
  *hi = *lo + base + (q < rem);
}

void cgrid_par_cols(struct cgrid_model_s *m, int nnz, int *lo, int *hi) {
  struct cgrid_par_s *p = PAR(m);
  if (!p) {
    *lo = 0;
    *hi = nnz;
    return;
  }
  chunk(p, p->rank, nnz, lo, hi);
}

cgrid_status cgrid_par_table_share(struct cgrid_model_s *m, cgrid_status st, double *table,
                                   size_t nn, size_t ncol, const int *cols, int nnz) {
  struct cgrid_par_s *p = PAR(m);
  if (!p || (st = par_agree(p, st))) return st;
  int *count, *displ, lo, hi;
  double *mine = NULL, *all = NULL;
  CGRID_CALL(cgrid_calloc(2 * (size_t)p->size, sizeof(int), &count));
  displ = count + p->size;
  size_t total = 0;
  for (int r = 0; r < p->size; r++) {
    chunk(p, r, nnz, &lo, &hi);
    CGRID_CHECK(nn * (size_t)(hi - lo) < (size_t)1 << 31 && total < (size_t)1 << 31,
                CGRID_ERR_INVALID_ARG, "a table share of %zu values exceeds one MPI message",
                nn * (size_t)(hi - lo));
    count[r] = (int)(nn * (size_t)(hi - lo));
    displ[r] = (int)total;
    total += (size_t)count[r];
  }
  chunk(p, p->rank, nnz, &lo, &hi);
  cgrid_status s2 = cgrid_calloc(count[p->rank] ? count[p->rank] : 1, sizeof(double), &mine);
  if (!s2) s2 = cgrid_calloc(total ? total : 1, sizeof(double), &all);
  s2 = par_agree(p, s2);
  if (!s2) {
    const size_t k = (size_t)(hi - lo);
    for (size_t node = 0; node < nn; node++) /* node-major, as the table */
      for (size_t j = 0; j < k; j++) mine[node * k + j] = table[node * ncol + cols[lo + j]];
    TIMED(p, (size_t)count[p->rank] * sizeof(double),
          MPI_Allgatherv(mine, count[p->rank], MPI_DOUBLE, all, count, displ, MPI_DOUBLE, p->comm));
    for (int r = 0; r < p->size; r++) {
      chunk(p, r, nnz, &lo, &hi);
      const size_t kr = (size_t)(hi - lo);
      const double *src = all + displ[r];
      for (size_t node = 0; node < nn; node++)
        for (size_t j = 0; j < kr; j++) table[node * ncol + cols[lo + j]] = src[node * kr + j];
    }
  }
  p->rot = (p->rot + nnz % p->size) % p->size;
  free(mine);
  free(all);
  free(count);
  return s2;
}

/* Tables below this many bytes are replicated on every rank, larger ones
 * stay split by columns (docs/mpi.md). */
#define REPLICATE_BYTES ((size_t)64 << 20)

int cgrid_par_keep_cols(struct cgrid_model_s *m, size_t table_bytes) {
  if (!PAR(m)) return 0;
  const char *e = getenv("CGRID_MPI_TABLE_REPLICATE_BYTES");
  char *end;
  unsigned long long lim = e && *e ? strtoull(e, &end, 10) : REPLICATE_BYTES;
  if (e && *e && *end) lim = REPLICATE_BYTES; /* not a number: the default */
  return table_bytes >= lim;
}

cgrid_status cgrid_par_table_keep(struct cgrid_model_s *m, cgrid_status st, struct cgrid_grid_s *g,
                                  const int *cols, int nnz) {
  struct cgrid_par_s *p = PAR(m);
  if ((st = par_agree(p, st))) return st;
  int lo, hi;
  chunk(p, p->rank, nnz, &lo, &hi);
  p->rot = (p->rot + nnz % p->size) % p->size; /* as cgrid_par_table_share */
  const size_t nn = g->nnodes, ncol = (size_t)g->ndp * g->dim, k = (size_t)(hi - lo);
  double *t = NULL;
  st = cgrid_calloc(k ? k : 1, sizeof(int), &g->keep);
  if (!st) st = cgrid_calloc_aligned(nn * (k ? k : 1), sizeof(double), &t);
  if (!st) st = cgrid_calloc(nn * g->dim, sizeof(double), &g->tf_u);
  if (!st) {
    for (size_t j = 0; j < k; j++) g->keep[j] = cols[lo + (int)j];
    for (size_t node = 0; node < nn; node++) /* node-major, as the whole table */
      for (size_t j = 0; j < k; j++) t[node * k + j] = g->table[node * ncol + (size_t)g->keep[j]];
    free(g->table);
    g->table = t;
    g->nkeep = (int)k;
  } else
    free(t);
  return par_agree(p, st);
}

cgrid_status cgrid_par_cols_field(struct cgrid_model_s *m, struct cgrid_grid_s *g,
                                  const double *v) {
  const int dim = g->dim;
  const size_t nn = g->nnodes, k = (size_t)g->nkeep;
  double *u = g->tf_u;
  for (size_t node = 0; node < nn; node++) {
    double f[3] = {0, 0, 0};
    const double *row = g->table + node * k;
    for (size_t j = 0; j < k; j++) f[g->keep[j] % dim] += row[j] * v[g->keep[j] / dim];
    memcpy(u + node * dim, f, (size_t)dim * sizeof(double));
  }
  return cgrid_par_sum(m, CGRID_SUCCESS, u, nn * (size_t)dim); /* the ranks' parts in order */
}

cgrid_status cgrid_par_cols_vjp(struct cgrid_model_s *m, cgrid_status st, struct cgrid_grid_s *g,
                                double *gnode, double *gcol) {
  const int dim = g->dim;
  const size_t nn = g->nnodes, k = (size_t)g->nkeep;
  double *u = g->tf_u;
  if (!st) {
    if (gnode)
      memcpy(u, gnode, nn * (size_t)dim * sizeof(double));
    else
      memset(u, 0, nn * (size_t)dim * sizeof(double));
  }
  CGRID_CALL(cgrid_par_sum(m, st, u, nn * (size_t)dim)); /* every rank's points */
  for (size_t j = 0; j < k; j++) {
    const int c = g->keep[j];
    double s = 0;
    for (size_t node = 0; node < nn; node++) s += g->table[node * k + j] * u[node * dim + c % dim];
    gcol[c / dim] += s;
  }
  return CGRID_SUCCESS;
}

cgrid_status cgrid_mpi_device(const char *spec, MPI_Comm comm, char *out, size_t n) {
  CGRID_CHECK(out && n > 0, CGRID_ERR_INVALID_ARG, "output is NULL");
  if (!spec) spec = getenv("CGRID_DEVICE");
  if (!spec) spec = "";
  int rank, local = 0;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm node;
  if (MPI_Comm_split_type(comm, MPI_COMM_TYPE_SHARED, rank, MPI_INFO_NULL, &node) == MPI_SUCCESS) {
    MPI_Comm_rank(node, &local);
    MPI_Comm_free(&node);
  }
  size_t k = 0;
  for (const char *c = spec; *c && k + 24 < n; c++) {
    if (c[0] == '%' && (c[1] == 'l' || c[1] == 'r')) {
      k += (size_t)snprintf(out + k, n - k, "%d", c[1] == 'l' ? local : rank);
      c++;
    } else
      out[k++] = *c;
  }
  out[k] = '\0';
  char *end;
  long idx = strtol(out, &end, 10);
  int ndev = *out && !*end && idx >= 0 ? cgrid_device_count() : 0; /* only for a number */
  if (ndev > 0) snprintf(out, n, "%ld", idx % ndev);               /* round robin */
  return CGRID_SUCCESS;
}
#else
typedef int cgrid_mpi_unused; /* ISO C: no empty translation unit */
#endif
