"""Finite-element check of the Bocquet temperature equation (eq. 7.8):
the boundary-value problem behind the closed forms of :mod:`rheo.laws.bocquet`."""
from __future__ import annotations

import numpy as np

from .backend import PETSc, dolfinx, ufl
from .domain import radial

fem = dolfinx.fem


def sqrt_T_fe(r_w: float, r_out: float, delta_B: float, sqrt_T0: float, *, cells: int = 100,
              degree: int = 2, geometry: str = "planar"):
    """FE solution of eq. 7.8 on [r_w, r_out] (absolute radii, m).

    Returns (nodes, values) sorted by radius.  ``geometry`` is "planar"
    (the model as stated) or "cylindrical" (weight r in the weak form).
    """
    if geometry not in ("planar", "cylindrical"):
        raise ValueError(f"geometry = {geometry!r}: allowed planar, cylindrical")
    dom = radial(r_w, r_out, cells)
    V = fem.functionspace(dom.mesh, ("Lagrange", degree))
    s, v = ufl.TrialFunction(V), ufl.TestFunction(V)
    w = dom.R if geometry == "cylindrical" else 1.0
    dx = ufl.Measure("dx", domain=dom.mesh, metadata={"quadrature_degree": 2 * degree + 2})
    a = w * (ufl.inner(ufl.grad(s), ufl.grad(v)) + s * v / delta_B**2) * dx
    L = fem.Constant(dom.mesh, PETSc.ScalarType(0.0)) * v * dx
    dofs = fem.locate_dofs_topological(V, 0, dom.walls["inner_wall"])
    bc = fem.dirichletbc(PETSc.ScalarType(sqrt_T0), dofs, V)
    uh = fem.petsc.LinearProblem(a, L, bcs=[bc], petsc_options_prefix="rheo_bocquet_",
                                 petsc_options={"ksp_type": "preonly", "pc_type": "lu",
                                                "ksp_error_if_not_converged": True}).solve()
    x = V.tabulate_dof_coordinates()[:, 0]
    order = np.argsort(x)
    return x[order], uh.x.array[order].copy(), uh
