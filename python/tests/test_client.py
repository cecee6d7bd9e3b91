"""cgrid.Client against `cgrid serve` (the CLI bundled with the package) on
127.0.0.1, a free port, every wait bounded, every server killed at the end:
the same case on the same device (the plain C path and OpenCL on the CPU)
through the service and in process gives the same bits
(np.array_equal, tolerance 0), as the service promises (docs/serve.md)."""

import json
import os
import subprocess
import time
import urllib.error
import urllib.request

import numpy as np
import pytest

import cgrid
from conftest import DEVICES

START_S = 120  # the bound on a server's start (build included)
CASE = "examples/naca0012.yaml"


@pytest.fixture(scope="module")
def serve(cli, src, tmp_path_factory):
    """serve(device, *flags) -> base URL of a new `cgrid serve CASE --port
    0 --device DEVICE`; all of them are stopped (SIGTERM, then SIGKILL)
    when the module ends."""
    procs = []

    def start(device, *flags):
        log = tmp_path_factory.mktemp("serve") / "out.txt"
        with open(log, "w") as out:
            p = subprocess.Popen([cli, "serve", str(src / CASE), "--port", "0", "--device", device, *flags],
                                 stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        procs.append(p)
        deadline = time.monotonic() + START_S
        while time.monotonic() < deadline and p.poll() is None:
            for line in log.read_text().splitlines():
                if "listening on http://127.0.0.1:" in line:
                    return line.split("listening on ")[1].strip()
            time.sleep(0.05)
        raise AssertionError(f"cgrid serve did not start in {START_S} s: {log.read_text()}")

    yield start
    for p in procs:
        if p.poll() is None:
            p.terminate()
        try:
            p.wait(10)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(10)


@pytest.fixture(scope="module", params=DEVICES)
def device(request):
    return request.param


@pytest.fixture(scope="module")
def case(src, device):
    return cgrid.Case(src / CASE, device=device)


@pytest.fixture(scope="module")
def client(serve, device):
    return cgrid.Client(serve(device))


def design(ndv, seed):
    return np.random.default_rng(seed).uniform(-0.02, 0.02, ndv)


def test_description(case, client):
    assert client.design_variables == case.design_variables
    assert client.ndv == case.ndv
    assert client.geometries == case.geometries
    for a, b in zip(client.bounds, case.bounds):
        assert a.dtype == np.float64 and np.array_equal(a, b)
    assert client.backend == case.backend and client.device == case.device


def test_deform_equals_case(case, client):
    for seed in range(3):
        D = design(case.ndv, seed)
        before = client.revision
        got, want = client.deform(D), case.deform(D)
        assert client.last_revision == before + 1 == client.revision
        assert got.keys() == want.keys()
        for name in want:
            assert got[name].dtype == want[name].dtype and got[name].shape == want[name].shape
            assert np.array_equal(got[name], want[name]), f"{name}: deformed points differ (tolerance 0)"
        assert np.array_equal(client.deformed("airfoil"), want["airfoil"])


def test_products_equal_case(case, client):
    n, dim = case.geometries["airfoil"]
    v = design(case.ndv, 7)
    u = np.random.default_rng(8).standard_normal((n, dim))
    for got, want in [
        (client.jvp("airfoil", v), case.jvp("airfoil", v)),
        (client.vjp({"airfoil": u}), case.vjp({"airfoil": u})),
        (client.jacobian("airfoil"), case.jacobian("airfoil")),
    ]:
        assert got.dtype == want.dtype and got.shape == want.shape
        assert np.array_equal(got, want), "served product differs from in process (tolerance 0)"
    out = np.empty((n * dim, case.ndv))
    assert client.jacobian("airfoil", out=out) is out and np.array_equal(out, case.jacobian("airfoil"))


def script(g):
    """A script written for Case, run unchanged on a Client."""
    lo, hi = g.bounds
    D = np.clip(np.full(g.ndv, 0.01), lo, hi)
    x = g.deform(D)["airfoil"]
    n, dim = g.geometries["airfoil"]
    return [x, g.jvp("airfoil", D), g.vjp({"airfoil": x}), g.jacobian("airfoil"), np.array([n, dim, len(g.design_variables)])]


def test_same_script(case, client):
    for got, want in zip(script(client), script(case)):
        assert got.dtype == want.dtype and got.shape == want.shape and np.array_equal(got, want)


def test_pointset_deforms_like_case(serve, src, device):
    # Points inside the control grid's box and one outside it (which no grid moves).
    pts = np.column_stack([np.linspace(0.0, 1.0, 17), np.linspace(-0.1, 0.1, 17)])
    pts = np.vstack([pts, [[3.0, 3.0]]])
    c = cgrid.Case(src / CASE, device=device, build=False)
    c.add_pointset("structure", pts)
    c.build()
    cl = cgrid.Client(serve(device))
    cl.add_pointset("structure", pts)
    assert cl.geometries == c.geometries
    D = design(c.ndv, 3)
    got, want = cl.deform(D), c.deform(D)
    assert got.keys() == want.keys() == {"airfoil", "structure"}
    assert np.array_equal(got["structure"], want["structure"]), "point set deformed differently (tolerance 0)"
    assert not np.array_equal(want["structure"][:-1], pts[:-1]) and np.array_equal(want["structure"][-1], pts[-1])
    assert np.array_equal(cl.jacobian("structure"), c.jacobian("structure"))
    u = np.ones_like(pts)
    assert np.array_equal(cl.vjp({"structure": u}), c.vjp({"structure": u}))
    with pytest.raises(cgrid.InputError) as e:  # the name is taken
        cl.add_pointset("structure", pts)
    assert e.value.http_status == 409 and e.value.code == "duplicate"


def test_unknown_geometry(client):
    url = client.url + "/v1/geometries/nope/jacobian"
    with pytest.raises(urllib.error.HTTPError) as raw:
        urllib.request.urlopen(url, timeout=30)
    served = json.loads(raw.value.read())["error"]
    with pytest.raises(cgrid.InputError) as e:
        client.jacobian("nope")
    assert str(e.value) == served["message"] and "nope" in str(e.value)
    assert e.value.code == served["code"] and e.value.http_status == raw.value.code == 404
    assert e.value.status_name == "CGRID_ERR_NOT_FOUND"


def test_bad_design_is_input_error(case, client):
    with pytest.raises(cgrid.InputError, match="expected"):
        client.deform(np.zeros(case.ndv + 1))
    bad = np.zeros(case.ndv)
    bad[0] = np.nan
    with pytest.raises(cgrid.InputError) as e:
        client.deform(bad)
    assert e.value.http_status == 422


def test_unreachable_is_error(client):
    with pytest.raises(cgrid.Error) as e:
        cgrid.Client("http://127.0.0.1:1", timeout=5)
    assert not isinstance(e.value, cgrid.InputError) and e.value.status_name == "CGRID_ERR_IO"


def test_token(serve, tmp_path, case, device):
    token = "t0ken-" + "x" * 20
    (tmp_path / "token").write_text(token + "\n")
    base = serve(device, "--token-file", str(tmp_path / "token"))
    with pytest.raises(cgrid.InputError) as e:
        cgrid.Client(base)
    assert e.value.http_status == 401 and e.value.code == "unauthorized"
    with pytest.raises(cgrid.InputError):
        cgrid.Client(base, token=token[:-1] + "y")
    c = cgrid.Client(base, token=token)
    D = design(case.ndv, 11)
    assert np.array_equal(c.deform(D)["airfoil"], case.deform(D)["airfoil"])
