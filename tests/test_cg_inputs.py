"""``rheo cg`` refuses hostile input with a named error (exit 2) before any
work, instead of a silent wrong profile (issue 12, the rheo cg cases)."""
import numpy as np
import pytest

from dem import readers
from dem.cg import cli

from test_cg_cli import make_cell


def _run(tmp_path, *extra, dumps="snap.*.dump"):
    return cli.cli_cg([str(tmp_path / dumps), "--bins", "12", "--batches", "2", "--no-w-scan",
                       "--no-extrapolate", "--out", str(tmp_path / "out"), *extra])


def _edit(path, **change):
    snap = readers.read_dump(path)[0]
    for key, fn in change.items():
        snap[key] = fn(snap[key])
    readers.write_dump(path, [snap])


@pytest.mark.parametrize("args, message", [
    (["--batches", "0"], "--batches 0: allowed batches >= 1"),
    (["--bins", "1"], "--bins 1: allowed 2 <= bins"),
    (["--w", "1e3"], "--w 1000.0: allowed 0 < w <= 100"),
    (["--w", "20"], "--w 20: the kernel"),
    (["--types", "99"], "--types 99: no grain of these types"),
])
def test_bad_options_are_named(tmp_path, capsys, args, message):
    make_cell(tmp_path, steps=(1000, 2000))
    assert _run(tmp_path, *args) == 2
    assert message in capsys.readouterr().err


def test_non_finite_grain_is_refused(tmp_path, capsys):
    """One NaN velocity used to turn v, p, tau, mu, T into NaN in every bin."""
    make_cell(tmp_path, steps=(1000, 2000))
    _edit(tmp_path / "snap.2000.dump", vx=lambda a: np.where(np.arange(a.size) == 7, np.nan, a))
    assert _run(tmp_path) == 2
    err = capsys.readouterr().err
    assert "step 2000: 1 grain(s) with non-finite vx, vy, vz (first id 8)" in err


def test_nan_position_is_refused_not_dropped(tmp_path, capsys):
    make_cell(tmp_path, steps=(1000, 2000))
    _edit(tmp_path / "snap.1000.dump", x=lambda a: np.where(np.arange(a.size) < 3, np.nan, a))
    assert _run(tmp_path) == 2
    assert "3 grain(s) with non-finite x, y, z" in capsys.readouterr().err


def test_same_snapshot_under_two_names_is_refused(tmp_path, capsys):
    make_cell(tmp_path, steps=(1000, 2000))
    (tmp_path / "snap.copy.dump").write_text((tmp_path / "snap.2000.dump").read_text())
    assert _run(tmp_path) == 2
    assert "appear twice" in capsys.readouterr().err


def test_empty_snapshot_is_refused(tmp_path, capsys):
    """A snapshot with no grains used to lower phi by 10 % silently."""
    make_cell(tmp_path, steps=(1000, 2000))
    _edit(tmp_path / "snap.2000.dump", **{k: (lambda a: a[:0]) for k in
                                          ("id", "type", "x", "y", "z", "vx", "vy", "vz",
                                           "radius", "mass")})
    assert _run(tmp_path) == 2
    assert "has no grains" in capsys.readouterr().err


def test_empty_contact_dump_is_named(tmp_path, capsys):
    """It used to say 'moments of different kinds cannot be averaged'."""
    make_cell(tmp_path, steps=(1000, 2000))
    c = readers.read_contacts(tmp_path / "contacts.2000.dump")[0]
    for k in ("x1", "y1", "z1", "x2", "y2", "z2", "id1", "id2", "periodic", "fx", "fy", "fz"):
        c[k] = c[k][:0]
    readers.write_dump(tmp_path / "contacts.2000.dump", [c], local=True)
    assert _run(tmp_path, "--contacts", str(tmp_path / "contacts.*.dump")) == 2
    assert "an empty contact dump?" in capsys.readouterr().err


def test_contacts_of_another_dump_are_refused(tmp_path, capsys):
    make_cell(tmp_path, steps=(1000, 2000))
    c = readers.read_contacts(tmp_path / "contacts.2000.dump")[0]
    c["id1"] = c["id1"] + 100000
    readers.write_dump(tmp_path / "contacts.2000.dump", [c], local=True)
    assert _run(tmp_path, "--contacts", str(tmp_path / "contacts.*.dump")) == 2
    assert "name grain ids not in the particle dump" in capsys.readouterr().err


def test_lucy_kernel_from_the_command_line(tmp_path, capsys):
    """Issue 11: a kernel added in kernels.py is usable from rheo cg."""
    from rheo.core.profile import Profile
    make_cell(tmp_path, steps=(1000, 2000))
    assert cli.cli_cg([str(tmp_path / "snap.*.dump"), "--kernel", "lucy", "--bins", "12",
                       "--batches", "2", "--no-w-scan", "--out", str(tmp_path / "out")]) == 0
    assert "no bias-free columns" in capsys.readouterr().out
    prof = Profile.read_csv(tmp_path / "out" / "cg_profile.csv")
    assert "lucy" in prof.meta["kernel"].lower() and np.all(np.isfinite(prof["phi"]))
