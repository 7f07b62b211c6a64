r"""Couette-cell kinematics and statics: stress ratio from the torque balance,
yield radius, and velocity from shear rate.

Couette kinematics: :math:`v_\theta = r\omega(r)` and
:math:`\dot\gamma = -r\,d\omega/dr`, so with the outer wall at rest

.. math:: \omega(r) = \int_r^{r_{out}} \dot\gamma(s)/s\,ds .

The seed thesis integrates :math:`\dot\gamma` as if the flow were planar,
:math:`v(r) = \int_r^{r_{out}}\dot\gamma\,ds`, which ignores the rigid-rotation
part of the velocity gradient; :func:`planar_velocity` gives that for
comparison, labelled as such.

Integrals use 6-point Gauss-Legendre rules on each interval between
consecutive grid points; grids must contain every kink of the integrand
(the yield radius) as a point, which the solvers guarantee.
"""
from __future__ import annotations

import numpy as np

from .fluidity import g_local
from .mu_I import inertial_number

GL_X, GL_W = np.polynomial.legendre.leggauss(6)
"""6-point Gauss-Legendre nodes and weights on [-1, 1] used by every integral here."""


def cumulative_from_outer(r: np.ndarray, f) -> np.ndarray:
    """F(r_k) = int_{r_k}^{r_N} f(s) ds on a sorted grid r (vectorised)."""
    r = np.asarray(r, float)
    if np.any(np.diff(r) <= 0):
        raise ValueError("radial grid must be strictly increasing")
    a, b = r[:-1], r[1:]
    s = 0.5 * (a + b)[:, None] + 0.5 * (b - a)[:, None] * GL_X[None, :]
    seg = 0.5 * (b - a) * (np.asarray(f(s.ravel())).reshape(s.shape) @ GL_W)
    out = np.zeros_like(r)
    out[:-1] = np.cumsum(seg[::-1])[::-1]
    return out


def angular_velocity(r, gammadot) -> np.ndarray:
    """omega(r) (rad/s) from a shear-rate callable gammadot(r) (1/s); omega(r_out) = 0."""
    return cumulative_from_outer(r, lambda s: gammadot(s) / s)


def couette_velocity(r, gammadot) -> tuple[np.ndarray, np.ndarray]:
    """(v, omega): azimuthal velocity v = r omega (m/s) and omega (rad/s)."""
    omega = angular_velocity(r, gammadot)
    return np.asarray(r) * omega, omega


def planar_velocity(r, gammadot) -> np.ndarray:
    """The seed's planar integration v(r) = int_r^{r_out} gammadot ds (m/s)."""
    return cumulative_from_outer(r, gammadot)


def shear_rate_from_velocity(r, v) -> np.ndarray:
    """gammadot = -r d(v/r)/dr by second-order finite differences on a grid (1/s)."""
    r = np.asarray(r, float)
    return -r * np.gradient(np.asarray(v, float) / r, r, edge_order=2)


def stress_ratio_couette(r, r_in, mu_i):
    """Torque balance in a Couette cell: mu(r) = mu_i r_in^2 / r^2 (eq. 7.25)."""
    return mu_i * r_in**2 / r**2


def yield_radius(r_in, mu_i, mu_s):
    """Radius where mu(r) = mu_s in a Couette cell (m); r_in if mu_i <= mu_s."""
    return r_in * np.sqrt(max(mu_i / mu_s, 1.0))


def local_fields(r, *, r_in, r_out, mu_i, p, d, rho_s, params: dict) -> dict:
    """The local mu(I) law under the Couette stress at sorted radii ``r`` (m):
    g = g_loc(mu), gammadot = mu g, I, mu, v and omega (outer wall at rest,
    integrated on r, r_out and the yield radius r_c), and r_c (m).  No flow
    where mu <= mu_s."""
    r = np.asarray(r, float)

    def gammadot(s):
        mu = stress_ratio_couette(s, r_in, mu_i)
        return mu * g_local(mu, p, rho_s, d, params)

    r_c = yield_radius(r_in, mu_i, params["mu_s"])
    grid = np.unique(np.concatenate([r, [r_out], [r_c] if r[0] < r_c < r_out else []]))
    v, omega = couette_velocity(grid, gammadot)
    gd = gammadot(r)
    mu = stress_ratio_couette(r, r_in, mu_i)
    return {"g": gd / mu, "I": inertial_number(gd, d, p, rho_s), "gammadot": gd, "mu": mu,
            "v": np.interp(r, grid, v), "omega": np.interp(r, grid, omega), "r_c": r_c,
            "shear_rate": gammadot}

