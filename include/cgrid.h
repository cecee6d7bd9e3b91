/* cgrid — control-grid geometry parameterization (Anderson, Karman,
 * Burdyshaw, AIAA J. 47(6), 2009) on OpenCL devices and a plain C path.
 *
 * This header is the whole public API. Conventions:
 *  - every function returns a cgrid_status; on failure cgrid_last_error()
 *    gives a message that says what failed, where and why;
 *  - handles are opaque; cgrid_X_create(..., &x) makes one and
 *    cgrid_X_destroy(&x) frees it and sets x to NULL;
 *  - input arrays are copied unless a comment says otherwise; pointers
 *    returned through `const double **` are borrowed and stay valid until
 *    the owning object changes or is destroyed;
 *  - numbers mean what shared/DESIGN.md says: node (i,j,k) has linear index
 *    n = i + ni*(j + nj*k), coordinates are float64, interleaved (x,y[,z]).
 */
#ifndef CGRID_H
#define CGRID_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define CGRID_VERSION_MAJOR 0
#define CGRID_VERSION_MINOR 2
#define CGRID_VERSION_PATCH 0
#define CGRID_VERSION_STRING "0.2.0"

/* ---- status codes: one list gives codes, names and messages ---------- */
#define CGRID_STATUS_LIST(X)                                                \
  X(CGRID_SUCCESS, "success")                                               \
  X(CGRID_ERR_INVALID_ARG, "invalid argument")                              \
  X(CGRID_ERR_OUT_OF_MEMORY, "out of host memory")                          \
  X(CGRID_ERR_OPENCL, "OpenCL call failed")                                 \
  X(CGRID_ERR_NO_OPENCL, "OpenCL is unavailable")                           \
  X(CGRID_ERR_NO_DEVICE, "no such device")                                  \
  X(CGRID_ERR_NO_FP64, "device has no double precision (cl_khr_fp64)")      \
  X(CGRID_ERR_BUILD, "kernel build failed")                                 \
  X(CGRID_ERR_IO, "file input/output failed")                               \
  X(CGRID_ERR_NOT_FINITE, "value is NaN or infinite")                       \
  X(CGRID_ERR_NOT_CONVERGED, "solver did not reach its tolerance")          \
  X(CGRID_ERR_STATE, "call out of order")                                   \
  X(CGRID_ERR_DEGENERATE, "degenerate or folded control-grid cell")         \
  X(CGRID_ERR_NO_POINTS, "geometry has no point inside its control grid")   \
  X(CGRID_ERR_DUPLICATE, "duplicate name")                                  \
  X(CGRID_ERR_NOT_FOUND, "name not found")

typedef enum {
#define CGRID_STATUS_ENUM(code, msg) code,
  CGRID_STATUS_LIST(CGRID_STATUS_ENUM)
#undef CGRID_STATUS_ENUM
  CGRID_STATUS_COUNT
} cgrid_status;

/** Short name of a status code, e.g. "CGRID_ERR_NO_FP64". */
const char *cgrid_status_name(cgrid_status s);
/** One-line description of a status code. */
const char *cgrid_status_string(cgrid_status s);
/** Message of the last error raised in this thread ("" if none): what
 *  failed, where (source file, line, function) and why. */
const char *cgrid_last_error(void);
/** Library version string. */
const char *cgrid_version(void);

/* ---- devices ---------------------------------------------------------- */
typedef struct {
  int index;             /* position in the listing, what CGRID_DEVICE=N picks */
  char name[128];
  char vendor[128];
  char platform[128];
  char type[16];         /* "cpu", "gpu", "accelerator", "other" */
  char driver[64];
  char version[64];      /* device OpenCL version string */
  unsigned compute_units;
  uint64_t global_mem;   /* bytes */
  uint64_t max_alloc;    /* bytes */
  int fp64;              /* 1 if cl_khr_fp64 / double FP config present */
  int is_default;        /* 1 for the device a plain context picks */
} cgrid_device_info;

/** Number of OpenCL devices over all platforms (0 if OpenCL is missing;
 *  then cgrid_opencl_unavailable_reason() says why). Never fails. */
int cgrid_device_count(void);
/** Information on device i (0 <= i < cgrid_device_count()). */
cgrid_status cgrid_device_get_info(int i, cgrid_device_info *info);
/** Why no OpenCL device is available, or NULL when there is one. */
const char *cgrid_opencl_unavailable_reason(void);

/* ---- context: one device (or the reference path) ---------------------- */
typedef struct cgrid_context_s *cgrid_context;

/** Create a context. `device` picks the backend: NULL or "" uses
 *  $CGRID_DEVICE, else the default (first fp64 GPU, then first fp64 device,
 *  then "ref"). Accepted: a listing index, "cpu", "gpu", "ref" (plain C
 *  reference path), or a case-insensitive substring of a device or
 *  platform name. An unknown name fails with the available ones listed. */
cgrid_status cgrid_context_create(const char *device, cgrid_context *ctx);
cgrid_status cgrid_context_destroy(cgrid_context *ctx);
/** Human-readable name of the context's device ("ref" for the C path). */
const char *cgrid_context_device_name(cgrid_context ctx);
/** Backend name: "opencl" or "ref". */
const char *cgrid_context_backend(cgrid_context ctx);

/** Kernel-binary cache. Directory: $XDG_CACHE_HOME/cgrid, else
 *  ~/.cache/cgrid; $CGRID_KERNEL_CACHE=0 disables it, as does
 *  cgrid_context_set_kernel_cache(ctx, 0) before the first kernel is used.
 *  $CGRID_KERNEL_DIR loads .cl sources from a folder instead of the
 *  embedded copies (development). $CGRID_DEBUG=1 logs cache use to stderr. */
cgrid_status cgrid_context_set_kernel_cache(cgrid_context ctx, int enabled);
typedef struct {
  int hits;      /* programs loaded from a cached binary */
  int misses;    /* programs built from source (no entry) */
  int rejected;  /* cache entries found unreadable/corrupt and rebuilt */
  int written;   /* cache entries written */
} cgrid_kernel_cache_stats;
cgrid_status cgrid_context_kernel_cache_stats(cgrid_context ctx,
                                              cgrid_kernel_cache_stats *st);

/* ---- smoothing engine (DESIGN.md section 4) --------------------------- */
typedef enum {
  CGRID_WEIGHT_AVERAGE = 0, /* w = 1 */
  CGRID_WEIGHT_FD = 1,      /* w = 1/|dx|^2 */
  CGRID_WEIGHT_IDW = 2      /* w = 1/|dx| */
} cgrid_weight;

/** Face order everywhere: imin, imax, jmin, jmax, kmin, kmax. */
typedef enum {
  CGRID_IMIN = 0, CGRID_IMAX, CGRID_JMIN, CGRID_JMAX, CGRID_KMIN, CGRID_KMAX
} cgrid_face;

/** What an axis end is for the smoother. Both ends of a periodic axis must
 *  say PERIODIC. Nodes on a DIRICHLET end are always Dirichlet. */
typedef enum {
  CGRID_END_DIRICHLET = 0,
  CGRID_END_NEUMANN = 1,
  CGRID_END_PERIODIC = 2
} cgrid_end;

typedef enum {
  CGRID_SOLVER_JACOBI = 0 /* point Jacobi, the paper's solver */
} cgrid_solver;

/** Memory layout of batched right-hand sides. NODE_RHS: u[node*nrhs + r]
 *  (the default: a node's stencil weights are read once for all rhs);
 *  RHS_NODE: u[r*nnodes + node]. See bench/bench_smooth. */
typedef enum { CGRID_LAYOUT_NODE_RHS = 0, CGRID_LAYOUT_RHS_NODE = 1 } cgrid_layout;

typedef struct {
  cgrid_solver solver;
  cgrid_layout layout;
  int max_iters;     /* iteration cap (fixed count when rtol == 0) */
  double rtol;       /* stop when every rhs has ||r||/||r0|| <= rtol; 0: none */
  int check_every;   /* residual check interval in iterations (default 50) */
  int fail_unconverged; /* 1: CGRID_ERR_NOT_CONVERGED if rtol not reached */
} cgrid_solve_opts;

typedef struct {
  int iterations;
  double rel_residual; /* max over rhs of ||r||/||r0|| at the end */
} cgrid_solve_info;

/** Default options: Jacobi, NODE_RHS, 200000 iterations, rtol 1e-10. */
void cgrid_solve_opts_default(cgrid_solve_opts *o);

typedef struct cgrid_smoother_s *cgrid_smoother;

/** Smoother on a structured grid of `dim` (2 or 3) with n[0..dim-1] nodes.
 *  coords: ncoords = nnodes*dim interleaved coordinates (needed for FD/IDW;
 *  may be NULL with ncoords 0 for AVERAGE). ends[2*dim]: axis-end kinds in
 *  face order. mask: nmask = nnodes bytes, nonzero = Dirichlet node (may be
 *  NULL with nmask 0). Lengths are checked against the node count. */
cgrid_status cgrid_smoother_create(cgrid_context ctx, int dim, const int *n,
                                   const double *coords, size_t ncoords,
                                   cgrid_weight weight, const cgrid_end *ends,
                                   const unsigned char *mask, size_t nmask,
                                   cgrid_smoother *s);
cgrid_status cgrid_smoother_destroy(cgrid_smoother *s);
/** Solve in place. u holds len = nnodes*nrhs values in opts->layout:
 *  Dirichlet values at Dirichlet nodes, the initial guess elsewhere. NaN or
 *  infinite values are refused. opts may be NULL (defaults). */
cgrid_status cgrid_smoother_solve(cgrid_smoother s, int nrhs, double *u,
                                  size_t len, const cgrid_solve_opts *opts,
                                  cgrid_solve_info *info);
/** Relative residual of u (max over rhs), computed by the backend. */
cgrid_status cgrid_smoother_residual(cgrid_smoother s, int nrhs,
                                     const double *u, size_t len,
                                     cgrid_layout layout, double *rel);
/** Number of nodes and of Dirichlet nodes. */
cgrid_status cgrid_smoother_size(cgrid_smoother s, size_t *nnodes,
                                 size_t *ndirichlet);

#ifdef __cplusplus
}
#endif
#endif /* CGRID_H */
