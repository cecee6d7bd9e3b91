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
 *  - numbers mean what docs/numerics.md says: node (i,j,k) has linear index
 *    n = i + ni*(j + nj*k), coordinates are float64, interleaved (x,y[,z]).
 */
#ifndef CGRID_H
#define CGRID_H

#include <stddef.h>
#include <stdint.h>

/* Marks the functions the shared library exports: the library is built
 * with hidden visibility, so that these are its only dynamic symbols
 * (tests/exports_test.sh checks both ways). */
#ifndef CGRID_EXPORT
#if defined(__GNUC__) || defined(__clang__)
#define CGRID_EXPORT __attribute__((visibility("default")))
#else
#define CGRID_EXPORT
#endif
#endif

#ifdef __cplusplus
extern "C" {
#endif

#define CGRID_VERSION_MAJOR 0
#define CGRID_VERSION_MINOR 2
#define CGRID_VERSION_PATCH 0
#define CGRID_VERSION_STRING "0.2.0"

/* ---- status codes: one list gives codes, names, classes and messages -- */
/* The class says whose the fault is: BAD_INPUT, the caller's input (a case
 * file, a mesh file that cannot be read, a name or setting that is wrong:
 * fix the input and retry); FAILURE, the environment or the library
 * (memory, the device, a disk that refuses a write). The CLI exits 2 for
 * the first and 1 for the second. */
#define CGRID_STATUS_LIST(X)                                                         \
  X(CGRID_SUCCESS, NONE, "success")                                                  \
  X(CGRID_ERR_INVALID_ARG, BAD_INPUT, "invalid argument")                            \
  X(CGRID_ERR_OUT_OF_MEMORY, FAILURE, "out of host memory")                          \
  X(CGRID_ERR_OPENCL, FAILURE, "OpenCL call failed")                                 \
  X(CGRID_ERR_NO_OPENCL, FAILURE, "OpenCL is unavailable")                           \
  X(CGRID_ERR_NO_DEVICE, BAD_INPUT, "no such device")                                \
  X(CGRID_ERR_NO_FP64, FAILURE, "device has no double precision (cl_khr_fp64)")      \
  X(CGRID_ERR_BUILD, FAILURE, "kernel build failed")                                 \
  X(CGRID_ERR_IO, BAD_INPUT, "file input/output failed")                             \
  X(CGRID_ERR_NOT_FINITE, BAD_INPUT, "value is NaN or infinite")                     \
  X(CGRID_ERR_NOT_CONVERGED, BAD_INPUT, "solver did not reach its tolerance")        \
  X(CGRID_ERR_STATE, FAILURE, "call out of order")                                   \
  X(CGRID_ERR_DEGENERATE, BAD_INPUT, "degenerate or folded control-grid cell")       \
  X(CGRID_ERR_NO_POINTS, BAD_INPUT, "geometry has no point inside its control grid") \
  X(CGRID_ERR_DUPLICATE, BAD_INPUT, "duplicate name")                                \
  X(CGRID_ERR_NOT_FOUND, BAD_INPUT, "name not found")                                \
  X(CGRID_ERR_PARSE, BAD_INPUT, "input file is malformed")                           \
  X(CGRID_ERR_WRITE, FAILURE, "writing output failed (disk full, permission, I/O error)")

typedef enum {
#define CGRID_STATUS_ENUM(code, cls, msg) code,
  CGRID_STATUS_LIST(CGRID_STATUS_ENUM)
#undef CGRID_STATUS_ENUM
      CGRID_STATUS_COUNT
} cgrid_status;

/** Short name of a status code, e.g. "CGRID_ERR_NO_FP64". */
CGRID_EXPORT const char *cgrid_status_name(cgrid_status s);
/** One-line description of a status code. */
CGRID_EXPORT const char *cgrid_status_string(cgrid_status s);
/** 1 if s is in the BAD_INPUT class of CGRID_STATUS_LIST (the input is at
 *  fault), 0 for CGRID_SUCCESS, a FAILURE or a value outside the list. */
CGRID_EXPORT int cgrid_status_is_bad_input(cgrid_status s);
/** Message of the last error raised in this thread ("" if none): the
 *  status name, then what failed and why ("CGRID_ERR_PARSE: case.yaml:8:
 *  ..."). With $CGRID_DEBUG=1 it ends with the status description and the
 *  library's source location ("[parse error; host/case/case.c:120 in fn]"), and
 *  every error is also logged to stderr. */
CGRID_EXPORT const char *cgrid_last_error(void);
/** Library version string. */
CGRID_EXPORT const char *cgrid_version(void);

/* ---- limits on sizes that come from input ------------------------------ */
/** Upper bounds on sizes read from input (case files, counts in file
 *  headers, node counts given to the API). A size above its limit fails
 *  with CGRID_ERR_INVALID_ARG ("... is too large") before anything is
 *  allocated for it. Process-wide: set them before loading; not for
 *  concurrent change. In cgrid_limits_set a 0 leaves a limit as it is. */
typedef struct {
  uint64_t max_nodes;    /* nodes of one control grid or FFD lattice (default 2^28) */
  uint64_t max_points;   /* points of one geometry (file or generator) or values of
                            one array read (default 2^28) */
  uint64_t max_line;     /* bytes of one line of a text file (default 2^24 = 16 MiB) */
  int max_depth;         /* nesting of a case file's mappings and lists (default 64) */
  int allow_unconverged; /* case files: 1 lets a smoothing solve that stops short
                            of its tolerance warn on stderr instead of failing with
                            CGRID_ERR_NOT_CONVERGED (default 0) */
} cgrid_limits;
CGRID_EXPORT cgrid_status cgrid_limits_get(cgrid_limits *limits);
CGRID_EXPORT cgrid_status cgrid_limits_set(const cgrid_limits *limits);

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
CGRID_EXPORT int cgrid_device_count(void);
/** Information on device i (0 <= i < cgrid_device_count()). */
CGRID_EXPORT cgrid_status cgrid_device_get_info(int i, cgrid_device_info *info);
/** Why no OpenCL device is available, or NULL when there is one. */
CGRID_EXPORT const char *cgrid_opencl_unavailable_reason(void);

/* ---- context: one device (or the reference path) ---------------------- */
/* Threads: a context and the smoothers and models made on it share one
 * command queue, its kernels and its scratch buffers, so one thread at a
 * time may call into them; threads that work at once use a context each.
 * The last error message (cgrid_last_error) is per thread. */
typedef struct cgrid_context_s *cgrid_context;

/** Create a context. `device` picks the backend: NULL or "" uses
 *  $CGRID_DEVICE, else the default (first fp64 GPU, then first fp64 device,
 *  then "ref"). Accepted: a listing index, "cpu", "gpu", "ref" (plain C
 *  reference path), or a case-insensitive substring of a device or
 *  platform name. An unknown name fails with the available ones listed. */
CGRID_EXPORT cgrid_status cgrid_context_create(const char *device, cgrid_context *ctx);
/** Destroy a context after the smoothers and models made on it. */
CGRID_EXPORT cgrid_status cgrid_context_destroy(cgrid_context *ctx);
/** Human-readable name of the context's device ("ref" for the C path). */
CGRID_EXPORT const char *cgrid_context_device_name(cgrid_context ctx);
/** Backend name: "opencl" or "ref". */
CGRID_EXPORT const char *cgrid_context_backend(cgrid_context ctx);

/** Kernel-binary cache. Directory: $XDG_CACHE_HOME/cgrid, else
 *  ~/.cache/cgrid; $CGRID_KERNEL_CACHE=0 disables it, as does
 *  cgrid_context_set_kernel_cache(ctx, 0) before the first kernel is used.
 *  $CGRID_KERNEL_DIR loads .cl sources from a folder instead of the
 *  embedded copies (development). $CGRID_DEBUG=1 logs cache use to stderr.
 *  A program is built when an operation first needs it, so a run compiles
 *  only what it uses. On PoCL, which keeps what it compiles in its own
 *  cache ($POCL_CACHE_DIR), runs write no entries here (handing out a
 *  binary would make PoCL compile every kernel of the program first);
 *  cgrid_context_build_kernels (`cgrid cache warm`) writes them all.
 *  On an OpenCL CPU device a table of up to $CGRID_HOST_TABLES node values
 *  (nodes x columns; default 2^20; 0: none) is solved on the host by the
 *  reference path's blocked cycles, as fast there and with no kernels to
 *  compile; deformations run on the device. */
CGRID_EXPORT cgrid_status cgrid_context_set_kernel_cache(cgrid_context ctx, int enabled);
typedef struct {
  int hits;      /* programs loaded from a cached binary */
  int misses;    /* programs built from source (no entry) */
  int rejected;  /* cache entries found unreadable/corrupt and rebuilt */
  int written;   /* cache entries written */
  int deferred;  /* programs built from source and left to the driver's own
                    cache (PoCL keeps what it compiles; handing out a binary
                    would compile every kernel of the program first):
                    cgrid_context_build_kernels writes their entries.
                    Always 0 for tables. */
} cgrid_kernel_cache_stats;
CGRID_EXPORT cgrid_status cgrid_context_kernel_cache_stats(cgrid_context ctx,
                                                           cgrid_kernel_cache_stats *st);
/** Build every OpenCL program of the context's device now and write each
 *  to the kernel-binary cache, also where ordinary runs leave programs to
 *  the driver's own cache (PoCL): what `cgrid cache warm` does, so that a
 *  later run compiles nothing. Runs otherwise build a program on first use,
 *  and only the programs their operations need. *nprograms: how many (0 on
 *  the reference path, which has none). */
CGRID_EXPORT cgrid_status cgrid_context_build_kernels(cgrid_context ctx, int *nprograms);

/* ---- smoothing engine (docs/numerics.md section 4) -------------------- */
/* Weight rules of the smoother, one list for the enum, the case file's
 * names (`weights:`) and the checks: X(ID, name, needs node coordinates,
 * weight of a neighbour at distance |dx| on the finest level). */
#define CGRID_WEIGHT_LIST(X)        \
  X(AVERAGE, "average", 0, "w = 1") \
  X(FD, "fd", 1, "w = 1/|dx|^2")    \
  X(IDW, "idw", 1, "w = 1/|dx|")

typedef enum {
#define CGRID_WEIGHT_ENUM(id, name, coords, doc) CGRID_WEIGHT_##id,
  CGRID_WEIGHT_LIST(CGRID_WEIGHT_ENUM)
#undef CGRID_WEIGHT_ENUM
      CGRID_WEIGHT_COUNT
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
  CGRID_SOLVER_JACOBI = 0, /* point Jacobi, the paper's solver */
  CGRID_SOLVER_SOR = 1,    /* red-black successive over-relaxation */
  CGRID_SOLVER_MG = 2      /* geometric multigrid V-cycles (the default) */
} cgrid_solver;

/** Memory layout of batched right-hand sides. NODE_RHS: u[node*nrhs + r]
 *  (the default: a node's stencil weights are read once for all rhs);
 *  RHS_NODE: u[r*nnodes + node]. See bench/bench_smooth. */
typedef enum { CGRID_LAYOUT_NODE_RHS = 0, CGRID_LAYOUT_RHS_NODE = 1 } cgrid_layout;

/** Progress of long work: called with a stage name (e.g. a grid's name),
 *  a fraction in [0,1] and the caller's pointer. */
typedef void (*cgrid_progress_fn)(const char *stage, double fraction, void *user);

typedef struct {
  cgrid_solver solver;
  cgrid_layout layout;
  int max_iters;     /* sweeps (Jacobi, SOR) or V-cycles (multigrid) at most;
                        the fixed count when rtol == 0 */
  double rtol;       /* stop when every rhs has ||r||/||r0|| <= rtol; 0: none */
  int check_every;   /* residual check interval in sweeps (default 50;
                        multigrid checks after every cycle) */
  int fail_unconverged; /* 1: CGRID_ERR_NOT_CONVERGED if rtol not reached;
                           -1: a warning on stderr instead; 0: neither */
  double omega;         /* SOR relaxation in (0,2); 0: estimated from the grid */
  int mg_pre, mg_post;  /* multigrid red-black Gauss-Seidel sweeps per level
                           before/after the coarse correction (0: 2 and 2) */
  double mg_omega;      /* multigrid smoother relaxation in (0, 2); 0: 1.2
                           (fewer cycles than 1.0 on every grid measured) */
  int mg_f32;           /* blocked multigrid (CPU devices, 32 rhs or more):
                           V-cycles in float32 on the correction, the
                           residual, update and norms in double (mixed
                           precision; the answer meets rtol all the same).
                           0: on (default), 1 on, -1 off: double throughout */
  cgrid_progress_fn progress; /* optional, called at each residual check */
  void *progress_user;
  const char *progress_stage;
} cgrid_solve_opts;

typedef struct {
  int iterations;      /* sweeps (Jacobi, SOR) or V-cycles (multigrid) */
  double rel_residual; /* max over rhs of ||r||/||r0|| at the end */
  int levels;          /* multigrid levels used (1 for Jacobi and SOR) */
  int fallback_sweeps; /* SOR sweeps after a stalled multigrid (0 normally) */
  int mixed;           /* 1: the V-cycles ran in float on the correction */
} cgrid_solve_info;


/** Default options: geometric multigrid, NODE_RHS, 200000 iterations,
 *  rtol 1e-10. SOR and Jacobi (the paper's solver) stay selectable. */
CGRID_EXPORT void cgrid_solve_opts_default(cgrid_solve_opts *o);

typedef struct cgrid_smoother_s *cgrid_smoother;

/** Smoother on a structured grid of `dim` (2 or 3) with n[0..dim-1] nodes.
 *  coords: ncoords = nnodes*dim interleaved coordinates (needed for FD/IDW;
 *  may be NULL with ncoords 0 for AVERAGE). ends[2*dim]: axis-end kinds in
 *  face order. mask: nmask = nnodes bytes, nonzero = Dirichlet node (may be
 *  NULL with nmask 0). Lengths are checked against the node count. */
CGRID_EXPORT cgrid_status cgrid_smoother_create(cgrid_context ctx, int dim, const int *n,
                                                const double *coords, size_t ncoords,
                                                cgrid_weight weight, const cgrid_end *ends,
                                                const unsigned char *mask, size_t nmask,
                                                cgrid_smoother *s);
CGRID_EXPORT cgrid_status cgrid_smoother_destroy(cgrid_smoother *s);
/** Solve in place. u holds len = nnodes*nrhs values in opts->layout:
 *  Dirichlet values at Dirichlet nodes, the initial guess elsewhere. NaN or
 *  infinite values are refused. opts may be NULL (defaults). */
CGRID_EXPORT cgrid_status cgrid_smoother_solve(cgrid_smoother s, int nrhs, double *u, size_t len,
                                               const cgrid_solve_opts *opts,
                                               cgrid_solve_info *info);
/** Relative residual of u (max over rhs), computed by the backend. */
CGRID_EXPORT cgrid_status cgrid_smoother_residual(cgrid_smoother s, int nrhs, const double *u,
                                                  size_t len, cgrid_layout layout, double *rel);
/** The adjoint solve. g holds len = nnodes*nrhs seeds dF/du on every node
 *  (layout as opts). On return g holds dF/db: the derivative of F(u(b))
 *  with respect to the Dirichlet values b at Dirichlet nodes (u(b) being
 *  the smoothed field), and 0 at the other nodes. One solve with the
 *  transposed stencil whatever nrhs; the same solvers as the forward solve. */
CGRID_EXPORT cgrid_status cgrid_smoother_solve_adjoint(cgrid_smoother s, int nrhs, double *g,
                                                       size_t len, const cgrid_solve_opts *opts,
                                                       cgrid_solve_info *info);
/** Number of nodes and of Dirichlet nodes. */
CGRID_EXPORT cgrid_status cgrid_smoother_size(cgrid_smoother s, size_t *nnodes, size_t *ndirichlet);

/* ---- control-grid model (docs/numerics.md sections 2, 3, 5, 6) -------- */
typedef struct cgrid_model_s *cgrid_model;
/* Grids and geometries are made inside a model and owned by it: their
 * handles are valid until the model is destroyed (no destroy of their own). */
typedef struct cgrid_grid_s *cgrid_grid;
typedef struct cgrid_geometry_s *cgrid_geometry;

typedef enum {
  CGRID_FACE_FIXED = 0,  /* zero perturbation (the default) */
  CGRID_FACE_DESIGN = 1, /* carries design points */
  CGRID_FACE_NEUMANN = 2 /* zero normal derivative */
} cgrid_face_type;

typedef enum {
  CGRID_DIR_VECTOR = 0,         /* prescribed vector, normalized */
  CGRID_DIR_NORMAL = 1,         /* outward unit normal of the grid face */
  CGRID_DIR_TANGENT_A = 2,      /* unit tangent along the first tangential axis */
  CGRID_DIR_TANGENT_B = 3,      /* ... along the second (3-D) */
  CGRID_DIR_GEOMETRY_NORMAL = 4 /* unit normal at the nearest point of a geometry */
} cgrid_direction;

/** Model: control grids, geometries, design variables. Over the ranks of an
 *  MPI communicator: include/cgrid_mpi.h (cgrid_model_set_comm). */
CGRID_EXPORT cgrid_status cgrid_model_create(cgrid_context ctx, cgrid_model *model);
CGRID_EXPORT cgrid_status cgrid_model_destroy(cgrid_model *model);

/** Box grid [lo,hi] with n[a] nodes per axis. stretch (NULL: uniform): per
 *  axis ratio of the last to the first cell size (geometric spacing; 1 is
 *  uniform). Faces start fixed, weights 'average'. Names must be unique. */
CGRID_EXPORT cgrid_status cgrid_grid_create_box(cgrid_model m, const char *name, int dim,
                                                const int *n, const double *lo, const double *hi,
                                                const double *stretch, cgrid_grid *grid);
/** Grid from node coordinates (ncoords = nnodes*dim, copied). */
CGRID_EXPORT cgrid_status cgrid_grid_create_coords(cgrid_model m, const char *name, int dim,
                                                   const int *n, const double *coords,
                                                   size_t ncoords, cgrid_grid *grid);
/** 3-D grid by sweeping a 2-D grid (n2[0] x n2[1] nodes, xy coordinates)
 *  along `sweep` (x,y,z) with nk nodes, twisting by twist_deg about the z
 *  axis through `center` (x,y), ramped linearly from 0 at k=0. */
CGRID_EXPORT cgrid_status cgrid_grid_create_extrude(cgrid_model m, const char *name, const int *n2,
                                                    const double *coords2, size_t ncoords2, int nk,
                                                    const double *sweep, double twist_deg,
                                                    const double *center, cgrid_grid *grid);
/** Annular 2-D grid (an O-grid): n_theta nodes around (axis i, periodic,
 *  no imin/imax faces), n_r from r_in (jmin) to r_out (jmax) about center. */
CGRID_EXPORT cgrid_status cgrid_grid_create_annulus(cgrid_model m, const char *name, int n_theta,
                                                    int n_r, const double *center, double r_in,
                                                    double r_out, cgrid_grid *grid);
/** Tube 3-D grid: the annulus swept along z from z0 to z1 with n_z nodes
 *  (kmin, kmax faces); i periodic. */
CGRID_EXPORT cgrid_status cgrid_grid_create_tube(cgrid_model m, const char *name, int n_theta,
                                                 int n_r, int n_z, const double *center,
                                                 double r_in, double r_out, double z0, double z1,
                                                 cgrid_grid *grid);
/** Make axis periodic: node n-1 neighbours node 0 (the seam is not
 *  duplicated); the axis then has no faces. */
CGRID_EXPORT cgrid_status cgrid_grid_set_periodic(cgrid_grid g, int axis);
CGRID_EXPORT cgrid_status cgrid_grid_set_weight(cgrid_grid g, cgrid_weight w);
/** Solver settings for this grid's table (default: the model's). */
CGRID_EXPORT cgrid_status cgrid_grid_set_solve_opts(cgrid_grid g, const cgrid_solve_opts *opts);
CGRID_EXPORT cgrid_status cgrid_grid_set_face(cgrid_grid g, cgrid_face f, cgrid_face_type t);
/** 2-D: station parameters s in [0,1] (periodic axes [0,1)) of the design
 *  points on face f, strictly increasing. */
CGRID_EXPORT cgrid_status cgrid_grid_set_face_stations(cgrid_grid g, cgrid_face f, int n,
                                                       const double *s);
/** 3-D: station list of index axis `axis`, shared by every face. */
CGRID_EXPORT cgrid_status cgrid_grid_set_axis_stations(cgrid_grid g, int axis, int n,
                                                       const double *s);
/** Face smoothing (3-D, docs/numerics.md section 3): face f's values come from
 *  linear interpolation along its four edges from the design points on
 *  them, then a 2-D Laplace solve on the face's own index grid for its
 *  interior, with the grid's weight rule (cgrid_grid_set_weight) evaluated
 *  on the face nodes' 3-D coordinates; only the design points on the face's
 *  perimeter are design variables. */
CGRID_EXPORT cgrid_status cgrid_grid_set_face_smoothing(cgrid_grid g, cgrid_face f, int on);
/** Helper: face f becomes a design face with nvars design variables evenly
 *  spaced, ends held by the neighbouring faces (stations l/(n+1)). In 3-D
 *  it sets the station lists of both tangential axes of f. */
CGRID_EXPORT cgrid_status cgrid_grid_set_face_even(cgrid_grid g, cgrid_face f, int nvars);
/** Direction of face f's design variables. vec: 3 numbers for
 *  CGRID_DIR_VECTOR (else NULL); geometry: a geometry name for
 *  CGRID_DIR_GEOMETRY_NORMAL (else NULL). Default: outward normal. */
CGRID_EXPORT cgrid_status cgrid_grid_set_direction(cgrid_grid g, cgrid_face f, cgrid_direction d,
                                                   const double *vec, const char *geometry);
/** Algebraic design variables (linearized, so they stay in the table): the
 *  boundary value at every boundary node of the grid that is not on a fixed
 *  or Neumann face comes from a formula of the node's position x:
 *   TRANSLATE: v                        (D is a length along unit v)
 *   TWIST:     r(x) * a x (x - c)       (D an angle in radians about axis a
 *                                        through c; small-angle rotation)
 *   SHEAR:     r(x) * v                 (sweep/shear along unit v)
 *   SCALE:     x - c                    (D the relative size change about c)
 *  with the spanwise ramp r(x) = clamp((s.x - s0)/(s1 - s0), 0, 1) along
 *  unit s (s0 = s1: r = 1). The variable is named `name` and can be linked
 *  and bounded like any other. Boundary nodes on design faces get the
 *  formula, not the face interpolation. */
typedef enum {
  CGRID_ALG_TRANSLATE = 0,
  CGRID_ALG_TWIST = 1,
  CGRID_ALG_SHEAR = 2,
  CGRID_ALG_SCALE = 3
} cgrid_algebraic;
typedef struct {
  cgrid_algebraic kind;
  double v[3];       /* TRANSLATE/SHEAR direction, TWIST axis */
  double c[3];       /* TWIST axis point, SCALE center */
  double s[3];       /* ramp direction (unit) */
  double s0, s1;     /* ramp from 0 at s.x = s0 to 1 at s.x = s1 */
} cgrid_algebraic_dv;
CGRID_EXPORT cgrid_status cgrid_grid_add_algebraic_dv(cgrid_grid g, const char *name,
                                                      const cgrid_algebraic_dv *dv);

/** Interior design variable: the listed control nodes (linear node
 *  indices, none on a Dirichlet end of the grid) become Dirichlet nodes whose
 *  value is D times the unit vector dir; named `name`. Fixed points win. */
CGRID_EXPORT cgrid_status cgrid_grid_add_interior_dv(cgrid_grid g, const char *name, size_t n,
                                                     const int64_t *nodes, const double *dir);

/** Rows (docs/rows.md). A rigidly moved copy of grid g named `name`:
 *  node x goes to R x + t (R row-major 3x3, a proper rotation; about z,
 *  the top-left 2x2, for a 2-D grid), with g's faces, stations, weights,
 *  solver settings, algebraic and interior variables; vector directions,
 *  axes, centres and ramps move with it. A geometry_normal direction keeps
 *  its geometry's name (set the copy's own with cgrid_grid_set_direction).
 *  Any grid that is such a motion of an earlier grid with the same set-up
 *  (nodes and directions to 1e-12 relative, whether made by this call or
 *  given separately) solves no table: it uses the earlier one's, turned,
 *  and its points join that grid's row, one interpolation launch per row.
 *  CGRID_ROWS=0 in the environment turns the sharing off. */
CGRID_EXPORT cgrid_status cgrid_grid_copy(cgrid_grid g, const char *name, const double *R,
                                          const double *t, cgrid_grid *out);
/** A copy of geometry geom's original points (and cells) moved to R x + t. */
CGRID_EXPORT cgrid_status cgrid_geometry_copy(cgrid_geometry geom, const char *name,
                                              const double *R, const double *t,
                                              cgrid_geometry *out);
/** Tables of the last build: solved, loaded from the table cache, and
 *  shared (grids of a row that use another grid's table). */
CGRID_EXPORT cgrid_status cgrid_model_table_counts(cgrid_model m, int *solved, int *loaded,
                                                   int *shared);
/** The grid whose table g uses: g itself, or the first grid of g's row
 *  (rows: cgrid_grid_copy) when g shares that grid's table. After
 *  cgrid_model_prepare (the rows the build will find) or the build. */
CGRID_EXPORT cgrid_status cgrid_grid_table_source(cgrid_grid g, cgrid_grid *source);

typedef struct {
  int dim, n[3], periodic[3];
  size_t nnodes;
  int ndesign;    /* design points (table columns) of this grid */
  const char *name;
} cgrid_grid_info;
CGRID_EXPORT cgrid_status cgrid_grid_get_info(cgrid_grid g, cgrid_grid_info *info);
/** Node coordinates (borrowed, nnodes*dim). */
CGRID_EXPORT cgrid_status cgrid_grid_coords(cgrid_grid g, const double **x);
CGRID_EXPORT cgrid_status cgrid_model_find_grid(cgrid_model m, const char *name, cgrid_grid *g);
CGRID_EXPORT cgrid_status cgrid_model_num_grids(cgrid_model m, int *n);
CGRID_EXPORT cgrid_status cgrid_model_grid_at(cgrid_model m, int i, cgrid_grid *g);

/** Geometry: npts points of dimension dim (ncoords = npts*dim, copied). */
CGRID_EXPORT cgrid_status cgrid_geometry_create(cgrid_model m, const char *name, int dim,
                                                size_t npts, const double *coords, size_t ncoords,
                                                cgrid_geometry *geom);
/** Optional connectivity: ncells cells of nper point indices (2: curve
 *  segments, 3: triangles, 4: quads). Used for normals and output. */
CGRID_EXPORT cgrid_status cgrid_geometry_set_cells(cgrid_geometry g, int nper, size_t ncells,
                                                   const int64_t *conn);
CGRID_EXPORT cgrid_status cgrid_geometry_get_cells(cgrid_geometry g, int *nper, size_t *ncells,
                                                   const int64_t **conn);
CGRID_EXPORT cgrid_status cgrid_model_find_geometry(cgrid_model m, const char *name,
                                                    cgrid_geometry *g);
typedef struct {
  const char *name;
  int dim;
  size_t npts;
  int nper;       /* points per cell, 0 without connectivity */
  size_t ncells;
} cgrid_geometry_info;
CGRID_EXPORT cgrid_status cgrid_geometry_get_info(cgrid_geometry g, cgrid_geometry_info *info);
CGRID_EXPORT cgrid_status cgrid_model_num_geometries(cgrid_model m, int *n);
CGRID_EXPORT cgrid_status cgrid_model_geometry_at(cgrid_model m, int i, cgrid_geometry *g);
/** Original (deformed = 0) or last deformed (1) coordinates, borrowed.
 *  Both arrays are allocated with the geometry and keep their address
 *  until the model is destroyed; every deform overwrites the deformed one
 *  in place (the Python package's no-copy views rely on it). */
CGRID_EXPORT cgrid_status cgrid_geometry_coords(cgrid_geometry g, int deformed, const double **x,
                                                size_t *npts);
/** Unit normals at the points (2-D curves from neighbours, 3-D surfaces
 *  from connectivity), nnodes*dim, borrowed. */
CGRID_EXPORT cgrid_status cgrid_geometry_normals(cgrid_geometry g, const double **nrm);

/** Associate geometry with grid. moves = 0: located (and usable for fixed
 *  points and reports) but not moved by this grid (paper Fig. 6a). */
CGRID_EXPORT cgrid_status cgrid_model_associate(cgrid_model m, cgrid_grid g, cgrid_geometry geom,
                                                int moves);
/** Associate if any point of geom lies in g (checked at build); a
 *  geometry that ends up in no grid at all is an error. For defaults that
 *  pair every geometry with every grid. */
CGRID_EXPORT cgrid_status cgrid_model_associate_if_inside(cgrid_model m, cgrid_grid g,
                                                          cgrid_geometry geom);
/** Internal boundary conditions: the given points of geom (indices) are
 *  held; every corner of every cell holding one becomes Dirichlet zero in
 *  every associated grid, so they move by exactly zero. */
CGRID_EXPORT cgrid_status cgrid_model_fix_points(cgrid_model m, cgrid_geometry geom, size_t n,
                                                 const int64_t *idx);
/** Linking: a design variable `name` driving design points (given by their
 *  default names, e.g. "box.jmin.3", from any grid) with scale factors
 *  (NULL: all 1). Defined variables come first in the numbering; a design
 *  point no defined variable drives keeps its own variable. Use it for
 *  grouping (one DV around a whole perimeter), mirroring (scale -1),
 *  face-to-face copies, and one design vector shared by several grids. */
CGRID_EXPORT cgrid_status cgrid_model_define_dv(cgrid_model m, const char *name, int n,
                                                const char *const *targets, const double *scales);
/** Bounds of the design variable named `name` (checked at build). */
CGRID_EXPORT cgrid_status cgrid_model_set_dv_bounds(cgrid_model m, const char *name, double lo,
                                                    double hi);
CGRID_EXPORT cgrid_status cgrid_model_dv_bounds(cgrid_model m, int k, double *lo, double *hi);
/** CGRID_ERR_INVALID_ARG naming the first design value outside its bounds. */
CGRID_EXPORT cgrid_status cgrid_model_check_bounds(cgrid_model m, const double *D, size_t ndv);
/** Solver settings for the tables (default: multigrid to rtol 1e-10). */
CGRID_EXPORT cgrid_status cgrid_model_set_solve_opts(cgrid_model m, const cgrid_solve_opts *opts);

/** Prepare: check cells, number the design variables, locate every
 *  geometry point and apply fixed points; no table solves (cgrid check). */
CGRID_EXPORT cgrid_status cgrid_model_prepare(cgrid_model m);
/** Build: prepare if not done, then assemble boundary data and solve the
 *  tables. */
CGRID_EXPORT cgrid_status cgrid_model_build(cgrid_model m);
/** Point set added to a built model (a client's own points, e.g. a structural
 *  model's nodes): a geometry of npts points (ncoords = npts*dim, copied)
 *  located once in the grids given (ngrids of them; 0: every grid of its
 *  dimension that holds one of its points), which move it. Deform, JVP, VJP
 *  and the Jacobian then include it exactly as a geometry of the build (the
 *  same points give the same bits). It has no fixed points and no FFD
 *  lattice moves it. CGRID_ERR_NO_POINTS when a listed grid holds none of
 *  its points or no grid does; on any error the model is unchanged. */
CGRID_EXPORT cgrid_status cgrid_model_add_points(cgrid_model m, const char *name, int dim,
                                                 size_t npts, const double *coords, size_t ncoords,
                                                 int ngrids, const cgrid_grid *grids,
                                                 cgrid_geometry *geom);
/** Table cache on disk: a grid's table is stored under a 128-bit hash of
 *  everything it depends on (node coordinates, weights, axis ends, the
 *  assembled boundary data (stations, directions, face types), internal
 *  Dirichlet nodes, solver settings, format version) in
 *  $CGRID_TABLE_CACHE_DIR, else $XDG_CACHE_HOME/cgrid/tables, else
 *  ~/.cache/cgrid/tables; checksummed, written atomically, reloaded when the
 *  key matches, rebuilt when an entry is corrupt or truncated. Least recently
 *  used entries are evicted past $CGRID_TABLE_CACHE_MAX_MB (default 2048).
 *  $CGRID_TABLE_CACHE=0 or this call disables it. */
CGRID_EXPORT cgrid_status cgrid_model_set_table_cache(cgrid_model m, int enabled);
/** Keep the tables on the device as float32 (half the memory and traffic of
 *  `T D`; sums stay float64). The host copy and the cache stay float64. The
 *  error this adds is about 2e-8 of the largest displacement (docs/numerics.md). */
CGRID_EXPORT cgrid_status cgrid_model_set_table_float32(cgrid_model m, int on);

/** Table mode of the grids. TABLE: the sensitivity table T (one solve per
 *  design-variable column at build; deform, JVP and VJP are then table
 *  products). FREE: no table; every deform and JVP is one smoothing solve of
 *  the combined boundary data, every VJP one adjoint solve, whatever the
 *  number of design variables. AUTO (default): FREE for a grid whose table
 *  would take more than the memory cap. */
typedef enum { CGRID_TABLE_AUTO = 0, CGRID_TABLE_ON = 1, CGRID_TABLE_FREE = 2 } cgrid_table_mode;
/** mem_cap: bytes one grid's table may take in AUTO mode; 0: a quarter of
 *  the device's global memory (of the host's for the reference path). */
CGRID_EXPORT cgrid_status cgrid_model_set_table_mode(cgrid_model m, cgrid_table_mode mode,
                                                     uint64_t mem_cap);
/** 1 if grid g runs table-free: after build, as built; after prepare, as
 *  the build will choose. */
CGRID_EXPORT cgrid_status cgrid_grid_table_free(cgrid_grid g, int *table_free);
CGRID_EXPORT cgrid_status cgrid_model_table_cache_stats(cgrid_model m,
                                                        cgrid_kernel_cache_stats *st);
/** The cache folder: kind 0 kernels, 1 tables (created if missing). */
CGRID_EXPORT cgrid_status cgrid_cache_folder(int kind, char *buf, size_t n);
/** Progress of cgrid_model_build (per grid). */
CGRID_EXPORT cgrid_status cgrid_model_set_progress(cgrid_model m, cgrid_progress_fn fn, void *user);
/** Read a design vector file: one value per line, or "name value" per
 *  line (any order, each DV once), '#' comments. Errors name the line. */
CGRID_EXPORT cgrid_status cgrid_model_read_dv(cgrid_model m, const char *path, double *D,
                                              size_t ndv);
/** Cell quality of a grid: the smallest ratio over cells of the smallest to
 *  the largest corner Jacobian (1 for parallelograms, -> 0 nearly
 *  degenerate) and the linear index of that cell. */
CGRID_EXPORT cgrid_status cgrid_grid_quality(cgrid_grid g, double *min_ratio, size_t *cell);
/** CGRID_ERR_DEGENERATE naming the first folded or zero-volume cell (its
 *  index and location), CGRID_ERR_NOT_FINITE for a NaN node; the check
 *  the build makes, available as soon as the grid is made. */
CGRID_EXPORT cgrid_status cgrid_grid_check(cgrid_grid g);
CGRID_EXPORT cgrid_status cgrid_model_num_dvs(cgrid_model m, int *ndv);
/** Name of design variable k, e.g. "box.jmin.3" (borrowed). */
CGRID_EXPORT cgrid_status cgrid_model_dv_name(cgrid_model m, int k, const char **name);
CGRID_EXPORT cgrid_status cgrid_model_find_dv(cgrid_model m, const char *name, int *k);
/** Where design variable k sits: its grid and its parameters s[0..2] on
 *  the grid's index axes (an end is exactly 0 or 1). */
CGRID_EXPORT cgrid_status cgrid_model_dv_location(cgrid_model m, int k, cgrid_grid *g, double *s);

/** Deform every geometry: x = x_orig + sum_g W_g T_g L D, from the
 *  original coordinates, on the context's device. */
CGRID_EXPORT cgrid_status cgrid_model_deform(cgrid_model m, const double *D, size_t ndv);
/** Deform the geometries geoms[0..ngeom-1] by D into caller memory:
 *  out[i] (nout[i] = npts*dim values of geoms[i], point-major, owned by
 *  the caller) receives the coordinates cgrid_model_deform would give
 *  geoms[i], bit for bit; geometries not listed are not computed. Each
 *  result is written straight into out[i] (the reference path interpolates
 *  into it; a device's result is read into it), never through the model's
 *  arrays. The model's own state is left as the last cgrid_model_deform
 *  made it: cgrid_geometry_coords (deformed = 1), cgrid_grid_perturbation
 *  and what reads them (outputs, mesh quality) still give that
 *  deformation. CGRID_ERR_INVALID_ARG for a NULL array, a geometry of
 *  another model or listed twice, a wrong nout[i], or an out[i] that
 *  overlaps another out, D or the model's coordinate arrays; on any error
 *  the out arrays hold no defined values. */
CGRID_EXPORT cgrid_status cgrid_model_deform_into(cgrid_model m, const double *D, size_t ndv,
                                                  int ngeom, const cgrid_geometry *geoms,
                                                  double *const *out, const size_t *nout);
/** Perturbation field of grid g from the last deform (nnodes*dim). */
CGRID_EXPORT cgrid_status cgrid_grid_perturbation(cgrid_grid g, const double **field);
/** Table of grid g: T[(node*ncol + p)*dim + c] for its ncol design points
 *  (borrowed). Column p of the grid maps to global DVs by the linking. */
CGRID_EXPORT cgrid_status cgrid_grid_table(cgrid_grid g, const double **T, size_t *nnodes,
                                           int *ncol);
/** Forward product: out = J v for geometry geom (npts*dim). */
CGRID_EXPORT cgrid_status cgrid_model_jvp(cgrid_model m, cgrid_geometry geom, const double *v,
                                          size_t ndv, double *out, size_t nout);
/** Reverse product: out = J^T u summed over the geometries given, seeds
 *  u[i] has npts*dim values per geometry geoms[i]. Deterministic. On the
 *  reference path and on OpenCL CPU devices the seed is read in place
 *  (any address of aligned doubles); a GPU copies it first. */
CGRID_EXPORT cgrid_status cgrid_model_vjp(cgrid_model m, int ngeom, const cgrid_geometry *geoms,
                                          const double *const *u, double *out, size_t ndv);

/** Jacobian dx/dD of geometry geom: J[(p*dim + c)*ndv + k], computed from
 *  the tables, the interpolation weights, the linking and the FFD bases
 *  (not from JVPs). n = npts*dim*ndv. */
CGRID_EXPORT cgrid_status cgrid_model_jacobian(cgrid_model m, cgrid_geometry geom, double *J,
                                               size_t n);
/* ---- inverse design by least squares ------------------------------------ */
/** Singular values sigma_i <= CGRID_FIT_EPS_RANK * sigma_max of the Jacobian
 *  count as zero in the reported numerical rank: the tables come from
 *  iterative solves (default rtol 1e-10), so J is not resolved below that. */
#define CGRID_FIT_EPS_RANK 1e-10
/** Default truncation without Tikhonov: singular values sigma_i <=
 *  CGRID_FIT_RCOND * sigma_max are dropped from the solve. A direction of D
 *  that moves the geometry less than a thousandth as much as the strongest
 *  one costs a D of over a thousand times the displacement it makes; on the
 *  paper's Fig. 4/5 set-ups (NACA 0012 lower surface, upper surface held or
 *  in the cost) such directions fit only the target's noise (test_fit). */
#define CGRID_FIT_RCOND 1e-3
/** rcond value meaning "the default": CGRID_FIT_RCOND without Tikhonov;
 *  with a Tikhonov weight only the numerically zero singular values go. */
#define CGRID_FIT_RCOND_AUTO (-1.0)
/** How many null-space variables cgrid_fit_info lists. */
#define CGRID_FIT_NULL_LIST 32
typedef struct {
  double tikhonov;   /* weight of 1/2 lambda |D|^2 (smoothness/regularization), >= 0 */
  double rcond;      /* relative SVD cut-off: singular values sigma_i <= max(rcond,
                        CGRID_FIT_EPS_RANK) * sigma_max are dropped (truncated SVD);
                        0 keeps every nonzero one (the unregularized minimum-norm fit);
                        default CGRID_FIT_RCOND_AUTO. Unbounded fits only. */
  int bounds;        /* 1: keep every DV in its bounds (NLopt L-BFGS-B-like) */
  int max_iters;     /* bounded solver iteration cap (default 2000) */
  double tol;        /* bounded solver relative tolerance (default 1e-14) */
  int curve;         /* 1: target is a curve (2-D: a polyline through its points in
                        order; 3-D: a point cloud) sampled differently: minimize the
                        distance of every point to it (Gauss-Newton on the closest
                        points, up to 50 rounds) */
} cgrid_fit_opts;
typedef struct {
  double obj0, obj;  /* 1/2 |x(D) - target|^2 + 1/2 lambda |D|^2, at D = 0 and at the fit */
  double rms0, rms;  /* RMS point distance before and after */
  double rms_grad;   /* RMS of the (projected) gradient of obj at the fit; a truncated
                        fit leaves the dropped directions' part */
  int iterations;
  /* The Jacobian J (npts*dim x ndv) of the (last) fitted point set, from its SVD: */
  int rank;          /* numerical rank: singular values > CGRID_FIT_EPS_RANK * sigma_max */
  int kept;          /* singular values the solve used; rank with bounds or Tikhonov
                        (unless rcond is given) */
  double rcond_used; /* the relative cut-off applied: singular values <= rcond_used *
                        sigma_max were dropped (>= CGRID_FIT_EPS_RANK) */
  double sigma_max, sigma_min; /* largest and smallest of the ndv singular values (0 when
                                  there are fewer rows than variables) */
  double sigma_kept;   /* smallest kept singular value */
  double cond, cond_kept; /* sigma_max / sigma_min (inf when it is 0), sigma_max / sigma_kept */
  double max_abs_d;    /* max_k |D_k| of the answer */
  double target_scale; /* max point distance |target_p - x0_p| (curve: to the curve) */
  int nnull;           /* ndv - rank: directions of D that move no point */
  int null_dv[CGRID_FIT_NULL_LIST]; /* the first min(nnull, CGRID_FIT_NULL_LIST) variables
                        that span the null space: column-pivoted QR (LAPACK dgeqp3) of the
                        null-space right singular vectors, so fixing these variables at 0
                        leaves no null direction; the most independent first */
} cgrid_fit_info;
CGRID_EXPORT void cgrid_fit_opts_default(cgrid_fit_opts *o);
/** Find D minimizing 1/2 |x0 + J D - target|^2 + 1/2 lambda |D|^2 for
 *  geometry geom (target: npts*dim, point to point). Deformation is linear in
 *  D, so this is the exact least-squares problem. Without bounds: the SVD of
 *  J (LAPACK dgesvd), D = sum over kept i of v_i sigma_i/(sigma_i^2 + lambda)
 *  u_i^T (target - x0), the minimum-norm answer on the kept singular values
 *  (see rcond: by default a truncated SVD, so a rank-deficient or badly
 *  conditioned J gives a usable D, not one 1e5 times the displacements it
 *  makes; a target that is exactly some D needing singular values below
 *  the cut-off is met exactly only with rcond 0). With bounds: NLopt L-BFGS on the full quadratic (no truncation);
 *  the SVD is reported either way. With opts->curve the target may have any
 *  number of points (ntarget = count*dim) and the distance to it is
 *  minimized. */
CGRID_EXPORT cgrid_status cgrid_model_fit(cgrid_model m, cgrid_geometry geom, const double *target,
                                          size_t ntarget, const cgrid_fit_opts *opts, double *D,
                                          size_t ndv, cgrid_fit_info *info);

/** Write a float64 matrix (rows x cols, C order) as a NumPy .npy file. */
CGRID_EXPORT cgrid_status cgrid_write_npy(const char *path, size_t rows, size_t cols,
                                          const double *a);

/** Blocking (paper section II): blocked[k] = 1 when design variable k can
 *  move no point of any geometry it is meant to move, because Dirichlet
 *  nodes (fixed faces, internal boundary conditions) cut every path through
 *  unknown nodes from its boundary data to the cells holding the points.
 *  Needs only cgrid_model_prepare (no solve); FFD variables are never
 *  blocked. Returns the count in *nblocked. */
CGRID_EXPORT cgrid_status cgrid_model_blocked_dvs(cgrid_model m, unsigned char *blocked, size_t ndv,
                                                  size_t *nblocked);
/** Bounds helper: reach[k] = the largest displacement of any point of geom
 *  per unit change of design variable k (the largest column norm of J). */
CGRID_EXPORT cgrid_status cgrid_model_dv_reach(cgrid_model m, cgrid_geometry geom, double *reach,
                                               size_t ndv);
/** Smallest distance between two point subsets of geom (e.g. upper and
 *  lower surface) after deforming by D: a design vector that keeps
 *  *gap >= a minimum thickness keeps the surfaces from crossing. */
CGRID_EXPORT cgrid_status cgrid_model_min_gap(cgrid_model m, cgrid_geometry geom, size_t na,
                                              const int64_t *a, size_t nb, const int64_t *b,
                                              const double *D, size_t ndv, double *gap);

typedef struct {
  size_t inside;    /* located strictly inside the grid */
  size_t on_face;   /* located on the grid's outer boundary */
  size_t outside;   /* in no cell: not moved by this grid */
  size_t fixed_nodes; /* Dirichlet nodes made by fixed points */
} cgrid_location_report;
CGRID_EXPORT cgrid_status cgrid_model_location_report(cgrid_model m, cgrid_grid g,
                                                      cgrid_geometry geom,
                                                      cgrid_location_report *r);
/** Points of geom that lie in no grid that moves it and in the box of no
 *  FFD lattice associated with it (they never move). */
CGRID_EXPORT cgrid_status cgrid_model_unmoved_points(cgrid_model m, cgrid_geometry geom, size_t *n);
/** 1 when geom is held still on purpose: associated with control grids,
 *  every time with moves = 0, and with no FFD lattice. */
CGRID_EXPORT cgrid_status cgrid_model_geometry_held(cgrid_model m, cgrid_geometry geom, int *held);

/** Locate points in a grid without a model: cell (linear cell index,
 *  -1 outside) and local coordinates xi (npts*dim) per point. A point
 *  shared by cells goes to the lowest cell index; each point's answer does
 *  not depend on the other points, their order or the threads. */
CGRID_EXPORT cgrid_status cgrid_grid_locate(cgrid_grid g, size_t npts, const double *x,
                                            int64_t *cell, double *xi);
/** Map local coordinates back: x = X_cell(xi). */
CGRID_EXPORT cgrid_status cgrid_grid_map(cgrid_grid g, size_t npts, const int64_t *cell,
                                         const double *xi, double *x);

/* ---- free-form deformation (docs/numerics.md section 7), for comparison */
/* A trivariate lattice of n[0] x n[1] x n[2] control points in a box
 * (origin = control point (0,0,0), edge lengths along the box's own axes,
 * rotated by R = Rx Ry Rz about the origin, angles in degrees), as PyGeM
 * defines it. Design variables: 3 per control point, the displacement in
 * unit-box coordinates (mu, divided by the box length on that local axis),
 * numbered component-major (all x, then y, then z), control points (i,j,k)
 * with k fastest, named "<ffd>.<i>.<j>.<k>.<x|y|z>". Points outside the box
 * (local coordinates outside [0,1]^3) do not move. Owned by the model. */
typedef struct cgrid_ffd_s *cgrid_ffd;
typedef enum {
  CGRID_FFD_BERNSTEIN = 0, /* degree n-1 per axis (Sederberg-Parry, PyGeM) */
  CGRID_FFD_BSPLINE = 1    /* uniform clamped B-spline of a chosen degree per axis */
} cgrid_ffd_basis;

CGRID_EXPORT cgrid_status cgrid_ffd_create(cgrid_model m, const char *name, const int *n,
                                           const double *origin, const double *length,
                                           const double *rot_deg, cgrid_ffd *ffd);
/** Basis of the lattice (default Bernstein, degree n-1 on each axis; the
 *  degree argument is then ignored). CGRID_FFD_BSPLINE: degree >= 1, used
 *  on every axis and clamped to n-1 there (a 2-point axis is linear; degree
 *  n-1 is the Bernstein basis of that axis). */
CGRID_EXPORT cgrid_status cgrid_ffd_set_basis(cgrid_ffd f, cgrid_ffd_basis basis, int degree);
/** B-spline basis with its own degree per axis, each in 1..n[a]-1 (not
 *  clamped: a degree the axis cannot carry is an error). */
CGRID_EXPORT cgrid_status cgrid_ffd_set_bspline_degrees(cgrid_ffd f, const int *degree);
/** Read a PyGeM parameter file (.prm): the box, and the displacements into
 *  mu (3*n0*n1*n2 values in the DV order above, may be NULL). */
CGRID_EXPORT cgrid_status cgrid_ffd_read_prm(cgrid_model m, const char *name, const char *path,
                                             cgrid_ffd *ffd, double *mu, size_t nmu);
CGRID_EXPORT cgrid_status cgrid_model_associate_ffd(cgrid_model m, cgrid_ffd f,
                                                    cgrid_geometry geom);
/** Global index of the FFD's first design variable (after build). */
CGRID_EXPORT cgrid_status cgrid_ffd_first_dv(cgrid_ffd f, int *k0, int *count);
/** Lattice folding: with design vector D, the Jacobian determinant of the
 *  deformed map u -> x at the (n0+1)(n1+1)(n2+1) sample points of the box;
 *  nneg = how many are <= 0 (folded), loc = where the first one is (local
 *  coordinates), min_det the smallest relative to the undeformed box. */
CGRID_EXPORT cgrid_status cgrid_ffd_folding(cgrid_ffd f, const double *D, size_t ndv, size_t *nneg,
                                            double *loc, double *min_det);

/* ---- output sets: a command's files appear together or not at all ----- */
/* Declare the files a job reads (add_input) and writes (add), before the
 * work: an output that is an input (same device and inode: also through a
 * link or another spelling) is refused with CGRID_ERR_INVALID_ARG naming
 * both, unless in-place replacement is allowed; one file declared twice is
 * CGRID_ERR_DUPLICATE. Each output is written to the temporary
 * cgrid_outset_temp names, "<folder>/.cgrid-tmp.<pid>.<name>"; commit fsyncs
 * every temporary and only then renames them all (folders locked with
 * flock, so concurrent commits into a folder follow one another) and fsyncs
 * the folders; abort, destroy without commit, or any failure removes the
 * temporaries and renames nothing. The first temporary in a folder removes
 * stale ones there: those of processes that no longer run (or whose pid now
 * belongs to a process started after the file was written). What a kill in
 * the middle of the renames leaves: docs/output-safety.md. */
typedef struct cgrid_outset_s *cgrid_outset;
CGRID_EXPORT cgrid_status cgrid_outset_create(cgrid_outset *os);
/** Destroy; an uncommitted set is aborted first. */
CGRID_EXPORT cgrid_status cgrid_outset_destroy(cgrid_outset *os);
/** A file the job reads (a path that does not exist is ignored). */
CGRID_EXPORT cgrid_status cgrid_outset_add_input(cgrid_outset os, const char *path);
/** allow = 1: outputs may replace inputs (after the job has read them). */
CGRID_EXPORT cgrid_status cgrid_outset_allow_in_place(cgrid_outset os, int allow);
/** A file the job will write (its folder need not exist yet). */
CGRID_EXPORT cgrid_status cgrid_outset_add(cgrid_outset os, const char *path);
/** The temporary to write declared output `path` to (borrowed); creates the
 *  folder and clears it of stale temporaries the first time. */
CGRID_EXPORT cgrid_status cgrid_outset_temp(cgrid_outset os, const char *path, const char **tmp);
/** Make every output appear: CGRID_ERR_STATE if one was not written,
 *  CGRID_ERR_WRITE if the disk refuses. Ends the set either way. */
CGRID_EXPORT cgrid_status cgrid_outset_commit(cgrid_outset os);
/** Remove the temporaries, rename nothing; ends the set. */
CGRID_EXPORT cgrid_status cgrid_outset_abort(cgrid_outset os);
/** The declared outputs, in the order they are renamed. */
CGRID_EXPORT cgrid_status cgrid_outset_num(cgrid_outset os, size_t *n);
CGRID_EXPORT cgrid_status cgrid_outset_path(cgrid_outset os, size_t i, const char **path);

/* ---- case files (YAML; docs/case-file.md) ------------------------------ */
typedef struct cgrid_case_s *cgrid_case;
/** Load a case: context (device: NULL uses the case's `device`, then
 *  $CGRID_DEVICE), geometries from files or generators, control grids,
 *  associations, fixed points. The model is not built. Errors name the
 *  file, line and key ("case.yaml:14: control_grids[0].faces.jmin.stations:
 *  expected a number, got 'x'"). */
CGRID_EXPORT cgrid_status cgrid_case_load(const char *path, const char *device, cgrid_case *c);
CGRID_EXPORT cgrid_status cgrid_case_destroy(cgrid_case *c);
CGRID_EXPORT cgrid_model cgrid_case_model(cgrid_case c);
CGRID_EXPORT cgrid_context cgrid_case_context(cgrid_case c);
/** The case's `checks:` (minimum gaps between point subsets) for design
 *  vector D: CGRID_ERR_INVALID_ARG naming the first one violated. */
CGRID_EXPORT cgrid_status cgrid_case_check(cgrid_case c, const double *D, size_t ndv);
/** Write every deformed geometry in its input format and as VTK, and every
 *  control grid with its perturbation, into dir (created if missing), as
 *  one output set (all files or none; an input file is never replaced).
 *  Lists the files written through `written` (may be NULL). */
CGRID_EXPORT cgrid_status cgrid_case_write_outputs(cgrid_case c, const char *dir,
                                                   void (*written)(const char *path, void *user),
                                                   void *user);
/** The files the case read: the case file, then every geometry, grid and
 *  .prm file in the order loaded (borrowed paths). */
CGRID_EXPORT cgrid_status cgrid_case_num_inputs(cgrid_case c, int *n);
CGRID_EXPORT cgrid_status cgrid_case_input(cgrid_case c, int i, const char **path);
/** The two halves of cgrid_case_write_outputs for a caller's output set:
 *  declare every file it would write into dir (before any work, so that a
 *  clash is refused first), then, after the deform, write them to os's
 *  temporaries; cgrid_outset_commit makes them appear. */
CGRID_EXPORT cgrid_status cgrid_case_declare_outputs(cgrid_case c, const char *dir,
                                                     cgrid_outset os);
CGRID_EXPORT cgrid_status cgrid_case_write_into(cgrid_case c, const char *dir, cgrid_outset os);

/* ---- meshes and geometry files ----------------------------------------- */
/** What a file holds: points (all blocks/zones concatenated), optional
 *  cells, SU2 markers, structured blocks. Read once, written back in the
 *  same format with new coordinates (everything else preserved). */
typedef struct cgrid_mesh_s *cgrid_mesh;

typedef enum {
  CGRID_FMT_AUTO = 0,    /* by extension, then content */
  CGRID_FMT_POINTS,      /* "x y [z]" columns, '#' comments (.xyz .txt .pts .csv) */
  CGRID_FMT_AIRFOIL,     /* Selig or Lednicer airfoil .dat */
  CGRID_FMT_PLOT3D,      /* grid file, ASCII or binary, single/multi-block (.x .xyz .p3d .g) */
  CGRID_FMT_STL,         /* ASCII or binary (.stl) */
  CGRID_FMT_SU2,         /* SU2 native mesh (.su2) */
  CGRID_FMT_SU2_SURFACE, /* SU2 SURFACE_FILE: "GlobalID x y [z]" (write; also read) */
  CGRID_FMT_CGNS,        /* CGNS via libcgns (.cgns) */
  CGRID_FMT_NPY,         /* NumPy .npy, float64 (n, 2|3) */
  CGRID_FMT_VTK          /* VTK output: .vtk legacy, .vtu .vtp .vts XML (write only) */
} cgrid_format;

typedef struct {
  const char *format_name; /* "points", "selig", "lednicer", "plot3d-ascii", ... */
  int dim;
  size_t npts;
  int nper;                /* cells: points per cell (0: none; mixed SU2: 0) */
  size_t ncells;
  int nmarkers;
  int nblocks;             /* structured blocks (Plot3D) or zones (CGNS) */
} cgrid_mesh_info;

/** Read a file. dim_hint: 2 or 3 to force the dimension of column files
 *  and Plot3D (0: detect). Errors name the file, the line and what was
 *  expected. */
CGRID_EXPORT cgrid_status cgrid_mesh_read(const char *path, cgrid_format fmt, int dim_hint,
                                          cgrid_mesh *mesh);
CGRID_EXPORT cgrid_status cgrid_mesh_destroy(cgrid_mesh *mesh);
CGRID_EXPORT cgrid_status cgrid_mesh_get_info(cgrid_mesh mesh, cgrid_mesh_info *info);
CGRID_EXPORT cgrid_status cgrid_mesh_coords(cgrid_mesh mesh, const double **x);
/** Cells for normals and output (uniform kind), NULL if none. */
CGRID_EXPORT cgrid_status cgrid_mesh_cells(cgrid_mesh mesh, int *nper, size_t *ncells,
                                           const int64_t **conn);
/** Name of marker i and its point indices (ascending, unique; borrowed). */
CGRID_EXPORT cgrid_status cgrid_mesh_marker(cgrid_mesh mesh, int i, const char **name, size_t *npts,
                                            const int64_t **idx);
CGRID_EXPORT cgrid_status cgrid_mesh_find_marker(cgrid_mesh mesh, const char *name, int *i);
/** Node counts of structured block b (Plot3D blocks, CGNS zones). */
CGRID_EXPORT cgrid_status cgrid_mesh_block_dims(cgrid_mesh mesh, int b, int *dims);
/** The file the mesh was read from. */
CGRID_EXPORT const char *cgrid_mesh_path(cgrid_mesh mesh);
/** Write the mesh in the format it was read in, with coordinates x (npts*dim;
 *  NULL: the original ones). Temporary file + rename: no partial output. */
CGRID_EXPORT cgrid_status cgrid_mesh_write(cgrid_mesh mesh, const double *x, const char *path);
/** Write as another format: VTK (.vtk/.vtu/.vtp/.vts by extension), points,
 *  SU2 surface file (marker points; marker -1: all points), NPY. */
CGRID_EXPORT cgrid_status cgrid_mesh_write_as(cgrid_mesh mesh, const double *x, cgrid_format fmt,
                                              int marker, const char *path);
/** Format from a name ("su2", "plot3d", ...) or CGRID_FMT_AUTO if unknown. */
CGRID_EXPORT cgrid_format cgrid_format_from_name(const char *name);

/** Element quality of a deformed mesh. The elements rated: SU2 volume
 *  elements (not the markers' boundary elements), STL facets, the cells of
 *  Plot3D blocks and CGNS structured zones (quads, hexahedra); lines,
 *  vertices and polygons have no sign and are not rated, nor are CGNS
 *  unstructured zones (no connectivity is read). An element's signed
 *  measure is taken at each corner: the simplex of the corner and its edge
 *  neighbours (the triangle or tetrahedron itself, a quad's 4 corner
 *  triangles, a hexahedron's 8 corner tetrahedra, a prism's 6, a pyramid's
 *  4 base corners); a surface element in 3-D uses its area along its
 *  original corner normal. Its ratio is the smallest over its corners of
 *  deformed / original measure: 1 for a rigid motion (of a surface
 *  element: a motion without turning; a turn by more than 90 degrees reads
 *  as inverted), <= 0 for an element turned inside out or flattened
 *  (inverted). Corners of zero measure in
 *  the original (relative to 1e-12 of the product of their edge lengths)
 *  are skipped; an element with no other corner is degenerate. */
typedef struct {
  size_t nelem;           /* elements rated */
  size_t ninverted;       /* rated elements with ratio <= 0 (or NaN) */
  size_t ndegenerate;     /* elements flat in the original, not rated */
  double worst;           /* smallest ratio (1 when nothing is rated) */
  int64_t worst_elem;     /* its index in the mesh's element list (SU2 NELEM order,
                             STL facet, block cells i fastest), -1 none */
  const char *worst_kind; /* "triangle", "quadrilateral", "tetrahedron",
                             "hexahedron", "prism", "pyramid" ("" none; static) */
  double where[3];        /* its centroid in the original coordinates */
  double step;            /* max_step > 0: the largest t <= max_step such that
                             x0 + s (x - x0) inverts no element for s < t
                             (max_step when none inverts); max_step 0: 0 */
  int64_t step_elem;      /* the element that limits step (-1 none) */
  const char *step_kind;  /* its kind and centroid, as for the worst */
  double step_where[3];
} cgrid_mesh_quality_info;
/** Quality of coordinates x (nx = npts*dim) against the mesh's own, as
 *  read. The step is exact: along x0 + t (x - x0) each corner measure is a
 *  polynomial of degree 2 (2-D) or 3 (3-D) in t, whose first root is
 *  bracketed between the roots of its derivative and bisected to 1e-15
 *  relative (a root of multiplicity k, where the polynomial stays within
 *  rounding of 0, to about 1e-16^(1/k)); the step returned is on the safe
 *  side of it. Deformation is linear in the design vector, so for x = x(D)
 *  the step is how far t D can go. */
CGRID_EXPORT cgrid_status cgrid_mesh_quality(cgrid_mesh mesh, const double *x, size_t nx,
                                             double max_step, cgrid_mesh_quality_info *q);
/** Element quality (cgrid_mesh_quality) of geometry geom's file after the
 *  last deform: the whole mesh as cgrid_case_write_outputs writes it (the
 *  points the geometry does not hold keep their place). A geometry that was
 *  not read from a file with elements rates nothing (q->nelem = 0). */
CGRID_EXPORT cgrid_status cgrid_case_mesh_quality(cgrid_case c, cgrid_geometry geom,
                                                  double max_step, cgrid_mesh_quality_info *q);

/* ---- output ------------------------------------------------------------ */
/** Legacy VTK UNSTRUCTURED_GRID of a geometry (original or deformed
 *  coordinates; its cells if any, else in 2-D a VTK_LINE cell per segment
 *  of the curve, in 3-D vertices) with the point vectors "displacement"
 *  (deformed - original; zero for the original), as `cgrid deform` writes
 *  it. Written to a temporary file and renamed: a failure leaves no
 *  partial file. */
CGRID_EXPORT cgrid_status cgrid_write_vtk_geometry(cgrid_geometry g, int deformed,
                                                   const char *path);
/** Legacy VTK structured grid of a control grid with its perturbation
 *  field of the last deform (vector "perturbation", scalar "magnitude"). */
CGRID_EXPORT cgrid_status cgrid_write_vtk_grid(cgrid_grid g, const char *path);

/** mkdir -p: create a folder and its parents (existing ones are fine). */
CGRID_EXPORT cgrid_status cgrid_make_folder(const char *path);

/** Airfoil generator: NACA 4-digit (e.g. "0012"), closed trailing edge,
 *  npts points (odd), trailing edge -> upper -> leading edge -> lower ->
 *  trailing edge, cosine spacing, chord 1. out: 2*npts. */
CGRID_EXPORT cgrid_status cgrid_naca4(const char *digits, int npts, double *out);

#ifdef __cplusplus
}
#endif
#endif /* CGRID_H */
