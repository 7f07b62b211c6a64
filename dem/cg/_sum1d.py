"""Sums of a 1D kernel (or its primitives) over many nodes at a few probes.

``band_sums(kernel, probes, q, Q, prims)`` returns, for each primitive name,

    S[j, :] = sum_i prim(probes[j] - q[i]) * Q[i, :]

Two engines give the same sums to round-off:

* ``jit`` (default, :mod:`dem.cg._jit1d`, numba): nodes are binned on a fine
  grid with their Taylor moments (truncation ~1e-20 of the kernel's peak);
  no ``exp``/``erf`` per (node, probe) pair, about 9 multiply-adds per node
  and weight column.  Pair-by-pair sums when there are few nodes.  It
  declines (and the numpy engine runs) for non-finite positions or a moment
  table over ``_jit1d.MAX_TABLE`` doubles.
* ``numpy`` (``RHEO_CG_ENGINE=numpy``, or numba missing): nodes are sorted
  once and processed in blocks; each block only meets the probes within the
  cutoff of its nodes (a dense ``exp``/``erf`` tile and one BLAS product per
  block).  The primitives that do not vanish beyond the cutoff (``G``: 1
  above ``c``; ``H``: ``x`` above ``c``) get the contribution of far blocks
  through prefix sums, so the work stays proportional to the number of
  (node, probe) pairs within the cutoff.

Primitive names: ``W`` (kernel), ``dW`` (derivative with respect to the probe
position), ``d2W`` (second derivative), ``G`` (integral of W, the CDF),
``H`` (integral of G).
"""
from __future__ import annotations

import os

import numpy as np


_TILE = 1 << 15          # target number of (probe, node) pairs per block
#: worker threads for the numpy engine's block loop (numpy releases the GIL in
#: its loops); set from the environment variable RHEO_CG_THREADS (default 1).
THREADS = int(os.environ.get("RHEO_CG_THREADS", "1"))
#: "jit" (default): the compiled Taylor-moment engine of :mod:`dem.cg._jit1d`
#: (numba); "numpy": the tile engine below.  From RHEO_CG_ENGINE.
ENGINE = os.environ.get("RHEO_CG_ENGINE", "jit")


def use_jit() -> bool:
    """Whether the compiled engine is selected and numba can be imported
    (without numba: a warning, then the numpy engine)."""
    global ENGINE
    if ENGINE != "jit":
        return False
    try:
        import numba  # noqa: F401
    except ImportError:
        import warnings
        warnings.warn("numba is not installed: dem.cg uses its (slower) numpy engine",
                      RuntimeWarning, stacklevel=2)
        ENGINE = "numpy"
        return False
    return True


def band_sums(kernel, probes, q, Q, prims, *, presorted=False):
    """Kernel sums at probes (see module doc).

    Parameters
    ----------
    kernel : Gaussian
        1D kernel.
    probes : array (P,)
        Probe positions (m), any order.
    q : array (n,)
        Node positions (m).
    Q : array (n, m)
        Node weights.
    prims : iterable of str
        Primitive names (``W``, ``dW``, ``d2W``, ``G``, ``H``).
    presorted : bool
        ``q`` is already sorted ascending (skips a sort).

    Returns
    -------
    dict
        name -> array (P, m).
    """
    prims = tuple(prims)
    bad = set(prims) - {"W", "dW", "d2W", "G", "H"}
    if bad:
        raise ValueError(f"unknown kernel primitive(s) {sorted(bad)}")
    probes = np.asarray(probes, float)
    q = np.asarray(q, float)
    Q = np.asarray(Q, float)
    if Q.ndim == 1:
        Q = Q[:, None]
    P, m = probes.size, Q.shape[1]
    if q.size == 0 or P == 0:
        return {p: np.zeros((P, m)) for p in prims}
    if use_jit():
        res = _jit_sums(kernel, probes, q, Q, prims)
        if res is not None:
            return res
    return _numpy_sums(kernel, probes, q, Q, prims, presorted)


def _jit_sums(kernel, probes, q, Q, prims):
    """The compiled engine (:mod:`dem.cg._jit1d`); None if it declines
    (non-finite positions, or a moment table too large for the spread of the
    nodes and probes)."""
    args = kernel.jit_args()
    if args is None or not (np.isfinite(q).all() and np.isfinite(probes).all()):
        return None
    from . import _jit1d
    codes = np.array([_jit1d.CODES[p] for p in prims], np.int64)
    trans = not Q.flags.c_contiguous and Q.T.flags.c_contiguous    # (m, n) rows: no copy
    Qc = Q.T if trans else np.ascontiguousarray(Q)
    out = _jit1d.sums(np.ascontiguousarray(probes), np.ascontiguousarray(q), Qc, trans, codes, *args)
    if out is None:
        return None
    return {p: out[i] for i, p in enumerate(prims)}


def _numpy_sums(kernel, probes, q, Q, prims, presorted=False):
    """The numpy engine: dense exp/erf tiles and BLAS products per node block."""
    P, m = probes.size, Q.shape[1]
    out = {p: np.zeros((P, m)) for p in prims}
    if not presorted and not (q.size < 2 or bool(np.all(q[1:] >= q[:-1]))):
        order = np.argsort(q)
        q, Q = q[order], Q[order]
    porder = np.argsort(probes, kind="stable")
    ps = probes[porder]
    need_erf = "G" in prims or "H" in prims
    n = q.size
    block = max(32, _TILE // max(P, 1))
    starts = list(range(0, n, block))
    nthreads = max(1, min(int(THREADS), len(starts)))

    def work(chunk):
        acc = {p: np.zeros((P, m)) for p in prims}
        tG = np.zeros((P + 1, m)) if need_erf else None
        tH = np.zeros((P + 1, m)) if "H" in prims else None
        for i0 in chunk:
            _block(i0, min(n, i0 + block), q, Q, ps, P, prims, kernel, acc, tG, tH, need_erf)
        return acc, tG, tH

    if nthreads == 1:
        parts = [work(starts)]
    else:
        from concurrent.futures import ThreadPoolExecutor
        chunks = [starts[k::nthreads] for k in range(nthreads)]
        with ThreadPoolExecutor(nthreads) as ex:
            parts = list(ex.map(work, chunks))
    sorted_out = parts[0][0]
    tail_G, tail_H = parts[0][1], parts[0][2]
    for acc, tG, tH in parts[1:]:
        for p in prims:
            sorted_out[p] += acc[p]
        if tG is not None:
            tail_G += tG
        if tH is not None:
            tail_H += tH
    if need_erf:
        cg = np.cumsum(tail_G[:P], axis=0)
        if "G" in prims:
            sorted_out["G"] += cg
        if "H" in prims:
            sorted_out["H"] += ps[:, None] * cg - np.cumsum(tail_H[:P], axis=0)
    for p in prims:
        out[p][porder] = sorted_out[p]
    return out


def _block(i0, i1, q, Q, ps, P, prims, kernel, out, tail_G, tail_H, need_erf):
    """Add the contribution of the sorted nodes i0:i1 to the probe sums
    (the kernel's :meth:`~dem.cg.kernels.Kernel.primitives` on the tile)."""
    c = kernel.c
    qb = q[i0:i1]
    Qb = Q[i0:i1]
    j0 = int(np.searchsorted(ps, qb[0] - c, "left"))
    j1 = int(np.searchsorted(ps, qb[-1] + c, "right"))
    if need_erf and j1 < P:
        # probes above the block's reach: x > c for every node -> G = 1, H = x
        tail_G[j1] += Qb.sum(axis=0)
        if tail_H is not None:
            tail_H[j1] += qb @ Qb
    if j1 <= j0:
        return
    x = ps[j0:j1, None] - qb[None, :]
    for name, tile in kernel.primitives(x, prims).items():
        out[name][j0:j1] += tile @ Qb
