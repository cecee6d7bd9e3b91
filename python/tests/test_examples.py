"""The Python examples under examples/ run and agree with the CLI."""

import runpy


def test_fit_rae2822_matches_cgrid_fit(src, capsys):
    ns = runpy.run_path(str(src / "examples" / "python_fit_rae2822.py"))
    diff = ns["main"](src)
    assert diff <= 1e-8  # SciPy's least_squares vs cgrid fit --rcond 0, relative on D
    assert "RMS point distance" in capsys.readouterr().out
