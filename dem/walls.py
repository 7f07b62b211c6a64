"""Forces on the rough walls from the wall grains: torque and wall shear stress.

The walls are rigid bodies made of glued grains (type 2).  The torque about the
cell axis (+z) that the gap grains exert on a wall is the sum over their
contacts with its grains of ``(c x F)_z``, where ``F`` (N) is the contact force
on the wall grain and ``c`` its contact point, ``r_w`` from the wall grain's
centre towards the gap grain.  This equals what the thermo output
``torque_in`` sums per wall grain (``x f_y - y f_x + tq_z``).

For a wall of radius ``r`` (its face, m) in contact with a bed of height ``h``
(m), the mean shear stress the wall exerts on the grains, in the direction of
its motion, is ``tau_w = -T / (2 pi r^2 h)`` (Pa) with ``T`` the torque on the
wall (N m): a driving inner wall turning about +z feels ``T < 0``, so
``tau_w > 0``, and ``tau_w / p`` is the stress ratio ``mu_i`` at the wall.
"""
from __future__ import annotations

import math

import numpy as np

from .cell import WALL


def wall_ids(snapshot: dict) -> tuple[np.ndarray, np.ndarray]:
    """Ids of the inner and outer wall grains of a snapshot (``dump custom`` with
    ``id type x y``): type-2 grains split at the mid radius of the two rings."""
    w = snapshot["type"] == WALL
    if not w.any():
        raise ValueError("the snapshot has no wall grains (type 2)")
    r = np.hypot(snapshot["x"][w], snapshot["y"][w])
    mid = 0.5 * (r.min() + r.max())
    ids = snapshot["id"][w]
    return ids[r < mid], ids[r >= mid]


def wall_torque(contacts: dict, ids, r_wall: float, center=(0.0, 0.0)) -> float:
    """Torque (N m) about the axis through ``center`` along +z exerted by the
    other grains on the wall grains ``ids``.

    Parameters
    ----------
    contacts : dict
        One contact snapshot from :func:`dem.readers.read_contacts` (columns
        x1 y1 z1 x2 y2 z2 id1 id2 fx fy fz; force on grain 1, N).
    ids : array_like of int
        Ids of the wall's grains, e.g. from :func:`wall_ids`.
    r_wall : float
        Radius (m) of the wall grains.
    center : (float, float)
        Axis position (m).
    """
    ids = np.asarray(ids)
    on1 = np.isin(contacts["id1"], ids)
    on2 = np.isin(contacts["id2"], ids)
    one = on1 ^ on2                                    # wall-wall pairs are excluded anyway
    p1 = np.stack([contacts["x1"], contacts["y1"], contacts["z1"]], axis=1)[one]
    p2 = np.stack([contacts["x2"], contacts["y2"], contacts["z2"]], axis=1)[one]
    f = np.stack([contacts["fx"], contacts["fy"], contacts["fz"]], axis=1)[one]
    w1 = on1[one]
    pw = np.where(w1[:, None], p1, p2)                 # wall grain centre
    po = np.where(w1[:, None], p2, p1)                 # the other grain
    fw = np.where(w1[:, None], f, -f)                  # force on the wall grain
    n = po - pw
    n /= np.linalg.norm(n, axis=1)[:, None]
    c = pw + r_wall * n
    cx, cy = c[:, 0] - center[0], c[:, 1] - center[1]
    return float(np.sum(cx * fw[:, 1] - cy * fw[:, 0]))


def wall_shear_stress(torque, r: float, height) -> np.ndarray | float:
    """Mean shear stress (Pa) a wall of face radius ``r`` (m) exerts on a bed of
    height ``height`` (m) along its motion, from the torque on it (N m):
    ``tau_w = -torque / (2 pi r^2 height)``."""
    out = -np.asarray(torque, dtype=float) / (2.0 * math.pi * r ** 2 * np.asarray(height))
    return float(out) if out.ndim == 0 else out


def stress_ratio(torque, r: float, height, p: float):
    """Stress ratio ``mu = tau_w / p`` at a wall (see :func:`wall_shear_stress`)."""
    return wall_shear_stress(torque, r, height) / p
