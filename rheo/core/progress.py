"""Progress of long work: a tqdm bar on a terminal, whole lines in a log.

tqdm redraws its bar with carriage returns, which turn a log file into one
very long line; when stderr is not a terminal, :func:`steps` prints one line
per ``every`` seconds instead (and the last one).  Silent when ``quiet``.
"""
from __future__ import annotations

import sys
import time


def steps(items, desc: str, *, total: int | None = None, quiet: bool = False, every: float = 10.0):
    """Iterate over ``items`` showing progress on stderr (see the module doc)."""
    if quiet:
        yield from items
        return
    if total is None:
        try:
            total = len(items)
        except TypeError:
            total = None
    if sys.stderr.isatty():
        from tqdm import tqdm
        yield from tqdm(items, desc=desc, total=total, leave=False, file=sys.stderr)
        return
    t0 = last = time.monotonic()
    n = 0
    for item in items:
        yield item
        n += 1
        now = time.monotonic()
        if now - last >= every or n == total:
            of = f"/{total}" if total else ""
            print(f"{desc}: {n}{of} ({now - t0:.1f} s)", file=sys.stderr, flush=True)
            last = now


__all__ = ["steps"]
