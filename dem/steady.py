"""Steady state from the plateau of a time series (the inner-wall torque).

The series is cut into consecutive blocks of length ``block`` (s); the plateau
value is the mean of the blocks in the second half of the record.  The steady
state starts with the first block from which every later block mean stays
within a band around the plateau value: ``rtol`` (relative), or three times the
block-to-block noise (from successive differences) if the signal is noisier.
A steady part that still drifts by more than the band is no plateau.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class Plateau:
    """Steady state of a series: ``t_steady`` (s, None if not reached), the mean
    and its standard error over the steady blocks, and how it was found."""
    t_steady: float | None
    mean: float
    sem: float
    n_blocks: int
    block: float
    rtol: float

    def as_dict(self) -> dict:
        return asdict(self)


def plateau(t, y, block: float, rtol: float = 0.05, min_blocks: int = 4) -> Plateau:
    """Find the plateau of ``y(t)``.

    Parameters
    ----------
    t : array_like
        Times (s), increasing.
    y : array_like
        Values (any unit), e.g. the inner-wall torque in N m.
    block : float
        Block length (s) for the block means.
    rtol : float
        Relative band around the plateau value that later blocks must stay in.
    min_blocks : int
        Blocks required in the steady part; fewer gives ``t_steady = None``.

    Returns
    -------
    Plateau
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.size < 2 or block <= 0:
        return Plateau(None, float(np.mean(y)) if y.size else float("nan"), float("nan"),
                       0, block, rtol)
    idx = np.floor((t - t[0]) / block).astype(int)
    nb = int(idx.max()) + 1
    counts = np.bincount(idx, minlength=nb)
    sums = np.bincount(idx, weights=y, minlength=nb)
    # blocks with under half the typical number of samples (the tail of the
    # record) are too noisy to judge the plateau by
    full = counts >= 0.5 * np.median(counts[counts > 0])
    starts = np.arange(nb)[full] * block + t[0]
    means = sums[full] / counts[full]
    if means.size < min_blocks:
        return Plateau(None, float(means.mean()), float("nan"), int(means.size), block, rtol)
    half = means[means.size // 2:]
    ref = float(half.mean())
    # block-to-block noise from successive differences (blind to a slow trend)
    noise = float(np.std(np.diff(half), ddof=1) / np.sqrt(2.0)) if half.size > 2 else 0.0
    band = max(rtol * abs(ref), 3.0 * noise)
    inside = np.abs(means - ref) <= band
    # first block after which all blocks are inside the band
    bad = np.nonzero(~inside)[0]
    first = 0 if bad.size == 0 else int(bad[-1]) + 1
    steady = means[first:]
    if steady.size < min_blocks:
        return Plateau(None, ref, float("nan"), int(steady.size), block, rtol)
    # a plateau has no drift: the fitted change over the steady part stays in the band
    slope = np.polyfit(starts[first:], steady, 1)[0]
    if abs(slope) * (starts[-1] - starts[first] + block) > band:
        return Plateau(None, ref, float("nan"), int(steady.size), block, rtol)
    sem = float(steady.std(ddof=1) / np.sqrt(steady.size))
    return Plateau(float(starts[first]), float(steady.mean()), sem, int(steady.size), block, rtol)
