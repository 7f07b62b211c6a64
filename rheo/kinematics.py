r"""Velocity from shear rate in a Couette cell.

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

_GL_X, _GL_W = np.polynomial.legendre.leggauss(6)


def _cumulative_from_outer(r: np.ndarray, f) -> np.ndarray:
    """F(r_k) = int_{r_k}^{r_N} f(s) ds on a sorted grid r (vectorised)."""
    r = np.asarray(r, float)
    if np.any(np.diff(r) <= 0):
        raise ValueError("radial grid must be strictly increasing")
    a, b = r[:-1], r[1:]
    s = 0.5 * (a + b)[:, None] + 0.5 * (b - a)[:, None] * _GL_X[None, :]
    seg = 0.5 * (b - a) * (np.asarray(f(s.ravel())).reshape(s.shape) @ _GL_W)
    out = np.zeros_like(r)
    out[:-1] = np.cumsum(seg[::-1])[::-1]
    return out


def angular_velocity(r, gammadot) -> np.ndarray:
    """omega(r) (rad/s) from a shear-rate callable gammadot(r) (1/s); omega(r_out) = 0."""
    return _cumulative_from_outer(r, lambda s: gammadot(s) / s)


def couette_velocity(r, gammadot) -> tuple[np.ndarray, np.ndarray]:
    """(v, omega): azimuthal velocity v = r omega (m/s) and omega (rad/s)."""
    omega = angular_velocity(r, gammadot)
    return np.asarray(r) * omega, omega


def planar_velocity(r, gammadot) -> np.ndarray:
    """The seed's planar integration v(r) = int_r^{r_out} gammadot ds (m/s)."""
    return _cumulative_from_outer(r, gammadot)


def shear_rate_from_velocity(r, v) -> np.ndarray:
    """gammadot = -r d(v/r)/dr by second-order finite differences on a grid (1/s)."""
    r = np.asarray(r, float)
    return -r * np.gradient(np.asarray(v, float) / r, r, edge_order=2)
