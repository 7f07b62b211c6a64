"""Collect the committed subset of a finished reference run.

    .venv/bin/python validation/dem_reference/reference/collect.py NAME [RUNS_DIR] [--into DIR]

Copies, from runs/reference/NAME/ into validation/dem_reference/reference/NAME/:
the scene, the generated inputs, the manifest, the thermo history
(torque and lid force), the LIGGGHTS log (gzipped), KEEP evenly spaced
gzipped snapshots with their contact dumps, and the coarse-grained radial
profile over the steady window (after the torque plateau) with its figure,
and the same fields per batch of consecutive snapshots (``cg_batches.csv``,
grid columns batch and r), from which validation bootstraps over snapshots.

    .venv/bin/python validation/dem_reference/reference/collect.py NAME --profile-only

recomputes only the two profiles (the run directory must still exist);
``--committed`` recomputes them from the committed snapshots alone (4 per
run, 2 for the second data set: noisier in the creep tail).

The base and lid contacts, which the dumps do not hold, are rebuilt from the
overlaps (:mod:`dem.planes`, the lid force from the history at each step),
so that sigma_zz over the full bed is right.
"""
from __future__ import annotations

import gzip
import json
import shutil
import sys
from pathlib import Path

import numpy as np

from dem.cg import Radial, coarse_grain, with_bias_free
from dem.cg.cli import load_snapshots
from dem.config import parse_dem
from dem.planes import lid_force_at, with_base_and_lid
from dem.run import read_history
from rheo.core import scene as scenes
from rheo.core.profile import Profile

HERE = Path(__file__).parent
MIN_STEADY = 0.1          # s of shear before averaging starts, at the earliest
KEEP = 4                 # snapshots (with contacts) committed per reference run; 2 for the second data set


def relative_paths(obj, root: Path, base: Path):
    """``obj`` (a manifest) with every path under ``root`` (the repository)
    written relative to ``base`` (the committed data folder); system paths
    (/usr/bin/mpirun) stay."""
    import os
    if isinstance(obj, dict):
        return {k: relative_paths(v, root, base) for k, v in obj.items()}
    if isinstance(obj, list):
        return [relative_paths(v, root, base) for v in obj]
    if isinstance(obj, str) and str(root) in obj:
        return " ".join(os.path.relpath(t, base) if t.startswith(str(root)) else t
                        for t in obj.split(" "))
    return obj


def step_of(path: Path) -> int:
    return int(path.name.split(".")[1])


def main(argv):
    committed = "--committed" in argv
    profile_only = "--profile-only" in argv or committed
    into = HERE
    if "--into" in argv:                       # another study's folder (e.g. ../transfer)
        k = argv.index("--into")
        into = Path(argv[k + 1])
        argv = argv[:k] + argv[k + 2:]
    argv = [a for a in argv if a not in ("--profile-only", "--committed")]
    name = argv[0]
    runs = Path(argv[1]) if len(argv) > 1 else HERE.parents[2] / "runs" / "reference"
    run, dest = runs / name, into / name
    if committed:
        run = dest
    man = json.loads((run / "manifest.json").read_text())
    if man.get("state") != "finished":
        raise SystemExit(f"{run}: state {man.get('state')!r}, not finished; resume it with run_all.sh")
    dest.mkdir(parents=True, exist_ok=True)
    for f in () if profile_only else ("scene.toml", "manifest.json", "history.csv", "plate.stl", *[p.name for p in run.glob("in*.dem")]):
        shutil.copy2(run / f, dest / f)
    if not profile_only:
        with open(run / "log.liggghts", "rb") as src, gzip.open(dest / "log.liggghts.gz", "wb") as out:
            shutil.copyfileobj(src, out)
    snaps = sorted((run / "snap").glob("snap.*.dump.gz"), key=step_of)
    conts = {step_of(p): p for p in (run / "contacts").glob("contacts.*.dump.gz")}
    from dem.run import steady_state
    st = steady_state(run)                    # recomputed: the torque plateau
    if st.get("t_steady") is None:
        raise SystemExit(f"{run}: no torque plateau found; run longer")
    # the torque settles within a few hundredths of a second, the creep tail near
    # the outer wall more slowly: average from MIN_STEADY at the earliest
    t0 = max(st["t_steady"], MIN_STEADY)
    man["steady_state"] = st
    man["steady_state_note"] = "recomputed by collect.py (dem.steady ignores a short tail block)"
    man = relative_paths(man, HERE.parents[2].resolve(), dest.resolve())
    man["collected_from"] = "the run directory named in 'driver' (paths relative to this folder)"
    if not profile_only or committed:
        (dest / "manifest.json").write_text(json.dumps(man, indent=1))
    dt = man["config"]["dt"]
    start = man["schedule"]["shear_start_step"]
    steady = [p for p in snaps if (step_of(p) - start) * dt >= t0 and step_of(p) in conts]
    keep = 2 if name.startswith("second") else KEEP
    n_batches = min(10, len(steady))
    pick = steady[:: max(1, len(steady) // keep)][:keep]
    for sub in ("snap", "contacts"):
        (dest / sub).mkdir(exist_ok=True)
        for old in () if profile_only else (dest / sub).glob("*.dump.gz"):   # a previous pick
            old.unlink()
    for p in () if profile_only else pick:
        shutil.copy2(p, dest / "snap" / p.name)
        shutil.copy2(conts[step_of(p)], dest / "contacts" / conts[step_of(p)].name)
    sc = scenes.load(run / "scene.toml")
    data = load_snapshots([str(p) for p in steady], [str(conts[step_of(p)]) for p in steady])
    hist = read_history(run)
    kn = parse_dem(sc).kn
    data = [with_base_and_lid(s, kn, lid_force_at(hist, s.timestep)) for s in data]
    geo, d = sc.geometry, sc.material.d
    U = sc.loading.U[0] if sc.loading.U else None
    context = {"run": name, "steady_from_s": t0, "torque_plateau_from_s": st["t_steady"],
               "snapshots": len(steady), "U": U, "base_lid_contacts": "rebuilt (dem.planes)",
               "r_in": geo.r_in, "r_out": geo.r_out, "p_load": sc.loading.p, "scene": sc.name}
    batches = []
    prof = coarse_grain(data, Radial.between(geo.r_in, geo.r_out, 40), w=d, d=d,
                        rho_s=sc.material.rho_s, n_batches=n_batches, meta=context, batches_out=batches)
    # bias-free columns (<name>_w0): the kernel width extrapolated to zero
    prof = with_bias_free(prof, data, Radial.between(geo.r_in, geo.r_out, 40), d,
                          rho_s=sc.material.rho_s, n_batches=n_batches)
    prof.to_csv(dest / "cg_profile.csv")
    r = prof.r
    flat = {k: np.concatenate([b[k] for b in batches]) for k in batches[0]}
    Profile({"batch": np.repeat(np.arange(len(batches)), r.size), "r": np.tile(r, len(batches))},
            flat, units={k: prof.units[k] for k in flat},
            meta={**context, "what": "fields per batch of consecutive steady snapshots",
                  "n_batches": len(batches)}).to_csv(dest / "cg_batches.csv")
    prof.plot(dest / "cg_profile.png", fields=["phi", "v", "gammadot", "T", "p", "tau", "mu", "g"])
    print(f"{dest}: {len(pick)} snapshots kept, profile over {len(steady)} steady snapshots")


if __name__ == "__main__":
    main(sys.argv[1:])
