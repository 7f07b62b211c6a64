"""Full axisymmetric r-z (Taylor-Hood) solver, rheo.fe.meridional: manufactured
rates, the swirl-only solution as exact solution without inertia, the
secondary flow with inertia, the pressure floor, errors."""
import numpy as np
import pytest
import ufl

import meshes
from rheo.fe import conditions
from rheo.fe.backend import dolfinx
from rheo.core.errors import SolverError
from rheo.fe.meridional import Meridional, MeridionalProblem
from rheo.fe.mixed import StokesFluidity

R_IN, R_OUT, DEPTH = 16.44e-3, 23.21e-3, 4.4e-3
GAP = R_OUT - R_IN
D, RHO, P = 0.44e-3, 1050.0, 2000.0
PARAMS = {"mu_s": 0.26, "b": 1.38, "A": 0.401, "mu_I": "linear", "fluidity_bc": "zero_flux"}
U = 0.054


def exact(r, z, lib):
    """Divergence-free meridional flow from a stream function, a swirl, a
    non-lithostatic pressure and a zero-flux fluidity."""
    sr, sz = (r - R_IN) / GAP, z / DEPTH
    A = 0.2 * U * GAP * R_IN
    f, fp = sr**2 * (1 - sr) ** 2, 2 * sr * (1 - sr) * (1 - 2 * sr)
    h, hp = sz**2 * (1 - sz) ** 2, 2 * sz * (1 - sz) * (1 - 2 * sz)
    u = (-A * f * hp / DEPTH / r, A * fp * h / GAP / r, U * (1 - sr) ** 2 * (1 + 0.2 * sz * (1 - sz)))
    p = P * (1 + 0.3 * sr * sz + 0.2 * lib.cos(np.pi * sz))
    g = 30.0 * (2 + lib.cos(np.pi * sr) * lib.cos(np.pi * sz))
    return u, p, g


def mms_errors(n):
    tm = meshes.axisymmetric(R_IN, R_OUT, DEPTH, GAP / n)
    x = ufl.SpatialCoordinate(tm.mesh)
    u, p, g = exact(x[0], x[1], ufl)
    bcs = [(tag, i, (lambda X, i=i: exact(X[0], X[1], np)[0][i]))
           for tag in ("inner_wall", "outer_wall", "base") for i in range(3)]   # top: traction
    prob = StokesFluidity(tm, Meridional(), "cooperative", PARAMS, d=D, rho_s=RHO, p_ref=P, L=DEPTH,
                          U_ref=U, dirichlet=bcs, exact=(ufl.as_vector(u), p, g), eps=1e-12)
    ex = lambda X: exact(X[0], X[1], np)                                    # noqa: E731
    prob.set_state(u=lambda X: 0.9 * np.vstack(ex(X)[0]), p=lambda X: 1.05 * ex(X)[1],
                   ell=lambda X: np.log(1.1 * ex(X)[2] / prob.g_star))
    ok, hist = prob.newton()
    assert ok, hist
    uh, ph, ell = ufl.split(prob.w)
    dx = ufl.Measure("dx", domain=tm.mesh, metadata={"quadrature_degree": 10})
    norm = lambda f: np.sqrt(dolfinx.fem.assemble_scalar(dolfinx.fem.form(f * x[0] * dx)))  # noqa: E731
    du = U * uh - ufl.as_vector(u)
    return norm(ufl.inner(du, du)), norm((P * ph - p) ** 2), norm((prob.g_star * ufl.exp(ell) - g) ** 2)


def test_manufactured_rates_taylor_hood():
    """P2 velocity ~3, P1 pressure ~2, P2 fluidity ~3 (observed 3.5-3.8, 1.9, 2.9-4.2)."""
    errs = np.array([mms_errors(n) for n in (4, 8, 16)])
    rates = np.log2(errs[:-1] / errs[1:])
    assert np.all(rates[:, 0] > 2.7) and np.all(rates[:, 1] > 1.7) and np.all(rates[:, 2] > 2.5), (errs, rates)


def _seed(n=8, gravity=0.0, p_top=P, model="cooperative", **kw):
    tm = meshes.axisymmetric(R_IN, R_OUT, DEPTH, GAP / n)
    load = conditions.Load(p_top, DEPTH, RHO, gravity=gravity)
    walls = conditions.Walls({"inner_wall": U / R_IN, "outer_wall": 0.0})
    params = PARAMS if model == "cooperative" else {k: PARAMS[k] for k in ("mu_s", "b", "mu_I")}
    return MeridionalProblem(tm, model, params, d=D, load=load, walls=walls, U_ref=U, **kw)


def _perturb(mp):
    """Move the state well away from the swirl start (meridional flow, 20 %
    pressure and, for the nonlocal model, swirl and flat fluidity) so that
    Newton has to find the solution.  The local law (eps = 1e-4) keeps the
    swirl: from a distorted swirl its Newton needs continuation in eps."""
    s = lambda X: np.sin(np.pi * (X[0] - R_IN) / GAP) * np.sin(np.pi * X[1] / DEPTH)   # noqa: E731
    mp.w.sub(0).sub(0).interpolate(lambda X: 0.1 * s(X))
    mp.w.sub(0).sub(1).interpolate(lambda X: 0.05 * np.sin(np.pi * X[1] / DEPTH) ** 2)
    mp.w.sub(1).interpolate(lambda X: (mp.load(X[1]) * 1.2 + 0.1 * mp.load.p_ref * X[0] / R_OUT) / mp.p_ref)
    if mp.model == "cooperative":
        mp.w.sub(0).sub(2).interpolate(lambda X: np.exp(-(X[0] - R_IN) / 2e-3))
        mp.w.sub(2).interpolate(lambda X: 0 * X[0] + np.log(30.0 / mp.g_star))
    mp.w.x.scatter_forward()


def _check_swirl_is_the_solution(mp):
    mp.swirl_start()
    u_sw = mp.w.sub(0).sub(2).collapse().x.array.copy()
    ell_sw = mp.w.sub(2).collapse().x.array.copy() if mp.model == "cooperative" else None
    _perturb(mp)
    ok, hist = mp.newton()
    assert ok and len(hist) > 3, hist
    sec = mp.secondary()
    assert sec["u_r"] < 1e-10 * U and sec["u_z"] < 1e-10 * U, sec
    assert sec["dp"] < 1e-8 * mp.load.p_ref, sec                     # p == lithostatic
    u_full = mp.w.sub(0).sub(2).collapse().x.array
    assert np.max(np.abs(u_full - u_sw)) < 1e-7 * U
    if ell_sw is not None:       # g where the material creeps (g > 1e-6 g*) to 1e-6
        ell = mp.w.sub(2).collapse().x.array
        creep = ell_sw > np.log(1e-6)
        assert np.max(np.abs(ell[creep] - ell_sw[creep])) < 1e-6


def test_without_inertia_swirl_is_exact_seed_with_lid():
    _check_swirl_is_the_solution(_seed())


def test_without_inertia_swirl_is_exact_gravity_free_surface():
    _check_swirl_is_the_solution(_seed(n=6, gravity=9.81, p_top=0.0))


def test_local_model_swirl_is_exact():
    _check_swirl_is_the_solution(_seed(n=6, model="local"))


def test_solve_from_rest_and_pressure_floor_insensitivity():
    """Free surface: p -> 0 at the top; the floor eps_p p_ref changes v by
    ~eps_p^2 (1e-2 -> 1e-3 changes it ~100x more than 1e-3 -> 1e-4)."""
    vs = []
    for eps_p in (1e-2, 1e-3, 1e-4):
        mp = _seed(n=6, gravity=9.81, p_top=0.0, eps_p=eps_p)
        mp.solve()
        vs.append(mp.w.sub(0).sub(2).collapse().x.array * U)
    d1, d2 = np.max(np.abs(vs[0] - vs[1])), np.max(np.abs(vs[1] - vs[2]))
    assert d2 < 1e-4 * U and d1 > 10 * d2, (d1, d2)


def test_inertia_secondary_flow_scaling():
    """Centrifugal forcing ~ rho U^2 (the pressure perturbation scales as U^2);
    the meridional speed scales as U^3 (|u_sec|/U ~ U^2) because the
    viscosity p/g ~ p/gammadot falls as 1/U in the quasi-static regime."""
    out = []
    for u in (0.017, 0.054):
        tm = meshes.axisymmetric(R_IN, R_OUT, DEPTH, GAP / 6)
        mp = MeridionalProblem(tm, "cooperative", PARAMS, d=D, load=conditions.Load(P, DEPTH, RHO),
                               walls=conditions.Walls({"inner_wall": u / R_IN, "outer_wall": 0.0}),
                               U_ref=u, inertia=True)
        mp.solve()
        out.append(mp.secondary())
    k = np.log(0.054 / 0.017)
    slope_u = np.log(out[1]["u_z"] / out[0]["u_z"]) / k
    slope_p = np.log(out[1]["dp"] / out[0]["dp"]) / k
    assert out[0]["u_z"] > 1e-12 and 2.8 < slope_u < 3.3 and 1.9 < slope_p < 2.2, (out, slope_u, slope_p)


def test_non_convergence_raises_with_history(monkeypatch):
    mp = _seed(n=4)

    def failing(label):
        mp.history.append((label, [1.0, 0.5]))
        return False, [1.0, 0.5]

    mp.swirl_start()
    monkeypatch.setattr(mp, "swirl_start", lambda verbose=False: None)
    monkeypatch.setattr(mp.driver, "step", failing)
    with pytest.raises(SolverError, match=r"residual history: \[1.000e\+00, 5.000e-01\]"):
        mp.solve(max_steps=2)


def test_clear_errors():
    tm = meshes.axisymmetric(R_IN, R_OUT, DEPTH, GAP / 4)
    kw = dict(d=D, load=conditions.Load(P, DEPTH, RHO), walls=conditions.Walls({"inner_wall": 1.0}), U_ref=U)
    with pytest.raises(ValueError, match="degree"):
        MeridionalProblem(tm, "cooperative", PARAMS, degree=1, **kw)
    with pytest.raises(ValueError, match="zero_flux"):
        MeridionalProblem(tm, "cooperative", {**PARAMS, "fluidity_bc": "zero"}, **kw)
    with pytest.raises(ValueError, match="model"):
        MeridionalProblem(tm, "bocquet", PARAMS, **kw)
