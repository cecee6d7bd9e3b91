"""cgrid.Case: a case file loaded, built and deformed through the C API."""

from __future__ import annotations

import os
import threading
from dataclasses import dataclass
from typing import Dict, List, Mapping, NamedTuple, Optional, Sequence, Tuple, Union

import numpy as np

from ._lib import Error, InputError, check, cstr, fail, ffi, lib

ArrayLike = Union[np.ndarray, Sequence[float]]


_F64 = np.dtype(np.float64)
_DOUBLES = ffi.typeof("double[]")  # ffi.from_buffer with a type object skips parsing a string


def _f64(a, what: str, size: Optional[int] = None, flat: bool = False) -> np.ndarray:
    """a as a C-contiguous float64 array: the same array (no copy) when it is
    one already (checked by attributes, the common case), else one
    conversion copy. flat: a vector (one dimension) and nothing else."""
    if type(a) is np.ndarray and a.dtype is _F64 and a.flags.c_contiguous:
        arr = a
    else:
        arr = np.ascontiguousarray(a, dtype=np.float64)
    if flat and arr.ndim != 1:
        raise fail("CGRID_ERR_INVALID_ARG", f"{what} must be one-dimensional ({size} values), "
                   f"got an array of shape {arr.shape}")
    if size is not None and arr.size != size:
        raise fail("CGRID_ERR_INVALID_ARG", f"{what} has {arr.size} values, expected {size}")
    return arr


def _out(out: Optional[np.ndarray], shape: Tuple[int, ...], size: int, what: str) -> np.ndarray:
    """A caller's output array (written in place; must be C-contiguous
    float64 of `size` values and writable) or a new one, left uninitialized:
    the library writes every value."""
    if out is None:
        return np.empty(shape, dtype=np.float64)
    if (
        not isinstance(out, np.ndarray)
        or out.dtype != _F64
        or not out.flags.c_contiguous
        or not out.flags.writeable
        or out.size != size
    ):
        raise fail("CGRID_ERR_INVALID_ARG", f"{what}: out must be a writable C-contiguous float64 "
            f"array of {size} values",
        )
    return out


class _Owner:
    """Owns the C case: destroys it when the last of its Case and the arrays
    that view its memory is gone (or at Case.close()). Views hold this, not
    the Case, so that the Case can keep views of its own without holding
    itself."""

    def __init__(self, case):
        self.case = case

    def destroy(self) -> None:
        if self.case != ffi.NULL:
            lib.cgrid_case_destroy(ffi.new("cgrid_case *", self.case))
            self.case = ffi.NULL

    def __del__(self):
        try:
            self.destroy()
        except Exception:
            pass


class _LibraryView:
    """Exposes library memory to NumPy read-only and keeps the owner of the
    memory alive as long as an array views it."""

    def __init__(self, owner: _Owner, address: int, shape: Tuple[int, ...]):
        self._owner = owner
        self.__array_interface__ = {"data": (address, True), "shape": shape, "typestr": "<f8", "version": 3}


class _Geom(NamedTuple):
    """What build() reads once of a geometry: its handle, its shape and
    read-only views of its coordinates, each array at one address for the
    geometry's life. Callers get x.view() or x.copy(): a new array object
    each call, made without NumPy reading an __array_interface__ again."""

    handle: object
    npts: int
    dim: int
    size: int  # npts * dim
    x: np.ndarray  # the deformed coordinates
    x0: np.ndarray  # the original ones


@dataclass(frozen=True)
class FitResult:
    """What Case.fit returns: the design vector and cgrid_fit_info's numbers."""

    D: np.ndarray
    obj0: float
    obj: float
    rms0: float
    rms: float
    rms_grad: float
    iterations: int
    rank: int
    kept: int
    rcond_used: float
    sigma_max: float
    sigma_min: float
    cond: float
    nnull: int


@dataclass(frozen=True)
class Quality:
    """Element quality of a geometry's mesh after the last deform
    (cgrid_case_mesh_quality): elements rated, inverted ones, the worst
    deformed/original signed measure and that element's index."""

    nelem: int
    ninverted: int
    worst: float
    worst_elem: int
    worst_kind: str


class Case:
    """A case file (docs/case-file.md) loaded with cgrid_case_load and built.

    >>> c = cgrid.Case("examples/naca0012.yaml", device="ref")
    >>> x = c.deform([0.01] * c.ndv)["airfoil"]     # (npts, dim) float64

    Every method maps a failed C call to cgrid.Error (cgrid.InputError for
    bad input) carrying cgrid_last_error()'s message. The calls into the
    library release the GIL; one Case serializes its own calls with a lock
    (a case's context is one command queue), so use a Case per thread for
    concurrent work.

    Memory: input arrays that are C-contiguous float64 are passed to the
    library as they are (no copy); others are converted once. Outputs of
    jvp, vjp and jacobian are written by the library straight into the
    NumPy array returned (or into ``out=``). deform by default returns new
    arrays (or fills ``out=``) that the library writes straight into
    (cgrid_model_deform_into: no copy of its own coordinates);
    ``deform(D, copy=False)`` and ``deformed()`` return read-only views of
    the library's own deformed coordinates, which keep that memory alive
    (after the Case is gone, until close()) and are overwritten in place
    by the next deform(copy=False), or by the first deformed(), quality()
    or write() after a default deform (which bring the library's arrays
    to that D). Per call, the Python side adds
    a lock, attribute checks of the arrays and ffi.from_buffer: a
    geometry's handle, size and coordinate addresses are read once, at
    build.
    """

    def __init__(self, path: Union[str, os.PathLike], device: Optional[str] = None, *, build: bool = True):
        """Load the case file `path`. device: a listing index, "cpu", "gpu",
        "ref" or a name substring (None: the case's `device`, then
        $CGRID_DEVICE, then the default). build=False leaves the tables
        unbuilt so that add_pointset can add geometries; call build()."""
        self._lock = threading.RLock()
        self._case = ffi.NULL
        self._path = os.fspath(path)
        p = ffi.new("cgrid_case *")
        check(lib.cgrid_case_load(self._path.encode(), device.encode() if device else ffi.NULL, p))
        self._case = p[0]
        self._owner = _Owner(self._case)
        self._model = lib.cgrid_case_model(self._case)
        self._built = False
        self._deformed = False
        self._pending = None  # D of the last deform_into, not yet in the library's own arrays
        if build:
            self.build()

    # ---- life cycle -------------------------------------------------------
    def close(self) -> None:
        """Free the library objects now (also done when the Case and every
        view of its memory are collected). Views taken before stay arrays
        but must not be read after close."""
        with self._lock:
            if self._case != ffi.NULL:
                self._owner.destroy()
                self._case = ffi.NULL
                self._geoms = {}  # their views are of the memory just freed

    def __enter__(self) -> "Case":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _live(self):
        if self._case == ffi.NULL:
            raise fail("CGRID_ERR_STATE", "the case is closed")
        return self._model

    def build(self) -> None:
        """Build the sensitivity tables (cgrid_model_build); done by the
        constructor unless build=False."""
        with self._lock:
            check(lib.cgrid_model_build(self._live()))
            self._built = True
            n = ffi.new("int *")
            check(lib.cgrid_model_num_dvs(self._model, n))
            self._ndv = n[0]
            names, lo, hi = [], np.empty(self._ndv), np.empty(self._ndv)
            s = ffi.new("const char **")
            plo, phi = ffi.new("double *"), ffi.new("double *")
            for k in range(self._ndv):
                check(lib.cgrid_model_dv_name(self._model, k, s))
                names.append(cstr(s[0]))
                check(lib.cgrid_model_dv_bounds(self._model, k, plo, phi))
                lo[k], hi[k] = plo[0], phi[0]
            lo.flags.writeable = hi.flags.writeable = False
            self._names, self._lo, self._hi = tuple(names), lo, hi
            self._geoms = self._list_geometries()
            # vjp's argument arrays, filled per call (under the lock)
            self._vjp_handles = ffi.new("cgrid_geometry[]", max(1, len(self._geoms)))
            self._vjp_seeds = ffi.new("double *[]", max(1, len(self._geoms)))
            # deform's: every geometry, its size, and the output pointers
            self._all_handles = ffi.new("cgrid_geometry[]", [g.handle for g in self._geoms.values()] or 1)
            self._all_sizes = ffi.new("size_t[]", [g.size for g in self._geoms.values()] or 1)
            self._outs = ffi.new("double *[]", max(1, len(self._geoms)))
            self._slots = [(i, k, (g.npts, g.dim), g.size) for i, (k, g) in enumerate(self._geoms.items())]

    def _list_geometries(self) -> Dict[str, _Geom]:
        n = ffi.new("int *")
        check(lib.cgrid_model_num_geometries(self._model, n))
        out = {}
        g = ffi.new("cgrid_geometry *")
        info = ffi.new("cgrid_geometry_info *")
        px = ffi.new("const double **")
        for i in range(n[0]):
            check(lib.cgrid_model_geometry_at(self._model, i, g))
            check(lib.cgrid_geometry_get_info(g[0], info))
            npts, dim = int(info.npts), int(info.dim)
            xs = []
            for deformed in (1, 0):
                check(lib.cgrid_geometry_coords(g[0], deformed, px, ffi.NULL))
                xs.append(np.asarray(_LibraryView(self._owner, int(ffi.cast("uintptr_t", px[0])), (npts, dim))))
            out[cstr(info.name)] = _Geom(g[0], npts, dim, npts * dim, xs[0], xs[1])
        return out

    def _need_built(self):
        if self._built and self._case != ffi.NULL:
            return self._model
        model = self._live()
        if not self._built:
            raise fail("CGRID_ERR_STATE", "the case is not built (call build())")
        return model

    def add_pointset(self, name: str, points: ArrayLike) -> None:
        """Add a geometry of points (npts, 2|3) before build (Case(...,
        build=False)); it is moved by every control grid that holds one of
        its points (cgrid_model_associate_if_inside)."""
        pts = _f64(points, name)
        if pts.ndim != 2 or pts.shape[1] not in (2, 3):
            raise fail("CGRID_ERR_INVALID_ARG", f"{name}: points must have shape (npts, 2|3)")
        with self._lock:
            model = self._live()
            g = ffi.new("cgrid_geometry *")
            check(lib.cgrid_geometry_create(model, name.encode(), pts.shape[1], pts.shape[0],
                                            ffi.from_buffer("double[]", pts), pts.size, g))
            n = ffi.new("int *")
            check(lib.cgrid_model_num_grids(model, n))
            grid = ffi.new("cgrid_grid *")
            for i in range(n[0]):
                check(lib.cgrid_model_grid_at(model, i, grid))
                check(lib.cgrid_model_associate_if_inside(model, grid[0], g[0]))

    # ---- description ------------------------------------------------------
    @property
    def device(self) -> str:
        """Name of the case's device ("ref" for the plain C path)."""
        return cstr(lib.cgrid_context_device_name(lib.cgrid_case_context(self._case)))

    @property
    def backend(self) -> str:
        """"opencl" or "ref"."""
        return cstr(lib.cgrid_context_backend(lib.cgrid_case_context(self._case)))

    @property
    def ndv(self) -> int:
        """Number of design variables."""
        self._need_built()
        return self._ndv

    @property
    def design_variables(self) -> Tuple[str, ...]:
        """Design-variable names in the order of D ("box.jmin.3", ...)."""
        self._need_built()
        return self._names

    @property
    def bounds(self) -> Tuple[np.ndarray, np.ndarray]:
        """(lower, upper) bounds per design variable (read-only arrays;
        -inf/inf where the case sets none)."""
        self._need_built()
        return self._lo, self._hi

    @property
    def geometries(self) -> Dict[str, Tuple[int, int]]:
        """{name: (npts, dim)} of every geometry, in the case's order."""
        self._need_built()
        return {k: (v.npts, v.dim) for k, v in self._geoms.items()}

    def _geom(self, name: str) -> _Geom:
        self._need_built()
        try:
            return self._geoms[name]
        except KeyError:
            raise fail("CGRID_ERR_NOT_FOUND", f"no geometry '{name}' (have: {', '.join(self._geoms)})"
            ) from None

    def read_dv(self, path: Union[str, os.PathLike]) -> np.ndarray:
        """A design vector file as `cgrid deform --dv` reads it: one value per
        line, or "name value" per line (any order, each variable once), '#'
        comments (cgrid_model_read_dv)."""
        with self._lock:
            model = self._need_built()
            D = np.zeros(self._ndv)
            check(lib.cgrid_model_read_dv(model, os.fspath(path).encode(), ffi.from_buffer("double[]", D), D.size))
        return D

    # ---- deformation ------------------------------------------------------
    def deform(
        self,
        D: ArrayLike,
        *,
        check_bounds: bool = True,
        copy: bool = True,
        out: Optional[Mapping[str, np.ndarray]] = None,
    ) -> Dict[str, np.ndarray]:
        """Deform every geometry by design vector D (ndv values) and return
        {name: coordinates (npts, dim)}.

        As `cgrid deform`: D is checked against the bounds and the case's
        `checks:` first (InputError naming the first violation;
        check_bounds=False skips both). By default the library writes
        each geometry's coordinates straight into a new array, or into
        out[name] where given (writable C-contiguous float64 of npts*dim
        values; the same array is returned). copy=False returns read-only
        views of the library's arrays instead (see the class docstring)."""
        with self._lock:
            model = self._need_built()
            Dv = _f64(D, "design vector", self._ndv, flat=True)
            pD = ffi.from_buffer(_DOUBLES, Dv)
            if check_bounds:
                check(lib.cgrid_model_check_bounds(model, pD, Dv.size))
                check(lib.cgrid_case_check(self._case, pD, Dv.size))
            if not copy:
                if out is not None:
                    raise fail("CGRID_ERR_INVALID_ARG", "out= is for copy=True (copy=False returns views)")
                check(lib.cgrid_model_deform(model, pD, Dv.size))
                self._deformed, self._pending = True, None
                return {name: g.x.view() for name, g in self._geoms.items()}
            if out is not None:
                for name in out:
                    self._geom(name)  # an unknown name: the error
            res, outs, keep, given = {}, self._outs, [], out or {}
            for i, name, shape, size in self._slots:
                b = given.get(name)
                a = np.empty(shape) if b is None else _out(b, shape, size, name)
                outs[i] = p = ffi.from_buffer(_DOUBLES, a)
                keep.append(p)  # the buffers live until the call returns
                res[name] = a
            check(lib.cgrid_model_deform_into(model, pD, Dv.size, len(keep), self._all_handles, outs,
                                              self._all_sizes))
            self._deformed = True
            self._pending = Dv.copy()  # the library's own arrays still hold an earlier D
            return res

    def _sync(self) -> None:
        """Bring the library's own deformed coordinates (views, quality,
        write) to the last deform's D (under the lock)."""
        if self._pending is not None:
            D, self._pending = self._pending, None
            check(lib.cgrid_model_deform(self._model, ffi.from_buffer(_DOUBLES, D), D.size))

    def deformed(self, name: str) -> np.ndarray:
        """Read-only view (npts, dim) of geometry `name`'s coordinates after
        the last deform, without a copy: the library's array, kept at one
        address for the case's life and overwritten by every deform
        (copy=False; after a default deform, by this call)."""
        with self._lock:
            g = self._geom(name)
            self._sync()
            return g.x.view()

    def original(self, name: str) -> np.ndarray:
        """Read-only view (npts, dim) of geometry `name`'s original coordinates."""
        with self._lock:
            return self._geom(name).x0.view()

    def jvp(self, name: str, v: ArrayLike, *, out: Optional[np.ndarray] = None) -> np.ndarray:
        """Forward product J v for geometry `name`: the displacement
        (npts, dim) that design direction v (ndv values) makes. Written by
        the library into `out` when given (no copy)."""
        with self._lock:
            g = self._geom(name)
            vv = _f64(v, "design vector", self._ndv, flat=True)
            res = _out(out, (g.npts, g.dim), g.size, name)
            check(lib.cgrid_model_jvp(self._model, g.handle, ffi.from_buffer(_DOUBLES, vv), vv.size,
                                      ffi.from_buffer(_DOUBLES, res), res.size))
        return res

    def vjp(self, seeds: Mapping[str, ArrayLike], *, out: Optional[np.ndarray] = None) -> np.ndarray:
        """Reverse product: sum over the geometries given of J^T u, with
        seeds {name: u (npts, dim)}; returns ndv values. The seeds are
        read in place by the library (no copy) when they are C-contiguous
        float64."""
        with self._lock:
            model = self._need_built()
            geoms, handles, ptrs, keep = self._geoms, self._vjp_handles, self._vjp_seeds, []
            for name, u in seeds.items():
                g = geoms.get(name) or self._geom(name)  # the names are distinct: len(keep) < len(geoms)
                if type(u) is not np.ndarray or u.dtype is not _F64 or not u.flags.c_contiguous or u.size != g.size:
                    u = _f64(u, f"seed of '{name}'", g.size)  # converted, or the error
                p = ffi.from_buffer(_DOUBLES, u)
                handles[len(keep)], ptrs[len(keep)] = g.handle, p
                keep.append(p)  # the array (a converted copy, maybe) lives until the call returns
            res = _out(out, (self._ndv,), self._ndv, "vjp")
            check(lib.cgrid_model_vjp(model, len(keep), handles, ptrs, ffi.from_buffer(_DOUBLES, res), res.size))
        return res

    def jacobian(self, name: str, *, out: Optional[np.ndarray] = None) -> np.ndarray:
        """Dense Jacobian dx/dD of geometry `name`, shape (npts*dim, ndv):
        row p*dim + c is coordinate c of point p (cgrid_model_jacobian;
        written by the library into the array returned)."""
        with self._lock:
            g = self._geom(name)
            res = _out(out, (g.size, self._ndv), g.size * self._ndv, name)
            check(lib.cgrid_model_jacobian(self._model, g.handle, ffi.from_buffer(_DOUBLES, res), res.size))
        return res

    def fit(
        self,
        name: str,
        target: ArrayLike,
        *,
        rcond: Optional[float] = None,
        tikhonov: float = 0.0,
        bounds: bool = False,
        curve: bool = False,
    ) -> FitResult:
        """Least-squares inverse design (cgrid_model_fit): the D whose
        deformed geometry `name` is nearest to target (npts, dim) point by
        point (curve=True: to the curve through target's points). rcond:
        the SVD cut-off (None: the library default, 0: every nonzero
        singular value); bounds=True keeps D in its bounds."""
        tv = _f64(target, "target")
        with self._lock:
            g = self._geom(name)
            if not curve and tv.size != g.size:
                raise fail("CGRID_ERR_INVALID_ARG", f"target has {tv.size} values, expected {g.size}")
            opts = ffi.new("cgrid_fit_opts *")
            lib.cgrid_fit_opts_default(opts)
            if rcond is not None:
                opts.rcond = rcond
            opts.tikhonov, opts.bounds, opts.curve = tikhonov, int(bounds), int(curve)
            D = np.zeros(self._ndv)
            info = ffi.new("cgrid_fit_info *")
            self._pending = None  # the fit's deformations are the library's last
            check(lib.cgrid_model_fit(self._model, g.handle, ffi.from_buffer("double[]", tv), tv.size, opts,
                                      ffi.from_buffer("double[]", D), D.size, info))
        return FitResult(D, info.obj0, info.obj, info.rms0, info.rms, info.rms_grad, info.iterations,
                         info.rank, info.kept, info.rcond_used, info.sigma_max, info.sigma_min,
                         info.cond, info.nnull)

    # ---- output -----------------------------------------------------------
    def quality(self, name: str) -> Quality:
        """Element quality of geometry `name`'s mesh after the last deform
        (nelem 0 for a geometry without elements)."""
        with self._lock:
            g = self._geom(name)
            self._sync()
            q = ffi.new("cgrid_mesh_quality_info *")
            check(lib.cgrid_case_mesh_quality(self._case, g.handle, 0.0, q))
            return Quality(int(q.nelem), int(q.ninverted), float(q.worst), int(q.worst_elem),
                           cstr(q.worst_kind))

    def write(self, folder: Union[str, os.PathLike], *, allow_inverted: bool = False) -> List[str]:
        """Write what `cgrid deform` writes for the last deform into folder
        (created if missing): every deformed geometry in its input format
        and as VTK, every control grid with its perturbation, all files or
        none (cgrid_case_write_outputs; an input file is never replaced).
        As the CLI, an inverted element refuses the write (InputError)
        unless allow_inverted. Returns the paths written."""
        with self._lock:
            self._need_built()
            if not self._deformed:
                raise fail("CGRID_ERR_STATE", "nothing deformed yet (call deform first)")
            self._sync()
            if not allow_inverted:
                for name in self._geoms:
                    q = self.quality(name)
                    if q.ninverted:
                        raise fail("CGRID_ERR_INVALID_ARG", f"geometry '{name}': {q.ninverted} of {q.nelem} "
                            f"elements inverted; the worst, {q.worst_kind} {q.worst_elem}, has "
                            f"deformed/original signed measure {q.worst:.4g}; nothing written "
                            "(allow_inverted=True writes anyway)",
                        )
            written: List[str] = []

            @ffi.callback("void(const char *, void *)")
            def on_written(path, user):
                written.append(cstr(path))

            check(lib.cgrid_case_write_outputs(self._case, os.fspath(folder).encode(), on_written, ffi.NULL))
        return written

    def __repr__(self) -> str:
        state = f"{self._ndv} design variables" if self._built else "not built"
        return f"cgrid.Case({self._path!r}, device={self.device!r}; {state})"
