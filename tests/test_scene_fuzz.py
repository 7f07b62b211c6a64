"""Scene fuzzing (issue 12): any decoded TOML either gives a Scene or a
SceneError naming what is wrong; never another exception, never a NaN.
Bounded in time (deadline per example, a fixed number of examples)."""
import math

from hypothesis import HealthCheck, given, settings, strategies as st

from rheo.core import scene as scenes
from rheo.core.errors import SceneError

KEYS = {
    "scene": ["name", "description"],
    "geometry": ["r_in", "r_out", "depth", "split_radius", "eccentricity"],
    "material": ["d", "rho_s"],
    "loading": ["p", "U", "mu_i", "gravity"],
    "model": ["name", "mu_s", "b", "A", "nu_l", "dmu", "I0", "law", "regularisation"],
    "numerics": ["cells", "degree", "solver", "inertia"],
    "boundary": ["base", "top"],
}
VALID = {"geometry": {"r_in": 0.016, "r_out": 0.023}, "material": {"d": 4.4e-4, "rho_s": 1050.0},
         "loading": {"p": 2000.0, "U": 0.054}, "model": {"name": "local", "mu_s": 0.26, "b": 1.38}}

values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6),
    st.sampled_from([0.0, -1.0, 1e-300, 1e300, 0.26, 2000.0, 0.054]),
    st.text(max_size=12), st.booleans(), st.lists(st.floats(-1, 1), max_size=3),
    st.sampled_from(["cooperative", "local", "bocquet", "gradient_expansion", "jop", "../x"]))


@st.composite
def scene_dicts(draw):
    data = {t: dict(v) for t, v in VALID.items()}
    for _ in range(draw(st.integers(1, 4))):            # mutate a few keys
        t = draw(st.sampled_from(sorted(KEYS)))
        k = draw(st.sampled_from(KEYS[t] + ["bogus"]))
        data.setdefault(t, {})[k] = draw(values)
    if draw(st.booleans()):
        data.pop(draw(st.sampled_from(sorted(data))), None)
    return data


@settings(max_examples=300, deadline=500, suppress_health_check=[HealthCheck.too_slow])
@given(scene_dicts())
def test_fuzzed_scenes_parse_or_raise_scene_error(data):
    try:
        sc = scenes.parse(data, name="fuzz")
    except SceneError as err:
        assert str(err)                                  # a message, naming the key
        return
    for part in (sc.geometry, sc.material, sc.loading):
        for v in vars(part).values():
            if isinstance(v, float):
                assert math.isfinite(v)
