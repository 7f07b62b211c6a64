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

    .venv/bin/python benchmarks/bench_coupled.py --taylor-hood [--quick]

runs only (d): the full r-z Taylor-Hood solver (rheo.fe.meridional) and the
planar coupled annulus (rheo.solvers.planar, concentric) on the same cell, error
against cost, serial; output benchmarks/results/bench_coupled_taylor_hood.txt.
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

from rheo.core import scene as scenes  # noqa: E402
from rheo.solvers.rz import AxisymmetricSolver  # noqa: E402
from rheo.core.profile import compare  # noqa: E402
from rheo.core.provenance import atomic_write_text, command, versions  # noqa: E402
from rheo.solvers.radial import RadialSolver  # noqa: E402

U = 0.054


def seed_rz(h, degree=2, h_wall=None):
    sc = scenes.load(ROOT / "examples" / "annular_seed_rz.toml")
    num = replace(sc.numerics, h=h, h_wall=h_wall, degree=degree)
    return replace(sc, geometry=replace(sc.geometry, depth=4.4e-3), numerics=num)


def reference():
    sc = seed_rz(1e-3)
    sc = replace(sc, numerics=replace(sc.numerics, degree=3, cells=800, solver="radial"))
    return RadialSolver(sc).solve(U=U).profile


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
    return (res.profile.meta["numerics"]["dofs"], its, dt,
            compare(res.profile, ref, "v")["rel_l2"], compare(res.profile, ref, "g")["rel_l2"])


def mpi_time(h, n):
    code = ("import sys, time, json; sys.path.insert(0, %r)\n"
            "from benchmarks.bench_coupled import seed_rz\n"
            "from rheo.solvers.rz import AxisymmetricSolver\n"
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
    ap.add_argument("--taylor-hood", action="store_true",
                    help="only section (d), the Taylor-Hood r-z and planar solvers; serial; writes "
                         "benchmarks/results/bench_coupled_taylor_hood.txt")
    args = ap.parse_args(argv)
    if args.taylor_hood:
        return taylor_hood(args.quick)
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
    if args.no_mpi:
        p(f"target: ~1e5 dofs in <= 10 s on 2 cores: {largest[1]} dofs in {largest[3]:.2f} s (1 rank) -> "
          f"{'MET' if largest[3] <= 10 else 'NOT MET'}")
    else:
        best = min(t1, t2)
        p(f"target: ~1e5 dofs in <= 10 s on 2 cores: {largest[1]} dofs in {t2:.2f} s on 2 ranks, "
          f"{t1:.2f} s on 1 -> {'MET' if best <= 10 else 'NOT MET'}")
    if not args.quick:
        atomic_write_text(ROOT / "benchmarks" / "results" / "bench_coupled.txt", buf.getvalue())


def _rel(r, v, ref, name):
    import numpy as np
    b = np.interp(r, ref.r, ref[name])
    return float(np.sqrt(np.mean((v - b) ** 2) / np.mean(b**2)))


def one_meridional(h):
    """Full r-z Taylor-Hood solve of the seed cell (no inertia): (dofs, Newton
    its incl. the swirl start, seconds, err v, err g) at mid-depth against 1D."""
    import numpy as np
    from rheo.fe.output import sample as _sample
    from rheo.solvers.rz import walls as _walls
    from rheo.fe.meridional import MeridionalProblem
    sc = seed_rz(h)
    base = AxisymmetricSolver(sc)
    params = dict(sc.model.params)
    params["fluidity_bc"] = "zero_flux"
    make = lambda: MeridionalProblem(base.tagged, sc.model.name, params, d=sc.material.d,  # noqa: E731
                                     load=base.load, walls=_walls(sc, U), U_ref=U)
    make().solve()                                      # compile + warm-up
    mp = make()
    t = time.perf_counter()
    mp.solve()
    dt = time.perf_counter() - t
    f = mp.fields()
    r = np.linspace(sc.geometry.r_in, sc.geometry.r_out, 161)
    vals = _sample({"v": f["v"], "g": f["g"]}, np.column_stack([r, np.full_like(r, sc.geometry.depth / 2)]))
    its = sum(len(hh) - 1 for _, hh in mp.history)
    return (mp.W.dofmap.index_map.size_global * mp.W.dofmap.index_map_bs, its, dt,
            _rel(r, vals["v"], REF, "v"), _rel(r, vals["g"], REF, "g"))


def one_planar(h):
    """Planar coupled annulus (concentric seed cell): errors averaged over the rays."""
    import numpy as np
    from rheo.solvers.planar import PlanarSolver, ray_profiles
    sc = seed_rz(h)
    PlanarSolver(sc).solve(U)                           # compile + warm-up
    solver = PlanarSolver(sc)
    t = time.perf_counter()
    res = solver.solve(U)
    dt = time.perf_counter() - t
    rays = list(ray_profiles(res).values())
    ev = np.mean([_rel(ray.r, ray["v"], REF, "v") for ray in rays])
    eg = np.mean([_rel(ray.r, ray["g"], REF, "g") for ray in rays])
    its = sum(n for _, n in res.profile.meta["newton"])
    return res.profile.meta["numerics"]["dofs"], its, dt, ev, eg


def taylor_hood(quick=False):
    """Section (d): the Taylor-Hood r-z and planar solvers, error against cost;
    written to benchmarks/results/bench_coupled_taylor_hood.txt."""
    import os
    global REF
    REF = reference()
    gap = 23.21e-3 - 16.44e-3
    buf = io.StringIO()
    p = lambda s="": (print(s), buf.write(s + "\n"))      # noqa: E731
    p("# bench_coupled.py --taylor-hood: full r-z Taylor-Hood and planar coupled solvers "
      "(seed annular cell, U = 54 mm/s)")
    p(f"# command: {command()}")
    p(f"# date: {time.strftime('%Y-%m-%dT%H:%M:%S%z')}")
    p(f"# versions: {versions()}")
    p("# machine: 2 shared cores (busy: a LIGGGHTS run in the background); wall-clock times after a "
      f"warm-up solve (forms compiled); load average at start {os.getloadavg()[0]:.1f}")
    p("# error: relative L2 of v and g against the 1D prescribed-stress solution (degree 3, 800 cells); "
      "r-z at mid-depth, planar averaged over rays at 0, 90, 180 deg")
    p("# r-z time includes the swirl-only start; planar time includes its 1D start")
    p()
    p("## (d) Taylor-Hood P2/P1 (+ P2 log-fluidity): error against cost")
    p(f"{'case':>26} {'dofs':>8} {'Newton':>7} {'time s':>8} {'err v':>10} {'err g':>10}")
    ns = (10, 20) if quick else (10, 20, 40)
    for n in ns:
        r = one_meridional(gap / n)
        p(f"{'r-z Taylor-Hood h=gap/' + str(n):>26} {r[0]:8d} {r[1]:7d} {r[2]:8.2f} {r[3]:10.2e} {r[4]:10.2e}")
    for n in ((4, 8) if quick else (4, 8, 16)):
        r = one_planar(gap / n)
        p(f"{'planar h=gap/' + str(n):>26} {r[0]:8d} {r[1]:7d} {r[2]:8.2f} {r[3]:10.2e} {r[4]:10.2e}")
    atomic_write_text(ROOT / "benchmarks" / "results" / "bench_coupled_taylor_hood.txt", buf.getvalue())


REF = None

if __name__ == "__main__":
    main()
