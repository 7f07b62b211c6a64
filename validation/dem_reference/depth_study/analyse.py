"""Depth study (seed Fig. 7.4): does the stress follow the torque balance?

    .venv/bin/python validation/dem_reference/depth_study/analyse.py [RUNS_DIR]

For each finished run: coarse-grain the snapshots of the last 0.05 s of shear
(radial kernel, w = d, mirror walls at the wall-grain faces), fit the bulk
shear stress to tau = C / r^2 and compare C with the torque balance
C_theory = |T| / (2 pi H) (T: mean inner-wall torque over the same window
from the thermo history, H: lid height).  Without friction on the flat base
and lid and with enough depth, C / C_theory -> 1; basal friction carries part
of the torque, so C / C_theory < 1 in the bulk... or the ordering of
shallow beds lowers the stress ratio.  Writes depth_study.csv/.md and
depth_study.png here (SI units), with the command and versions.
"""
from __future__ import annotations

import csv
import glob
import io
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from dem.cg import Radial, coarse_grain  # noqa: E402
from dem.cg.cli import load_snapshots  # noqa: E402
from rheo.core import scene as scenes  # noqa: E402
from rheo.core.provenance import atomic_write_text, command, versions  # noqa: E402

HERE = Path(__file__).parent
WINDOW = 0.05                      # s of shear averaged at the end of each run
CASES = ["depth6d_basefric", "depth6d_basesmooth", "depth10d_basesmooth",
         "depth14d_basesmooth", "depth20d_basesmooth"]


def history(run: Path):
    rows = list(csv.DictReader(ln for ln in open(run / "history.csv") if not ln.startswith("#")))
    t = np.array([float(r["t_shear"]) for r in rows])
    keep = np.array([r["phase"] == "shear" for r in rows]) & (t >= t.max() - WINDOW)
    col = lambda k: np.array([float(r[k]) for r in rows])[keep]
    return {"torque": col("torque_in"), "plate_z": col("plate_z"), "plate_force": col("plate_force"),
            "t_end": t.max()}


def analyse(run: Path, sc):
    h = history(run)
    snaps = sorted(glob.glob(str(run / "snap" / "snap.*.dump.gz")), key=lambda p: int(p.split(".")[-3]))
    conts = sorted(glob.glob(str(run / "contacts" / "contacts.*.dump.gz")), key=lambda p: int(p.split(".")[-3]))
    n_win = int(round(WINDOW / 0.01)) + 1
    data = load_snapshots(snaps[-n_win:], conts[-n_win:])
    geo, d = sc.geometry, sc.material.d
    prof = coarse_grain(data, Radial.between(geo.r_in, geo.r_out, 40), w=d, d=d,
                        rho_s=sc.material.rho_s, n_batches=min(5, n_win))
    r, tau, p = prof.r, np.abs(prof["tau"]), prof["p"]
    bulk = (r > geo.r_in + 2 * d) & (r < geo.r_out - 2 * d)
    x = 1.0 / r[bulk] ** 2
    C = float(np.sum(x * tau[bulk]) / np.sum(x * x))                 # tau = C / r^2, least squares
    H = float(np.mean(h["plate_z"]))
    T = float(abs(np.mean(h["torque"])))
    C_th = T / (2 * np.pi * H)
    p_mean = float(np.mean(p[bulk]))
    return {"case": run.name, "depth_d": geo.depth / d, "base_friction": sc.dem.get("base_friction", 0.0),
            "H_m": H, "torque_Nm": T, "C_fit_Pa_m2": C, "C_theory_Pa_m2": C_th, "ratio": C / C_th,
            "p_bulk_Pa": p_mean, "mu_i_torque": C_th / (geo.r_in**2 * p_mean),
            "lid_force_N": float(np.mean(h["plate_force"])), "profile": prof}


def main(argv):
    runs = Path(argv[0]) if argv else HERE.parents[2] / "runs" / "depth_study"
    results = []
    for name in CASES:
        run = runs / name
        if not (run / "manifest.json").exists() or '"state": "finished"' not in (run / "manifest.json").read_text():
            print(f"{name}: not finished, skipped")
            continue
        results.append(analyse(run, scenes.load(HERE / f"{name}.toml")))
        results[-1]["profile"].to_csv(HERE / f"{name}_profile.csv")
        print({k: v for k, v in results[-1].items() if k != "profile"})
    keys = ["case", "depth_d", "base_friction", "H_m", "torque_Nm", "C_fit_Pa_m2", "C_theory_Pa_m2",
            "ratio", "p_bulk_Pa", "mu_i_torque", "lid_force_N"]
    buf = io.StringIO()
    buf.write(f"# depth study: fitted tau = C/r^2 against the torque balance C = |T|/(2 pi H)\n"
              f"# command: {command()}\n# versions: {versions()}\n")
    buf.write("case,depth [d],base_friction [1],H [m],torque [N m],C_fit [Pa m^2],C_theory [Pa m^2],"
              "ratio [1],p_bulk [Pa],mu_i_torque [1],lid_force [N]\n")
    for res in results:
        buf.write(",".join(str(res[k]) for k in keys) + "\n")
    atomic_write_text(HERE / "depth_study.csv", buf.getvalue())
    md = ["# Depth study (seed Fig. 7.4 on the reduced cell)", "", f"command: `{command()}`", "",
          "| case | depth (d) | base/lid friction | C_fit / C_theory | mu_i from torque |", "|---|---|---|---|---|"]
    md += [f"| {r['case']} | {r['depth_d']:.0f} | {r['base_friction']} | {r['ratio']:.3f} | {r['mu_i_torque']:.4f} |"
           for r in results]
    ok = [r for r in results if abs(r["ratio"] - 1) <= 0.05 and r["base_friction"] == 0]
    md += ["", "Smallest frictionless depth within 5 % of the torque balance: "
           + (f"{min(r['depth_d'] for r in ok):.0f} d" if ok else "none of the finished runs"), "",
           "![](depth_study.png)", ""]
    atomic_write_text(HERE / "depth_study.md", "\n".join(md) + "\n")
    fig, ax = plt.subplots(figsize=(6, 4))
    for res in results:
        prof, sc = res["profile"], scenes.load(HERE / f"{res['case']}.toml")
        x = (sc.geometry.r_in / prof.r) ** 2
        ax.plot(x, np.abs(prof["tau"]) / prof["p"], "o-", ms=3, label=f"{res['case']} ({res['ratio']:.2f})")
        ax.plot(x, res["mu_i_torque"] * x, "k--", lw=0.8)
    ax.set(xlabel="(r_in / r)^2", ylabel="mu = tau / p")
    ax.legend(fontsize=7, title="C_fit / C_theory")
    fig.tight_layout()
    fig.savefig(HERE / "depth_study.png", dpi=110)
    print("\n".join(md))


if __name__ == "__main__":
    main(sys.argv[1:])
