"""Kernel sums in 2D/3D through KD-trees (scipy.spatial.cKDTree).

All (probe, node) pairs within the cutoff come from one
``sparse_distance_matrix`` call; the weights go into a sparse matrix that
multiplies the node weights.  Mirror images are image probes (one set per
combination of per-axis maps), folded back onto the grid.
"""
from __future__ import annotations

import itertools

import numpy as np
from scipy import sparse
from scipy.spatial import cKDTree

from . import _images


def image_maps(walls, reach):
    """Per-axis maps (see :mod:`dem.cg._images`) combined: list of (s (D,), t (D,))."""
    per_axis = [_images.transforms(a, b, reach) for a, b in walls]
    out = []
    for combo in itertools.product(*per_axis):
        out.append((np.array([c[0] for c in combo]), np.array([c[1] for c in combo])))
    return out


def _pairs(probes, nodes, radius, p=2.0):
    if len(probes) == 0 or len(nodes) == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    tp, tn = cKDTree(probes), cKDTree(nodes)
    coo = tp.sparse_distance_matrix(tn, radius, p=p, output_type="coo_matrix")
    return coo.row.astype(np.int64), coo.col.astype(np.int64)


def point_sums(kernel, probes, nodes, Q, walls, domain, kinds=("val",), cells=None):
    """Raw sums at probes (P, D) of nodes (n, D) with weights Q (n, m).

    ``kinds``: ``val`` -> (P, m); ``der`` -> (D, P, m) (derivative with
    respect to the probe position).  ``cells``: half-widths (D,) for exact
    cell averages (cube-cutoff kernels only; ``val`` only).
    """
    P, D = probes.shape
    m = Q.shape[1]
    out = {"val": np.zeros((P, m))}
    if "der" in kinds:
        out["der"] = np.zeros((D, P, m))
    if len(nodes) == 0:
        return out
    lo_d, hi_d = domain
    outside = float(max(0.0, np.max(lo_d - nodes.min(axis=0)), np.max(nodes.max(axis=0) - hi_d)))
    half = 0.0 if cells is None else float(np.max(cells))
    reach = kernel.c + outside + 2 * half
    maps = image_maps(walls, reach)
    img, back, sgn = [], [], []
    for s, t in maps:
        x = probes * s + t
        keep = np.all((x > lo_d - reach) & (x < hi_d + reach), axis=1)
        img.append(x[keep])
        back.append(np.flatnonzero(keep))
        sgn.append(np.repeat(s[None, :], keep.sum(), axis=0))
    img, back, sgn = np.concatenate(img), np.concatenate(back), np.concatenate(sgn)
    if cells is None:
        i, j = _pairs(img, nodes, kernel.c, p=np.inf if kernel.shape == "cube" else 2.0)
        dx = img[i] - nodes[j]
        w = kernel.value(dx)
    else:
        if kernel.shape != "cube":
            raise ValueError("cell averages need a cube-cutoff kernel (separable)")
        i, j = _pairs(img, nodes, kernel.c + half, p=np.inf)
        dx = img[i] - nodes[j]
        w = np.ones(len(i))
        for a in range(D):
            w *= (kernel_cdf_1d(kernel, dx[:, a] + cells[a]) - kernel_cdf_1d(kernel, dx[:, a] - cells[a]))
            w /= 2 * cells[a]
    S = sparse.csr_matrix((w, (i, j)), shape=(len(img), len(nodes)))
    np.add.at(out["val"], back, S @ Q)
    if "der" in kinds:
        if cells is not None:
            raise ValueError("derivatives are not available for cell averages")
        grad = kernel.gradient(dx)
        for a in range(D):
            Sa = sparse.csr_matrix((grad[:, a], (i, j)), shape=(len(img), len(nodes)))
            np.add.at(out["der"][a], back, (Sa @ Q) * sgn[:, a:a + 1])
    return out


def kernel_cdf_1d(kernel, x):
    """CDF of the 1D factor of a cube-cutoff kernel (its per-axis normalisation)."""
    return kernel.cdf(x)


def segment_sums(kernel, probes, qa, qb, Q, walls, domain):
    """Raw line-integral sums at probes: sum_c Q_c int_0^1 W(x - qa_c - s (qb_c - qa_c)) ds."""
    P, D = probes.shape
    out = np.zeros((P, Q.shape[1]))
    if len(qa) == 0:
        return out
    lo_d, hi_d = domain
    allq = np.concatenate([qa, qb])
    outside = float(max(0.0, np.max(lo_d - allq.min(axis=0)), np.max(allq.max(axis=0) - hi_d)))
    reach = kernel.c + outside
    half = 0.5 * float(np.sqrt(((qb - qa) ** 2).sum(axis=1)).max())
    mid = 0.5 * (qa + qb)
    for s, t in image_maps(walls, reach):
        x = probes * s + t
        keep = np.all((x > lo_d - reach) & (x < hi_d + reach), axis=1)
        if not keep.any():
            continue
        xi = x[keep]
        i, j = _pairs(xi, mid, kernel.c * (np.sqrt(D) if kernel.shape == "cube" else 1.0) + half)
        w = kernel.segment(xi[i] - qa[j], qb[j] - qa[j])
        S = sparse.csr_matrix((w, (i, j)), shape=(len(xi), len(qa)))
        np.add.at(out, np.flatnonzero(keep), S @ Q)
    return out
