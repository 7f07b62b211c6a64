"""Solution Functions out of dolfinx: point samples gathered on every rank,
and XDMF files for ParaView."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .backend import dolfinx
from .domain import evaluate_global


def sample(fields: dict, xy: np.ndarray) -> dict:
    """Evaluate Functions at 2D points ``xy`` (n, 2) (r-z or x-y) on every rank
    and combine (MPI-safe); returns {name: (n,) values}."""
    pts = np.zeros((len(xy), 3))
    pts[:, :2] = xy
    return {name: evaluate_global(f, pts) for name, f in fields.items()}


def write_fields(mesh, fields: dict, path: str | Path) -> Path:
    """XDMF file of Functions on ``mesh`` (P1 interpolants) for ParaView (collective)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    V1 = dolfinx.fem.functionspace(mesh, ("Lagrange", 1))
    with dolfinx.io.XDMFFile(mesh.comm, str(path), "w") as xf:
        xf.write_mesh(mesh)
        for name, f in fields.items():
            f1 = dolfinx.fem.Function(V1, name=name)
            f1.interpolate(f)
            xf.write_function(f1)
    return path
