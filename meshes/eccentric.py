"""2D eccentric annulus: the x-y cross-section of a Couette cell whose inner
cylinder's axis is offset from the outer one's."""
from __future__ import annotations

from rheo.fe.backend import MPI

from . import _checks
from .annulus import ring
from .tagged import TaggedMesh


def eccentric_annulus(r_in, r_out, offset, h, h_wall=None, *, comm=MPI.COMM_WORLD,
                      msh_path=None) -> TaggedMesh:
    """Triangulated region ``|x| <= r_out``, ``|x - (offset, 0)| >= r_in``.

    Parameters
    ----------
    r_in, r_out : float
        Inner and outer radius (m), ``0 < r_in < r_out``.
    offset : float
        Distance (m) of the inner cylinder's axis from the outer one's, along
        +x; ``0 <= offset < r_out - r_in`` (0: the concentric annulus).  The
        gap is narrowest, ``r_out - r_in - offset``, at angle 0.
    h, h_wall : float
        Element size (m) and optional size at the inner wall, as for
        :func:`meshes.annulus` (``h`` at most the narrowest gap).
    comm, msh_path : as for :func:`meshes.annulus`.

    Returns
    -------
    TaggedMesh
        Facets ``inner_wall``, ``outer_wall``; cells ``domain``.
    """
    r_in, r_out = _checks.radii(r_in, r_out)
    offset = _checks.length("offset", offset, strict=False)
    gap = r_out - r_in
    if offset >= gap:
        _checks.fail("offset", offset, f"must be < r_out - r_in = {gap!r} m (the cylinders "
                     "would touch)")
    narrow = gap - offset
    h, h_wall = _checks.sizes(h, h_wall, limit=narrow, limit_name="r_out - r_in - offset")
    return ring(r_in, r_out, offset, h, h_wall, comm=comm, msh_path=msh_path, name="eccentric_annulus")
