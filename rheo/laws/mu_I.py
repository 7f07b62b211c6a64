r"""mu(I) rheology: inertial number, the linear and Jop laws, their inverses,
and the regularised viscosities of the rigid limit (eqs. 7.14-7.20).

Every function takes numpy arrays or UFL expressions: the FE forms, the fits
and the coarse-graining call these one definitions.  Units: p in Pa, d in m,
rho_s in kg/m^3, rates in 1/s; mu and I are dimensionless.
"""
from __future__ import annotations

import numpy as np

from .algebra import exp, is_ufl, log, maximum, pos, sqrt, where_less

#: mu(I) laws, as in ``[model] mu_I`` of a scene
MU_I_LAWS = ("linear", "jop")
#: parameters of the mu(I) law in a model's parameter table
MU_I_KEYS = ("mu_s", "b", "dmu", "I0")
#: regularisations of the rigid (unyielded) limit of the local law
REGULARISATIONS = ("bercovier_engelman", "papanastasiou", "capped", "barker_gray")


def inertial_number(gammadot, d, p, rho_s):
    """Inertial number I = gammadot d sqrt(rho_s / p) (eq. 7.16).

    gammadot : shear rate (1/s); d : grain diameter (m); p : pressure (Pa);
    rho_s : grain density (kg/m^3).
    """
    return gammadot * d * sqrt(rho_s / p)


def shear_rate_from_I(I, d, p, rho_s):
    """Inverse of :func:`inertial_number`: gammadot = I sqrt(p / rho_s) / d (1/s)."""
    return I * sqrt(p / rho_s) / d


def mu_linear(I, mu_s, b):
    """Linear mu(I) = mu_s + b I (eq. 7.14 with b = dmu / I0)."""
    return mu_s + b * I


def mu_jop(I, mu_s, dmu, I0):
    """Jop et al. mu(I) = mu_s + dmu / (I0 / I + 1) = mu_s + dmu I / (I0 + I) (eq. 7.15)."""
    return mu_s + dmu * I / (I0 + I)


def I_local_linear(mu, mu_s, b):
    """Inverse of the linear law: I = (mu - mu_s)/b above yield, 0 below (eq. 7.19)."""
    return pos(mu - mu_s) / b


def I_local_jop(mu, mu_s, dmu, I0):
    """Inverse of the Jop law: I = I0 (mu - mu_s)/(mu_s + dmu - mu) for
    mu_s < mu < mu_s + dmu, 0 below yield (eq. 7.20).

    The law saturates at mu_s + dmu, where no finite I exists.  For numpy
    input a ValueError is raised there (never a silent inf or NaN); callers
    building UFL forms check the stress range before (see ``check_jop``).
    """
    if not is_ufl(mu):
        check_jop(np.max(mu), mu_s, dmu)
    excess = pos(mu - mu_s)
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


def mu_params(params: dict) -> dict:
    """The mu(I) subset of a model's parameters: mu_s, b or dmu/I0, and
    ``mu_I`` (default "linear").  The one place this subset is built."""
    out = {k: params[k] for k in MU_I_KEYS if k in params}
    out["mu_I"] = params.get("mu_I", "linear")
    return out


def mu_of_I(I, params: dict):
    """mu(I) of the law named in ``params['mu_I']`` (linear or Jop)."""
    if params.get("mu_I", "linear") == "jop":
        return mu_jop(I, params["mu_s"], params["dmu"], params["I0"])
    return mu_linear(I, params["mu_s"], params["b"])


def mu_max(params: dict):
    """Saturation of the law: mu_s + dmu for Jop, None (unbounded) for linear."""
    if params.get("mu_I", "linear") == "jop":
        return params["mu_s"] + params["dmu"]
    return None


def barker_gray_mu(I, params: dict):
    """Partially regularised Jop law after Barker & Gray (2017): below I_N,
    mu = sqrt(alpha / ln(A_- / I)), which tends to 0 as I -> 0 (so the
    viscosity stays finite) and keeps the system well posed.  alpha and A_-
    are chosen here for C1 continuity with the Jop law at I_N (default
    I0/10, scene key ``I_N``), a simplification of their eq. (6.6) fit."""
    mu_s, dmu, I0 = params["mu_s"], params["dmu"], params["I0"]
    I_N = params.get("I_N", 0.1 * I0)
    mu_N = mu_jop(I_N, mu_s, dmu, I0)
    slope_N = dmu * I0 / (I0 + I_N) ** 2                  # d mu / dI of the Jop law at I_N
    alpha = mu_N**3 / (2.0 * I_N * slope_N)               # matches the slope
    A_minus = I_N * np.exp(alpha / mu_N**2)               # matches the value
    low = sqrt(alpha / log(A_minus / maximum(I, 1e-300)))
    return where_less(I, I_N, low, mu_jop(I, mu_s, dmu, I0))


def regularised_viscosity(gammadot, gammadot_cap, p, rho_s, d, params: dict, delta, kind: str):
    r"""Effective viscosity :math:`\eta = p\,\mu(I)/\dot\gamma` of the local law,
    regularised at shear-rate scale ``delta`` (1/s), Pa s.

    gammadot : regularised shear rate (1/s), e.g. :math:`(\dot\gamma^2+\delta^2)^{1/2}`;
    gammadot_cap : the rate of the ``capped`` yield part (a much smaller floor);
    params : mu(I) parameters (:func:`mu_params`); kind : one of :data:`REGULARISATIONS`:

    * ``bercovier_engelman``: :math:`p\mu(I(\dot\gamma))/\dot\gamma`;
    * ``papanastasiou``: yield part :math:`p\mu_s(1 - e^{-\dot\gamma/\delta})/\dot\gamma` + rate part;
    * ``capped``: :math:`\min(p\mu_s/\dot\gamma, p\mu_s/\delta)` as a smooth 4-norm
      minimum (a hard min stalls Newton) + rate part;
    * ``barker_gray``: :func:`barker_gray_mu` with the Bercovier-Engelman floor.
    """
    if kind not in REGULARISATIONS:
        raise ValueError(f"regularisation = {kind!r}: allowed {', '.join(REGULARISATIONS)}")

    def mu_at(rate):
        I = inertial_number(rate, d, p, rho_s)
        return barker_gray_mu(I, params) if kind == "barker_gray" else mu_of_I(I, params)

    gd = gammadot
    if kind in ("bercovier_engelman", "barker_gray"):
        return p * mu_at(gd) / gd
    mu_s = params["mu_s"]
    rate_part = p * (mu_at(gd) - mu_s) / gd                  # smooth, finite at rest
    if kind == "papanastasiou":
        return p * mu_s * (1.0 - exp(-gd / delta)) / gd + rate_part
    raw, cap = p * mu_s / gammadot_cap, p * mu_s / delta
    return (raw**-4 + cap**-4) ** -0.25 + rate_part
