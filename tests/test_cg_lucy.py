"""Lucy's quartic kernel: normalisation, closed-form primitives, and the whole
coarse-graining chain with it (the kernel was added in dem/cg/kernels.py alone)."""
import numpy as np
import pytest

from dem.cg import Gaussian, Lucy, Radial, Snapshot, coarse_grain
from dem.cg.kernels import make
from dem.cg._sum1d import band_sums

D = 1e-3


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_unit_mass_in_every_dimension(dim):
    assert Lucy(D, dim=dim).mass_numeric() == pytest.approx(1.0, abs=1e-12)


def test_primitives_are_the_integrals_and_derivatives_of_the_kernel():
    k = Lucy(D, cutoff=2.0)
    x = np.linspace(-3 * D, 3 * D, 6001)
    h = x[1] - x[0]
    W = k.value_1d(x)
    assert np.all(W >= 0) and np.all(W[np.abs(x) >= k.c] == 0)
    assert np.max(np.abs(np.gradient(k.cdf(x), h) - W)) < 1e-5 * W.max()
    assert np.max(np.abs(np.gradient(k.cdf2(x), h) - k.cdf(x))) < 1e-5
    assert np.max(np.abs(np.gradient(W, h) - k.deriv_1d(x))) < 1e-4 * np.abs(k.deriv_1d(x)).max()
    inner = np.abs(x) < 0.99 * k.c
    d2 = np.gradient(k.deriv_1d(x), h)
    assert np.max(np.abs(d2 - k.deriv2_1d(x))[inner]) < 1e-3 * np.abs(k.deriv2_1d(x)).max()
    assert k.cdf(-k.c) == pytest.approx(0.0, abs=1e-15) and k.cdf(k.c) == pytest.approx(1.0)
    assert k.cdf2(k.c) == pytest.approx(k.c) and k.cdf2(2 * k.c) == pytest.approx(2 * k.c)
    assert k.cdf2(-k.c) == pytest.approx(0.0, abs=1e-18)


def test_segment_quadrature_matches_the_value_for_a_short_segment_and_the_cdf_along_an_axis():
    k = Lucy(D, dim=3)
    d = np.array([[0.3 * D, 0.1 * D, -0.2 * D]])
    assert k.segment(d, 1e-9 * np.ones((1, 3))) == pytest.approx(k.value(d), rel=1e-6)
    k1, k3 = Lucy(D, dim=1), Lucy(D, dim=3)
    # a segment through the whole support along x, at the centre: int W3 dx over a line
    line = k3.segment(np.array([[1.5 * k3.c, 0, 0]]), np.array([[3 * k3.c, 0, 0]]))[0] * 3 * k3.c
    xs = np.linspace(-k3.c, k3.c, 20001)
    direct = np.trapezoid(k3.value(np.column_stack([xs, 0 * xs, 0 * xs])), xs)
    assert line == pytest.approx(direct, rel=1e-6)
    assert k1.segment(np.array([[0.0]]), np.array([[1e-12]]))[0] == pytest.approx(k1.value_1d(0.0))


def test_engine_sums_equal_direct_sums():
    rng = np.random.default_rng(3)
    k = Lucy(D)
    q = rng.uniform(0, 20 * D, 300)
    Q = rng.uniform(0.5, 1.5, (300, 2))
    probes = np.linspace(-2 * D, 22 * D, 97)
    out = band_sums(k, probes, q, Q, ("W", "dW", "d2W", "G", "H"))
    x = probes[:, None] - q[None, :]
    for name, f in (("W", k.value_1d), ("dW", k.deriv_1d), ("d2W", k.deriv2_1d), ("G", k.cdf), ("H", k.cdf2)):
        assert np.allclose(out[name], f(x) @ Q, rtol=1e-12, atol=1e-12 * np.abs(f(x) @ Q).max()), name


def test_kernel_by_name_and_the_gaussian_stays_the_default():
    assert isinstance(make("lucy", D), Lucy) and isinstance(make("gaussian", D), Gaussian)
    with pytest.raises(ValueError, match="allowed gaussian, lucy"):
        make("heaviside", D)
    with pytest.raises(ValueError, match="spherical support"):
        Lucy(D, dim=3, shape="cube")


def test_coarse_graining_with_lucy_conserves_mass_and_agrees_with_the_gaussian_in_the_bulk():
    rng = np.random.default_rng(7)
    r_in, r_out, n = 0.016, 0.024, 4000
    r = np.sqrt(rng.uniform(r_in ** 2, r_out ** 2, n))
    th = rng.uniform(0, 2 * np.pi, n)
    X = np.column_stack([r * np.cos(th), r * np.sin(th), rng.uniform(0, 0.004, n)])
    om = 2.0 * (r_out - r) / (r_out - r_in)
    V = np.column_stack([-om * X[:, 1], om * X[:, 0], np.zeros(n)])
    snap = Snapshot(X, V, D / 2, np.full(n, 6e-7))
    co = Radial.between(r_in, r_out, 24, z_range=(0, 0.004))
    lucy = coarse_grain(snap, co, D, kernel="lucy")
    gauss = coarse_grain(snap, co, D)
    diag = lucy.meta["diagnostics"]
    assert abs(diag["mass_kernel_rel_err"]) < 1e-10
    assert "lucy" in lucy.meta["method"] and "Gaussian" in gauss.meta["method"]
    bulk = (co.centres > r_in + 4 * D) & (co.centres < r_out - 4 * D)
    assert np.allclose(lucy["omega"][bulk], gauss["omega"][bulk], rtol=0.05)
    assert np.allclose(lucy["rho"][bulk], gauss["rho"][bulk], rtol=0.1)


def test_gradient_of_the_d_dimensional_kernel():
    k = Lucy(D, dim=2)
    rng = np.random.default_rng(1)
    dx = rng.uniform(-0.9 * k.c, 0.9 * k.c, (50, 2))
    h = 1e-9
    num = np.column_stack([(k.value(dx + h * e) - k.value(dx - h * e)) / (2 * h) for e in np.eye(2)])
    assert np.allclose(k.gradient(dx), num, rtol=1e-5, atol=1e-6 * np.abs(num).max())
