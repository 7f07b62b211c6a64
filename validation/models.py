"""Forward models for fitting: parameters -> predicted fields at the data radii.

Each model is compiled once per data set and re-evaluated for new
parameters by the optimiser.  The nonlocal models use the FE problem of
the 1D solver (:class:`rheo.fe.fluidity.FluidityProblem` on the radial domain,
prescribed Couette stress mu = mu_i r_in^2/r^2) and its field derivation
(:meth:`~rheo.fe.fluidity.FluidityProblem.couette_fields`); the local law is
:func:`rheo.laws.local_fields`: a fitted model is the one ``rheo solve`` runs.  The pressure is the coarse-grained mean pressure
over the fitted region (the lid servo and the wall layers make it differ
from the nominal load by a few per cent).
"""
from __future__ import annotations

import numpy as np

from rheo import laws as law
from rheo.fe.domain import evaluate, radial
from rheo.fe.fluidity import COOPERATIVE, FluidityProblem, GRADIENT

from .data import CGData


class NonlocalModel:
    """Cooperative (unknown g) or gradient-expansion (unknown I) solve on the
    data set's gap.

    fixed : parameters not fitted (mu_s, and for the cooperative model
        optionally b); fluidity_bc as in the scene ("zero" is the seed's
        g = 0 at the wall-grain faces).
    """

    def __init__(self, data: CGData, model: str, p: float, *, fluidity_bc: str = "zero",
                 cells: int = 200, degree: int = 2, **fixed):
        if model not in (COOPERATIVE, GRADIENT):
            raise ValueError(f"model = {model!r}: allowed {COOPERATIVE}, {GRADIENT}")
        self.data, self.model, self.p = data, model, p
        params = {"mu_s": 0.26, "b": 1.0, "A": 0.5, "nu_l": 0.2, "I_in": 0.0, "I_out": 0.0,
                  "fluidity_bc": fluidity_bc}
        params.update(fixed)
        self.params = params
        self.dom = radial(data.r_in, data.r_out, cells)
        self.fe = FluidityProblem(self.dom, model, params, d=data.d, rho_s=data.rho_s, p=p,
                                  degree=degree)
        self.points = np.zeros((data.r.size, 3))
        self.points[:, 0] = np.clip(data.r, data.r_in, data.r_out)

    def solve(self, **values) -> np.ndarray:
        """Solve with the given parameters (mu_i, A, b, mu_s, nu_l); returns g
        (cooperative) or I (gradient expansion) at the data radii."""
        self.fe.solve(**values)
        return evaluate(self.fe.u, self.points)[:, 0]

    def fields(self, **values) -> dict:
        """g, I, gammadot, mu, v (outer wall at rest) at the data radii."""
        self.fe.solve(**values)
        f = self.fe.couette_fields(self.data.r)
        return {k: f[k] for k in ("g", "I", "gammadot", "mu", "v")}


def local_fields(data: CGData, p: float, mu_s: float, b: float, mu_i: float) -> dict:
    """Local linear mu(I) under the Couette stress: no flow where mu <= mu_s."""
    f = law.local_fields(data.r, r_in=data.r_in, r_out=data.r_out, mu_i=mu_i, p=p, d=data.d,
                         rho_s=data.rho_s, params={"mu_s": mu_s, "b": b})
    return {k: f[k] for k in ("g", "I", "gammadot", "mu", "v", "r_c")}


def bocquet_sqrt_T(data: CGData, r_w: float, delta_B: float, sqrt_T0: float) -> np.ndarray:
    """Two-region sqrt(T) (eq. 7.9, cosh arguments corrected) at the data radii."""
    H = data.r_out - data.r_in
    return law.bocquet_sqrt_T(data.r - data.r_in, H, r_w, delta_B, sqrt_T0)


def bocquet_velocity(data: CGData, r_w: float, delta_B: float, beta: float, U: float) -> np.ndarray:
    """Bocquet velocity with the Couette stress and kinematics, scaled so that
    v(r_in) = U (the model has no wall slip of its own)."""
    H, r_in = data.r_out - data.r_in, data.r_in

    def shape(s):
        return (r_in / s) ** 2 * law.bocquet_psi(law.bocquet_sqrt_T(s - r_in, H, r_w, delta_B, 1.0), beta)

    grid = np.unique(np.concatenate([[r_in], data.r, [data.r_out], [r_in + r_w] if 0 < r_w < H else []]))
    v, _ = law.couette_velocity(grid, shape)
    return U * np.interp(data.r, grid, v) / v[0]


__all__ = ["NonlocalModel", "local_fields", "bocquet_sqrt_T", "bocquet_velocity"]
