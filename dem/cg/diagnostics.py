"""Balance diagnostics reported with every coarse-grained result.

* mass: the grains' mass against the exact integral of the CG density over
  the domain (mirror images included) and against the grid quadrature;
* torque: in a steady Couette cell without basal friction ``r^2 sigma_rtheta``
  is constant; its spread over the bins more than a cutoff from the walls;
* :func:`w_scan`: the same data at several kernel widths (seed Fig. 7.8),
  with the relative change of each field in the bulk.
"""
from __future__ import annotations

import numpy as np


def _bulk(coords, kernel):
    """Bins farther than the cutoff from both walls (1D systems), else all."""
    if coords.dim != 1:
        return np.ones(int(np.prod(coords.shape)), bool)
    x = coords.centres
    lo, hi = coords.domain()
    keep = (x - lo > kernel.c) & (hi - x > kernel.c)
    return keep if keep.sum() >= 2 else np.ones_like(keep)


def summary(mom, coords, kernel, fields):
    """Mass and torque balance of derived fields (a dict for the metadata)."""
    out = {}
    M = mom.info["mass"]
    if M > 0:
        out["mass_grains_kg"] = M
        exact = mom.info.get("mass_in_domain", float("nan"))
        if np.isfinite(exact):
            out["mass_kernel_rel_err"] = exact / M - 1.0
        if coords.dim == 1:
            rho = np.asarray(fields["rho"]).ravel()
            quad = float(np.nansum(rho * coords.jacobian() * coords.widths))
            out["mass_grid_rel_err"] = quad / M - 1.0
            out["mass_grid_rule"] = "exact bin averages" if coords.mode == "cell" else "midpoint rule"
    if coords.cylindrical and coords.dim == 1 and "sigma_rt" in fields:
        bulk = _bulk(coords, kernel)
        t = (coords.centres ** 2 * np.asarray(fields["sigma_rt"]))[bulk]
        if np.all(np.isfinite(t)) and abs(t.mean()) > 0:
            out["torque_r2_sigma_rt_mean_Pa_m2"] = float(t.mean())
            out["torque_r2_sigma_rt_rel_std"] = float(t.std() / abs(t.mean()))
            out["torque_bulk_bins"] = int(bulk.sum())
    return out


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
    from .average import coarse_grain
    from .kernels import Gaussian
    data = list(data)
    profiles = {f: coarse_grain(data, coords, f * d, diagnose=False, **kw) for f in factors}
    ref = profiles[1.0] if 1.0 in profiles else profiles[factors[len(factors) // 2]]
    kmax = Gaussian(max(factors) * d, kw.get("cutoff", 3.0))
    bulk = _bulk(coords, kmax).reshape(coords.shape) if coords.dim == 1 else None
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
