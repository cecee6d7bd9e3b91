"""Shared fixtures. The CLI is the one built with the bundled library
(cgrid.cli_path(), or $CGRID_CLI); the case files are the repository's
examples ($CGRID_SOURCE_DIR, else two folders up). A test that cannot run
fails: a skip anywhere fails the session (no skip passes as a success)."""

import os
import pathlib
import subprocess

import pytest

# Tables are solved, not reloaded from a cache the CLI wrote, so both
# sides of every comparison compute their own.
os.environ["CGRID_TABLE_CACHE"] = "0"
# OpenMDAO writes no report folders into the source tree.
os.environ["OPENMDAO_REPORTS"] = "0"

import cgrid  # noqa: E402

SOURCE_DIR = pathlib.Path(os.environ.get("CGRID_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
DEVICES = ["ref", "cpu"]  # the plain C path and the OpenCL CPU device (PoCL)


@pytest.fixture(scope="session")
def src() -> pathlib.Path:
    assert (SOURCE_DIR / "examples" / "naca0012.yaml").is_file(), f"no examples in {SOURCE_DIR}"
    return SOURCE_DIR


@pytest.fixture(scope="session")
def cli() -> str:
    path = os.environ.get("CGRID_CLI") or cgrid.cli_path()
    assert os.access(path, os.X_OK), f"no cgrid command at {path}"
    return path


def run_cli(cli, *args, cwd=None):
    return subprocess.run([cli, *map(str, args)], capture_output=True, text=True, cwd=cwd)


_skipped = []


def pytest_runtest_logreport(report):
    if report.skipped:
        _skipped.append(report.nodeid)


def pytest_sessionfinish(session, exitstatus):
    if _skipped and session.exitstatus == 0:
        print(f"\nskipped tests fail the run: {', '.join(_skipped)}")
        session.exitstatus = 1
