"""Case's per-call paths: arrays the library can read as they are and the
ones converted first give the same numbers; vjp's argument arrays, kept
across calls, carry nothing from one call to the next; a closed case
refuses every call; views are new arrays each call, of memory freed
when the last of the Case and its views goes."""

import weakref

import numpy as np
import pytest

import cgrid


@pytest.fixture
def twin(src, tmp_path):
    """naca0012 with a second airfoil "twin" (two geometries)."""
    yaml = (src / "examples" / "naca0012.yaml").read_text()
    yaml = yaml.replace("geometries:\n", "geometries:\n  - name: twin\n    naca: \"0012\"\n    points: 201\n", 1)
    (tmp_path / "twin.yaml").write_text(yaml)
    return cgrid.Case(tmp_path / "twin.yaml", device="ref")


def test_converted_inputs_give_the_same_numbers(twin):
    rng = np.random.default_rng(11)
    u = rng.standard_normal((201, 2)).astype(np.float32).astype(np.float64)  # float32 values: exact both ways
    ref = twin.vjp({"airfoil": u})
    for other in (np.asfortranarray(u), u.astype(np.float32), u.tolist(), np.repeat(u, 2, axis=0)[::2],
                  u.astype(">f8")):
        assert np.array_equal(twin.vjp({"airfoil": other}), ref)  # exact: the same float64 values
    D = np.linspace(0, 0.01, 16)
    x = {k: v.copy() for k, v in twin.deform(D).items()}
    for other in (D.tolist(), np.repeat(D, 2)[::2], D.astype(">f8")):
        y = twin.deform(other)
        assert all(np.array_equal(y[k], x[k]) for k in x)


def test_vjp_argument_arrays_carry_nothing_between_calls(twin):
    rng = np.random.default_rng(12)
    u, w = rng.standard_normal((201, 2)), rng.standard_normal((201, 2))
    fresh = cgrid.Case(twin._path, device="ref")
    both = twin.vjp({"airfoil": u, "twin": w})
    one = twin.vjp({"twin": w})  # one seed after two: the second slot is stale
    assert np.array_equal(one, fresh.vjp({"twin": w}))
    swapped = twin.vjp({"twin": w, "airfoil": u})
    assert np.abs(swapped - both).max() <= 1e-13 * np.abs(both).max()  # summed in another order: 1e-13 relative
    assert np.array_equal(twin.vjp({}), np.zeros(16))  # no seed: the empty sum


def test_vjp_refuses_wrong_seeds_and_outputs(twin):
    u = np.ones((201, 2))
    with pytest.raises(cgrid.InputError, match="CGRID_ERR_INVALID_ARG: seed of 'twin' has 400 values, expected 402"):
        twin.vjp({"airfoil": u, "twin": u[:200]})
    with pytest.raises(cgrid.InputError, match="CGRID_ERR_NOT_FOUND: no geometry 'wing'"):
        twin.vjp({"airfoil": u, "twin": u, "wing": u})  # more seeds than geometries
    for bad in (np.empty(16, dtype=np.float32), np.empty(15), np.empty(32)[::2], np.empty(16)[:0]):
        with pytest.raises(cgrid.InputError, match="out must be"):
            twin.vjp({"airfoil": u}, out=bad)
    ro = np.empty(16)
    ro.flags.writeable = False
    with pytest.raises(cgrid.InputError, match="out must be"):
        twin.vjp({"airfoil": u}, out=ro)


def test_closed_case_refuses_every_call(twin):
    D, u = np.zeros(16), np.ones((201, 2))
    twin.deform(D)
    twin.close()
    for call in (lambda: twin.deform(D), lambda: twin.deform(D, copy=False), lambda: twin.vjp({"airfoil": u}),
                 lambda: twin.jvp("airfoil", D), lambda: twin.deformed("airfoil"), lambda: twin.original("airfoil"),
                 lambda: twin.jacobian("airfoil"), lambda: twin.ndv):
        with pytest.raises(cgrid.Error, match="CGRID_ERR_STATE: the case is closed"):
            call()


def test_views_are_new_arrays_and_hold_the_memory_not_the_case(src):
    c = cgrid.Case(src / "examples" / "naca0012.yaml", device="ref")
    D = np.full(16, 0.01)
    a = c.deform(D, copy=False)["airfoil"]
    a.shape = (402,)  # changes this array only
    b = c.deform(D, copy=False)["airfoil"]
    assert b is not a and b.shape == (201, 2) and np.shares_memory(a, b)
    o = c.original("airfoil")
    assert o is not c.original("airfoil") and not o.flags.writeable
    with pytest.raises(ValueError):
        o.flags.writeable = True
    owner, case = weakref.ref(c._owner), weakref.ref(c)
    x = b.copy()
    del c  # no reference cycle: the Case goes at once, its memory stays for the views
    assert case() is None and owner() is not None and np.array_equal(b, x)
    del a, b, o
    assert owner() is None  # the last view gone: the C case is destroyed, without a collection


def test_deform_writes_into_new_or_given_arrays_the_bits_of_the_views(twin):
    D, E = np.linspace(0, 0.01, 16), np.linspace(0.01, -0.01, 16)
    views = twin.deform(D, copy=False)
    before = {k: v.copy() for k, v in views.items()}
    x = twin.deform(E)  # into new arrays: the library's own ones keep D's
    for k in x:
        assert x[k].flags.writeable and not np.shares_memory(x[k], views[k])
        assert np.array_equal(views[k], before[k])
    out = {"twin": np.full((201, 2), np.nan)}
    y = twin.deform(E, out=out)
    assert y["twin"] is out["twin"] and not np.isnan(out["twin"]).any()  # written in place
    view = twin.deformed("airfoil")  # brings the library's arrays to E
    assert np.shares_memory(view, views["airfoil"])
    e = twin.deform(E, copy=False)
    for k in x:  # bit for bit the old path's copy of the views
        assert np.array_equal(x[k], e[k]) and np.array_equal(y[k], e[k])
        assert not np.array_equal(x[k], before[k])
    assert np.array_equal(view, e["airfoil"])


def test_quality_and_write_follow_a_default_deform(twin, tmp_path):
    D = np.linspace(0, 0.02, 16)
    twin.deform(np.zeros(16), copy=False)
    x = twin.deform(D)
    twin.write(tmp_path / "out")
    assert np.array_equal(twin.deformed("airfoil"), x["airfoil"])  # what write() wrote: D's
    fresh = cgrid.Case(twin._path, device="ref")
    fresh.deform(D, copy=False)
    assert twin.quality("airfoil") == fresh.quality("airfoil")


def test_deform_refuses_wrong_outputs(twin):
    D = np.zeros(16)
    for bad in (np.empty((201, 2), dtype=np.float32), np.empty(401), np.empty((402, 2))[::2]):
        with pytest.raises(cgrid.InputError, match="out must be"):
            twin.deform(D, out={"twin": bad})
    with pytest.raises(cgrid.InputError, match="CGRID_ERR_NOT_FOUND: no geometry 'wing'"):
        twin.deform(D, out={"wing": np.empty((201, 2))})
    with pytest.raises(cgrid.InputError, match="copy=True"):
        twin.deform(D, copy=False, out={"twin": np.empty((201, 2))})
    one = np.empty((201, 2))
    with pytest.raises(cgrid.InputError, match="overlap"):
        twin.deform(D, out={"twin": one, "airfoil": one})  # one array for two geometries
