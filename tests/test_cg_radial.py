"""Radial profiles: mass conservation with mirror walls, rigid rotation,
agreement with the Cartesian kernel after azimuthal averaging."""
import math

import numpy as np
import pytest

from dem.cg import XYZ, Gaussian, Radial, Snapshot, coarse_grain
from dem.cg.fields import derive, moments

R_IN, R_OUT, D = 0.016, 0.02365, 1.07e-3


def _annulus(n=4000, seed=0, omega=0.0, noise=0.0, depth=0.006, r_in=R_IN, r_out=R_OUT):
    rng = np.random.default_rng(seed)
    r = np.sqrt(rng.uniform(r_in ** 2, r_out ** 2, n))
    th = rng.uniform(0, 2 * np.pi, n)
    X = np.column_stack([r * np.cos(th), r * np.sin(th), rng.uniform(0, depth, n)])
    V = omega * np.column_stack([-X[:, 1], X[:, 0], np.zeros(n)]) + rng.normal(0, noise, (n, 3))
    return Snapshot(X, V, D / 2, rng.uniform(0.5, 1.5, n) * 1e-6)


@pytest.mark.parametrize("mode", ["point", "cell"])
@pytest.mark.parametrize("gap_in_d", [7.15, 4.0])     # 4 d < 2 c: kernels reach both walls
def test_mirror_walls_conserve_mass(mode, gap_in_d):
    r_out = R_IN + gap_in_d * D
    snap = _annulus(r_out=r_out)
    co = Radial.between(R_IN, r_out, 30, z_range=(0, 0.006), mode=mode)
    k = Gaussian(D)
    mom = moments(snap, co, k, contact_method="none")
    M = snap.mass.sum()
    assert mom.info["mass_in_domain"] == pytest.approx(M, rel=1e-12)
    if mode == "cell":          # exact bin averages: the grid sum is the mass
        F, _ = derive(mom, co)
        assert (F["rho"] * co.jacobian() * co.widths).sum() == pytest.approx(M, rel=1e-12)
    # without mirrors the kernels spill over the walls: > 5 % of the mass lost
    r = co.q(snap.x)
    inside = float(snap.mass @ (k.cdf(r_out - r) - k.cdf(R_IN - r)))
    assert 1 - inside / M > 0.05


def test_rigid_rotation_has_no_shear_rate_and_no_temperature():
    snap = _annulus(omega=2.5)
    prof = coarse_grain(snap, Radial.between(R_IN, R_OUT, 40), D, contact_method="none")
    assert np.max(np.abs(prof["gammadot"])) < 1e-10 * 2.5
    assert np.max(np.abs(prof["T"])) < 1e-20
    assert np.allclose(prof["omega"], 2.5, rtol=1e-13)
    # the seed's planar central difference (7.36) sees the rotation itself,
    # and fluctuations about the probe's mean (7.30) see the velocity spread
    assert np.median(np.abs(prof["gammadot_cd"])) > 1.0
    probe = coarse_grain(snap, Radial.between(R_IN, R_OUT, 40), D, contact_method="none",
                         fluctuation="probe")
    assert np.median(probe["T"]) > 1e-3 * (2.5 * D) ** 2


def test_radial_kernel_agrees_with_cartesian_after_azimuthal_average():
    """A fine cylindrical lattice carrying a smooth density: the 1D radial
    kernel and the 3D Cartesian kernel averaged over the azimuth agree to
    O(w^2 rho'/r) (0.5 % at w/r = 1/20)."""
    w, r_in, r_out, h, depth = 1.0, 16.0, 24.0, 1.0 / 3.0, 12.0
    zz = np.arange(h / 2, depth, h)
    X, m = [], []
    for r in np.arange(r_in + h / 2, r_out, h):
        nth = int(round(2 * np.pi * r / h))
        th = (np.arange(nth) + 0.5 * (r % 1)) * 2 * np.pi / nth
        T, Z = np.meshgrid(th, zz, indexing="ij")
        X.append(np.column_stack([r * np.cos(T).ravel(), r * np.sin(T).ravel(), Z.ravel()]))
        m.append(np.full(T.size, (1 + 0.3 * np.sin(2 * np.pi * (r - r_in) / 8)) * 2 * np.pi * r / nth * h * h))
    snap = Snapshot(np.concatenate(X), None, 0.01, np.concatenate(m))
    co = Radial(np.linspace(r_in, r_out, 17), walls=(None, None), z_range=(0, depth))
    rad = derive(moments(snap, co, Gaussian(w), contact_method="none"), co)[0]["rho"]
    th = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    P = np.array([[r * np.cos(t), r * np.sin(t), depth / 2] for r in co.centres for t in th])
    xyz = XYZ(((0, 1),) * 3, probes=P)
    cart = derive(moments(snap, xyz, Gaussian(w, dim=3), contact_method="none", fluctuation="probe"),
                  xyz)[0]["rho"].reshape(len(co.centres), len(th)).mean(axis=1)
    inner = (co.centres > r_in + 3 * w) & (co.centres < r_out - 3 * w)
    assert np.max(np.abs(rad[inner] / cart[inner] - 1)) < 8e-3


def test_radial_profile_is_invariant_under_rotation_about_the_axis():
    snap = _annulus(omega=1.0, noise=1e-3)
    co = Radial.between(R_IN, R_OUT, 25, z_range=(0, 0.006))
    k = Gaussian(D)
    a = 0.731
    Rz = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
    rot = Snapshot(snap.x @ Rz.T, snap.v @ Rz.T, snap.radius, snap.mass)
    F1 = derive(moments(snap, co, k), co)[0]
    F2 = derive(moments(rot, co, k), co)[0]
    for name in ("phi", "v", "v_r", "omega", "gammadot", "T", "T_r", "p"):
        assert np.allclose(F1[name], F2[name], rtol=1e-9, atol=1e-14), name
