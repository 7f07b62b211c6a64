"""The compiled engine (dem.cg._jit1d, numba) against the numpy engine: the
same sums to round-off, for every primitive, layout and code path (Taylor
moments on the fine grid, pair by pair for few nodes, the fused contact and
grain kernels), and ``import dem.cg`` does not load numba."""
import math
import subprocess
import sys

import numpy as np
import pytest

from dem.cg import Contacts, Gaussian, Radial, Slab, Snapshot, _sum1d
from dem.cg.fields import moments

PRIMS = ("W", "dW", "d2W", "G", "H")
D = 1.0e-3


def _scale(k, ps, q, Q, prim):
    """Round-off scale of each probe's sum: sum_i s_i |Q_i| with s the size
    of the terms a primitive is computed from (W: |W|; dW, d2W: W/w, W/w^2 on
    top of their zeros; G = 0.5 + erf/2Z: 1 inside the cutoff; H: c inside)."""
    x = ps[:, None] - q[None, :]
    W = k.value_1d(x)
    inside = np.abs(x) < k.c
    v = {"W": W, "dW": np.abs(k.deriv_1d(x)) + W / k.w,
         "d2W": np.abs(k.deriv2_1d(x)) + W / k.w ** 2,
         "G": np.abs(k.cdf(x)) + inside, "H": np.abs(k.cdf2(x)) + k.c * inside}[prim]
    return v @ np.abs(Q) + 1e-300


@pytest.mark.parametrize("cutoff", [3.0, 7.0])
@pytest.mark.parametrize("n", [7, 400, 6000])
def test_band_sums_agree_with_the_numpy_engine(cutoff, n):
    rng = np.random.default_rng(n)
    k = Gaussian(D, cutoff)
    q = rng.uniform(0.0, 20 * D, n) + 10 * D
    q[: n // 10] = np.round(q[: n // 10] / D) * D          # nodes exactly at +-c of probes
    Q = rng.normal(size=(n, 3))
    ps = np.concatenate([np.arange(0, 41) * D, rng.uniform(-5 * D, 45 * D, 23)])   # unsorted
    ref = _sum1d._numpy_sums(k, ps, q, Q, PRIMS)
    got = _sum1d._jit_sums(k, ps, q, Q, PRIMS)
    got_t = _sum1d._jit_sums(k, ps, q, np.ascontiguousarray(Q.T).T, PRIMS)   # (m, n) rows
    tol = 1e-15 * (10 + math.sqrt(n))                      # round-off of n-term sums
    for p in PRIMS:
        scale = _scale(k, ps, q, Q, p)
        assert np.max(np.abs(got[p] - ref[p]) / scale) < tol, p
        assert np.array_equal(got[p], got_t[p]), p


def test_both_jit_paths_agree():
    """Taylor moments on the fine grid and pair-by-pair sums give the same."""
    from dem.cg import _jit1d
    rng = np.random.default_rng(3)
    k = Gaussian(D)
    q = rng.uniform(0, 30 * D, 3000)
    Q = rng.normal(size=(3000, 2))
    ps = np.sort(rng.uniform(-4 * D, 34 * D, 50))
    codes = np.array([_jit1d.CODES[p] for p in PRIMS])
    grid, ok = _jit1d.band_sums(ps, q, Q, False, codes, k.w, k.c, k.V, k._erfc_u, _jit1d.MAX_TABLE)
    pair = _jit1d.direct_sums(ps, q, Q, False, codes, k.w, k.c, k.V, k._erfc_u)
    assert ok
    for i, p in enumerate(PRIMS):
        scale = _scale(k, ps, q, Q, p)
        assert np.max(np.abs(grid[i] - pair[i]) / scale) < 1e-15 * (10 + math.sqrt(3000)), p
    # a moment table over the limit declines (the caller falls back to numpy)
    _, ok = _jit1d.band_sums(ps, q, Q, False, codes, k.w, k.c, k.V, k._erfc_u, 100)
    assert not ok


def _couette(n=3000, seed=0, centre=(0.0, 0.0)):
    """Grains between walls at 16 and 23.65 mm, contacts between neighbours:
    some cross the slab's faces, some are wall contacts, some have both ends
    beyond the walls, one grain appears twice with different positions
    (a periodic image)."""
    from scipy.spatial import cKDTree
    rng = np.random.default_rng(seed)
    r = np.sqrt(rng.uniform(0.0155 ** 2, 0.0242 ** 2, n))
    th = rng.uniform(0, 2 * np.pi, n)
    X = np.column_stack([r * np.cos(th) + centre[0], r * np.sin(th) + centre[1],
                         rng.uniform(0, 8 * D, n)])
    V = rng.normal(0, 1e-2, (n, 3))
    i, j = cKDTree(X).query_pairs(1.6 * D, output_type="ndarray").T
    f = rng.normal(0, 1e-3, (len(i), 3))
    x1, x2, id1, id2 = X[i], X[j].copy(), i + 1, j + 1
    wall = np.zeros(len(i), bool)
    wall[::17] = True                                  # contact point instead of a grain
    x2[wall] = 0.5 * (x1[wall] + x2[wall])
    id2[wall] = 0
    x2[5] += [3 * D, 0, 0]                             # same id, another image
    stress = rng.normal(0, 1e-6, (n, 6))
    return Snapshot(X, V, D / 2, 1e-6, ids=np.arange(1, n + 1), stress=stress,
                    contacts=Contacts(x1, x2, f, id1, id2, wall))


def _both_engines(monkeypatch, fn):
    monkeypatch.setattr(_sum1d, "ENGINE", "numpy")
    ref = fn()
    monkeypatch.setattr(_sum1d, "ENGINE", "jit")
    return ref, fn()


@pytest.mark.parametrize("mode", ["point", "cell"])
@pytest.mark.parametrize("fluct", ["particle", "probe"])
def test_radial_moments_agree_between_engines(monkeypatch, mode, fluct):
    snap = _couette(centre=(1e-3, -2e-3))
    co = Radial.between(0.016, 0.02365, 24, z_range=(1 * D, 7 * D), mode=mode, centre=(1e-3, -2e-3))
    include = np.arange(snap.n) % 7 != 0
    ref, got = _both_engines(monkeypatch, lambda: moments(
        snap, co, Gaussian(D), fluctuation=fluct, include=include, contact_method="both"))
    assert set(ref.sums) == set(got.sums) and ref.cols == got.cols
    for key, r in ref.sums.items():
        # cell-mode line integrals are differences of H ~ x (up to r/w = 24
        # times the kernel's scale) with coefficients summing to zero
        tol = 3e-12 if (key == "sc" and mode == "cell") else 1e-13
        assert np.allclose(got.sums[key], r, rtol=0, atol=tol * np.abs(r).max()), key
    for key, v in ref.info.items():
        assert got.info[key] == pytest.approx(v, rel=1e-13), key


@pytest.mark.parametrize("ids", [True, False])
def test_fused_contact_kernel_agrees_with_the_general_path(monkeypatch, ids):
    from dem.cg.fields import contact_line_sums
    snap = _couette(seed=1)
    c = snap.contacts
    if not ids:
        c = Contacts(c.x1, c.x2, c.f, None, None, c.wall)
    k = Gaussian(D)
    systems = [Radial.between(0.016, 0.02365, 30, z_range=(2 * D, 6 * D)),
               Radial.between(0.016, 0.02365, 30, z_range=(2 * D, 6 * D), mode="cell"),
               Slab.between(0.0, 8 * D, 20, area=1e-4, walls=(0.0, 8 * D))]
    for co in systems:
        ref, got = _both_engines(monkeypatch, lambda: contact_line_sums(c, co, k))
        tol = 3e-12 if co.mode == "cell" else 1e-13        # see above
        assert np.allclose(got, ref, rtol=0, atol=tol * np.abs(ref).max()), co
    # a nearly tangential branch (|r2 - r1| = 1e-3 w: the midpoint rule)
    x1 = np.array([[0.02, 0.0, 3 * D]])
    tang = Contacts(x1, x1 + [0.0, 0.2 * D, 1e-7], np.array([[1e-3, 2e-3, 0.0]]), [1], [2])
    co = systems[0]
    assert np.ptp(co.q(np.vstack([tang.x1, tang.x2]))) < 4e-3 * k.w
    ref, got = _both_engines(monkeypatch, lambda: contact_line_sums(tang, co, k))
    assert np.abs(ref).max() > 0
    assert np.allclose(got, ref, rtol=1e-13, atol=1e-13 * np.abs(ref).max())


def test_empty_and_far_inputs(monkeypatch):
    k = Gaussian(D)
    q = np.array([0.5, 0.6])                               # far above/below every probe
    Q = np.ones((2, 2))
    ps = np.linspace(0.0, 0.01, 5)
    for far in (q, -q):
        ref, got = _both_engines(monkeypatch, lambda: _sum1d.band_sums(k, ps, far, Q, PRIMS))
        for p in PRIMS:
            assert np.allclose(got[p], ref[p], rtol=1e-14, atol=1e-14), p
    co = Radial.between(0.016, 0.02365, 10, z_range=(0, 1))
    empty = Snapshot(np.zeros((0, 3)), None, D / 2, 1e-6)
    mom = moments(empty, co, k)
    assert np.all(mom.sums["val"] == 0)
    from dem.cg.fields import contact_line_sums
    none = Contacts(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)))
    assert np.all(contact_line_sums(none, co, k) == 0)


def test_import_does_not_load_numba():
    code = "import sys, dem.cg; print('numba' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
