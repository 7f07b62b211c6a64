"""Constitutive laws: inverses, limits, and the seed's errata done right."""
import numpy as np
import pytest
import ufl

from rheo import laws as law
from rheo.laws import couette as kinematics

MU_S, B, DMU, I0 = 0.26, 1.38, 0.3, 0.28
D, RHO, P = 0.44e-3, 1050.0, 2000.0


def test_linear_and_jop_inverses_round_trip():
    I = np.logspace(-6, 1, 50)
    assert np.allclose(law.I_local_linear(law.mu_linear(I, MU_S, B), MU_S, B), I, rtol=1e-12)
    assert np.allclose(law.I_local_jop(law.mu_jop(I, MU_S, DMU, I0), MU_S, DMU, I0), I, rtol=1e-9)


def test_jop_matches_seed_form_7_15_and_7_20():
    I = np.logspace(-4, 1, 20)
    assert np.allclose(law.mu_jop(I, MU_S, DMU, I0), MU_S + DMU / (I0 / I + 1))
    mu = law.mu_jop(I, MU_S, DMU, I0)
    g_seed = I0 * np.sqrt(P / (RHO * D**2)) / (mu * (DMU / (mu - MU_S) - 1))     # eq. 7.20
    params = {"mu_I": "jop", "mu_s": MU_S, "dmu": DMU, "I0": I0}
    assert np.allclose(law.g_local(mu, P, RHO, D, params), g_seed, rtol=1e-10)


def test_g_local_linear_matches_seed_7_19_and_vanishes_below_yield():
    mu = np.linspace(0.1, 0.6, 101)
    g = law.g_local(mu, P, RHO, D, {"mu_s": MU_S, "b": B})
    seed = np.where(mu > MU_S, I0 * np.sqrt(P / (RHO * D**2)) * (mu - MU_S) / ((B * I0) * mu), 0.0)
    assert np.allclose(g, seed, rtol=1e-12)
    assert np.all(g[mu <= MU_S] == 0) and np.all(np.isfinite(g))


def test_g_local_continuous_at_yield_no_nan():
    mu = MU_S * (1 + np.array([-1e-15, 0.0, 1e-15, 1e-12]))
    g = law.g_local(mu, P, RHO, D, {"mu_s": MU_S, "b": B})
    assert np.all(np.isfinite(g)) and np.all(g >= 0) and g.max() < 1e-8


def test_jop_saturation_is_a_clear_error():
    with pytest.raises(ValueError, match="saturation"):
        law.I_local_jop(np.array([0.3, MU_S + DMU]), MU_S, DMU, I0)
    near = law.I_local_jop(MU_S + DMU * (1 - 1e-9), MU_S, DMU, I0)
    assert np.isfinite(near) and near > 1e7


def test_inverse_xi_squared_is_finite_at_mu_s_and_capped_form():
    mu = np.array([MU_S, MU_S + 1e-3, MU_S - 1e-3])
    k = law.inv_xi_squared(mu, MU_S, 0.4, D)
    assert k[0] == 0 and np.allclose(k[1:], 1e-3 / (0.4 * D) ** 2)
    xi = law.cooperativity_length(mu, MU_S, 0.4, D)
    assert np.isinf(xi[0]) and np.allclose(xi[1:], 0.4 * D / np.sqrt(1e-3))
    capped = law.cooperativity_length(mu, MU_S, 0.4, D, xi_max=10 * D)
    assert np.all(capped <= 10 * D * (1 + 1e-12))


def test_functions_build_ufl_expressions():
    mesh_free = ufl.variable(ufl.as_ufl(0.3))
    expr = law.g_local(mesh_free, P, RHO, D, {"mu_s": MU_S, "b": B})
    assert isinstance(expr, ufl.core.expr.Expr)


def test_inertial_number_round_trip():
    gd = np.array([0.1, 10.0, 300.0])
    assert np.allclose(law.shear_rate_from_I(law.inertial_number(gd, D, P, RHO), D, P, RHO), gd)


def test_zhang_kamrin_F_limits():
    phi = np.array([0.5, 0.58, 0.62])
    F = law.zhang_kamrin_F(phi)
    assert F[0] > F[1] > F[2] > 0
    assert F[1] == pytest.approx(np.sqrt(1.54e-4) / 0.048)


def test_bocquet_sqrt_T_solves_7_8_and_seed_7_9_as_printed_does_not():
    """Seed erratum: eq. 7.9 prints cosh(H - r/dB)/(H - r_w/dB).  The
    corrected cosh((H-x)/dB)/cosh((H-x_w)/dB) satisfies s'' = s/dB^2, s(x_w) =
    sqrt(T0) and s'(H) = 0; the printed form is not even dimensionally
    consistent (H in m minus r/dB dimensionless) and fails s(x_w) = sqrt(T0)."""
    H, xw, dB, s0 = 6.77e-3, 1.9e-3, 1.28e-3, 0.02
    x = np.linspace(xw, H, 2001)
    s = law.bocquet_sqrt_T(x, H, xw, dB, s0)
    h = x[1] - x[0]
    lap = (s[2:] - 2 * s[1:-1] + s[:-2]) / h**2
    assert np.allclose(lap, s[1:-1] / dB**2, rtol=1e-5)
    assert s[0] == pytest.approx(s0) and abs(s[-1] - s[-2]) / h < 1e-3 * s0 / dB
    printed = s0 * np.cosh(H - x / dB) / (H - xw / dB)
    assert abs(printed[0] - s0) > 0.1 * s0


def test_couette_kinematics_recovers_newtonian_couette_and_planar_differs():
    """Seed erratum: integrating gammadot as if the flow were planar ignores
    gammadot = -r d(omega)/dr.  For Newtonian Couette flow omega = C (1/r^2 -
    1/r_o^2), gammadot = 2C/r^2: Couette kinematics recovers v exactly, the
    planar integral is off by several percent in this cell."""
    ri, ro, C = 16.44e-3, 23.21e-3, 1e-5
    r = np.linspace(ri, ro, 101)
    v_exact = r * C * (1 / r**2 - 1 / ro**2)
    gd = lambda s: 2 * C / s**2
    v, omega = kinematics.couette_velocity(r, gd)
    assert np.allclose(v, v_exact, rtol=1e-12, atol=1e-15)
    v_planar = kinematics.planar_velocity(r, gd)
    assert abs(v_planar[0] / v_exact[0] - 1) > 0.05
    assert np.allclose(kinematics.shear_rate_from_velocity(r, v_exact)[1:-1], gd(r[1:-1]), rtol=1e-3)
