"""Cost of the ``rheo dem run`` driver against raw LIGGGHTS on the same input,
and the LIGGGHTS speed-up from 1 to 2 MPI ranks.

    .venv/bin/python benchmarks/bench_dem_driver.py [--quick] [--out FILE]

The scene is the reference cell of validation/dem_reference/reference at
half its depth (3 d, ~7k grains) with short fill, load and shear stages
(~0.08 s simulated; the lid needs ~0.05 s to come down onto the bed), and
the reference runs' thermo cadence (every 0.6 ms).  With the default cadence
of so short a run (duration / 1000: every 11 steps) the driver's unbuffered
line-by-line reading of the thermo output costs about 4 % (measured).
Each case runs in a fresh directory:

* ``driver np=2``: ``rheo dem run SCENE --np 2 --quiet`` (input generation,
  the line-by-line thermo parser, failure checks, manifest and restart
  bookkeeping included);
* ``raw np=2``: ``mpirun -np 2 liggghts -in in.dem -log none`` on the input
  the driver generated, in a copy of its directory before the run;
* ``raw np=1``: the input of the same scene for one rank (it differs only in
  the ``processors`` grid).

The driver overhead is (driver - raw) / raw at 2 ranks (target <= 2 %); the
speed-up is t(raw np=1) / t(raw np=2).  Both cores are needed: run it on a
quiet machine.  The cases are interleaved (raw, driver, raw, ...) so that a
drift in machine load affects both.
"""
from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from dem.run import find_liggghts, prepare  # noqa: E402
from rheo.core.provenance import atomic_write_text, command, versions  # noqa: E402

SCENE = ROOT / "validation/dem_reference/reference/reference_U054.toml"


def bench_scene(dest: Path, quick: bool, shear: float | None = None) -> Path:
    """The reference scene at half depth with short stages (same grains, contacts, walls)."""
    text = SCENE.read_text()
    shear = shear or (0.002 if quick else 0.01)
    stages = (f"settle_time = {0.003 if quick else 0.005}\nload_time = {0.05 if quick else 0.06}\n"
              f"duration = {shear}\n")
    text = text.replace("depth = 2.640000e-03", "depth = 1.320000e-03")
    text = text.replace("duration = 0.6\n", "").replace("load_time = 0.06\n", "")
    every = min(shear / 2, 0.01)        # at most the reference runs' sampling interval
    text = text.replace("restart_interval = 0.02", f"restart_interval = {min(shear / 2, 0.02)}")
    text = text.replace("snapshot_interval = 0.01", f"snapshot_interval = {every}")
    text = text.replace("contact_interval = 0.01", f"contact_interval = {every}")
    # the reference runs' thermo cadence (0.6 s / 1000): the default for a
    # 0.01 s shear would print every 11 steps, 60 times more often
    text = text.replace("[dem]\n", "[dem]\n" + stages + "thermo_interval = 6.0e-4\n")
    path = dest / "bench.toml"
    path.write_text(text)
    return path


def timed(cmd, cwd) -> float:
    t = time.perf_counter()
    res = subprocess.run(cmd, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    dt = time.perf_counter() - t
    if res.returncode != 0:
        raise SystemExit(f"{' '.join(map(str, cmd))} failed ({res.returncode}):\n{res.stderr[-2000:]}")
    return dt


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="shorter stages (~20 s per case)")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--shear", type=float, default=None,
                    help="seconds of shear (default 0.01): a second length separates the driver's "
                         "fixed cost from a per-step cost")
    ap.add_argument("--no-serial", action="store_true", help="skip the 1-rank case")
    ap.add_argument("--out", default=None, help="results file (default: results/bench_dem_driver.txt "
                                                "for a full run, none for --quick)")
    args = ap.parse_args(argv)
    exe, mpirun = find_liggghts()
    rheo = ROOT / ".venv/bin/rheo"
    work = Path(tempfile.mkdtemp(prefix="bench_dem_"))
    scene = bench_scene(work, args.quick, args.shear)
    # the input the driver writes: generate it once by a driver run, keep a pristine copy
    times = {"driver np=2": [], "raw np=2": []} if args.no_serial else \
        {"driver np=2": [], "raw np=2": [], "raw np=1": []}
    template = None
    for rep in range(args.repeats):
        out = work / f"driver{rep}"
        times["driver np=2"].append(timed([rheo, "dem", "run", scene, "--out", out, "--np", "2", "--quiet"], ROOT))
        if template is None:
            template = work / "template"
            template.mkdir()
            for f in out.iterdir():
                if f.is_file() and (f.suffix in (".dem", ".stl") or f.name == "scene.toml"):
                    shutil.copy2(f, template / f.name)
            for sub in ("snap", "contacts", "restart", "burst"):
                (template / sub).mkdir(exist_ok=True)
        for np_ in (2,) if args.no_serial else (2, 1):
            rd = work / f"raw{np_}_{rep}"
            shutil.copytree(template, rd)
            if np_ != 2:     # the input fixes the processor grid: the same scene's input for 1 rank
                (rd / "in.dem").write_text(prepare(scene, rd, np=np_)[2].main)
            times[f"raw np={np_}"].append(timed(
                [mpirun, "--allow-run-as-root", "-np", str(np_), exe, "-in", "in.dem", "-log", "none"], rd))
        print(f"repeat {rep}: " + ", ".join(f"{k} {v[-1]:.1f} s" for k, v in times.items()), flush=True)
    best = {k: min(v) for k, v in times.items()}
    overhead = best["driver np=2"] / best["raw np=2"] - 1.0
    speedup = best["raw np=1"] / best["raw np=2"] if "raw np=1" in best else None
    lines = [f"# command: {command()}", f"# date: {time.strftime('%Y-%m-%d %H:%M:%S')}",
             f"# versions: {versions()}", f"# scene: {SCENE.relative_to(ROOT)} at half depth with short "
             f"stages ({'quick' if args.quick else 'full'}, {args.shear or 'default'} s of shear), "
             f"{args.repeats} repeats, best of each",
             "", "| case | wall time per run (s) | all runs (s) |", "|---|---|---|"]
    for k, v in times.items():
        lines.append(f"| {k} | {best[k]:.2f} | {', '.join(f'{x:.2f}' for x in v)} |")
    lines += ["", f"driver overhead at 2 ranks: {100 * overhead:+.2f} % = "
                  f"{best['driver np=2'] - best['raw np=2']:.2f} s (target <= 2 %: "
                  f"{'met' if overhead <= 0.02 else 'NOT met'} for this run length)"]
    if speedup:
        lines.append(f"LIGGGHTS speed-up 1 -> 2 ranks: {speedup:.2f}x (parallel efficiency {50 * speedup:.0f} %)")
    text = "\n".join(lines) + "\n"
    print(text)
    out = args.out or (None if args.quick else ROOT / "benchmarks/results/bench_dem_driver.txt")
    if out:
        atomic_write_text(out, text)
    shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
