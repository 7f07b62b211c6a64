"""1D radial solves of a scene: prescribed Couette stress, any rheology.

``RadialSolver(scene).solve(U=...)`` (or ``mu_i=...``) returns a
:class:`rheo.profile.Profile` with r, v, omega, gammadot, mu, I, g, the
seed's planar-integrated velocity ``v_planar``, and T for Bocquet.

* cooperative, gradient_expansion: FE (dolfinx) on the radial interval,
  :mod:`rheo.fluidity`;
* local mu(I): algebraic, gammadot = mu g_loc(mu);
* bocquet: the two-region closed form, :mod:`rheo.bocquet`.

An imposed wall speed U is turned into mu_i by :mod:`rheo.imposed`.
"""
from __future__ import annotations

import numpy as np

from . import bocquet, constitutive as law, domain, kinematics
from .fluidity import COOPERATIVE, GRADIENT, FluidityProblem
from .imposed import mu_i_for_speed
from .profile import Profile
from .scene import Scene, SceneError


class RadialSolver:
    """Compiled 1D solver for one scene (reuse it for many U or mu_i)."""

    def __init__(self, scene: Scene):
        self.scene = scene
        geo, mat, m = scene.geometry, scene.material, scene.model
        self.r_in, self.r_out = geo.r_in, geo.r_out
        self.p, self.d, self.rho_s = scene.loading.p, mat.d, mat.rho_s
        self.params = dict(m.params)
        self.fe = None
        if m.name in (COOPERATIVE, GRADIENT):
            self.dom = domain.radial(geo.r_in, geo.r_out, scene.numerics.cells)
            self.fe = FluidityProblem(self.dom, m.name, self.params, d=mat.d, rho_s=mat.rho_s,
                                      p=self.p, degree=scene.numerics.degree)

    @property
    def model(self) -> str:
        return self.scene.model.name

    # ------------------------------------------------------------ stress
    def _mu_max(self):
        if self.params.get("mu_I") == "jop":
            return self.params["mu_s"] + self.params["dmu"]
        return None

    def _local_grid(self, mu_i):
        r = np.linspace(self.r_in, self.r_out, self.scene.numerics.cells + 1)
        r_c = law.yield_radius(self.r_in, mu_i, self.params["mu_s"])
        if self.r_in < r_c < self.r_out:
            r = np.unique(np.append(r, r_c))
        return r

    def _local_shear_rate(self, mu_i):
        def gammadot(r):
            mu = law.stress_ratio_couette(r, self.r_in, mu_i)
            return mu * law.g_local(mu, self.p, self.rho_s, self.d, self.params)
        return gammadot

    # ------------------------------------------------------------ speed
    def speed(self, mu_i: float) -> float:
        """Inner-wall speed v(r_in) (m/s) for a wall stress ratio mu_i."""
        if self.model == "bocquet":
            return self._bocquet(mu_i=mu_i)[0]["v"][0]
        if self.fe is not None:
            self.fe.solve(mu_i)
            return self.fe.wall_speed()
        r = self._local_grid(mu_i)
        return self.r_in * kinematics.angular_velocity(r, self._local_shear_rate(mu_i))[0]

    def mu_i_for(self, U: float) -> float:
        """Wall stress ratio that drives the inner wall at U (m/s)."""
        if self.model == "bocquet":
            mu_i = self._bocquet(U=U)[1]
            if mu_i is None:
                raise SceneError("[model] bocquet: mu_i needs the closure constants eta0, e_n, phi, T0")
            return mu_i
        return mu_i_for_speed(self.speed, U, self.params["mu_s"], self._mu_max())

    def _bocquet(self, U=None, mu_i=None):
        x_w = self.r_in + self.params["r_w"]
        r = np.unique(np.append(np.linspace(self.r_in, self.r_out, self.scene.numerics.cells + 1), x_w))
        fields, mu_i = bocquet.profile_fields(r, r_in=self.r_in, r_out=self.r_out, params=self.params,
                                              p=self.p, d=self.d, rho_s=self.rho_s, U=U, mu_i=mu_i)
        return fields, mu_i, r

    # ------------------------------------------------------------ solve
    def solve(self, U: float | None = None, mu_i: float | None = None) -> Profile:
        """Profile for an imposed wall speed U (m/s) or wall stress ratio mu_i."""
        if (U is None) == (mu_i is None):
            raise ValueError("give exactly one of U or mu_i")
        if self.model == "bocquet":
            fields, mu_i, r = self._bocquet(U=U, mu_i=mu_i)
        else:
            if U is not None:
                mu_i = self.mu_i_for(U)
            r, fields = self._fe_fields(mu_i) if self.fe is not None else self._local_fields(mu_i)
        meta = {
            "scene": self.scene.name, "model": self.model, "params": self.params,
            "mu_i": mu_i, "U": float(fields["v"][0]), "p": self.p, "d": self.d, "rho_s": self.rho_s,
            "r_in": self.r_in, "r_out": self.r_out,
            "numerics": {"dimension": 1, "degree": self.scene.numerics.degree,
                         "cells": self.scene.numerics.cells},
            "kinematics": "v = r omega, gammadot = -r domega/dr, omega(r_out) = 0; "
                          "v_planar = seed's planar integration (for comparison only)",
            "scene_toml": self.scene.source,
        }
        return Profile({"r": r}, fields, meta=meta)

    def _local_fields(self, mu_i):
        r = self._local_grid(mu_i)
        gd = self._local_shear_rate(mu_i)
        mu = law.stress_ratio_couette(r, self.r_in, mu_i)
        g = law.g_local(mu, self.p, self.rho_s, self.d, self.params)
        return r, self._kinematic_fields(r, gd, mu=mu, g=g)

    def _fe_fields(self, mu_i):
        u = self.fe.solve(mu_i)
        self.fe.warn_if_no_flow()
        x = self.fe.V.tabulate_dof_coordinates()[:, 0]
        order = np.argsort(x)
        r, values = x[order], u.x.array[order].copy()

        def unknown_at(s):
            pts = np.zeros((s.size, 3))
            pts[:, 0] = np.clip(s, self.r_in, self.r_out)
            return domain.evaluate(u, pts)[:, 0]

        mu = law.stress_ratio_couette(r, self.r_in, mu_i)
        if self.model == COOPERATIVE:
            def gd(s):
                return law.stress_ratio_couette(s, self.r_in, mu_i) * unknown_at(s)
            return r, self._kinematic_fields(r, gd, mu=mu, g=values)
        def gd(s):
            return law.shear_rate_from_I(unknown_at(s), self.d, self.p, self.rho_s)
        return r, self._kinematic_fields(r, gd, mu=mu, I=values)

    def _kinematic_fields(self, r, gammadot, *, mu, g=None, I=None):
        v, omega = kinematics.couette_velocity(r, gammadot)
        if g is not None:
            gd = mu * g
            I = law.inertial_number(gd, self.d, self.p, self.rho_s)
        else:
            gd = law.shear_rate_from_I(I, self.d, self.p, self.rho_s)
            g = gd / mu
        return {"v": v, "omega": omega, "gammadot": gd, "mu": mu, "I": I, "g": g,
                "v_planar": kinematics.planar_velocity(r, gammadot)}


def solve(scene: Scene, U: float | None = None, mu_i: float | None = None) -> Profile:
    """One-call 1D solve (compiles a :class:`RadialSolver` each time)."""
    return RadialSolver(scene).solve(U=U, mu_i=mu_i)
