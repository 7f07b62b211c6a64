"""The corrected CG stress of the committed reference data against the wall
loads of the same snapshots (validation.balance; the full check, with the
old construction beside it, is validation/dem_reference/stress_check.py)."""
from pathlib import Path

import numpy as np
import pytest

from dem.cg.cli import load_snapshots
from validation import balance, data as vdata, fits

REF = Path(__file__).resolve().parents[1] / "validation" / "dem_reference" / "reference"


@pytest.mark.parametrize("name", ["reference_U017", "reference_U054"])
def test_measured_mu_i_is_the_momentum_balance(name):
    """median r^2 |sigma_rt| / (r_in^2 p) equals |T| / (2 pi r_in^2 H p)
    within 2 %, T summed from the contacts of the profile's own snapshots.
    (With sqrt(J2) it is 5-10 % above, and with the old mirrored branches and
    no base and lid contacts 10-15 %: the issue-10 findings.)  Not U170: its
    four committed snapshots are not in torque balance (outer/inner wall
    torque 0.94), so their bulk r^2 sigma_rt lies 5 % below the inner torque."""
    d = vdata.load(REF / name)
    mask = vdata.torque_region(d)
    snaps = load_snapshots(sorted(str(p) for p in (REF / name / "snap").glob("*.dump.gz")),
                           sorted(str(p) for p in (REF / name / "contacts").glob("*.dump.gz")))
    t0 = d.profile.meta["steady_from_s"]
    # the profile averages the committed snapshots of the steady window
    snaps = snaps[-int(d.profile.meta["n_snapshots"]):]
    T = np.mean([balance.wall_torques(s)["T_in"] for s in snaps])
    H = np.mean([balance.bed_height(s) for s in snaps])
    p = fits.mean_pressure(d, mask)
    assert fits.measured_mu_i(d, mask) == pytest.approx(balance.wall_mu(T, d.r_in, H, p), rel=0.02)
    j2 = vdata.load(REF / name, stress="J2")
    assert fits.measured_mu_i(j2, mask) > 1.03 * fits.measured_mu_i(d, mask)
    assert t0 >= 0.1
