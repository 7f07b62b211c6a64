"""In-plane coupled annulus (rheo.solvers.planar): concentric cell against the 1D
radial solver with observed rate in h, the mean-pressure condition, the
eccentric cell (symmetry, solver choice, scene validation) and 2 MPI ranks
equal to serial."""
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import ufl

import meshes
from rheo.core import scene as scenes
from rheo.fe.backend import dolfinx
from rheo.solvers.base import choose as choose_solver
from rheo.solvers.planar import PlanarSolver, ray_profiles
from rheo.core.profile import compare, Profile
from rheo.solvers.radial import RadialSolver
from rheo.core.errors import SceneError

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
U = 0.054


@pytest.fixture(scope="module")
def seed():
    return scenes.load(scenes.default_path()).with_model("cooperative", fluidity_bc="zero_flux")


@pytest.fixture(scope="module")
def reference(seed):
    return RadialSolver(replace(seed, numerics=replace(seed.numerics, degree=3, cells=800))).solve(U=U).profile


def _rel(prof, ref, name):
    a, b = prof[name], np.interp(prof.r, ref.r, ref[name])
    return float(np.sqrt(np.mean((a - b) ** 2) / np.mean(b**2)))


def _mean_pressure(prob):
    msh = prob.W.mesh
    p = ufl.split(prob.w)[1] * prob.p_ref
    num = msh.comm.allreduce(dolfinx.fem.assemble_scalar(dolfinx.fem.form(p * ufl.dx(domain=msh))))
    area = msh.comm.allreduce(dolfinx.fem.assemble_scalar(dolfinx.fem.form(1.0 * ufl.dx(domain=msh))))
    return num / area


def test_concentric_matches_1d_with_rate(seed, reference):
    """Concentric annulus: the planar solution is the 1D radial one to
    discretisation error, converging at ~2 in h (straight-sided triangles on
    curved walls: the geometric error is O(h^2))."""
    errs = []
    for n in (4, 8):
        sc = replace(seed, numerics=replace(seed.numerics, h=seed.geometry.gap / n))
        res = PlanarSolver(sc).solve(U)
        prob = res.problem
        rays = ray_profiles(res).values()               # errors averaged over the angles
        errs.append([np.mean([_rel(ray, reference, f) for ray in rays]) for f in ("v", "g")])
        assert max(np.max(np.abs(ray["v_r"])) for ray in rays) < 3e-3 * U   # no radial flow (discretisation only)
        assert _mean_pressure(prob) == pytest.approx(seed.loading.p, rel=1e-8)
    errs = np.array(errs)
    rates = np.log2(errs[0] / errs[1])
    assert errs[1, 0] < 5e-3 and errs[1, 1] < 5e-3, errs
    assert np.all(rates > 1.5), (errs, rates)


def _eccentric(seed, frac=0.3, n=8):
    geo = replace(seed.geometry, eccentricity=frac * seed.geometry.gap)
    return replace(seed, geometry=geo, numerics=replace(seed.numerics, h=seed.geometry.gap / n))


@pytest.fixture(scope="module")
def eccentric(seed):
    return PlanarSolver(_eccentric(seed)).solve(U)


def test_eccentric_cell(eccentric, seed, reference):
    """Mirror symmetry about the x axis, mean pressure = p, the creep tail
    cut short on the narrow side, and the inner wall driven at U."""
    az = eccentric.profiles["azimuthal"]
    th, v, p = az.coords["theta"], az["v"], az["p"]
    mirror = (-th) % (2 * np.pi)
    assert np.allclose(np.interp(mirror, th, v, period=2 * np.pi), v, rtol=2e-2, atol=1e-3 * U)
    assert _mean_pressure(eccentric.problem) == pytest.approx(seed.loading.p, rel=1e-8)
    assert (p.max() - p.min()) / seed.loading.p < 1e-2
    # the narrow side (0 deg): the resting outer wall 10.75 d away (at 10.4 d) cuts the
    # creep tail below the concentric (1D) one; the wide side (180 deg) follows it longer
    x = 10.4 * seed.material.d
    narrow, wide = ray_profiles(eccentric)[0.0], ray_profiles(eccentric)[180.0]
    v_1d = np.interp(seed.geometry.r_in + x, reference.r, reference["v"])
    assert np.interp(seed.geometry.r_in + x, narrow.r, narrow["v"]) < 0.6 * v_1d
    assert np.interp(seed.geometry.r_in + x, wide.r, wide["v"]) == pytest.approx(v_1d, rel=0.2)
    assert eccentric.profile["v"][0] == pytest.approx(U, rel=0.02)
    assert eccentric.profile.meta["eccentricity"] == pytest.approx(0.3 * seed.geometry.gap)


def test_eccentric_mesh_tags_and_checks():
    tm = meshes.eccentric_annulus(0.01, 0.02, 0.004, 0.003)
    assert set(tm.names) == {"domain", "inner_wall", "outer_wall"}
    X = tm.mesh.geometry.x
    inner = dolfinx.mesh.compute_incident_entities(tm.mesh.topology, tm.facets("inner_wall"), 1, 0)
    assert np.allclose(np.hypot(X[inner, 0] - 0.004, X[inner, 1]), 0.01)
    with pytest.raises(ValueError, match="offset"):
        meshes.eccentric_annulus(0.01, 0.02, 0.01, 0.003)


def test_scene_key_and_solver_choice(seed):
    sc = _eccentric(seed)
    kind, why = choose_solver(sc)
    assert kind == "planar" and "eccentric" in why
    assert choose_solver(seed)[0] == "radial"
    toml = (ROOT / "examples" / "eccentric_couette.toml").read_text()
    assert scenes.parse(__import__("tomllib").loads(toml)).geometry.eccentricity == pytest.approx(2.031e-3)
    bad = toml.replace("eccentricity = 2.031e-3", "eccentricity = 7e-3")
    with pytest.raises(SceneError, match=r"\[geometry\] eccentricity = 0.007: out of range, allowed: \[0"):
        scenes.parse(__import__("tomllib").loads(bad))
    with pytest.raises(SceneError, match="eccentricity"):
        choose_solver(sc, dim=1)


@pytest.mark.skipif(not (BIN / "mpiexec").exists(), reason="the venv's mpiexec (MPICH wheel) is missing")
def test_two_ranks_match_serial(eccentric, seed, tmp_path):
    """`mpiexec -n 2 rheo solve` of the eccentric cell equals the serial solve."""
    sc = _eccentric(seed)
    text = (ROOT / "examples" / "eccentric_couette.toml").read_text().replace(
        "h = 6.77e-4", f"h = {sc.numerics.h!r}").replace("eccentricity = 2.031e-3",
                                                         f"eccentricity = {sc.geometry.eccentricity!r}")
    scene = tmp_path / "ecc.toml"
    scene.write_text(text)
    rheo = shutil.which("rheo", path=str(BIN)) or str(BIN / "rheo")
    out = tmp_path / "np2"
    res = subprocess.run([str(BIN / "mpiexec"), "-n", "2", rheo, "solve", str(scene), "--out", str(out)],
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    par = Profile.read_csv(out / "profile.csv")
    assert par.meta["mpi_ranks"] == 2 and (out / "fields.xdmf").exists()
    for name in ("v", "g", "mu", "p"):
        assert compare(par, eccentric.profile, name)["rel_l2"] < 1e-8, name
    az = Profile.read_csv(out / "azimuthal.csv")
    # one mid-gap point (15 deg) lies 0.5 um from a cell edge: both cells claim it
    # (collision tolerance) and serial and 2 ranks evaluate it in different cells,
    # extrapolating the P1 pressure over 0.5 um: a 4e-7 relative difference
    assert np.allclose(az["p"], eccentric.profiles["azimuthal"]["p"], rtol=1e-6)
