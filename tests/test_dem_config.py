"""[dem] table validation, contact damping and the time-step rule."""
import math

import pytest

from dem import config, contact
from rheo.core import scene
from rheo.core.errors import SceneError

BASE = {
    "geometry": {"r_in": 6.22e-3, "r_out": 12.82e-3, "depth": 2.64e-3},
    "material": {"d": 0.44e-3, "rho_s": 1050.0},
    "loading": {"p": 2000.0, "U": 0.054},
    "model": {"name": "local", "mu_s": 0.26, "b": 1.38},
}


def make(dem=None, **over):
    data = {k: dict(v) for k, v in BASE.items()}
    for table, values in over.items():
        data[table].update(values)
    data["dem"] = {"duration": 1.0, **(dem or {})}
    return scene.parse(data, name="t")


def test_defaults_and_derived_values():
    cfg = config.parse_dem(make())
    assert cfg.contact == "hooke" and cfg.kn == 1e4
    assert cfg.kt == pytest.approx(2 / 7 * 1e4)
    assert cfg.restitution == 0.9 and cfg.friction == 0.1
    assert cfg.wall_friction == 0.1 and cfg.base_friction == 0.0
    assert cfg.gravity is True and cfg.np == 1 and cfg.U == 0.054
    assert cfg.dt_derived
    assert cfg.dt <= 0.2 * cfg.t_c
    assert cfg.dt > 0.18 * cfg.t_c           # rounded down to two digits only
    m = contact.grain_mass(0.44e-3, 1050.0)
    assert cfg.t_c == pytest.approx(math.pi * math.sqrt(m / 2 / 1e4))
    assert cfg.stiffness_ratio == pytest.approx(1e4 / (2000 * 0.44e-3))
    assert any("kn/(p d)" in line for line in cfg.report())


def test_seed_script_damping_gives_e_072_not_09():
    """The seed's text states e = 0.9, but its script's gamman_abs = 3.18e-3 kg/s
    (Hooke, kn = 1e4 N/m, d = 0.44 mm, rho_s = 1050) gives e ~ 0.72."""
    m_eff = contact.effective_mass(*(2 * [float(contact.grain_mass(0.44e-3, 1050.0))]))
    e = contact.restitution_from_damping(3.18e-3, m_eff, 1e4)
    assert e == pytest.approx(0.72, abs=0.01)
    # what e = 0.9 needs instead, and the driver derives it so
    g09 = contact.damping_from_restitution(0.9, m_eff, 1e4)
    assert g09 == pytest.approx(1.03e-3, rel=0.01)
    assert config.parse_dem(make()).gamma_n["gg"] == pytest.approx(g09)


@pytest.mark.parametrize("e", [0.3, 0.72, 0.9, 0.99, 1.0])
def test_restitution_round_trip(e):
    g = contact.damping_from_restitution(e, 2e-8, 1e4)
    assert contact.restitution_from_damping(g, 2e-8, 1e4) == pytest.approx(e)


def test_dt_above_20_percent_refused_with_reason():
    with pytest.raises(SceneError) as err:
        config.parse_dem(make({"dt": 1e-6}))      # the seed's dt: 20.8 % of t_c
    msg = str(err.value)
    assert "[dem] dt = 1e-06" in msg and "20.8 %" in msg and "collision time" in msg
    assert "override" in msg
    cfg = config.parse_dem(make({"dt": 1e-6, "override": True}))
    assert cfg.dt == 1e-6 and not cfg.dt_derived
    assert any("override" in w for w in cfg.warnings)
    assert config.parse_dem(make({"dt": 9e-7})).dt == 9e-7


def test_stiffness_ratio_refused_unless_override():
    with pytest.raises(SceneError, match=r"kn/\(p d\) = 568.2.*allowed: >= 1e\+03"):
        config.parse_dem(make({"kn": 500.0}))
    cfg = config.parse_dem(make({"kn": 500.0, "override": True}))
    assert cfg.stiffness_ratio == pytest.approx(568.18, rel=1e-3)


@pytest.mark.parametrize("dem, pattern", [
    ({"kn2": 1.0}, r"\[dem\] kn2: unknown key, allowed: .*kn"),
    ({"kn": "1e4"}, r"\[dem\] kn = '1e4': wrong type str, allowed: a number"),
    ({"kn": -1.0}, r"\[dem\] kn = -1.0: out of range, allowed: \(0"),
    ({"restitution": 1.5}, r"restitution = 1.5: out of range, allowed: \(0.0, 1.0\]"),
    ({"friction": -0.1}, r"friction = -0.1: out of range"),
    ({"polydispersity": 1.0}, r"polydispersity = 1.0: out of range"),
    ({"gravity": 1}, r"\[dem\] gravity = 1: wrong type int, allowed: true or false"),
    ({"np": 5}, r"\[dem\] np = 5: allowed: 1, 2, 3, 4, 6"),
    ({"np": 2.0}, r"np = 2.0: wrong type float, allowed: an integer"),
    ({"seed": 20000}, r"seed = 20000: must be a prime"),
    ({"contact": "hertz"}, r"\[dem\] contact = 'hertz': allowed: hooke"),
    ({"snapshot_interval": 2.0}, r"snapshot_interval = 2.0: out of range"),
    ({"thermo_interval": 1e-9}, r"thermo_interval = 1e-09: shorter than the time step"),
    ({"plate_vmax": 1e3}, r"plate_vmax = 1000.0: must be below skin/\(2 dt\)"),
    ({"burst": {"interval": 1e-4, "length": 4.5e-3, "period": 0.1, "what": 1}},
     r"\[dem.burst\] what: unknown key"),
    ({"burst": {"interval": 1e-2, "length": 4.5e-3}}, r"interval = 0.01: must not exceed length"),
    ({"burst": {"interval": 1e-4, "length": 4.5e-3, "slab": {"axis": "r", "lo": 0, "hi": 1}}},
     r"\[dem.burst.slab\] axis = 'r': allowed: x, y, z"),
    ({"burst": 3}, r"\[dem\] burst = 3: must be a table"),
])
def test_bad_values_name_key_value_and_range(dem, pattern):
    with pytest.raises(SceneError, match=pattern):
        config.parse_dem(make(dem))


def test_duration_required():
    sc = make()
    sc.dem.pop("duration")
    with pytest.raises(SceneError, match=r"\[dem\] duration: missing \(required\)"):
        config.parse_dem(sc)


def test_speed_choice():
    sc = make(loading={"U": [0.017, 0.054, 0.17]})
    with pytest.raises(SceneError, match="several speeds; choose one"):
        config.parse_dem(sc)
    assert config.parse_dem(sc, speed=2).U == 0.17
    with pytest.raises(SceneError, match="speed index 3: out of range"):
        config.parse_dem(sc, speed=3)
    data = {k: dict(v) for k, v in BASE.items()}
    data["loading"] = {"p": 2000.0, "mu_i": 0.4}
    data["dem"] = {"duration": 1.0}
    with pytest.raises(SceneError, match="imposes the inner-wall speed"):
        config.parse_dem(scene.parse(data))


def test_burst_and_polydispersity():
    cfg = config.parse_dem(make({"polydispersity": 0.2, "burst": {
        "interval": 1e-4, "length": 4.5e-3, "period": 0.1,
        "slab": {"axis": "x", "lo": -0.5e-3, "hi": 0.5e-3}}}))
    assert cfg.burst.slab == ("x", -0.5e-3, 0.5e-3) and cfg.burst.start == 0.0
    sizes = [s for s, _ in cfg.sizes]
    assert len(sizes) == config.N_SIZE_CLASSES
    assert sum(f * s for s, f in cfg.sizes) == pytest.approx(0.44e-3)
    assert min(sizes) > 0.44e-3 * 0.9 and max(sizes) < 0.44e-3 * 1.1
    # the lightest pair sets the collision time
    mono = config.parse_dem(make())
    assert cfg.t_c < mono.t_c


def test_geometry_needs_depth():
    data = {k: dict(v) for k, v in BASE.items()}
    data["geometry"].pop("depth")
    data["dem"] = {"duration": 1.0}
    with pytest.raises(SceneError, match=r"\[geometry\] depth: missing"):
        config.parse_dem(scene.parse(data))
