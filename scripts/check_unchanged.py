"""Check that a restructuring left the numbers unchanged.

    python scripts/check_unchanged.py [--examples] [--validation] [--base REV]
                                      [--bootstrap N] [--work DIR] [--summary FILE]

* ``--examples``: regenerate the tables of ``examples/results.md`` (a copy of
  ``examples/`` in a scratch directory, so nothing committed is overwritten)
  and compare them with the committed file; with ``--base`` also with the
  tables the base revision's code writes.
* ``--demo``: ``rheo demo --no-validate`` (the four models on the seed cell,
  1D) with this tree's code and the base revision's; every profile CSV
  compared field by field (max |difference| / max |field| <= 1e-9).
* ``--validation``: run ``rheo validate`` on the committed reference DEM data
  (the inputs of ``validation/make_reports.sh``) with this tree's code and with
  the base revision's code (``git archive REV``), and compare the reports
  (report.md, metrics, params, fitted profiles) of the two.

Numbers are compared token by token: equal to round-off (relative 1e-9), or,
for a number printed with few digits, within one unit of its last printed
digit.  Lines that record the command, versions, commit or wall-clock time
are skipped.  Exit status 1 if anything differs; the summary (Markdown) is
printed and written to ``--summary``.
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PYTHON = sys.executable
NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")
SKIP = re.compile(r"command|versions|commit|^#|<!--|wall time|seconds", re.IGNORECASE)
TIME = re.compile(r"\b\d+(?:\.\d+)? s\b")          # "7.3 s": wall-clock time in the text
REFERENCE = "validation/dem_reference/reference"
VALIDATE_RUNS = {  # name -> arguments (relative to the tree), as in validation/make_reports.sh
    "reference": [*(f"{REFERENCE}/reference_U{u}" for u in ("017", "054", "170")),
                  "--predict", "validation/dem_reference/transfer/transfer_U080",
                  "--previous", "validation/reports/reference/params_before_issue10.csv"],
    "second_U100": [f"{REFERENCE}/second_U100",
                    "--previous", "validation/reports/second_U100/params_before_issue10.csv"],
}


def _last_digit(token: str) -> float:
    mant, _, exp = token.lower().partition("e")
    decimals = len(mant.split(".")[1]) if "." in mant else 0
    return 10.0 ** (-decimals + (int(exp) if exp else 0))


def compare_text(a: str, b: str, *, time_columns=True) -> list[str]:
    """Differences between two texts of numbers (see the module docstring)."""
    la, lb = a.splitlines(), b.splitlines()
    out = []
    if len(la) != len(lb):
        out.append(f"{len(la)} lines against {len(lb)}")
    skip_cols: set[int] = set()
    for i, (x, y) in enumerate(zip(la, lb)):
        if SKIP.search(x) and SKIP.search(y):
            continue
        if x.startswith("|") and time_columns:
            cells = [c.strip() for c in x.strip("|").split("|")]
            if any("time" in c.lower() for c in cells):      # a table header: find its time columns
                skip_cols = {k for k, c in enumerate(cells) if "time" in c.lower()}
            elif not x.startswith("|-"):
                cy = [c.strip() for c in y.strip("|").split("|")]
                x = "|".join(c for k, c in enumerate(cells) if k not in skip_cols)
                y = "|".join(c for k, c in enumerate(cy) if k not in skip_cols)
        elif not x.startswith("|"):
            skip_cols = set()
        x, y = TIME.sub("<time>", x), TIME.sub("<time>", y)
        if NUMBER.sub("#", x) != NUMBER.sub("#", y):
            out.append(f"line {i + 1}: text differs:\n    {x[:160]}\n    {y[:160]}")
            continue
        for p, q in zip(NUMBER.findall(x), NUMBER.findall(y)):
            if p == q:
                continue
            u, v = float(p), float(q)
            tol = max(1e-9 * max(abs(u), abs(v)), 1e-300,
                      1.01 * max(_last_digit(p), _last_digit(q)) if min(len(p), len(q)) < 12 else 0.0)
            if abs(u - v) > tol:
                out.append(f"line {i + 1}: {p} != {q}")
    return out


def compare_sections(a: str, b: str) -> list[str]:
    """:func:`compare_text` per ``## `` section of two Markdown files (so that
    sections appended in another order or after a comment still line up)."""
    def sections(text):
        out, cur = {}, None
        for line in text.splitlines():
            if line.startswith("## "):
                cur = line
                out[cur] = []
            elif cur is not None and not line.startswith("<!--"):
                out[cur].append(line)
        return {k: "\n".join(v).strip() for k, v in out.items()}
    sa, sb = sections(a), sections(b)
    out = [f"section only in one file: {k}" for k in sorted(set(sa) ^ set(sb))]
    for k in sa:
        if k in sb:
            out += [f"{k[3:40]}...: {d}" for d in compare_text(sa[k], sb[k])]
    return out


def _env(tree: Path) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(tree)
    env["MPLBACKEND"] = "Agg"
    return env


def _rheo(tree: Path, args: list[str], cwd: Path) -> None:
    code = "import sys; from rheo.cli import main; sys.exit(main(sys.argv[1:]))"
    subprocess.run([PYTHON, "-c", code, *args], cwd=cwd, env=_env(tree), check=True,
                   stdout=subprocess.DEVNULL)


def snapshot(rev: str, where: Path, repo: Path = ROOT) -> Path:
    """The tree of a git revision, extracted (read-only use of the repository)."""
    where.mkdir(parents=True, exist_ok=True)
    archive = subprocess.run(["git", "-C", str(repo), "archive", rev], check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(where)], input=archive, check=True)
    return where


def run_examples(tree: Path, work: Path) -> str:
    """results.md of ``tree``'s examples/run_examples.py, run on a scratch copy."""
    ex = work / "examples"
    shutil.rmtree(ex, ignore_errors=True)
    shutil.copytree(tree / "examples", ex, ignore=shutil.ignore_patterns("figures", "results.md"))
    subprocess.run([PYTHON, str(ex / "run_examples.py")], cwd=work, env=_env(tree), check=True,
                   stdout=subprocess.DEVNULL)
    return (ex / "results.md").read_text()


def run_validation(tree: Path, work: Path, bootstrap: int) -> dict[str, Path]:
    out = {}
    for name, args in VALIDATE_RUNS.items():
        dest = work / "validate" / name
        shutil.rmtree(dest, ignore_errors=True)
        _rheo(tree, ["validate", *args, "--out", str(dest), "--bootstrap", str(bootstrap)], cwd=tree)
        out[name] = dest
    return out


def compare_profiles(a: Path, b: Path, rtol: float = 1e-9) -> tuple[list[str], float]:
    """Differences of the profile CSVs under two directories, field by field;
    and the largest max |difference| / max |field| found."""
    sys.path.insert(0, str(ROOT))
    import numpy as np
    from rheo.core.profile import Profile
    out, worst = [], 0.0
    for pb in sorted(b.rglob("*.csv")):
        pa = a / pb.relative_to(b)
        if not pa.is_file():
            out.append(f"{pb.relative_to(b)}: only in base")
            continue
        x, y = Profile.read_csv(pa), Profile.read_csv(pb)
        if list(x.fields) != list(y.fields):
            out.append(f"{pb.relative_to(b)}: fields {list(x.fields)} != {list(y.fields)}")
            continue
        for k in y.fields:
            scale = float(np.nanmax(np.abs(y[k]))) if np.isfinite(y[k]).any() else 0.0
            err = float(np.nanmax(np.abs(x[k] - y[k]))) / scale if scale > 0 else float(np.nanmax(np.abs(x[k])))
            worst = max(worst, err)
            if not err <= rtol:
                out.append(f"{pb.relative_to(b)}: {k} differs by {err:.3e} of its maximum")
    return out, worst


def compare_dirs(a: Path, b: Path) -> list[str]:
    """Differences of the text outputs (md, csv) of two report directories."""
    out = []
    names = sorted({p.relative_to(a) for p in a.rglob("*") if p.suffix in (".md", ".csv")}
                   | {p.relative_to(b) for p in b.rglob("*") if p.suffix in (".md", ".csv")})
    for rel in names:
        pa, pb = a / rel, b / rel
        if not (pa.is_file() and pb.is_file()):
            out.append(f"{rel}: only in {'branch' if pa.is_file() else 'base'}")
            continue
        out += [f"{rel}: {d}" for d in compare_text(pa.read_text(), pb.read_text())]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--examples", action="store_true")
    ap.add_argument("--demo", action="store_true")
    ap.add_argument("--validation", action="store_true")
    ap.add_argument("--base", default=None, help="git revision to compare with (e.g. main)")
    ap.add_argument("--bootstrap", type=int, default=50, help="bootstrap replicates of rheo validate")
    ap.add_argument("--work", default=None, help="scratch directory (default: a temporary one)")
    ap.add_argument("--summary", default=None, help="write the summary (Markdown) here")
    ap.add_argument("--repo", default=str(ROOT), help="git repository holding --base (default: this tree)")
    args = ap.parse_args(argv)
    work = Path(args.work or tempfile.mkdtemp(prefix="check_unchanged_"))
    base = None
    if args.base:
        rev = subprocess.run(["git", "-C", args.repo, "rev-parse", "--short", args.base], check=True,
                             capture_output=True, text=True).stdout.strip()
        base = snapshot(rev, work / f"base_{rev}", Path(args.repo))
    lines = ["# check_unchanged", "", f"tree: {ROOT.name}, base: {args.base or '-'}"
             + (f" ({rev})" if args.base else ""), ""]
    bad = 0
    if args.examples:
        mine = run_examples(ROOT, work / "branch")
        diffs = compare_sections(mine, (ROOT / "examples" / "results.md").read_text())
        lines += [f"## examples/results.md regenerated vs committed: {len(diffs)} differences", ""]
        lines += [f"- {d}" for d in diffs[:50]] + [""]
        bad += bool(diffs)
        if base is not None:
            theirs = run_examples(base, work / "base")
            diffs = compare_sections(mine, theirs)
            lines += [f"## examples/results.md: branch vs base: {len(diffs)} differences", ""]
            lines += [f"- {d}" for d in diffs[:50]] + [""]
            bad += bool(diffs)
    if args.demo:
        if base is None:
            ap.error("--demo compares with a base revision: give --base")
        runs = {}
        for name, tree in (("branch", ROOT), ("base", base)):
            dest = work / "demo" / name
            shutil.rmtree(dest, ignore_errors=True)
            _rheo(tree, ["demo", "--no-validate", "--out", str(dest)], cwd=work)
            runs[name] = dest
        diffs, worst = compare_profiles(runs["branch"], runs["base"])
        lines += [f"## rheo demo --no-validate (4 models x 3 speeds, 1D): branch vs base: {len(diffs)} "
                  f"differences (largest relative deviation {worst:.1e})", ""]
        lines += [f"- {d}" for d in diffs[:50]] + [""]
        bad += bool(diffs)
    if args.validation:
        if base is None:
            ap.error("--validation compares with a base revision: give --base")
        mine = run_validation(ROOT, work / "branch", args.bootstrap)
        theirs = run_validation(base, work / "base", args.bootstrap)
        for name in VALIDATE_RUNS:
            diffs = compare_dirs(mine[name], theirs[name])
            lines += [f"## rheo validate {name} (--bootstrap {args.bootstrap}): branch vs base: "
                      f"{len(diffs)} differences", ""]
            lines += [f"- {d}" for d in diffs[:50]] + [""]
            bad += bool(diffs)
    text = "\n".join(lines) + "\n"
    print(text)
    if args.summary:
        Path(args.summary).write_text(text)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
