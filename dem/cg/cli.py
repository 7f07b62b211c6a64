"""``rheo cg DUMP_GLOB ...``: coarse-grain LIGGGHTS dumps into profile.csv/png.

:func:`cli_cg` takes the arguments after ``cg`` and returns an exit code (0
done, 2 bad usage or data); :func:`add_parser` registers the subcommand on
the ``rheo`` parser (its handler is ``args.func(args)``).
"""
from __future__ import annotations

import argparse
import glob
import re
import sys
from pathlib import Path

import numpy as np

DESCRIPTION = ("Coarse-grain LIGGGHTS 'dump custom' snapshots (and 'dump local' contacts of "
               "compute pair/gran/local pos id force) into continuum profiles: profile.csv "
               "(SI units, <name>_se standard errors) and profile.png.")
WALL_TYPE = 2        # glued wall grains (dem.cell.WALL)


def _add_arguments(p):
    p.add_argument("dumps", metavar="DUMP_GLOB", help="particle dump files (quote the glob)")
    p.add_argument("--contacts", metavar="GLOB", help="pair contact dumps, matched by timestep")
    p.add_argument("--wall-contacts", metavar="GLOB", dest="wall_contacts",
                   help="wall contact dumps (same 12 columns, x2 = contact point)")
    p.add_argument("--w", type=float, default=1.0, help="kernel width in grain diameters (default 1)")
    p.add_argument("--cutoff", type=float, default=3.0, help="cutoff in kernel widths (default 3)")
    p.add_argument("--grid", choices=("radial", "rz", "xyz"), default="radial")
    p.add_argument("--walls", type=float, nargs=2, metavar=("R_IN", "R_OUT"),
                   help="mirror walls (m); default: inner faces of the glued wall grains "
                        f"(type {WALL_TYPE}), else none")
    p.add_argument("--bins", type=int, default=40, help="bins in r (or x, y) (default 40)")
    p.add_argument("--nz", type=int, default=10, help="bins in z for rz/xyz grids (default 10)")
    p.add_argument("--z-range", type=float, nargs=2, dest="z_range", metavar=("Z0", "Z1"),
                   help="slab averaged over (m); default: the whole bed")
    p.add_argument("--mode", choices=("point", "cell"), default="point",
                   help="values at bin centres or exact bin averages (1D grids)")
    p.add_argument("--fluctuation", choices=("particle", "probe"), default="particle",
                   help="velocity fluctuations about the mean at the grain (default) or at the "
                        "probe point (seed eq. 7.30)")
    p.add_argument("--contact-method", choices=("line", "point", "both"), default="line",
                   dest="contact_method", help="contact stress: line integral 7.32, 7.33, or both")
    p.add_argument("--batches", type=int, default=10, help="batches for standard errors")
    p.add_argument("--types", type=int, nargs="+", help="grain types to count (default: all)")
    p.add_argument("--no-w-scan", action="store_true", dest="no_w_scan",
                   help="skip the w = 0.5, 1, 1.5 d scan (radial grid)")
    p.add_argument("--out", default="results/cg", metavar="DIR", help="output directory")
    return p


def build_parser():
    return _add_arguments(argparse.ArgumentParser(prog="rheo cg", description=DESCRIPTION))


def add_parser(subparsers):
    """Register ``cg`` on an ``argparse`` subparsers object (handler: ``args.func``)."""
    p = subparsers.add_parser("cg", help="coarse-grain DEM dumps into profiles",
                              description=DESCRIPTION)
    _add_arguments(p)
    p.set_defaults(func=run)
    return p


def _files(pattern, what):
    """Files of a glob pattern, or an explicit list of paths, in numeric order."""
    files = [str(f) for f in pattern] if isinstance(pattern, (list, tuple)) else glob.glob(pattern)
    if not files:
        raise FileNotFoundError(f"no {what} files match {pattern!r}")
    key = lambda f: [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", f)]  # noqa: E731
    return sorted(files, key=key)


def _read(pattern, kind):
    from dem import readers
    out = {}
    for f in _files(pattern, kind):
        snaps = readers.read_contacts(f) if kind != "particle" else readers.read_dump(f)
        for s in snaps:
            out.setdefault(s["timestep"], []).append(s)
    return out


def _merge(tables):
    if len(tables) == 1:
        return tables[0]
    keys = [k for k in tables[0] if isinstance(tables[0][k], np.ndarray) and tables[0][k].ndim == 1
            and k != "box"]
    return {k: np.concatenate([t[k] for t in tables]) for k in keys}


def load_snapshots(dumps, contacts=None, wall_contacts=None):
    """Snapshots (:class:`dem.cg.data.Snapshot`) from dump globs (or lists of
    paths), matched by timestep."""
    from .data import snapshot
    parts = _read(dumps, "particle")
    cont = _read(contacts, "contact") if contacts else {}
    wall = _read(wall_contacts, "wall contact") if wall_contacts else {}
    if contacts:
        missing = sorted(set(parts) - set(cont))
        if missing:
            raise FileNotFoundError(f"no contact dump for timestep(s) {missing[:5]}")
    out = []
    for ts in sorted(parts):
        s = snapshot(_merge(parts[ts]), contacts=_merge(cont[ts]) if ts in cont else None,
                     wall_contacts=_merge(wall[ts]) if ts in wall else None)
        s.timestep = ts
        out.append(s)
    return out


def wall_faces(snap, wall_type=WALL_TYPE):
    """Inner faces (m) of the glued wall grains: (R_in, R_out), or None."""
    if snap.types is None or not np.any(snap.types == wall_type):
        return None
    X = snap.x[snap.types == wall_type]
    r = np.hypot(X[:, 0], X[:, 1])
    R = snap.radius[snap.types == wall_type]
    cut = 0.5 * (r.min() + r.max())
    inner, outer = r < cut, r >= cut
    if not inner.any() or not outer.any():
        return None
    return float(np.mean(r[inner] + R[inner])), float(np.mean(r[outer] - R[outer]))


def run(args) -> int:
    """Handler of ``rheo cg`` (parsed arguments)."""
    from dem.readers import DumpError
    from .data import CGInputError
    try:
        return _run(args)
    except (CGInputError, DumpError, FileNotFoundError, ValueError) as err:
        print(f"rheo cg: error: {err}", file=sys.stderr)
        return 2


def _run(args) -> int:
    from . import average, coords as C, diagnostics
    snaps = load_snapshots(args.dumps, args.contacts, args.wall_contacts)
    first = snaps[0]
    include = None
    if args.types:
        types = np.asarray(args.types)
        if first.types is None:
            raise ValueError("--types needs a 'type' column in the dumps")
        include = lambda s: np.isin(s.types, types)  # noqa: E731
    walls = tuple(args.walls) if args.walls else wall_faces(first)
    r = np.hypot(first.x[:, 0], first.x[:, 1])
    if walls is None:
        lo, hi = float(r.min()), float(r.max())
        print(f"no walls given or found: bins span r = {lo:.6g} .. {hi:.6g} m, no mirrors")
        wl = (None, None)
    else:
        lo, hi = walls
        wl = walls
        print(f"mirror walls at r = {lo:.6g} and {hi:.6g} m")
    d = float(np.mean(2 * first.radius if include is None else 2 * first.radius[include(first)]))
    w = args.w * d
    if args.grid == "radial":
        co = C.Radial(np.linspace(lo, hi, args.bins + 1), walls=wl, z_range=args.z_range, mode=args.mode)
    elif args.grid == "rz":
        z = first.x[:, 2]
        z0, z1 = args.z_range or (float((z - first.radius).min()), float((z + first.radius).max()))
        co = C.RZ((np.linspace(lo, hi, args.bins + 1), np.linspace(z0, z1, args.nz + 1)),
                  walls=(wl, (z0, z1)))
    else:
        z = first.x[:, 2]
        z0, z1 = args.z_range or (float((z - first.radius).min()), float((z + first.radius).max()))
        ext = hi
        co = C.XYZ((np.linspace(-ext, ext, args.bins + 1), np.linspace(-ext, ext, args.bins + 1),
                    np.linspace(z0, z1, args.nz + 1)), walls=((None, None), (None, None), (z0, z1)),
                   mode="point")
    kw = dict(cutoff=args.cutoff, fluctuation=args.fluctuation, contact_method=args.contact_method,
              n_batches=args.batches, include=include)
    if first.contacts is None and args.contact_method != "point":
        kw["contact_method"] = "none"
        print("no contact dumps: stresses are kinetic only (pass --contacts)")
    prof = average.coarse_grain(snaps, co, w, meta={"dumps": args.dumps, "contacts": args.contacts,
                                                     "w_over_d": args.w}, **kw)
    out = Path(args.out)
    prof.to_csv(out / "profile.csv")
    if args.grid == "radial":
        keep = [f for f in ("phi", "v", "omega", "gammadot", "p", "tau", "mu", "I", "T", "g", "F")
                if f in prof.fields]
        prof.plot(out / "profile.png", fields=keep, title=f"coarse-grained DEM, w = {args.w:g} d")
    else:
        _plot_map(prof, out / "profile.png", co)
    diag = prof.meta.get("diagnostics", {})
    print(f"{len(snaps)} snapshot(s), {prof.meta['grains_per_snapshot']:.0f} grains, "
          f"{prof.meta['contacts_per_snapshot']:.0f} contacts per snapshot -> {out / 'profile.csv'}")
    for k, v in diag.items():
        print(f"  {k}: {v:.6g}" if isinstance(v, float) else f"  {k}: {v}")
    if args.grid == "radial" and not args.no_w_scan:
        _, table = diagnostics.w_scan(snaps, co, d, **kw)
        lines = ["field,max_rel_change_bulk"] + [f"{k},{v:.6g}" for k, v in table.items()]
        from rheo.provenance import atomic_write_text
        atomic_write_text(out / "w_scan.csv", "\n".join(lines) + "\n")
        print("  w-scan (w = 0.5, 1, 1.5 d; max relative change in the bulk): "
              + ", ".join(f"{k} {v:.3g}" for k, v in table.items()))
    return 0


def _plot_map(prof, path, co):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = [f for f in ("phi", "v", "p", "tau", "T", "mu") if f in prof.fields]
    x_name, y_name = list(prof.coords)[:2]
    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5))
    for ax, name in zip(axes.flat, names):
        val = prof[name]
        X, Y = prof.coords[x_name], prof.coords[y_name]
        if val.ndim == 3:            # x-y-z: middle z slice
            k = val.shape[2] // 2
            val, X, Y = val[:, :, k], X[:, :, k], Y[:, :, k]
        im = ax.pcolormesh(X * 1e3, Y * 1e3, val, shading="nearest")
        fig.colorbar(im, ax=ax, label=f"{name} [{prof.units[name]}]")
        ax.set_xlabel(f"{x_name} [mm]")
        ax.set_ylabel(f"{y_name} [mm]")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)


def cli_cg(argv=None) -> int:
    """Entry point of ``rheo cg``; ``argv`` excludes the words ``rheo cg``."""
    from rheo.provenance import set_command
    argv = list(sys.argv[1:] if argv is None else argv)
    set_command(["rheo", "cg", *argv])
    return run(build_parser().parse_args(argv))


if __name__ == "__main__":
    sys.exit(cli_cg())
