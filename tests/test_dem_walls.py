"""Wall torque / shear stress from contacts, and the torque-plateau detector."""
import math

import numpy as np
import pytest

from dem import steady, walls


def contacts(rows):
    names = ("x1", "y1", "z1", "x2", "y2", "z2", "id1", "id2", "periodic", "fx", "fy", "fz")
    arr = np.array(rows, dtype=float)
    out = {n: arr[:, j] for j, n in enumerate(names)}
    for n in ("id1", "id2", "periodic"):
        out[n] = out[n].astype(np.int64)
    return out


def test_torque_of_a_tangential_contact():
    # wall grain 1 at (R, 0), gap grain 2 further out along x; force on 1 along +y
    R, r = 6e-3, 0.2e-3
    c = contacts([[R, 0, 0, R + 2 * r, 0, 0, 1, 2, 0, 0.0, 0.5, 0.0]])
    # contact point at R + r: torque (R + r) * 0.5 about +z
    assert walls.wall_torque(c, [1], r) == pytest.approx((R + r) * 0.5)
    # the same contact listed the other way round: force on 1 (the gap grain) is -F
    c2 = contacts([[R + 2 * r, 0, 0, R, 0, 0, 2, 1, 0, 0.0, -0.5, 0.0]])
    assert walls.wall_torque(c2, [1], r) == pytest.approx((R + r) * 0.5)
    # a normal force has no torque; a contact not touching the wall is ignored
    c3 = contacts([[R, 0, 0, R + 2 * r, 0, 0, 1, 2, 0, -1.0, 0.0, 0.0],
                   [0, R, 0, 0, R + 1e-3, 0, 3, 4, 0, 5.0, 5.0, 0.0]])
    assert walls.wall_torque(c3, [1], r) == pytest.approx(0.0, abs=1e-15)


def test_wall_ids_split_rings():
    th = np.linspace(0, 2 * np.pi, 10, endpoint=False)
    x = np.r_[5e-3 * np.cos(th), 9e-3 * np.cos(th), 7e-3]
    y = np.r_[5e-3 * np.sin(th), 9e-3 * np.sin(th), 0.0]
    snap = {"id": np.arange(21) + 1, "type": np.r_[np.full(20, 2), 1], "x": x, "y": y}
    inner, outer = walls.wall_ids(snap)
    assert list(inner) == list(range(1, 11)) and list(outer) == list(range(11, 21))


def test_wall_shear_stress_and_ratio():
    # tau = -T / (2 pi r^2 h): a driving wall feels a negative torque
    T, r, h = -2e-3, 6e-3, 3e-3
    tau = walls.wall_shear_stress(T, r, h)
    assert tau == pytest.approx(2e-3 / (2 * math.pi * r * r * h))
    assert walls.stress_ratio(T, r, h, p=2000.0) == pytest.approx(tau / 2000.0)
    arr = walls.wall_shear_stress(np.array([T, 2 * T]), r, h)
    np.testing.assert_allclose(arr, [tau, 2 * tau])


def test_plateau_after_transient():
    t = np.linspace(0.0, 1.0, 2001)
    rng = np.random.default_rng(0)
    y = -1.0 * (1 - np.exp(-t / 0.05)) + 0.01 * rng.normal(size=t.size)
    p = steady.plateau(t, y, block=0.05, rtol=0.05)
    assert p.t_steady is not None and 0.1 <= p.t_steady <= 0.25
    assert p.mean == pytest.approx(-1.0, abs=0.01)
    assert p.sem < 0.01


def test_no_plateau_while_growing():
    t = np.linspace(0.0, 1.0, 1001)
    p = steady.plateau(t, t, block=0.05, rtol=0.02)
    assert p.t_steady is None


def test_plateau_ignores_a_short_tail_block():
    """A record whose last block holds a single noisy sample still has its plateau."""
    from dem import steady
    rng = np.random.default_rng(1)
    t = np.linspace(0, 0.6, 1002)
    y = -3.6e-4 * (1 - np.exp(-t / 0.01)) + 5e-5 * rng.standard_normal(t.size)
    y[-1] = -1e-3
    res = steady.plateau(t, y, block=0.6 / 20 * (1 + 1e-7))
    assert res.t_steady is not None and res.t_steady < 0.1
    assert abs(res.mean / -3.6e-4 - 1) < 0.05
