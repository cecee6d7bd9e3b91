"""cgrid.openmdao.GeometryComp: outputs as Case.deform, partials against
OpenMDAO's finite differences in both modes (dense and matrix-free)."""

import numpy as np
import openmdao.api as om
import pytest

import cgrid
from cgrid.openmdao import GeometryComp, GeometryJacVecComp


def problem(src, **kw):
    comp = GeometryComp(case=str(src / "examples" / "naca0012.yaml"), device="ref", **kw)
    prob = om.Problem(reports=False)
    prob.model.add_subsystem("geo", comp)
    prob.setup(force_alloc_complex=False)
    return prob, comp


@pytest.mark.parametrize("matrix_free", [False, True])
def test_outputs_and_partials(src, matrix_free):
    prob, comp = problem(src, matrix_free=matrix_free)
    assert isinstance(comp, GeometryJacVecComp) == matrix_free
    D = np.random.default_rng(1).uniform(-0.01, 0.01, comp.case.ndv)
    prob.set_val("geo.dv", D)
    prob.run_model()
    ref = cgrid.Case(src / "examples" / "naca0012.yaml", device="ref").deform(D)["airfoil"]
    assert np.array_equal(prob.get_val("geo.airfoil"), ref)
    # The map is linear: central differences are exact up to rounding, so
    # every relative error must be below 1e-8.
    data = prob.check_partials(out_stream=None, method="fd", form="central", step=1e-3)
    worst = 0.0
    for key, d in data["geo"].items():
        fd = d["J_fd"]
        for k in ("J_fwd", "J_rev"):
            if k in d:
                worst = max(worst, np.abs(d[k] - fd).max() / np.abs(fd).max())
    assert ("J_rev" in data["geo"][("airfoil", "dv")]) == matrix_free
    assert worst < 1e-8, worst


def test_design_var_bounds_and_names(src, tmp_path):
    yaml = (src / "examples" / "naca0012.yaml").read_text() + "design_variables:\n  - {name: box.jmax.2, lower: -0.01, upper: 0.02}\n"
    (tmp_path / "b.yaml").write_text(yaml)
    comp = GeometryComp(case=cgrid.Case(tmp_path / "b.yaml", device="ref"))
    b = comp.design_var_bounds()
    k = comp.design_variables.index("box.jmax.2")
    assert (b["lower"][k], b["upper"][k]) == (-0.01, 0.02)
    assert b["lower"][0] == -1e30 and b["upper"][0] == 1e30
