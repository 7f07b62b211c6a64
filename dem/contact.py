"""Linear spring-dashpot (Hooke) contact: masses, collision time, damping.

For a contact of effective mass ``m_eff`` (kg) with normal stiffness ``kn``
(N/m) and an absolute normal dashpot ``gamma_n`` (kg/s), the normal force is
``F_n = kn * delta - gamma_n * v_n`` (LIGGGHTS ``hooke/stiffness`` with
``absolute_damping on``: gamma_n is *not* scaled by the mass).  The overlap
then obeys a damped oscillator whose coefficient of restitution is

    e = exp(-pi * zeta / sqrt(1 - zeta**2)),   zeta = gamma_n / (2 sqrt(m_eff kn)).

Effective masses: two free grains of mass ``m`` have ``m_eff = m/2``; a grain
against a wall (a primitive, the plate, or a glued wall grain, which does not
yield) has ``m_eff = m``.
"""
from __future__ import annotations

import math

import numpy as np


def grain_mass(d, rho_s):
    """Mass (kg) of a sphere of diameter ``d`` (m) and density ``rho_s`` (kg/m^3)."""
    return rho_s * math.pi / 6.0 * np.asarray(d, dtype=float) ** 3


def effective_mass(m1, m2=None):
    """Reduced mass (kg) ``m1 m2 / (m1 + m2)``; ``m2=None`` means a wall (``m_eff = m1``)."""
    if m2 is None:
        return m1
    return m1 * m2 / (m1 + m2)


def collision_time(m_eff, kn):
    """Duration (s) of an undamped Hooke contact, ``t_c = pi sqrt(m_eff / kn)``."""
    return math.pi * math.sqrt(m_eff / kn)


def damping_ratio(e):
    """Damping ratio ``zeta`` (-) that gives restitution ``e`` in (0, 1]."""
    if not 0.0 < e <= 1.0:
        raise ValueError(f"e={e!r} is not allowed: restitution must be in (0, 1]")
    if e == 1.0:
        return 0.0
    le = math.log(e)
    return -le / math.sqrt(math.pi ** 2 + le ** 2)


def damping_from_restitution(e, m_eff, kn):
    """Absolute normal damping ``gamma_n`` (kg/s) giving restitution ``e``.

    Parameters
    ----------
    e : float
        Normal coefficient of restitution, in (0, 1].
    m_eff : float
        Effective mass of the contact (kg).
    kn : float
        Normal spring stiffness (N/m).
    """
    return 2.0 * damping_ratio(e) * math.sqrt(m_eff * kn)


def restitution_from_damping(gamma_n, m_eff, kn):
    """Restitution (-) of a contact with absolute damping ``gamma_n`` (kg/s).

    Over-damped contacts (``zeta >= 1``) do not bounce: 0 is returned.
    """
    zeta = gamma_n / (2.0 * math.sqrt(m_eff * kn))
    if zeta >= 1.0:
        return 0.0
    return math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta ** 2))
