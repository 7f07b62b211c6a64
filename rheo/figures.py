"""Figures shared by the commands (matplotlib, Agg backend)."""
from __future__ import annotations

from pathlib import Path


def overlay(profiles, path, labels, fields=("v", "g", "I", "mu"), title=""):
    """One panel per field, one line per profile; velocity normalised by U."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fields = [f for f in fields if all(f in p.fields for p in profiles)]
    fig, axes = plt.subplots(1, len(fields), figsize=(4 * len(fields), 3.2), squeeze=False)
    for ax, name in zip(axes[0], fields):
        for prof, label in zip(profiles, labels):
            y = prof[name] / prof["v"][0] if name == "v" else prof[name]
            ax.plot((prof.r - prof.r[0]) * 1e3, y, label=label)
        unit = "1" if name == "v" else profiles[0].units[name]
        ax.set_xlabel("r - r_in [mm]")
        ax.set_ylabel(("v / U" if name == "v" else name) + f" [{unit}]")
        if name in ("g", "I", "gammadot", "v"):
            ax.set_yscale("log")
    axes[0][0].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)
