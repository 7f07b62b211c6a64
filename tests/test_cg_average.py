"""Time averaging (= average of the snapshots' results), batch-means errors,
and the Table 5.1 averaging methods."""
import numpy as np
import pytest
from scipy.spatial import cKDTree

from dem.cg import Contacts, Gaussian, Moments, Radial, Snapshot, coarse_grain, derive, moments
from dem.cg.average import split_batches
from dem.cg.methods import average, observation_velocities

R_IN, R_OUT, D = 0.016, 0.02365, 1.07e-3


def _snaps(n_snap=6, n=2500, seed=5):
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n_snap):
        r = np.sqrt(rng.uniform(R_IN ** 2, R_OUT ** 2, n))
        th = rng.uniform(0, 2 * np.pi, n)
        X = np.column_stack([r * np.cos(th), r * np.sin(th), rng.uniform(0, 0.004, n)])
        om = 3.0 * (R_OUT - r) / (R_OUT - R_IN)
        V = np.column_stack([-om * X[:, 1], om * X[:, 0], np.zeros(n)]) + rng.normal(0, 2e-3, (n, 3))
        i, j = cKDTree(X).query_pairs(D, output_type="ndarray").T
        b = X[i] - X[j]
        f = b / np.linalg.norm(b, axis=1)[:, None] * 1e-3
        out.append(Snapshot(X, V, D / 2, rng.uniform(0.8, 1.2, n) * 6e-7, ids=np.arange(1, n + 1),
                            contacts=Contacts(X[i], X[j], f, i + 1, j + 1)))
    return out


def test_time_average_equals_the_average_of_snapshot_results():
    snaps = _snaps()
    co = Radial.between(R_IN, R_OUT, 20, z_range=(0, 0.004))
    prof = coarse_grain(snaps, co, D, n_batches=3)
    k = Gaussian(D)
    single = [derive(moments(s, co, k), co)[0] for s in snaps]
    for name in ("phi", "rho", "p_c", "sigma_rt", "sigma_zz"):          # linear fields: plain mean
        assert np.allclose(prof[name], np.mean([f[name] for f in single], axis=0), rtol=1e-12), name
    rho = np.array([f["rho"] for f in single])                         # ratio fields: rho-weighted
    for name in ("v", "omega", "v_r"):
        avg = (rho * np.array([f[name] for f in single])).sum(0) / rho.sum(0)
        assert np.allclose(prof[name], avg, rtol=1e-12), name
    one = coarse_grain(snaps[2], co, D)
    assert np.allclose(one["p"], single[2]["p"], rtol=1e-13)
    assert np.all(np.isnan(one["p_se"]))


def test_batch_means_standard_errors():
    snaps = _snaps()
    co = Radial.between(R_IN, R_OUT, 20, z_range=(0, 0.004))
    prof = coarse_grain(snaps, co, D, n_batches=3)
    k = Gaussian(D)
    moms = [moments(s, co, k) for s in snaps]
    batches = [derive(Moments.mean(b), co, d=prof.meta["d"], rho_s=prof.meta["rho_s"])[0]
               for b in split_batches(moms, 3)]
    for name in ("phi", "v", "p", "T", "mu", "gammadot"):
        vals = np.array([b[name] for b in batches])
        assert np.allclose(prof[f"{name}_se"], vals.std(axis=0, ddof=1) / np.sqrt(3), rtol=1e-10)
    assert all(f"{n}_se" in prof.fields for n in prof.fields if not n.endswith("_se"))
    assert prof.units["p_se"] == "Pa" and prof.units["v_se"] == "m/s"


def test_table_5_1_methods():
    rng = np.random.default_rng(7)
    n, Ns = 3000, 8
    edges = [np.linspace(0, 0.01, 6)] * 3
    samples, obs = [], []
    drift = rng.normal(0, 0.01, Ns)                       # transient bulk motion per sample
    for i in range(Ns):
        X = rng.uniform(0, 0.01, (n, 3))
        v = 0.05 + drift[i] + rng.normal(0, 0.02, n)
        samples.append((X, np.full(n, 4e-4), v))
        X1 = X + np.column_stack([v, np.zeros(n), np.zeros(n)]) * 1e-3
        obs.append((X, np.full(n, 4e-4), observation_velocities(X, X1, 1e-3)[:, 0]))
    m1, v1 = average(samples, edges, 1)
    m2, v2 = average(samples, edges, 2)
    m5, v5 = average(samples, edges, 5)
    assert np.allclose(m1, m2) and np.allclose(m1, m5)
    # method 2 = method 1 + the phi-weighted spread of the sample means
    assert np.all(v2 >= v1) and np.all(v5 > 0)
    assert np.mean(v1) == pytest.approx(0.02 ** 2, rel=0.1)
    assert np.mean(v2 - v1) == pytest.approx(np.var(drift), rel=0.5)
    m3, v3 = average(obs, edges, 3)
    m4, v4 = average(obs, edges, 4)
    assert np.allclose(m3, m1, rtol=1e-10) and np.allclose(v4, v2, rtol=1e-8)
    with pytest.raises(ValueError):
        average(samples, edges, 6)
