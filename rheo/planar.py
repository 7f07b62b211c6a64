r"""In-plane coupled annulus (x-y plane strain): velocity (u_x, u_y), pressure
and log-fluidity on a gmsh (eccentric) annulus.

Taylor-Hood P2/P1 plus P2 :math:`\ell = \ln(g/g_*)` (:mod:`rheo.mixed` with
:math:`D = \mathrm{sym}\nabla u`, weight 1, no body force).  The inner cylinder
(axis at (e, 0)) turns at :math:`\Omega = U/r_{in}` about its own axis,
:math:`u = \Omega\, e_z\times(x - c)`; the outer wall is at rest; both walls
have zero fluidity flux.  Every boundary is a velocity condition, so the
pressure level is set by the scene's confining pressure: its mean over the
gap is p, imposed through the pseudo-compressible continuity residual of
:mod:`rheo.mixed` (exact mean, divergence perturbed by ~1e-6 (p - p_mean)/p).

What needs it: an eccentric inner cylinder (``[geometry] eccentricity``),
which the 1D solver cannot do.  For a concentric annulus the flow is the 1D
radial solution (zero-flux walls, imposed U) to discretisation error
(tests/test_planar.py).
"""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

import meshes

from . import constitutive as law
from ._dolfinx import ufl
from .mixed import Kinematics, StokesFluidity
from .profile import Profile
from .scene import Scene, SceneError


class Planar(Kinematics):
    names = ("v_x", "v_y")

    def strain(self, u, x):
        return ufl.sym(ufl.grad(u))

    def div(self, u, x):
        return ufl.div(u)

    def convective(self, u, x):
        return ufl.grad(u) * u


class PlanarProblem(StokesFluidity):
    """Compiled in-plane problem on a TaggedMesh from :func:`meshes.eccentric_annulus`.

    Parameters
    ----------
    r_in, r_out, offset : geometry (m) the mesh was built with
    U : inner-wall speed (m/s)
    p : confining (mean) pressure (Pa)
    others : as for :class:`rheo.mixed.StokesFluidity`
    """

    def __init__(self, tagged, model: str, params: dict, *, d: float, rho_s: float, p: float,
                 r_in: float, r_out: float, offset: float, U: float, degree: int = 2,
                 eps: float | None = None, regularisation: str = "bercovier_engelman"):
        self.r_in, self.r_out, self.offset, self.U = r_in, r_out, offset, U
        om = U / r_in
        walls = [("inner_wall", 0, lambda X: -om * X[1]), ("inner_wall", 1, lambda X: om * (X[0] - offset)),
                 ("outer_wall", 0, 0.0), ("outer_wall", 1, 0.0)]
        super().__init__(tagged, Planar(), model, params, d=d, rho_s=rho_s, p_ref=p, L=r_out - r_in,
                         U_ref=U, dirichlet=walls, mean_pressure=p, degree=degree, eps=eps,
                         regularisation=regularisation, prefix="rheo_planar")

    # ------------------------------------------------------------------ geometry
    def gap_coordinate(self, X):
        """s in [0, 1] across the gap (0 inner, 1 outer wall), angle about the
        inner axis, and the unit azimuthal vector about it."""
        dx, dy = X[0] - self.offset, X[1]
        rho = np.hypot(dx, dy)
        d_in = rho - self.r_in
        d_out = self.r_out - np.hypot(X[0], X[1])
        s = np.clip(d_in / np.maximum(d_in + d_out, 1e-300), 0.0, 1.0)
        t = np.vstack([-dy, dx]) / np.maximum(rho, 1e-300)
        return s, t

    def set_gap_profile(self, v_of_s, g_of_s):
        """Initial guess from profiles across the gap: v(s) (m/s) azimuthal
        about the inner axis, g(s) (1/s); p = the mean pressure."""
        def u(X):
            s, t = self.gap_coordinate(X)
            return t * v_of_s(s)
        ell = None
        if self.model == "cooperative":
            def ell(X):
                return np.log(np.maximum(g_of_s(self.gap_coordinate(X)[0]), 1e-12 * self.g_star) / self.g_star)
        self.set_state(u=u, p=lambda X: np.full(X.shape[1], self.mean_pressure), ell=ell)

    def solve(self, verbose: bool = False, inv_dtau0: float = 100.0, max_steps: int = 100):
        """Newton from the current state (or, from rest, from a guess
        v = U (1 - s)^4, g = v_s/(0.3 gap)); pseudo-time continuation if
        Newton fails; SolverError with the residual history."""
        self.history = []
        comm = self.W.mesh.comm
        from ._dolfinx import MPI
        if not comm.allreduce(bool(np.any(self.w.x.array)), op=MPI.LOR):
            gap = self.r_out - self.r_in
            self.set_gap_profile(lambda s: self.U * (1 - s) ** 4,
                                 lambda s: np.maximum(4 * self.U * (1 - s) ** 3, 1e-3 * self.U) / (0.3 * gap))
        start = self.w.x.array.copy()
        ok, hist = self._newton("steady Newton")
        if verbose:
            print(f"  planar Newton: {'converged' if ok else 'failed'} in {len(hist) - 1} its")
        if ok:
            return self._checked(hist)
        self.w.x.array[:] = start
        if self.model != "cooperative":
            from .fluidity import SolverError
            raise SolverError(f"planar solve ({self.model}) did not converge", hist)
        return self._globalise("planar annulus solve", inv_dtau0, max_steps, verbose)


class PlanarSolver:
    """Scene -> eccentric annulus mesh -> planar coupled solve -> profiles.

    Outputs (:meth:`solve`): ``rays`` (Profile along radial lines from the
    inner axis at angles 0, 90, 180 degrees; 0 is the narrowest gap), ``mid``
    (the ray at 0), ``azimuthal`` (mid-gap values against the angle about the
    inner axis) and ``fields``.  The 1D radial solution of the concentric
    cell (zero-flux walls, same U) is the initial guess.
    """

    ANGLES = (0.0, 90.0, 180.0)

    def __init__(self, scene: Scene):
        m = scene.model
        if m.name not in ("cooperative", "local"):
            raise SceneError(f"[model] name = {m.name!r}: the planar coupled solver takes cooperative or local")
        if scene.loading.U is None:
            raise SceneError("[loading] mu_i: the planar solver imposes the wall speed; give U")
        geo, num = scene.geometry, scene.numerics
        self.scene = scene
        self.offset = float(getattr(geo, "eccentricity", 0.0) or 0.0)
        narrow = geo.gap - self.offset
        self.h = min(num.h or geo.gap / 20, narrow / 2)
        h_wall = None if num.h_wall is None else min(num.h_wall, self.h)
        self.tagged = meshes.eccentric_annulus(geo.r_in, geo.r_out, self.offset, self.h, h_wall)
        self.problems = {}

    def problem(self, U: float) -> PlanarProblem:
        sc = self.scene
        if U not in self.problems:
            params = dict(sc.model.params)
            params["fluidity_bc"] = "zero_flux"
            self.problems[U] = PlanarProblem(
                self.tagged, sc.model.name, params, d=sc.material.d, rho_s=sc.material.rho_s,
                p=sc.loading.p, r_in=sc.geometry.r_in, r_out=sc.geometry.r_out, offset=self.offset,
                U=U, degree=sc.numerics.degree, eps=sc.numerics.eps,
                regularisation=sc.numerics.regularisation)
        return self.problems[U]

    def radial_start(self, prob: PlanarProblem, U: float):
        """Initial guess from the 1D radial solution of the concentric cell."""
        from .radial import RadialSolver
        sc = self.scene
        params = {k: v for k, v in sc.model.params.items()}
        if sc.model.name == "cooperative":
            params["fluidity_bc"] = "zero_flux"
        sc1 = replace(sc, model=replace(sc.model, params=params),
                      geometry=replace(sc.geometry, eccentricity=0.0),
                      numerics=replace(sc.numerics, solver="radial"))
        ref = RadialSolver(sc1).solve(U=U)
        s_ref = (ref.r - ref.r[0]) / (ref.r[-1] - ref.r[0])
        g = ref["g"] if "g" in ref.fields else ref["gammadot"] / ref["mu"]
        prob.set_gap_profile(lambda s: np.interp(s, s_ref, ref["v"]),
                             lambda s: np.interp(s, s_ref, np.maximum(g, 1e-12)))
        return ref

    def solve(self, U: float, verbose: bool = False) -> dict:
        prob = self.problem(U)
        prob.w.x.array[:] = 0.0
        self.radial_start(prob, U)
        prob.solve(verbose=verbose)
        fields = prob.fields()
        geo = self.scene.geometry
        rays = {}
        for ang in self.ANGLES:
            rays[ang] = self._ray(prob, fields, np.deg2rad(ang), U)
        out = {"rays": rays, "mid": rays[0.0], "problem": prob, "fields": fields}
        out["azimuthal"] = self._azimuthal(prob, fields, U)
        out["mid"].meta["mu_i"] = float(out["mid"]["mu"][0])
        out["mid"].meta["eccentricity"] = self.offset
        del geo
        return out

    # ------------------------------------------------------------------ sampling
    def _rho_max(self, theta):
        e, R = self.offset, self.scene.geometry.r_out
        return -e * np.cos(theta) + np.sqrt(R**2 - (e * np.sin(theta)) ** 2)

    def _inset(self):
        """Distance inside the curved walls beyond the polygonal chords' sagitta."""
        return self.h**2 / (4 * self.scene.geometry.r_in)

    def _sample(self, prob, fields, pts2):
        from .axisymmetric import _sample
        vals = _sample(fields, pts2)
        dx, dy = pts2[:, 0] - self.offset, pts2[:, 1]
        rho = np.hypot(dx, dy)
        vx, vy = vals.pop("v_x"), vals.pop("v_y")
        vals["v"] = (-dy * vx + dx * vy) / rho                    # azimuthal about the inner axis
        vals["v_r"] = (dx * vx + dy * vy) / rho
        sc = self.scene
        vals["I"] = law.inertial_number(vals["gammadot"], sc.material.d, np.maximum(vals["p"], 1e-300),
                                        sc.material.rho_s)
        return rho, vals

    def _ray(self, prob, fields, theta, U, n=121):
        r_in = self.scene.geometry.r_in
        inset = self._inset()
        rho = np.linspace(r_in + inset, self._rho_max(theta) - inset, n)
        pts = np.column_stack([self.offset + rho * np.cos(theta), rho * np.sin(theta)])
        rho, vals = self._sample(prob, fields, pts)
        vals["omega"] = vals["v"] / rho
        meta = self._meta(U, prob, f"ray from the inner axis at {np.rad2deg(theta):g} deg "
                                  f"(first point {inset:.2e} m inside the wall)")
        meta["theta_deg"] = float(np.rad2deg(theta))
        return Profile({"r": rho}, vals, meta=meta)

    def _azimuthal(self, prob, fields, U, n=72):
        theta = np.linspace(0, 2 * np.pi, n, endpoint=False)
        rho = 0.5 * (self.scene.geometry.r_in + self._rho_max(theta))
        pts = np.column_stack([self.offset + rho * np.cos(theta), rho * np.sin(theta)])
        _, vals = self._sample(prob, fields, pts)
        vals["r"] = rho
        return Profile({"theta": theta}, vals, units={"theta": "rad"},
                       meta=self._meta(U, prob, "mid-gap points against the angle about the inner axis"))

    def _meta(self, U, prob, what):
        sc = self.scene
        return {"scene": sc.name, "model": sc.model.name, "params": sc.model.params, "U": U,
                "p": sc.loading.p, "eccentricity": self.offset, "sample": what,
                "solver": "planar coupled annulus (rheo.planar), Taylor-Hood P2/P1 + P2 log-fluidity",
                "numerics": {"dimension": 2, "degree": sc.numerics.degree, "h": self.h,
                             "dofs": prob.W.dofmap.index_map.size_global * prob.W.dofmap.index_map_bs},
                "newton": [(label, len(h) - 1) for label, h in prob.history],
                "scene_toml": sc.source}

    def write_fields(self, fields: dict, path: str | Path) -> Path:
        """XDMF file of the fields (P1 interpolants) for ParaView."""
        from .axisymmetric import AxisymmetricSolver
        return AxisymmetricSolver.write_fields(self, fields, path)
