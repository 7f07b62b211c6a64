"""Layout of the annular Couette cell built in LIGGGHTS (all lengths in m).

The scene's ``r_in``/``r_out`` are the inner faces of the glued wall grains
(diameter ``d``), so the wall-grain centres sit at ``r_in - d/2`` and
``r_out + d/2``.  Each rough wall is one layer of an fcc lattice of constant
``a = sqrt(2) d``: the (100) plane ``x = 0`` is a square net of touching grains
(rotated by 45 degrees).  A strip of that plane, ``n_col`` lattice columns long
in ``y``, is created with ``create_atoms`` and wrapped into a cylinder of radius
``R`` by ``set``: ``x' = R cos(2 pi y / L)``, ``y' = R sin(2 pi y / L)`` with
``L = n_col a/2`` (``n_col`` even, so the seam is seamless).  Both new
coordinates are computed from the unchanged ``y`` (LIGGGHTS ``set`` applies its
keywords in order).

Atom types: 1 gap grains, 2 wall grains, 3 base and lid, 4 containment
cylinders just behind the wall layers (frictionless; touched only by a grain
that leaked through a wall).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

GAP, WALL, BASE, CONTAIN = 1, 2, 3, 4
N_TYPES = 4


@dataclass(frozen=True)
class WallRing:
    """One rough wall: centres on a cylinder of radius ``R`` (m), ``n_col``
    columns of the strip of length ``L`` (m) along y before wrapping."""
    name: str
    R: float
    n_col: int
    L: float


@dataclass(frozen=True)
class CellLayout:
    """Geometry of the LIGGGHTS cell derived from the scene and the DEM config."""
    r_in: float                 # m, inner wall face
    r_out: float                # m, outer wall face
    depth: float                # m, nominal bed height
    d: float                    # m, wall-grain (= mean) diameter
    d_min: float                # m, smallest gap grain
    d_max: float                # m, largest gap grain
    inner: WallRing
    outer: WallRing
    wall_top: float             # m, highest wall-grain centre allowed
    box: tuple[float, float, float, float, float, float]
    n_grains: int               # gap grains to insert
    plate_r_in: float           # m, plate annulus inner radius
    plate_r_out: float          # m, plate annulus outer radius
    plate_force: float          # N, servo target p * plate area
    plate_segments: int

    @property
    def lattice(self) -> float:
        """fcc lattice constant (m) whose nearest-neighbour distance is ``d``."""
        return math.sqrt(2.0) * self.d

    @property
    def area(self) -> float:
        """Annulus area between the wall faces (m^2)."""
        return math.pi * (self.r_out ** 2 - self.r_in ** 2)


def _ring(name: str, R: float, a: float) -> WallRing:
    n_col = max(4, 2 * round(2.0 * math.pi * R / a))   # columns a/2 apart, even
    return WallRing(name, R, n_col, n_col * a / 2.0)


def layout(scene, cfg) -> CellLayout:
    """Cell layout for ``scene`` (a :class:`rheo.core.scene.Scene`) and ``cfg``
    (a :class:`dem.config.DemConfig`)."""
    g = scene.geometry
    d, a = cfg.d, math.sqrt(2.0) * cfg.d
    inner = _ring("inner", g.r_in - d / 2.0, a)
    outer = _ring("outer", g.r_out + d / 2.0, a)
    wall_top = g.depth + 3.0 * d
    half = outer.R + 2.0 * d
    # the strips lie along +y before wrapping: the box must hold them at first;
    # x and y are shrink-wrapped to the wrapped walls at the first run
    box = (-half, half, -half, max(half, outer.L + a), -d, 3.0 * g.depth + 8.0 * cfg.d_max)
    area = math.pi * (g.r_out ** 2 - g.r_in ** 2)
    n = round(cfg.fill_fraction * area * g.depth / cfg.mean_grain_volume)
    gap_edge = 0.1 * cfg.d_min
    plate_in, plate_out = g.r_in + gap_edge, g.r_out - gap_edge
    segments = max(48, math.ceil(2.0 * math.pi * g.r_out / d))
    return CellLayout(
        r_in=g.r_in, r_out=g.r_out, depth=g.depth, d=d, d_min=cfg.d_min, d_max=cfg.d_max,
        inner=inner, outer=outer, wall_top=wall_top, box=box, n_grains=int(n),
        plate_r_in=plate_in, plate_r_out=plate_out,
        plate_force=cfg.p * math.pi * (plate_out ** 2 - plate_in ** 2),
        plate_segments=segments)


def plate_stl(cell: CellLayout) -> str:
    """ASCII STL of the lid: a flat annulus at z = 0, normals along +z."""
    n, r0, r1 = cell.plate_segments, cell.plate_r_in, cell.plate_r_out
    lines = ["solid plate"]

    def facet(p, q, r):
        lines.append("  facet normal 0 0 1")
        lines.append("    outer loop")
        for x, y in (p, q, r):
            lines.append(f"      vertex {x:.9e} {y:.9e} 0")
        lines.append("    endloop")
        lines.append("  endfacet")

    for i in range(n):
        t0, t1 = 2 * math.pi * i / n, 2 * math.pi * (i + 1) / n
        a0, a1 = (r0 * math.cos(t0), r0 * math.sin(t0)), (r0 * math.cos(t1), r0 * math.sin(t1))
        b0, b1 = (r1 * math.cos(t0), r1 * math.sin(t0)), (r1 * math.cos(t1), r1 * math.sin(t1))
        facet(a0, b0, b1)
        facet(a0, b1, a1)
    lines.append("endsolid plate")
    return "\n".join(lines) + "\n"


def processor_grid(np_: int) -> tuple[int, int, int]:
    """MPI grid for ``np_`` ranks.  The wall strips are wrapped by ``set``,
    which moves atoms without migrating them; the next exchange only reaches
    neighbouring ranks, so at most 3 ranks along x and 2 along y are used."""
    grids = {1: (1, 1, 1), 2: (2, 1, 1), 3: (3, 1, 1), 4: (2, 2, 1), 6: (3, 2, 1)}
    if np_ not in grids:
        raise ValueError(f"np={np_} is not allowed: use one of {sorted(grids)}")
    return grids[np_]
