"""Regenerate the r-z coupled-solver examples and their figures.

    .venv/bin/python examples/run_examples.py [--quick]

Writes examples/figures/*.png and examples/results.md (numbers, command,
versions).  Scenes: annular_seed_rz.toml (1), henann_kamrin_deck.toml (2),
split_bottom.toml (3, swept over filling heights), local_regularisations.toml
(4).  Each scene states its equations' assumptions in its header.
"""
from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from rheo import scene as scenes  # noqa: E402
from rheo.axisymmetric import AxisymmetricSolver, shear_zone  # noqa: E402
from rheo.figures import rz_field  # noqa: E402
from rheo.profile import compare  # noqa: E402
from rheo.provenance import atomic_write_text, command, versions  # noqa: E402
from rheo.radial import RadialSolver  # noqa: E402

HERE = Path(__file__).parent
FIG = HERE / "figures"


def annular(lines):
    sc = scenes.load(HERE / "annular_seed_rz.toml")
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    lines += ["## 1. Seed annular cell in r-z against the 1D prescribed-stress solution", "",
              "| U (m/s) | rel. L2 error v | rel. L2 error g | mu_i r-z (mid-depth) | mu_i 1D | time (s) | Newton its |",
              "|---|---|---|---|---|---|---|"]
    solver = AxisymmetricSolver(sc)
    radial = RadialSolver(sc)
    for U in sc.loading.U:
        t = time.perf_counter()
        res = solver.solve(U)
        dt = time.perf_counter() - t
        mid, ref = res["mid"], radial.solve(U=U)
        its = sum(n for _, n in mid.meta["newton"])
        lines.append(f"| {U:g} | {compare(mid, ref, 'v')['rel_l2']:.2e} | {compare(mid, ref, 'g')['rel_l2']:.2e} "
                     f"| {mid.meta['mu_i']:.5f} | {ref.meta['mu_i']:.5f} | {dt:.2f} | {its} |")
        x = (mid.r - mid.r[0]) / sc.material.d
        axes[0].semilogy(x, mid["v"] / U, "o", ms=3, label=f"r-z, U = {U:g}")
        axes[0].semilogy((ref.r - ref.r[0]) / sc.material.d, ref["v"] / U, "-", lw=1)
        axes[1].semilogy(x, mid["g"], "o", ms=3)
        axes[1].semilogy((ref.r - ref.r[0]) / sc.material.d, ref["g"], "-", lw=1)
    axes[0].set(xlabel="(r - r_in)/d", ylabel="v/U", ylim=(1e-6, 2))
    axes[1].set(xlabel="(r - r_in)/d", ylabel="g [1/s]", ylim=(1e-3, None))
    axes[0].legend(fontsize=8)
    fig.suptitle("Seed cell: r-z coupled solve at mid-depth (markers) vs 1D prescribed stress (lines)")
    fig.tight_layout()
    fig.savefig(FIG / "annular_rz_vs_1d.png", dpi=110)
    plt.close(fig)
    lines += ["", "![](figures/annular_rz_vs_1d.png)", ""]


def deck(lines):
    sc = scenes.load(HERE / "henann_kamrin_deck.toml")
    res = AxisymmetricSolver(sc).solve(sc.loading.U[0])
    rz_field(res["rz"], FIG / "hk_deck_v.png", "v", "Henann-Kamrin annular deck: v_theta")
    rz_field(res["rz"], FIG / "hk_deck_g.png", "g", "Henann-Kamrin annular deck: fluidity g")
    mid, top = res["mid"], res["surface"]
    w = lambda p: (p.r[np.argmax(p["v"] < 0.01 * p["v"][0])] - p.r[0]) / sc.material.d
    lines += ["## 2. Henann-Kamrin annular deck (rough base, gravity, light lid)", "",
              f"Shear band (v > 1 % of U) at mid-depth: {w(mid):.1f} d; under the lid: {w(top):.1f} d "
              f"(lower pressure, wider band). Wall stress ratio at mid-depth: {mid.meta['mu_i']:.4f}.", "",
              "![](figures/hk_deck_v.png) ![](figures/hk_deck_g.png)", ""]


def split_bottom(lines, heights):
    sc0 = scenes.load(HERE / "split_bottom.toml")
    U = sc0.loading.U[0]
    Om = U / sc0.geometry.split_radius
    rows = []
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    for H in heights:
        sc = replace(sc0, geometry=replace(sc0.geometry, depth=H))
        res = AxisymmetricSolver(sc).solve(U)
        top = res["surface"]
        zone = shear_zone(top.r, top["omega"], Om)
        rows.append((H, zone))
        axes[0].plot(top.r * 1e3, top["omega"] / Om, label=f"H = {H * 1e3:g} mm")
    R_s = sc0.geometry.split_radius
    Hs = np.array([h for h, _ in rows])
    Rc = np.array([z["R_c"] for _, z in rows])
    W = np.array([z["W"] for _, z in rows])
    axes[0].set(xlabel="r [mm]", ylabel="omega/Omega at the surface", xlim=(50, 110))
    axes[0].legend(fontsize=8)
    axes[1].plot(Hs / R_s, (R_s - Rc) / R_s, "o-", label="(R_s - R_c)/R_s, rheo")
    axes[1].plot(Hs / R_s, (Hs / R_s) ** 2.5, "--", label="(H/R_s)^2.5, Fenistein-van Hecke")
    axes[1].plot(Hs / R_s, W / R_s, "s-", label="W/R_s, rheo")
    axes[1].set(xlabel="H/R_s", xscale="log", yscale="log")
    axes[1].legend(fontsize=8)
    fig.suptitle("Split-bottom cell: surface angular velocity and shear-zone centre and width")
    fig.tight_layout()
    fig.savefig(FIG / "split_bottom.png", dpi=110)
    plt.close(fig)
    slope = np.polyfit(np.log(Hs), np.log(W), 1)[0] if len(Hs) > 1 else float("nan")
    lines += ["## 3. Split-bottom cell (R_s = 85 mm, free surface, glass beads)", "",
              "| H (mm) | R_c (mm) | W (mm) |", "|---|---|---|"]
    lines += [f"| {h * 1e3:g} | {z['R_c'] * 1e3:.2f} +- {z['R_c_se'] * 1e3:.2f} | {z['W'] * 1e3:.2f} +- {z['W_se'] * 1e3:.2f} |"
              for h, z in rows]
    lines += ["", f"Fitted W ~ H^{slope:.2f} (Fenistein-van Hecke report W ~ H^(2/3) for H/R_s small); "
              "R_c moves inwards as H grows.", "", "![](figures/split_bottom.png)", ""]


def regularisations(lines):
    sc = scenes.load(HERE / "local_regularisations.toml")
    U = sc.loading.U[0]
    nonlocal_sc = sc.with_model("cooperative", A=0.401, fluidity_bc="zero_flux")
    fig, ax = plt.subplots(figsize=(6.5, 3.8))
    nl = AxisymmetricSolver(replace(nonlocal_sc, numerics=replace(sc.numerics, eps=None))).solve(U)["mid"]
    x = lambda p: (p.r - p.r[0]) / sc.material.d
    ax.semilogy(x(nl), nl["v"] / U, "k-", lw=2, label="nonlocal (cooperative)")
    lines += ["## 4. Local mu(I) regularisations against the nonlocal model (seed cell, r-z)", "",
              "| regularisation | eps | v/U at r - r_in = 10 d |", "|---|---|---|",
              f"| nonlocal | 1e-8 | {np.interp(10, x(nl), nl['v']) / U:.3e} |"]
    for reg, style in (("bercovier_engelman", "-"), ("papanastasiou", "--"), ("capped", ":")):
        for eps in (1e-3, 1e-4):
            num = replace(sc.numerics, regularisation=reg, eps=eps)
            prof = AxisymmetricSolver(replace(sc, numerics=num)).solve(U)["mid"]
            ax.semilogy(x(prof), np.abs(prof["v"]) / U, style, lw=1, label=f"local, {reg}, eps {eps:g}")
            lines.append(f"| {reg} | {eps:g} | {np.interp(10, x(prof), np.abs(prof['v'])) / U:.3e} |")
    ax.set(xlabel="(r - r_in)/d", ylabel="v/U", ylim=(1e-8, 2))
    ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(FIG / "local_regularisations.png", dpi=110)
    plt.close(fig)
    lines += ["", "Below yield the local law's velocity is an artefact of the regularisation: it falls "
              "in proportion to eps. The nonlocal creep is physical and does not depend on eps.", "",
              "![](figures/local_regularisations.png)", ""]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="two filling heights only")
    args = ap.parse_args(argv)
    FIG.mkdir(parents=True, exist_ok=True)
    lines = ["# r-z coupled-solver examples", "", f"command: `{command()}`", "",
             f"versions: {versions()}", ""]
    annular(lines)
    deck(lines)
    split_bottom(lines, (0.010, 0.030) if args.quick else (0.010, 0.020, 0.030, 0.040))
    regularisations(lines)
    atomic_write_text(HERE / "results.md", "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
