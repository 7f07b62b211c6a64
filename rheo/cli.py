"""Command line: ``rheo solve``, ``demo``, ``compare``, ``dem ...``, ``cg ...``, ``validate ...``.

Every command writes CSV profiles (SI units in the header, scene, command
and versions recorded) and PNG figures of them.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import scene as scenes
from .scene import SceneError

MODELS = scenes.MODELS


def _switch_model(sc, name: str):
    """The scene with another model.  Its parameters are the seed's Table 7.1
    fits for that model (each model's b is its own fit); only the scene's
    yield ratio mu_s is kept."""
    from .seed import DEFAULTS
    if name == sc.model.name:
        return sc, []
    fill = {k: v for k, v in DEFAULTS[name].items() if not (k == "mu_s" and "mu_s" in sc.model.params)}
    return sc.with_model(name, **fill), sorted(fill)


def _cases(sc, U=None, mu_i=None):
    if U is not None:
        return [("U", u) for u in U]
    if mu_i is not None:
        return [("mu_i", mu_i)]
    if sc.loading.U is not None:
        return [("U", u) for u in sc.loading.U]
    return [("mu_i", sc.loading.mu_i)]


def choose_solver(sc, dim: int | None = None) -> tuple[str, str]:
    """Which solver a scene needs, and why (printed): model only what the scene requires."""
    choice = sc.numerics.solver
    ecc = getattr(sc.geometry, "eccentricity", 0.0)
    if ecc > 0:
        if dim is not None or choice not in ("auto", "planar"):
            asked = f"--dim {dim}" if dim is not None else f"[numerics] solver = {choice!r}"
            raise SceneError(f"{asked}: [geometry] eccentricity = {ecc:g} m needs the planar "
                             "coupled solver (allowed: solver = 'auto' or 'planar', no --dim)")
        return "planar", (f"2D in-plane coupled solve (Taylor-Hood + log-fluidity): eccentric inner "
                          f"cylinder, eccentricity = {ecc:g} m, which the 1D and r-z solvers cannot model")
    if choice == "planar" and dim is None:
        return "planar", "[numerics] solver = 'planar'"
    inertia = getattr(sc.numerics, "inertia", False)
    if inertia or choice == "meridional":
        if dim is not None:
            asked = "inertia = true" if inertia else "solver = 'meridional'"
            raise SceneError(f"--dim {dim}: [numerics] {asked} needs the full r-z Taylor-Hood "
                             "solver (no --dim)")
        if choice == "meridional":
            return "meridional", ("[numerics] solver = 'meridional'"
                                  + (", inertia = true" if inertia else ""))
        return "meridional", ("full r-z Taylor-Hood solve: inertia = true (the centrifugal term "
                              "drives a meridional flow, which the swirl-only solvers neglect)")
    if dim == 2:
        return "annulus", "2D annulus solve, requested with --dim 2"
    if dim == 1:
        return "radial", "1D radial solve, requested with --dim 1"
    if choice != "auto":
        return choice, f"[numerics] solver = {choice!r}"
    if sc.boundary.needs_rz or sc.loading.gravity > 0:
        why = [f"base = {sc.boundary.base}" if sc.boundary.base != "frictionless" else "",
               f"top = {sc.boundary.top}" if sc.boundary.top != "load" else "",
               f"gravity = {sc.loading.gravity:g} m/s^2" if sc.loading.gravity > 0 else ""]
        return "axisymmetric", "r-z coupled solve: " + ", ".join(w for w in why if w)
    return "radial", "1D radial solve: axisymmetric steady scene with prescribed Couette stress"


def solve_scene(sc, out: Path, dim: int | None = None, U=None, mu_i=None, quiet=False):
    """Solve every loading case of a scene; write profile CSV/PNG; return profiles."""
    from ._dolfinx import MPI
    from .figures import overlay, rz_field
    kind, why = choose_solver(sc, dim)
    rank0 = MPI.COMM_WORLD.rank == 0       # under mpiexec: one writer, collective solves
    quiet = quiet or not rank0
    if MPI.COMM_WORLD.size > 1 and kind not in ("axisymmetric", "meridional", "planar"):
        why += f" (serial on each of {MPI.COMM_WORLD.size} ranks: the problem is too small to split)"
    if not quiet:
        print(f"{sc.name}: {sc.model.name} model, {why}")
    if kind == "radial":
        from .radial import RadialSolver
        solver = RadialSolver(sc)
    elif kind == "annulus":
        from .annulus import AnnulusSolver
        solver = AnnulusSolver(sc)
    elif kind == "planar":
        from .planar import PlanarSolver
        solver = PlanarSolver(sc)
    elif kind == "meridional":
        from .axisymmetric import MeridionalSolver, shear_zone
        solver = MeridionalSolver(sc)
    else:
        from .axisymmetric import AxisymmetricSolver, shear_zone
        solver = AxisymmetricSolver(sc)
    cases = _cases(sc, U, mu_i)
    profiles = []
    for case, value in cases:
        where = out if len(cases) == 1 else out / f"{case}_{value:g}"
        title = f"{sc.name}: {sc.model.name}, {case} = {value:g}"
        if kind in ("axisymmetric", "meridional"):
            if case != "U":
                raise SceneError("[loading] mu_i: the r-z solver imposes wall speeds; give U")
            res = solver.solve(value)
            prof = res["mid"]
            if sc.boundary.base == "split":
                surf = res["surface"]
                zone = shear_zone(surf.r, surf["omega"], value / sc.geometry.split_radius)
                prof.meta["shear_zone"] = surf.meta["shear_zone"] = zone
                if rank0:
                    surf.to_csv(where / "surface_profile.csv")
                    surf.plot(where / "surface_profile.png", title=title + " (surface)")
            if rank0:
                res["rz"].to_csv(where / "rz.csv")
                rz_field(res["rz"], where / "rz_v.png", "v", title)
            solver.write_fields(res["fields"], where / "fields.xdmf")      # collective
        elif kind == "planar":
            if case != "U":
                raise SceneError("[loading] mu_i: the planar solver imposes the wall speed; give U")
            res = solver.solve(value)
            prof = res["mid"]
            if rank0:
                for ang, ray in res["rays"].items():
                    ray.to_csv(where / f"ray_{ang:03.0f}deg.csv")
                res["azimuthal"].to_csv(where / "azimuthal.csv")
                res["azimuthal"].plot(where / "azimuthal.png", fields=("v", "gammadot", "p"),
                                      title=title + " (mid-gap)")
            solver.write_fields(res["fields"], where / "fields.xdmf")      # collective
        else:
            prof = solver.solve(**{case: value})
        prof.meta["title"] = title
        prof.meta["mpi_ranks"] = MPI.COMM_WORLD.size
        if rank0:
            prof.to_csv(where / "profile.csv")
            prof.plot(where / "profile.png")
        profiles.append(prof)
        if not quiet:
            extra = f", shear zone {prof.meta['shear_zone']}" if "shear_zone" in prof.meta else ""
            if "u_sec_max" in prof.meta:
                extra += (f", secondary flow max |(u_r, u_z)| = {prof.meta['u_sec_max']:.3e} m/s, "
                          f"max |p - p_lith| = {prof.meta['dp_max']:.3e} Pa")
            print(f"  {case} = {value:g}: mu_i = {prof.meta.get('mu_i')}, U = {prof.meta['U']:.6g} m/s"
                  f"{extra} -> {where / 'profile.csv'}")
    if len(cases) > 1 and rank0:
        overlay(profiles, out / "profiles.png", labels=[f"{k} = {v:g}" for k, v in cases])
    return profiles


def cmd_solve(args) -> int:
    sc = scenes.load(args.scene)
    if args.model:
        sc, filled = _switch_model(sc, args.model)
        if filled:
            print(f"model {args.model}: parameters {', '.join(filled)} from the seed's Table 7.1 "
                  f"(U = 54 mm/s fit)")
    out = Path(args.out or Path("results") / sc.name / sc.model.name)
    solve_scene(sc, out, dim=args.dim, U=args.U, mu_i=args.mu_i)
    return 0


def cmd_demo(args) -> int:
    """All four models on the bundled scene, with a comparison figure, then the
    FE-versus-DEM validation report on the bundled reference DEM data."""
    from .figures import overlay
    sc = scenes.load(args.scene or scenes.default_path())
    out = Path(args.out)
    rows = []
    by_model = {}
    for name in MODELS:
        msc, _ = _switch_model(sc, name)
        profs = solve_scene(msc, out / name, quiet=False)
        by_model[name] = profs
        rows += [(name, p.meta["U"], p.meta["mu_i"]) for p in profs]
    for i, U in enumerate(sc.loading.U or ()):
        overlay([by_model[m][i] for m in MODELS], out / f"models_U_{U:g}.png", labels=list(MODELS),
                fields=("v", "gammadot", "I"), title=f"{sc.name}: the four models at U = {U:g} m/s")
    from .provenance import atomic_write_text, command, versions
    lines = [f"# rheo demo on scene {sc.name}", "", f"command: `{command()}`", "",
             f"versions: {versions()}", "", "| model | U (m/s) | mu_i |", "|---|---|---|"]
    lines += [f"| {m} | {u:.6g} | {'' if mu is None else f'{mu:.6f}'} |" for m, u, mu in rows]
    atomic_write_text(out / "summary.md", "\n".join(lines) + "\n")
    print(f"demo written to {out}/ (summary.md, per-model profiles, models_U_*.png)")
    if args.no_validate:
        return 0
    # FE versus DEM on the bundled reference data (fits and FE solves; not the DEM runs)
    from validation.cli import bundled_profiles, bundled_transfer_cell, cli_validate
    profiles = bundled_profiles()
    if not profiles:
        print("no bundled reference DEM profiles found; skipping the validation report")
        return 0
    print(f"validation: fitting the models to {len(profiles)} bundled coarse-grained DEM profiles")
    cell = bundled_transfer_cell()
    predict = ["--predict", str(cell)] if cell is not None else []
    return cli_validate([*map(str, profiles), *predict, "--out", str(out / "validate")])


def cmd_compare(args) -> int:
    """Two profiles of one field on one axis, and their differences printed."""
    from .figures import compare_figure
    from .profile import Profile, ProfileError, compare
    profiles = []
    for path in (args.first, args.second):
        if not Path(path).is_file():
            raise ProfileError(f"{path}: no such file")
        prof = Profile.read_csv(path)
        if args.field not in prof.fields:
            raise ProfileError(f"--field {args.field}: {path} has no such field; it has: "
                               f"{', '.join(f for f in prof.fields if not f.endswith('_se'))}")
        profiles.append(prof)
    err = compare(*profiles, args.field)
    unit = profiles[0].units[args.field]
    text = (f"{args.field}: relative L2 {err['rel_l2']:.4g}, max |diff| {err['max_abs']:.4g} {unit}, "
            f"log10 rms {err['log10_rms']:.4g} ({err['n_positive']} of {err['n']} points positive)")
    labels = [p.meta.get("title") or str(Path(Path(path).parent.name) / Path(path).name)
              for p, path in zip(profiles, (args.first, args.second))]
    out = Path(args.out or Path("results") / f"compare_{args.field}.png")
    short = (f"{args.field}: rel. L2 {err['rel_l2']:.3g}, max |diff| {err['max_abs']:.3g} {unit}, "
             f"log10 rms {err['log10_rms']:.3g}")
    compare_figure(profiles, labels, args.field, out, title=f"{labels[0]} vs {labels[1]}\n{short}")
    print(f"{text}\nfigure: {out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="rheo", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)

    s = sub.add_parser("solve", help="solve a scene (the solver the scene needs: 1D radial, 2D annulus, "
                       "r-z swirl, full r-z or planar)",
                       description="Solve a scene; writes profile.csv and profile.png per case.")
    s.add_argument("scene", help="scene TOML file")
    s.add_argument("--model", choices=MODELS, help="override the scene's model "
                   "(missing parameters from the seed's Table 7.1)")
    s.add_argument("--out", help="output directory (default results/<scene>/<model>)")
    s.add_argument("--dim", type=int, choices=(1, 2), default=None,
                   help="force 1: radial or 2: gmsh annulus (default: what the scene needs)")
    g = s.add_mutually_exclusive_group()
    g.add_argument("--U", type=float, nargs="+", help="inner-wall speed(s), m/s (override)")
    g.add_argument("--mu-i", type=float, dest="mu_i", help="stress ratio at the inner wall (override)")
    s.set_defaults(func=cmd_solve)

    d = sub.add_parser("demo", help="run the main job on the bundled default scene",
                       description="Solve all four models on the bundled seed Couette cell.")
    d.add_argument("--scene", help="scene TOML (default: bundled couette_seed)")
    d.add_argument("--out", default="results/demo", help="output directory")
    d.add_argument("--no-validate", action="store_true", dest="no_validate",
                   help="skip the FE-versus-DEM report on the bundled reference data")
    d.set_defaults(func=cmd_demo)

    c = sub.add_parser("compare", help="one field of two profiles (e.g. FE and coarse-grained DEM) "
                       "on one axis, with their differences",
                       description="Draw one field of two profile CSVs on one axis (the error band "
                                   "from a <field>_se column) and print the relative L2 error, max "
                                   "abs difference and log10 rms, the second interpolated onto the "
                                   "first's grid.")
    c.add_argument("first", metavar="FE.csv", help="profile CSV, e.g. profile.csv of rheo solve")
    c.add_argument("second", metavar="CG.csv", help="profile CSV, e.g. cg_profile.csv of rheo cg "
                   "(the reference of the relative error)")
    c.add_argument("--field", default="v", help="field to compare (default v)")
    c.add_argument("--out", metavar="FIG.png", help="figure (default results/compare_<field>.png)")
    c.set_defaults(func=cmd_compare)

    # sub-tools with their own parsers: everything after the word is theirs
    for name, text in (("dem", "DEM (LIGGGHTS) runs of a scene: rheo dem run SCENE.toml ..."),
                       ("cg", "coarse-grain DEM dumps into profiles: rheo cg RUN_DIR|DUMP_GLOB ..."),
                       ("validate", "fit the models to coarse-grained DEM and report FE vs DEM: "
                                    "rheo validate CG_PROFILE ...")):
        t = sub.add_parser(name, help=text, add_help=False)
        t.add_argument("rest", nargs=argparse.REMAINDER)
        t.set_defaults(func=_delegate(name))
    return ap


def _delegate(name):
    def run(args):
        if name == "dem":
            from dem.cli import cli_dem
            return cli_dem(args.rest)
        if name == "validate":
            from validation.cli import cli_validate
            return cli_validate(args.rest)
        from dem.cg.cli import cli_cg
        return cli_cg(args.rest)
    return run


def main(argv=None) -> int:
    from .provenance import set_command
    argv = sys.argv[1:] if argv is None else list(argv)
    set_command(["rheo", *argv])
    if argv and argv[0] in ("dem", "cg", "validate"):
        # straight to their own parsers: argparse's REMAINDER would drop a
        # leading option such as --help
        args = argparse.Namespace(command=argv[0], rest=argv[1:], func=_delegate(argv[0]))
    else:
        args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (SceneError, ValueError) as err:
        print(f"rheo {args.command}: error: {err}", file=sys.stderr)
        return 2
