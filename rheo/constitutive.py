"""Constitutive laws of dense granular flow as small pure functions.

Every function works on numpy arrays; those used inside finite-element forms
also accept UFL expressions (the same formula then builds the weak form), so
the solvers, the fits and the coarse-graining all call one implementation.
Equation numbers refer to chapter 7 of the seed thesis.

Units: stresses in Pa, lengths in m, densities in kg/m^3, rates in 1/s,
granular temperature T in m^2/s^2; mu and I are dimensionless.
"""
from __future__ import annotations

import numpy as np

try:  # UFL is pure Python; it is only needed when forms are built
    import ufl
    _UFL_EXPR = ufl.core.expr.Expr
except ImportError:  # pragma: no cover
    ufl = None
    _UFL_EXPR = ()


def _is_ufl(*xs) -> bool:
    return any(isinstance(x, _UFL_EXPR) for x in xs)


def _pos(x):
    """Positive part max(x, 0) for numpy or UFL."""
    return ufl.max_value(x, 0.0) if _is_ufl(x) else np.maximum(x, 0.0)


def _sqrt(x):
    return ufl.sqrt(x) if _is_ufl(x) else np.sqrt(x)


# ----------------------------------------------------------------------------
# mu(I)
# ----------------------------------------------------------------------------
def inertial_number(gammadot, d, p, rho_s):
    """Inertial number I = gammadot d sqrt(rho_s / p) (eq. 7.16).

    gammadot : shear rate (1/s); d : grain diameter (m); p : pressure (Pa);
    rho_s : grain density (kg/m^3).
    """
    return gammadot * d * _sqrt(rho_s / p)


def shear_rate_from_I(I, d, p, rho_s):
    """Inverse of :func:`inertial_number`: gammadot = I sqrt(p / rho_s) / d (1/s)."""
    return I * _sqrt(p / rho_s) / d


def mu_linear(I, mu_s, b):
    """Linear mu(I) = mu_s + b I (eq. 7.14 with b = dmu / I0)."""
    return mu_s + b * I


def mu_jop(I, mu_s, dmu, I0):
    """Jop et al. mu(I) = mu_s + dmu / (I0 / I + 1) = mu_s + dmu I / (I0 + I) (eq. 7.15)."""
    return mu_s + dmu * I / (I0 + I)


def I_local_linear(mu, mu_s, b):
    """Inverse of the linear law: I = (mu - mu_s)/b above yield, 0 below (eq. 7.19)."""
    return _pos(mu - mu_s) / b


def I_local_jop(mu, mu_s, dmu, I0):
    """Inverse of the Jop law: I = I0 (mu - mu_s)/(mu_s + dmu - mu) for
    mu_s < mu < mu_s + dmu, 0 below yield (eq. 7.20).

    The law saturates at mu_s + dmu, where no finite I exists.  For numpy
    input a ValueError is raised there (never a silent inf or NaN); callers
    building UFL forms check the stress range before (see ``check_jop``).
    """
    if not _is_ufl(mu):
        check_jop(np.max(mu), mu_s, dmu)
    excess = _pos(mu - mu_s)
    return I0 * excess / (dmu - excess)


def check_jop(mu_max, mu_s, dmu):
    """Raise if a stress ratio reaches the Jop saturation mu_s + dmu."""
    if mu_max >= mu_s + dmu:
        raise ValueError(f"mu = {float(mu_max):.6g} reaches the Jop saturation mu_s + dmu = "
                         f"{mu_s + dmu:.6g}: no finite inertial number; allowed mu < {mu_s + dmu:.6g}")


def I_local(mu, params: dict):
    """Local inertial number for the mu(I) law named in ``params['mu_I']``."""
    if params.get("mu_I", "linear") == "jop":
        return I_local_jop(mu, params["mu_s"], params["dmu"], params["I0"])
    return I_local_linear(mu, params["mu_s"], params["b"])


def g_local(mu, p, rho_s, d, params: dict):
    """Local fluidity g_loc = gammadot_loc / mu (eqs. 7.19, 7.20), 1/s.

    Zero below yield (mu <= mu_s).  Written as sqrt(p/rho_s)/d * I_loc/mu
    so that mu -> mu_s+ gives g -> 0 without a division by zero.
    """
    return _sqrt(p / rho_s) / d * I_local(mu, params) / mu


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
    return ufl.max_value(k, floor) if _is_ufl(k) else np.maximum(k, floor)


def cooperativity_length(mu, mu_s, A, d, xi_max=None):
    """xi = A d / sqrt(|mu - mu_s|) (eq. 7.18), m; inf at mu = mu_s unless capped."""
    with np.errstate(divide="ignore"):
        return 1.0 / np.sqrt(inv_xi_squared(np.asarray(mu, float), mu_s, A, d, xi_max))


def stress_ratio_couette(r, r_in, mu_i):
    """Torque balance in a Couette cell: mu(r) = mu_i r_in^2 / r^2 (eq. 7.25)."""
    return mu_i * r_in**2 / r**2


def yield_radius(r_in, mu_i, mu_s):
    """Radius where mu(r) = mu_s in a Couette cell (m); r_in if mu_i <= mu_s."""
    return r_in * np.sqrt(max(mu_i / mu_s, 1.0))


# ----------------------------------------------------------------------------
# Bocquet kinetic theory (eqs. 7.4-7.13)
# ----------------------------------------------------------------------------
def bocquet_rho0(phi, e_n, rho_s):
    """rho_0 = 2 (1 + e_n) phi^2 rho_s (kg/m^3), below eq. 7.4."""
    return 2.0 * (1.0 + e_n) * phi**2 * rho_s


def bocquet_pressure(T, phi, e_n, rho_s, phi_c=0.64):
    """p = rho_0 T / (1 - phi/phi_c) (eq. 7.4), Pa."""
    return bocquet_rho0(phi, e_n, rho_s) * T / (1.0 - phi / phi_c)


def bocquet_viscosity(T, phi, d, rho_s, eta0, beta, phi_c=0.64):
    """eta = eta0 m_p sqrt(T) / (d^2 (1 - phi/phi_c)^beta) (eq. 7.5), Pa s."""
    m_p = rho_s * np.pi * d**3 / 6.0
    return eta0 * m_p * np.sqrt(T) / (d**2 * (1.0 - phi / phi_c) ** beta)


def bocquet_conductivity(T, p, d, rho0, m_p, lambda0):
    """lambda = lambda0 p m_p / (d^2 rho_0 sqrt(T)) (eq. 7.6)."""
    return lambda0 * p * m_p / (d**2 * rho0 * np.sqrt(T))


def bocquet_dissipation(T, p, d, eps0):
    """Temperature loss rate eps = eps0 p / (d sqrt(T)) (eq. 7.7)."""
    return eps0 * p / (d * np.sqrt(T))


def bocquet_sqrt_T(x, H, x_w, delta_B, sqrt_T0):
    """Two-region sqrt(T) across a planar gap (eqs. 7.8-7.9), m/s.

    x : distance from the moving wall (m); H : gap (m); x_w : edge of the
    constant-temperature layer (m).  For x > x_w the zero-flux solution of
    d^2 s/dx^2 = s/delta_B^2 with s(x_w) = sqrt_T0 and s'(H) = 0 is
    s = sqrt_T0 cosh((H - x)/delta_B) / cosh((H - x_w)/delta_B).  The seed's
    eq. 7.9 prints the cosh arguments garbled as (H - x/delta_B).
    """
    x = np.asarray(x, float)
    ratio = np.cosh((H - np.maximum(x, x_w)) / delta_B) / np.cosh((H - x_w) / delta_B)
    return sqrt_T0 * ratio


def bocquet_psi(sqrt_T_ratio, beta):
    """Shear-rate shape psi = (sqrt(T)/sqrt(T0))^(2 beta - 1) (eqs. 7.11, 7.13)."""
    return np.asarray(sqrt_T_ratio, float) ** (2.0 * beta - 1.0)


def bocquet_shear_rate(sigma, T, p, d, rho_s, rho0, eta0, beta):
    """gammadot = sigma / (eta0 m_p/d^2 (p/rho_0)^beta) T^(beta - 1/2) (eq. 7.11), 1/s."""
    m_p = rho_s * np.pi * d**3 / 6.0
    return sigma / (eta0 * m_p / d**2 * (p / rho0) ** beta) * T ** (beta - 0.5)


# ----------------------------------------------------------------------------
# microscopic fluidity
# ----------------------------------------------------------------------------
def zhang_kamrin_F(phi):
    """Dimensionless fluidity F(phi) = g d / sqrt(T) of Zhang & Kamrin (eq. 7.24)."""
    x = np.asarray(phi, float) - 0.58
    return (-x + np.sqrt(x**2 + 1.54e-4)) / 0.048
