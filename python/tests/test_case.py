"""cgrid.Case against the CLI and the C API's own identities."""

import filecmp
import gc
import os
import threading
import time

import numpy as np
import pytest

import cgrid
from cgrid import _case
from conftest import DEVICES, run_cli

CASES = ["naca0012", "su2_naca0012"]  # a generated curve; an SU2 mesh with elements


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("name", CASES)
def test_deform_and_write_match_cli_bit_for_bit(src, cli, tmp_path, name, device):
    case, dv = src / "examples" / f"{name}.yaml", src / "examples" / f"{name}.dv"
    r = run_cli(cli, "deform", case, "--dv", dv, "-o", tmp_path / "cli", "--device", device, cwd=src)
    assert r.returncode == 0, r.stderr
    c = cgrid.Case(case, device=device)
    assert c.backend == ("ref" if device == "ref" else "opencl")
    x = c.deform(c.read_dv(dv))
    written = c.write(tmp_path / "py")
    names = sorted(os.listdir(tmp_path / "cli"))
    assert sorted(os.path.basename(p) for p in written) == names
    for f in names:  # the same bytes: every coordinate is written with 17 digits
        assert filecmp.cmp(tmp_path / "cli" / f, tmp_path / "py" / f, shallow=False), f
    if name == "naca0012":  # and the arrays are the numbers the CLI wrote, exactly
        ref = np.loadtxt(tmp_path / "cli" / "airfoil.dat", skiprows=1)
        assert x["airfoil"].shape == ref.shape == (201, 2)
        assert np.array_equal(x["airfoil"], ref)


@pytest.mark.parametrize("device", DEVICES)
def test_jvp_vjp_dot_product_and_jacobian(src, device):
    c = cgrid.Case(src / "examples" / "su2_naca0012.yaml", device=device)
    rng = np.random.default_rng(7)
    for name, (npts, dim) in c.geometries.items():
        v, u = rng.standard_normal(c.ndv), rng.standard_normal((npts, dim))
        jv = c.jvp(name, v)
        assert jv.shape == (npts, dim)
        lhs, rhs = np.dot(jv.ravel(), u.ravel()), np.dot(v, c.vjp({name: u}))
        assert abs(lhs - rhs) <= 1e-12 * abs(lhs), (lhs, rhs)  # tolerance: 1e-12 relative
        J = c.jacobian(name)
        assert J.shape == (npts * dim, c.ndv)
        scale = np.abs(jv).max()
        assert np.abs(J @ v - jv.ravel()).max() <= 1e-12 * scale  # 1e-12 of the largest entry
        # deformation is x0 + J D: the deform's displacement is the JVP
        x = c.deform(v, check_bounds=False)[name]
        assert np.abs(x - c.original(name) - jv).max() <= 1e-12 * scale


def test_vjp_sums_over_geometries(src, tmp_path):
    yaml = (src / "examples" / "naca0012.yaml").read_text()
    # the same airfoil twice: the summed VJP is twice one of them
    yaml = yaml.replace("geometries:\n", "geometries:\n  - name: twin\n    naca: \"0012\"\n    points: 201\n", 1)
    (tmp_path / "twin.yaml").write_text(yaml)
    c = cgrid.Case(tmp_path / "twin.yaml", device="ref")
    u = np.random.default_rng(3).standard_normal((201, 2))
    one = c.vjp({"airfoil": u})
    both = c.vjp({"airfoil": u, "twin": u})
    assert np.abs(both - 2 * one).max() <= 1e-13 * np.abs(one).max()  # 1e-13 relative


def test_design_variables_and_bounds(src, tmp_path):
    c = cgrid.Case(src / "examples" / "naca0012.yaml", device="ref")
    assert c.design_variables[0] == "box.jmin.0" and c.design_variables[-1] == "box.jmax.7"
    assert len(c.design_variables) == c.ndv == 16
    lo, hi = c.bounds
    assert np.all(np.isneginf(lo)) and np.all(np.isposinf(hi))
    yaml = (src / "examples" / "naca0012.yaml").read_text() + "design_variables:\n  - {name: box.jmin.3, lower: -0.01, upper: 0.02}\n"
    (tmp_path / "b.yaml").write_text(yaml)
    c = cgrid.Case(tmp_path / "b.yaml", device="ref")
    lo, hi = c.bounds
    assert (lo[3], hi[3]) == (-0.01, 0.02)
    D = np.zeros(16)
    D[3] = 0.03
    with pytest.raises(cgrid.InputError, match="box.jmin.3"):
        c.deform(D)
    c.deform(D, check_bounds=False)


def test_outputs_are_written_in_place_and_views_share_library_memory(src):
    c = cgrid.Case(src / "examples" / "naca0012.yaml", device="ref")
    D = np.full(16, 0.01)
    # inputs: a C-contiguous float64 array goes to the library as it is
    assert _case._f64(D, "D") is D
    assert not np.shares_memory(_case._f64(np.asfortranarray(np.ones((3, 2))), "x"), D)
    copied = c.deform(D)["airfoil"]
    view = c.deform(D, copy=False)["airfoil"]
    assert not np.shares_memory(copied, view)
    assert np.shares_memory(view, c.deformed("airfoil"))  # the library's one array
    assert not view.flags.writeable
    assert np.array_equal(view, copied)
    x2 = c.deform(2 * D)["airfoil"]  # written by the library into a new array
    assert not np.shares_memory(x2, view) and np.array_equal(view, copied)
    c.deformed("airfoil")  # brings the library's array to 2 D
    assert np.array_equal(view, x2) and not np.array_equal(view, copied)  # overwritten in place
    out = np.empty((201, 2))
    assert c.jvp("airfoil", D, out=out) is out
    g = np.empty(16)
    assert c.vjp({"airfoil": np.ones((201, 2))}, out=g) is g
    with pytest.raises(cgrid.InputError, match="out must be"):
        c.jvp("airfoil", D, out=np.empty((201, 2), dtype=np.float32))
    del c
    gc.collect()
    assert np.array_equal(view, x2)  # the view keeps the case alive


def test_gil_is_released_during_library_calls(src, tmp_path):
    # A build long enough to see (about 0.5-1 s on 2 cores): while one thread is inside
    # cgrid_model_build the main thread keeps running Python. Were the GIL
    # held, the main thread would stall for the whole call.
    yaml = (src / "examples" / "naca0012.yaml").read_text().replace("dims: [21, 11]", "dims: [321, 161]")
    yaml = yaml.replace("even: 8", "even: 24")
    (tmp_path / "big.yaml").write_text(yaml)
    c = cgrid.Case(tmp_path / "big.yaml", device="ref", build=False)
    span = {}

    def work():
        t0 = time.perf_counter()
        c.build()
        span["call"] = time.perf_counter() - t0

    t = threading.Thread(target=work)
    last, gap = time.perf_counter(), 0.0
    t.start()
    while t.is_alive():
        now = time.perf_counter()
        gap, last = max(gap, now - last), now
    t.join()
    assert span["call"] > 0.2, span  # long enough to tell
    assert gap < 0.25 * span["call"], (gap, span)  # the main thread never waited a quarter of it


def test_add_pointset_moves_with_the_airfoil(src):
    c = cgrid.Case(src / "examples" / "naca0012.yaml", device="ref", build=False)
    ref = cgrid.Case(src / "examples" / "naca0012.yaml", device="ref")
    pts = ref.original("airfoil")[::10].copy()
    c.add_pointset("probe", pts)
    c.build()
    D = np.linspace(0, 0.01, 16)
    x, xr = c.deform(D), ref.deform(D)
    assert np.array_equal(x["probe"], xr["airfoil"][::10])  # the same points move the same, exactly
    with pytest.raises(cgrid.Error, match="CGRID_ERR_STATE"):
        c.add_pointset("late", pts)


def test_fit_matches_cli(src, cli, tmp_path):
    case = src / "examples" / "naca0012.yaml"
    c = cgrid.Case(case, device="ref")
    D0 = np.linspace(-0.01, 0.02, 16)
    target = c.deform(D0)["airfoil"].copy()
    np.savetxt(tmp_path / "target.pts", target, fmt="%.17g")
    r = run_cli(cli, "fit", case, "--target", f"airfoil={tmp_path / 'target.pts'}", "--rcond", "0",
                "-o", tmp_path / "fit", "--device", "ref", cwd=src)
    assert r.returncode == 0, r.stderr
    cli_D = np.loadtxt(tmp_path / "fit" / "fit.dv", comments="#", usecols=-1)
    res = c.fit("airfoil", target, rcond=0)
    assert np.array_equal(res.D, cli_D)  # the CLI writes 17 digits: the same numbers
    assert np.abs(res.D - D0).max() <= 1e-8  # and an exact target is met (1e-8 absolute)
