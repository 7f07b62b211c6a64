"""Input of the coarse-graining: one DEM snapshot as plain numpy arrays.

:func:`snapshot` accepts either arrays or the dicts of :mod:`dem.readers`
(``dump custom`` columns ``id type x y z vx vy vz ... radius mass c_stress[1-6]``;
contact dumps of ``compute pair/gran/local pos id force`` with columns
``x1 y1 z1 x2 y2 z2 id1 id2 periodic fx fy fz``, the force acting on grain 1).
A missing column is an error that names it.

Wall contacts (a grain against a wall primitive or mesh: no second grain)
have ``x2`` = the contact point; they come either as a separate table in the
same layout or as rows of the pair table with ``id2 <= 0``.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

PARTICLE_COLUMNS = ("x", "y", "z", "vx", "vy", "vz", "radius", "mass")
CONTACT_COLUMNS = ("x1", "y1", "z1", "x2", "y2", "z2", "id1", "id2", "periodic", "fx", "fy", "fz")
STRESS_COLUMNS = tuple(f"c_stress[{i}]" for i in range(1, 7))


class CGInputError(ValueError):
    """Input data that cannot be coarse-grained (missing columns, bad shapes)."""


@dataclass
class Contacts:
    """Contacts of one snapshot (SI units).

    x1, x2 : (m, 3) centres of grains 1 and 2 (m); for wall contacts x2 is the
        contact point.
    f : (m, 3) force on grain 1 (N).
    id1, id2 : (m,) grain ids (id2 ignored for wall contacts); may be None.
    wall : (m,) bool, True for wall contacts.
    """
    x1: np.ndarray
    x2: np.ndarray
    f: np.ndarray
    id1: np.ndarray | None = None
    id2: np.ndarray | None = None
    wall: np.ndarray | None = None

    def __post_init__(self):
        for name in ("x1", "x2", "f"):
            arr = np.asarray(getattr(self, name), float).reshape(-1, 3)
            setattr(self, name, arr)
        m = len(self.x1)
        if len(self.x2) != m or len(self.f) != m:
            raise CGInputError("contact arrays x1, x2, f must have the same length")
        for name in ("id1", "id2"):
            val = getattr(self, name)
            if val is not None:
                setattr(self, name, np.asarray(val, np.int64).reshape(m))
        self.wall = np.zeros(m, bool) if self.wall is None else np.asarray(self.wall, bool).reshape(m)

    def __len__(self):
        return len(self.x1)

    @classmethod
    def concat(cls, parts):
        parts = [p for p in parts if p is not None and len(p)]
        if not parts:
            return None
        ids = all(p.id1 is not None for p in parts)
        cat = lambda name: np.concatenate([getattr(p, name) for p in parts])  # noqa: E731
        id2 = np.concatenate([p.id2 if p.id2 is not None else np.zeros(len(p), np.int64)
                              for p in parts]) if ids else None
        return cls(cat("x1"), cat("x2"), cat("f"), cat("id1") if ids else None, id2, cat("wall"))


@dataclass
class Snapshot:
    """One DEM snapshot (SI units).

    x, v : (n, 3) positions (m) and velocities (m/s); radius (m), mass (kg) : (n,).
    ids, types : (n,) int or None; stress : (n, 6) per-grain ``c_stress`` (N m,
    xx yy zz xy xz yz) or None; contacts : :class:`Contacts` or None;
    timestep : int or None.
    """
    x: np.ndarray
    v: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    ids: np.ndarray | None = None
    types: np.ndarray | None = None
    stress: np.ndarray | None = None
    contacts: Contacts | None = None
    timestep: int | None = None
    ndim: int | None = None

    def __post_init__(self):
        self.x = np.asarray(self.x, float)
        if self.x.ndim != 2 or self.x.shape[1] not in (2, 3):
            raise CGInputError(f"positions must have shape (n, 3), got {self.x.shape}")
        n = len(self.x)
        self.v = np.zeros_like(self.x) if self.v is None else np.asarray(self.v, float)
        if self.v.shape != self.x.shape:
            raise CGInputError(f"velocities have shape {self.v.shape}, positions {self.x.shape}")
        if self.ndim is None:
            self.ndim = self.x.shape[1]
        if self.x.shape[1] == 2:                       # discs in a plane: pad z = 0
            self.x = np.column_stack([self.x, np.zeros(n)])
            self.v = np.column_stack([self.v, np.zeros(n)])
        self.radius = np.broadcast_to(np.asarray(self.radius, float), (n,)).copy()
        self.mass = np.broadcast_to(np.asarray(self.mass, float), (n,)).copy()
        if self.stress is not None:
            self.stress = np.asarray(self.stress, float).reshape(n, 6)

    @property
    def n(self) -> int:
        return len(self.x)

    @property
    def dim(self) -> int:
        """2 for discs in the x-y plane, else 3."""
        return self.ndim

    @property
    def volume(self) -> np.ndarray:
        """Grain volumes (m^3): spheres in 3D, discs' areas (m^2) in 2D."""
        if self.dim == 2:
            return math.pi * self.radius ** 2
        return 4.0 / 3.0 * math.pi * self.radius ** 3


def check_grains(snap: Snapshot) -> None:
    """A dump's grains are usable: some grains, finite positions, velocities,
    radii and masses, positive radii and masses, no id twice (the same
    snapshot read under two names).  Raises :class:`CGInputError` naming
    the step, the column and how many grains."""
    step = f"snapshot at step {snap.timestep}" if snap.timestep is not None else "snapshot"
    if snap.n == 0:
        raise CGInputError(f"{step} has no grains: a truncated or empty dump "
                           "(drop the file; an empty snapshot would lower every density)")
    for name, arr in (("x, y, z", snap.x), ("vx, vy, vz", snap.v), ("radius", snap.radius),
                      ("mass", snap.mass)):
        bad = ~np.isfinite(arr) if arr.ndim == 1 else ~np.all(np.isfinite(arr), axis=1)
        if bad.any():
            raise CGInputError(f"{step}: {int(bad.sum())} grain(s) with non-finite {name} "
                               f"(first id {snap.ids[bad][0] if snap.ids is not None else '?'}); "
                               "allowed: finite numbers")
    for name, arr in (("radius", snap.radius), ("mass", snap.mass)):
        if np.any(arr <= 0):
            raise CGInputError(f"{step}: {int((arr <= 0).sum())} grain(s) with {name} <= 0; "
                               "allowed: positive values")
    if snap.ids is not None:
        ids = np.asarray(snap.ids)
        uniq, counts = np.unique(ids, return_counts=True)
        if np.any(counts > 1):
            raise CGInputError(f"{step}: {int((counts > 1).sum())} grain id(s) appear twice "
                               f"(e.g. id {int(uniq[counts > 1][0])}): the same snapshot read "
                               "from two files?")


def _need(d, cols, what):
    missing = [c for c in cols if c not in d]
    if missing:
        have = ", ".join(k for k in d if isinstance(k, str)) or "none"
        raise CGInputError(f"{what} lacks column(s) {', '.join(missing)}; present: {have}")


def contacts_from(table, wall=False) -> Contacts | None:
    """:class:`Contacts` from a ``pair/gran/local pos id force`` dict or (m, 12) array.

    Rows with ``id2 <= 0`` are wall contacts (x2 = contact point); ``wall=True``
    marks every row as a wall contact.
    """
    if table is None:
        return None
    if isinstance(table, Contacts):
        return table
    if isinstance(table, dict):
        _need(table, ("x1", "y1", "z1", "x2", "y2", "z2", "fx", "fy", "fz"), "contact table")
        col = lambda k: np.asarray(table[k], float)  # noqa: E731
        x1 = np.column_stack([col("x1"), col("y1"), col("z1")])
        x2 = np.column_stack([col("x2"), col("y2"), col("z2")])
        f = np.column_stack([col("fx"), col("fy"), col("fz")])
        id1 = np.asarray(table["id1"], np.int64) if "id1" in table else None
        id2 = np.asarray(table["id2"], np.int64) if "id2" in table else None
    else:
        arr = np.asarray(table, float)
        if arr.ndim != 2 or arr.shape[1] != 12:
            raise CGInputError(f"contact array must be (m, 12) in the layout {' '.join(CONTACT_COLUMNS)},"
                               f" got {arr.shape}")
        x1, x2, f = arr[:, 0:3], arr[:, 3:6], arr[:, 9:12]
        id1, id2 = arr[:, 6].astype(np.int64), arr[:, 7].astype(np.int64)
    m = len(x1)
    is_wall = np.full(m, bool(wall))
    if id2 is not None and not wall:
        is_wall |= id2 <= 0
    return Contacts(x1, x2, f, id1, id2, is_wall)


def snapshot(particles, contacts=None, wall_contacts=None, density=None) -> Snapshot:
    """Normalise one snapshot's data into a :class:`Snapshot`.

    Parameters
    ----------
    particles : dict or Snapshot
        ``dump custom`` dict (see module doc) or a :class:`Snapshot`.
    contacts : dict, array (m, 12), Contacts or None
        Pair contacts (``pair/gran/local pos id force`` layout).
    wall_contacts : dict, array (m, 12), Contacts or None
        Wall contacts, same layout with x2 the contact point.
    density : float, optional
        Grain density (kg/m^3) to use when the dump has no ``mass`` column.
    """
    if isinstance(particles, Snapshot):
        snap = dataclasses.replace(particles) if (contacts is not None or wall_contacts is not None) \
            else particles
    else:
        d = particles
        if not isinstance(d, dict):
            raise CGInputError("particles must be a dict of columns or a Snapshot")
        cols = [c for c in PARTICLE_COLUMNS if not (c == "mass" and density is not None)]
        _need(d, cols, "particle table")
        x = np.column_stack([np.asarray(d[k], float) for k in ("x", "y", "z")])
        v = np.column_stack([np.asarray(d[k], float) for k in ("vx", "vy", "vz")])
        radius = np.asarray(d["radius"], float)
        mass = (np.asarray(d["mass"], float) if "mass" in d
                else density * 4.0 / 3.0 * math.pi * radius ** 3)
        stress = (np.column_stack([np.asarray(d[k], float) for k in STRESS_COLUMNS])
                  if all(k in d for k in STRESS_COLUMNS) else None)
        snap = Snapshot(x, v, radius, mass, ids=d.get("id"), types=d.get("type"), stress=stress,
                        timestep=d.get("timestep"))
        check_grains(snap)
    extra = Contacts.concat([contacts_from(contacts), contacts_from(wall_contacts, wall=True)])
    if extra is not None:
        snap.contacts = Contacts.concat([snap.contacts, extra]) if snap.contacts is not None else extra
    _check_contact_ids(snap)
    return snap


def _check_contact_ids(snap: Snapshot) -> None:
    """Every grain a contact names is in the snapshot (a contact dump of
    another run or step would otherwise give a wrong stress silently)."""
    c = snap.contacts
    if c is None or c.id1 is None or snap.ids is None or not len(c):
        return
    named = np.concatenate([c.id1, c.id2[c.id2 > 0]]) if c.id2 is not None else c.id1
    absent = ~np.isin(named, snap.ids)
    if absent.any():
        step = f"step {snap.timestep}" if snap.timestep is not None else "the snapshot"
        raise CGInputError(f"{int(absent.sum())} contact end(s) at {step} name grain ids not in "
                           f"the particle dump (e.g. id {int(named[absent][0])}): a contact dump "
                           "of another run or step?")
