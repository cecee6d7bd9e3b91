/* OpenCL internals: only the device layer and the OpenCL backend include
 * this header (and so the OpenCL headers). */
#ifndef CGRID_CL_IMPL_H
#define CGRID_CL_IMPL_H

#define CL_TARGET_OPENCL_VERSION 120
#include <CL/cl.h>

#include "cgrid_impl.h"

typedef struct {
  cl_platform_id platform;
  cl_device_id device;
  cgrid_device_info info;
} cgrid_cl_device;

/* Enumerate every device of every platform. *devs is malloc'd (caller
 * frees); on failure *reason says why OpenCL is unavailable. */
int cgrid_cl_enumerate(cgrid_cl_device **devs, const char **reason);

/* Programs are built once per context and kept by name. */
#define CGRID_CL_MAX_PROGRAMS 8
typedef struct {
  char name[32];
  cl_program program;
  uint64_t key; /* of its cache entry */
  int cached;   /* loaded from or written to the cache */
} cgrid_cl_program_slot;

#define CGRID_CL_MAX_KERNELS 32
typedef struct {
  char name[32];
  cl_kernel kernel;
} cgrid_cl_kernel_slot;

struct cgrid_cl_state {
  cgrid_cl_device dev;
  int cpu; /* a CPU device: kernels take whole rows / node blocks per work-item */
  int pocl;     /* the PoCL platform (its own kernel cache, binaries that compile everything) */
  size_t align; /* CL_DEVICE_MEM_BASE_ADDR_ALIGN in bytes: CL_MEM_USE_HOST_PTR arrays */
  cl_context context;
  cl_command_queue queue;
  cgrid_cl_program_slot programs[CGRID_CL_MAX_PROGRAMS];
  int nprograms;
  cgrid_cl_kernel_slot kernels[CGRID_CL_MAX_KERNELS]; /* shared, context-owned */
  int nkernels;
  /* The last freed blocked-multigrid state (up to CGRID_CL_SPARE_MAX
   * bytes), for the next solve: its pages are already mapped, where a new
   * buffer pays a page fault per 4 KB on first touch (a third of a 201x81
   * table build's solve). NULL: none. [0]: the double state, [1]: the
   * float state of mixed-precision cycles. */
  cl_mem spare[2];
  size_t spare_bytes[2];
};
#define CGRID_CL_SPARE_MAX ((size_t)128 << 20)

static inline struct cgrid_cl_state *cgrid_cl(cgrid_context ctx) {
  return (struct cgrid_cl_state *)ctx->impl;
}

/* The backend's table entries (device_cl.c, cl_program.c). */
int cgrid_cl_list(cgrid_device_info **infos, const char **reason);
cgrid_status cgrid_cl_open(cgrid_context ctx, int index, cgrid_device_caps *caps);
void cgrid_cl_close(cgrid_context ctx);
cgrid_status cgrid_cl_build_all(cgrid_context ctx, int *nprograms);

const char *cgrid_cl_error_name(cl_int err);
/* The whole of a device info string (malloc'd; NULL if the driver has none). */
char *cgrid_cl_device_str(cl_device_id d, cl_device_info what);

/* CL_* error → cgrid status with "CL_X in call(what): detail". */
#define CGRID_CL_CHECK(err, call, what)                                                   \
  do {                                                                                  \
    cl_int cgrid_e_ = (err);                                                            \
    if (cgrid_e_ != CL_SUCCESS)                                                         \
      return CGRID_ERR(CGRID_ERR_OPENCL, "%s in %s(%s)", cgrid_cl_error_name(cgrid_e_), \
                       call, what);                                                     \
  } while (0)


/* Program `name` (a kernels/<name>.cl file): from the context, from the
 * on-disk binary cache, or built from source. */
cgrid_status cgrid_cl_program(cgrid_context ctx, const char *name, cl_program *prog);
cgrid_status cgrid_cl_kernel(cgrid_context ctx, const char *prog, const char *kernel,
                             cl_kernel *k);

/* A context-owned kernel, created once (do not release). */
cgrid_status cgrid_cl_shared_kernel(cgrid_context ctx, const char *prog, const char *kernel,
                                    cl_kernel *k);

/* Set arguments from a list of (size, pointer) pairs, then launch a
 * context-owned kernel over `global` work-items (0: only set them). */
typedef struct {
  size_t size;
  const void *ptr;
} karg;
#define MEM(b) {sizeof(cl_mem), &(b)->p}
#define MEM_CL(m) {sizeof(cl_mem), &(m)}
cgrid_status cgrid_cl_launch(cgrid_context ctx, const char *prog, const char *name, size_t global,
                             const karg *args, int nargs);
/* Enqueue a kernel whose arguments are set over `global` work-items. */
cgrid_status cgrid_cl_enqueue(cgrid_context ctx, cl_kernel k, size_t global, const char *name);
/* The same with work-groups of wg (or the kernel's limit). */
cgrid_status cgrid_cl_enqueue_wg(cgrid_context ctx, cl_kernel k, size_t global, size_t wg,
                                 const char *name);

/* A smoother's device data (backend_cl.c). */
typedef struct {
  cl_mem mask, w, wadj, diag, u, v, src, res, part, part0;
  size_t cap; /* doubles in u, v, src and res */
  int pcap;   /* rhs capacity of part/part0 */
  cl_kernel jacobi, residual, rb;
  int inplace; /* red-black half-sweeps in place: no periodic axis of odd length */
} cl_smoother;
int cgrid_cl_pack_ends(const struct cgrid_smoother_s *s); /* 2 bits per axis end */
/* A buffer (host: copied in, read-only) or scratch; what names it in errors. */
cgrid_status cgrid_cl_make_buffer(cgrid_context ctx, size_t bytes, const void *host, cl_mem *m,
                                  const char *what);
void cgrid_cl_release(cl_mem *m); /* NULL-safe; sets *m to NULL */

/* Blocked multigrid (backend_cl_mg.c). */
cgrid_status cgrid_cl_mg_blk_load(struct cgrid_mg *mg, const cgrid_cols *t);
cgrid_status cgrid_cl_mg_blk_store(struct cgrid_mg *mg, const cgrid_cols *t);
cgrid_status cgrid_cl_mg_blk_cycle(struct cgrid_mg *mg, int cycle, const int *active, double *rn,
                                   double *rn0);
void cgrid_cl_mg_blk_free(struct cgrid_mg *mg);

/* Model operations of the OpenCL backend (backend_cl_interp.c). */
cgrid_status cgrid_cl_buf_alloc(cgrid_context ctx, cgrid_buf *b, size_t bytes, const void *init);
void cgrid_cl_buf_free(cgrid_context ctx, cgrid_buf *b);
cgrid_status cgrid_cl_buf_write(cgrid_context ctx, cgrid_buf *b, const void *src);
cgrid_status cgrid_cl_buf_alloc_host(cgrid_context ctx, cgrid_buf *b, size_t bytes, void *host);
cgrid_status cgrid_cl_buf_wrap_read(cgrid_context ctx, cgrid_buf *b, size_t bytes,
                                    const void *host);
cgrid_status cgrid_cl_buf_write_finite(cgrid_context ctx, cgrid_buf *b, const double *src,
                                       size_t *bad);
cgrid_status cgrid_cl_buf_read(cgrid_context ctx, const cgrid_buf *b, void *dst);
cgrid_status cgrid_cl_field(cgrid_context ctx, size_t nnodes, int ncol, int dim,
                            const cgrid_buf *T, const cgrid_buf *v, cgrid_buf *field);
cgrid_status cgrid_cl_field_t(cgrid_context ctx, size_t nnodes, int ncol, int dim,
                              const cgrid_buf *T, const cgrid_buf *g, cgrid_buf *part,
                              cgrid_buf *gcol);
cgrid_status cgrid_cl_interp(cgrid_context ctx, const cgrid_interp *ip, const cgrid_buf *field,
                             const cgrid_buf *x_in, cgrid_buf *x_out);
cgrid_status cgrid_cl_interp_t(cgrid_context ctx, const cgrid_interp *ip, const cgrid_buf *u,
                               cgrid_buf *g);

cgrid_status cgrid_cl_ffd_apply(cgrid_context ctx, const cgrid_ffd_points *fp, const cgrid_buf *P,
                                const cgrid_buf *x_in, cgrid_buf *x_out);
cgrid_status cgrid_cl_ffd_apply_t(cgrid_context ctx, const cgrid_ffd_points *fp,
                                  const cgrid_buf *s, cgrid_buf *G);

/* Embedded kernel sources (generated at build time). */
const char *cgrid_embedded_kernel(const char *name);

#endif
