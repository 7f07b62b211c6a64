"""The same prescribed-stress problems on a 2D gmsh annulus (r-theta plane).

Used when the geometry is not a perfect annulus or as a check of the 1D
radial solver: for an axisymmetric scene the two agree to discretisation
error.  The profile is the solution sampled along ``rays`` radii and
averaged over them.
"""
from __future__ import annotations

import numpy as np

import meshes

from .. import laws as law
from ..core.errors import SceneError
from ..core.profile import Profile
from ..core.scene import Scene
from ..fe import domain
from ..fe.fluidity import COOPERATIVE, GRADIENT, FluidityProblem
from .base import Result, solve_meta
from .imposed import mu_i_for_speed


class AnnulusSolver:
    """Compiled 2D solver for one scene (cooperative or gradient expansion)."""

    def __init__(self, scene: Scene, h: float | None = None, h_wall: float | None = None,
                 rays: int = 8, samples: int = 201):
        m = scene.model
        if m.name not in (COOPERATIVE, GRADIENT):
            raise SceneError(f"[model] name = {m.name!r}: the 2D annulus solver takes "
                             f"{COOPERATIVE} or {GRADIENT}; local and bocquet are algebraic in 1D")
        geo, mat = scene.geometry, scene.material
        h = h or scene.numerics.h or geo.gap / 20
        self.scene, self.rays, self.samples = scene, rays, samples
        self.tagged = meshes.annulus(geo.r_in, geo.r_out, h, h_wall)
        self.dom = domain.annulus(self.tagged)
        # the polygonal mesh's true walls are the scene's radii
        self.dom.r_in, self.dom.r_out = geo.r_in, geo.r_out
        self.fe = FluidityProblem(self.dom, m.name, dict(m.params), d=mat.d, rho_s=mat.rho_s,
                                  p=scene.loading.p, degree=scene.numerics.degree)
        self.h = h
        self._sliver = h**2 / geo.r_in          # > sagitta h^2/(8 r) of a wall chord

    def speed(self, mu_i: float) -> float:
        """Inner-wall speed (m/s) for a wall stress ratio mu_i."""
        self.fe.solve(mu_i)
        return self.fe.wall_speed()

    def solve(self, U: float | None = None, mu_i: float | None = None) -> Result:
        """Solve for U (m/s) or mu_i; the Result holds the ray-averaged radial profile."""
        sc, fe = self.scene, self.fe
        if (U is None) == (mu_i is None):
            raise ValueError("give exactly one of U or mu_i")
        if U is not None:
            mu_i = mu_i_for_speed(self.speed, U, float(fe.c["mu_s"].value), law.mu_max(sc.model.params))
        u = fe.solve(mu_i)
        geo, mat, p = sc.geometry, sc.material, sc.loading.p
        r = np.linspace(geo.r_in, geo.r_out, self.samples)
        r_c = law.yield_radius(geo.r_in, mu_i, float(fe.c["mu_s"].value))
        if geo.r_in < r_c < geo.r_out:            # keep the kink on the grid
            r = np.unique(np.append(r, r_c))

        def unknown_at(s):
            theta = 2 * np.pi * np.arange(self.rays) / self.rays
            pts = np.zeros((s.size * self.rays, 3))
            rr = np.repeat(s, self.rays)
            tt = np.tile(theta, s.size)
            pts[:, 0], pts[:, 1] = rr * np.cos(tt), rr * np.sin(tt)
            return domain.evaluate(u, pts, tol=self._sliver)[:, 0].reshape(s.size, self.rays).mean(axis=1)

        mu_of = lambda s: law.stress_ratio_couette(s, geo.r_in, mu_i)
        if sc.model.name == COOPERATIVE:
            gd = lambda s: mu_of(s) * unknown_at(s)
        else:
            gd = lambda s: law.shear_rate_from_I(unknown_at(s), mat.d, p, mat.rho_s)
        mu = mu_of(r)
        gammadot = gd(r)
        v, omega = law.couette_velocity(r, gd)
        fields = {"v": v, "omega": omega, "gammadot": gammadot, "mu": mu,
                  "I": law.inertial_number(gammadot, mat.d, p, mat.rho_s), "g": gammadot / mu,
                  "v_planar": law.planar_velocity(r, gd)}
        meta = solve_meta(sc, solver="2D annulus, prescribed Couette stress (rheo.solvers.annulus)",
                          U=float(v[0]), mu_i=mu_i,
                          numerics={"dimension": 2, "degree": sc.numerics.degree, "h": self.h,
                                    "rays": self.rays})
        return Result(Profile({"r": r}, fields, meta=meta), mesh=self.tagged.mesh, problem=fe)
