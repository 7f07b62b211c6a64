"""Output files follow the umask; the DEM driver names a missing tool (issue 12)."""
import os
import shutil

import pytest

from rheo.provenance import atomic_write_text, umask_mode


def test_outputs_follow_the_umask(tmp_path):
    old = os.umask(0o022)
    try:
        atomic_write_text(tmp_path / "a.csv", "x\n")
        assert os.stat(tmp_path / "a.csv").st_mode & 0o777 == 0o644 == umask_mode()
    finally:
        os.umask(old)


@pytest.mark.skipif(shutil.which("liggghts") is None and not os.path.exists("/usr/bin/liggghts"),
                    reason="LIGGGHTS not installed")
def test_missing_stdbuf_is_named(tmp_path, monkeypatch):
    from dem import run as runmod
    from test_dem_liggghts import write_scene
    scene = write_scene(tmp_path / "tiny.toml")
    real = shutil.which
    monkeypatch.setattr(runmod.shutil, "which", lambda name, *a, **k: None if name == "stdbuf"
                        else real(name, *a, **k))
    with pytest.raises(runmod.DemRunError, match="stdbuf .* is not on PATH") as err:
        runmod.run(scene, tmp_path / "run", np=1, progress=False)
    assert err.value.kind == "setup"
