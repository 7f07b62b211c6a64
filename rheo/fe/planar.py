r"""In-plane coupled annulus (x-y plane strain): velocity (u_x, u_y), pressure
and log-fluidity on a gmsh (eccentric) annulus.

Taylor-Hood P2/P1 plus P2 :math:`\ell = \ln(g/g_*)` (:mod:`rheo.fe.mixed` with
:math:`D = \mathrm{sym}\nabla u`, weight 1, no body force).  The inner cylinder
(axis at (e, 0)) turns at :math:`\Omega = U/r_{in}` about its own axis,
:math:`u = \Omega\, e_z\times(x - c)`; the outer wall is at rest; both walls
have zero fluidity flux.  Every boundary is a velocity condition, so the
pressure level is set by the scene's confining pressure: its mean over the
gap is p, imposed through the pseudo-compressible continuity residual of
:mod:`rheo.fe.mixed` (exact mean, divergence perturbed by ~1e-6 (p - p_mean)/p).

What needs it: an eccentric inner cylinder (``[geometry] eccentricity``),
which the 1D solver cannot do.  For a concentric annulus the flow is the 1D
radial solution (zero-flux walls, imposed U) to discretisation error
(tests/test_planar.py).  The scene solver is :class:`rheo.solvers.planar.PlanarSolver`.
"""
from __future__ import annotations

import numpy as np

from ..core.errors import SolverError
from .backend import MPI, ufl
from .mixed import Kinematics, StokesFluidity


class Planar(Kinematics):
    """In-plane (x, y) kinematics: D = sym grad u, weight 1."""

    names = ("v_x", "v_y")

    def strain(self, u, x):
        """D = sym grad u."""
        return ufl.sym(ufl.grad(u))

    def div(self, u, x):
        """div u."""
        return ufl.div(u)

    def convective(self, u, x):
        """(grad u) u."""
        return ufl.grad(u) * u


class PlanarProblem(StokesFluidity):
    """Compiled in-plane problem on a TaggedMesh from :func:`meshes.eccentric_annulus`.

    Parameters
    ----------
    r_in, r_out, offset : geometry (m) the mesh was built with
    U : inner-wall speed (m/s)
    p : confining (mean) pressure (Pa)
    others : as for :class:`rheo.fe.mixed.StokesFluidity`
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
        self.driver.reset()
        comm = self.W.mesh.comm
        if not comm.allreduce(bool(np.any(self.w.x.array)), op=MPI.LOR):
            gap = self.r_out - self.r_in
            self.set_gap_profile(lambda s: self.U * (1 - s) ** 4,
                                 lambda s: np.maximum(4 * self.U * (1 - s) ** 3, 1e-3 * self.U) / (0.3 * gap))
        start = self.w.x.array.copy()
        ok, hist = self.driver.step("steady Newton")
        if verbose:
            print(f"  planar Newton: {'converged' if ok else 'failed'} in {len(hist) - 1} its")
        if ok:
            return self.driver.checked(hist)
        self.w.x.array[:] = start
        if self.model != "cooperative":
            raise SolverError(f"planar solve ({self.model}) did not converge", hist)
        return self.driver.globalise("planar annulus solve", inv_dtau0, max_steps, verbose)
