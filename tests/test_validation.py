"""Fitting and FE-vs-DEM validation (issue 6): known parameters are recovered
from synthetic profiles made by the FE solver with noise, far starts converge
or fail loudly, and bad input gets a clear error."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rheo.core.profile import Profile
from validation import data as vdata, fits
from validation.cli import cli_validate
from validation.data import CGData, DataError
from validation.fitting import FitError
from validation.models import NonlocalModel, bocquet_sqrt_T
from validation.validate import validate

ROOT = Path(__file__).resolve().parents[1]
U054 = ROOT / "validation/dem_reference/reference/reference_U054"
R_IN, R_OUT, D, RHO, P = 6.22e-3, 12.82e-3, 0.44e-3, 1050.0, 1800.0
TRUE_COOP = {"A": 0.45, "b": 1.5, "mu_i": 0.40}
TRUE_BOCQ = {"r_w": 0.8e-3, "delta_B": 1.4e-3, "sqrt_T0": 0.017}
MU_S = 0.26


def _skeleton(n=40):
    r = R_IN + (np.arange(n) + 0.5) * (R_OUT - R_IN) / n
    f = {k: np.ones(n) for k in vdata.REQUIRED}
    prof = Profile({"r": r}, f)
    return CGData("synthetic", prof, 0.05, R_IN, R_OUT, D, RHO)


def synthetic(noise=0.02, n_batches=10, seed=0, bc="zero"):
    """A CG-like data set from the FE cooperative solution and the Bocquet
    temperature profile, with multiplicative noise per batch."""
    d = _skeleton()
    nl = NonlocalModel(d, "cooperative", P, fluidity_bc=bc, mu_s=MU_S)
    exact = nl.fields(mu_s=MU_S, **TRUE_COOP)
    exact["T"] = bocquet_sqrt_T(d, **TRUE_BOCQ) ** 2
    exact.update(p=np.full(d.r.size, P), phi=np.full(d.r.size, 0.6))
    exact["tau"] = exact["mu"] * P
    exact["sigma_rt"] = -exact["tau"]           # simple shear: sqrt(J2) = |sigma_rt|
    keys = (*vdata.REQUIRED, "sigma_rt")
    rng = np.random.default_rng(seed)
    batches = []
    for _ in range(n_batches):
        b = {k: v * (1 + noise * rng.standard_normal(v.size)) if k in ("g", "I", "T", "v", "gammadot") else v.copy()
             for k, v in exact.items() if k in keys}
        batches.append(b)
    mean = {k: np.mean([b[k] for b in batches], axis=0) for k in keys}
    se = {f"{k}_se": np.std([b[k] for b in batches], axis=0, ddof=1) / np.sqrt(n_batches) for k in vdata.REQUIRED}
    prof = Profile({"r": d.r}, {**mean, **se})
    out = CGData("synthetic", prof, 0.05, R_IN, R_OUT, D, RHO, batches=batches)
    return out, exact


@pytest.fixture(scope="module")
def syn():
    return synthetic()


def test_cooperative_fit_recovers_known_parameters(syn):
    data, _ = syn
    mask = vdata.region_mask(data, "1:13")
    f = fits.fit_cooperative(data, mask, MU_S, n_boot=30)
    for name, true in TRUE_COOP.items():
        lo, hi = f.interval[name]
        assert lo <= true <= hi, (name, true, f.interval[name])
        assert abs(f.values[name] - true) < 4 * f.se[f.names.index(name)], (name, f.summary())


def test_gradient_expansion_fit_recovers_its_own_solution():
    d = _skeleton()
    ge = NonlocalModel(d, "gradient_expansion", P, mu_s=MU_S)
    true = {"b": 1.2, "nu_l": 0.25, "mu_i": 0.42}
    I = ge.solve(mu_s=MU_S, **true)
    rng = np.random.default_rng(3)
    flds = {k: np.ones(d.r.size) for k in vdata.REQUIRED}
    flds.update(I=I * (1 + 0.01 * rng.standard_normal(I.size)), p=np.full(I.size, P),
                tau=P * 0.42 * (R_IN / d.r) ** 2)
    data = CGData("ge", Profile({"r": d.r}, flds), 0.05, R_IN, R_OUT, D, RHO)
    mask = vdata.region_mask(data, "0.5:14.5")
    f = fits.fit_gradient(data, mask, MU_S, b=true["b"])
    for name in ("nu_l", "mu_i"):
        assert abs(f.values[name] - true[name]) < 4 * f.se[f.names.index(name)] + 1e-4, f.summary()


def test_bocquet_and_beta_recovered(syn):
    data, _ = syn
    f = fits.fit_bocquet(data, np.ones(data.r.size, bool), n_boot=30)
    for name, true in TRUE_BOCQ.items():
        lo, hi = f.interval[name]
        assert lo <= true <= hi, (name, true, f.interval[name])
    # exact power law sqrt T ~ gammadot^s with beta = 1.3 -> s = 1/(2 beta - 1)
    d = _skeleton()
    gd = np.geomspace(30, 0.003, d.r.size)
    d.profile.fields["gammadot"] = gd
    d.profile.fields["T"] = (gd ** (1 / (2 * 1.3 - 1))) ** 2 * 1e-5
    b = fits.fit_beta(d)
    assert b["beta"] == pytest.approx(1.3, rel=1e-9)
    assert b["breaks_at"] is None


def test_mu_s_from_the_divergence_of_xi():
    """Below yield lap g / g = (mu_s - mu)/(A d)^2 exactly, so the estimate
    recovers mu_s and A from a noise-free FE profile (zero-flux walls keep the
    sub-yield branch free of wall curvature)."""
    data, exact = synthetic(noise=0.0, n_batches=2, bc="zero_flux")
    est = fits.estimate_mu_s(data, vdata.region_mask(data, "1:14"))
    assert est["mu_s"] == pytest.approx(MU_S, abs=0.01)
    assert est["A"] == pytest.approx(TRUE_COOP["A"], rel=0.1)


def test_far_start_converges_or_fails_loudly(syn):
    data, _ = syn
    mask = vdata.region_mask(data, "1:13")
    good = fits.fit_cooperative(data, mask, MU_S)
    for x0 in ([4.0, 50.0, 1.5], [0.03, 0.02, MU_S + 2e-4]):
        try:
            f = fits.fit_cooperative(data, mask, MU_S, x0=x0)
        except FitError as err:
            assert "cooperative" in str(err)
            continue
        np.testing.assert_allclose(f.x, good.x, rtol=1e-3)


def test_log_objective_on_dem_runs_b_onto_its_bound():
    """Recorded findings on the DEM data (corrected stresses, |sigma_rt|/p):
    a log objective trades the peak for the tail and drives b to its bound
    (a FitError); the linear objective (the seed's) gives an interior optimum
    with A near the seed's 0.40, but a free mu_i lands well above the
    momentum balance (the model bends mu_i to match the shape of g), which is
    why validate holds mu_i at the measured value by default."""
    data = vdata.load(U054)
    mask = vdata.torque_region(data)
    with pytest.raises(FitError, match="bound of b"):
        fits.fit_cooperative(data, mask, 0.23, objective="log")
    f = fits.fit_cooperative(data, mask, 0.23)
    assert 0.3 < f.values["A"] < 0.7
    assert f.values["mu_i"] > 1.05 * fits.measured_mu_i(data, mask)
    held = fits.fit_cooperative(data, mask, 0.23, mu_i="measured")
    assert held.params["mu_i"] == pytest.approx(fits.measured_mu_i(data, mask), rel=1e-12)
    assert "mu_i" not in held.names


def test_pipeline_and_report(tmp_path, syn):
    data, _ = syn
    real = vdata.load(U054)
    val = validate([real, data], region=None, n_boot=4, log=lambda s: None)
    assert val.joint is not None and set(val.results[0].fits) == {"local", "bocquet", "gradient_expansion",
                                                                  "cooperative"}
    from validation import report
    out = report.write(val, tmp_path / "rep")
    text = (out / "report.md").read_text()
    for word in ("cooperative", "gradient expansion", "Bocquet", "local mu(I)", "Joint cooperative fit"):
        assert word in text
    for name in ("params.csv", "metrics.csv", "cooperative.png", "stress_ratio.png", "F_phi.png", "xi_mu.png"):
        assert (out / name).stat().st_size > 0
    # the fitted scene runs with the foundation's solver and reproduces the fit
    from rheo.core import scene as scenes
    from rheo.solvers.radial import RadialSolver
    sc = scenes.load(out / "fitted" / "reference_U054_cooperative.toml")
    prof = RadialSolver(sc).solve(mu_i=sc.loading.mu_i).profile
    g_fit = val.results[0].predicted["cooperative"]["g"]
    np.testing.assert_allclose(np.interp(real.r, prof.r, prof["g"]), g_fit, rtol=2e-3, atol=1e-3 * g_fit.max())


# ------------------------------------------------------------- bad input
def _write(tmp_path, prof):
    path = tmp_path / "cg_profile.csv"
    prof.to_csv(path)
    return path


def test_missing_column_is_named(tmp_path):
    data, _ = synthetic(noise=0.0, n_batches=2)
    f = dict(data.profile.fields)
    f.pop("g")
    path = _write(tmp_path, Profile({"r": data.r}, f, meta={"U": 0.05, "r_in": R_IN, "r_out": R_OUT,
                                                           "d": D, "rho_s": RHO}))
    with pytest.raises(DataError, match="missing column.*g"):
        vdata.load(path)


def test_wrong_units_named(tmp_path):
    data, _ = synthetic(noise=0.0, n_batches=2)
    prof = Profile({"r": data.r}, dict(data.profile.fields), units={"v": "mm/s"},
                   meta={"U": 0.05, "r_in": R_IN, "r_out": R_OUT, "d": D, "rho_s": RHO})
    with pytest.raises(DataError, match=r"'v' is in \[mm/s\], allowed: \[m/s\]"):
        vdata.load(_write(tmp_path, prof))


def test_missing_context_and_empty_region(tmp_path):
    data, _ = synthetic(noise=0.0, n_batches=2)
    path = _write(tmp_path, Profile({"r": data.r}, dict(data.profile.fields), meta={"d": D, "rho_s": RHO}))
    with pytest.raises(DataError, match="no 'U'"):
        vdata.load(path)
    with pytest.raises(DataError, match="points of synthetic inside"):
        vdata.region_mask(data, "20:30")
    with pytest.raises(DataError, match="allowed 'auto' or 'a:b'"):
        vdata.region_mask(data, "inner")


def test_cli_reports_bad_input(tmp_path, capsys):
    assert cli_validate([str(tmp_path / "nothing.csv"), "--out", str(tmp_path / "o")]) == 2
    assert "no such file" in capsys.readouterr().err
    assert cli_validate([str(U054), "--region", "40:50", "--out", str(tmp_path / "o")]) == 2
    assert "need >= 5" in capsys.readouterr().err


def test_rheo_validate_command(tmp_path, capsys):
    from rheo.cli import main
    out = tmp_path / "v"
    assert main(["validate", str(U054), "--models", "cooperative", "bocquet", "--bootstrap", "0",
                 "--out", str(out)]) == 0
    assert "report written" in capsys.readouterr().out
    params = (out / "params.csv").read_text()
    assert params.startswith("# command: rheo validate") and "reference_U054" in params


@pytest.mark.parametrize("edit, message", [
    (lambda f, m: f["r"].__setitem__(3, np.nan), "column 'r' has 1 non-finite"),
    (lambda f, m: m.__setitem__("U", "fast"), "U = 'fast' in the metadata"),
    (lambda f, m: f["v"].__setitem__(slice(None), 0.0), "zero everywhere"),
])
def test_hostile_profiles_get_named_errors(tmp_path, edit, message):
    """Issue 12: NaN radii, a non-numeric U and a flat velocity profile used to
    give nan metrics, a TypeError and a KeyError; now named errors."""
    data, _ = synthetic(noise=0.0, n_batches=2)
    fields = {k: np.array(v, float) for k, v in data.profile.fields.items()}
    coords = {"r": np.array(data.r, float)}
    meta = {"U": 0.05, "r_in": R_IN, "r_out": R_OUT, "d": D, "rho_s": RHO}
    edit({**fields, "r": coords["r"]}, meta)
    path = _write(tmp_path, Profile(coords, fields, meta=meta))
    with pytest.raises(DataError, match=message):
        vdata.load(path)


@pytest.mark.parametrize("flag", [["--mu-s", "2"], ["--mu-s", "nan"], ["--U", "-1"]])
def test_cli_refuses_bad_numbers(tmp_path, capsys, flag):
    assert cli_validate([str(U054), *flag, "--out", str(tmp_path / "o")]) == 2
    assert "allowed" in capsys.readouterr().err
