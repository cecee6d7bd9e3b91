"""Per-call overhead of the Python package against the bare C calls.

For a point set of 1e2, 1e4 and 1e6 points in the paper's Fig. 3 grid
(21x11, 16 design variables), times Case.deform (default: new arrays the
library writes into; out=: given arrays; copy=False: views), Case.vjp and
the C functions called through cffi with nothing around them
(cgrid_model_deform; cgrid_model_deform_into into kept arrays;
cgrid_model_vjp), medians of calls made in turn. One JSON line per size,
with each Python call's time over cgrid_model_deform's or
cgrid_model_vjp's (*_ratio) and the time of NumPy copies of the
coordinates alone (np_copy_s: what the default deform cost when it
copied the library's arrays; deform_copy_less_copy_ratio subtracts it):

    build-py/venv/bin/python bench/bench_python.py [--device ref] [REPO]
"""

import argparse
import json
import pathlib
import tempfile
import time

import numpy as np

import cgrid
from cgrid import ffi, lib


def times(fns, reps):
    """Median of each function's call time, the functions called in turn
    within every repetition so that a load change on the machine hits all
    of them alike."""
    for fn in fns.values():
        fn()  # warm
    ts = {k: [] for k in fns}
    for _ in range(reps):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            fn()
            ts[k].append(time.perf_counter() - t0)
    return {k: float(np.median(v)) for k, v in ts.items()}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("repo", nargs="?", default=str(pathlib.Path(__file__).resolve().parents[1]))
    ap.add_argument("--device", default="ref")
    a = ap.parse_args()
    repo = pathlib.Path(a.repo)
    rng = np.random.default_rng(0)
    for npts in (100, 10_000, 1_000_000):
        with tempfile.TemporaryDirectory() as tmp:
            yaml = (repo / "examples" / "naca0012.yaml").read_text().replace("points: 201", "points: 5")
            (pathlib.Path(tmp) / "case.yaml").write_text(yaml)
            c = cgrid.Case(pathlib.Path(tmp) / "case.yaml", device=a.device, build=False)
        pts = np.column_stack([rng.uniform(-0.2, 1.2, npts), rng.uniform(-0.25, 0.25, npts)])
        c.add_pointset("cloud", pts)
        c.build()
        D = np.full(c.ndv, 0.01)
        u = rng.standard_normal((npts, 2))
        g = np.empty(c.ndv)
        reps = 200 if npts <= 10_000 else 20
        model, geom = c._model, c._geoms["cloud"][0]
        pD, pu, pg = ffi.from_buffer("double[]", D), ffi.from_buffer("double[]", u), ffi.from_buffer("double[]", g)
        geoms, seeds = ffi.new("cgrid_geometry[]", [geom]), ffi.new("double *[]", [pu])
        names = list(c.geometries)
        kept = {k: np.empty(s) for k, s in c.geometries.items()}  # deform_into's and out='s arrays
        hs = ffi.new("cgrid_geometry[]", [c._geoms[k].handle for k in names])
        bufs = [ffi.from_buffer("double[]", kept[k]) for k in names]  # alive while ps is used
        ps = ffi.new("double *[]", bufs)
        ns = ffi.new("size_t[]", [kept[k].size for k in names])
        t = times({
            "c_deform": lambda: lib.cgrid_model_deform(model, pD, D.size),
            "c_deform_into": lambda: lib.cgrid_model_deform_into(model, pD, D.size, len(names), hs, ps, ns),
            "py_deform_copy": lambda: c.deform(D),
            "py_deform_out": lambda: c.deform(D, out=kept),
            "py_deform_view": lambda: c.deform(D, copy=False),
            "c_vjp": lambda: lib.cgrid_model_vjp(model, 1, geoms, seeds, pg, g.size),
            "py_vjp": lambda: c.vjp({"cloud": u}, out=g),
        }, reps)
        # The copies deform(D) returns, alone (timed apart, so that the calls
        # above run as they always did): what copy=True costs at the least.
        views = c.deform(D, copy=False)
        t_copy = times({"np_copy": lambda: [v.copy() for v in views.values()]}, reps)["np_copy"]
        print(json.dumps({"bench": "python_overhead", "device": c.device, "points": npts + 5, "ndv": c.ndv,
                          "reps": reps, **{k + "_s": v for k, v in t.items()},
                          "deform_overhead_us": 1e6 * (t["py_deform_view"] - t["c_deform"]),
                          "vjp_overhead_us": 1e6 * (t["py_vjp"] - t["c_vjp"]),
                          "deform_copy_ratio": t["py_deform_copy"] / t["c_deform"],
                          "deform_out_ratio": t["py_deform_out"] / t["c_deform"],
                          "c_deform_into_ratio": t["c_deform_into"] / t["c_deform"],
                          "deform_view_ratio": t["py_deform_view"] / t["c_deform"],
                          "vjp_ratio": t["py_vjp"] / t["c_vjp"],
                          "np_copy_s": t_copy,
                          "deform_copy_less_copy_ratio": (t["py_deform_copy"] - t_copy) / t["c_deform"]}),
              flush=True)


if __name__ == "__main__":
    main()
