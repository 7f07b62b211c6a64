"""Input validation: every failure is a ValueError naming the argument."""
from __future__ import annotations

import math
import numbers


def fail(name: str, value, allowed: str):
    raise ValueError(f"{name}={value!r} is not allowed: {allowed}")


def length(name: str, value, *, minimum: float = 0.0, strict: bool = True) -> float:
    """``value`` as a finite float (m) that is > (or >=) ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) \
            or not math.isfinite(value):
        fail(name, value, "must be a finite real number in metres")
    value = float(value)
    if value < minimum or (strict and value == minimum):
        fail(name, value, f"must be {'>' if strict else '>='} {minimum!r} m")
    return value


def radii(r_in, r_out, *, axis_ok: bool = False) -> tuple[float, float]:
    """Check ``0 < r_in < r_out`` (``0 <= r_in`` if ``axis_ok``)."""
    r_in = length("r_in", r_in, strict=not axis_ok)
    r_out = length("r_out", r_out)
    if r_out <= r_in:
        fail("r_out", r_out, f"must be > r_in={r_in!r} m")
    return r_in, r_out


def sizes(h, h_wall, *, limit: float, limit_name: str) -> tuple[float, float | None]:
    """Check ``0 < h <= limit`` and ``0 < h_wall <= h`` (``h_wall`` optional)."""
    h = length("h", h)
    if h > limit:
        fail("h", h, f"must be <= {limit_name}={limit!r} m")
    if h_wall is not None:
        h_wall = length("h_wall", h_wall)
        if h_wall > h:
            fail("h_wall", h_wall, f"must be <= h={h!r} m (grading refines)")
    return h, h_wall
