"""Raise the lift of a NACA 0012 to 0.6 at Mach 0.5, angle of attack 1.25
deg, holding its thickness, by moving the 16 design variables of the
paper's Fig. 3 control grid (examples/naca0012.yaml): OpenMDAO's
ScipyOptimizeDriver (SLSQP) over cgrid.openmdao.GeometryComp.

The flow model is a 2-D linear-vorticity panel method (inviscid,
incompressible; Kuethe and Chow's formulation) with the Karman-Tsien
compressibility correction of its pressure coefficients, in NumPy: a panel
method, not the paper's Euler solver, so its lift is the potential-flow
lift (about 0.17 for the baseline, as the paper's Euler value). Objective:
the smallest design change |D|^2 that reaches the lift; constraints: lift
= 0.6, and at every chordwise station the thickness (upper minus lower y;
the design variables move points vertically only) at least the original.

    build-py/venv/bin/python examples/python_panel_design.py [REPO]
"""

import pathlib
import sys
import warnings

import numpy as np
import openmdao.api as om
from openmdao.utils.om_warnings import DerivativesWarning

from cgrid.openmdao import GeometryComp

MACH, ALPHA_DEG, CL_TARGET = 0.5, 1.25, 0.6


def panel_cl(xy, alpha_deg=ALPHA_DEG, mach=MACH):
    """Lift coefficient of a closed airfoil (points from the trailing edge
    over the upper surface to the leading edge and back along the lower
    one, first = last) by a linear-vorticity panel method with the
    Karman-Tsien correction. Chord 1."""
    xb, yb = xy[::-1, 0], xy[::-1, 1]  # clockwise: trailing edge, lower, upper
    m = len(xb) - 1
    a = np.radians(alpha_deg)
    xc, yc = 0.5 * (xb[:-1] + xb[1:]), 0.5 * (yb[:-1] + yb[1:])
    s = np.hypot(np.diff(xb), np.diff(yb))
    th = np.arctan2(np.diff(yb), np.diff(xb))
    dx, dy = xc[:, None] - xb[None, :-1], yc[:, None] - yb[None, :-1]
    ti, tj = th[:, None], th[None, :]
    A = -dx * np.cos(tj) - dy * np.sin(tj)
    B = dx**2 + dy**2
    C, D = np.sin(ti - tj), np.cos(ti - tj)
    E = dx * np.sin(tj) - dy * np.cos(tj)
    F = np.log1p(s[None, :] * (s[None, :] + 2 * A) / B)
    G = np.arctan2(E * s[None, :], B + A * s[None, :])
    P = dx * np.sin(ti - 2 * tj) + dy * np.cos(ti - 2 * tj)
    Q = dx * np.cos(ti - 2 * tj) - dy * np.sin(ti - 2 * tj)
    S = s[None, :]
    cn2 = D + 0.5 * Q * F / S - (A * C + D * E) * G / S
    cn1 = 0.5 * D * F + C * G - cn2
    ct2 = C + 0.5 * P * F / S + (A * D - C * E) * G / S
    ct1 = 0.5 * C * F - D * G - ct2
    i = np.arange(m)
    cn1[i, i], cn2[i, i], ct1[i, i], ct2[i, i] = -1.0, 1.0, np.pi / 2, np.pi / 2
    an, at = np.zeros((m + 1, m + 1)), np.zeros((m, m + 1))
    an[:m, :m] += cn1
    an[:m, 1:] += cn2
    at[:, :m] += ct1
    at[:, 1:] += ct2
    an[m, 0] = an[m, m] = 1.0  # Kutta condition: gamma(TE lower) + gamma(TE upper) = 0
    rhs = np.append(np.sin(th - a), 0.0)
    gamma = np.linalg.solve(an, rhs)
    v = np.cos(th - a) + at @ gamma
    cp0 = 1 - v**2
    beta = np.sqrt(1 - mach**2)
    cp = cp0 / (beta + mach**2 / (1 + beta) * cp0 / 2)  # Karman-Tsien
    cn = -np.sum(cp * np.diff(xb))
    ca = np.sum(cp * np.diff(yb))
    return cn * np.cos(a) - ca * np.sin(a)


class PanelComp(om.ExplicitComponent):
    """Airfoil coordinates in, the panel method's lift coefficient out.
    Matrix-free forward mode: the derivative along a direction of the
    coordinates (the GeometryComp's exact JVP of a design direction) by a
    central difference of two panel solves, so a gradient costs 2 ndv
    solves, not 4 npts."""

    def initialize(self):
        self.options.declare("npts", types=int)

    def setup(self):
        self.add_input("xy", shape=(self.options["npts"], 2))
        self.add_output("cl")

    def compute(self, inputs, outputs):
        outputs["cl"] = panel_cl(inputs["xy"])

    def compute_jacvec_product(self, inputs, d_inputs, d_outputs, mode):
        if mode != "fwd":
            raise RuntimeError("PanelComp: forward mode only (prob.setup(mode='fwd'))")
        if "xy" not in d_inputs or "cl" not in d_outputs:
            return
        d = d_inputs["xy"]
        size = np.abs(d).max()
        if size == 0:
            return
        h = 1e-6 / size  # a step of 1e-6 chord for the point that moves most
        x = inputs["xy"]
        d_outputs["cl"] += (panel_cl(x + h * d) - panel_cl(x - h * d)) / (2 * h)


class ThicknessComp(om.ExplicitComponent):
    """Thickness at the stations: t = S x, linear (exact constant partials)."""

    def initialize(self):
        self.options.declare("S")

    def setup(self):
        S = self.options["S"]
        self.add_input("xy", shape=(S.shape[1] // 2, 2))
        self.add_output("t", shape=S.shape[0])
        self.declare_partials("t", "xy", val=S)

    def compute(self, inputs, outputs):
        outputs["t"] = self.options["S"] @ inputs["xy"].ravel()


def main(repo: pathlib.Path):
    geo = GeometryComp(case=str(repo / "examples" / "naca0012.yaml"), device="ref", matrix_free=True)
    case = geo.case
    npts, _ = case.geometries["airfoil"]
    x0 = case.original("airfoil")
    upper, lower = np.arange(1, npts // 2), np.arange(npts - 2, npts // 2, -1)  # same x, point for point
    assert np.array_equal(x0[upper, 0], x0[lower, 0])
    sel = np.zeros((len(upper), 2 * npts))
    sel[np.arange(len(upper)), 2 * upper + 1], sel[np.arange(len(upper)), 2 * lower + 1] = 1.0, -1.0
    t0 = sel @ x0.ravel()

    prob = om.Problem(reports=False)
    m = prob.model
    m.add_subsystem("geo", geo, promotes_inputs=["dv"])
    m.add_subsystem("aero", PanelComp(npts=npts))
    m.add_subsystem("thick", ThicknessComp(S=sel))
    m.add_subsystem("obj", om.ExecComp("f = sum(dv**2)", dv=np.zeros(case.ndv)), promotes_inputs=["dv"])
    m.connect("geo.airfoil", "aero.xy")
    m.connect("geo.airfoil", "thick.xy")
    m.add_design_var("dv", lower=-0.05, upper=0.05)
    m.add_objective("obj.f")
    m.add_constraint("aero.cl", equals=CL_TARGET)
    m.add_constraint("thick.t", lower=t0 - 1e-12)
    prob.driver = om.ScipyOptimizeDriver(optimizer="SLSQP", tol=1e-10, maxiter=50, disp=False)
    # The objective's gradient 2 D is exactly zero at the start D = 0, which
    # OpenMDAO's first total-derivative check reports as "cannot be impacted
    # by the design variables"; it is, from the first step on.
    warnings.filterwarnings("ignore", message=".*cannot be impacted by the design variables",
                            category=DerivativesWarning)
    prob.setup(mode="fwd")
    prob.run_model()
    cl0 = float(prob.get_val("aero.cl")[0])
    fail = prob.run_driver()
    D = prob.get_val("dv")
    cl = float(prob.get_val("aero.cl")[0])
    tmin = float(np.min(prob.get_val("thick.t") - t0))
    print(f"panel method (linear vorticity, Karman-Tsien), M {MACH}, alpha {ALPHA_DEG} deg")
    print(f"lift: {cl0:.4f} baseline -> {cl:.6f} (target {CL_TARGET}); smallest thickness change {tmin:.2e}")
    print("D:", " ".join(f"{d:.5f}" for d in D))
    return cl0, cl, tmin, bool(fail.success if hasattr(fail, "success") else not fail)


if __name__ == "__main__":
    repo = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parents[1])
    main(repo)
