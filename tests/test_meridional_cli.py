"""Scene and CLI route to the full r-z Taylor-Hood solver (rheo.fe.meridional):
[numerics] solver = "meridional" and inertia, the solver choice and its
reason, refused combinations, and `rheo solve` outputs against the swirl-only
r-z route."""
import tomllib

import numpy as np
import pytest

from rheo import cli
from rheo.core import scene
from rheo.solvers.base import choose as choose_solver
from rheo.core.profile import Profile
from rheo.core.errors import SceneError

U = 0.054
# the seed cell (rheo/scenes/couette_seed.toml) at half depth on a coarse mesh
SEED = f"""
[scene]
name = "seed_coarse"
[geometry]
r_in = 16.44e-3
r_out = 23.21e-3
depth = 4.4e-3
[material]
d = 0.44e-3
rho_s = 1050.0
[loading]
p = 2000.0
U = {U}
[model]
name = "cooperative"
mu_s = 0.26
b = 1.38
A = 0.401
fluidity_bc = "zero_flux"
[numerics]
h = 1.2e-3
"""


def _scene(**numerics):
    data = tomllib.loads(SEED)
    data["numerics"].update(numerics)
    return scene.parse(data)


def _run(tmp_path, name, **numerics):
    lines = "".join(f"{k} = {v!r}\n".replace("True", "true").replace("False", "false")
                    .replace("'", '"') for k, v in numerics.items())
    path = tmp_path / f"{name}.toml"
    path.write_text(SEED + lines)
    out = tmp_path / name
    assert cli.main(["solve", str(path), "--out", str(out)]) == 0
    return out


def test_choose_solver_meridional_and_why():
    kind, why = choose_solver(_scene(inertia=True))
    assert kind == "meridional" and "full r-z Taylor-Hood solve: inertia = true" in why
    kind, why = choose_solver(_scene(solver="meridional"))
    assert (kind, why) == ("meridional", "[numerics] solver = 'meridional'")
    kind, why = choose_solver(_scene(solver="meridional", inertia=True))
    assert kind == "meridional" and "inertia = true" in why
    assert choose_solver(_scene())[0] == "radial"              # the default is untouched
    assert choose_solver(_scene(inertia=False))[0] == "radial"
    assert _scene().numerics.inertia is False


@pytest.mark.parametrize("solver", ["radial", "annulus", "axisymmetric", "planar"])
def test_inertia_with_a_swirl_or_stokes_solver_is_refused(solver):
    with pytest.raises(SceneError) as err:
        _scene(inertia=True, solver=solver)
    msg = str(err.value)
    for w in ("[numerics] inertia = true", f"solver = {solver!r}", "allowed: solver = 'auto' or 'meridional'"):
        assert w in msg, msg
    assert ("meridional flow" if solver != "planar" else "Stokes") in msg


def test_bad_inertia_values_and_combinations():
    with pytest.raises(SceneError, match=r"\[numerics\] inertia = 'yes': wrong type str, allowed: true or false"):
        _scene(inertia="yes")
    with pytest.raises(SceneError, match=r"\[numerics\] inertia = 1: wrong type int"):
        _scene(inertia=1)
    with pytest.raises(SceneError, match=r"solver = 'rz'.*meridional"):
        _scene(solver="rz")
    with pytest.raises(SceneError, match=r"--dim 1: \[numerics\] inertia = true needs the full r-z"):
        choose_solver(_scene(inertia=True), dim=1)
    with pytest.raises(SceneError, match=r"--dim 2: \[numerics\] solver = 'meridional'"):
        choose_solver(_scene(solver="meridional"), dim=2)
    data = tomllib.loads(SEED)
    del data["geometry"]["depth"]
    data["numerics"]["inertia"] = True
    with pytest.raises(SceneError, match=r"inertia = true: the full r-z solver needs \[geometry\] depth"):
        scene.parse(data)
    data["geometry"].update(depth=4.4e-3, eccentricity=1e-3)
    with pytest.raises(SceneError, match=r"inertia = true: not with \[geometry\] eccentricity"):
        scene.parse(data)


@pytest.fixture(scope="module")
def swirl_route(tmp_path_factory):
    return _run(tmp_path_factory.mktemp("rz"), "swirl", solver="axisymmetric")


def test_solve_meridional_without_inertia_matches_swirl_route(swirl_route, tmp_path, capsys):
    out = _run(tmp_path, "meridional", solver="meridional")
    printed = capsys.readouterr().out
    assert "[numerics] solver = 'meridional'" in printed and "secondary flow" in printed
    for name in ("profile.csv", "profile.png", "rz.csv", "rz_v.png", "fields.xdmf"):
        assert (out / name).stat().st_size > 0, name
    ref, prof = Profile.read_csv(swirl_route / "profile.csv"), Profile.read_csv(out / "profile.csv")
    assert np.allclose(prof.r, ref.r)
    assert np.max(np.abs(prof["v"] - ref["v"])) < 1e-7 * U       # observed 4e-10 m/s (pressure floor)
    assert prof["v"][0] == pytest.approx(U, rel=1e-8)
    assert prof.meta["mu_i"] == pytest.approx(ref.meta["mu_i"], rel=1e-6)
    assert prof.meta["solver"].startswith("full r-z Taylor-Hood") and prof.meta["inertia"] is False
    assert prof.units["v_r"] == "m/s" and prof.units["p"] == "Pa"
    # without inertia the swirl solution is exact: no meridional flow, lithostatic p
    assert prof.meta["u_sec_max"] < 1e-12 * U and prof.meta["dp_max"] < 1e-8 * 2000.0
    assert np.max(np.abs(prof["p"] - 2000.0)) < 1e-6 * 2000.0
    rz = Profile.read_csv(out / "rz.csv", coords=("r", "z"))
    assert {"v_r", "v_z", "v", "p"} <= set(rz.fields) and "u_sec_max" in rz.meta
    assert "<Attribute" in (out / "fields.xdmf").read_text() and 'Name="v_z"' in (out / "fields.xdmf").read_text()


def test_solve_with_inertia_reports_secondary_flow(swirl_route, tmp_path, capsys):
    out = _run(tmp_path, "inertia", inertia=True)
    assert "full r-z Taylor-Hood solve: inertia = true" in capsys.readouterr().out
    prof = Profile.read_csv(out / "profile.csv")
    ref = Profile.read_csv(swirl_route / "profile.csv")
    assert prof.meta["inertia"] is True
    sec = prof.meta["secondary"]
    # centrifugal forcing rho U^2 ~ 3 Pa: observed |(u_r, u_z)| = 1.9e-7 m/s, dp = 0.05 Pa
    assert 1e-9 < prof.meta["u_sec_max"] < 1e-4 * U, sec
    assert 1e-3 < prof.meta["dp_max"] < 1.0, sec
    assert prof.meta["u_sec_max"] == pytest.approx(max(sec["u_r"], sec["u_z"]), rel=0.5)
    rz = Profile.read_csv(out / "rz.csv", coords=("r", "z"))
    assert np.max(np.abs(rz["v_z"])) > 0.1 * sec["u_z"]
    # a weak secondary flow: the swirl changes little but does change
    dv = np.max(np.abs(prof["v"] - ref["v"]))
    assert 1e-9 < dv < 1e-3 * U, dv
