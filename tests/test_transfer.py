"""Transfer test machinery (validation.transfer): a cell made by the FE solver
with known parameters is predicted exactly by those parameters, from its
torque (a) and from its wall speed (b); wrong parameters are scored as wrong."""
from __future__ import annotations

import math

import numpy as np
import pytest

from rheo.core.profile import Profile
from validation import transfer
from validation.data import CGData, REQUIRED
from validation.fitting import Fit
from validation.models import NonlocalModel

R_IN, R_OUT, D, RHO, P, H = 4.22e-3, 8.62e-3, 0.44e-3, 1050.0, 1850.0, 2.6e-3
TRUE = {"A": 0.5, "b": 1.2, "mu_s": 0.25}
MU_I = 0.33


def _cell():
    n = 40
    r = R_IN + (np.arange(n) + 0.5) * (R_OUT - R_IN) / n
    sk = CGData("cell", Profile({"r": r}, {k: np.ones(n) for k in REQUIRED}), 0.08, R_IN, R_OUT, D, RHO)
    f = NonlocalModel(sk, "cooperative", P, **TRUE).fields(mu_i=MU_I, **TRUE)
    v_wall = f["v"][0] + (f["v"][1] - f["v"][0]) * (R_IN - r[0]) / (r[1] - r[0])
    fields = {k: np.ones(n) for k in REQUIRED}
    fields.update(v=f["v"], g=f["g"], mu=f["mu"], p=np.full(n, P))
    data = CGData("cell", Profile({"r": r}, fields), v_wall, R_IN, R_OUT, D, RHO)
    torque = MU_I * 2 * math.pi * R_IN ** 2 * H * P
    return transfer.Cell(data, torque, 0.01 * torque, H, P)


def _fit(x, se=(0.02, 0.05)):
    return Fit("cooperative", ["A", "b"], np.array(x), np.array(se), np.eye(2), 0.0, 0.0, 10, 5, "")


def test_known_parameters_predict_their_own_cell():
    cell = _cell()
    assert cell.mu_i == pytest.approx(MU_I, rel=1e-12)
    # a fit's parameters hold its own data set's mu_i too: the cell's replaces it
    pred = transfer.predict("cooperative", {**TRUE, "mu_i": 0.4}, _fit([TRUE["A"], TRUE["b"]]),
                            cell, source="truth", n_draws=8)
    assert pred.log10_rms < 1e-6                       # (a): the same solve
    assert abs(pred.torque_err) < 1e-4                 # (b): mu_i recovered from the wall speed
    assert pred.lo is not None and np.all(pred.lo <= pred.hi)
    inside = cell.data["v"] / cell.data.U > 1e-3
    assert np.mean((pred.lo[inside] <= cell.data["v"][inside]) & (cell.data["v"][inside] <= pred.hi[inside])) > 0.9
    assert pred.dlnv_dmui > 5                          # the hypersensitivity near yield


def test_wrong_parameters_score_badly():
    cell = _cell()
    wrong = {**TRUE, "A": 0.25}
    pred = transfer.predict("cooperative", wrong, None, cell, source="wrong")
    assert pred.log10_rms > 0.2
    assert pred.v is None                              # no fit: no band


def test_score_floor_and_threshold():
    U = 1.0
    v_dem = np.array([0.5, 1e-2, 1e-4])                # the last is below the 1e-3 threshold
    assert transfer.score(v_dem.copy(), v_dem, U) == 0.0
    assert transfer.score(np.array([0.05, 1e-3, 0.0]), v_dem, U) == pytest.approx(1.0)
    no_flow = transfer.score(np.zeros(3), v_dem, U)
    assert no_flow == pytest.approx(math.sqrt((np.log10(1e-6 / 0.5) ** 2 + 16.0) / 2))
