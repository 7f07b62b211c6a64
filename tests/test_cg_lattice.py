"""Lattice packings: simple cubic pi/6 and square pi/4 solid fractions."""
import math

import numpy as np
import pytest

from dem.cg import XYZ, Gaussian, Slab, Snapshot
from dem.cg.fields import derive, moments
from dem.cg.methods import cube_weights, solid_fraction

A = 1.0e-3          # lattice constant = grain diameter (m)
N = 14              # grains per side


def _lattice(dim, offset=0.37):
    g = (np.arange(N) + offset) * A
    mesh = np.meshgrid(*([g] * dim), indexing="ij")
    X = np.column_stack([m.ravel() for m in mesh])
    return Snapshot(X, None, np.full(len(X), A / 2), 1.0)


def _phi(snap, coords, kernel):
    F, _ = derive(moments(snap, coords, kernel, contact_method="none", fluctuation="probe"), coords)
    return F["phi"]


def _interior_edges(lo_cells, hi_cells, shift=0.0):
    return np.arange(lo_cells, hi_cells + 1) * A + shift * A


def test_simple_cubic_cell_averages_are_exact():
    """Exact bin averages (cube-cutoff kernel, closed-form erf per axis): every
    lattice cell holds one grain volume, so phi = pi/6 to round-off."""
    snap = _lattice(3)
    edges = _interior_edges(5, 9, shift=0.11)
    co = XYZ((edges, edges, edges), mode="cell")
    phi = _phi(snap, co, Gaussian(A, 3.0, dim=3, shape="cube"))
    assert np.max(np.abs(phi - math.pi / 6)) < 1e-12


def test_square_lattice_cell_averages_are_exact():
    snap = _lattice(2, offset=0.5)
    edges = _interior_edges(5, 9, shift=0.23)
    co = XYZ((edges, edges), mode="cell")
    phi = _phi(snap, co, Gaussian(A, 3.0, dim=2, shape="cube"))
    assert np.max(np.abs(phi - math.pi / 4)) < 1e-12


def test_slab_profile_of_a_lattice():
    """1D profile through the lattice (area = N^2 a^2): cell averages exact;
    point values exact to 1e-10 once the kernel is wide enough to smooth the
    lattice (w = 1.5 a, c = 7 w)."""
    snap = _lattice(3)
    area = (N * A) ** 2
    cell = Slab(_interior_edges(-4, 18, shift=0.05), area=area, mode="cell")
    phi = _phi(snap, cell, Gaussian(A))
    inner = (cell.centres > 4 * A) & (cell.centres < (N - 4) * A)
    assert np.max(np.abs(phi[inner] - math.pi / 6)) < 1e-12
    point = Slab(np.linspace(4 * A, 10 * A, 31) + 0.3 * A, area=area)
    phi = _phi(_lattice_tall(), point, Gaussian(1.5 * A, 7.0))
    assert np.max(np.abs(phi - math.pi / 6)) < 1e-10


def _lattice_tall():
    g = (np.arange(N) + 0.37) * A
    gz = (np.arange(-12, N + 12) + 0.37) * A
    X = np.column_stack([m.ravel() for m in np.meshgrid(g, g, gz, indexing="ij")])
    return Snapshot(X, None, np.full(len(X), A / 2), 1.0)


def test_point_values_show_the_normalisation_erratum():
    """Point values of the spherical-cutoff kernel (c = 3 w) on the lattice:
    pi/6 up to the lattice ripple with the normalisation of the sphere, 2.1 %
    low with the seed's eq. 7.28."""
    snap = _lattice(3)
    P = np.random.default_rng(0).uniform(5.5 * A, 8.5 * A, (40, 3))
    co = XYZ(((0, 1),) * 3, probes=P)
    exact = _phi(snap, co, Gaussian(A, 3.0, dim=3))
    seed = _phi(snap, co, Gaussian(A, 3.0, dim=3, normalisation="seed"))
    ratio = exact / (math.pi / 6)
    assert abs(np.mean(ratio) - 1) < 1.5e-3 and np.max(np.abs(ratio - 1)) < 6e-3
    assert np.mean(seed / (math.pi / 6)) == pytest.approx(0.9786, abs=2e-3)
    assert np.allclose(seed / exact, 0.97864, rtol=1e-4)       # the normalisation ratio


def test_khawaja_corrected_cube_fractions():
    """Table 5.1 weights (eqs. 4.6-4.8, normalised): each grain's fractions sum
    to 1 and a simple cubic lattice gives pi/6 in every cell, at any offset."""
    snap = _lattice(3, offset=0.29)
    edges = [np.arange(0, N + 1) * A] * 3
    g, c, w = cube_weights(snap.x, snap.radius, edges)
    assert np.allclose(np.bincount(g, w), 1.0, atol=1e-14)
    phi = solid_fraction(snap.x, snap.radius, edges)
    assert np.max(np.abs(phi[1:-1, 1:-1, 1:-1] - math.pi / 6)) < 1e-12
    # a grain wholly inside one cell has fraction 1 there; the raw correction
    # (not normalised) of a half-cut grain is the cubic of eq. 4.8
    g, c, w = cube_weights(np.array([[0.5, 0.5, 0.5]]) * A * 4, [A / 2], [np.arange(5) * A * 4] * 3)
    assert w.tolist() == [1.0]
    g, c, w = cube_weights(np.array([[1.0, 0.5, 0.5]]) * A * 4, [A / 2], [np.arange(5) * A * 4] * 3,
                           normalise=False)
    assert np.allclose(w, -0.8457 * 0.5 ** 3 + 1.6625 * 0.5 ** 2 + 0.1832 * 0.5)
