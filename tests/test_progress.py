"""Progress lines (rheo.core.progress): whole lines when stderr is not a terminal."""
from rheo.core.progress import steps


def test_lines_not_carriage_returns(capsys):
    assert list(steps(range(5), "work", every=0.0)) == list(range(5))
    err = capsys.readouterr().err
    assert "\r" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 5 and lines[-1].startswith("work: 5/5")


def test_quiet_and_unsized(capsys):
    assert list(steps(iter([1, 2]), "x", quiet=True)) == [1, 2]
    assert list(steps(iter([1, 2]), "y", every=1e9)) == [1, 2]
    assert capsys.readouterr().err == ""                # unsized: no total, no last line
