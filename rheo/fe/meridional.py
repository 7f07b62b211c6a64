r"""Full axisymmetric r-z formulation: swirl plus meridional flow, pressure
from the solve.

Unknowns :math:`(u_r, u_z, u_\theta)` (P2), p (P1) and, for the nonlocal model,
:math:`\ell = \ln(g/g_*)` (P2) on the r-z half-section (x = r, y = z), with the
axisymmetric strain rate

.. math::
    D_{rr} = \partial_r u_r,\ D_{\theta\theta} = u_r/r,\ D_{zz} = \partial_z u_z,\
    D_{rz} = (\partial_z u_r + \partial_r u_z)/2,\
    D_{r\theta} = \tfrac{r}{2}\partial_r(u_\theta/r),\ D_{\theta z} = \tfrac12\partial_z u_\theta,

weak form on :math:`r\,dr\,dz` (:mod:`rheo.fe.mixed`), incompressibility
:math:`r^{-1}\partial_r(r u_r) + \partial_z u_z = 0`, body force
:math:`-\rho_s\phi g\,e_z`.  Top: the scene's load (normal traction
:math:`-p_{top} n`, a lid) or a free surface (zero traction).  Walls listed in
:class:`rheo.fe.conditions.Walls` are no-slip in (u_r, u_z) with the given swirl; the
axis has :math:`u_r = u_\theta = 0`; ``slip`` tags (the frictionless base) have
zero normal velocity and zero tangential traction.

Optional inertia (``inertia=True``): :math:`\rho (u\cdot\nabla)u` with
:math:`\rho = \rho_s\phi`, i.e. centrifugal :math:`-\rho u_\theta^2/r` (r), Coriolis
:math:`\rho u_r u_\theta/r` (theta) and the convective terms.  Without inertia and
with the lithostatic pressure the swirl-only solution of
:class:`rheo.fe.swirl.SwirlProblem` is an exact (also discrete) solution, which
is how the full problem is started and verified.
"""
from __future__ import annotations

import numpy as np

from ..core.errors import SolverError
from .backend import MPI, ufl
from .conditions import Load, Walls
from .mixed import Kinematics, StokesFluidity
from .swirl import SwirlProblem

#: index of the in-plane velocity component normal to each boundary
NORMAL = {"inner_wall": 0, "outer_wall": 0, "axis": 0, "base": 1, "disc": 1, "top": 1}


class Meridional(Kinematics):
    """Components (u_r, u_z, u_theta) on the (r, z) plane; tensors in (r, z, theta)."""
    names = ("v_r", "v_z", "v")

    def weight(self, x):
        """Volume weight r of r dr dz."""
        return x[0]

    def strain(self, u, x):
        """Strain-rate tensor of (u_r, u_z, u_theta) in cylindrical components."""
        r = x[0]
        ur, uz, ut = u[0], u[1], u[2]
        rz = 0.5 * (ur.dx(1) + uz.dx(0))
        rt = 0.5 * (ut.dx(0) - ut / r)
        tz = 0.5 * ut.dx(1)
        return ufl.as_matrix([[ur.dx(0), rz, rt], [rz, uz.dx(1), tz], [rt, tz, ur / r]])

    def div(self, u, x):
        """Axisymmetric divergence (1/r) d(r u_r)/dr + d u_z/dz."""
        return u[0].dx(0) + u[0] / x[0] + u[1].dx(1)

    def convective(self, u, x):
        """(u . grad) u in cylindrical components, with the centrifugal and Coriolis terms."""
        r = x[0]
        ur, uz, ut = u[0], u[1], u[2]
        return ufl.as_vector([ur * ur.dx(0) + uz * ur.dx(1) - ut**2 / r,
                              ur * uz.dx(0) + uz * uz.dx(1),
                              ur * ut.dx(0) + uz * ut.dx(1) + ur * ut / r])


def dirichlet_conditions(walls: Walls, slip=("base",)):
    """(tag, component, value) list: walls no-slip with their swirl, the axis
    u_r = u_theta = 0, slip tags u_n = 0."""
    out = []
    for tag, omega in walls.velocity.items():
        swirl = omega if callable(omega) else (lambda X, om=float(omega): om * X[0])
        if tag == "axis":
            out += [(tag, 0, 0.0), (tag, 2, swirl)]
        else:
            out += [(tag, 0, 0.0), (tag, 1, 0.0), (tag, 2, swirl)]
    out += [(tag, NORMAL[tag], 0.0) for tag in slip if tag not in walls.velocity]
    return out


class MeridionalProblem(StokesFluidity):
    """Full r-z problem for a cell described as for :class:`SwirlProblem`.

    Parameters beyond SwirlProblem's: ``inertia`` (bool), ``slip`` (tags with
    u_n = 0 and no tangential traction; default the base when it is not in
    ``walls``), ``eps_p`` (pressure floor, relative to ``load.p_ref``).
    """

    def __init__(self, tagged, model: str, params: dict, *, d: float, load: Load, walls: Walls,
                 U_ref: float, degree: int = 2, eps: float | None = None, eps_p: float = 1e-3,
                 regularisation: str = "bercovier_engelman", inertia: bool = False, slip=("base",)):
        self.load, self.walls, self.inertia = load, walls, bool(inertia)
        self._swirl_args = dict(model=model, params=params, d=d, load=load, walls=walls, U_ref=U_ref,
                                degree=degree, eps=eps, regularisation=regularisation,
                                p_floor=eps_p * load.p_ref)
        rho = load.rho_s * load.phi
        traction = {} if "top" in walls.velocity else {"top": load.p_top}
        super().__init__(tagged, Meridional(), model, params, d=d, rho_s=load.rho_s, p_ref=load.p_ref,
                         L=load.depth, U_ref=U_ref, dirichlet=dirichlet_conditions(walls, slip),
                         traction=traction,
                         body=lambda x: ufl.as_vector([0.0, -rho * load.gravity, 0.0]),
                         inertia=rho if inertia else None, degree=degree, eps=eps, eps_p=eps_p,
                         regularisation=regularisation, prefix="rheo_meridional")
        self.swirl = None

    def swirl_start(self, verbose=False):
        """Start from the converged swirl-only solution (same mesh, walls,
        regularisation and pressure floor) and the lithostatic pressure."""
        sw = SwirlProblem(self.tagged, **self._swirl_args)
        sw.solve(verbose=verbose)
        self.swirl = sw
        self.w.x.array[:] = 0.0
        if self.model == "cooperative":
            self.w.sub(0).sub(2).interpolate(sw.w.sub(0).collapse())
            self.w.sub(2).interpolate(sw.w.sub(1).collapse())
        else:
            self.w.sub(0).sub(2).interpolate(sw.w)
        self.set_state(p=lambda X: self.load(X[1]))
        self.driver.history.append(("swirl start", [h for _, hs in sw.history for h in hs]))

    def solve(self, verbose: bool = False, inv_dtau0: float = 100.0, max_steps: int = 100):
        """Steady solve from the swirl start: Newton; with inertia, if that
        fails, continuation in the inertia (1/4, 1/2, 1), then pseudo-time
        continuation; raises SolverError with the residual history."""
        self.driver.reset()
        self.swirl_start(verbose)
        ok, hist = self.driver.step("steady Newton from the swirl solution")
        if verbose:
            print(f"  full r-z Newton from the swirl start: {'converged' if ok else 'failed'} "
                  f"in {len(hist) - 1} its")
        if ok:
            return self.driver.checked(hist)
        if self.inertia:
            self.swirl_start(verbose)
            for f in (0.25, 0.5, 1.0):
                self.c["inertia"].value = f
                ok, hist = self.driver.step(f"inertia continuation x {f:g}")
                if not ok:
                    break
            self.c["inertia"].value = 1.0
            if ok:
                return self.driver.checked(hist)
            self.swirl_start(verbose)
        if self.model != "cooperative":
            raise SolverError(f"full r-z solve ({self.model}) did not converge", hist)
        return self.driver.globalise("full r-z solve", inv_dtau0, max_steps, verbose)

    def secondary(self) -> dict:
        """Magnitude of the meridional flow: max |u_r|, max |u_z|, max |u_theta|
        and max |(u_r, u_z)| ("u_sec") (m/s) over the dofs, and the largest
        pressure deviation from lithostatic ("dp", Pa)."""
        comm = self.W.mesh.comm
        u = self.w.sub(0).collapse()
        arr = u.x.array.reshape(-1, 3) * self.U_ref
        n = u.function_space.dofmap.index_map.size_local
        arr = arr[:n]
        p = self.w.sub(1).collapse()
        X = p.function_space.tabulate_dof_coordinates()
        np_local = p.function_space.dofmap.index_map.size_local
        dp = p.x.array[:np_local] * self.p_ref - self.load(X[:np_local, 1])
        mx = lambda a: comm.allreduce(float(np.max(np.abs(a))) if a.size else 0.0, op=MPI.MAX)
        return {"u_r": mx(arr[:, 0]), "u_z": mx(arr[:, 1]), "u_theta": mx(arr[:, 2]),
                "u_sec": mx(np.hypot(arr[:, 0], arr[:, 1])), "dp": mx(dp)}
