"""``rheo dem`` argument parsing (no LIGGGHTS needed)."""
import pytest

from dem.cli import cli_dem
from rheo.core import scene


def test_help(capsys):
    with pytest.raises(SystemExit) as ex:
        cli_dem(["--help"])
    assert ex.value.code == 0
    assert "run" in capsys.readouterr().out
    with pytest.raises(SystemExit) as ex:
        cli_dem(["run", "--help"])
    out = capsys.readouterr().out
    assert ex.value.code == 0
    for opt in ("SCENE.toml", "--np", "--out", "--resume", "--speed"):
        assert opt in out


def test_bad_np_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as ex:
        cli_dem(["run", "x.toml", "--np", "5"])
    assert ex.value.code == 2


def test_scene_error_exit_code(tmp_path, capsys):
    # the bundled seed scene has no [dem] duration and three speeds
    assert cli_dem(["run", str(scene.default_path()), "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert "scene error" in err and "several speeds" in err
    assert cli_dem(["run", str(scene.default_path()), "--speed", "1",
                    "--out", str(tmp_path / "r")]) == 2
    assert "[dem] duration: missing (required)" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()
