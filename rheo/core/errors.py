"""The errors of the library, one module so that every layer raises the same types.

Each message names the value, where it came from and what is allowed; code
branches on the type (and its attributes), never on the message text.
"""
from __future__ import annotations


class SceneError(ValueError):
    """A scene value that is missing, of the wrong type or out of range."""


class SolverError(RuntimeError):
    """A solve that did not converge; ``history`` holds the residual norms."""

    def __init__(self, message: str, history=()):
        self.history = list(history)
        hist = ", ".join(f"{h:.3e}" for h in self.history) or "none recorded"
        super().__init__(f"{message}; residual history: [{hist}]")


class SpeedError(ValueError):
    """No mu_i gives the requested speed (saturation, or a jump in v(mu_i))."""


class ProfileError(ValueError):
    """Malformed or mismatched profile data."""
