"""Time averaging over snapshots, with batch-means standard errors.

The linear kernel sums (:class:`dem.cg.fields.Moments`) are averaged over
snapshots and the fields derived once from the averages, so ratio fields are
averaged with the right weights: ``v = <sum m v W> / <sum m W>``, i.e. the
density-weighted mean of the snapshots' velocities, while the linear fields
(phi, rho, stresses) are the plain mean of the snapshots' fields.

Standard errors (``<name>_se``): the snapshots are cut into ``n_batches``
consecutive batches, every field is derived from each batch's averaged sums,
and ``se = std(batch values, ddof=1) / sqrt(n_batches)``.  Batches must be
long compared with the correlation time for the error to be honest; with
fewer than 2 snapshots the errors are NaN.
"""
from __future__ import annotations

import numpy as np

from rheo.core.progress import steps

from . import diagnostics
from .data import CGInputError, Snapshot, snapshot
from .fields import Moments, derive, moments
from . import kernels


def batch_se(batches, coords, per=None, **derive_kw):
    """Standard errors of every field from a list of per-batch Moments (or
    their derived fields ``per``)."""
    if len(batches) < 2:
        return None
    per = per or [derive(b, coords, **derive_kw)[0] for b in batches]
    out = {}
    for name in per[0]:
        arr = np.stack([p[name] for p in per])
        with np.errstate(invalid="ignore", divide="ignore"):
            out[name] = np.std(arr, axis=0, ddof=1) / np.sqrt(len(per))
    return out


def split_batches(items, n_batches):
    """Consecutive batches of (nearly) equal size."""
    n = len(items)
    n_batches = max(1, min(int(n_batches), n))
    bounds = np.linspace(0, n, n_batches + 1).round().astype(int)
    return [items[a:b] for a, b in zip(bounds[:-1], bounds[1:]) if b > a]


def _as_snapshots(data):
    if isinstance(data, (Snapshot, dict)):
        return [snapshot(data)]
    return [snapshot(s) for s in data]


def coarse_grain(data, coords, w, *, kernel="gaussian", cutoff=3.0, shape="sphere", normalisation="exact",
                 d=None, rho_s=None, fluctuation="particle", contact_method="line", n_sub=1,
                 n_batches=10, include=None, diagnose=True, meta=None, batches_out=None,
                 progress=False):
    """Coarse-grain one snapshot or a time series into a :class:`rheo.core.profile.Profile`.

    Parameters
    ----------
    data : Snapshot, dict, or iterable of them
        Snapshots (see :func:`dem.cg.data.snapshot`); an iterable is consumed
        once, snapshot by snapshot.
    coords : Radial, Slab, RZ or XYZ
        Coordinate system and grid.
    w : float
        Kernel width (m); the seed uses one grain diameter.
    kernel : str or Kernel class
        A name of :data:`dem.cg.kernels.KERNELS` ("gaussian", the default and
        the seed's, or "lucy").
    cutoff : float
        Cutoff in units of ``w`` (default 3).
    shape, normalisation : str
        Kernel cutoff region and normalisation (see :mod:`dem.cg.kernels`).
    d, rho_s : float, optional
        Grain diameter (m) and density (kg/m^3) for ``I`` and ``F``; default
        from the grains counted.
    fluctuation, contact_method, n_sub :
        See :func:`dem.cg.fields.moments`.
    n_batches : int
        Batches for the standard errors.
    include : callable, optional
        ``include(snapshot) -> bool array`` to filter grains (e.g. by type).
    diagnose : bool
        Add mass and torque balance to the metadata.
    meta : dict, optional
        Extra metadata.
    batches_out : list, optional
        If given, the per-batch field dicts are appended to it (for
        bootstrap intervals over the snapshots downstream).
    progress : bool
        Show progress over the snapshots on stderr (:mod:`rheo.core.progress`).

    Returns
    -------
    Profile
        Fields with ``<name>_se`` columns; metadata lists the method and
        the balance diagnostics.
    """
    from rheo.core.profile import Profile
    snaps = [data] if isinstance(data, (Snapshot, dict)) else data
    kernel = kernels.make(kernel, w, cutoff, dim=coords.dim, shape=shape, normalisation=normalisation)
    moms = []
    for n_done, raw in enumerate(steps(snaps, "coarse-graining snapshots", quiet=not progress)):
        snap = snapshot(raw)
        coords = coords.resolve(snap)
        inc = include(snap) if include is not None else None
        moms.append(moments(snap, coords, kernel, fluctuation=fluctuation,
                            contact_method=contact_method, n_sub=n_sub, include=inc,
                            check_mass=diagnose and n_done == 0))
    if not moms:
        raise ValueError("no snapshots to coarse-grain")
    kinds = [set(m.sums) for m in moms]
    if any(k != kinds[0] for k in kinds):
        odd = next(i for i, k in enumerate(kinds) if k != kinds[0])
        lacks = sorted(kinds[0] ^ kinds[odd])
        raise CGInputError(f"snapshot {odd + 1} of {len(moms)} differs from the first in "
                           f"{', '.join(lacks)} (sc: contact stress): an empty contact dump? "
                           "Give every snapshot its contacts, or none (--contact-method none)")
    mass0 = moms[0].info["mass_in_domain"] / moms[0].info["mass"] - 1 if diagnose else None
    mean = Moments.mean(moms)
    dkw = {"d": d, "rho_s": rho_s}
    if d is None:
        dkw["d"] = mean.info["diameter_sum"] / mean.info["n_particles"]
    if rho_s is None:
        dkw["rho_s"] = mean.info["mass"] / mean.info["volume"]
    fields, units = derive(mean, coords, **dkw)
    batches = [Moments.mean(b) for b in split_batches(moms, n_batches)]
    per = [derive(b, coords, **dkw)[0] for b in batches] if len(batches) > 1 else None
    se = batch_se(batches, coords, per, **dkw)
    if batches_out is not None and per is not None:
        batches_out.extend(per)
    out = dict(fields)
    for name, arr in fields.items():
        out[f"{name}_se"] = se[name] if se is not None else np.full(arr.shape, np.nan)
        units[f"{name}_se"] = units[name]
    info = {
        "method": ("coarse-graining (Weinhart Gaussian kernel)" if kernel.name == "gaussian"
                   else f"coarse-graining ({kernel.name} kernel)"),
        "coords": type(coords).__name__, "mode": coords.mode, "w": w, "cutoff_c": kernel.c,
        "kernel": repr(kernel), "walls": _walls_meta(coords.walls),
        "fluctuation": fluctuation, "contact_method": contact_method, "n_sub": n_sub,
        "n_snapshots": len(moms), "n_batches": len(batches) if se is not None else 0,
        "d": dkw["d"], "rho_s": dkw["rho_s"],
        "grains_per_snapshot": mean.info["n_particles"],
        "contacts_per_snapshot": mean.info.get("n_contacts", 0.0),
    }
    if getattr(coords, "z_range", None) is not None:
        info["z_range"] = list(coords.z_range)
    if diagnose:
        info["diagnostics"] = diagnostics.summary(mean, coords, kernel, fields)
        if mass0 is not None and np.isfinite(mass0):
            info["diagnostics"]["mass_kernel_rel_err"] = mass0      # first snapshot, exact integral
    info.update(meta or {})
    return Profile(coords=coords.grid, fields=out, units=units, meta=info)


def batches_profile(prof, batches):
    """The per-batch fields of a radial profile (``batches_out`` of
    :func:`coarse_grain`) as one Profile on the grid (batch, r), as
    ``cg_batches.csv``: ``rheo validate`` bootstraps over its batches."""
    from rheo.core.profile import Profile
    r = prof.r
    flat = {k: np.concatenate([b[k] for b in batches]) for k in batches[0]}
    return Profile({"batch": np.repeat(np.arange(len(batches)), r.size), "r": np.tile(r, len(batches))},
                   flat, units={k: prof.units[k] for k in flat},
                   meta={**{k: v for k, v in prof.meta.items() if k not in ("command", "versions")},
                         "what": "fields per batch of consecutive snapshots", "n_batches": len(batches)})


def _walls_meta(walls):
    if walls and not isinstance(walls[0], (tuple, list)):
        walls = (walls,)
    return [[None if v is None else float(v) for v in pair] for pair in walls]


def time_average(snapshots, coords, w, **kw):
    """Alias of :func:`coarse_grain` for a sequence of snapshots."""
    return coarse_grain(list(snapshots), coords, w, **kw)


def w_scan(data, coords, d, factors=(0.5, 1.0, 1.5), fields=("phi", "v", "omega", "gammadot", "p",
                                                              "tau", "mu", "T", "I"), **kw):
    """Coarse-grain the same data at ``w = factor * d``.

    Parameters
    ----------
    data : snapshots (list), as for :func:`dem.cg.average.coarse_grain`
    coords : coordinate system
    d : float
        Grain diameter (m).
    factors : widths in units of ``d``.
    fields : fields to compare.
    **kw : passed to :func:`dem.cg.average.coarse_grain`.

    Returns
    -------
    profiles : dict factor -> Profile
    table : dict field -> max relative change from the ``w = d`` profile over
        the bulk bins (farther than the largest cutoff from the walls).
    """
    data = list(data)
    profiles = {f: coarse_grain(data, coords, f * d, diagnose=False, **kw) for f in factors}
    ref = profiles[1.0] if 1.0 in profiles else profiles[factors[len(factors) // 2]]
    kmax = kernels.make(kw.get("kernel", "gaussian"), max(factors) * d, kw.get("cutoff", 3.0))
    bulk = diagnostics.bulk_bins(coords, kmax).reshape(coords.shape) if coords.dim == 1 else None
    table = {}
    for name in fields:
        if name not in ref.fields:
            continue
        base = ref[name] if bulk is None else ref[name][bulk]
        scale = np.nanmax(np.abs(base))
        worst = 0.0
        for f, prof in profiles.items():
            other = prof[name] if bulk is None else prof[name][bulk]
            with np.errstate(invalid="ignore"):
                worst = max(worst, float(np.nanmax(np.abs(other - base)) / scale) if scale > 0 else 0.0)
        table[name] = worst
    return profiles, table
