/* OpenCL device layer: enumeration, naming of errors, context and queue. */
#define _GNU_SOURCE /* sched_getaffinity, CPU_COUNT */
#include <omp.h>
#ifdef __linux__
#include <sched.h>
#endif
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cl_impl.h"

const char *cgrid_cl_error_name(cl_int err) {
  switch (err) {
#define E(x) \
  case x:    \
    return #x;
    E(CL_SUCCESS) E(CL_DEVICE_NOT_FOUND) E(CL_DEVICE_NOT_AVAILABLE) E(CL_COMPILER_NOT_AVAILABLE)
    E(CL_MEM_OBJECT_ALLOCATION_FAILURE) E(CL_OUT_OF_RESOURCES) E(CL_OUT_OF_HOST_MEMORY)
    E(CL_PROFILING_INFO_NOT_AVAILABLE) E(CL_MEM_COPY_OVERLAP) E(CL_IMAGE_FORMAT_MISMATCH)
    E(CL_IMAGE_FORMAT_NOT_SUPPORTED) E(CL_BUILD_PROGRAM_FAILURE) E(CL_MAP_FAILURE)
    E(CL_MISALIGNED_SUB_BUFFER_OFFSET) E(CL_COMPILE_PROGRAM_FAILURE) E(CL_LINKER_NOT_AVAILABLE)
    E(CL_LINK_PROGRAM_FAILURE) E(CL_DEVICE_PARTITION_FAILED) E(CL_KERNEL_ARG_INFO_NOT_AVAILABLE)
    E(CL_INVALID_VALUE) E(CL_INVALID_DEVICE_TYPE) E(CL_INVALID_PLATFORM) E(CL_INVALID_DEVICE)
    E(CL_INVALID_CONTEXT) E(CL_INVALID_QUEUE_PROPERTIES) E(CL_INVALID_COMMAND_QUEUE)
    E(CL_INVALID_HOST_PTR) E(CL_INVALID_MEM_OBJECT) E(CL_INVALID_IMAGE_FORMAT_DESCRIPTOR)
    E(CL_INVALID_IMAGE_SIZE) E(CL_INVALID_SAMPLER) E(CL_INVALID_BINARY) E(CL_INVALID_BUILD_OPTIONS)
    E(CL_INVALID_PROGRAM) E(CL_INVALID_PROGRAM_EXECUTABLE) E(CL_INVALID_KERNEL_NAME)
    E(CL_INVALID_KERNEL_DEFINITION) E(CL_INVALID_KERNEL) E(CL_INVALID_ARG_INDEX)
    E(CL_INVALID_ARG_VALUE) E(CL_INVALID_ARG_SIZE) E(CL_INVALID_KERNEL_ARGS)
    E(CL_INVALID_WORK_DIMENSION) E(CL_INVALID_WORK_GROUP_SIZE) E(CL_INVALID_WORK_ITEM_SIZE)
    E(CL_INVALID_GLOBAL_OFFSET) E(CL_INVALID_EVENT_WAIT_LIST) E(CL_INVALID_EVENT)
    E(CL_INVALID_OPERATION) E(CL_INVALID_GL_OBJECT) E(CL_INVALID_BUFFER_SIZE)
    E(CL_INVALID_MIP_LEVEL) E(CL_INVALID_GLOBAL_WORK_SIZE) E(CL_INVALID_PROPERTY)
    E(CL_INVALID_IMAGE_DESCRIPTOR) E(CL_INVALID_COMPILER_OPTIONS) E(CL_INVALID_LINKER_OPTIONS)
    E(CL_INVALID_DEVICE_PARTITION_COUNT)
#undef E
    case -1001:
      return "CL_PLATFORM_NOT_FOUND_KHR";
    default:
      return "CL_UNKNOWN_ERROR";
  }
}

char *cgrid_cl_device_str(cl_device_id d, cl_device_info what) {
  size_t len = 0;
  if (clGetDeviceInfo(d, what, 0, NULL, &len) != CL_SUCCESS) return NULL;
  char *s = malloc(len + 1);
  if (s && clGetDeviceInfo(d, what, len, s, NULL) != CL_SUCCESS) {
    free(s);
    return NULL;
  }
  if (s) s[len] = '\0';
  return s;
}

/* A device string into a fixed field: cut to fit (PoCL's version string
 * is longer than 64 bytes), "?" where the driver gives none. */
static void get_str(cl_device_id d, cl_device_info what, char *buf, size_t n) {
  char *s = cgrid_cl_device_str(d, what);
  snprintf(buf, n, "%s", s ? s : "?");
  free(s);
}

static char reason_buf[512];

/* PoCL's CPU driver starts its worker threads unpinned, and Linux first
 * runs them on the core of the thread that made them: on 2 cores the first
 * kernels of a process ran at half speed until the scheduler spread them
 * (the first ten deformations of 10^6 points took 11 ms instead of 6).
 * POCL_AFFINITY=1 pins worker i to CPU i: set it before PoCL starts, unless
 * the user set it, and only where this process may run on CPUs 0 to n-1,
 * the ones PoCL would pin to. */
static void pocl_defaults(void) {
#ifdef __linux__
  static int done;
  if (done++ || getenv("POCL_AFFINITY")) return;
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof set, &set)) return;
  for (int i = 0, n = CPU_COUNT(&set); i < n; i++)
    if (!CPU_ISSET(i, &set)) return;
  setenv("POCL_AFFINITY", "1", 0);
#endif
}

int cgrid_cl_enumerate(cgrid_cl_device **devs, const char **reason) {
  *devs = NULL;
  *reason = NULL;
  pocl_defaults();
  cl_uint np = 0;
  cl_int err = clGetPlatformIDs(0, NULL, &np);
  if (err != CL_SUCCESS || np == 0) {
    snprintf(reason_buf, sizeof reason_buf,
             "no OpenCL platform found (clGetPlatformIDs: %s); install an ICD such as Debian's "
             "pocl-opencl-icd or a GPU driver's, and check OCL_ICD_VENDORS",
             err != CL_SUCCESS ? cgrid_cl_error_name(err) : "0 platforms");
    *reason = reason_buf;
    return 0;
  }
  cl_platform_id *plats = calloc(np, sizeof *plats);
  if (!plats) return 0;
  clGetPlatformIDs(np, plats, NULL);
  int count = 0, cap = 0;
  for (cl_uint p = 0; p < np; p++) {
    cl_uint nd = 0;
    if (clGetDeviceIDs(plats[p], CL_DEVICE_TYPE_ALL, 0, NULL, &nd) != CL_SUCCESS || nd == 0)
      continue;
    cl_device_id *ids = calloc(nd, sizeof *ids);
    if (!ids) continue;
    clGetDeviceIDs(plats[p], CL_DEVICE_TYPE_ALL, nd, ids, NULL);
    char pname[128] = "?";
    clGetPlatformInfo(plats[p], CL_PLATFORM_NAME, sizeof pname, pname, NULL);
    pname[sizeof pname - 1] = '\0';
    for (cl_uint d = 0; d < nd; d++) {
      if (count == cap) {
        cap = cap ? 2 * cap : 8;
        cgrid_cl_device *nw = realloc(*devs, cap * sizeof **devs);
        if (!nw) break;
        *devs = nw;
      }
      cgrid_cl_device *cd = &(*devs)[count];
      memset(cd, 0, sizeof *cd);
      cd->platform = plats[p];
      cd->device = ids[d];
      cgrid_device_info *in = &cd->info;
      in->index = count;
      snprintf(in->platform, sizeof in->platform, "%s", pname);
      get_str(ids[d], CL_DEVICE_NAME, in->name, sizeof in->name);
      get_str(ids[d], CL_DEVICE_VENDOR, in->vendor, sizeof in->vendor);
      get_str(ids[d], CL_DRIVER_VERSION, in->driver, sizeof in->driver);
      get_str(ids[d], CL_DEVICE_VERSION, in->version, sizeof in->version);
      cl_device_type t = 0;
      clGetDeviceInfo(ids[d], CL_DEVICE_TYPE, sizeof t, &t, NULL);
      snprintf(in->type, sizeof in->type, "%s",
               (t & CL_DEVICE_TYPE_GPU)           ? "gpu"
               : (t & CL_DEVICE_TYPE_CPU)         ? "cpu"
               : (t & CL_DEVICE_TYPE_ACCELERATOR) ? "accelerator"
                                                  : "other");
      cl_uint cu = 0;
      clGetDeviceInfo(ids[d], CL_DEVICE_MAX_COMPUTE_UNITS, sizeof cu, &cu, NULL);
      in->compute_units = cu;
      cl_ulong m = 0;
      clGetDeviceInfo(ids[d], CL_DEVICE_GLOBAL_MEM_SIZE, sizeof m, &m, NULL);
      in->global_mem = m;
      m = 0;
      clGetDeviceInfo(ids[d], CL_DEVICE_MAX_MEM_ALLOC_SIZE, sizeof m, &m, NULL);
      in->max_alloc = m;
      cl_device_fp_config fp = 0;
      clGetDeviceInfo(ids[d], CL_DEVICE_DOUBLE_FP_CONFIG, sizeof fp, &fp, NULL);
      in->fp64 = fp != 0;
      count++;
    }
    free(ids);
  }
  free(plats);
  if (count == 0) {
    snprintf(reason_buf, sizeof reason_buf,
             "OpenCL platforms exist but report no devices (clGetDeviceIDs)");
    *reason = reason_buf;
  }
  return count;
}

const char *cgrid_opencl_unavailable_reason(void) {
  cgrid_cl_device *devs;
  const char *reason;
  int n = cgrid_cl_enumerate(&devs, &reason);
  free(devs);
  return n > 0 ? NULL : reason;
}

cgrid_status cgrid_cl_open(cgrid_context ctx, int index, cgrid_device_caps *caps) {
  cgrid_cl_device *devs;
  const char *reason;
  int n = cgrid_cl_enumerate(&devs, &reason);
  if (index < 0 || index >= n) {
    free(devs);
    return CGRID_ERR(CGRID_ERR_NO_DEVICE, "device index %d out of range (%d devices)", index, n);
  }
  struct cgrid_cl_state *cl;
  cgrid_status st = cgrid_calloc(1, sizeof *cl, &cl);
  if (st) {
    free(devs);
    return st;
  }
  cl->dev = devs[index];
  cl->cpu = !strcmp(cl->dev.info.type, "cpu");
  cl->pocl = strstr(cl->dev.info.platform, "Portable Computing Language") != NULL;
  free(devs);
  ctx->impl = cl;
  snprintf(ctx->device_name, sizeof ctx->device_name, "%s", cl->dev.info.name);
  cl_int err;
  cl_context_properties props[] = {CL_CONTEXT_PLATFORM, (cl_context_properties)cl->dev.platform,
                                   0};
  cl->context = clCreateContext(props, 1, &cl->dev.device, NULL, NULL, &err);
  CGRID_CL_CHECK(err, "clCreateContext", cl->dev.info.name);
  cl->queue = clCreateCommandQueue(cl->context, cl->dev.device, 0, &err);
  CGRID_CL_CHECK(err, "clCreateCommandQueue", cl->dev.info.name);
  cl_uint bits = 0;
  if (clGetDeviceInfo(cl->dev.device, CL_DEVICE_MEM_BASE_ADDR_ALIGN, sizeof bits, &bits, NULL) !=
          CL_SUCCESS ||
      bits < 8)
    bits = 8 * CGRID_HOST_ALIGN; /* unknown: ask for a page */
  cl->align = bits / 8;
  const cgrid_device_info *in = &cl->dev.info;
  *caps = (cgrid_device_caps){
      .kind = cl->cpu                    ? CGRID_KIND_CPU
              : !strcmp(in->type, "gpu") ? CGRID_KIND_GPU
                                         : CGRID_KIND_OTHER,
      .host_memory = cl->cpu, /* CL_MEM_USE_HOST_PTR arrays are the storage */
      .align = cl->align,
      .compute_units = in->compute_units ? (int)in->compute_units : omp_get_num_procs(),
      .global_mem = in->global_mem,
      .fp64 = in->fp64,
      .mg_blocks = cl->cpu,
      .host_tables = cl->cpu,
  };
  return CGRID_SUCCESS;
}

void cgrid_cl_close(cgrid_context ctx) {
  struct cgrid_cl_state *cl = cgrid_cl(ctx);
  if (!cl) return;
  for (int k = 0; k < 2; k++)
    if (cl->spare[k]) clReleaseMemObject(cl->spare[k]);
  for (int i = 0; i < cl->nkernels; i++) clReleaseKernel(cl->kernels[i].kernel);
  for (int i = 0; i < cl->nprograms; i++) clReleaseProgram(cl->programs[i].program);
  if (cl->queue) clReleaseCommandQueue(cl->queue);
  if (cl->context) clReleaseContext(cl->context);
  free(cl);
  ctx->impl = NULL;
}

int cgrid_cl_list(cgrid_device_info **infos, const char **reason) {
  cgrid_cl_device *devs;
  int n = cgrid_cl_enumerate(&devs, reason);
  *infos = calloc(n > 0 ? n : 1, sizeof **infos);
  if (!*infos) n = 0;
  for (int i = 0; i < n; i++) (*infos)[i] = devs[i].info;
  free(devs);
  return n;
}
