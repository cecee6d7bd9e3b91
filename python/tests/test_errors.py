"""C statuses as exceptions: cgrid.InputError where the CLI exits 2,
cgrid.Error where it exits 1, each with cgrid_last_error()'s message."""

import numpy as np
import pytest

import cgrid
from conftest import run_cli


def cli_message(r, cmd):
    """The message the CLI printed: 'cgrid <cmd>: [<what>: ]<message>'."""
    line = r.stderr.strip().splitlines()[-1]
    assert line.startswith(f"cgrid {cmd}: "), r.stderr
    return line


BAD_CASE = """geometries:
  - name: airfoil
    naca: "0012"
    points: 201
control_grids:
  - name: box
    dims: [21, x]
    box: {lo: [-0.25, -0.3], hi: [1.25, 0.3]}
"""


def test_bad_case_file_is_input_error_with_the_cli_message(cli, tmp_path):
    (tmp_path / "bad.yaml").write_text(BAD_CASE)
    with pytest.raises(cgrid.InputError) as e:
        cgrid.Case(tmp_path / "bad.yaml", device="ref")
    assert e.value.status_name == "CGRID_ERR_PARSE"
    assert str(e.value).startswith("CGRID_ERR_PARSE: ") and "bad.yaml:7" in str(e.value)
    r = run_cli(cli, "check", tmp_path / "bad.yaml", "--device", "ref")
    assert r.returncode == 2
    assert cli_message(r, "check") == f"cgrid check: {e.value}"


def test_missing_file_unknown_device_wrong_length_and_name(src, tmp_path):
    with pytest.raises(cgrid.InputError, match="CGRID_ERR_IO: .*nope.yaml"):
        cgrid.Case(tmp_path / "nope.yaml")
    with pytest.raises(cgrid.InputError, match="CGRID_ERR_NO_DEVICE") as e:
        cgrid.Case(src / "examples" / "naca0012.yaml", device="no-such-device")
    assert isinstance(e.value, ValueError)
    c = cgrid.Case(src / "examples" / "naca0012.yaml", device="ref")
    with pytest.raises(cgrid.InputError, match="CGRID_ERR_INVALID_ARG: design vector has 3 values, expected 16"):
        c.deform([0.0] * 3)
    with pytest.raises(cgrid.InputError, match=r"design vector must be one-dimensional .*shape \(4, 4\)"):
        c.deform(np.zeros((4, 4)))  # 16 values, but not a vector
    with pytest.raises(cgrid.InputError, match="one-dimensional"):
        c.jvp("airfoil", np.zeros((16, 1)))
    with pytest.raises(cgrid.InputError, match="CGRID_ERR_NOT_FOUND: no geometry 'wing'"):
        c.jvp("wing", np.zeros(16))
    with pytest.raises(cgrid.InputError, match="CGRID_ERR_INVALID_ARG: design variable box.jmin.0 = nan"):
        c.deform([np.nan] + [0.0] * 15)
    with pytest.raises(cgrid.InputError, match="CGRID_ERR_NOT_FINITE"):
        c.deform([np.nan] + [0.0] * 15, check_bounds=False)


def test_environment_failure_is_error_not_input_error(src, cli, tmp_path):
    # a folder that cannot be made (a file is in the way): the CLI's exit 1
    (tmp_path / "file").write_text("x")
    out = tmp_path / "file" / "out"
    dv = src / "examples" / "naca0012.dv"
    c = cgrid.Case(src / "examples" / "naca0012.yaml", device="ref")
    c.deform(c.read_dv(dv))
    with pytest.raises(cgrid.Error) as e:
        c.write(out)
    assert not isinstance(e.value, cgrid.InputError), e.value
    r = run_cli(cli, "deform", src / "examples" / "naca0012.yaml", "--dv", dv, "-o", out, "--device", "ref")
    assert r.returncode == 1, r.stderr
    assert str(e.value) in r.stderr


def test_write_before_deform_is_a_state_error(src, tmp_path):
    c = cgrid.Case(src / "examples" / "naca0012.yaml", device="ref")
    with pytest.raises(cgrid.Error, match="CGRID_ERR_STATE") as e:
        c.write(tmp_path / "o")
    assert not isinstance(e.value, cgrid.InputError)


def test_status_classification_mirrors_the_cli():
    # the statuses cli_fail (host/cli/main.c) maps to exit 2, by name
    assert {n for n in cgrid.STATUS if issubclass(type(cgrid._lib.error_for(cgrid.STATUS[n], n)), cgrid.InputError)} == {
        "CGRID_ERR_INVALID_ARG", "CGRID_ERR_NOT_FINITE", "CGRID_ERR_NO_DEVICE", "CGRID_ERR_DEGENERATE",
        "CGRID_ERR_NO_POINTS", "CGRID_ERR_DUPLICATE", "CGRID_ERR_NOT_FOUND", "CGRID_ERR_IO",
        "CGRID_ERR_PARSE", "CGRID_ERR_NOT_CONVERGED"}
    assert cgrid.STATUS["CGRID_SUCCESS"] == 0 and len(cgrid.STATUS) == 18
