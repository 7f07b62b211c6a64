"""Scene parsing: the bundled default, and a clear error for every bad value."""
import copy
from pathlib import Path
import tomllib

import pytest

from rheo.core import scene
from rheo.core.errors import SceneError


def base():
    return tomllib.loads(scene.default_path().read_text())


def test_default_scene_is_the_seed_cell(seed_scene):
    g, m, ld = seed_scene.geometry, seed_scene.material, seed_scene.loading
    assert (g.r_in, g.r_out) == (16.44e-3, 23.21e-3)
    assert (m.d, m.rho_s, ld.p) == (0.44e-3, 1050.0, 2000.0)
    assert ld.U == (0.017, 0.054, 0.170)
    assert seed_scene.model["mu_s"] == 0.26


def mutate(path, value):
    data = base()
    *tables, key = path.split(".")
    t = data
    for name in tables:
        t = t.setdefault(name, {})
    if value is KeyError:
        del t[key]
    else:
        t[key] = value
    return data


@pytest.mark.parametrize("path, value, words", [
    ("geometry.r_out", 10e-3, ["r_out", "0.01", "r_in"]),
    ("material.d", -1e-3, ["d", "-0.001", "allowed"]),
    ("model.mu_s", 1.2, ["mu_s", "1.2", "(0.0, 1.0)"]),
    ("model.mu_s", 0.0, ["mu_s", "0.0", "(0.0, 1.0)"]),
    ("geometry.colour", "red", ["colour", "unknown key", "allowed"]),
    ("model.A", "big", ["A", "'big'", "wrong type", "number"]),
    ("model.A", True, ["A", "True", "wrong type"]),
    ("model.name", "viscous", ["name", "viscous", "cooperative"]),
    ("numerics.degree", 5, ["degree", "5", "[1, 3]"]),
    ("numerics.cells", 2.5, ["cells", "2.5", "integer"]),
    ("loading.p", KeyError, ["p", "missing"]),
    ("loading.mu_i", 0.3, ["exactly one of U", "mu_i"]),
    ("model.fluidity_bc", "slip", ["fluidity_bc", "slip", "zero_flux"]),
    ("extra.key", 1, ["extra", "unknown key"]),
])
def test_bad_values_name_key_value_and_range(path, value, words):
    with pytest.raises(SceneError) as err:
        scene.parse(mutate(path, value))
    for w in words:
        assert w in str(err.value), str(err.value)


def test_jop_needs_positive_dmu():
    data = base()
    data["model"] = {"name": "local", "mu_s": 0.26, "dmu": -0.1, "I0": 0.3}
    with pytest.raises(SceneError, match=r"dmu = -0.1.*allowed"):
        scene.parse(data)
    data["model"]["dmu"] = 0.3
    s = scene.parse(data)
    assert s.model["mu_I"] == "jop"


def test_jop_mu_i_above_saturation_refused():
    data = base()
    data["model"] = {"name": "cooperative", "mu_s": 0.26, "dmu": 0.1, "I0": 0.3, "A": 0.4}
    data["loading"] = {"p": 2000.0, "mu_i": 0.4}
    with pytest.raises(SceneError, match="saturates"):
        scene.parse(data)


def test_linear_law_from_dmu_and_I0_gives_b():
    data = base()
    data["model"] = {"name": "local", "mu_s": 0.26, "mu_I": "linear", "dmu": 0.3, "I0": 0.25}
    assert scene.parse(data).model["b"] == pytest.approx(1.2)


def test_with_model_carries_and_overrides(seed_scene):
    s = seed_scene.with_model("gradient_expansion", b=0.956, nu_l=0.243)
    assert s.model.name == "gradient_expansion" and s.model["mu_s"] == 0.26
    with pytest.raises(SceneError, match="nu_l"):
        seed_scene.with_model("gradient_expansion")


def test_missing_file_and_bad_toml(tmp_path):
    with pytest.raises(SceneError, match="not found"):
        scene.load(tmp_path / "none.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[geometry\n")
    with pytest.raises(SceneError, match="not valid TOML"):
        scene.load(bad)


@pytest.mark.parametrize("name", ["/tmp/evil", "../../x", "a/b", "", ".hidden", "x" * 101])
def test_scene_name_cannot_escape_the_output_folder(name):
    """Issue 12: a name that is a path wrote outside the working directory."""
    from rheo.core import scene as scenes
    from rheo.core.errors import SceneError
    with pytest.raises(SceneError, match=r"\[scene\] name"):
        scenes.parse({"scene": {"name": name}})


def test_scene_file_encodings_and_directories(tmp_path):
    from rheo.core import scene as scenes
    from rheo.core.errors import SceneError
    good = (Path(scenes.__file__).resolve().parents[1] / "scenes" / "couette_seed.toml").read_text()
    (tmp_path / "bom.toml").write_bytes("\ufeff".encode() + good.encode())
    assert scenes.load(tmp_path / "bom.toml").model.name == scenes.load(
        Path(scenes.__file__).resolve().parents[1] / "scenes" / "couette_seed.toml").model.name
    (tmp_path / "latin.toml").write_bytes('[scene]\ndescription = "caf\xe9"\n'.encode("latin-1"))
    with pytest.raises(SceneError, match="latin.toml.*not UTF-8"):
        scenes.load(tmp_path / "latin.toml")
    with pytest.raises(SceneError, match="is a directory"):
        scenes.load(tmp_path)
    with pytest.raises(SceneError, match="description"):
        scenes.parse({"scene": {"name": "ok", "description": 123}})


@pytest.mark.parametrize("table, key, value, message", [
    ("geometry", "r_out", 1e300, "r_out"), ("material", "d", 1e-300, "d"),
    ("loading", "gravity", 2.35e17, "gravity"), ("loading", "U", 1e-300, "U")])
def test_absurd_sizes_are_refused(table, key, value, message):
    """Issue 12: r_out = 1e300 or d = 1e-300 ended in a SolverError traceback,
    gravity = 2.35e17 after 80 s; U = 1e-300 was called 'no steady flow'."""
    from rheo.core import scene as scenes
    from rheo.core.errors import SceneError
    path = Path(scenes.__file__).resolve().parents[1] / "scenes" / "couette_seed.toml"
    data = tomllib.loads(path.read_text())
    data[table][key] = value
    with pytest.raises(SceneError, match=rf"\[{table}\] {key}"):
        scenes.parse(data)
