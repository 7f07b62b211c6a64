"""``rheo validate CG_PROFILES... [--models ...] [--out DIR]``: fit the
continuum models to coarse-grained DEM profiles and write the FE-versus-DEM
report (see :mod:`validation.report`)."""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .data import DataError
from .fitting import FitError
from .validate import MODELS

#: the reference DEM data committed with the toolkit (one directory per wall speed)
BUNDLED = Path(__file__).parent / "dem_reference" / "reference"


def bundled_transfer_cell():
    """The committed transfer-test cell (kept out of every fit), or None."""
    cell = BUNDLED.parent / "transfer" / "transfer_U080"
    return cell if (cell / "cg_profile.csv").exists() else None


def bundled_profiles() -> list:
    """Committed reference profiles (reference_U*/cg_profile.csv), slowest speed first."""
    found = sorted(BUNDLED.glob("reference_U*/cg_profile.csv"))
    return sorted(found, key=lambda p: int(p.parent.name.split("_U")[1]))


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="rheo validate",
        description="Fit local mu(I), Bocquet, gradient-expansion and cooperative models to "
                    "coarse-grained DEM profiles (one per wall speed) and report FE vs DEM.")
    p.add_argument("profiles", nargs="+", metavar="CG_PROFILE",
                   help="cg_profile.csv files (or directories holding one); wall speed and radii "
                        "from the profile metadata or a scene.toml beside it")
    p.add_argument("--models", nargs="+", choices=MODELS, default=list(MODELS))
    p.add_argument("--out", default="results/validate", help="output directory")
    p.add_argument("--region", default="auto",
                   help="fitted region: 'auto' (where r^2 tau is constant) or 'a:b' in grain "
                        "diameters from the inner wall")
    p.add_argument("--objective", choices=("linear", "log"), default="linear",
                   help="residual scale of the profile fits (default linear, as the seed)")
    p.add_argument("--bootstrap", type=int, default=50, metavar="N",
                   help="bootstrap replicates over batches of DEM snapshots (0: none)")
    p.add_argument("--mu-s", type=float, default=None, dest="mu_s",
                   help="yield stress ratio (default: from the divergence of xi in the data)")
    p.add_argument("--fluidity-bc", choices=("zero", "zero_flux"), default="zero", dest="fluidity_bc",
                   help="fluidity at the walls (default zero, the seed's)")
    p.add_argument("--no-joint", action="store_true", help="skip the joint fit across speeds")
    p.add_argument("--stress", choices=("rt", "J2"), default="rt",
                   help="shear stress of the fits: |sigma_rt| (default; the torque balance the 1D "
                        "models solve) or sqrt(J2) (docs/validation.md)")
    p.add_argument("--predict", metavar="CG_DIR", default=None,
                   help="a collected DEM data set kept out of the fits (cg_profile.csv, "
                        "history.csv, scene.toml): predict it with every fit, from its measured "
                        "torque and with its wall speed imposed (writes transfer.md/csv/png)")
    p.add_argument("--fields", choices=("w", "w0", "auto"), default="w",
                   help="fields the fits take: at the kernel width w = d (default), bias-free "
                        "(w -> 0), or bias-free when present; the velocity scores use the "
                        "bias-free v whenever the profiles have it (docs/validation.md)")
    p.add_argument("--mu-i", choices=("measured", "fit"), default="measured", dest="mu_i",
                   help="nonlocal fits: hold mu_i at each data set's momentum balance (default) "
                        "or fit it")
    p.add_argument("--previous", metavar="PARAMS.csv", default=None,
                   help="an earlier report's params.csv, shown beside the new values")
    p.add_argument("--U", type=float, nargs="+", default=None,
                   help="wall speed of each profile (m/s), overriding their metadata")
    return p


def cli_validate(argv=None) -> int:
    args = _parser().parse_args(argv)
    from . import data as vdata, report
    from .validate import validate
    if args.U is not None and len(args.U) != len(args.profiles):
        print(f"rheo validate: error: --U has {len(args.U)} values for {len(args.profiles)} profiles",
              file=sys.stderr)
        return 2
    if args.bootstrap < 0:
        print(f"rheo validate: error: --bootstrap {args.bootstrap}: allowed >= 0", file=sys.stderr)
        return 2
    if args.mu_s is not None and not (0.0 < args.mu_s < 1.5):          # NaN fails too
        print(f"rheo validate: error: --mu-s {args.mu_s}: allowed 0 < mu_s < 1.5", file=sys.stderr)
        return 2
    if args.U is not None and not all(0.0 < u < 100.0 for u in args.U):
        print(f"rheo validate: error: --U {args.U}: allowed 0 < U < 100 m/s", file=sys.stderr)
        return 2
    from rheo.core.provenance import check_out_dir
    try:
        check_out_dir(args.out)
    except ValueError as err:
        print(f"rheo validate: error: {err}", file=sys.stderr)
        return 2
    if args.previous is not None and not Path(args.previous).is_file():
        print(f"rheo validate: error: --previous {args.previous}: no such file", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    try:
        datasets = [vdata.load(p, U=None if args.U is None else args.U[i], stress=args.stress,
                               fields=args.fields) for i, p in enumerate(args.profiles)]
        names = [d.name for d in datasets]
        if len(set(names)) != len(names):
            raise DataError(f"data set names repeat ({', '.join(names)}); give distinct profiles")
        cell = None
        if args.predict is not None:                 # checked before any fit runs
            from . import transfer
            cell = transfer.cell_from(args.predict, stress=args.stress, fields=args.fields)
            if cell.data.name in names:
                raise DataError(f"--predict {args.predict}: {cell.data.name} is also fitted; "
                                "a transfer test needs a data set kept out of the fits")
        val = validate(datasets, args.models, region=args.region, objective=args.objective,
                       n_boot=args.bootstrap, joint=not args.no_joint, mu_s=args.mu_s,
                       fluidity_bc=args.fluidity_bc, mu_i=args.mu_i,
                       log=lambda s: print(s, flush=True))
        out = report.write(val, args.out, previous=args.previous)
        if cell is not None:
            preds = transfer.predict_all(val, cell, log=lambda s: print(s, flush=True))
            transfer.write(preds, cell, out)
            print(f"transfer test written to {out}/transfer.md")
    except (DataError, FitError, ValueError) as err:
        print(f"rheo validate: error: {err}", file=sys.stderr)
        return 2
    print(f"report written to {out}/report.md ({time.perf_counter() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(cli_validate())
