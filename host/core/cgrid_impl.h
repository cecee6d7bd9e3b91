/* Internals shared by the host layer. Never installed. The model layer
 * includes this header only; device API types stay in each backend's own
 * files. */
#ifndef CGRID_IMPL_H
#define CGRID_IMPL_H

#include "cgrid.h"

#include <stdarg.h>
#include <stddef.h>
#define XXH_STATIC_LINKING_ONLY /* XXH3_state_t on the stack */
#include <xxhash.h>

/* ---- errors ------------------------------------------------------------ */
cgrid_status cgrid_error_set(cgrid_status code, const char *file, int line,
                             const char *func, const char *fmt, ...)
    __attribute__((format(printf, 5, 6)));
/** Prefix the current error message with more context ("while ..."). */
cgrid_status cgrid_error_push(cgrid_status code, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));
void cgrid_error_clear(void);

#define CGRID_ERR(code, ...) \
  cgrid_error_set((code), __FILE__, __LINE__, __func__, __VA_ARGS__)
#define CGRID_CHECK(cond, code, ...) \
  do {                               \
    if (!(cond)) return CGRID_ERR((code), __VA_ARGS__); \
  } while (0)
#define CGRID_CALL(expr)                 \
  do {                                   \
    cgrid_status cgrid_s_ = (expr);      \
    if (cgrid_s_ != CGRID_SUCCESS) return cgrid_s_; \
  } while (0)
/* For functions that must release resources: st is set, then goto label. */
#define CGRID_TRY(st, expr, label)                         \
  do {                                                     \
    if (((st) = (expr)) != CGRID_SUCCESS) goto label;      \
  } while (0)

/* Allocation that reports, never aborts. */
cgrid_status cgrid_alloc_(size_t n, size_t size, size_t align, void *out, const char *file,
                          int line, const char *func);
#define cgrid_calloc(n, size, out) cgrid_alloc_((n), (size), 0, (out), __FILE__, __LINE__, __func__)
#define CGRID_HOST_ALIGN 4096 /* a page: any device's base address alignment */
#define cgrid_calloc_aligned(n, size, out) \
  cgrid_alloc_((n), (size), CGRID_HOST_ALIGN, (out), __FILE__, __LINE__, __func__)
/* ---- hashing (cache keys, checksums): XXH3 from Debian's libxxhash ---- */
typedef struct {
  XXH3_state_t st;
} cgrid_hash;
void cgrid_hash_init(cgrid_hash *h);
void cgrid_hash_bytes(cgrid_hash *h, const void *p, size_t n);
void cgrid_hash_str(cgrid_hash *h, const char *s);
void cgrid_hash_final(const cgrid_hash *h, uint64_t key[2]); /* 128 bits */
uint64_t cgrid_checksum(const void *p, size_t n);            /* 64 bits, one shot */

/* ---- backend: one table of operations per implementation -------------- */
struct cgrid_smoother_s;
struct cgrid_mg_xfer;
struct cgrid_mg;

/* Values per node of a grid's device perturbation field: 3-D nodes padded
 * to four (x, y, z, 0), so that the interpolation loads a corner as one
 * aligned vector (no blend of a 3-vector: 15 % faster on PoCL). */
static inline int cgrid_field_stride(int dim) {
  return dim == 3 ? 4 : dim;
}

/* Columns of a node-major host array that a solve works on in place (the
 * table build's): value (node, q) is a[node * stride + cols[q]]; the
 * columns hold the Dirichlet values and zeros at unknown nodes (the start,
 * which the blocked cycle does not read). */
typedef struct {
  double *a;
  size_t stride;
  const int *cols;
} cgrid_cols;

/* Device memory: a host pointer on the reference path, the backend's
 * buffer object elsewhere. The model sees only this handle. */
typedef struct {
  size_t bytes;
  void *p;
  int f32;    /* a table stored as float32 (field/field_t read it so) */
  void *host; /* buf_alloc_host: the host array that is (or mirrors) the storage */
  size_t off; /* buf_wrap_read: doubles of the storage before the array's first */
} cgrid_buf;

/* Interpolation of a grid field to located points and its transpose. */
typedef struct {
  int dim, n[3], periodic;  /* periodic: bit a set for a periodic axis */
  int base;                 /* 1: cell holds each cell's first corner node (no
                               periodic axis: corners at fixed offsets, no division) */
  int sorted;               /* 1: slots in cell order, slot q holds point order[q] */
  int plain_stores;         /* x_out's stores: 0 (from setup) streamed where
                               cgrid_interp_streams says, 1 ordinary (benchmarks:
                               the two side by side), -1 streamed at any size (tests) */
  size_t npts, nnodes;
  cgrid_buf order;          /* uint32 point of each slot (sorted only) */
  cgrid_buf x0;             /* sorted only: the points' coordinates by slot;
                               interp given it as x_in reads it by slot */
  cgrid_buf cell;           /* int32 per slot: linear cell index, -1 outside */
  cgrid_buf xi;             /* double, dim per slot */
  cgrid_buf tptr;           /* uint32, nnodes+1: node -> (point, weight) CSR */
  cgrid_buf tpt;            /* uint32 point indices, ascending per node */
  cgrid_buf tw;             /* double corner weights */
} cgrid_interp;

/* Whether interpolation writes x_out by non-temporal stores (whole lines,
 * no read for ownership, past the caches): 3-D slots that are points (the
 * output in order) and an output larger than the cores' L2 caches; a
 * smaller one stays in cache for whoever reads it next (the finite check,
 * a row's gather). */
#define CGRID_STREAM_MIN_BYTES ((size_t)4 << 20)
static inline int cgrid_interp_streams(const cgrid_interp *ip) {
  if (ip->dim != 3 || ip->sorted || ip->plain_stores > 0) return 0;
  return ip->plain_stores < 0 || ip->npts * 3 * sizeof(double) >= CGRID_STREAM_MIN_BYTES;
}

/* Free-form deformation of located points: local box coordinates u and an
 * inside flag per point; P holds physical control-point displacements. */
typedef struct {
  int n[3], basis, degree[3]; /* basis: 0 Bernstein, 1 clamped B-spline of degree[a] */
  size_t npts;
  cgrid_buf u;             /* double, 3 per point */
  cgrid_buf in;            /* int32 per point: 1 inside the box */
} cgrid_ffd_points;

/* The 1-D basis of n control points at t in [0,1] (device twin in
 * kernels/ffd.cl). */
void cgrid_ffd_basis1d(int basis, int n, int degree, double t, double *b);

#define CGRID_FIELD_T_BLOCKS 64

/* What a backend's open reports of its device. Generic code decides by
 * these, never by the backend's name. */
typedef enum {
  CGRID_KIND_HOST, /* the host's own loops (the reference path) */
  CGRID_KIND_CPU,  /* a device whose threads run on the host's cores */
  CGRID_KIND_GPU,
  CGRID_KIND_OTHER
} cgrid_device_kind;
typedef struct {
  cgrid_device_kind kind;
  int host_memory;     /* host arrays aligned to `align` can be the device's storage
                          (buf_alloc_host, buf_wrap_read: no copies) */
  size_t align;        /* base address alignment of such arrays in bytes (1: any) */
  int compute_units;   /* the device's, else the host's cores */
  uint64_t global_mem; /* device global memory (the host's for the reference path) */
  int fp64;            /* computes in double precision */
  size_t mg_blocks;    /* preferred solver path: blocked multigrid cycles from this many
                          values (nodes x rhs) up, 0 never (a few cores, each with its
                          cache; GPUs want every node of a level in one launch) */
  int host_tables;     /* small tables are solved on the reference path beside the
                          device (cgrid_host_context) */
} cgrid_device_caps;

/* One table of operations per backend. A backend is a table and one line
 * in the list of host/device/context.c. */
typedef struct cgrid_backend {
  const char *name;
  /* The devices this backend offers (malloc'd, caller frees), NULL for a
   * backend that is a single device by its name (ref); on 0 *reason may
   * say why there are none. The caller marks the default. */
  int (*list)(cgrid_device_info **infos, const char **reason);
  /* Open device `index` of list (0 where there is no list): the backend's
   * state into ctx->impl, ctx->device_name, and what it can do into caps.
   * On failure close is still called. */
  cgrid_status (*open)(cgrid_context ctx, int index, cgrid_device_caps *caps);
  void (*close)(cgrid_context ctx); /* NULL-safe on ctx->impl, sets it NULL */
  /* Every program of the device built (or loaded) and written to the
   * kernel-binary cache; *nprograms: how many (0: nothing to build). */
  cgrid_status (*build_programs)(cgrid_context ctx, int *nprograms);
  /* Smoother: device copies of weights and mask (already on s). */
  cgrid_status (*smoother_setup)(struct cgrid_smoother_s *s);
  void (*smoother_free)(struct cgrid_smoother_s *s);
  /* Copy nrhs right-hand sides in the given layout into working storage. */
  cgrid_status (*smoother_load)(struct cgrid_smoother_s *s, int nrhs,
                                const double *u, cgrid_layout layout);
  /* `iters` sweeps on the working storage: point Jacobi (omega 0), or
   * red-black SOR (each sweep two half-sweeps, red then black, every
   * half-sweep from one buffer into the other so that it is deterministic
   * even where a periodic axis of odd length joins two red nodes). */
  cgrid_status (*smoother_sweep)(struct cgrid_smoother_s *s, int iters, double omega);
  /* rnorm[r], r0norm[r]: 2-norms of the residual of the working state and
   * of the residual at a zero interior start, for every rhs (r0norm NULL:
   * not wanted; it does not change while the sweeps run). */
  cgrid_status (*smoother_residual)(struct cgrid_smoother_s *s, double *rnorm,
                                    double *r0norm);
  /* Copy the working storage back to u (layout as loaded). */
  cgrid_status (*smoother_store)(struct cgrid_smoother_s *s, double *u);
  /* Wait for queued work (sweeps are queued, not waited for). */
  cgrid_status (*finish)(cgrid_context ctx);
  /* Source term (normalized: added to the stencil sum) of the loaded
   * state, nnodes*nrhs in its layout; NULL: none (the caller sets
   * has_src; sweeps and residuals read the source only where it is set). */
  cgrid_status (*smoother_load_src)(struct cgrid_smoother_s *s, const double *src);
  /* Multigrid transfers between a level and the next coarser one (same
   * nrhs and layout loaded on both): restrict sets the coarse source to the
   * restricted residual of the fine state and the coarse state to 0 (the
   * caller sets the coarse has_src);
   * prolong adds the interpolated coarse state to the fine unknowns. */
  cgrid_status (*mg_restrict)(struct cgrid_smoother_s *fine, struct cgrid_smoother_s *coarse,
                              const struct cgrid_mg_xfer *x);
  cgrid_status (*mg_prolong)(struct cgrid_smoother_s *fine, struct cgrid_smoother_s *coarse,
                             const struct cgrid_mg_xfer *x);
  /* Blocked multigrid (struct cgrid_mg; NULL where a backend has none):
   * the fine level's loaded state (and source) packed into blocks of
   * mg->bw rhs, each block cycled on its own so that its levels stay
   * in cache. blk_load packs, blk_store unpacks into the loaded state, or
   * (t not NULL: no state is loaded) from and into the columns of t;
   * blk_cycle with cycle 0 gives the residual norms rn (and rn0 at a zero
   * interior start) of every rhs (nblk*bw, padding rhs 0), with
   * cycle 1 it runs one V-cycle on every block with active[blk] != 0 and
   * then gives rn (rn0 untouched) for those blocks. */
  cgrid_status (*mg_blk_load)(struct cgrid_mg *mg, const cgrid_cols *t);
  cgrid_status (*mg_blk_store)(struct cgrid_mg *mg, const cgrid_cols *t);
  cgrid_status (*mg_blk_cycle)(struct cgrid_mg *mg, int cycle, const int *active, double *rn,
                               double *rn0);
  void (*mg_blk_free)(struct cgrid_mg *mg);

  cgrid_status (*buf_alloc)(cgrid_context ctx, cgrid_buf *b, size_t bytes, const void *init);
  void (*buf_free)(cgrid_context ctx, cgrid_buf *b);
  cgrid_status (*buf_write)(cgrid_context ctx, cgrid_buf *b, const void *src);
  cgrid_status (*buf_read)(cgrid_context ctx, const cgrid_buf *b, void *dst);
  /* A buffer on the host array `host` (initial contents), which must outlive
   * it: where the device shares host memory its storage is that array, and
   * buf_read into `host` costs no copy; elsewhere an ordinary buffer. */
  cgrid_status (*buf_alloc_host)(cgrid_context ctx, cgrid_buf *b, size_t bytes, void *host);
  /* A read-only buffer whose storage is the host array `host` (only where
   * cgrid_host_readable says so): the storage may start up to the device's
   * base address alignment earlier, and b->off doubles in is host[0]. For
   * the VJP seed: interp_t and ffd_apply_t read their input from b->off. */
  cgrid_status (*buf_wrap_read)(cgrid_context ctx, cgrid_buf *b, size_t bytes, const void *host);
  /* b = src (b->bytes of doubles) checked in the same pass: *bad is the index
   * of the first non-finite value, or the count when there is none */
  cgrid_status (*buf_write_finite)(cgrid_context ctx, cgrid_buf *b, const double *src, size_t *bad);
  /* field[node*fs+c] = sum_p T[(node*ncol+p)*dim+c] v[p], fs =
   * cgrid_field_stride(dim), the pad value 0 */
  cgrid_status (*field)(cgrid_context ctx, size_t nnodes, int ncol, int dim, const cgrid_buf *T,
                        const cgrid_buf *v, cgrid_buf *field);
  /* gcol[p] = sum_node sum_c T[(node*ncol+p)*dim+c] g[node*dim+c], summed
   * over CGRID_FIELD_T_BLOCKS node blocks (each ascending) into part
   * (blocks*ncol doubles), then over the blocks in order */
  cgrid_status (*field_t)(cgrid_context ctx, size_t nnodes, int ncol, int dim, const cgrid_buf *T,
                          const cgrid_buf *g, cgrid_buf *part, cgrid_buf *gcol);
  /* x_out = x_in + W field (x_out may be x_in; field by cgrid_field_stride) */
  cgrid_status (*interp)(cgrid_context ctx, const cgrid_interp *ip, const cgrid_buf *field,
                         const cgrid_buf *x_in, cgrid_buf *x_out); /* x_in by point, &ip->x0, or
                                                           NULL: a zero base (0.0 + W f) */
  /* g = W^T u, by node, summing in ascending point order */
  cgrid_status (*interp_t)(cgrid_context ctx, const cgrid_interp *ip, const cgrid_buf *u,
                           cgrid_buf *g);
  /* x_out = x_in + sum_ijk B_ijk(u) P_ijk at inside points (x_out may be x_in) */
  cgrid_status (*ffd_apply)(cgrid_context ctx, const cgrid_ffd_points *fp, const cgrid_buf *P,
                            const cgrid_buf *x_in, cgrid_buf *x_out);
  /* G[cp*3+c] = sum over inside points, ascending, of B_cp(u_p) s[p*3+c] */
  cgrid_status (*ffd_apply_t)(cgrid_context ctx, const cgrid_ffd_points *fp, const cgrid_buf *s,
                              cgrid_buf *G);
} cgrid_backend;

extern const cgrid_backend cgrid_backend_ref;
extern const cgrid_backend cgrid_backend_opencl;

struct cgrid_context_s {
  const cgrid_backend *backend;
  char device_name[160];
  void *impl;                     /* the backend's state (NULL for ref) */
  cgrid_device_caps caps;         /* from the backend's open */
  int kernel_cache;               /* 1 enabled */
  cgrid_kernel_cache_stats cache_stats;
  int debug;
  size_t mg_blocks;               /* multigrid by blocks of rhs from this many values up,
                                     0 never (caps; CGRID_MG_BLOCKS=0/1: never/always) */
  size_t mg_waves;                /* reference path: the wavefront passes run (tests) */
  int mg_wave;                    /* blocked cycles' stages as one pass over the rows
                                     (CGRID_MG_WAVE=0: stage by stage, for tests) */
  int sort_points;                /* points by cell: -1 when it pays, 0 never, 1 always
                                     (CGRID_SORT_POINTS) */
  int interp_run;                 /* points per work-item of interpolation, 0: the
                                     device's default (CGRID_INTERP_RUN) */
  size_t host_tables;             /* node values (nodes x columns) up to which a CPU
                                     device's tables are solved on the host
                                     (CGRID_HOST_TABLES; 0: never) */
  struct cgrid_context_s *host;   /* the reference path beside a CPU device
                                     (cgrid_host_context), made on first use */
  int units;                      /* compute units to report (0: the device's) */
};

/* The reference path on the host of a CPU device, with the
 * device's multigrid settings (blocked cycles, their shape): solves that
 * are too small to pay for compiling the device's kernels on a first run
 * run there. The context itself where it is not a CPU device (or the
 * host context cannot be made). Owned by ctx. */
cgrid_context cgrid_host_context(cgrid_context ctx);

/* ---- devices (context.c): through the backends' tables --------------- */
int cgrid_compute_units(cgrid_context ctx); /* the device's (the host's cores for ref) */
/* Before work on a CPU device: end the host's OpenMP thread pool
 * (OpenMP 5.0 soft pause), whose idle workers would otherwise spin on the
 * cores the device's threads need (libgomp spins for milliseconds after a
 * parallel region unless OMP_WAIT_POLICY=passive: the first deformations
 * after a build ran at half speed). Nothing to do when no pool is alive;
 * else the next parallel region starts its threads again (tens of
 * microseconds). */
void cgrid_host_threads_pause(cgrid_context ctx);
/* Whether buf_alloc_host would use the array `host` itself as the storage
 * (the reference path; a CPU device when the array is aligned). */
int cgrid_host_memory(cgrid_context ctx, const void *host);
/* Whether buf_wrap_read can read the array `host` in place: the reference
 * path; a CPU device when the array holds aligned doubles. */
int cgrid_host_readable(cgrid_context ctx, const void *host);
/* CGRID_ERR_NO_FP64 unless the device info says fp64 (a separate function
 * so that the check is testable on any machine). */
cgrid_status cgrid_require_fp64(const cgrid_device_info *info);

/* ---- smoother ---------------------------------------------------------- */
/* Weight rules by CGRID_WEIGHT_LIST (weights.c): the names in enum order,
 * NULL-terminated (the case file's choices); "?" for a value outside it. */
const char *const *cgrid_weight_names(void);
int cgrid_weight_valid(cgrid_weight w);
const char *cgrid_weight_name(cgrid_weight w);
int cgrid_weight_needs_coords(cgrid_weight w);
/* "average=0, fd=1, idw=2" into buf, for messages. */
const char *cgrid_weight_legend(char *buf, size_t size);
#define CGRID_MAX_DIM 3
struct cgrid_smoother_s {
  cgrid_context ctx;
  int dim;
  int xdim;                       /* coordinates per node (dim, or 3 for a face) */
  int n[CGRID_MAX_DIM];           /* unused axes are 1 */
  size_t nnodes;
  size_t ndirichlet;
  cgrid_end ends[2 * CGRID_MAX_DIM];
  cgrid_weight weight;
  unsigned char *mask;            /* nnodes, 1 = Dirichlet */
  double *w;                      /* nnodes * 2*dim normalized weights */
  /* The unnormalized operator L (row i: diag_i u_i - sum_d a_id u_nb) has
   * w = a/diag; wadj holds the transposed a divided by the receiving
   * node's diag (1 at Dirichlet nodes): the stencil of the adjoint. */
  double *diag;                   /* nnodes */
  double *x;                      /* nnodes * xdim coordinates (NULL for average) */
  double *wadj;                   /* nnodes * 2*dim */
  /* working state of the last load: */
  int nrhs;
  cgrid_layout layout;
  int has_src;                    /* a source term is loaded */
  double *r0;                     /* nrhs norms of the zero-start residual */
  int r0_valid;                   /* r0 is that of the loaded state */
  int transpose;                  /* sweeps and residuals use wadj */
  struct cgrid_mg *mg;            /* multigrid levels, built on first use */
  void *impl;                     /* backend data */
};

/* Multigrid transfer between a level (fine) and the next coarser one,
 * tensor products of 1-D rules per axis. Prolongation: fine index i takes
 * (1-t) of coarse i0 and t of coarse i1. Restriction: coarse index I
 * gathers up to 3 fine indices with weights (per axis summing to 1, so
 * that the restricted residual is a weighted mean). */
struct cgrid_mg_xfer {
  int nf[CGRID_MAX_DIM], nc[CGRID_MAX_DIM];
  cgrid_buf p_idx; /* int32: per axis, 2 per fine index (i0, i1) */
  cgrid_buf p_t;   /* double: per axis, 1 per fine index */
  cgrid_buf r_idx; /* int32: per axis, 3 per coarse index (-1: unused) */
  cgrid_buf r_w;   /* double: per axis, 3 per coarse index */
  int32_t *hp_idx, *hr_idx; /* host copies of the same (small) */
  double *hp_t, *hr_w;
};

/* The multigrid hierarchy (host/solve/smooth_mg.c). The blocked cycle keeps,
 * per block of bw rhs, every level's state, source and residual side by
 * side (node-major, bw values per node) at offsets boff[l][0..2] (doubles)
 * of the block's bstride; the level-0 source is used only where the fine
 * level has one. */
#define CGRID_MG_MAX_LEVELS 16
#define CGRID_MG_BW_MAX 16
struct cgrid_mg {
  int nlev;
  struct cgrid_smoother_s *lev[CGRID_MG_MAX_LEVELS]; /* lev[0] is the owner (not freed) */
  struct cgrid_mg_xfer x[CGRID_MG_MAX_LEVELS];       /* x[l]: between lev[l] and lev[l+1] */
  int *hidx[CGRID_MG_MAX_LEVELS][CGRID_MAX_DIM];     /* level-0 index of each node index */
  int pre, post, csweeps; /* sweeps per level, SOR sweeps on the coarsest */
  double comega;          /* SOR factor on the coarsest */
  double omega;           /* the sweeps' relaxation on the other levels */
  int nblk, bw;           /* blocks of the loaded state, rhs per block (4, 8 or 16;
                             mixed: a multiple of 8, at most 32) */
  int mixed;              /* blocked cycles in float on the correction, residuals in double */
  size_t boff[CGRID_MG_MAX_LEVELS][3], bstride;
  void *blk;              /* backend data of the blocked cycle */
};

/* The multigrid smoother's relaxation when the options leave it 0. */
#define CGRID_MG_OMEGA 1.2
double cgrid_mg_omega(const cgrid_solve_opts *o);

/* Red-black half-sweeps of s may run in place: no periodic axis of odd
 * length joins two nodes of one color. */
int cgrid_mg_inplace(const struct cgrid_smoother_s *s);

/* cgrid_smoother_create for a grid whose nodes have xdim >= dim
 * coordinates each (a face of a 3-D grid: dim 2, xdim 3), so that the
 * weight rule measures distances in the space the nodes lie in. */
cgrid_status cgrid_smoother_create_embedded(cgrid_context ctx, int dim, const int *n,
                                            const double *coords, size_t ncoords, int xdim,
                                            cgrid_weight weight, const cgrid_end *ends,
                                            const unsigned char *mask, size_t nmask,
                                            cgrid_smoother *out);
/* Internal create with the index spacing of coarse levels: hidx[a][i] is
 * the level-0 index of node i along axis a (NULL: the identity). */
cgrid_status cgrid_smoother_create_level(cgrid_context ctx, int dim, const int *n,
                                         const double *coords, int xdim, cgrid_weight weight,
                                         const cgrid_end *ends, const unsigned char *mask,
                                         const int *const *hidx, const int *n0,
                                         struct cgrid_smoother_s **out);
/* Multigrid (smooth_mg.c): V-cycles on the loaded state of s to opts'
 * tolerance, falling back to SOR if the cycles stall. t not NULL (only
 * where cgrid_mg_blocked): on the columns of t in place instead, nothing
 * loaded (a stall's SOR loads them). */
cgrid_status cgrid_mg_solve(struct cgrid_smoother_s *s, const cgrid_solve_opts *o,
                            cgrid_solve_info *info, double *rel_out, const cgrid_cols *t);
/* Whether multigrid on s with nrhs rhs runs blocked cycles. */
int cgrid_mg_blocked(const struct cgrid_smoother_s *s, int nrhs);
/* Between the columns of t and the loaded state (smooth.c). */
cgrid_status cgrid_cols_load(struct cgrid_smoother_s *s, int nrhs, const cgrid_cols *t);
cgrid_status cgrid_cols_store(struct cgrid_smoother_s *s, const cgrid_cols *t);
/* The columns of t (nrhs of them) solved in place: without a copy where
 * the blocked cycle can read and write them (host memory), else through
 * a state array. */
cgrid_status cgrid_smoother_solve_cols(cgrid_smoother s, int nrhs, const cgrid_cols *t,
                                       const cgrid_solve_opts *opts, cgrid_solve_info *info);
void cgrid_mg_free(struct cgrid_smoother_s *s);
/* Jacobi (omega 0) or SOR sweeps on the loaded state to o's tolerance. */
cgrid_status cgrid_sweep_solve(struct cgrid_smoother_s *s, const cgrid_solve_opts *o,
                               double omega, int *iters, double *rel);
void cgrid_solve_progress(const cgrid_solve_opts *o, double rel);
/* The SOR relaxation estimated for the index Laplacian of s. */
double cgrid_sor_omega(const struct cgrid_smoother_s *s);
/* Largest rn/r0 over the rhs (rn alone where r0 is 0). */
double cgrid_max_rel(int nrhs, const double *rn, const double *r0);
/* Max over rhs of rnorm/r0norm from the backend's residual. */
cgrid_status cgrid_smoother_rel_residual(struct cgrid_smoother_s *s, double *rel);

/* Neighbour of node (i[]) in direction dir (0..2*dim-1: -i,+i,-j,+j,-k,+k)
 * with wrapping/mirroring; -1 where the node has none (Dirichlet end). Used
 * by the reference path and to build weights; the kernel mirrors it. */
long cgrid_smoother_neighbor(const struct cgrid_smoother_s *s, const int *ijk,
                             int dir);

/* ---- files: write to a temporary beside the target, fsync, rename ----- */
#include <stdio.h>
typedef struct {
  FILE *f;
  char path[4096], tmp[4200];
} cgrid_atomic_file;
cgrid_status cgrid_atomic_open(cgrid_atomic_file *af, const char *path);
/* Commit (flush, fsync, rename) if ok and no write failed, else discard. */
cgrid_status cgrid_atomic_close(cgrid_atomic_file *af, int ok);

/* ---- limits (limits.c) ------------------------------------------------ */
#define CGRID_LIMIT_NODES 0
#define CGRID_LIMIT_POINTS 1
/* CGRID_SUCCESS if n is within the limit of kind, else CGRID_ERR_INVALID_ARG
 * "<what>: n nodes|points is too large (limit ...)"; what is a format. */
cgrid_status cgrid_limit_check_(int kind, uint64_t n, const char *file, int line, const char *func,
                                const char *fmt, ...) __attribute__((format(printf, 6, 7)));
#define cgrid_limit_check(kind, n, ...) \
  cgrid_limit_check_((kind), (n), __FILE__, __LINE__, __func__, __VA_ARGS__)
uint64_t cgrid_mul_sat(uint64_t a, uint64_t b); /* a*b, UINT64_MAX when it wraps */
uint64_t cgrid_max_line(void);
int cgrid_max_depth(void);
int cgrid_allow_unconverged(void);
/* CGRID_ERR_IO unless path is a regular file (not a pipe or a device). */
cgrid_status cgrid_regular_file(const char *what, const char *path);

/* ---- small utilities --------------------------------------------------- */
int cgrid_debug_enabled(void);
double cgrid_wtime(void); /* seconds on a monotonic clock */
void cgrid_debug(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
int cgrid_all_finite(const double *x, size_t n, size_t *bad);
size_t cgrid_copy_finite(double *dst, const double *src, size_t n); /* first bad index, or n */
/* Element quality with nothing rated yet (mesh_quality.c). */
void cgrid_mesh_quality_reset(cgrid_mesh_quality_info *q, double max_step);

/* Case files with MPI (host/mpi/mpi_case.c): a case loaded as rank `rank` of
 * nranks (its partitions of the geometries), and where a geometry's
 * points sit: part 0 whole, 1 a block (first, total), 2 a file per rank. */
cgrid_status cgrid_case_load_part(const char *path, const char *device, int rank, int nranks,
                                  cgrid_case *c);
cgrid_status cgrid_case_part_of(cgrid_case c, cgrid_geometry geom, int *part, int64_t *first,
                                size_t *total);

#endif /* CGRID_IMPL_H */
