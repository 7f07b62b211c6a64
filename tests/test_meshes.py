"""Tests of the gmsh Couette-cell builders in :mod:`meshes` (a few seconds)."""
import math

import meshio
import numpy as np
import pytest

import meshes
from meshes import tags
from rheo.fe.backend import dolfinx, MPI, ufl

comm = MPI.COMM_WORLD


def measure(tm, name=None):
    """Volume of the mesh, or measure of the facets tagged ``name``."""
    if name is None:
        integrand = 1 * ufl.dx(domain=tm.mesh)
    else:
        ds = ufl.Measure("ds", domain=tm.mesh, subdomain_data=tm.facet_tags)
        integrand = 1 * ds(tm.names[name])
    return comm.allreduce(dolfinx.fem.assemble_scalar(dolfinx.fem.form(integrand)))


def gather(array):
    """Concatenation of ``array`` over all MPI ranks."""
    return np.concatenate(comm.allgather(array))


def cell_sizes(tm):
    """Diameters and midpoints of all (owned) cells, over all ranks."""
    tdim = tm.mesh.topology.dim
    cells = np.arange(tm.mesh.topology.index_map(tdim).size_local, dtype=np.int32)
    mid = dolfinx.mesh.compute_midpoints(tm.mesh, tdim, cells)
    return gather(tm.mesh.h(tdim, cells)), gather(mid)


def nodes(tm):
    """Coordinates of all (owned) mesh nodes, over all ranks."""
    return gather(tm.mesh.geometry.x[: tm.mesh.geometry.index_map().size_local])


@pytest.fixture
def shared_tmp(tmp_path):
    """A temporary directory common to all MPI ranks (rank 0's)."""
    return comm.bcast(tmp_path, root=0)


def facet_midpoints(tm, name):
    facets = tm.facets(name)
    return dolfinx.mesh.compute_midpoints(tm.mesh, tm.mesh.topology.dim - 1, facets)


# --- tags -------------------------------------------------------------------

def test_tag_ids_are_fixed_and_unique():
    assert tags.IDS == {"domain": 1, "inner_wall": 11, "outer_wall": 12, "base": 13,
                        "top": 14, "disc": 15, "axis": 16}
    assert len(set(tags.IDS.values())) == len(tags.IDS)


# --- radial_interval ----------------------------------------------------------

@pytest.mark.parametrize("cells", [10, 10000])
def test_radial_interval_nodes_and_endpoints(cells):
    r_in, r_out = 0.013, 0.0731
    tm = meshes.radial_interval(r_in, r_out, cells)
    assert tm.mesh.geometry.x.shape[1] == 3 and tm.mesh.geometry.dim == 1
    x = np.sort(nodes(tm)[:, 0])
    assert len(x) == cells + 1
    assert x[0] == r_in and x[-1] == r_out
    assert np.allclose(np.diff(x), (r_out - r_in) / cells, rtol=1e-9)
    assert np.isclose(measure(tm), r_out - r_in, rtol=1e-12)
    assert facet_midpoints(tm, tags.INNER_WALL)[:, 0].tolist() in ([], [r_in])
    assert facet_midpoints(tm, tags.OUTER_WALL)[:, 0].tolist() in ([], [r_out])


def test_radial_interval_grading_small_cells_at_inner_wall():
    tm = meshes.radial_interval(0.5, 1.0, 40, grading=8.0)
    dx = np.diff(np.sort(nodes(tm)[:, 0]))
    assert np.isclose(dx.max() / dx.min(), 8.0, rtol=1e-6)
    assert np.argmin(dx) == 0 and np.all(np.diff(dx) > 0)


def test_radial_interval_axis_tag():
    tm = meshes.radial_interval(0.0, 1.0, 5)
    assert tags.AXIS in tm.names and tags.INNER_WALL not in tm.names


# --- annulus ------------------------------------------------------------------

def test_annulus_area_and_wall_lengths():
    r_in, r_out = 0.02, 0.05
    tm = meshes.annulus(r_in, r_out, h=0.002)
    assert set(tm.names) == {tags.DOMAIN, tags.INNER_WALL, tags.OUTER_WALL}
    assert measure(tm) == pytest.approx(math.pi * (r_out**2 - r_in**2), rel=1e-3)
    assert measure(tm, tags.INNER_WALL) == pytest.approx(2 * math.pi * r_in, rel=1e-3)
    assert measure(tm, tags.OUTER_WALL) == pytest.approx(2 * math.pi * r_out, rel=1e-3)
    r = np.hypot(*facet_midpoints(tm, tags.INNER_WALL)[:, :2].T)
    assert np.allclose(r, r_in, rtol=1e-2)


def test_annulus_grading_refines_inner_wall():
    r_in, r_out = 1.0, 2.0
    uniform = meshes.annulus(r_in, r_out, h=0.1)
    graded = meshes.annulus(r_in, r_out, h=0.1, h_wall=0.02)
    size, mid = cell_sizes(graded)
    r = np.hypot(mid[:, 0], mid[:, 1])
    near, far = size[r < r_in + 0.05].mean(), size[r > r_in + 0.6].mean()
    assert near < 0.4 * far
    assert len(gather(graded.cells(tags.DOMAIN))) > len(gather(uniform.cells(tags.DOMAIN)))
    assert measure(graded) == pytest.approx(3 * math.pi, rel=1e-3)


# --- axisymmetric -------------------------------------------------------------

def test_axisymmetric_rectangle_tags():
    r_in, r_out, depth = 0.01, 0.04, 0.025
    tm = meshes.axisymmetric(r_in, r_out, depth, h=0.005)
    assert set(tm.names) == {tags.DOMAIN, tags.INNER_WALL, tags.OUTER_WALL,
                             tags.BASE, tags.TOP}
    assert measure(tm) == pytest.approx((r_out - r_in) * depth, rel=1e-12)
    for name, exact in [(tags.INNER_WALL, depth), (tags.OUTER_WALL, depth),
                        (tags.BASE, r_out - r_in), (tags.TOP, r_out - r_in)]:
        assert measure(tm, name) == pytest.approx(exact, rel=1e-12)
    assert np.allclose(facet_midpoints(tm, tags.BASE)[:, 1], 0.0)
    assert np.allclose(facet_midpoints(tm, tags.TOP)[:, 1], depth)


@pytest.mark.parametrize("r_in", [0.0, 0.2])
def test_axisymmetric_split_bottom(r_in):
    r_out, depth, r_s = 1.0, 0.5, 0.6
    tm = meshes.axisymmetric(r_in, r_out, depth, h=0.1, h_wall=0.02, split_radius=r_s)
    wall = tags.AXIS if r_in == 0 else tags.INNER_WALL
    assert {tags.DISC, tags.BASE, wall} <= set(tm.names)
    assert (tags.INNER_WALL in tm.names) == (r_in > 0)
    assert measure(tm, tags.DISC) == pytest.approx(r_s - r_in, rel=1e-12)
    assert measure(tm, tags.BASE) == pytest.approx(r_out - r_s, rel=1e-12)
    assert measure(tm, wall) == pytest.approx(depth, rel=1e-12)
    x = nodes(tm)
    assert np.sum((x[:, 0] == r_s) & (x[:, 1] == 0.0)) == 1
    assert np.all(facet_midpoints(tm, tags.DISC)[:, 0] < r_s)
    assert np.all(facet_midpoints(tm, tags.BASE)[:, 0] > r_s)
    # graded towards the split point (where the base velocity jumps) and the
    # inner wall; coarse far from both
    size, mid = cell_sizes(tm)
    d = np.hypot(mid[:, 0] - r_s, mid[:, 1])
    coarse = size[(d > 0.4) & (mid[:, 0] > r_in + 0.4)].mean()
    assert size[d < 0.05].mean() < 0.4 * coarse
    if r_in > 0:
        assert size[mid[:, 0] < r_in + 0.03].mean() < 0.4 * coarse


# --- cell3d -------------------------------------------------------------------

def test_cell3d_volume_and_surfaces():
    r_in, r_out, depth = 0.5, 1.0, 0.5
    tm = meshes.cell3d(r_in, r_out, depth, h=0.1)
    assert set(tm.names) == {tags.DOMAIN, tags.INNER_WALL, tags.OUTER_WALL,
                             tags.BASE, tags.TOP}
    ring = math.pi * (r_out**2 - r_in**2)
    assert measure(tm) == pytest.approx(ring * depth, rel=2e-3)
    assert measure(tm, tags.BASE) == pytest.approx(ring, rel=2e-3)
    assert measure(tm, tags.TOP) == pytest.approx(ring, rel=2e-3)
    assert measure(tm, tags.INNER_WALL) == pytest.approx(2 * math.pi * r_in * depth, rel=5e-3)
    assert measure(tm, tags.OUTER_WALL) == pytest.approx(2 * math.pi * r_out * depth, rel=5e-3)
    assert np.allclose(facet_midpoints(tm, tags.BASE)[:, 2], 0.0)
    assert np.allclose(facet_midpoints(tm, tags.TOP)[:, 2], depth)


def test_cell3d_grading_refines_inner_wall():
    tm = meshes.cell3d(0.5, 1.0, 0.3, h=0.15, h_wall=0.05)
    size, mid = cell_sizes(tm)
    r = np.hypot(mid[:, 0], mid[:, 1])
    assert size[r < 0.55].mean() < 0.6 * size[r > 0.8].mean()


# --- validation ---------------------------------------------------------------

@pytest.mark.parametrize("build, argument", [
    (lambda: meshes.radial_interval(1.0, 0.5, 10), "r_out"),
    (lambda: meshes.radial_interval(-0.1, 0.5, 10), "r_in"),
    (lambda: meshes.radial_interval(0.1, 0.5, 0), "cells"),
    (lambda: meshes.radial_interval(0.1, 0.5, 2.5), "cells"),
    (lambda: meshes.radial_interval(0.1, 0.5, 10, grading=0.5), "grading"),
    (lambda: meshes.annulus(1.0, 1.0, 0.1), "r_out"),
    (lambda: meshes.annulus(0.0, 1.0, 0.1), "r_in"),
    (lambda: meshes.annulus(1.0, 2.0, 0.0), "h"),
    (lambda: meshes.annulus(1.0, 2.0, 1.5), "h"),
    (lambda: meshes.annulus(1.0, 2.0, 0.1, h_wall=0.2), "h_wall"),
    (lambda: meshes.annulus(1.0, 2.0, float("nan")), "h"),
    (lambda: meshes.axisymmetric(0.1, 1.0, 0.0, 0.1), "depth"),
    (lambda: meshes.axisymmetric(0.1, 1.0, 0.5, 0.6), "h"),
    (lambda: meshes.axisymmetric(0.1, 1.0, 0.5, 0.1, split_radius=1.0), "split_radius"),
    (lambda: meshes.axisymmetric(0.1, 1.0, 0.5, 0.1, split_radius=0.05), "split_radius"),
    (lambda: meshes.axisymmetric(0.0, 1.0, 0.5, 0.1, h_wall=0.05), "h_wall"),
    (lambda: meshes.cell3d(0.5, 1.0, -1.0, 0.1), "depth"),
    (lambda: meshes.cell3d(0.5, 0.2, 1.0, 0.1), "r_out"),
])
def test_bad_input_raises_value_error_naming_argument(build, argument):
    with pytest.raises(ValueError, match=rf"^{argument}="):
        build()


def test_unknown_tag_lists_valid_names():
    tm = meshes.radial_interval(0.5, 1.0, 4)
    with pytest.raises(KeyError, match="inner_wall"):
        tm.facets("disc")
    with pytest.raises(KeyError, match="domain"):
        tm.cells("inner_wall")


# --- output -------------------------------------------------------------------

@pytest.mark.parametrize("builder", [
    lambda p: meshes.radial_interval(0.5, 1.0, 8, msh_path=p),
    lambda p: meshes.axisymmetric(0.0, 1.0, 0.5, 0.25, split_radius=0.5, msh_path=p),
    lambda p: meshes.cell3d(0.5, 1.0, 0.25, 0.25, msh_path=p),
])
def test_write_msh_and_xdmf(builder, shared_tmp):
    direct = shared_tmp / "direct.msh"
    tm = builder(direct)
    msh, xdmf = tm.write(shared_tmp / "sub" / "cell")
    assert msh.name == "cell.msh" and xdmf.name == "cell.xdmf"
    if comm.rank == 0:
        assert direct.read_bytes() == msh.read_bytes()
        m = meshio.read(msh)
        assert {name: int(v[0]) for name, v in m.field_data.items()} == tm.names
        cells = sum(len(block.data) for block in m.cells if block.dim == tm.mesh.topology.dim)
        assert cells == tm.mesh.topology.index_map(tm.mesh.topology.dim).size_global
    with dolfinx.io.XDMFFile(comm, str(xdmf), "r") as f:
        mesh = f.read_mesh(name="mesh")
        tdim = mesh.topology.dim
        mesh.topology.create_connectivity(tdim - 1, tdim)
        facet_tags = f.read_meshtags(mesh, name="facet_tags")
    assert tdim == tm.mesh.topology.dim
    n = tm.mesh.topology.index_map(tdim).size_global
    assert mesh.topology.index_map(tdim).size_global == n
    found = set(gather(facet_tags.values).tolist())
    assert found == {i for name, i in tm.names.items() if name != tags.DOMAIN}


def test_gmsh_session_of_caller_survives():
    import gmsh
    gmsh.initialize(interruptible=False)
    try:
        gmsh.model.add("mine")
        meshes.radial_interval(0.5, 1.0, 4)
        assert gmsh.isInitialized() and gmsh.model.getCurrent() == "mine"
        assert not any(n.startswith("radial_interval") for n in gmsh.model.list())
    finally:
        gmsh.finalize()
    meshes.radial_interval(0.5, 1.0, 4)
    assert not gmsh.isInitialized()
