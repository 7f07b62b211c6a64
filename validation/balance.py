r"""Coarse-grained stresses held against the loads the walls measure.

A stress field is first checked by the momentum balance, with loads that do
not come from the coarse-graining:

* **Torque** (theta momentum, steady, axisymmetric, frictionless base and
  lid): the torque a cylinder of radius ``r`` carries over the slab height
  ``L`` equals the wall torque in that slab, ``2 pi r^2 L sigma_rt(r) = T``
  at every radius from the wall faces inwards.  ``T`` is summed from the
  same snapshots' contacts with the glued wall grains (:func:`wall_torques`),
  those with contact points inside the slab, and from the full bed scaled by
  ``L / H``.
* **Vertical load** (z momentum, no gravity): the grains above a plane at
  height ``z`` carry the lid force less what the rough walls hold up above
  ``z`` (a Janssen-type wall friction): ``<-sigma_zz>(z) = p_lid - F_w(z)/A``,
  with ``F_w(z)`` the upward force of the wall grains on the gap grains above
  ``z`` (:func:`vertical_balance`), averaged over the slab.
* **Wall stress ratio**: ``mu_i = |T| / (2 pi r_in^2 H p_lid)`` (:func:`wall_mu`),
  against the coarse-grained ``|sigma_rt| / p`` extrapolated to the wall.
"""
from __future__ import annotations

import math

import numpy as np

from dem.cell import GAP, WALL


def _wall_split(snap, wall_type=WALL):
    """Ids of the inner and outer wall grains and their radii (split at the mid radius)."""
    w = snap.types == wall_type
    r = np.hypot(snap.x[w, 0], snap.x[w, 1])
    mid = 0.5 * (r.min() + r.max())
    ids = snap.ids[w]
    return ids[r < mid], ids[r >= mid], float(np.mean(snap.radius[w]))


def _wall_contacts(snap, ids, r_wall):
    """Contact points (n, 3) and forces on the wall grains (n, 3) of the
    contacts between the grains ``ids`` and the others."""
    c = snap.contacts
    on1, on2 = np.isin(c.id1, ids), np.isin(c.id2, ids)
    one = on1 ^ on2
    w1 = on1[one][:, None]
    pw = np.where(w1, c.x1[one], c.x2[one])           # wall grain centre
    po = np.where(w1, c.x2[one], c.x1[one])
    fw = np.where(w1, c.f[one], -c.f[one])            # force on the wall grain (f is on grain 1)
    n = po - pw
    n /= np.linalg.norm(n, axis=1)[:, None]
    return pw + r_wall * n, fw


def wall_torques(snap, z_range=None) -> dict:
    """Torques (N m) about +z on the inner and outer walls from one snapshot's
    contacts: over the whole bed and from the contacts whose contact points
    lie in ``z_range`` (the slab of a profile)."""
    inner, outer, r_wall = _wall_split(snap)
    out = {}
    for name, ids in (("in", inner), ("out", outer)):
        cpt, fw = _wall_contacts(snap, ids, r_wall)
        tz = cpt[:, 0] * fw[:, 1] - cpt[:, 1] * fw[:, 0]
        out[f"T_{name}"] = float(tz.sum())
        if z_range is not None:
            sel = (cpt[:, 2] >= z_range[0]) & (cpt[:, 2] < z_range[1])
            out[f"T_{name}_slab"] = float(tz[sel].sum())
    return out


def bed_height(snap) -> float:
    """Top of the highest gap grain (m): the lid height within an overlap."""
    g = snap.types == GAP
    return float((snap.x[g, 2] + snap.radius[g]).max())


def vertical_balance(snap, z_range, n_planes=21) -> float:
    """Mean over planes in ``z_range`` of the upward force (N) the wall
    grains exert on the gap grains above each plane, ``F_w(z)``."""
    inner, outer, r_wall = _wall_split(snap)
    cpt, fw = _wall_contacts(snap, np.concatenate([inner, outer]), r_wall)
    f_up = -fw[:, 2]                                  # on the gap grains
    planes = np.linspace(z_range[0], z_range[1], n_planes)
    return float(np.mean([f_up[cpt[:, 2] > z].sum() for z in planes]))


def torque_ratio(prof, torque, L) -> np.ndarray:
    """``2 pi r^2 L sigma_tr / |T|`` per bin, with ``sigma_tr`` (force theta
    across a surface of normal r) the unsymmetrised contact-plus-kinetic
    stress of the profile."""
    s_tr = prof["sigma_rt"] - prof["sigma_c_antisym"] if "sigma_c_antisym" in prof.fields \
        else prof["sigma_rt"]
    return 2.0 * math.pi * prof.r ** 2 * L * np.abs(s_tr) / abs(torque)


def wall_mu(torque, r_in, height, p) -> float:
    """Stress ratio at the inner wall from the momentum balance (-)."""
    return abs(torque) / (2.0 * math.pi * r_in ** 2 * height * p)


def lid_pressure(history, t0, area) -> tuple[float, float]:
    """Mean lid pressure (Pa) over shear times >= ``t0`` (s), and its standard
    error from 10 blocks, from the history table (``t_shear``, ``plate_force``, N)."""
    t, f = np.asarray(history["t_shear"]), np.asarray(history["plate_force"])
    sel = t >= t0
    blocks = np.array_split(f[sel], 10)
    means = np.array([b.mean() for b in blocks if len(b)])
    return float(abs(f[sel].mean()) / area), float(means.std(ddof=1) / math.sqrt(len(means)) / area)


__all__ = ["wall_torques", "bed_height", "vertical_balance", "torque_ratio", "wall_mu",
           "lid_pressure"]
