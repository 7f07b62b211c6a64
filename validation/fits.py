r"""Model fits to one coarse-grained data set (seed section 7.2.3, done with
uncertainties).

* :func:`estimate_mu_s` -- yield ratio and A from where the cooperativity
  length diverges.  Below yield g_loc = 0, so eq. 7.17 gives
  :math:`k = \nabla^2 g / g = 1/\xi^2 = (\mu_s - \mu)/(A d)^2`: linear in mu,
  zero at mu_s.  k is computed from a smoothing spline of ln g
  (:math:`k = \ell'' + \ell'^2 + \ell'/r` in the cylindrical Laplacian).
* :func:`fit_cooperative` -- A, b, mu_i against the fluidity profile.
* :func:`fit_gradient` -- b, nu_l, mu_i against the inertial-number profile.
* :func:`fit_bocquet` -- r_w, delta_B (and sqrt T0) against sqrt T;
  :func:`fit_beta` -- beta from the power law between sqrt T and the shear rate.
* :func:`fit_local` -- the local linear mu(I) law on the yielded points.

Residuals are scaled by the data maximum by default (``objective="linear"``,
the seed's choice); ``objective="log"`` fits in log space, which weighs the
tails of profiles that span two to four decades (a linear objective fits
mostly the peak).
"""
from __future__ import annotations

import numpy as np
from scipy.interpolate import UnivariateSpline

from rheo import laws as law
from rheo.core.errors import SolverError

from .data import CGData, DataError
from .fitting import Fit, FitError, attach_bootstrap, bootstrap, fit
from .models import NonlocalModel, bocquet_sqrt_T, local_fields

OBJECTIVES = ("log", "linear")
MEASURED = "measured"     # mu_i held at the data's momentum balance (fit_nonlocal, mu_i=...)
MU_I_MODES = ("measured", "fit")
TINY = 1e-300


def mean_pressure(data: CGData, mask) -> float:
    """Coarse-grained pressure averaged over the fitted region (Pa)."""
    return float(np.mean(data["p"][mask]))


def measured_mu_i(data: CGData, mask) -> float:
    """Wall stress ratio from the momentum balance: median r^2 tau over the
    region divided by r_in^2 p."""
    c = np.median(data.r[mask] ** 2 * data["tau"][mask])
    return float(c / (data.r_in**2 * mean_pressure(data, mask)))


def wall_speed(data: CGData) -> float:
    """DEM velocity at the inner wall face (linear extrapolation of the first two points)."""
    r, v = data.r, data["v"]
    return float(v[0] + (v[1] - v[0]) * (data.r_in - r[0]) / (r[1] - r[0]))


def _residual(model_vals, target, objective):
    if objective == "log":
        return np.log(np.maximum(model_vals, TINY)) - np.log(np.maximum(target, TINY))
    return (model_vals - target) / np.max(np.abs(target))


def _check_objective(objective):
    if objective not in OBJECTIVES:
        raise ValueError(f"objective = {objective!r}: allowed {', '.join(OBJECTIVES)}")


# ------------------------------------------------------------------ mu_s
def estimate_mu_s(data: CGData, mask) -> dict:
    """mu_s and A from the divergence of the cooperativity length.

    Returns mu (1), k = lap g / g (1/m^2) and xi = |k|^-1/2 (m) on the region,
    the points of the sub-yield linear fit, and the estimates ``mu_s`` (zero
    of the linear fit), ``A`` (from its slope) and ``mu_cross`` (where k
    changes sign, the seed's peak of xi).
    """
    # spline over the whole gap but the wall layers (the ends of a smoothing
    # spline are poorly constrained), k evaluated from 1 d off the inner wall
    # (the yield point lies inward of the torque region) to the region's end
    x = (data.r - data.r_in) / data.d
    span = (x >= 0.5) & (data.r <= data.r_out - 0.5 * data.d)
    g_all = data["g"]
    if np.any(g_all[span] <= 0):
        raise DataError(f"{data.name}: fluidity g <= 0 inside the gap; cannot take ln g")
    se = data.se("g")[span] / g_all[span]
    good = np.isfinite(se) & (se > 0)
    w = 1.0 / np.where(good, se, np.median(se[good]) if good.any() else 1.0)
    spl = UnivariateSpline(data.r[span], np.log(g_all[span]), w=w, k=5, s=int(span.sum()))
    use = (x >= 1.0) & (data.r <= data.r[mask][-1])
    r = data.r[use]
    l1, l2 = spl.derivative(1)(r), spl.derivative(2)(r)
    k = l2 + l1**2 + l1 / r
    mu = data["mu"][use]
    out = {"mu": mu, "k": k, "xi": 1.0 / np.sqrt(np.abs(k)), "r": r, "g": data["g"][use], "lap_g": k * data["g"][use]}
    # sub-yield branch: from the first sign change (k < 0 -> k > 0, going out)
    # to the maximum of k beyond it (past which the outer wall bends k down)
    pos = np.flatnonzero((k[:-1] <= 0) & (k[1:] > 0))
    if pos.size == 0:
        raise DataError(f"{data.name}: lap g / g never changes sign in the region; no yield "
                        "point to locate (is the whole region above or below yield?)")
    i0 = pos[0] + 1
    i1 = i0 + int(np.argmax(k[i0:]))
    t = -k[i0 - 1] / (k[i0] - k[i0 - 1])
    out["mu_cross"] = float(mu[i0 - 1] + t * (mu[i0] - mu[i0 - 1]))
    sel = np.arange(i0, i1 + 1)
    out["fit_points"] = sel
    if sel.size >= 3:
        slope, icpt = np.polyfit(mu[sel], k[sel] * data.d**2, 1)
        if slope < 0:
            mu_s, A = law.creep_line_parameters(slope, icpt)
            out["mu_s"], out["A"] = float(mu_s), float(A)
    out.setdefault("mu_s", out["mu_cross"])
    return out


# ------------------------------------------------------------- nonlocal
def _nonlocal_fit(data, mask, model, names, x0, lo, hi, fixed, target_name, objective,
                  fluidity_bc, n_boot, cells=200):
    _check_objective(objective)
    p = mean_pressure(data, mask)
    # mu_i = "measured": held at the momentum balance of the data (and of each
    # bootstrap replicate, so that its error reaches the other parameters)
    measured = fixed.get("mu_i") == MEASURED
    if measured:
        fixed = {**fixed, "mu_i": measured_mu_i(data, mask)}
    nl = NonlocalModel(data, model, p, fluidity_bc=fluidity_bc, cells=cells, **fixed)
    failures = []
    held = {"mu_i": fixed["mu_i"]} if "mu_i" in fixed else {}

    def predict(x, held=held):
        try:
            vals = nl.solve(**held, **dict(zip(names, x)))[mask]
        except SolverError as err:           # e.g. gradient-expansion Newton at a bad trial point
            failures.append(str(err)[:200])
            return np.full(int(mask.sum()), np.nan)
        if nl.fe.no_flow:                    # I = 0, the trivial gradient-expansion solution
            return np.full(int(mask.sum()), np.nan)
        return vals

    def make_residual(target, held=held):
        def res(x):
            vals = predict(x, held)
            if not np.all(np.isfinite(vals)):        # push the trust region back
                return np.full(vals.size, 1e3)
            return _residual(vals, target, objective)
        return res

    target = data[target_name][mask]
    f = _multistart(model, make_residual(target), x0, lo, hi, names,
                    {**fixed, "fluidity_bc": fluidity_bc}, predict)
    f.extra.update(p=p, objective=objective, target=target_name, solver_failures=len(failures))
    f.extra["region"] = (float(data.r[mask][0]), float(data.r[mask][-1]))
    if n_boot and data.batches:
        def refit(w):
            rd = data.resampled(w)
            h = {"mu_i": measured_mu_i(rd, mask)} if measured else held
            return fit(model, make_residual(rd[target_name][mask], h), f.x, lo, hi, names)
        attach_bootstrap(f, bootstrap(refit, len(data.batches), n_boot))
    f.extra["fields"] = nl.fields(**{k: v for k, v in f.params.items() if k in nl.fe.c})
    return f


_NONLOCAL = {   # name: (start, lower, upper); mu_i bounds are relative to mu_s
    "cooperative": {"A": (0.5, 0.02, 5.0), "b": (1.0, 0.01, 100.0), "mu_i": (None, 1e-4, 2.0)},
    "gradient_expansion": {"b": (1.0, 0.01, 100.0), "nu_l": (0.2, 1e-3, 20.0), "mu_i": (None, 1e-4, 2.0)},
}


def _multistart(model, residual, x0, lo, hi, names, fixed, predict):
    """The fit from x0 and, if it does not move (a start in the no-flow
    region has a flat cost) or fails, from shifted starts; the best success
    wins, and an optimum without flow is an error."""
    x0 = np.asarray(x0, float)
    starts = [x0]
    for scale in (0.3, 3.0):             # the length / rate parameters, in turn
        x = x0.copy()
        for i, n in enumerate(names):
            if n in ("A", "nu_l"):
                x[i] = np.clip(x[i] * scale, lo[i] * 1.01, hi[i] * 0.99)
            elif n == "mu_i":
                x[i] = np.clip(x[i] + 0.05 * (scale > 1), lo[i] * 1.001, hi[i] * 0.999)
        starts.append(x)
    best, errors = None, []
    for k, x in enumerate(starts):
        try:
            f = fit(model, residual, x, lo, hi, names, fixed=fixed)
        except FitError as err:
            errors.append(err)
            continue
        moved = f.nfev > 2 and np.all(np.isfinite(predict(f.x)))
        if moved and (best is None or f.cost < best.cost):
            best = f
        if best is not None and k == 0:
            break                        # the first start worked: no need for more
    if best is None:
        if errors:
            raise FitError(str(errors[0]), on_bound=errors[0].on_bound)
        raise FitError(f"{model}: no start reached a flowing solution (tried {len(starts)} starts)")
    return best


def fit_nonlocal(data: CGData, mask, model: str, mu_s: float, *, objective="linear",
                 fluidity_bc="zero", n_boot=0, x0=None, **fixed) -> Fit:
    """Fit a nonlocal model to its CG field (cooperative: g; gradient
    expansion: I), mu_s fixed; any other parameter given in ``fixed`` (e.g.
    b = 1.5) is held too."""
    spec = _NONLOCAL[model]
    if fixed.get("mu_i") == "fit":
        fixed = {k: v for k, v in fixed.items() if k != "mu_i"}
    names = [n for n in spec if n not in fixed]
    mu_i0 = max(measured_mu_i(data, mask), mu_s + 0.02)
    start = [mu_i0 if n == "mu_i" else spec[n][0] for n in names]
    lo = [mu_s + spec[n][1] if n == "mu_i" else spec[n][1] for n in names]
    hi = [spec[n][2] for n in names]
    return _nonlocal_fit(data, mask, model, names, start if x0 is None else x0, lo, hi,
                         {"mu_s": mu_s, **fixed}, "g" if model == "cooperative" else "I",
                         objective, fluidity_bc, n_boot)


def fit_cooperative(data: CGData, mask, mu_s: float, **kw) -> Fit:
    """Fit A, b, mu_i of the cooperative model to the CG fluidity (mu_s fixed)."""
    return fit_nonlocal(data, mask, "cooperative", mu_s, **kw)


def fit_gradient(data: CGData, mask, mu_s: float, **kw) -> Fit:
    """Fit b, nu_l, mu_i of the gradient expansion to the CG inertial number (mu_s fixed)."""
    return fit_nonlocal(data, mask, "gradient_expansion", mu_s, **kw)


def cost_profile(data: CGData, mask, model: str, mu_s: float, name: str, values, **kw) -> list:
    """Profile of the fit cost over one parameter (the others re-fitted at each
    value): flat means the data do not determine it."""
    out = []
    for val in values:
        try:
            f = fit_nonlocal(data, mask, model, mu_s, **{**kw, name: float(val)})
            out.append((float(val), f.rms))
        except FitError:
            out.append((float(val), float("nan")))
    return out


def fit_joint_cooperative(datasets, masks, mu_s: float, *, objective="linear", fluidity_bc="zero",
                          x0=None, mu_i="fit") -> Fit:
    """One (A, b) for every wall speed, with a mu_i per speed (fitted, or
    ``mu_i="measured"``: each held at its data's momentum balance)."""
    _check_objective(objective)
    if mu_i not in MU_I_MODES:
        raise ValueError(f"mu_i = {mu_i!r}: allowed {', '.join(MU_I_MODES)}")
    models = [NonlocalModel(d, "cooperative", mean_pressure(d, m), fluidity_bc=fluidity_bc, mu_s=mu_s)
              for d, m in zip(datasets, masks)]
    targets = [d["g"][m] for d, m in zip(datasets, masks)]
    meas = [measured_mu_i(d, m) for d, m in zip(datasets, masks)]
    k = len(datasets)
    free = mu_i == "fit"
    names = ["A", "b"] + ([f"mu_i[{d.name}]" for d in datasets] if free else [])

    def mus(x):
        return x[2:2 + k] if free else meas

    def res(x):
        out = []
        for nl, m, t, mi in zip(models, masks, targets, mus(x)):
            out.append(_residual(nl.solve(A=x[0], b=x[1], mu_i=mi)[m], t, objective))
        return np.concatenate(out)

    mu0 = [max(v, mu_s + 0.02) for v in meas]
    x0 = x0 if x0 is not None else [0.5, 1.0, *(mu0 if free else [])]
    fixed = {"mu_s": mu_s, "fluidity_bc": fluidity_bc}
    if not free:
        fixed.update({f"mu_i[{d.name}]": v for d, v in zip(datasets, meas)})
    f = fit("cooperative (joint)", res, x0, [0.02, 0.01] + [mu_s + 1e-4] * (k if free else 0),
            [5.0, 100.0] + [2.0] * (k if free else 0), names, fixed=fixed)
    f.extra["fields"] = {d.name: nl.fields(A=f.x[0], b=f.x[1], mu_i=mi)
                         for d, nl, mi in zip(datasets, models, mus(f.x))}
    f.extra["objective"] = objective
    return f


# --------------------------------------------------------------- Bocquet
def bocquet_region(data: CGData, mask) -> np.ndarray:
    """The Bocquet fit needs the wall layer (r < r_in + r_w) that the torque
    region leaves out: from the first point to the region's outer end."""
    return data.r <= data.r[mask][-1]


def fit_bocquet(data: CGData, mask, *, objective="linear", n_boot=0) -> Fit:
    """r_w, delta_B and sqrt T0 of the two-region temperature profile, on
    ``mask`` (use :func:`bocquet_region`: without the wall layer, r_w and
    sqrt T0 are not separately determined)."""
    _check_objective(objective)
    H = data.r_out - data.r_in

    def make_residual(T):
        target = np.sqrt(T[mask])
        return lambda x: _residual(bocquet_sqrt_T(data, *x)[mask], target, objective)

    s0 = float(np.sqrt(data["T"][0]))
    x0 = (2 * data.d, 3 * data.d, s0)
    lo, hi = (1e-3 * data.d, 0.05 * data.d, 1e-3 * s0), (H, 10 * H, 100 * s0)
    names = ["r_w", "delta_B", "sqrt_T0"]
    f = fit("bocquet", make_residual(data["T"]), x0, lo, hi, names)
    if n_boot and data.batches:
        attach_bootstrap(f, bootstrap(lambda w: fit("bocquet", make_residual(data.resampled(w)["T"]),
                                                    f.x, lo, hi, names), len(data.batches), n_boot))
    f.extra.update(objective=objective, sqrt_T=bocquet_sqrt_T(data, *f.x))
    return f


def fit_beta(data: CGData, lo: float = 1e-2, hi: float = 10**-0.5, couette: bool = False,
             break_tol: float = 0.1) -> dict:
    r"""beta from the power law sqrt T ~ gammadot*^s, gammadot* = gammadot/max
    (seed Fig. 7.9), fitted where lo <= gammadot* <= hi; beta = 1/(2 s) + 1/2
    (eq. 7.11: gammadot ~ T^(beta - 1/2)).

    couette=True divides the shear rate by the Couette stress shape
    (r_in/r)^2 first (eq. 7.11 at constant stress is a planar result).
    Also returns where the law breaks down: the largest gammadot* below ``lo``
    at which sqrt T leaves the power law by more than ``break_tol`` (relative).
    """
    gd, sT = data["gammadot"], np.sqrt(data["T"])
    if couette:
        gd = gd / (data.r_in / data.r) ** 2
    keep = gd > 0
    x = gd / gd[keep].max()
    sel = keep & (x >= lo) & (x <= hi)
    if sel.sum() < 4:
        raise DataError(f"{data.name}: {sel.sum()} points with {lo:g} <= gammadot* <= {hi:g}; need >= 4")
    X, Y = np.log10(x[sel]), np.log10(sT[sel])
    (s, c), cov = np.polyfit(X, Y, 1, cov=True)
    beta = 0.5 / s + 0.5
    beta_se = 0.5 / s**2 * np.sqrt(cov[0, 0])
    below = keep & (x < lo)
    dev = np.abs(10 ** (c + s * np.log10(np.where(below, x, 1.0))) / np.where(below, sT, 1.0) - 1.0)
    bad = below & (dev > break_tol)
    breaks_at = float(x[bad].max()) if bad.any() else None
    return {"slope": float(s), "intercept": float(c), "beta": float(beta), "beta_se": float(beta_se),
            "range": (lo, hi), "n": int(sel.sum()), "breaks_at": breaks_at, "couette": couette,
            "x": x, "sqrt_T": sT}


# ----------------------------------------------------------------- local
def fit_local(data: CGData, mask, mu_s: float, wall_gap: float = 1.0) -> Fit:
    """Linear mu(I) = mu_s + b I on the yielded points (mu > mu_s) at least
    ``wall_gap`` diameters from the walls (mu_s fixed): a local law needs no
    torque balance, and the yielded points lie mostly inward of the torque
    region.  The velocity follows with the measured mu_i."""
    x = (data.r - data.r_in) / data.d
    inside = (x >= wall_gap) & (data.r <= data.r_out - wall_gap * data.d)
    sel = inside & (data["mu"] > mu_s)
    if sel.sum() < 2:
        raise FitError(f"local: {sel.sum()} yielded points (mu > mu_s = {mu_s:.3g}) away from the walls; "
                       "need >= 2")
    mu, I = data["mu"][sel], data["I"][sel]
    f = fit("local", lambda x: law.mu_linear(I, mu_s, x[0]) - mu, (1.0,), (1e-3,), (1e3,), ["b"],
            fixed={"mu_s": mu_s})
    mu_i = measured_mu_i(data, mask)
    p = mean_pressure(data, mask)
    f.extra.update(p=p, mu_i=mu_i, n_yielded=int(sel.sum()),
                   fields=local_fields(data, p, mu_s, f.x[0], mu_i))
    return f


__all__ = ["estimate_mu_s", "fit_cooperative", "fit_gradient", "fit_joint_cooperative",
           "fit_nonlocal", "cost_profile", "fit_bocquet", "fit_beta", "fit_local", "mean_pressure", "measured_mu_i",
           "wall_speed", "FitError"]
