r"""Independent high-resolution references for the 1D radial fluidity solvers.

Nothing here imports :mod:`rheo.fe` (the FE problems and domains): the
references solve the same boundary-value problems with
:func:`scipy.integrate.solve_bvp` (4th-order Lobatto IIIA collocation with
residual control), so a shared bug in the finite-element machinery cannot
hide.  Only the pointwise constitutive formulas (g_loc, 1/xi^2) come from
:mod:`rheo.laws`; they are checked separately there.

Nondimensionalisation
---------------------
Lengths in grain diameters, ``x = r/d``; fluidity in units of
``g0 = sqrt(p/rho_s)/d``, ``G = g/g0``.  The cooperative equation

.. math:: \frac{1}{r}\frac{d}{dr}\Big(r\frac{dg}{dr}\Big) = \frac{g - g_{loc}}{\xi^2}

becomes :math:`(1/x)(x G')' = \kappa(\mu)\,(G - G_{loc}(\mu))` with
:math:`\kappa = |\mu-\mu_s|/A^2` (floored at :math:`(d/\xi_{max})^2` when a cap
is set) and :math:`G_{loc} = I_{loc}(\mu)/\mu`.  The gradient expansion in
``I`` (already dimensionless) becomes
:math:`\nu_l (1/x)(x I')' = I - I\mu/(\mu_s + b I)`.

Piecewise smooth formulation
----------------------------
The coefficients have kinks at the yield radius :math:`r_c = r_{in}\sqrt{\mu_i/\mu_s}`
(and, with ``xi_max``, where the cap switches on).  The interval is split
at those radii into N pieces, each mapped to ``t in [0, 1]``; the unknowns
are ``(G_j, q_j = x dG_j/dx)`` on every piece (2N components), with the
wall conditions at the two ends and continuity of G and of the flux
``x G'`` (equivalently r g') at every interior break.  Every piece is then
smooth, so collocation keeps its full order and the error control is
meaningful everywhere.

The wall speed is :math:`v(r_{in}) = r_{in}\int_{r_{in}}^{r_{out}}\dot\gamma/r\,dr`
with :math:`\dot\gamma = \mu g` (cooperative) or
:math:`\dot\gamma = I\sqrt{p/\rho_s}/d` (gradient expansion), integrated by
adaptive quadrature (:func:`scipy.integrate.quad`) on each piece.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad, solve_bvp

from rheo import laws as law

BCS = ("zero", "zero_flux")


class ReferenceSolveError(RuntimeError):
    """solve_bvp did not reach the requested tolerance."""


@dataclass
class Reference:
    """A converged reference: callable ``ref(r) -> g(r)`` (1/s, or I for the
    gradient expansion) with ``r`` in metres."""

    model: str
    r_in: float
    r_out: float
    d: float
    g0: float                 # unit of the unknown (1/s; 1 for I)
    rate0: float              # gammadot = rate0 * rate_shape(x, u)
    mu_i: float
    breaks: np.ndarray        # x = r/d at the piece ends (N + 1 values)
    sol: object               # solve_bvp result on t in [0, 1]
    tol: float
    mu_s: float
    rate_shape: object = None
    flowing: bool = True      # False: the solution is (numerically) I = 0 / g = 0

    @property
    def r_c(self) -> float:
        """Yield radius (m), where mu = mu_s (r_in if mu_i <= mu_s)."""
        return self.r_in * math.sqrt(max(self.mu_i / self.mu_s, 1.0))

    @property
    def pieces(self) -> int:
        return len(self.breaks) - 1

    @property
    def nodes(self) -> int:
        """Collocation nodes used by solve_bvp (per piece; the pieces share the t-mesh)."""
        return int(self.sol.x.size)

    def _local(self, r):
        x = np.atleast_1d(np.asarray(r, float)) / self.d
        lo, hi = self.breaks[0], self.breaks[-1]
        if np.any(x < lo * (1 - 1e-12)) or np.any(x > hi * (1 + 1e-12)):
            raise ValueError("reference evaluated outside [r_in, r_out]")
        j = np.clip(np.searchsorted(self.breaks, x, side="right") - 1, 0, self.pieces - 1)
        t = np.clip((x - self.breaks[j]) / (self.breaks[j + 1] - self.breaks[j]), 0.0, 1.0)
        return x, j, t

    def nondim(self, r) -> tuple[np.ndarray, np.ndarray]:
        """(G, q = x dG/dx) at radii r, dimensionless."""
        x, j, t = self._local(r)
        G, q = np.empty_like(x), np.empty_like(x)
        for k in np.unique(j):
            m = j == k
            y = self.sol.sol(t[m]) * self.sol.scale
            G[m], q[m] = y[2 * k], y[2 * k + 1]
        return G, q

    def __call__(self, r) -> np.ndarray:
        """The unknown (g in 1/s, or I) at radii r (m)."""
        return self.g0 * self.nondim(r)[0]

    def flux(self, r) -> np.ndarray:
        """r dg/dr at radii r (1/s, or dimensionless for I)."""
        return self.g0 * self.nondim(r)[1]

    def shear_rate(self, r) -> np.ndarray:
        x = np.atleast_1d(np.asarray(r, float)) / self.d
        return self.rate0 * self.rate_shape(x, self.nondim(r)[0])

    def omega_in(self, epsrel: float = 1e-12) -> float:
        """int_{r_in}^{r_out} gammadot / r dr (rad/s), adaptive quadrature per piece."""
        total = 0.0
        xs = self.breaks[:-1, None] + np.diff(self.breaks)[:, None] * self.sol.x[None, :]
        size = np.max(np.abs(self.rate_shape(xs, self.sol.y[0::2] * self.sol.scale)) / xs
                      * np.diff(self.breaks)[:, None])
        epsabs = epsrel * 1e-3 * size          # an identically zero (no-flow) solution
        for k in range(self.pieces):
            a, b = self.breaks[k], self.breaks[k + 1]

            def f(t, k=k, a=a, b=b):
                x = a + t * (b - a)
                G = self.sol.sol(t)[2 * k] * self.sol.scale
                return float(self.rate_shape(np.asarray(x), np.asarray(G))) / x * (b - a)

            val, _ = quad(f, 0.0, 1.0, epsabs=epsabs, epsrel=epsrel, limit=2000)
            total += val
        return self.rate0 * total

    def omega_in_gauss(self, points: int = 4) -> float:
        """The same integral by a fixed Gauss-Legendre rule on every
        collocation interval of every piece (the interpolant is a cubic
        there): no adaptivity, a few vectorised evaluations; for timing."""
        gx, gw = np.polynomial.legendre.leggauss(points)
        t0, t1 = self.sol.x[:-1], self.sol.x[1:]
        t = (0.5 * (t0 + t1)[:, None] + 0.5 * (t1 - t0)[:, None] * gx[None, :]).ravel()
        w = (0.5 * (t1 - t0)[:, None] * gw[None, :]).ravel()
        y = self.sol.sol(t) * self.sol.scale
        L = np.diff(self.breaks)
        x = self.breaks[:-1, None] + L[:, None] * t[None, :]
        f = self.rate_shape(x, y[0::2]) / x * L[:, None]
        return self.rate0 * float(np.sum(f @ w))

    def wall_speed(self, method: str = "quad") -> float:
        """v(r_in) = r_in * omega(r_in) (m/s), outer wall at rest; method
        "quad" (adaptive, default) or "gauss" (:meth:`omega_in_gauss`)."""
        if method == "gauss":
            return self.r_in * self.omega_in_gauss()
        return self.r_in * self.omega_in()


# ----------------------------------------------------------------------------
# the generic piecewise solver
# ----------------------------------------------------------------------------
def _solve_pieces(breaks, source, dsource, bc, wall_values, guess, tol, nodes=101,
                  max_nodes=200_000, passes=4):
    """Solve (1/x)(x G')' = source(x, G) on pieces [breaks[j], breaks[j+1]].

    source(x, G) and dsource(x, G) = d source / dG act elementwise.
    bc: (inner, outer) each "zero" (G = wall value) or "zero_flux" (G' = 0).

    solve_bvp measures the residual of each component relative to
    1 + |y'|: absolute where |y'| < 1, relative where it is large, so its
    meaning depends on the units.  The unknown is therefore rescaled,
    G = S H, until max |y'| over the solution is about 1 (for this linear or
    mildly nonlinear problem y' scales as 1/S): the residual is then an
    absolute one in units of the solution's own size, the same for a
    barely flowing cell as for a fast one, and never a relative one in the
    exponentially small creeping tail (which round-off cannot meet).
    ``passes = 1`` keeps the first scale (max |guess|): one solve_bvp call.
    Returns (sol, S) with G = S * sol.y[0::2] (``sol.scale`` = S).
    """
    x_probe = np.linspace(breaks[0], breaks[-1], 201)
    scale = max(float(np.max(np.abs(guess(x_probe)))), max(map(abs, wall_values)), 0.0)
    scale = scale if scale > 0 else 1.0
    sol = None
    for _ in range(passes):
        sol = _solve_scaled(breaks, source, dsource, bc, wall_values, guess, tol, nodes,
                            max_nodes, scale, sol)
        if sol.fmax == 0 or 0.5 < sol.fmax < 2.0:
            break
        scale *= sol.fmax
    return sol, sol.scale


def _solve_scaled(breaks, source, dsource, bc, wall_values, guess, tol, nodes, max_nodes,
                  S, previous=None):
    """One solve_bvp for H = G / S; ``previous`` (a solution for another
    scale, same problem) gives the start."""
    breaks = np.asarray(breaks, float)
    N = len(breaks) - 1
    L = np.diff(breaks)

    def X(t):
        return breaks[:-1, None] + L[:, None] * t[None, :]          # (N, m)

    def fun(t, y):
        x = X(t)
        G, q = y[0::2], y[1::2]
        dy = np.empty_like(y)
        dy[0::2] = L[:, None] * q / x
        dy[1::2] = L[:, None] * x * source(x, S * G) / S
        return dy

    def fun_jac(t, y):
        x = X(t)
        G = y[0::2]
        n, m = y.shape
        J = np.zeros((n, n, m))
        for j in range(N):
            J[2 * j, 2 * j + 1] = L[j] / x[j]
            J[2 * j + 1, 2 * j] = L[j] * x[j] * dsource(x[j], S * G[j])
        return J

    inner, outer = bc

    def bcfun(ya, yb):
        res = np.empty(2 * N)
        res[0] = ya[0] - wall_values[0] / S if inner == "zero" else ya[1]
        res[1] = yb[2 * N - 2] - wall_values[1] / S if outer == "zero" else yb[2 * N - 1]
        for j in range(N - 1):
            res[2 + 2 * j] = yb[2 * j] - ya[2 * j + 2]
            res[3 + 2 * j] = yb[2 * j + 1] - ya[2 * j + 3]
        return res

    def bc_jac(ya, yb):
        n = 2 * N
        Ja, Jb = np.zeros((n, n)), np.zeros((n, n))
        Ja[0, 0 if inner == "zero" else 1] = 1.0
        Jb[1, 2 * N - 2 if outer == "zero" else 2 * N - 1] = 1.0
        for j in range(N - 1):
            Jb[2 + 2 * j, 2 * j] = 1.0
            Ja[2 + 2 * j, 2 * j + 2] = -1.0
            Jb[3 + 2 * j, 2 * j + 1] = 1.0
            Ja[3 + 2 * j, 2 * j + 3] = -1.0
        return Ja, Jb

    if previous is None:
        t = np.linspace(0.0, 1.0, nodes)
        y0 = np.zeros((2 * N, t.size))
        x = X(t)
        G0 = guess(x) / S
        y0[0::2] = G0
        y0[1::2] = x * np.gradient(G0, axis=1) / (L[:, None] * np.gradient(t))
    else:
        t = previous.x
        y0 = previous.y * (previous.scale / S)
    sol = solve_bvp(fun, bcfun, t, y0, fun_jac=fun_jac, bc_jac=bc_jac, tol=tol,
                    max_nodes=max_nodes)
    if sol.status != 0:
        raise ReferenceSolveError(f"solve_bvp: {sol.message} (max residual "
                             f"{np.max(sol.rms_residuals):.3e}, tol {tol:g})")
    sol.scale = S
    sol.fmax = float(np.max(np.abs(fun(sol.x, sol.y))))
    return sol


def _breaks(r_in, r_out, d, mu_i, mu_s, extra_mu=()):
    """Piece ends (x = r/d): the walls and every radius where mu(r) = mu_s
    or one of ``extra_mu`` inside the gap."""
    rs = [r_in, r_out]
    for m in (mu_s, *extra_mu):
        if m > 0:
            r = r_in * math.sqrt(mu_i / m)
            if r_in * (1 + 1e-9) < r < r_out * (1 - 1e-9):
                rs.append(r)
    return np.array(sorted(rs)) / d


def _bc_pair(bc):
    if bc not in BCS:
        raise ValueError(f"bc = {bc!r}: allowed {', '.join(BCS)}")
    return (bc, bc)


# ----------------------------------------------------------------------------
# cooperative model
# ----------------------------------------------------------------------------
def cooperative_reference(params: dict, r_in: float, r_out: float, d: float, rho_s: float,
                          p: float, mu_i: float, bc: str | None = None,
                          tol: float = 1e-10, nodes: int = 101, passes: int = 4) -> Reference:
    """Reference fluidity of the cooperative model; returns ``ref`` with
    ``ref(r) -> g(r)`` (1/s) and ``ref.wall_speed()`` (m/s).

    tol: solve_bvp's residual tolerance; nodes: initial uniform nodes per
    piece; passes: rescaling solves (see :func:`_solve_pieces`; 1 = a single
    solve_bvp call, as timed by the benchmark).

    params: mu_s, A, mu_I ("linear": b; "jop": dmu, I0), optional xi_max (m);
    bc: "zero" or "zero_flux" (default: params["fluidity_bc"] or "zero").
    """
    bc = bc or params.get("fluidity_bc") or "zero"
    lp = dict(params)
    lp.setdefault("mu_I", "linear")
    mu_s, A = float(params["mu_s"]), float(params["A"])
    xi_max = params.get("xi_max")
    xi_max_nd = None if xi_max is None else float(xi_max) / d
    if lp["mu_I"] == "jop":
        law.check_jop(mu_i, mu_s, float(lp["dmu"]))
    g0 = math.sqrt(p / rho_s) / d
    x_in = r_in / d

    def mu_of(x):
        return mu_i * (x_in / x) ** 2

    def kappa(x):
        return law.inv_xi_squared(mu_of(x), mu_s, A, 1.0, xi_max_nd)

    def G_loc(x):
        return law.g_local(mu_of(x), 1.0, 1.0, 1.0, lp)

    extra = ()
    if xi_max_nd is not None:
        delta = A**2 / xi_max_nd**2
        extra = (mu_s + delta, mu_s - delta)
    breaks = _breaks(r_in, r_out, d, mu_i, mu_s, extra)
    sol, _ = _solve_pieces(breaks, lambda x, G: kappa(x) * (G - G_loc(x)),
                        lambda x, G: kappa(x), _bc_pair(bc), (0.0, 0.0),
                        guess=G_loc, tol=tol, nodes=nodes, passes=passes)
    ref = Reference("cooperative", r_in, r_out, d, g0, g0, mu_i, breaks, sol, tol,
                    mu_s, rate_shape=lambda x, G: mu_of(x) * G)
    ref.flowing = mu_i > mu_s
    return ref


# ----------------------------------------------------------------------------
# gradient expansion
# ----------------------------------------------------------------------------
def gradient_reference(params: dict, r_in: float, r_out: float, d: float, rho_s: float,
                       p: float, mu_i: float, bc: str | None = None,
                       tol: float = 1e-10, nodes: int = 101) -> Reference:
    """Reference inertial number of the gradient expansion,
    nu_l d^2 (1/r)(r I')' = I - I mu/(mu_s + b I), with I = I_in, I_out at the
    walls ("zero") or I' = 0 ("zero_flux"); ``ref(r) -> I(r)``.

    As in the FE form, mu(I) uses max(I, 0).  The start is the local
    solution I_loc(mu), as in the FE Newton.  With I_in = I_out = 0 (or zero
    flux) I = 0 is always a solution; below the nonlocal flow threshold it
    is the only one and both solvers end on it (``ref.flowing`` is False).
    """
    bc = bc or params.get("fluidity_bc") or "zero"
    mu_s, b, nu_l = float(params["mu_s"]), float(params["b"]), float(params["nu_l"])
    I_in, I_out = float(params.get("I_in", 0.0)), float(params.get("I_out", 0.0))
    x_in = r_in / d
    g0 = 1.0

    def mu_of(x):
        return mu_i * (x_in / x) ** 2

    def source(x, I):
        mI = mu_s + b * np.maximum(I, 0.0)
        return (I - I * mu_of(x) / mI) / nu_l

    def dsource(x, I):
        Ip = np.maximum(I, 0.0)
        mI = mu_s + b * Ip
        dm = np.where(I > 0, b, 0.0)
        return (1.0 - mu_of(x) / mI + I * mu_of(x) * dm / mI**2) / nu_l

    def guess(x):
        return law.I_local_linear(mu_of(x), mu_s, b)

    breaks = _breaks(r_in, r_out, d, mu_i, mu_s)
    sol, _ = _solve_pieces(breaks, source, dsource, _bc_pair(bc), (I_in, I_out),
                        guess=guess, tol=tol, nodes=nodes)
    rate0 = math.sqrt(p / rho_s) / d
    ref = Reference("gradient_expansion", r_in, r_out, d, g0, rate0, mu_i, breaks, sol, tol,
                    mu_s, rate_shape=lambda x, I: I)
    ref.flowing = bool(np.max(np.abs(sol.y[0::2])) * sol.scale > 1e-12)
    return ref
