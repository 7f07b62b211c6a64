"""Mirror images for walls on one axis (eq. 7.37, r' = 2 R_wall - r).

Kernel reflection at a wall ``a`` replaces ``W(x - x_p)`` by
``W(x - x_p) + W(2a - x - x_p)``.  With two walls ``a < b`` the reflections
generate all the maps ``x -> s x + t`` with ``s = +1, t = 2 k L`` and
``s = -1, t = 2a + 2 k L`` (``L = b - a``); their images of ``[a, b]`` tile the
line, so every node's kernel integrates to exactly 1 over the domain (mass
conservation) even when the gap is narrower than two cutoffs.  Only the maps
whose image of the domain comes within ``reach`` of it matter.

The field at ``x`` is the sum over maps ``T`` of the direct (un-mirrored)
field evaluated at ``T(x)``; a derivative picks up the factor ``s``.
"""
from __future__ import annotations

import math


def transforms(a, b, reach):
    """Maps ``(s, t)``: ``x -> s x + t`` needed for walls ``a``, ``b`` (m or None).

    Parameters
    ----------
    a, b : float or None
        Lower and upper wall positions (m); ``None``: no wall on that side.
    reach : float
        Largest distance (m) from the domain at which a node can still see
        a probe (the cutoff plus how far nodes lie outside the domain).
    """
    out = [(1.0, 0.0)]
    if a is None and b is None:
        return out
    if a is None:
        return out + [(-1.0, 2.0 * b)]
    if b is None:
        return out + [(-1.0, 2.0 * a)]
    if not b > a:
        raise ValueError(f"walls must satisfy lower < upper, got {a!r}, {b!r}")
    L = b - a
    kmax = int(math.ceil(reach / (2.0 * L))) + 2
    for k in range(-kmax, kmax + 1):
        for s, t in ((1.0, 2.0 * k * L), (-1.0, 2.0 * a + 2.0 * k * L)):
            if s == 1.0 and k == 0:
                continue
            lo, hi = sorted((s * a + t, s * b + t))
            gap = max(lo - b, a - hi, 0.0)
            if gap < reach:
                out.append((s, t))
    return out
