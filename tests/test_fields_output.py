"""FE fields read back with meshio (issue 12: fields.xdmf holds one grid per
function, and meshio reads only the first)."""
from pathlib import Path

import meshio
import numpy as np

from rheo.cli import main
from rheo.core.profile import Profile

ROOT = Path(__file__).resolve().parents[1]


def test_fields_vtu_reads_back_with_every_field(tmp_path):
    out = tmp_path / "o"
    assert main(["solve", str(ROOT / "examples" / "annular_seed_rz.toml"), "--U", "0.054",
                 "--out", str(out)]) == 0
    grid = meshio.read(out / "fields.vtu")
    assert {"v", "g", "mu", "gammadot"} <= set(grid.point_data)
    assert grid.cells[0].type == "triangle" and len(grid.points) > 100
    v = grid.point_data["v"]
    assert np.all(np.isfinite(v)) and v.max() > 0
    # the wall speed in the vtu is the profile's: the largest speed sits at the inner wall
    prof = Profile.read_csv(out / "profile.csv")
    assert abs(v.max() - prof["v"].max()) / prof["v"].max() < 0.05
