/* The OpenCL backend of a build configured with -DCGRID_WITH_OPENCL=OFF:
 * no devices, and a reason that says so (no OpenCL headers or loader). */
#include "cgrid_impl.h"

static const char none_reason[] =
    "OpenCL is not built in (configured with -DCGRID_WITH_OPENCL=OFF): only the reference "
    "path 'ref' is available";

static int none_list(cgrid_device_info **infos, const char **reason) {
  *infos = NULL;
  *reason = none_reason;
  return 0;
}

static cgrid_status none_open(cgrid_context ctx, int index, cgrid_device_caps *caps) {
  return CGRID_ERR(CGRID_ERR_NO_OPENCL, "%s", none_reason);
}

static void none_close(cgrid_context ctx) {
  ctx->impl = NULL;
}

const char *cgrid_opencl_unavailable_reason(void) {
  return none_reason;
}

const cgrid_backend cgrid_backend_opencl = {
    .name = "opencl",
    .list = none_list,
    .open = none_open,
    .close = none_close,
};
