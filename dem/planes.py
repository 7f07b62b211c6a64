r"""Contacts with the flat frictionless base and lid, rebuilt from the overlaps.

The base (a ``wall/gran`` primitive at z = 0) and the lid (a servo-driven
mesh) are not in the pair-contact dumps, yet over the full bed their
contacts carry the vertical load into ``sigma_zz``: without them the
coarse-grained ``sigma_zz`` of a 6 d deep cell is about 15 % low.  Both
walls are flat and frictionless, so each contact force is normal and set by
the overlap alone (LIGGGHTS ``hooke/stiffness``):

    F = n (kn delta - gamma_n delta_dot),   delta = R - |z - z_wall|,

with ``n`` the wall normal.  The damping term has zero mean in a steady
state and is left out (the dumps do not hold the lid's speed).  The branch
runs from the grain centre to the contact point ``(x, y, z_wall)``, so these
contacts add to ``sigma_zz`` only.

The base sits at z = 0 exactly.  The lid height is known from the thermo
output only every few hundred steps, and a height error of 1e-8 m changes the
lid force by 10-20 %, so :func:`lid_height` takes the height at which the
overlaps carry the lid force recorded at that step (interpolated).
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from .cell import GAP


def plane_contacts(snap, z_wall: float, normal: float, kn: float, grain_type: int = GAP):
    """Contacts (:class:`dem.cg.data.Contacts`, wall rows) of the grains of
    ``grain_type`` touching the plane ``z = z_wall`` whose normal into the
    bed is ``normal`` (+1 the base, -1 the lid); ``kn`` in N/m."""
    from dem.cg.data import Contacts
    g = np.flatnonzero(snap.types == grain_type) if snap.types is not None else np.arange(snap.n)
    gap = normal * (snap.x[g, 2] - z_wall)
    delta = snap.radius[g] - gap
    touch = delta > 0
    i = g[touch]
    f = np.zeros((len(i), 3))
    f[:, 2] = normal * kn * delta[touch]
    x2 = snap.x[i].copy()
    x2[:, 2] = z_wall
    ids = snap.ids[i] if snap.ids is not None else None
    return Contacts(snap.x[i], x2, f, ids, None if ids is None else np.zeros(len(i), np.int64),
                    np.ones(len(i), bool))


def lid_height(snap, force: float, kn: float, grain_type: int = GAP) -> float:
    """Lid height (m) at which the overlaps of the top grains carry ``force`` (N)."""
    g = snap.types == grain_type if snap.types is not None else np.ones(snap.n, bool)
    top = snap.x[g, 2] + snap.radius[g]

    def excess(z):
        return kn * np.clip(top - z, 0.0, None).sum() - force

    hi = float(top.max())
    lo = hi - float(snap.radius[g].max())
    if excess(lo) < 0:
        raise ValueError(f"a lid force of {force:g} N needs overlaps beyond a grain radius: "
                         "is kn right?")
    return brentq(excess, lo, hi, xtol=1e-13)


def with_base_and_lid(snap, kn: float, lid_force: float | None, z_base: float = 0.0):
    """``snap`` with its base contacts and, when ``lid_force`` (N) is given, its
    lid contacts added (see the module doc)."""
    import dataclasses

    from dem.cg.data import Contacts
    parts = [snap.contacts, plane_contacts(snap, z_base, +1.0, kn)]
    if lid_force is not None:
        parts.append(plane_contacts(snap, lid_height(snap, lid_force, kn), -1.0, kn))
    return dataclasses.replace(snap, contacts=Contacts.concat([p for p in parts if p is not None]))


def lid_force_at(history, step) -> float:
    """Lid force (N) at ``step``, interpolated in the history (``step``,
    ``plate_force`` columns; the force of the grains on the lid along +z)."""
    return float(abs(np.interp(step, np.asarray(history["step"], float),
                               np.asarray(history["plate_force"], float))))


__all__ = ["plane_contacts", "lid_height", "with_base_and_lid", "lid_force_at"]
