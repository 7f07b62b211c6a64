r"""Bocquet et al. two-region kinetic model across the gap (eqs. 7.8-7.13).

Distance from the moving wall :math:`x = r - r_{in}`, gap :math:`H`.  For
:math:`x < x_w` the temperature is uniform (:math:`T_0`); beyond it
:math:`\sqrt T` obeys :math:`s'' = s/\delta_B^2` with :math:`s(x_w) = \sqrt{T_0}`
and zero flux at the outer wall, whose solution is
:math:`s = \sqrt{T_0}\cosh((H-x)/\delta_B)/\cosh((H-x_w)/\delta_B)`.

:func:`sqrt_T_fe` solves the same boundary-value problem by finite elements
(planar, as the model is stated, or with the cylindrical Laplacian
:math:`r^{-1}(r s')'`, whose exact solution is a combination of modified
Bessel functions, :func:`sqrt_T_cylindrical`), so the closed form can be
checked against an independent solution and the planar approximation
against the geometry.
"""
from __future__ import annotations

import numpy as np
from scipy import special

from . import constitutive as law
from ._dolfinx import PETSc, dolfinx, ufl
from .domain import radial
from .kinematics import couette_velocity, planar_velocity

fem = dolfinx.fem


def sqrt_T_cylindrical(r, r_w, r_out, delta_B, sqrt_T0):
    """Exact s(r) of r^-1 (r s')' = s / delta_B^2 on [r_w, r_out] with
    s(r_w) = sqrt_T0 and s'(r_out) = 0 (absolute radii, m); uniform below r_w."""
    r = np.maximum(np.asarray(r, float), r_w)
    z, zw, zo = r / delta_B, r_w / delta_B, r_out / delta_B
    # s = a I0(z) + b K0(z) with a I1(zo) - b K1(zo) = 0; exponentially scaled
    # Bessel functions keep every ratio finite for large arguments.
    ratio = special.i1e(zo) / special.k1e(zo) * np.exp(2 * zo)     # b / a
    num = special.i0e(z) * np.exp(z - zo) + ratio * special.k0e(z) * np.exp(-z - zo)
    den = special.i0e(zw) * np.exp(zw - zo) + ratio * special.k0e(zw) * np.exp(-zw - zo)
    return sqrt_T0 * num / den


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


def profile_fields(r, *, r_in, r_out, params, p, d, rho_s, U=None, mu_i=None):
    """Fields of the Bocquet model on a sorted radial grid ``r`` (which must
    contain r_in + r_w).  Exactly one of U (m/s) or mu_i is given; mu_i needs
    the closure constants eta0, e_n, phi (and T0).

    Velocity: the model's shear rate is gammadot = gammadot_0 (sigma/sigma_i)
    (T/T0)^(beta - 1/2) (eq. 7.11) with the Couette stress sigma ~ 1/r^2,
    integrated with Couette kinematics.  ``v_planar`` is the seed's eq. 7.12
    (constant stress, planar integration, scaled to U).
    """
    H, x_w = r_out - r_in, params["r_w"]
    beta, dB, T0 = params["beta"], params["delta_B"], params.get("T0")
    s_rel = law.bocquet_sqrt_T(r - r_in, H, x_w, dB, 1.0)

    def shape(s):                                   # gammadot / gammadot_0
        return (r_in / s) ** 2 * law.bocquet_psi(law.bocquet_sqrt_T(s - r_in, H, x_w, dB, 1.0), beta)

    v1, _ = couette_velocity(r, shape)              # speed for gammadot_0 = 1 1/s
    have_closure = all(params.get(k) is not None for k in ("eta0", "e_n", "phi", "T0"))
    gd_per_mu = None
    if have_closure:
        rho0 = law.bocquet_rho0(params["phi"], params["e_n"], rho_s)
        gd_per_mu = law.bocquet_shear_rate(p, T0, p, d, rho_s, rho0, params["eta0"], beta)
    if U is None:
        gd0 = mu_i * gd_per_mu
        U = gd0 * v1[0]
    else:
        gd0 = U / v1[0]
        mu_i = gd0 / gd_per_mu if gd_per_mu else None
    gammadot = gd0 * shape(r)
    v, omega = couette_velocity(r, lambda s: gd0 * shape(s))
    psi = lambda s: law.bocquet_psi(law.bocquet_sqrt_T(s - r_in, H, x_w, dB, 1.0), beta)
    w_pl = planar_velocity(r, psi)
    fields = {"v": v, "omega": omega, "gammadot": gammadot,
              "I": law.inertial_number(gammadot, d, p, rho_s),
              "v_planar": U * w_pl / w_pl[0]}
    if mu_i is not None:
        mu = law.stress_ratio_couette(r, r_in, mu_i)
        fields.update(mu=mu, g=gammadot / mu)
    if T0 is not None:
        fields["T"] = T0 * s_rel**2
    else:
        fields["sqrt_T_rel"] = s_rel
    return fields, mu_i
