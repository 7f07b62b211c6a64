"""Bocquet two-region model: closed form against FE solutions of eq. 7.8."""
import numpy as np
import pytest

from rheo.fe import bocquet as fe_bocquet
from rheo.laws import bocquet
from rheo import laws as law
from rheo.solvers import radial

R_IN, R_OUT = 16.44e-3, 23.21e-3
H, XW, DB, S0 = R_OUT - R_IN, 1.91e-3, 1.28e-3, 0.02


@pytest.mark.parametrize("degree", [1, 2])
def test_fe_planar_matches_closed_form_with_optimal_rate(degree):
    errors = []
    for cells in (8, 16, 32):
        x, s, _ = fe_bocquet.sqrt_T_fe(R_IN + XW, R_OUT, DB, S0, cells=cells, degree=degree)
        exact = law.bocquet_sqrt_T(x - R_IN, H, XW, DB, S0)
        errors.append(np.max(np.abs(s - exact)) / S0)
    rates = np.log2(np.array(errors[:-1]) / errors[1:])
    assert errors[-1] < (1e-3 if degree == 1 else 1e-5)
    assert rates[-1] > degree + 0.8, (errors, rates)


def test_fe_cylindrical_matches_bessel_solution():
    x, s, _ = fe_bocquet.sqrt_T_fe(R_IN + XW, R_OUT, DB, S0, cells=64, degree=3, geometry="cylindrical")
    exact = bocquet.sqrt_T_cylindrical(x, R_IN + XW, R_OUT, DB, S0)
    assert np.max(np.abs(s - exact)) < 1e-9 * S0
    planar = law.bocquet_sqrt_T(x - R_IN, H, XW, DB, S0)
    assert np.max(np.abs(planar - exact)) > 1e-3 * S0     # curvature is visible


def test_profile_imposed_U_and_mu_i_agree(seed_scene):
    params = dict(r_w=XW, delta_B=DB, beta=1.24, T0=S0**2, eta0=1.0, e_n=0.9, phi=0.6)
    sc = seed_scene.with_model("bocquet", **params)
    solver = radial.RadialSolver(sc)
    by_U = solver.solve(U=0.054).profile
    assert by_U["v"][0] == pytest.approx(0.054, rel=1e-12)
    by_mu = solver.solve(mu_i=by_U.meta["mu_i"]).profile
    assert np.allclose(by_mu["v"], by_U["v"], rtol=1e-10, atol=1e-14)
    assert by_U["T"][0] == pytest.approx(S0**2) and np.all(np.diff(by_U["T"]) <= 1e-18)
    assert by_U["v_planar"][0] == pytest.approx(0.054)
    # shear rate ~ (r_in/r)^2 (T/T0)^(beta - 1/2)
    r, T = by_U.r, by_U["T"]
    ratio = by_U["gammadot"] / ((R_IN / r) ** 2 * (T / S0**2) ** (1.24 - 0.5))
    assert np.allclose(ratio, ratio[0], rtol=1e-10)


def test_without_T0_reports_relative_temperature(seed_scene):
    sc = seed_scene.with_model("bocquet", r_w=XW, delta_B=DB, beta=1.24)
    prof = radial.RadialSolver(sc).solve(U=0.017).profile
    assert "T" not in prof.fields and prof.units["sqrt_T_rel"] == "1"
