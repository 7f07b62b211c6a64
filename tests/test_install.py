"""The installer explains a missing Python >= 3.12 in one line."""
import os
import subprocess
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "make-venv.sh"


def test_missing_python_is_one_line(tmp_path):
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    for tool in ("bash", "ls", "sort", "grep", "cat"):         # a PATH without any python
        src = subprocess.run(["bash", "-c", f"command -v {tool}"], capture_output=True, text=True).stdout.strip()
        if src:
            (bin_dir / tool).symlink_to(src)
    env = {"PATH": str(bin_dir), "HOME": str(tmp_path)}
    res = subprocess.run([str(bin_dir / "bash"), str(SCRIPT), str(tmp_path / "venv")],
                         capture_output=True, text=True, env=env)
    assert res.returncode == 1
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Python >= 3.12" in lines[0]
    assert not (tmp_path / "venv").exists()
