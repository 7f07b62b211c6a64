"""Checkers of TOML-decoded tables: each names the table, the key, the value
and what is allowed, and raises :class:`rheo.core.errors.SceneError`.

Used by :mod:`rheo.core.scene` and by the DEM configuration (``dem.config``).
"""
from __future__ import annotations

import math
from typing import Any

from .errors import SceneError


def number(table: dict, where: str, key: str, *, default: Any = ..., lo=None,
            hi=None, lo_open=True, hi_open=True, integer=False):
    """``table[key]`` as a finite number (int if ``integer``) in the range (lo, hi)
    (closed ends with ``lo_open``/``hi_open`` False); ``default`` if absent, else required."""
    if key not in table:
        if default is ...:
            raise SceneError(f"[{where}] {key}: missing (required)")
        return default
    value = table[key]
    kinds = (int,) if integer else (int, float)
    if isinstance(value, bool) or not isinstance(value, kinds):
        allowed = "an integer" if integer else "a number"
        raise SceneError(f"[{where}] {key} = {value!r}: wrong type "
                         f"{type(value).__name__}, allowed: {allowed}")
    if not math.isfinite(value):
        raise SceneError(f"[{where}] {key} = {value!r}: must be finite")
    bad_lo = lo is not None and (value <= lo if lo_open else value < lo)
    bad_hi = hi is not None and (value >= hi if hi_open else value > hi)
    if bad_lo or bad_hi:
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        rng = f"{left}{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}{right}"
        raise SceneError(f"[{where}] {key} = {value!r}: out of range, allowed: {rng}")
    return value


def choice(table: dict, where: str, key: str, choices, default: Any = ...):
    """``table[key]``, one of ``choices``; ``default`` if absent, else required."""
    if key not in table:
        if default is ...:
            raise SceneError(f"[{where}] {key}: missing (required), allowed: {', '.join(choices)}")
        return default
    value = table[key]
    if value not in choices:
        raise SceneError(f"[{where}] {key} = {value!r}: allowed: {', '.join(choices)}")
    return value


def boolean(table: dict, where: str, key: str, default: bool) -> bool:
    """``table[key]`` as true/false; ``default`` if absent."""
    if key not in table:
        return default
    value = table[key]
    if not isinstance(value, bool):
        raise SceneError(f"[{where}] {key} = {value!r}: wrong type {type(value).__name__}, "
                         "allowed: true or false")
    return value


def no_unknown(table: dict, where: str, allowed) -> None:
    """Raise on a key of ``table`` not in ``allowed``."""
    for key in table:
        if key not in allowed:
            raise SceneError(f"[{where}] {key}: unknown key, allowed: {', '.join(sorted(allowed))}")


def table(data: dict, name: str, required=True) -> dict:
    """``data[name]`` as a table; {} if absent and not ``required``."""
    if name not in data:
        if required:
            raise SceneError(f"[{name}]: missing table (required)")
        return {}
    if not isinstance(data[name], dict):
        raise SceneError(f"[{name}]: must be a table, got {type(data[name]).__name__}")
    return data[name]
