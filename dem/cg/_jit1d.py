r"""Compiled (numba) kernels of the 1D coordinate systems.

Kernel sums -- ``band_sums(ps, q, Q, trans, codes, w, c, V, Z, max_table)``
computes, like :func:`dem.cg._sum1d.band_sums`,

    S[k, j, :] = sum_i prim_k(ps[j] - q[i]) * Q[i, :]

(``Q`` is (n, m), or (m, n) with ``trans``) without evaluating a
transcendental function per (probe, node) pair.  The nodes are binned on a
fine grid ``g_l`` of spacing ``dx = sqrt2 w / 64``; node ``i`` sits at
``q_i = g_l + dx t_i`` with ``|t_i| <= 1/2``, and each cell stores the moments
``R[l, :, n] = sum_i t_i^n Q_i`` (``n < NMOM = 9``).  Every primitive is
smooth inside the cutoff, so for a cell whose nodes all lie inside it

    sum_i prim(y - dx t_i) Q_i = sum_n a_n(y) R[l, :, n],     y = p_j - g_l,

with ``a_n`` the Taylor coefficients of the primitive at ``y`` in the
variable ``t`` (Hermite recurrence of ``exp(-u^2)``; one ``exp``, and for
``G``/``H`` one ``erf``, per (probe, cell)).  The truncation error is below
``1.1 sqrt(2^9 / 9!) (1/128)^9 ~ 4e-21`` of the kernel's peak value, far
below round-off.  The one or two cells per probe and side that straddle the
cutoff (``W`` jumps there, ``G`` and ``H`` have kinks) are summed node by node
with the exact formulas of :mod:`dem.cg._sum1d`; cells wholly beyond ``+c``
contribute through prefix sums (``G = 1``, ``H = x``), cells below ``-c``
nothing.  Work: ``NMOM * m`` multiply-adds per node plus
``P * (2 c / dx) * NMOM * m`` for the probes, however many probes each node
sees.  :func:`direct_sums` sums pair by pair (for few nodes); :func:`sums`
picks the cheaper.

Fused front ends of :func:`dem.cg.fields.moments`: :func:`grain_columns`
(selection, local frame, weight columns), :func:`fluctuation_weights`
(fluctuations about the interpolated mean), :func:`contact_segments`
(branch clipping, shared nodes, rotated tensors, line-integral coefficients).

All arithmetic is float64 with ``fastmath=False``; ``cache=True`` stores the
machine code next to this file (``__pycache__``) after the first compile.
This module is imported on first use only (``import dem.cg`` does not load
numba).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

NMOM = 9                        # moments t^0 .. t^8 (unrolled in band_sums)
TAU = 1.0 / 64.0                # cell width in units of sqrt(2) w
#: largest moment table (doubles) before falling back to the numpy engine
MAX_TABLE = 1 << 24

_SQRT2 = math.sqrt(2.0)
_SQRT2PI = math.sqrt(2.0 * math.pi)
W_, DW_, D2W_, G_, H_ = 0, 1, 2, 3, 4
CODES = {"W": W_, "dW": DW_, "d2W": D2W_, "G": G_, "H": H_}


@njit(cache=True)
def _direct(x, code, w, c, V, Z, k2, h_c, phi_lo):
    """Exact value of primitive ``code`` at offset ``x`` (as in _sum1d)."""
    if code <= D2W_:
        if abs(x) >= c:
            return 0.0
        e = math.exp(-k2 * x * x) * (1.0 / V)
        if code == W_:
            return e
        if code == DW_:
            return -(x * e) / (w * w)
        return (x * x / w ** 4 - 1.0 / w ** 2) * e
    xc = min(max(x, -c), c)
    er = math.erf(xc * (1.0 / (_SQRT2 * w)))
    if code == G_:
        return 0.5 + (0.5 / Z) * er
    prim = xc * (0.5 + 0.5 * er) + w * math.exp(-0.5 * (xc / w) ** 2) / _SQRT2PI
    return (prim - h_c - phi_lo * (xc + c)) / Z + max(x - c, 0.0)


@njit(cache=True)
def _gh(x, w, c, Z, h_c, phi_lo, erfc_c):
    """``G(x)`` and ``H(x)`` for ``|x| <= c``.  Below 0, ``G`` is taken from
    ``erfc`` (``(erfc(|u|) - erfc(u_c)) / 2Z``): near ``-c`` it is small and
    enters ``H(x - dx t)`` through ``dx G``, so its absolute error must be
    that of ``H``'s closed form, not ``1e-16``."""
    u = x * (1.0 / (_SQRT2 * w))
    er = math.erf(u)
    prim = x * (0.5 + 0.5 * er) + w * math.exp(-0.5 * (x / w) ** 2) / _SQRT2PI
    if x < 0.0:
        G = (math.erfc(-u) - erfc_c) * (0.5 / Z)
    else:
        G = 0.5 + (0.5 / Z) * er
    return G, (prim - h_c - phi_lo * (x + c)) / Z


@njit(cache=True)
def _add(s, e, x):
    """Compensated sum (TwoSum): ``s + x`` and the running error ``e``.
    Sums of many near-equal terms (equal grain masses) would otherwise round
    in one direction."""
    t = s + x
    bp = t - s
    return t, e + ((s - (t - bp)) + (x - bp))


@njit(cache=True)
def band_sums(ps, q, Q, trans, codes, w, c, V, Z, max_table):
    """Kernel sums (see module doc).

    Returns ``(out (len(codes), P, m), ok)``; ``ok`` is False (and ``out``
    zero) when the moment table would exceed :data:`MAX_TABLE` doubles.
    """
    P = ps.size
    n = q.size
    m = Q.shape[0] if trans else Q.shape[1]
    nk = codes.size
    out = np.zeros((nk, P, m))
    if P == 0 or n == 0:
        return out, True
    need_tail = False
    for k in range(nk):
        if codes[k] >= G_:
            need_tail = True
    dx = _SQRT2 * w * TAU
    half = 0.5 * dx * (1.0 + 1e-9) + 1e-12 * c         # |t| <= 1/2 up to rounding
    s = 1.0 / (_SQRT2 * w)
    k2 = 0.5 / (w * w)
    phi_lo = 0.5 - 0.5 * Z
    h_c = -c * phi_lo + w * math.exp(-0.5 * (c / w) ** 2) / _SQRT2PI
    erfc_c = math.erfc(c / (_SQRT2 * w))
    lo = max(ps.min() - c - 2.0 * dx, q.min() - dx)
    hi = min(ps.max() + c + 2.0 * dx, q.max() + dx)
    Lf = (hi - lo) / dx + 2.0 if hi > lo else 1.0
    if Lf * max(m, 1) * NMOM > max_table:
        return out, False
    L = int(Lf)
    g = lo + dx * np.arange(L)
    inv_dx = 1.0 / dx
    # ---------------------------------------------------- bin the nodes
    R = np.zeros((L, m, NMOM))
    E0 = np.zeros((L, m))
    T0 = np.zeros(m)
    T1 = np.zeros(m)
    ET0 = np.zeros(m)
    ET1 = np.zeros(m)
    cell = np.empty(n, np.int64)
    start = np.zeros(L + 1, np.int64)
    for i in range(n):
        qi = q[i]
        li = int(math.floor((qi - lo) * inv_dx + 0.5))
        if li < 0:
            cell[i] = -1
            if need_tail:
                for a in range(m):
                    Qa = (Q[a, i] if trans else Q[i, a])
                    T0[a], ET0[a] = _add(T0[a], ET0[a], Qa)
                    T1[a], ET1[a] = _add(T1[a], ET1[a], qi * Qa)
            continue
        if li >= L:
            cell[i] = -1
            continue
        cell[i] = li
        start[li + 1] += 1
        t = (qi - g[li]) * inv_dx
        t2 = t * t
        t3 = t2 * t
        t4 = t2 * t2
        t5 = t4 * t
        t6 = t3 * t3
        t7 = t6 * t
        t8 = t4 * t4
        for a in range(m):
            Qa = (Q[a, i] if trans else Q[i, a])
            r = R[li, a]
            s0 = r[0] + Qa                         # TwoSum: R0 compensated (E0)
            bp = s0 - r[0]
            E0[li, a] += (r[0] - (s0 - bp)) + (Qa - bp)
            r[0] = s0
            r[1] += Qa * t
            r[2] += Qa * t2
            r[3] += Qa * t3
            r[4] += Qa * t4
            r[5] += Qa * t5
            r[6] += Qa * t6
            r[7] += Qa * t7
            r[8] += Qa * t8
    for l in range(L):
        start[l + 1] += start[l]
        for a in range(m):
            R[l, a, 0] += E0[l, a]
    perm = np.empty(start[L], np.int64)
    fill = start[:L].copy()
    for i in range(n):
        li = cell[i]
        if li >= 0:
            perm[fill[li]] = i
            fill[li] += 1
    # prefix sums for the cells beyond +c: C0 = sum Q, C1 = sum q Q of cells < l
    C0 = np.zeros((L + 1, m))
    C1 = np.zeros((L + 1, m))
    if need_tail:
        for a in range(m):
            s0, e0 = T0[a], ET0[a]
            s1, e1 = T1[a], ET1[a]
            C0[0, a] = s0 + e0
            C1[0, a] = s1 + e1
            for l in range(L):
                s0, e0 = _add(s0, e0, R[l, a, 0])
                s1, e1 = _add(s1, e1, g[l] * R[l, a, 0] + dx * R[l, a, 1])
                C0[l + 1, a] = s0 + e0
                C1[l + 1, a] = s1 + e1
    # ----------------------------------------------------------- probes
    # coef[kk, k] = F[kk, k] * beta[k + S_kk] (+ the values of G, H at y),
    # beta_k the Taylor coefficients of exp(-u^2) in t (bb[2 + k] = beta_k)
    inv_V = 1.0 / V
    F = np.zeros((nk, NMOM))
    S = np.zeros(nk, np.int64)
    for kk in range(nk):
        code = codes[kk]
        for k in range(NMOM):
            if code == W_:
                F[kk, k] = inv_V
            elif code == DW_:
                F[kk, k] = -(k + 1) * inv_V * inv_dx
                S[kk] = 1
            elif code == D2W_:
                F[kk, k] = (k + 1) * (k + 2) * inv_V * inv_dx * inv_dx
                S[kk] = 2
            elif code == G_:
                F[kk, k] = -dx * inv_V / k if k >= 1 else 0.0
                S[kk] = -1
            else:
                F[kk, k] = dx * dx * inv_V / (k * (k - 1)) if k >= 2 else 0.0
                S[kk] = -2
    rk = np.empty(NMOM + 2)
    for k in range(NMOM + 2):
        rk[k] = 1.0 / (k + 1)
    bb = np.zeros(NMOM + 4)
    coef = np.zeros((nk, NMOM))
    acc = np.zeros((nk, m, NMOM))
    big = np.zeros((nk, m))
    bige = np.zeros((nk, m))
    tau = TAU
    two_tau2 = 2.0 * tau * tau
    for j in range(P):
        p = ps[j]
        la = int(math.floor((p - c - lo) / dx)) - 1
        la = min(max(la, 0), L)
        while la < L and (p - g[la]) - half > c:     # first cell not wholly beyond +c
            la += 1
        while la > 0 and not ((p - g[la - 1]) - half > c):
            la -= 1
        lb = int(math.floor((p + c - lo) / dx)) + 1
        lb = min(max(lb, -1), L - 1)
        while lb >= 0 and (p - g[lb]) + half < -c:   # last cell not wholly below -c
            lb -= 1
        while lb < L - 1 and not ((p - g[lb + 1]) + half < -c):
            lb += 1
        acc[:] = 0.0
        big[:] = 0.0                                # the O(1) terms, compensated
        bige[:] = 0.0
        if need_tail:
            for k in range(nk):
                if codes[k] == G_:
                    for a in range(m):
                        big[k, a] = C0[la, a]
                elif codes[k] == H_:
                    for a in range(m):
                        big[k, a] = p * C0[la, a] - C1[la, a]
        for l in range(la, lb + 1):
            y = p - g[l]
            if y + half < c and y - half > -c:
                # interior: Taylor moments
                u = y * s
                tu = 2.0 * u * tau
                bb[2] = math.exp(-u * u)
                bb[3] = tu * bb[2]
                for k in range(1, NMOM + 1):
                    bb[k + 3] = (tu * bb[k + 2] - two_tau2 * bb[k + 1]) * rk[k]
                for kk in range(nk):
                    sh = 2 + S[kk]
                    for k in range(NMOM):
                        coef[kk, k] = F[kk, k] * bb[k + sh]
                    if codes[kk] >= G_:
                        Gy, Hy = _gh(y, w, c, Z, h_c, phi_lo, erfc_c)
                        if codes[kk] == G_:
                            coef[kk, 0] = Gy
                        else:
                            coef[kk, 0] = Hy
                            coef[kk, 1] = -dx * Gy
                for kk in range(nk):
                    for a in range(m):
                        big[kk, a], bige[kk, a] = _add(big[kk, a], bige[kk, a],
                                                       coef[kk, 0] * R[l, a, 0])
                        for k in range(1, NMOM):
                            acc[kk, a, k] += coef[kk, k] * R[l, a, k]
            else:
                # straddles the cutoff: node by node, exact formulas
                for ii in range(start[l], start[l + 1]):
                    i = perm[ii]
                    x = p - q[i]
                    for kk in range(nk):
                        v = _direct(x, codes[kk], w, c, V, Z, k2, h_c, phi_lo)
                        if v != 0.0:
                            for a in range(m):
                                big[kk, a], bige[kk, a] = _add(
                                    big[kk, a], bige[kk, a], v * (Q[a, i] if trans else Q[i, a]))
        for kk in range(nk):
            for a in range(m):
                tot = 0.0
                for k in range(NMOM - 1, 0, -1):
                    tot += acc[kk, a, k]
                out[kk, j, a] = big[kk, a] + (bige[kk, a] + tot)
    return out, True


# ------------------------------------------------------------------ contacts
@njit(cache=True)
def _qcoord(x, y, z, kind, cx, cy, axis):
    if kind == 0:
        dx, dy = x - cx, y - cy
        return math.sqrt(dx * dx + dy * dy)
    if axis == 0:
        return x
    if axis == 1:
        return y
    return z


@njit(cache=True)
def _wall_crossing(x1, y1, zz1, x2, y2, zz2, q1, q2, bound, kind, cx, cy, axis):
    """Branch parameter ``s`` in [0, 1] where the kernel coordinate of
    ``X1 + s (X2 - X1)`` equals ``bound``, for a branch with one end on each
    side of it.  Radial: the root of ``|X_xy(s)|^2 = bound^2`` (a convex
    quadratic in ``s``, so exactly one root lies between the ends)."""
    if kind != 0:
        return (bound - q1) / (q2 - q1)
    ax, ay = x1 - cx, y1 - cy
    ex, ey = x2 - x1, y2 - y1
    a = ex * ex + ey * ey
    b = 2.0 * (ax * ex + ay * ey)
    c = ax * ax + ay * ay - bound * bound
    disc = math.sqrt(max(b * b - 4.0 * a * c, 0.0))
    s = (-b + disc) / (2.0 * a) if q2 > q1 else (-b - disc) / (2.0 * a)
    return min(1.0, max(0.0, s))


@njit(cache=True)
def _grain_node(slot, qnode, k, q, nn):
    """The node of grain slot ``k`` at coordinate ``q``: shared by every
    segment ending at that grain centre, new if the slot is empty or holds
    another coordinate.  Returns (node, next free node)."""
    node = slot[k]
    if node < 0:
        slot[k] = nn
    elif qnode[node] == q:
        return node, nn
    qnode[nn] = q
    return nn, nn + 1


@njit(cache=True)
def contact_segments(X1, X2, f, wall, id1, id2, id_lo, n_ids, kind, cx, cy, axis, z0, z1,
                     d_lo, d_hi, small_tol):
    r"""Branch line integrals of 1D coordinate systems, reduced to node coefficients.

    The fused form of :func:`dem.cg.fields.contact_line_sums` (one segment
    per branch) followed by the gathering of :meth:`dem.cg.coords._Line.segment_sums`:
    contacts are clipped to the slab (``kind`` 0, radial: ``z0 <= z < z1``),
    dropped when both ends lie outside ``[d_lo, d_hi]`` and cut at the wall
    when one end lies behind it (:func:`_wall_crossing`), their ends are
    shared by grain id (``id1``/``id2`` - ``id_lo`` index a table of
    ``n_ids`` slots; ``n_ids = 0``: no ids) and the tensor ``f (x) e``
    (``e = x2 - x1``) is rotated to the frame at the branch midpoint
    (``kind`` 0) and weighted by the part of the branch kept.

    Returns ``(qn, coef, qm, Qs)``: the closed form ``sum_n coef_n G(x - qn_n)``
    for the branches whose ends differ by ``|delta| >= small_tol`` (nodes met
    only by the others keep zero coefficients), and the
    midpoints ``qm`` with weights ``Qs = [T, T delta^2 / 24]`` of the others
    (midpoint rule, ``W + D^2/24 W''``).
    """
    nc = X1.shape[0]
    s_lo = np.zeros(nc)
    s_hi = np.ones(nc)
    ia = np.full(nc, -1, np.int64)
    ib = np.full(nc, -1, np.int64)
    qnode = np.empty(2 * nc)
    slot = np.full(n_ids, -1, np.int64)
    nn = 0
    n_small = 0
    for c in range(nc):
        x1, y1, zz1 = X1[c, 0], X1[c, 1], X1[c, 2]
        x2, y2, zz2 = X2[c, 0], X2[c, 1], X2[c, 2]
        q1 = _qcoord(x1, y1, zz1, kind, cx, cy, axis)
        q2 = _qcoord(x2, y2, zz2, kind, cx, cy, axis)
        lo_c, hi_c = 0.0, 1.0
        if kind == 0 and not (zz1 >= z0 and zz1 < z1 and zz2 >= z0 and zz2 < z1):
            dz = zz2 - zz1
            if abs(dz) < 1e-300:
                inside = zz1 >= z0 and zz1 < z1
                lo_c = 0.0 if inside else 1.0
                hi_c = 1.0 if inside else 0.0
            else:
                sa = (z0 - zz1) / dz
                sb = (z1 - zz1) / dz
                lo_c = max(0.0, min(sa, sb))
                hi_c = min(1.0, max(sa, sb))
        in1 = q1 >= d_lo and q1 <= d_hi
        in2 = q2 >= d_lo and q2 <= d_hi
        if not (in1 or in2):
            continue
        # a branch reaching behind a mirror wall ends at the wall: its part
        # behind it would be counted twice by the mirror image
        if in1 and not in2:
            bound = d_lo if q2 < d_lo else d_hi
            hi_c = min(hi_c, _wall_crossing(x1, y1, zz1, x2, y2, zz2, q1, q2, bound,
                                            kind, cx, cy, axis))
        elif in2 and not in1:
            bound = d_lo if q1 < d_lo else d_hi
            lo_c = max(lo_c, _wall_crossing(x1, y1, zz1, x2, y2, zz2, q1, q2, bound,
                                            kind, cx, cy, axis))
        if not hi_c > lo_c:
            continue
        s_lo[c] = lo_c
        s_hi[c] = hi_c
        clipped = lo_c > 0.0 or hi_c < 1.0
        # end 1
        shared = n_ids > 0 and not clipped
        if shared:
            node, nn = _grain_node(slot, qnode, id1[c] - id_lo, q1, nn)
        else:
            if lo_c == 0.0:
                qa = q1
            else:
                ex, ey, ez = x2 - x1, y2 - y1, zz2 - zz1
                qa = _qcoord(x1 + lo_c * ex, y1 + lo_c * ey, zz1 + lo_c * ez, kind, cx, cy, axis)
            node = nn
            qnode[nn] = qa
            nn += 1
        ia[c] = node
        # end 2
        if shared and not wall[c]:
            node, nn = _grain_node(slot, qnode, id2[c] - id_lo, q2, nn)
        else:
            if hi_c == 1.0:
                qb = q2
            else:
                ex, ey, ez = x2 - x1, y2 - y1, zz2 - zz1
                qb = _qcoord(x1 + hi_c * ex, y1 + hi_c * ey, zz1 + hi_c * ez, kind, cx, cy, axis)
            node = nn
            qnode[nn] = qb
            nn += 1
        ib[c] = node
        if abs(qnode[ib[c]] - qnode[ia[c]]) < small_tol:
            n_small += 1
    qn = qnode[:nn]
    coef = np.zeros((nn, 9))
    qm = np.empty(n_small)
    Qs = np.empty((n_small, 18))
    T = np.empty(9)
    js = 0
    for c in range(nc):
        a_ = ia[c]
        if a_ < 0:
            continue
        b_ = ib[c]
        ex, ey, ez = X2[c, 0] - X1[c, 0], X2[c, 1] - X1[c, 1], X2[c, 2] - X1[c, 2]
        fx, fy, fz = f[c, 0], f[c, 1], f[c, 2]
        wgt = s_hi[c] - s_lo[c]
        if kind == 0:
            sm = 0.5 * (s_lo[c] + s_hi[c])
            mx = X1[c, 0] + sm * ex - cx
            my = X1[c, 1] + sm * ey - cy
            r = math.sqrt(mx * mx + my * my)
            if r > 0:
                co, si = mx / r, my / r
            else:
                co, si = 1.0, 0.0
            f0, f1 = co * fx + si * fy, co * fy - si * fx
            e0, e1 = co * ex + si * ey, co * ey - si * ex
        else:
            f0, f1, e0, e1 = fx, fy, ex, ey
        f0 *= wgt
        f1 *= wgt
        f2 = fz * wgt
        T[0], T[1], T[2] = f0 * e0, f0 * e1, f0 * ez
        T[3], T[4], T[5] = f1 * e0, f1 * e1, f1 * ez
        T[6], T[7], T[8] = f2 * e0, f2 * e1, f2 * ez
        delta = qn[b_] - qn[a_]
        if abs(delta) < small_tol:
            qm[js] = 0.5 * (qn[a_] + qn[b_])
            d2 = delta * delta / 24.0
            for k in range(9):
                Qs[js, k] = T[k]
                Qs[js, 9 + k] = T[k] * d2
            js += 1
        else:
            inv = 1.0 / delta
            for k in range(9):
                v = inv * T[k]
                coef[a_, k] += v
                coef[b_, k] -= v
    return qn, coef, qm, Qs


@njit(cache=True)
def scatter_segments(qn, ia, ib, Q, small_tol):
    """Node coefficients of :meth:`dem.cg.coords._Line.segment_sums` (see
    :func:`contact_segments`): returns ``(used nodes, coef, qm, Qs)``."""
    nc, m = Q.shape
    N = qn.size
    n_small = 0
    for c in range(nc):
        if abs(qn[ib[c]] - qn[ia[c]]) < small_tol:
            n_small += 1
    coef = np.zeros((N, m))
    used = np.zeros(N, np.bool_)
    qm = np.empty(n_small)
    Qs = np.empty((n_small, 2 * m))
    js = 0
    for c in range(nc):
        a_, b_ = ia[c], ib[c]
        delta = qn[b_] - qn[a_]
        if abs(delta) < small_tol:
            qm[js] = 0.5 * (qn[a_] + qn[b_])
            d2 = delta * delta / 24.0
            for k in range(m):
                Qs[js, k] = Q[c, k]
                Qs[js, m + k] = Q[c, k] * d2
            js += 1
        else:
            inv = 1.0 / delta
            used[a_] = True
            used[b_] = True
            for k in range(m):
                v = inv * Q[c, k]
                coef[a_, k] += v
                coef[b_, k] -= v
    idx = np.flatnonzero(used)
    return idx, coef[idx], qm, Qs


@njit(cache=True)
def direct_sums(ps, q, Q, trans, codes, w, c, V, Z):
    """Pair-by-pair kernel sums (exact formulas) for few nodes; ``ps`` sorted.

    Same result as :func:`band_sums`; probes beyond ``+c`` of a node get its
    ``G = 1``, ``H = x`` through prefix sums.  All sums compensated."""
    P = ps.size
    n = q.size
    m = Q.shape[0] if trans else Q.shape[1]
    nk = codes.size
    out = np.zeros((nk, P, m))
    err = np.zeros((nk, P, m))
    need_tail = False
    for k in range(nk):
        if codes[k] >= G_:
            need_tail = True
    k2 = 0.5 / (w * w)
    phi_lo = 0.5 - 0.5 * Z
    h_c = -c * phi_lo + w * math.exp(-0.5 * (c / w) ** 2) / _SQRT2PI
    tG = np.zeros((P + 1, m))
    tH = np.zeros((P + 1, m))
    eG = np.zeros((P + 1, m))
    eH = np.zeros((P + 1, m))
    for i in range(n):
        qi = q[i]
        j0 = np.searchsorted(ps, qi - c, "left")
        j1 = np.searchsorted(ps, qi + c, "right")
        for j in range(j0, j1):
            x = ps[j] - qi
            for kk in range(nk):
                v = _direct(x, codes[kk], w, c, V, Z, k2, h_c, phi_lo)
                if v != 0.0:
                    for a in range(m):
                        out[kk, j, a], err[kk, j, a] = _add(
                            out[kk, j, a], err[kk, j, a], v * (Q[a, i] if trans else Q[i, a]))
        if need_tail and j1 < P:
            for a in range(m):
                Qa = Q[a, i] if trans else Q[i, a]
                tG[j1, a], eG[j1, a] = _add(tG[j1, a], eG[j1, a], Qa)
                tH[j1, a], eH[j1, a] = _add(tH[j1, a], eH[j1, a], qi * Qa)
    if need_tail:
        for a in range(m):
            sG, sGe, sH, sHe = 0.0, 0.0, 0.0, 0.0
            for j in range(P):
                sG, sGe = _add(sG, sGe, tG[j, a] + eG[j, a])
                sH, sHe = _add(sH, sHe, tH[j, a] + eH[j, a])
                tG[j, a] = sG + sGe
                tH[j, a] = sH + sHe
        for kk in range(nk):
            if codes[kk] == G_:
                for j in range(P):
                    for a in range(m):
                        out[kk, j, a], err[kk, j, a] = _add(out[kk, j, a], err[kk, j, a], tG[j, a])
            elif codes[kk] == H_:
                for j in range(P):
                    for a in range(m):
                        out[kk, j, a], err[kk, j, a] = _add(out[kk, j, a], err[kk, j, a],
                                                            ps[j] * tG[j, a] - tH[j, a])
    return out + err


def sums(ps, q, Q, trans, codes, w, c, V, Z):
    """Kernel sums by the cheaper of :func:`band_sums` and :func:`direct_sums`
    (an operation count); None when neither applies (huge moment table)."""
    P, n, nk = ps.size, q.size, codes.size
    m = Q.shape[0] if trans else Q.shape[1]
    span = float(ps.max() - ps.min()) if P > 1 else 0.0
    per_node = P * min(1.0, 2.0 * c / max(span, 1e-300)) if P > 1 else 1.0
    direct = n * per_node * nk * (m + 40.0)
    cells = 2.0 * c / (_SQRT2 * w * TAU)
    grid = n * (NMOM * m + 10.0) + P * cells * (nk * NMOM * m + 40.0)
    if direct < grid:
        order = np.argsort(ps, kind="stable")
        out = direct_sums(ps[order], q, Q, trans, codes, w, c, V, Z)
        res = np.empty_like(out)
        res[:, order] = out
        return res
    out, ok = band_sums(ps, q, Q, trans, codes, w, c, V, Z, MAX_TABLE)
    return out if ok else None


# --------------------------------------------------------------- fluctuations
@njit(cache=True)
def fluctuation_weights(q, vloc, m, xp, fp, has_L):
    """``m u_a u_b`` (Voigt order) of the fluctuations about the mean field at
    the grains: ``fp`` (K, 3 or 4) the mean velocity (and angular velocity,
    ``has_L``) at the increasing ``xp``, interpolated linearly as
    :func:`numpy.interp` (constant beyond the ends; zero when ``K = 0``)."""
    n = q.size
    K = xp.size
    k = fp.shape[1]
    out = np.empty((n, 6))
    at = np.zeros(4)
    inv_h = (K - 1) / (xp[K - 1] - xp[0]) if K > 1 else 0.0
    for i in range(n):
        x = q[i]
        if K == 0:
            for a in range(k):
                at[a] = 0.0
        elif x <= xp[0]:
            for a in range(k):
                at[a] = fp[0, a]
        elif x >= xp[K - 1]:
            for a in range(k):
                at[a] = fp[K - 1, a]
        else:
            # xp[lo] <= x < xp[hi = lo + 1]: guess for an even grid, then walk
            lo = min(max(int((x - xp[0]) * inv_h), 0), K - 2)
            while xp[lo] > x:
                lo -= 1
            while xp[lo + 1] <= x:
                lo += 1
            hi = lo + 1
            for a in range(k):
                slope = (fp[hi, a] - fp[lo, a]) / (xp[hi] - xp[lo])
                at[a] = slope * (x - xp[lo]) + fp[lo, a]
        u0 = vloc[i, 0] - at[0]
        u1 = vloc[i, 1] - at[3] * x if has_L else vloc[i, 1] - at[1]
        u2 = vloc[i, 2] - at[2]
        mi = m[i]
        out[i, 0] = mi * u0 * u0
        out[i, 1] = mi * u1 * u1
        out[i, 2] = mi * u2 * u2
        out[i, 3] = mi * u0 * u1
        out[i, 4] = mi * u0 * u2
        out[i, 5] = mi * u1 * u2
    return out


# -------------------------------------------------------------------- grains
@njit(cache=True)
def grain_columns(X, V, mass, vol, stress, has_stress, include, kind, cx, cy, axis, z0, z1,
                  d_lo, d_hi, probe):
    """Grains of a 1D system and the columns of :func:`dem.cg.fields.moments`.

    Selection: kernel coordinate in ``[d_lo, d_hi]``, for ``kind`` 0 (radial)
    also ``z0 <= z < z1``, and ``include``.  Returns ``(idx, q, vloc, Qc)``:
    the selected rows, their coordinate, the velocity in the local frame
    ((r, theta, z) for kind 0) and the columns (ncols, n):
    ``m, V, m v_a`` (3), ``m v_theta / r`` (kind 0), ``m v_a v_b`` (6, Voigt
    order, ``probe``), the rotated per-grain stress (6, ``has_stress``).
    """
    N = X.shape[0]
    keep = np.zeros(N, np.bool_)
    ns = 0
    for i in range(N):
        if not include[i]:
            continue
        qi = _qcoord(X[i, 0], X[i, 1], X[i, 2], kind, cx, cy, axis)
        if qi >= d_lo and qi <= d_hi and (kind != 0 or (X[i, 2] >= z0 and X[i, 2] < z1)):
            keep[i] = True
            ns += 1
    cyl = kind == 0
    ncols = 5 + (1 if cyl else 0) + (6 if probe else 0) + (6 if has_stress else 0)
    idx = np.empty(ns, np.int64)
    q = np.empty(ns)
    vloc = np.empty((ns, 3))
    Qc = np.empty((ncols, ns))
    j = 0
    for i in range(N):
        if not keep[i]:
            continue
        idx[j] = i
        if cyl:
            dx, dy = X[i, 0] - cx, X[i, 1] - cy
            r = math.sqrt(dx * dx + dy * dy)
            if r > 0:
                co, si = dx / r, dy / r
            else:
                co, si = 1.0, 0.0
            q[j] = r
            v0 = co * V[i, 0] + si * V[i, 1]
            v1 = co * V[i, 1] - si * V[i, 0]
        else:
            r = 0.0
            co, si = 1.0, 0.0
            q[j] = X[i, axis]
            v0, v1 = V[i, 0], V[i, 1]
        v2 = V[i, 2]
        vloc[j, 0], vloc[j, 1], vloc[j, 2] = v0, v1, v2
        m = mass[i]
        Qc[0, j] = m
        Qc[1, j] = vol[i]
        Qc[2, j] = m * v0
        Qc[3, j] = m * v1
        Qc[4, j] = m * v2
        k = 5
        if cyl:
            Qc[5, j] = m * (v1 / r) if r > 0 else 0.0
            k = 6
        if probe:
            Qc[k, j] = m * v0 * v0
            Qc[k + 1, j] = m * v1 * v1
            Qc[k + 2, j] = m * v2 * v2
            Qc[k + 3, j] = m * v0 * v1
            Qc[k + 4, j] = m * v0 * v2
            Qc[k + 5, j] = m * v1 * v2
            k += 6
        if has_stress:
            xx, yy, zz = stress[i, 0], stress[i, 1], stress[i, 2]
            xy, xz, yz = stress[i, 3], stress[i, 4], stress[i, 5]
            if cyl:
                Qc[k, j] = co * co * xx + 2 * co * si * xy + si * si * yy
                Qc[k + 1, j] = si * si * xx - 2 * co * si * xy + co * co * yy
                Qc[k + 2, j] = zz
                Qc[k + 3, j] = (co * co - si * si) * xy + co * si * (yy - xx)
                Qc[k + 4, j] = co * xz + si * yz
                Qc[k + 5, j] = co * yz - si * xz
            else:
                Qc[k, j], Qc[k + 1, j], Qc[k + 2, j] = xx, yy, zz
                Qc[k + 3, j], Qc[k + 4, j], Qc[k + 5, j] = xy, xz, yz
        j += 1
    return idx, q, vloc, Qc
