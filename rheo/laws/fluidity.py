r"""Nonlocal fluidity: local fluidity g_loc, cooperativity length xi, and the
microscopic fluidity F(phi) (eqs. 7.17-7.24).

g_loc and 1/xi^2 take numpy arrays or UFL expressions (FE forms, fits and
coarse-grained DEM call the same functions).  Units: 1/s for g, m for xi.
"""
from __future__ import annotations

import numpy as np

from .algebra import maximum, sqrt
from .mu_I import I_local


def g_local(mu, p, rho_s, d, params: dict):
    """Local fluidity g_loc = gammadot_loc / mu (eqs. 7.19, 7.20), 1/s.

    Zero below yield (mu <= mu_s).  Written as sqrt(p/rho_s)/d * I_loc/mu
    so that mu -> mu_s+ gives g -> 0 without a division by zero.
    """
    return sqrt(p / rho_s) / d * I_local(mu, params) / mu


def inv_xi_squared(mu, mu_s, A, d, xi_max=None):
    """1/xi^2 = |mu - mu_s| / (A d)^2 (eq. 7.18 inverted), 1/m^2.

    The inverse form is finite at mu = mu_s where xi itself diverges.
    ``xi_max`` (m) caps the cooperativity length as in Henann & Kamrin's
    implementations: 1/xi^2 >= 1/xi_max^2.
    """
    k = abs(mu - mu_s) / (A * d) ** 2
    if xi_max is None:
        return k
    floor = 1.0 / xi_max**2
    return maximum(k, floor)


def creep_line_parameters(slope, intercept):
    """(mu_s, A) from the straight line d^2/xi^2 = slope mu + intercept below
    yield, where eq. 7.18 reads d^2/xi^2 = (mu_s - mu)/A^2: slope = -1/A^2 < 0,
    intercept = mu_s/A^2."""
    return -intercept / slope, 1.0 / np.sqrt(-slope)


def cooperativity_length(mu, mu_s, A, d, xi_max=None):
    """xi = A d / sqrt(|mu - mu_s|) (eq. 7.18), m; inf at mu = mu_s unless capped."""
    with np.errstate(divide="ignore"):
        return 1.0 / np.sqrt(inv_xi_squared(np.asarray(mu, float), mu_s, A, d, xi_max))


def zhang_kamrin_F(phi):
    """Dimensionless fluidity F(phi) = g d / sqrt(T) of Zhang & Kamrin (eq. 7.24)."""
    x = np.asarray(phi, float) - 0.58
    return (-x + np.sqrt(x**2 + 1.54e-4)) / 0.048
