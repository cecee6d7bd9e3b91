"""OpenMDAO component: the design vector in, deformed coordinates out.

    import openmdao.api as om
    from cgrid.openmdao import GeometryComp

    comp = GeometryComp(case="examples/naca0012.yaml", geometries=["airfoil"])
    prob = om.Problem()
    prob.model.add_subsystem("geo", comp)
    prob.setup()
    prob.model.add_design_var("geo.dv", **comp.design_var_bounds())

The map D -> x is linear (x = x0 + J D), so its partials are exact:
GeometryComp declares the dense Jacobian (cgrid_model_jacobian) once as
constant partials; GeometryComp(..., matrix_free=True) instead gives
OpenMDAO Jacobian-vector products (cgrid_model_jvp in forward mode,
cgrid_model_vjp in reverse), with no dense matrix, for large point sets.
"""

from __future__ import annotations

from typing import Dict, Optional, Sequence

import numpy as np
import openmdao.api as om

from ._case import Case


class GeometryComp(om.ExplicitComponent):
    """Input `dv` (the case's design vector, ndv values; its names in the
    input's description and in `comp.design_variables`), one output per
    geometry named after it, shape (npts, dim).

    Options: case (a cgrid.Case or a case-file path), geometries (names;
    None: all), device (when case is a path), check_bounds (default False:
    bounds belong to the driver, see design_var_bounds(); True makes every
    evaluation refuse a D outside them, as `cgrid deform` does),
    matrix_free (constructor keyword: Jacobian-vector products instead of
    the dense partials)."""

    def __new__(cls, *args, matrix_free: bool = False, **kwargs):
        if matrix_free and cls is GeometryComp:
            cls = GeometryJacVecComp
        return super().__new__(cls)

    def __init__(self, *, matrix_free: bool = False, **kwargs):
        """GeometryComp(case=..., geometries=None, device=None,
        check_bounds=False, matrix_free=False): the options of the class
        docstring as keywords. matrix_free=True makes a component whose
        partials are Jacobian-vector products (compute_jacvec_product, the
        case's JVP and VJP) instead of dense partials from the Jacobian."""
        super().__init__(**kwargs)

    def initialize(self):
        self.options.declare("case", desc="cgrid.Case or a case-file path")
        self.options.declare("geometries", default=None, allow_none=True,
                             desc="geometry names (None: every geometry of the case)")
        self.options.declare("device", default=None, allow_none=True, desc="device when case is a path")
        self.options.declare("check_bounds", default=False, types=bool,
                             desc="refuse a design vector outside the case's bounds")
        self._case: Optional[Case] = None

    @property
    def case(self) -> Case:
        """The cgrid.Case (loaded and built on first use)."""
        if self._case is None:
            c = self.options["case"]
            self._case = c if isinstance(c, Case) else Case(c, device=self.options["device"])
        return self._case

    @property
    def design_variables(self) -> Sequence[str]:
        return self.case.design_variables

    def design_var_bounds(self) -> Dict[str, np.ndarray]:
        """lower/upper keyword arguments for add_design_var: the case's
        finite bounds (an infinite one becomes OpenMDAO's +-1e30)."""
        lo, hi = self.case.bounds
        return {"lower": np.maximum(lo, -1e30), "upper": np.minimum(hi, 1e30)}

    def _names(self) -> Sequence[str]:
        names = self.options["geometries"]
        return list(self.case.geometries) if names is None else list(names)

    def setup(self):
        c = self.case
        self.add_input("dv", val=np.zeros(c.ndv), desc="design variables: " + ", ".join(c.design_variables))
        for name in self._names():
            npts, dim = c.geometries[name]
            self.add_output(name, val=c.original(name), desc=f"deformed coordinates of {name} (npts, dim)")

    def setup_partials(self):
        for name in self._names():  # constant: x = x0 + J D
            self.declare_partials(name, "dv", val=self.case.jacobian(name))

    def compute(self, inputs, outputs):
        x = self.case.deform(inputs["dv"], check_bounds=self.options["check_bounds"], copy=False)
        for name in self._names():
            outputs[name] = x[name]


class GeometryJacVecComp(GeometryComp):
    """GeometryComp without a dense Jacobian: OpenMDAO's matrix-free API,
    one JVP per forward product and one VJP per reverse product."""

    def setup_partials(self):
        pass

    def compute_jacvec_product(self, inputs, d_inputs, d_outputs, mode):
        if "dv" not in d_inputs:
            return
        names = [n for n in self._names() if n in d_outputs]
        if mode == "fwd":
            for name in names:
                d_outputs[name] += self.case.jvp(name, d_inputs["dv"])
        else:
            d_inputs["dv"] += self.case.vjp({name: d_outputs[name] for name in names})
