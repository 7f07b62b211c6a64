"""The 2D gmsh annulus reproduces the 1D radial solution to discretisation error."""
import numpy as np
import pytest

from rheo.solvers import annulus, radial
from rheo.core.profile import compare


@pytest.mark.parametrize("model, extra", [("cooperative", {}),
                                          ("gradient_expansion", {"b": 0.956, "nu_l": 0.243})])
def test_annulus_agrees_with_radial_and_converges(seed_scene, model, extra):
    sc = seed_scene.with_model(model, **extra)
    ref = radial.RadialSolver(sc).solve(mu_i=0.33).profile
    gap = sc.geometry.gap
    errs = []
    for h in (gap / 8, gap / 16):
        prof = annulus.AnnulusSolver(sc, h=h).solve(mu_i=0.33).profile
        errs.append(compare(prof, ref, "gammadot")["rel_l2"])
        assert prof["v"][0] == pytest.approx(ref["v"][0], rel=2e-2)
    assert errs[1] < 5e-3, errs
    assert errs[0] / errs[1] > 3.0, errs      # second order in h


def test_annulus_imposed_speed(seed_scene):
    prof = annulus.AnnulusSolver(seed_scene, h=seed_scene.geometry.gap / 10).solve(U=0.054).profile
    ref = radial.RadialSolver(seed_scene).solve(U=0.054).profile
    # U is matched through the area integral of gammadot/r; the profile's v is
    # integrated along rays: the two differ by discretisation error only
    assert prof["v"][0] == pytest.approx(0.054, rel=1e-4)
    assert prof.meta["mu_i"] == pytest.approx(ref.meta["mu_i"], rel=2e-3)


def test_annulus_refuses_algebraic_models(seed_scene):
    with pytest.raises(ValueError, match="local"):
        annulus.AnnulusSolver(seed_scene.with_model("local"))
