"""The 1D FE fluidity solvers against independent solve_bvp references
(:mod:`verification.reference_bvp`): fields to 1e-6 of max|g| in the max norm over the
whole gap, inner-wall speeds to 1e-6 relative, for the cooperative model
(linear and Jop mu(I), both wall conditions, with and without xi_max) and
the gradient expansion.  About 10 s.
"""
from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from verification import reference_bvp as rb
from rheo.fe import domain, fluidity
from rheo.solvers import radial
from rheo.core import scene

SEED = scene.load(scene.default_path())
GEO = dict(r_in=SEED.geometry.r_in, r_out=SEED.geometry.r_out, d=SEED.material.d,
           rho_s=SEED.material.rho_s, p=SEED.loading.p)
MU_I = (0.27, 0.3, 0.35, 0.45)
RTOL = 1e-6
# cells per element degree that reach 1e-6 in the max norm for every case
# here (hardest: mu_i = 0.27 with g = 0 walls, a barely flowing layer 0.7 d
# thick whose max g is 450x below g_loc(r_in)); measured errors are 3-10x
# below RTOL at these sizes
CELLS = {2: 2000, 3: 500}


def cooperative_params(law: str, bc: str, xi_max=None) -> dict:
    if law == "linear":
        p = dict(SEED.model.params)
    else:  # Jop law with the seed's slope at I -> 0, dmu / I0 = b
        p = dict(mu_s=0.26, mu_I="jop", dmu=0.30, I0=0.30 / 1.38, A=0.401)
    p.update(fluidity_bc=bc, xi_max=xi_max)
    return p


def gradient_params(bc: str) -> dict:
    # I_in > 0 removes the trivial branch I = 0 of the Dirichlet problem
    return dict(mu_s=0.26, b=1.38, nu_l=1.0, I_in=0.01 if bc == "zero" else 0.0,
                I_out=0.0, fluidity_bc=bc)


def _key(params):
    return tuple(sorted((k, v) for k, v in params.items()))


@functools.lru_cache(maxsize=None)
def reference(model, pkey, mu_i, tol=1e-10):
    params = dict(pkey)
    make = rb.cooperative_reference if model == "cooperative" else rb.gradient_reference
    return make(params, mu_i=mu_i, tol=tol, **GEO)


@functools.lru_cache(maxsize=None)
def problem(model, pkey, degree, cells):
    dom = domain.radial(GEO["r_in"], GEO["r_out"], cells)
    return fluidity.FluidityProblem(dom, model, dict(pkey), d=GEO["d"], rho_s=GEO["rho_s"],
                                    p=GEO["p"], degree=degree)


def dense_points(P, per_cell=8):
    """Vertices of the (moved) mesh and per_cell points inside every cell."""
    x = np.sort(P.domain.mesh.geometry.x[:, 0])
    t = np.arange(per_cell + 1) / per_cell
    r = (x[:-1, None] + np.diff(x)[:, None] * t[None, :]).ravel()
    return np.unique(np.clip(r, GEO["r_in"], GEO["r_out"]))


def fe_vs_reference(model, params, mu_i, degree, cells=None):
    """(max-norm error / max|ref|, wall speed relative error, ref)."""
    pkey = _key(params)
    ref = reference(model, pkey, mu_i)
    P = problem(model, pkey, degree, cells or CELLS[degree])
    u = P.solve(mu_i)
    v = P.wall_speed()
    r = dense_points(P)
    pts = np.zeros((r.size, 3))
    pts[:, 0] = r
    u_fe = domain.evaluate(u, pts)[:, 0]
    u_ref = ref(r)
    scale = np.max(np.abs(u_ref))
    return np.max(np.abs(u_fe - u_ref)) / scale, abs(v / ref.wall_speed() - 1.0), ref, P


# ----------------------------------------------------------------------------
# the reference itself
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("model,params", [
    ("cooperative", cooperative_params("linear", "zero")),
    ("cooperative", cooperative_params("jop", "zero_flux")),
    ("gradient_expansion", gradient_params("zero")),
])
@pytest.mark.parametrize("mu_i", (0.27, 0.45))
def test_reference_converged(model, params, mu_i):
    """The reference at tol 1e-10 agrees with one at 3e-11 to 1e-9: its own
    error is far below what the FE comparison needs."""
    a = reference(model, _key(params), mu_i)
    b = reference(model, _key(params), mu_i, tol=3e-11)
    r = np.linspace(GEO["r_in"], GEO["r_out"], 4001)
    assert np.max(np.abs(a(r) - b(r))) <= 1e-9 * np.max(np.abs(b(r)))
    assert abs(a.wall_speed() / b.wall_speed() - 1) <= 1e-10


def test_reference_balance_and_walls():
    """Integrated ODE: [r g']_{r_in}^{r_out} = int r (g - g_loc)/xi^2 dr, g = 0
    at the walls, and g and r g' continuous at the yield radius."""
    params = cooperative_params("linear", "zero")
    ref = reference("cooperative", _key(params), 0.35)
    from scipy.integrate import quad
    from rheo import laws as law

    def integrand(r):
        mu = law.stress_ratio_couette(r, GEO["r_in"], 0.35)
        k = law.inv_xi_squared(mu, params["mu_s"], params["A"], GEO["d"])
        g_loc = law.g_local(mu, GEO["p"], GEO["rho_s"], GEO["d"], params)
        return float(r * k * (ref(r)[0] - g_loc))

    lhs = (ref.flux(GEO["r_out"]) - ref.flux(GEO["r_in"]))[0]
    rhs = sum(quad(integrand, a, b, epsabs=0, epsrel=1e-12, limit=500)[0]
              for a, b in ((GEO["r_in"], ref.r_c), (ref.r_c, GEO["r_out"])))
    assert abs(lhs - rhs) <= 1e-8 * abs(lhs)
    assert abs(ref(GEO["r_in"])[0]) < 1e-14 and abs(ref(GEO["r_out"])[0]) < 1e-14
    eps = 1e-12 * GEO["r_in"]
    below, above = ref(np.array([ref.r_c - eps, ref.r_c + eps]))
    assert abs(below - above) < 1e-9 * np.max(ref(np.linspace(GEO["r_in"], GEO["r_out"], 101)))


def test_reference_local_limit():
    """Small cooperativity length (A = 0.05): inside the flowing zone, away
    from the walls and the yield radius, g = g_loc + xi^2 lap(g_loc) + O(xi^4);
    the reference reproduces that first nonlocal correction (sign and size)."""
    from rheo import laws as law
    mu_i = 0.45
    params = dict(cooperative_params("linear", "zero_flux"), A=0.05)
    ref = reference("cooperative", _key(params), mu_i, tol=1e-8)

    def g_loc(r):
        mu = law.stress_ratio_couette(r, GEO["r_in"], mu_i)
        return law.g_local(mu, GEO["p"], GEO["rho_s"], GEO["d"], params)

    r = np.linspace(GEO["r_in"] + 2 * GEO["d"], GEO["r_in"] + 0.6 * (ref.r_c - GEO["r_in"]), 50)
    h = 1e-6
    lap = ((g_loc(r + h) - 2 * g_loc(r) + g_loc(r - h)) / h**2
           + (g_loc(r + h) - g_loc(r - h)) / (2 * h * r))
    mu = law.stress_ratio_couette(r, GEO["r_in"], mu_i)
    correction = lap / law.inv_xi_squared(mu, params["mu_s"], params["A"], GEO["d"]) / g_loc(r)
    deviation = ref(r) / g_loc(r) - 1
    assert np.max(np.abs(correction)) > 1e-4
    assert np.max(np.abs(deviation - correction)) < 0.02 * np.max(np.abs(correction))


# ----------------------------------------------------------------------------
# FE against the reference
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("degree", (2, 3))
@pytest.mark.parametrize("bc", ("zero", "zero_flux"))
@pytest.mark.parametrize("law_name", ("linear", "jop"))
@pytest.mark.parametrize("mu_i", MU_I)
def test_cooperative_fe_matches_reference(law_name, bc, degree, mu_i):
    err, err_v, ref, _ = fe_vs_reference("cooperative", cooperative_params(law_name, bc),
                                         mu_i, degree)
    assert err <= RTOL, f"max-norm error {err:.3e}"
    assert err_v <= RTOL, f"wall speed error {err_v:.3e} (v_ref = {ref.wall_speed():.6e})"


@pytest.mark.parametrize("mu_i", (0.3, 0.45))
def test_cooperative_xi_max_matches_reference(mu_i):
    """xi_max caps xi near yield; the cap adds two kinks (mu = mu_s +- (A d/xi_max)^2)
    that the reference splits at and the FE mesh does not (only r_c is a node)."""
    params = cooperative_params("linear", "zero", xi_max=5 * GEO["d"])
    err, err_v, ref, _ = fe_vs_reference("cooperative", params, mu_i, 3)
    assert ref.pieces == 4
    assert err <= RTOL and err_v <= RTOL, (err, err_v)


@pytest.mark.parametrize("degree", (2, 3))
@pytest.mark.parametrize("bc,mu_i", [("zero", m) for m in MU_I]
                         + [("zero_flux", m) for m in (0.3, 0.35, 0.45)])
def test_gradient_fe_matches_reference(bc, mu_i, degree):
    err, err_v, ref, _ = fe_vs_reference("gradient_expansion", gradient_params(bc), mu_i, degree)
    assert ref.flowing
    assert err <= RTOL, f"max-norm error {err:.3e}"
    assert err_v <= RTOL, f"wall speed error {err_v:.3e}"


def test_gradient_no_flow_below_threshold():
    """Zero-flux walls, mu_i = 0.27: the flowing layer is too thin for the
    nonlocal term, I = 0 is the only solution; both solvers find it."""
    params = gradient_params("zero_flux")
    ref = reference("gradient_expansion", _key(params), 0.27)
    assert not ref.flowing
    P = problem("gradient_expansion", _key(params), 2, 200)
    u = P.solve(0.27)
    assert np.max(np.abs(u.x.array)) < 1e-12
    assert abs(P.wall_speed()) < 1e-12


def test_comparison_detects_a_wrong_parameter():
    """Control: a reference for A 0.1% larger is rejected at RTOL."""
    params = cooperative_params("linear", "zero")
    wrong = dict(params, A=params["A"] * 1.001)
    P = problem("cooperative", _key(params), 3, CELLS[3])
    u = P.solve(0.3)
    r = dense_points(P)
    pts = np.zeros((r.size, 3))
    pts[:, 0] = r
    ref = reference("cooperative", _key(wrong), 0.3)
    err = np.max(np.abs(domain.evaluate(u, pts)[:, 0] - ref(r))) / np.max(ref(r))
    assert err > 10 * RTOL
    assert abs(P.wall_speed() / ref.wall_speed() - 1) > 10 * RTOL


# ----------------------------------------------------------------------------
# the scene-level solver
# ----------------------------------------------------------------------------
def test_radial_solver_imposed_speed_matches_reference():
    """RadialSolver(seed).solve(U=0.054).profile (degree 2, 200 cells as in the scene)
    returns U, and the reference at its mu_i drives the wall at U too."""
    U = 0.054
    prof = radial.RadialSolver(SEED).solve(U=U).profile
    mu_i = prof.meta["mu_i"]
    assert SEED.model.params["mu_s"] < mu_i < 0.5
    assert abs(prof.meta["U"] / U - 1) <= 1e-8
    assert abs(prof["v"][0] / U - 1) <= 1e-8
    ref = rb.cooperative_reference(dict(SEED.model.params), mu_i=mu_i, **GEO)
    assert abs(ref.wall_speed() / U - 1) <= RTOL, ref.wall_speed()
    # the profile's fluidity at its grid points, at the scene's resolution
    r = np.asarray(prof["r"])
    g_ref = ref(r)
    assert np.max(np.abs(np.asarray(prof["g"]) - g_ref)) <= 1e-4 * np.max(g_ref)
    assert math.isclose(ref.r_c, GEO["r_in"] * math.sqrt(mu_i / 0.26), rel_tol=1e-14)
