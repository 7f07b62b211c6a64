"""Least-squares fitting with uncertainties: the engine under every model fit.

:func:`fit` wraps :func:`scipy.optimize.least_squares` (trust-region
reflective, bounds) and returns a :class:`Fit` with

* standard errors and correlations from the Jacobian at the optimum,
  ``cov = s^2 (J^T J)^-1`` with ``s^2 = |r|^2/(m - n)`` (residuals taken as
  homoscedastic: the DEM batch errors are much smaller than the model error,
  so weighting by them would make the intervals meaningless);
* bootstrap percentile intervals (:func:`bootstrap`): the fit repeated on
  resampled data sets (batches of DEM snapshots drawn with replacement).

A fit that does not converge, or ends on a bound, raises :class:`FitError`
with the optimiser's message and the cost history, never a silent result.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares


class FitError(RuntimeError):
    """The optimiser failed or the optimum is not interior; ``on_bound`` names
    the parameters that ended on a bound (empty for other failures)."""

    def __init__(self, message: str, on_bound=()):
        super().__init__(message)
        self.on_bound = tuple(on_bound)


@dataclass
class Fit:
    model: str
    names: list
    x: np.ndarray
    se: np.ndarray
    corr: np.ndarray
    cost: float                     # 0.5 |r|^2
    rms: float                      # rms residual
    n_data: int
    nfev: int
    message: str
    fixed: dict = field(default_factory=dict)
    interval: dict = field(default_factory=dict)      # name -> (lo, hi) bootstrap 95 %
    extra: dict = field(default_factory=dict)

    @property
    def values(self) -> dict:
        return dict(zip(self.names, map(float, self.x)))

    @property
    def params(self) -> dict:
        """Fitted and fixed parameters together."""
        return {**self.fixed, **self.values}

    def summary(self) -> str:
        parts = []
        for i, n in enumerate(self.names):
            ci = self.interval.get(n)
            ci_s = f", 95 % [{ci[0]:.4g}, {ci[1]:.4g}]" if ci else ""
            parts.append(f"{n} = {self.x[i]:.4g} +- {self.se[i]:.2g}{ci_s}")
        return f"{self.model}: " + "; ".join(parts) + f" (rms residual {self.rms:.3g}, {self.nfev} evaluations)"


def fit(model: str, residual, x0, lower, upper, names, *, fixed=None, x_scale="jac",
        max_nfev: int = 400, on_bound_ok=()) -> Fit:
    """Minimise |residual(x)|^2 within bounds.

    residual : callable x -> 1D array
    x0, lower, upper : start and bounds (sequences, one entry per name)
    on_bound_ok : names that may end on a bound (e.g. a capped parameter)
    """
    x0, lo, hi = (np.asarray(a, float) for a in (x0, lower, upper))
    if not np.all((lo < x0) & (x0 < hi)):
        bad = [n for n, a, b, c in zip(names, lo, x0, hi) if not a < b < c]
        raise FitError(f"{model}: start outside the bounds for {', '.join(bad)}")
    costs = []

    def traced(x):
        res = np.asarray(residual(x), float)
        if not np.all(np.isfinite(res)):
            raise FitError(f"{model}: non-finite residual at {dict(zip(names, x))}")
        costs.append(0.5 * float(res @ res))
        return res

    sol = least_squares(traced, x0, bounds=(lo, hi), method="trf", x_scale=x_scale,
                        max_nfev=max_nfev, xtol=1e-10, ftol=1e-10, gtol=1e-10)
    hist = ", ".join(f"{c:.3e}" for c in costs[:: max(1, len(costs) // 12)])
    if not sol.success:
        raise FitError(f"{model}: least_squares did not converge ({sol.message}); cost history [{hist}]")
    span = hi - lo
    on_bound = [n for n, x, a, b, s in zip(names, sol.x, lo, hi, span)
                if n not in on_bound_ok and (x - a < 1e-6 * s or b - x < 1e-6 * s)]
    if on_bound:
        raise FitError(f"{model}: optimum on the bound of {', '.join(on_bound)} "
                       f"({dict(zip(names, sol.x))}); the data do not determine it here",
                       on_bound=on_bound)
    m, n = sol.fun.size, sol.x.size
    J = sol.jac
    s2 = float(sol.fun @ sol.fun) / max(m - n, 1)
    JtJ = J.T @ J
    # scale-free conditioning: a (near-)singular J^T J means some combination
    # of parameters is not determined by the data; its errors are NaN, not noise
    dscale = np.sqrt(np.maximum(np.diag(JtJ), 1e-300))
    cond = np.linalg.cond(JtJ / np.outer(dscale, dscale))
    cov = (np.linalg.pinv(JtJ) * s2 if cond < 1e10 else np.full((n, n), np.nan))
    se = np.sqrt(np.abs(np.diag(cov)))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se, se)
    out = Fit(model, list(names), sol.x.copy(), se, corr, float(sol.cost),
              float(np.sqrt(2 * sol.cost / m)), m, int(sol.nfev), str(sol.message), dict(fixed or {}))
    out.extra["condition"] = float(cond)
    return out


def bootstrap(refit, n_batches: int, n: int, seed: int = 1) -> dict:
    """Percentile intervals: ``refit(weights) -> Fit`` on data resampled by
    batch counts ``weights`` (multinomial), ``n`` replicates.  Failed
    replicates are counted, not hidden."""
    from rheo.core.progress import steps
    rng = np.random.default_rng(seed)
    samples, failed = [], 0
    for _ in steps(range(n), "bootstrap replicates"):
        w = rng.multinomial(n_batches, np.full(n_batches, 1.0 / n_batches))
        try:
            samples.append(refit(w).x)
        except (FitError, ArithmeticError, RuntimeError):
            failed += 1
    if len(samples) < max(10, n // 2):
        return {"failed": failed, "n": n}
    arr = np.array(samples)
    return {"lo": np.percentile(arr, 2.5, axis=0), "hi": np.percentile(arr, 97.5, axis=0),
            "std": arr.std(axis=0, ddof=1), "failed": failed, "n": n}


def attach_bootstrap(f: Fit, boot: dict) -> Fit:
    if "lo" in boot:
        f.interval = {nm: (float(a), float(b)) for nm, a, b in zip(f.names, boot["lo"], boot["hi"])}
        f.extra["bootstrap"] = {"replicates": boot["n"], "failed": boot["failed"],
                                "std": dict(zip(f.names, map(float, boot["std"])))}
    else:
        f.extra["bootstrap"] = {"replicates": boot["n"], "failed": boot["failed"],
                                "note": "too many failed replicates for an interval"}
    return f
