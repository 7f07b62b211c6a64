"""Coupled r-z velocity-fluidity solver: cost, Newton iterations and error.

    .venv/bin/python benchmarks/bench_coupled.py [--quick] [--no-mpi]

Scene: the seed's annular cell in r-z (frictionless base and lid, uniform
pressure), U = 54 mm/s, cooperative model with zero-flux walls.  That flow is
independent of z, so the 1D prescribed-stress solution (degree 3, 800 cells)
is its exact solution: errors are relative L2 of v and g at mid-depth.

Prints, in one run: (a) dofs, Newton iterations, solve time and error against
mesh size for P2 (uniform) -- up to ~1e5 dofs; (b) error against cost for P2
versus P3 and uniform versus graded meshes (h_wall = h/4 at the moving wall);
(c) wall time of the largest solve at 1 and 2 MPI ranks and the parallel
efficiency.  Solve times exclude form compilation (a warm-up solve first).
Output: benchmarks/results/bench_coupled.txt.
"""
from __future__ import annotations

import argparse
import io
import json
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rheo import scene as scenes  # noqa: E402
from rheo.axisymmetric import AxisymmetricSolver  # noqa: E402
from rheo.profile import compare  # noqa: E402
from rheo.provenance import atomic_write_text, command, versions  # noqa: E402
from rheo.radial import RadialSolver  # noqa: E402

U = 0.054


def seed_rz(h, degree=2, h_wall=None):
    sc = scenes.load(ROOT / "examples" / "annular_seed_rz.toml")
    num = replace(sc.numerics, h=h, h_wall=h_wall, degree=degree)
    return replace(sc, geometry=replace(sc.geometry, depth=4.4e-3), numerics=num)


def reference():
    sc = seed_rz(1e-3)
    sc = replace(sc, numerics=replace(sc.numerics, degree=3, cells=800, solver="radial"))
    return RadialSolver(sc).solve(U=U)


def one(h, degree=2, h_wall=None):
    """(dofs, newton its, seconds, err v, err g) of one solve after a warm-up."""
    sc = seed_rz(h, degree, h_wall)
    solver = AxisymmetricSolver(sc)
    solver.solve(U)                                     # compile + warm-up
    prob = solver.problem(U)
    prob.w.x.array[:] = 0.0                             # solve again from rest
    t = time.perf_counter()
    res = solver.solve(U)
    dt = time.perf_counter() - t
    its = sum(len(hh) - 1 for _, hh in prob.history)
    ref = REF
    return (res["mid"].meta["numerics"]["dofs"], its, dt,
            compare(res["mid"], ref, "v")["rel_l2"], compare(res["mid"], ref, "g")["rel_l2"])


def mpi_time(h, n):
    code = ("import sys, time, json; sys.path.insert(0, %r)\n"
            "from benchmarks.bench_coupled import seed_rz\n"
            "from rheo.axisymmetric import AxisymmetricSolver\n"
            "from mpi4py import MPI\n"
            "s = AxisymmetricSolver(seed_rz(%r)); s.solve(%r); p = s.problem(%r); p.w.x.array[:] = 0\n"
            "MPI.COMM_WORLD.Barrier(); t = time.perf_counter(); s.solve(%r); MPI.COMM_WORLD.Barrier()\n"
            "dt = time.perf_counter() - t\n"
            "if MPI.COMM_WORLD.rank == 0: print(json.dumps({'t': dt}))\n") % (str(ROOT), h, U, U, U)
    exe = Path(sys.executable)
    out = subprocess.run([str(exe.parent / "mpiexec"), "-n", str(n), str(exe), "-c", code],
                         capture_output=True, text=True, timeout=1800)
    if out.returncode:
        raise RuntimeError(out.stderr[-2000:])
    return json.loads(out.stdout.strip().splitlines()[-1])["t"]


def main(argv=None):
    global REF
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small meshes only, no file written")
    ap.add_argument("--no-mpi", action="store_true", help="skip the 2-rank timing")
    args = ap.parse_args(argv)
    REF = reference()
    gap = 23.21e-3 - 16.44e-3
    buf = io.StringIO()
    p = lambda s="": (print(s), buf.write(s + "\n"))      # noqa: E731
    p("# bench_coupled.py: coupled r-z velocity-fluidity solver (seed annular cell, U = 54 mm/s)")
    p(f"# command: {command()}")
    p(f"# date: {time.strftime('%Y-%m-%dT%H:%M:%S%z')}")
    p(f"# versions: {versions()}")
    import os
    p("# machine: 2 shared cores; wall-clock times after a warm-up solve (forms compiled); "
      f"load average at start {os.getloadavg()[0]:.1f}")
    p()
    p("## (a) P2, uniform meshes: cost and error against mesh size")
    p(f"{'h/gap':>8} {'dofs':>8} {'Newton':>7} {'time s':>8} {'err v':>10} {'err g':>10}")
    ns = (10, 20, 40) if args.quick else (10, 20, 40, 80, 128)
    rows = []
    for n in ns:
        r = one(gap / n)
        rows.append((n, *r))
        p(f"{1 / n:8.4f} {r[0]:8d} {r[1]:7d} {r[2]:8.2f} {r[3]:10.2e} {r[4]:10.2e}")
    p()
    p("## (b) error against cost: element degree and grading (h_wall = h/4)")
    p(f"{'case':>22} {'dofs':>8} {'time s':>8} {'err v':>10} {'err g':>10}")
    for label, kw in (("P2 uniform h=gap/20", dict(h=gap / 20)),
                      ("P2 graded h=gap/20", dict(h=gap / 20, h_wall=gap / 80)),
                      ("P3 uniform h=gap/20", dict(h=gap / 20, degree=3)),
                      ("P3 uniform h=gap/10", dict(h=gap / 10, degree=3)),
                      ("P3 graded h=gap/10", dict(h=gap / 10, degree=3, h_wall=gap / 40))):
        r = one(**kw)
        p(f"{label:>22} {r[0]:8d} {r[2]:8.2f} {r[3]:10.2e} {r[4]:10.2e}")
    if not args.no_mpi:
        p()
        n = ns[-1]
        t1, t2 = mpi_time(gap / n, 1), mpi_time(gap / n, 2)
        p(f"## (c) parallel: h = gap/{n} ({rows[-1][1]} dofs)")
        p(f"1 rank {t1:.2f} s, 2 ranks {t2:.2f} s: speed-up {t1 / t2:.2f}, efficiency {t1 / (2 * t2):.2f}")
    largest = rows[-1]
    p()
    p(f"target: ~1e5 dofs in <= 10 s on 2 cores: {largest[1]} dofs in {largest[3]:.2f} s (1 rank) -> "
      f"{'MET' if largest[3] <= 10 else 'NOT MET'}")
    if not args.quick:
        atomic_write_text(ROOT / "benchmarks" / "results" / "bench_coupled.txt", buf.getvalue())


REF = None

if __name__ == "__main__":
    main()
