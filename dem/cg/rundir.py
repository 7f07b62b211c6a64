"""What ``rheo cg`` coarse-grains, and the context it leaves for ``rheo validate``.

The input is a run directory of ``rheo dem run`` (``docs/dem.md``: manifest.json,
scene.toml, history.csv, snap/snap.STEP.dump.gz, contacts/contacts.STEP.dump.gz)
or dump files, optionally with the scene of the run.  Of a run directory only
the gzipped dumps are read: the driver compresses a dump once it is complete,
so a plain ``.dump`` in a running directory may be half written.

The base and lid contacts of a run, absent from its dumps, are rebuilt from
the overlaps (:func:`with_base_and_lid`).  Beside the profile,
:func:`write_context` copies the scene and the torque history, and
:func:`context` gives the metadata ``rheo validate`` reads (wall speed, wall
radii, lid pressure, the run) plus the wall torque over the averaged window
with its standard error.
"""
from __future__ import annotations

import json
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dem import run as runmod


@dataclass
class Source:
    """Dumps to coarse-grain and what is known about the run behind them."""
    dumps: list | str                    # particle dump files (or a glob)
    contacts: list | str | None = None   # contact dump files (or a glob)
    scene_path: Path | None = None
    run_dir: Path | None = None
    manifest: dict | None = None
    dt: float | None = None              # time step (s)
    shear_start: int | None = None       # step of the start of shear (t_shear = 0)
    notes: list = field(default_factory=list)
    scene: object = field(init=False, default=None)      # rheo.core.scene.Scene

    def __post_init__(self):
        if self.scene_path is not None:
            from rheo.core import scene as scenes
            self.scene = scenes.load(self.scene_path)

    @property
    def U(self) -> float | None:
        """Inner-wall speed (m/s): the run's (a scene may list several), else the scene's only one."""
        if self.manifest is not None:
            return self.manifest["scene"]["U"]
        U = self.scene.loading.U if self.scene is not None else None
        return U[0] if U and len(U) == 1 else None

    def t_shear(self, step: int) -> float:
        """Shear time (s) of a timestep."""
        return (step - self.shear_start) * self.dt


def no_snapshot_after(t_min: float, times) -> ValueError:
    return ValueError(f"--t-min {t_min:g}: no snapshot at or after {t_min:g} s of shear; allowed: "
                      f"up to {max(times):g} s (the snapshots span {min(times):g} .. {max(times):g} s)")


def from_run_dir(path, t_min: float | None = None) -> Source:
    """The complete snapshots (with their contact dumps) of a run directory,
    from ``t_min`` seconds of shear on (chosen by the step in the file name, so
    the others are never read)."""
    path = Path(path)
    try:
        man = json.loads((path / "manifest.json").read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no manifest.json, so not a run directory of `rheo dem run`; "
                                "give one, or a quoted glob of dump files") from None
    except json.JSONDecodeError as err:
        raise ValueError(f"{path / 'manifest.json'}: not JSON ({err})") from None
    if man.get("format") != runmod.FORMAT:
        raise ValueError(f"{path / 'manifest.json'}: format {man.get('format')!r}, allowed: {runmod.FORMAT!r}")
    src = Source([], None, path / "scene.toml", path, man, float(man["config"]["dt"]),
                 int(man["schedule"]["shear_start_step"]))
    snaps = sorted((path / "snap").glob("snap.*.dump.gz"), key=runmod.dump_step)
    conts = {runmod.dump_step(p): p for p in (path / "contacts").glob("contacts.*.dump.gz")}
    if not snaps:
        raise FileNotFoundError(f"{path / 'snap'}: no complete snapshot (snap.STEP.dump.gz) yet; "
                                f"run state {man.get('state')!r}")
    if man.get("state") != "finished":
        src.notes.append(f"run state {man.get('state')!r}: coarse-graining the complete snapshots so far")
    if conts:               # stresses need the contacts of the same step
        without = [p for p in snaps if runmod.dump_step(p) not in conts]
        snaps = [p for p in snaps if runmod.dump_step(p) in conts]
        if without:
            src.notes.append(f"{len(without)} snapshot(s) without a contact dump skipped")
        if not snaps:
            raise FileNotFoundError(f"{path}: no snapshot has a contact dump of the same step")
    if t_min is not None:
        times = [src.t_shear(runmod.dump_step(p)) for p in snaps]
        if max(times) < t_min:
            raise no_snapshot_after(t_min, times)
        snaps = [p for p, t in zip(snaps, times) if t >= t_min]
    src.dumps = [str(p) for p in snaps]
    src.contacts = [str(conts[runmod.dump_step(p)]) for p in snaps] if conts else None
    return src


def with_base_and_lid(src: Source, snaps) -> list:
    """The snapshots with their base and lid contacts, which the dumps lack,
    rebuilt from the overlaps (:mod:`dem.planes`, the lid force from the history
    at each step), as the reference collector does: sigma_zz over the full bed
    needs them."""
    from dem import planes
    from dem.config import parse_dem
    kn = parse_dem(src.scene, speed=src.manifest["scene"].get("speed_index")).kn
    hist = runmod.read_history(src.run_dir)
    return [planes.with_base_and_lid(s, kn, planes.lid_force_at(hist, s.timestep)) for s in snaps]


def torque_window(history, t0: float, t1: float, n_batches: int) -> dict:
    """Wall torques, lid force and height averaged over ``t0 <= t_shear <= t1``
    (s), with the batch-means standard error of the inner-wall torque."""
    from .average import split_batches
    h = runmod.read_history(history)
    sel = (h["t_shear"] >= t0) & (h["t_shear"] <= t1)
    if not sel.any():
        return {}
    tq = h["torque_in"][sel]
    means = [b.mean() for b in split_batches(tq, n_batches)]
    se = float(np.std(means, ddof=1) / np.sqrt(len(means))) if len(means) > 1 else float("nan")
    return {"torque_in_mean": float(tq.mean()), "torque_in_se": se,
            "torque_out_mean": float(h["torque_out"][sel].mean()),
            "plate_force_mean": float(h["plate_force"][sel].mean()),
            "plate_z_mean": float(h["plate_z"][sel].mean()), "torque_rows": int(sel.sum()),
            "torque_window_s": [float(t0), float(t1)]}


def context(src: Source, out, walls, steps, n_batches: int) -> dict:
    """Profile metadata for ``rheo validate``: U, r_in, r_out (the mirror walls),
    lid pressure, the run (path relative to the output directory ``out``),
    shear times of the snapshots and the wall torque over them."""
    meta = {}
    if walls is not None:
        meta["r_in"], meta["r_out"] = walls
    sc = src.scene
    if sc is not None:
        meta.update(scene=sc.name, p_load=sc.loading.p)
        if src.U is not None:
            meta["U"] = src.U
        elif sc.loading.U:
            src.notes.append(f"the scene lists the speeds U = {sc.loading.U}: give rheo validate --U")
    if src.dt is not None and src.shear_start is not None:
        meta["t_shear_s"] = [src.t_shear(min(steps)), src.t_shear(max(steps))]
    if src.run_dir is not None:
        if src.contacts:
            meta["base_lid_contacts"] = "rebuilt (dem.planes)"
        meta["run"] = src.run_dir.resolve().name
        meta["run_dir"] = runmod.relative(src.run_dir, out)
        st = src.manifest.get("steady_state") or {}
        meta["torque_plateau_from_s"] = st.get("t_steady")
        if (src.run_dir / "history.csv").exists():
            meta.update(torque_window(src.run_dir / "history.csv", *meta["t_shear_s"], n_batches))
    return meta


def write_context(src: Source, out) -> None:
    """Copy the scene (``rheo validate`` reads it when the metadata lack a value)
    and the thermo history (wall torque, lid force) next to the profile."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if src.scene_path is not None:
        shutil.copyfile(src.scene_path, out / "scene.toml")
    if src.run_dir is not None and (src.run_dir / "history.csv").exists():
        shutil.copyfile(src.run_dir / "history.csv", out / "history.csv")
