"""The C library through cffi's ABI mode, and C statuses as exceptions.

The declarations below are the subset of include/cgrid.h the package uses,
copied as C (tests/test_header.py checks them against the bundled header).
cffi releases the GIL around every call made through ``lib``, so device
work in one Python thread lets the others run.
"""

from __future__ import annotations

import os
import pathlib

import cffi

CDEF = r"""
typedef int cgrid_status;
typedef struct cgrid_context_s *cgrid_context;
typedef struct cgrid_model_s *cgrid_model;
typedef struct cgrid_geometry_s *cgrid_geometry;
typedef struct cgrid_grid_s *cgrid_grid;
typedef struct cgrid_case_s *cgrid_case;

const char *cgrid_status_name(cgrid_status s);
const char *cgrid_last_error(void);
const char *cgrid_version(void);

const char *cgrid_context_device_name(cgrid_context ctx);
const char *cgrid_context_backend(cgrid_context ctx);

cgrid_status cgrid_case_load(const char *path, const char *device, cgrid_case *c);
cgrid_status cgrid_case_destroy(cgrid_case *c);
cgrid_model cgrid_case_model(cgrid_case c);
cgrid_context cgrid_case_context(cgrid_case c);
cgrid_status cgrid_case_check(cgrid_case c, const double *D, size_t ndv);
cgrid_status cgrid_case_write_outputs(cgrid_case c, const char *dir,
                                      void (*written)(const char *path, void *user),
                                      void *user);

typedef struct {
  const char *name;
  int dim;
  size_t npts;
  int nper;
  size_t ncells;
} cgrid_geometry_info;
cgrid_status cgrid_geometry_create(cgrid_model m, const char *name, int dim,
                                   size_t npts, const double *coords,
                                   size_t ncoords, cgrid_geometry *geom);
cgrid_status cgrid_geometry_get_info(cgrid_geometry g, cgrid_geometry_info *info);
cgrid_status cgrid_geometry_coords(cgrid_geometry g, int deformed,
                                   const double **x, size_t *npts);
cgrid_status cgrid_model_find_geometry(cgrid_model m, const char *name, cgrid_geometry *g);
cgrid_status cgrid_model_num_geometries(cgrid_model m, int *n);
cgrid_status cgrid_model_geometry_at(cgrid_model m, int i, cgrid_geometry *g);
cgrid_status cgrid_model_num_grids(cgrid_model m, int *n);
cgrid_status cgrid_model_grid_at(cgrid_model m, int i, cgrid_grid *g);
cgrid_status cgrid_model_associate_if_inside(cgrid_model m, cgrid_grid g,
                                             cgrid_geometry geom);

cgrid_status cgrid_model_build(cgrid_model m);
cgrid_status cgrid_model_num_dvs(cgrid_model m, int *ndv);
cgrid_status cgrid_model_dv_name(cgrid_model m, int k, const char **name);
cgrid_status cgrid_model_dv_bounds(cgrid_model m, int k, double *lo, double *hi);
cgrid_status cgrid_model_read_dv(cgrid_model m, const char *path, double *D, size_t ndv);
cgrid_status cgrid_model_check_bounds(cgrid_model m, const double *D, size_t ndv);
cgrid_status cgrid_model_deform(cgrid_model m, const double *D, size_t ndv);
cgrid_status cgrid_model_deform_into(cgrid_model m, const double *D, size_t ndv,
                                     int ngeom, const cgrid_geometry *geoms,
                                     double *const *out, const size_t *nout);
cgrid_status cgrid_model_jvp(cgrid_model m, cgrid_geometry geom,
                             const double *v, size_t ndv, double *out, size_t nout);
cgrid_status cgrid_model_vjp(cgrid_model m, int ngeom, const cgrid_geometry *geoms,
                             const double *const *u, double *out, size_t ndv);
cgrid_status cgrid_model_jacobian(cgrid_model m, cgrid_geometry geom, double *J, size_t n);

typedef struct {
  double tikhonov;
  double rcond;
  int bounds;
  int max_iters;
  double tol;
  int curve;
} cgrid_fit_opts;
typedef struct {
  double obj0, obj;
  double rms0, rms;
  double rms_grad;
  int iterations;
  int rank;
  int kept;
  double rcond_used;
  double sigma_max, sigma_min;
  double sigma_kept;
  double cond, cond_kept;
  double max_abs_d;
  double target_scale;
  int nnull;
  int null_dv[32];
} cgrid_fit_info;
void cgrid_fit_opts_default(cgrid_fit_opts *o);
cgrid_status cgrid_model_fit(cgrid_model m, cgrid_geometry geom, const double *target,
                             size_t ntarget, const cgrid_fit_opts *opts, double *D, size_t ndv,
                             cgrid_fit_info *info);

typedef struct {
  size_t nelem;
  size_t ninverted;
  size_t ndegenerate;
  double worst;
  int64_t worst_elem;
  const char *worst_kind;
  double where[3];
  double step;
  int64_t step_elem;
  const char *step_kind;
  double step_where[3];
} cgrid_mesh_quality_info;
cgrid_status cgrid_case_mesh_quality(cgrid_case c, cgrid_geometry geom, double max_step,
                                     cgrid_mesh_quality_info *q);
"""

ffi = cffi.FFI()
ffi.cdef(CDEF)

PACKAGE_DIR = pathlib.Path(__file__).resolve().parent


def _library_path() -> str:
    """$CGRID_LIBRARY (a libcgrid.so to use instead), else the bundled one."""
    env = os.environ.get("CGRID_LIBRARY")
    if env:
        return env
    return str(PACKAGE_DIR / "lib" / "libcgrid.so")


lib = ffi.dlopen(_library_path())

# Statuses the CLI reports as bad input (exit 2), by name: the same list as
# cli_fail in host/cli/main.c.
INPUT_STATUSES = frozenset(
    {
        "CGRID_ERR_INVALID_ARG",
        "CGRID_ERR_NOT_FINITE",
        "CGRID_ERR_NO_DEVICE",
        "CGRID_ERR_DEGENERATE",
        "CGRID_ERR_NO_POINTS",
        "CGRID_ERR_DUPLICATE",
        "CGRID_ERR_NOT_FOUND",
        "CGRID_ERR_IO",
        "CGRID_ERR_PARSE",
        "CGRID_ERR_NOT_CONVERGED",
    }
)


class Error(RuntimeError):
    """A libcgrid call failed.

    ``str(e)`` is ``cgrid_last_error()``'s message ("CGRID_ERR_PARSE:
    case.yaml:8: ..."); ``e.status`` is the C status code and
    ``e.status_name`` its name.
    """

    def __init__(self, status: int, message: str):
        super().__init__(message)
        self.status = status
        self.status_name = ffi.string(lib.cgrid_status_name(status)).decode()


class InputError(Error, ValueError):
    """Bad input: a status the CLI maps to exit 2 (a malformed case file,
    a wrong name or length, a value out of bounds, a missing input file,
    ...). Also a ValueError."""


def _status_codes() -> dict:
    """{name: code} of every status, read from the library."""
    codes = {}
    for i in range(256):
        name = ffi.string(lib.cgrid_status_name(i)).decode()
        if name == "CGRID_UNKNOWN":
            break
        codes[name] = i
    return codes


STATUS = _status_codes()


def fail(name: str, message: str) -> Error:
    """The exception for a failure found on the Python side, with a status
    name and a message that starts with it, as the library's do."""
    return error_for(STATUS[name], f"{name}: {message}")


def error_for(status: int, message: str | None = None) -> Error:
    """The exception for a failed call (message: cgrid_last_error())."""
    if message is None:
        message = ffi.string(lib.cgrid_last_error()).decode(errors="replace")
    name = ffi.string(lib.cgrid_status_name(status)).decode()
    cls = InputError if name in INPUT_STATUSES else Error
    return cls(status, message)


def check(status: int) -> None:
    """Raise the matching exception if a call did not succeed. Call it in
    the thread that made the call: the message is per thread."""
    if status != 0:
        raise error_for(status)


def cstr(p) -> str:
    return ffi.string(p).decode(errors="replace") if p != ffi.NULL else ""


Error.__module__ = InputError.__module__ = "cgrid"
