"""Vectorised readers for LIGGGHTS ``dump custom`` and ``dump local`` files.

A file (plain or gzipped, detected from its first bytes) holds one or more
snapshots::

    ITEM: TIMESTEP / N / ITEM: NUMBER OF ATOMS (or ENTRIES) / n /
    ITEM: BOX BOUNDS ss ss ff / 3 lines lo hi / ITEM: ATOMS (or ENTRIES) names /
    n lines of numbers

Each snapshot is returned as a dict: one numpy array per column, keyed by the
column name of the header (``x``, ``c_stress[1]``, ...), plus ``timestep``
(int), ``n`` (int), ``box`` ((3, 2) array, m) and ``boundary`` (str).  Integer
columns (``id``, ``type``, contact ids) are int64, the rest float64.  The
numeric block of a snapshot is parsed in one call of numpy's C text parser
(``numpy.loadtxt`` on the bytes of the block: about 140 MB/s here, against about
105 MB/s for ``numpy.fromstring`` and 60 MB/s for ``float(x)`` over
``block.split()``); ``benchmarks/bench_dem_readers.py`` measures it.

Errors (:class:`DumpError`) name the file, the snapshot and what is wrong: a
truncated file (fewer numbers than the header promises, or a last line cut
short), a truncated gzip stream, a missing column (listing those present).
"""
from __future__ import annotations

import gzip
import io
import zlib
from pathlib import Path

import numpy as np

from .script import CONTACT_COLUMNS

INT_COLUMNS = frozenset({"id", "type", "mol", "id1", "id2", "periodic"})
_ITEM = b"ITEM:"


class DumpError(ValueError):
    """A dump file that is truncated, malformed or lacks a requested column."""


def read_bytes(path: str | Path) -> bytes:
    """File content, gunzipped if it starts with the gzip magic bytes."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise DumpError(f"{path}: no such file") from None
    if raw[:2] == b"\x1f\x8b":
        try:
            raw = gzip.decompress(raw)
        except (EOFError, zlib.error, gzip.BadGzipFile, OSError) as err:
            raise DumpError(f"{path}: truncated or corrupt gzip stream ({err})") from None
    return raw


def read_text(path: str | Path) -> str:
    """File content as text (see :func:`read_bytes`)."""
    return read_bytes(path).decode("latin-1")


def _line(buf: bytes, pos: int, path, what: str) -> tuple[str, int]:
    end = buf.find(b"\n", pos)
    if end < 0:
        raise DumpError(f"{path}: truncated in the header ({what}) at byte {pos}")
    return buf[pos:end].decode("latin-1"), end + 1


def _expect(buf, pos, path, prefix, ts):
    line, pos = _line(buf, pos, path, prefix)
    if not line.startswith(prefix):
        where = "" if ts is None else f" (snapshot of timestep {ts})"
        raise DumpError(f"{path}: expected {prefix!r}, found {line[:60]!r}{where}")
    return line, pos


def _parse_block(block: bytes, n: int, ncol: int, path, ts) -> np.ndarray:
    """The ``n x ncol`` numbers of one snapshot.  numpy's C ``loadtxt`` on bytes
    measured fastest here (about 140 MB/s, ``np.fromstring`` about 105 MB/s)."""
    if n == 0:
        return np.empty((0, ncol))
    if not block.endswith(b"\n"):
        raise DumpError(f"{path}: truncated: the last line of the snapshot of timestep {ts} "
                        "is cut short")
    try:
        values = np.loadtxt(io.BytesIO(block), dtype=float, ndmin=2)
    except ValueError as err:
        raise DumpError(f"{path}: malformed or truncated rows in the snapshot of timestep "
                        f"{ts} ({err})") from None
    if values.shape != (n, ncol):
        raise DumpError(f"{path}: truncated: the snapshot of timestep {ts} has "
                        f"{values.shape[0]} rows x {values.shape[1]} columns, expected {n} rows "
                        f"x {ncol} columns")
    return values


def iter_snapshots(path: str | Path, columns=None, rename=None):
    """Yield the snapshots of a dump file one at a time (see module doc).

    Parameters
    ----------
    path : str or Path
        ``dump custom`` or ``dump local`` file, plain or gzipped.
    columns : sequence of str, optional
        Columns to return (after ``rename``); a missing one raises
        :class:`DumpError`.  Default: all.
    rename : dict or sequence, optional
        New names: a mapping old -> new, or a sequence giving all column names
        in order (e.g. :data:`dem.script.CONTACT_COLUMNS`).
    """
    buf = read_bytes(path)
    pos, size = 0, len(buf)
    while True:
        start = buf.find(b"ITEM: TIMESTEP", pos)
        if start < 0:
            if pos == 0 and (not buf or buf.isspace()):
                raise DumpError(f"{path}: empty file")
            if buf[pos:].strip():
                raise DumpError(f"{path}: not a LIGGGHTS dump (no 'ITEM: TIMESTEP' after "
                                f"byte {pos})")
            return
        if buf[pos:start].strip():
            raise DumpError(f"{path}: unexpected text before 'ITEM: TIMESTEP' at byte {start}")
        _, pos = _expect(buf, start, path, "ITEM: TIMESTEP", None)
        line, pos = _line(buf, pos, path, "timestep")
        ts = int(line)
        head, pos = _expect(buf, pos, path, "ITEM: NUMBER OF", ts)
        line, pos = _line(buf, pos, path, head)
        n = int(line)
        bline, pos = _expect(buf, pos, path, "ITEM: BOX BOUNDS", ts)
        box = []
        for _ in range(3):
            line, pos = _line(buf, pos, path, "box bounds")
            box.append([float(v) for v in line.split()[:2]])
        cline, pos = _line(buf, pos, path, "column names")
        if not (cline.startswith("ITEM: ATOMS") or cline.startswith("ITEM: ENTRIES")):
            raise DumpError(f"{path}: expected 'ITEM: ATOMS' or 'ITEM: ENTRIES', found "
                            f"{cline[:60]!r} (snapshot of timestep {ts})")
        names = cline.split()[2:]
        nxt = buf.find(_ITEM, pos)
        end = size if nxt < 0 else nxt
        data = _parse_block(buf[pos:end], n, len(names), path, ts)
        pos = end
        names = _renamed(names, rename, path)
        snap = {"timestep": ts, "n": n, "box": np.array(box),
                "boundary": " ".join(bline.split()[3:])}
        wanted = names if columns is None else list(columns)
        missing = [c for c in wanted if c not in names]
        if missing:
            raise DumpError(f"{path}: column(s) {', '.join(missing)} missing in the snapshot of "
                            f"timestep {ts}; present: {', '.join(names)}")
        for c in wanted:
            col = data[:, names.index(c)]
            snap[c] = col.astype(np.int64) if c in INT_COLUMNS else col
        yield snap


def _renamed(names, rename, path):
    if rename is None:
        return names
    if isinstance(rename, dict):
        return [rename.get(c, c) for c in names]
    rename = list(rename)
    if len(rename) != len(names):
        raise DumpError(f"{path}: {len(names)} columns ({', '.join(names)}) cannot be named "
                        f"{', '.join(rename)}")
    return rename


def read_dump(path: str | Path, columns=None, rename=None) -> list[dict]:
    """All snapshots of a ``dump custom`` (or ``dump local``) file, as a list."""
    return list(iter_snapshots(path, columns=columns, rename=rename))


def read_snapshot(path: str | Path, columns=None, rename=None) -> dict:
    """The single snapshot of a one-snapshot file (as the driver writes them)."""
    snaps = read_dump(path, columns=columns, rename=rename)
    if len(snaps) != 1:
        raise DumpError(f"{path}: {len(snaps)} snapshots, expected exactly one")
    return snaps[0]


def read_contacts(path: str | Path, columns=None) -> list[dict]:
    """Contact dumps of ``compute pair/gran/local pos id force``: the 12 columns
    are named :data:`dem.script.CONTACT_COLUMNS` (x1 y1 z1 x2 y2 z2 id1 id2
    periodic fx fy fz; the force, N, acts on grain 1)."""
    return read_dump(path, columns=columns, rename=CONTACT_COLUMNS)


def write_dump(path: str | Path, snapshots, local: bool = False, fmt: str = "%.9g") -> None:
    """Write snapshots (dicts as returned by the readers) in LIGGGHTS's format;
    for tests and for trimmed copies of runs.  ``.gz`` paths are gzipped."""
    parts = []
    for s in snapshots:
        names = [k for k in s if k not in ("timestep", "n", "box", "boundary")]
        n = len(s[names[0]]) if names else 0
        what = "ENTRIES" if local else "ATOMS"
        box = np.asarray(s.get("box", np.zeros((3, 2))))
        parts.append(f"ITEM: TIMESTEP\n{int(s['timestep'])}\nITEM: NUMBER OF {what}\n{n}\n"
                     f"ITEM: BOX BOUNDS {s.get('boundary', 'ff ff ff')}\n"
                     + "".join(f"{lo:.9g} {hi:.9g}\n" for lo, hi in box)
                     + f"ITEM: {what} {' '.join(names)} \n")
        if n:
            cols = [np.asarray(s[k]) for k in names]
            fmts = " ".join("%d" if c.dtype.kind in "iu" else fmt for c in cols) + " "
            buf = io.StringIO()
            np.savetxt(buf, np.column_stack([c.astype(float) for c in cols]), fmt=fmts)
            parts.append(buf.getvalue())
    text = "".join(parts).encode("latin-1")
    path = Path(path)
    if path.name.endswith(".gz"):
        path.write_bytes(gzip.compress(text, compresslevel=6))
    else:
        path.write_bytes(text)
