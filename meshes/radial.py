"""1D radial interval [r_in, r_out] for radially resolved Couette flow."""
from __future__ import annotations

import numbers

from rheo.fe.backend import MPI

from . import _checks, tags
from ._gmsh import build, group
from .tagged import TaggedMesh


def radial_interval(r_in, r_out, cells, grading=1.0, *, comm=MPI.COMM_WORLD,
                    msh_path=None) -> TaggedMesh:
    """Interval mesh of the gap ``r_in <= r <= r_out`` (gdim 1, x = r).

    Parameters
    ----------
    r_in, r_out : float
        Inner and outer radius (m), ``0 <= r_in < r_out``.
    cells : int
        Number of cells, ``>= 1``.
    grading : float, optional
        Ratio of the largest to the smallest cell, ``>= 1``; the cell sizes
        grow geometrically from the (moving) inner wall outwards.
    comm : mpi4py.MPI.Comm, optional
        Communicator; gmsh runs on rank 0 only.
    msh_path : str or Path, optional
        Also write gmsh's ``.msh`` file here.

    Returns
    -------
    TaggedMesh
        Facets (points) ``inner_wall`` at r_in (``axis`` if r_in = 0) and
        ``outer_wall`` at r_out; cells ``domain``.
    """
    r_in, r_out = _checks.radii(r_in, r_out, axis_ok=True)
    if isinstance(cells, bool) or not isinstance(cells, numbers.Integral) or cells < 1:
        _checks.fail("cells", cells, "must be an integer >= 1")
    grading = _checks.length("grading", grading, minimum=1.0, strict=False)
    ratio = grading ** (1.0 / (cells - 1)) if cells > 1 else 1.0
    inner = tags.AXIS if r_in == 0 else tags.INNER_WALL

    def make(g):
        geo = g.model.geo
        p_in, p_out = geo.addPoint(r_in, 0, 0), geo.addPoint(r_out, 0, 0)
        line = geo.addLine(p_in, p_out)
        geo.mesh.setTransfiniteCurve(line, int(cells) + 1, "Progression", ratio)
        geo.synchronize()
        group(g, 0, inner, [p_in])
        group(g, 0, tags.OUTER_WALL, [p_out])
        group(g, 1, tags.DOMAIN, [line])

    return build(make, 1, comm=comm, msh_path=msh_path, name="radial_interval")
