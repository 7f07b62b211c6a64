r"""Taylor-Hood velocity-pressure-fluidity core of the incompressible coupled
solvers: the full r-z formulation (:mod:`rheo.fe.meridional`) and the in-plane
annulus (:mod:`rheo.solvers.planar`).

A :class:`Kinematics` object supplies the geometry: the strain rate D(u) of
the velocity components, the divergence, the volume weight (r for r-z, 1 in
plane) and the convective acceleration.  On that, with
:math:`\dot\gamma = \sqrt{2 D:D}` and :math:`\sigma' = 2\eta D`,

.. math::
    \int w\,[2\eta D(u):D(v) - p\,\nabla\cdot v - f\cdot v] + \int_{\Gamma_t} w\,p_n\, v\cdot n = 0,
    \qquad \int w\, q\,\nabla\cdot u = 0,

plus, for the nonlocal model, the log-fluidity equation of
:class:`rheo.fe.swirl.SwirlProblem` (weight w, zero flux).  Nonlocal:
:math:`\eta = p_\epsilon/(g + \epsilon g_*)`, :math:`\mu = \dot\gamma/(g + \epsilon g_*)`,
:math:`g_{loc}(\mu, p_\epsilon)`; local: :math:`\eta = p_\epsilon\mu(I)/\dot\gamma`
(regularisations of :data:`rheo.laws.mu_I.REGULARISATIONS`).  The pressure is an
unknown, so the rheology sees the smooth floor
:math:`p_\epsilon = (p + \sqrt{p^2 + (\epsilon_p p_{ref})^2})/2` (default
:math:`\epsilon_p = 10^{-3}`): positive at a free surface and during Newton.

Elements: P2 (vector) velocity, P1 pressure (Taylor-Hood), P2 log-fluidity;
SNES Newton with MUMPS.  ``mean_pressure`` fixes the pressure level when every
boundary is a velocity condition: the continuity residual becomes
:math:`\int q\,[\nabla\cdot u\,(L/U) - \epsilon_c (p - \bar p)/p_{ref}]`.  Summed
over the P1 basis (q = 1) it gives :math:`\epsilon_c\int (p - \bar p) = \oint u\cdot n = 0`
(exactly, for rigid-wall data), so the mean pressure is :math:`\bar p` to the
Newton tolerance divided by :math:`\epsilon_c` (about 1e-10 relative), while the
local divergence is perturbed by only :math:`\epsilon_c (p - \bar p)/p_{ref}`
(default :math:`\epsilon_c = 10^{-6}`; 1e-9 left the mean 1e-7 off).

``exact = (u, p, g)`` (UFL expressions in SI units) turns the problem into a
manufactured-solution test: the residual of the exact fields is subtracted
from the residual (an exact weak-form source, boundary terms included).
"""
from __future__ import annotations

import basix.ufl
import numpy as np

from .. import laws as law
from ..laws.mu_I import REGULARISATIONS
from .backend import PETSc, dolfinx, ufl
from .conditions import smooth_floor
from .newton import Newton

fem = dolfinx.fem


class Kinematics:
    """Geometry of the velocity components (subclasses: r-z and in-plane)."""
    names: tuple = ()           # output names of the velocity components

    @property
    def ncomp(self) -> int:
        """Number of velocity components."""
        return len(self.names)

    def weight(self, x):
        """Volume weight of the measure (1, or r in r-z)."""
        return 1.0

    def strain(self, u, x):
        """Strain-rate tensor D(u) (1/s)."""
        raise NotImplementedError

    def div(self, u, x):
        """Divergence of u."""
        raise NotImplementedError

    def convective(self, u, x):
        """The convective acceleration (u . grad) u."""
        raise NotImplementedError

    def in_plane(self, v):
        """The mesh-plane components of a velocity (to dot with a facet normal)."""
        return ufl.as_vector([v[0], v[1]])


def _bc_value(value, U_ref):
    if callable(value):
        return lambda X: np.asarray(value(X), float) / U_ref + 0.0 * X[0]
    return lambda X: np.full(X.shape[1], float(value) / U_ref)


class StokesFluidity:
    """Compiled mixed problem; see the module docstring.

    Parameters
    ----------
    tagged : TaggedMesh
    kin : :class:`Kinematics`
    model : "cooperative" or "local"
    params : model parameters (mu_s, b or dmu/I0, A, ...)
    d, rho_s : grain diameter (m) and density (kg/m^3)
    p_ref : pressure scale (Pa); L : length scale (m); U_ref : speed scale (m/s)
    dirichlet : list of (tag, component, value), value in m/s, a number or a
        callable X -> values
    traction : {tag: p_n}: normal traction -p_n n (Pa) on that boundary
    body : callable x -> UFL vector, body force (N/m^3)
    inertia : density (kg/m^3) of the convective term, or None (Stokes)
    mean_pressure : Pa, or None when a traction boundary fixes the level
    """

    def __init__(self, tagged, kin: Kinematics, model: str, params: dict, *, d: float, rho_s: float,
                 p_ref: float, L: float, U_ref: float, dirichlet, traction=None, body=None,
                 inertia: float | None = None, mean_pressure: float | None = None, degree: int = 2,
                 eps: float | None = None, eps_p: float = 1e-3, eps_c: float = 1e-6,
                 regularisation: str = "bercovier_engelman", exact=None, prefix: str = "rheo_th"):
        if model not in ("cooperative", "local"):
            raise ValueError(f"model = {model!r}: the coupled solvers take cooperative or local")
        if degree < 2:
            raise ValueError(f"degree = {degree!r}: Taylor-Hood needs degree >= 2 (P1 pressure)")
        if model == "local" and regularisation not in REGULARISATIONS:
            raise ValueError(f"regularisation = {regularisation!r}: allowed {', '.join(REGULARISATIONS)}")
        if params.get("fluidity_bc", "zero_flux") != "zero_flux" and model == "cooperative":
            raise ValueError(f"fluidity_bc = {params['fluidity_bc']!r}: the coupled solvers take "
                             "'zero_flux' (g = 0 makes the viscosity p/g infinite on the wall)")
        msh = tagged.mesh
        self.tagged, self.kin, self.model, self.params = tagged, kin, model, dict(params)
        self.d, self.rho_s, self.p_ref, self.L, self.U_ref = d, rho_s, p_ref, L, U_ref
        self.degree, self.regularisation = degree, regularisation
        self.g_star = float(np.sqrt(p_ref / rho_s) / d)
        cell = msh.basix_cell()
        els = [basix.ufl.element("Lagrange", cell, degree, shape=(kin.ncomp,)),
               basix.ufl.element("Lagrange", cell, degree - 1)]
        nonlocal_ = model == "cooperative"
        if nonlocal_:
            els.append(basix.ufl.element("Lagrange", cell, degree))
        self.W = fem.functionspace(msh, basix.ufl.mixed_element(els))
        self.w = fem.Function(self.W)
        self._w_old = fem.Function(self.W)

        def const(val):
            return fem.Constant(msh, PETSc.ScalarType(val))

        if eps is None:
            eps = 1e-8 if nonlocal_ else 1e-4
        self.c = {"eps": const(eps), "inv_dtau": const(0.0), "eps_p": const(eps_p),
                  "eps_c": const(eps_c), "inertia": const(1.0 if inertia else 0.0)}
        self.x = ufl.SpatialCoordinate(msh)
        self.mean_pressure = mean_pressure
        self._inertia_rho = inertia or 0.0
        self.dx = ufl.Measure("dx", domain=msh, metadata={"quadrature_degree": 2 * degree + 2})
        self.ds = ufl.Measure("ds", domain=msh, subdomain_data=tagged.facet_tags,
                              metadata={"quadrature_degree": 2 * degree + 2})
        self.traction, self.body = dict(traction or {}), body
        # residuals per unit (weighted) volume: Newton's absolute tolerance then
        # means the same on every mesh and geometry
        vol = fem.assemble_scalar(fem.form(kin.weight(self.x) * ufl.dx(domain=msh)))
        self._per_volume = 1.0 / msh.comm.allreduce(vol)
        tests = ufl.TestFunctions(self.W)
        parts = ufl.split(self.w)
        F, self.exprs = self._residual(parts[0], parts[1], parts[2] if nonlocal_ else None, tests,
                                       unknown=True)
        if exact is not None:
            u_e, p_e, g_e = exact
            ell_e = ufl.ln(g_e / self.g_star) if nonlocal_ else None
            F_e, _ = self._residual(u_e / U_ref, p_e / p_ref, ell_e, tests, unknown=False)
            F = F - F_e
        self.F = F

        fdim = msh.topology.dim - 1
        self.bcs = []
        Wu = self.W.sub(0)
        for tag, comp, value in dirichlet:
            sub = Wu.sub(comp)
            Vc = sub.collapse()[0]
            val = fem.Function(Vc)
            val.interpolate(_bc_value(value, U_ref))
            dofs = fem.locate_dofs_topological((sub, Vc), fdim, tagged.facets(tag))
            self.bcs.append(fem.dirichletbc(val, dofs, sub))
        self.driver = Newton.build(self.F, self.w, w_old=self._w_old, bcs=self.bcs,
                                   inv_dtau=self.c["inv_dtau"], label=model,
                                   prefix=f"{prefix}_{id(self)}_")
        self.problem, self.snes = self.driver.problem, self.driver.snes

    @property
    def history(self) -> list:
        """(label, residual norms) of every Newton solve of the last solve."""
        return self.driver.history

    # ------------------------------------------------------------------ forms
    def _residual(self, u_hat, p_hat, ell, tests, unknown):
        kin, x, c, dx = self.kin, self.x, self.c, self.dx
        U, P0, L = self.U_ref, self.p_ref, self.L
        v, q = tests[0], tests[1]
        wgt = kin.weight(x)
        u, p = U * u_hat, P0 * p_hat
        D, Dv = kin.strain(u, x), kin.strain(v, x)
        delta = c["eps"] * U / L                                  # shear-rate floor (1/s)
        gd = ufl.sqrt(2 * ufl.inner(D, D) + delta**2)
        p_eps = smooth_floor(p, c["eps_p"] * P0)
        prm = self.params
        lp = law.mu_params(prm)
        F_g, exprs = 0, {"gammadot": gd, "p": p}
        if self.model == "cooperative":
            s = tests[2]
            g = self.g_star * ufl.exp(ell)
            g_eps = g + self.g_star * c["eps"]
            eta, mu = p_eps / g_eps, gd / g_eps
            k = law.inv_xi_squared(mu, prm["mu_s"], prm["A"], self.d, prm.get("xi_max"))
            g_loc = law.g_local(mu, p_eps, self.rho_s, self.d, lp)
            F_g = (ufl.inner(ufl.grad(ell), ufl.grad(s)) - ufl.inner(ufl.grad(ell), ufl.grad(ell)) * s
                   + k * (1.0 - g_loc / g) * s) * L**2 * wgt * dx
            if unknown:
                F_g = F_g + c["inv_dtau"] * (ell - ufl.split(self._w_old)[2]) * s * L**2 * wgt * dx
            exprs["g"] = g
        else:
            gd_cap = ufl.sqrt(2 * ufl.inner(D, D) + (1e-3 * delta) ** 2)
            eta = law.regularised_viscosity(gd, gd_cap, p_eps, self.rho_s, self.d, lp, delta,
                                            self.regularisation)
            mu = eta * gd / p_eps
        exprs["mu"], exprs["eta"] = mu, eta
        S = L / P0                                                # momentum per unit p_ref / L
        F_u = S * (2 * eta * ufl.inner(D, Dv) - p * kin.div(v, x)) * wgt * dx
        if self.body is not None:
            F_u = F_u - S * ufl.dot(self.body(x), v) * wgt * dx
        if self._inertia_rho:
            F_u = F_u + S * c["inertia"] * self._inertia_rho * ufl.dot(kin.convective(u, x), v) * wgt * dx
        n = ufl.FacetNormal(self.W.mesh)
        for tag, p_n in self.traction.items():
            F_u = F_u + S * p_n * ufl.dot(kin.in_plane(v), n) * wgt * self.ds(self.tagged.names[tag])
        F_p = -(L / U) * kin.div(u, x) * q * wgt * dx
        if self.mean_pressure is not None:
            F_p = F_p + c["eps_c"] * (p - self.mean_pressure) / P0 * q * wgt * dx
        return self._per_volume * (F_u + F_p + F_g), exprs

    # ------------------------------------------------------------------ state
    def set_state(self, u=None, p=None, ell=None):
        """Set parts of the state: u a callable X -> (ncomp, n) in m/s, p X -> Pa,
        ell X -> ln(g/g_*), or dolfinx Functions (already scaled)."""
        for i, (f, scale) in enumerate(((u, self.U_ref), (p, self.p_ref), (ell, 1.0))):
            if f is None:
                continue
            sub = self.w.sub(i)
            if isinstance(f, fem.Function):
                sub.interpolate(f)
            else:
                sub.interpolate(lambda X, f=f, scale=scale: np.asarray(f(X), float) / scale)
        self.w.x.scatter_forward()

    # ------------------------------------------------------------------ output
    def fields(self) -> dict:
        """Collapsed Functions: velocity components (m/s, names of the
        kinematics), p (Pa), and L2 projections of gammadot, mu (and g)."""
        out = {}
        u_hat = self.w.sub(0).collapse()
        for i, name in enumerate(self.kin.names):
            f = u_hat.sub(i).collapse()
            f.x.array[:] *= self.U_ref
            f.name = name
            out[name] = f
        V = out[self.kin.names[0]].function_space
        trial, test = ufl.TrialFunction(V), ufl.TestFunction(V)
        for name in ("p", "gammadot", "mu", "g"):
            if name not in self.exprs:
                continue
            f = fem.petsc.LinearProblem(
                trial * test * self.dx, self.exprs[name] * test * self.dx,
                petsc_options_prefix=f"rheo_thproj_{name}_{id(self)}_",
                petsc_options={"ksp_type": "preonly", "pc_type": "lu",
                               "pc_factor_mat_solver_type": "mumps"}).solve()
            f.x.scatter_forward()
            f.name = name
            out[name] = f
        return out

    def newton(self, label="steady Newton"):
        """One Newton solve from the current state: (converged, residual history)."""
        return self.driver.step(label)
