"""NACA 0012 fitted to the RAE 2822 (data/rae2822.dat, 129 points) with
SciPy's least_squares through the cgrid package, beside `cgrid fit
--rcond 0` (the library's SVD least squares) on the same case.

The deformation is linear, x(D) = x0 + J D, so the residual x(D) - target
and its Jacobian J come straight from cgrid.Case; SciPy does the solve.

    python examples/python_fit_rae2822.py [REPO]      # REPO: the source tree (default ..)
"""

import pathlib
import subprocess
import sys
import tempfile

import numpy as np
from scipy.optimize import least_squares

import cgrid


def main(repo: pathlib.Path) -> float:
    target = np.loadtxt(repo / "data" / "rae2822.dat", skiprows=1)  # Selig: name line, then x y
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        # the paper's Fig. 3 set-up with the target's point count (129)
        yaml = (repo / "examples" / "naca0012.yaml").read_text().replace("points: 201", "points: 129")
        (tmp / "case.yaml").write_text(yaml)
        case = cgrid.Case(tmp / "case.yaml", device="ref")
        x0 = case.original("airfoil")
        J = case.jacobian("airfoil")
        res = least_squares(lambda D: (x0 + (J @ D).reshape(x0.shape) - target).ravel(),
                            np.zeros(case.ndv), jac=lambda D: J, method="lm",
                            xtol=1e-15, ftol=1e-15, gtol=1e-15)
        # the same fit by the CLI (cgrid_model_fit, no truncation)
        r = subprocess.run([cgrid.cli_path(), "fit", str(tmp / "case.yaml"), "--target",
                            f"airfoil={repo / 'data' / 'rae2822.dat'}", "--rcond", "0", "-o",
                            str(tmp / "fit"), "--device", "ref"], capture_output=True, text=True)
        if r.returncode:
            sys.exit(r.stderr)
        D_cli = np.loadtxt(tmp / "fit" / "fit.dv", comments="#", usecols=-1)
    x = case.deform(res.x, check_bounds=False)["airfoil"]
    rms0 = np.sqrt(np.mean(np.sum((x0 - target) ** 2, axis=1)))
    rms = np.sqrt(np.mean(np.sum((x - target) ** 2, axis=1)))
    diff = np.abs(res.x - D_cli).max() / np.abs(D_cli).max()
    print(f"RMS point distance: {rms0:.6g} before, {rms:.6g} after ({case.ndv} design variables)")
    print(f"max |D_scipy - D_cli| / max |D_cli| = {diff:.3g}")
    for name, a, b in zip(case.design_variables, res.x, D_cli):
        print(f"  {name:12s} {a: .12f} {b: .12f}")
    return diff


if __name__ == "__main__":
    repo = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parents[1])
    if main(repo) > 1e-8:
        sys.exit("the SciPy and the CLI fits differ by more than 1e-8 relative")
