"""Base and lid contacts rebuilt from the overlaps (dem.planes) restore sigma_zz."""
import math

import numpy as np
import pytest

from dem.cg import Contacts, Gaussian, Radial, Snapshot
from dem.cg.fields import derive, moments
from dem.planes import lid_height, plane_contacts, with_base_and_lid

D, KN = 1.0e-3, 1.0e4


def _columns(n_col=48, layers=6, force=2.0e-3, r_mid=0.02):
    """Vertical columns of touching grains on a ring, squeezed between the
    base (z = 0) and a lid by ``force`` each; only the grain-grain contacts
    are listed, as in a LIGGGHTS pair dump."""
    delta = force / KN
    ang = 2 * np.pi * (np.arange(n_col) + 0.5) / n_col
    z = D / 2 - delta + D * np.arange(layers)
    X = np.array([[r_mid * math.cos(t), r_mid * math.sin(t), zz] for t in ang for zz in z])
    ids = np.arange(1, len(X) + 1)
    i1 = np.array([c * layers + k for c in range(n_col) for k in range(layers - 1)])
    f = np.tile([0.0, 0.0, -force], (len(i1), 1))          # on the lower grain, from above
    cont = Contacts(X[i1], X[i1 + 1], f, ids[i1], ids[i1 + 1])
    z_lid = z[-1] + D / 2 - delta
    snap = Snapshot(X, None, D / 2, 1e-6, ids=ids, types=np.ones(len(X), int), contacts=cont)
    return snap, z_lid, n_col * force


def test_plane_forces_and_lid_height_are_recovered():
    snap, z_lid, total = _columns()
    assert lid_height(snap, total, KN) == pytest.approx(z_lid, abs=1e-13)
    base = plane_contacts(snap, 0.0, +1.0, KN)
    lid = plane_contacts(snap, z_lid, -1.0, KN)
    assert base.f[:, 2].sum() == pytest.approx(total, rel=1e-9)
    assert lid.f[:, 2].sum() == pytest.approx(-total, rel=1e-9)
    assert np.all(base.wall) and np.allclose(base.x2[:, 2], 0.0)
    with pytest.raises(ValueError, match="kn"):
        lid_height(snap, 1e4 * total, KN)


def test_rebuilt_base_and_lid_restore_sigma_zz():
    """The virial sum_c f_z b_z of the column is its load times its height:
    with the plane contacts the coarse-grained sigma_zz integrates to exactly
    that, without them it misses the two end segments (2 R / H of it)."""
    snap, z_lid, total = _columns()
    co = Radial.between(0.015, 0.025, 40, mode="cell")     # exact bin averages
    k = Gaussian(D)
    full = with_base_and_lid(snap, KN, total)

    def integral(s):
        c = co.resolve(s)
        F = derive(moments(s, c, k), c)[0]
        return (F["sigma_zz"] * 2 * np.pi * c.centres * c.L_z * c.widths).sum()

    exact = -total * z_lid
    assert integral(full) == pytest.approx(exact, rel=1e-9)
    missing = integral(snap) / exact
    assert missing == pytest.approx(1 - D / z_lid, rel=1e-3)      # two half-diameters lost
