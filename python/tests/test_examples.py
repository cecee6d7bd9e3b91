"""The Python examples under examples/ run and agree with the CLI."""

import runpy

import numpy as np

import cgrid


def test_fit_rae2822_matches_cgrid_fit(src, capsys):
    ns = runpy.run_path(str(src / "examples" / "python_fit_rae2822.py"))
    diff = ns["main"](src)
    assert diff <= 1e-8  # SciPy's least_squares vs cgrid fit --rcond 0, relative on D
    assert "RMS point distance" in capsys.readouterr().out


def test_panel_method_of_the_design_example(src):
    ns = runpy.run_path(str(src / "examples" / "python_panel_design.py"))
    x = cgrid.Case(src / "examples" / "naca0012.yaml", device="ref").original("airfoil")
    assert abs(ns["panel_cl"](x, alpha_deg=0.0)) < 1e-12  # symmetric section, no lift (1e-12 absolute)
    # incompressible lift within 2 % of thin-airfoil theory with the
    # thickness correction, 2 pi alpha (1 + 0.77 t/c)
    theory = 2 * np.pi * np.radians(1.25) * (1 + 0.77 * 0.12)
    assert abs(ns["panel_cl"](x, mach=0.0) / theory - 1) < 0.02
