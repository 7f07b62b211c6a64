"""Bias-free fields by extrapolating the kernel width to w -> 0 (issue 10).

Synthetic Couette cell (the seed's annulus, mirror walls): grains drawn from
an exactly known v_theta = U exp(-(r - r_in)/lambda), lambda = 2 d, and
T = T0 exp(-(r - r_in)/(3 d)), sqrt(T0) = 0.3 U; no contacts.  At w = d the
coarse-grained v is 10 % high in the bulk and 27 % low / 48 % high at the
walls, T 5 % high in the bulk.
"""
import numpy as np
import pytest
from scipy.special import erf

from dem.cg import XYZ, Radial, Slab, Snapshot, coarse_grain
from dem.cg.extrapolate import extrapolate_w, operator, wall_term

R_IN, R_OUT, D = 0.016, 0.02365, 1.07e-3
U, LAM, LAM_T, T0, DEPTH = 0.1, 2 * D, 3 * D, (0.3 * 0.1) ** 2, 4 * D


def v_exact(r):
    return U * np.exp(-(r - R_IN) / LAM)


def T_exact(r):
    return T0 * np.exp(-(r - R_IN) / LAM_T)


def _couette(n, n_snap, seed, quiet):
    """Snapshots of ``n`` grains.  ``quiet``: stratified radii, velocity pairs
    ``v +- xi`` at one position and ``|xi_a| = sqrt(T)`` (a sampling with
    almost no noise, to measure bias); else uniform radii and Gaussian ``xi``."""
    rng = np.random.default_rng(seed)
    m = n // 2 if quiet else n
    out = []
    for _ in range(n_snap):
        u = (rng.permutation(m) + rng.uniform(size=m)) / m if quiet else rng.uniform(size=m)
        r = np.sqrt(R_IN ** 2 + u * (R_OUT ** 2 - R_IN ** 2))
        th = rng.uniform(0, 2 * np.pi, m)
        z = rng.uniform(0, DEPTH, m)
        xi = (rng.choice([-1.0, 1.0], (m, 3)) if quiet else rng.normal(size=(m, 3))) \
            * np.sqrt(T_exact(r))[:, None]
        if quiet:
            r, th, z, xi = (np.concatenate([a, a]) for a in (r, th, z, xi))
            xi[m:] *= -1.0
        c, s = np.cos(th), np.sin(th)
        vr, vt, vz = xi[:, 0], v_exact(r) + xi[:, 1], xi[:, 2]
        X = np.column_stack([r * c, r * s, z])
        V = np.column_stack([c * vr - s * vt, s * vr + c * vt, vz])
        out.append(Snapshot(X, V, D / 2, 6e-7))
    return out


def _cell_means(co, f):
    """Mass-weighted bin averages (uniform density: weight r) of f(r)."""
    u, wt = np.polynomial.legendre.leggauss(16)
    r = co.centres[:, None] + 0.5 * co.widths[:, None] * u
    return (r * f(r)) @ wt / (r @ wt)


@pytest.fixture(scope="module")
def quiet():
    return _couette(20000, 3, seed=1, quiet=True)


@pytest.fixture(scope="module")
def point(quiet):
    co = Radial.between(R_IN, R_OUT, 40, z_range=(0, DEPTH))
    return extrapolate_w(quiet, co, D, fields=("v", "T"), contact_method="none")


@pytest.mark.parametrize("mode", ["point", "cell"])
def test_extrapolated_v_and_T_are_bias_free(quiet, point, mode):
    co = Radial.between(R_IN, R_OUT, 40, z_range=(0, DEPTH), mode=mode)
    prof = point if mode == "point" else \
        extrapolate_w(quiet, co, D, fields=("v", "T"), contact_method="none")
    if mode == "point":
        v_ex, T_ex = v_exact(co.centres), T_exact(co.centres)
    else:
        v_ex, T_ex = _cell_means(co, v_exact), _cell_means(co, T_exact)
    assert np.all(v_ex / U > 1e-2)                       # every bin counts
    for name, ex in (("v", v_ex), ("T", T_ex)):
        bias = np.abs(prof[name] / ex - 1)
        plain = np.abs((prof[name] + prof[f"{name}_w_bias"]) / ex - 1)   # the w = d field
        assert bias.max() < 0.01, (name, bias.max())     # measured: 2e-4 (v), 6e-5 (T)
        assert plain.max() > 0.25 and plain.max() > 50 * bias.max(), name
        assert np.median(plain) > 0.04, name               # the bulk too, not only the walls
        assert np.all(prof[f"{name}_se"] < 0.01 * ex), name
        assert prof.units[f"{name}_w_bias"] == prof.units[f"{name}_se"] == prof.units[name]
    meta = prof.meta["extrapolation"]
    assert meta["factors"] == [1.0, 0.75, 0.5, 0.25] and meta["ratio"] == "sums"
    assert meta["w_bias_of"] == D


def test_ratio_of_extrapolated_sums_beats_extrapolated_ratios(quiet, point):
    co = Radial.between(R_IN, R_OUT, 40, z_range=(0, DEPTH))
    x = co.centres
    fields = extrapolate_w(quiet, co, D, fields=("v", "T"), ratio="fields", contact_method="none")
    err = {ratio: [np.abs(prof[n] / ex(x) - 1).max() for n, ex in (("v", v_exact), ("T", T_exact))]
           for ratio, prof in (("sums", point), ("fields", fields))}
    assert max(err["fields"]) < 0.01                      # both bias-free, the sums clearly more
    assert err["sums"][0] < 0.5 * err["fields"][0] and err["sums"][1] < 0.5 * err["fields"][1]


def test_error_bar_covers_the_true_error():
    """Noisy data (Gaussian fluctuations, random positions): the combined error
    bar covers the true error; the plain w = d error bar does not cover its bias."""
    snaps = _couette(4000, 10, seed=0, quiet=False)
    co = Radial.between(R_IN, R_OUT, 40, z_range=(0, DEPTH))
    x = co.centres
    prof = extrapolate_w(snaps, co, D, fields=("v", "T"), contact_method="none")
    plain = coarse_grain(snaps, co, D, contact_method="none", diagnose=False)
    for name, ex in (("v", v_exact(x)), ("T", T_exact(x))):
        z = (prof[name] - ex) / prof[f"{name}_se"]
        assert np.mean(np.abs(z) < 2) >= 0.8 and np.abs(z).max() < 4.5, (name, z)
        assert np.median(prof[f"{name}_se"] / ex) < 0.03        # and it is informative
        z_plain = (plain[name] - ex) / plain[f"{name}_se"]
        assert np.mean(np.abs(z_plain) < 2) < 0.3, name


def test_mirror_walls_add_the_kink_term_h1():
    """Uniform density between mirror walls, n(r) ~ r: the kernel sum is exactly
    x + H_1(x - r_in) - H_1(r_out - x) per unit slope -- the wall term the
    extrapolation fits; H_1 against its closed form."""
    snap = _couette(200000, 1, seed=3, quiet=True)[0]
    co = Radial.between(R_IN, R_OUT, 40, z_range=(0, DEPTH))
    x = co.centres
    for w in (D, 0.4 * D):
        rho = coarse_grain(snap, co, w, contact_method="none", diagnose=False)["rho"]
        slope = snap.mass.sum() * 2.0 / (R_OUT ** 2 - R_IN ** 2)        # kg/m per m of r
        model = slope * (x + wall_term(x - R_IN, w) - wall_term(R_OUT - x, w))
        assert np.allclose(rho * co.jacobian(), model, rtol=2e-4, atol=0)
        s, C = (x - R_IN) / w, 3.0
        phi = lambda y: np.exp(-y * y / 2) / np.sqrt(2 * np.pi)  # noqa: E731
        Phi = lambda y: 0.5 * (1 + erf(y / np.sqrt(2)))          # noqa: E731
        closed = 2 * w / erf(C / np.sqrt(2)) * (phi(s) - phi(C) - s * (Phi(C) - Phi(s)))
        closed[s >= C] = 0.0
        assert np.allclose(wall_term(x - R_IN, w), closed, rtol=1e-10, atol=1e-16)


@pytest.mark.parametrize("walls", [(R_IN, R_OUT), (None, None)])
def test_operator_is_exact_on_its_model(walls):
    """S_k = g + c1 w^2 + c2 w^4 (+ c3 w^6 in the bulk) + B H_1 at each wall
    is mapped to g (four widths); two widths without walls: (4 f_{w/2} - f_w) / 3."""
    co = Slab(np.linspace(R_IN, R_OUT, 41), area=1.0, walls=walls)
    x = co.centres / D
    widths = np.array([1.0, 0.75, 0.5, 0.25]) * D
    g, c1, c2 = 1 + np.sin(x), np.cos(2 * x), 0.3 * x ** 2
    c3 = np.where(np.minimum(x - R_IN / D, R_OUT / D - x) > 3, np.exp(x / 7), 0.0)   # beyond reach
    if walls == (None, None):
        c3 = np.exp(x / 7)
    S = []
    for w in widths / D:
        s = g + c1 * w ** 2 + c2 * w ** 4 + c3 * w ** 6
        if walls[0] is not None:
            s = s + 0.7 * wall_term(x - R_IN / D, w) - 1.3 * wall_term(R_OUT / D - x, w)
        S.append(s)
    A = operator(co, widths, 3.0, D)
    assert np.allclose(sum(A[k] @ S[k] for k in range(4)), g, rtol=0, atol=1e-10)
    A2 = operator(Slab(np.linspace(0, 1, 5), area=1.0), [1.0, 0.5])
    assert np.allclose(A2[0], -np.eye(4) / 3) and np.allclose(A2[1], 4 * np.eye(4) / 3)


def test_slab_fields_units_and_errors():
    rng = np.random.default_rng(4)
    L, n = 8 * D, 8000
    snaps = []
    for _ in range(3):
        z = (rng.permutation(n) + rng.uniform(size=n)) / n * L
        X = np.column_stack([rng.uniform(0, 10 * D, n), rng.uniform(0, 10 * D, n), z])
        V = np.column_stack([U * np.exp(-z / LAM), np.zeros(n), np.zeros(n)])
        V += rng.normal(0, 1e-4, (n, 3))
        snaps.append(Snapshot(X, V, D / 2, 6e-7))
    co = Slab.between(0.0, L, 32, area=(10 * D) ** 2, walls=(0.0, L))
    prof = extrapolate_w(snaps, co, D, fields=("v_x", "rho", "T", "p"), contact_method="none")
    names = ("v_x", "rho", "T", "p")
    assert set(prof.fields) == {a + b for a in names for b in ("", "_se", "_w_bias")}
    assert prof.units["v_x_se"] == "m/s" and prof.units["T_w_bias"] == "m^2/s^2"
    assert np.abs(prof["v_x"] / (U * np.exp(-co.centres / LAM)) - 1).max() < 0.01
    with pytest.raises(ValueError, match="tau"):
        extrapolate_w(snaps, co, D, fields=("tau",), contact_method="none")
    with pytest.raises(ValueError, match="1D"):
        extrapolate_w(snaps, XYZ((np.linspace(0, L, 3),) * 3), D)
    with pytest.raises(ValueError, match="factors"):
        extrapolate_w(snaps, co, D, factors=(1.0,))
