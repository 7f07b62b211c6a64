"""`mpiexec -n 2 rheo solve` (dolfinx/PETSc distributed) gives the serial result."""
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from rheo.core.profile import compare, Profile

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent


@pytest.mark.skipif(not (BIN / "mpiexec").exists(), reason="the venv's mpiexec (MPICH wheel) is missing")
def test_two_ranks_match_serial(tmp_path):
    scene = ROOT / "examples" / "annular_seed_rz.toml"
    rheo = shutil.which("rheo", path=str(BIN)) or str(BIN / "rheo")
    runs = {}
    for n in (1, 2):
        out = tmp_path / f"np{n}"
        cmd = [str(BIN / "mpiexec"), "-n", str(n), rheo, "solve", str(scene), "--U", "0.054", "--out", str(out)]
        res = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
        assert res.returncode == 0, res.stderr[-2000:]
        runs[n] = Profile.read_csv(out / "profile.csv")
        assert (out / "fields.xdmf").exists()
    assert runs[2].meta["mpi_ranks"] == 2
    for field in ("v", "g", "mu", "gammadot"):
        assert compare(runs[2], runs[1], field)["rel_l2"] < 1e-9, field


@pytest.mark.skipif(not (BIN / "mpiexec").exists(), reason="the venv's mpiexec (MPICH wheel) is missing")
def test_two_ranks_several_speeds_exit(tmp_path):
    """The README's distributed command (three speeds) used to write every
    profile and then hang at exit, both ranks in PETSc destroys: the solvers
    are now destroyed collectively (rheo.solvers.base.sweep)."""
    scene = ROOT / "examples" / "annular_seed_rz.toml"
    rheo = shutil.which("rheo", path=str(BIN)) or str(BIN / "rheo")
    cmd = [str(BIN / "mpiexec"), "-n", "2", rheo, "solve", str(scene), "--out", str(tmp_path)]
    try:
        res = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
    except subprocess.TimeoutExpired:
        subprocess.run(["pkill", "-f", str(tmp_path)], check=False)
        pytest.fail("mpiexec -n 2 rheo solve (three speeds) did not exit within 240 s")
    assert res.returncode == 0, res.stderr[-2000:]
    assert len(list(tmp_path.glob("U_*/profile.csv"))) == 3
