"""3D annular Couette cell (tetrahedra)."""
from __future__ import annotations

import math

from rheo.fe.backend import MPI

from . import _checks, tags
from ._gmsh import build, group, radius, samples, size_field
from .tagged import TaggedMesh


def cell3d(r_in, r_out, depth, h, h_wall=None, *, comm=MPI.COMM_WORLD,
           msh_path=None) -> TaggedMesh:
    """Tetrahedral annular cell ``r_in <= sqrt(x^2+y^2) <= r_out``, ``0 <= z <= depth``.

    Parameters
    ----------
    r_in, r_out : float
        Inner and outer radius (m), ``0 < r_in < r_out``.
    depth : float
        Filling height (m), ``> 0``.
    h : float
        Element size (m), ``0 < h <= min(r_out - r_in, depth)``.
    h_wall : float, optional
        Element size at the (moving) inner wall (m), ``0 < h_wall <= h``;
        the size grows linearly to ``h`` over half the gap.  Default: uniform.
    comm : mpi4py.MPI.Comm, optional
        Communicator; gmsh runs on rank 0 only.
    msh_path : str or Path, optional
        Also write gmsh's ``.msh`` file here.

    Returns
    -------
    TaggedMesh
        Facets ``inner_wall``, ``outer_wall``, ``base`` (z = 0), ``top``
        (z = depth); cells ``domain``.
    """
    r_in, r_out = _checks.radii(r_in, r_out)
    depth = _checks.length("depth", depth)
    gap = r_out - r_in
    h, h_wall = _checks.sizes(h, h_wall, limit=min(gap, depth),
                              limit_name="min(r_out - r_in, depth)")

    def make(g):
        occ = g.model.occ
        (_, volume), = occ.cut([(3, occ.addCylinder(0, 0, 0, 0, 0, depth, r_out))],
                               [(3, occ.addCylinder(0, 0, 0, 0, 0, depth, r_in))])[0]
        occ.synchronize()
        faces = {tags.INNER_WALL: [], tags.OUTER_WALL: [], tags.BASE: [], tags.TOP: []}
        for _, s in g.model.getBoundary([(3, volume)], oriented=False):
            _, _, zmin, _, _, zmax = g.model.getBoundingBox(2, s)
            if zmax - zmin < depth / 2:  # flat annulus: base or top
                faces[tags.BASE if zmax < depth / 2 else tags.TOP].append(s)
            else:                         # cylinder: inner or outer wall
                inner = radius(g, 2, s) < (r_in + r_out) / 2
                faces[tags.INNER_WALL if inner else tags.OUTER_WALL].append(s)
        for name, surfaces in faces.items():
            group(g, 2, name, surfaces)
        group(g, 3, tags.DOMAIN, [volume])
        size_field(g, h, h_wall, gap / 2, surfaces=faces[tags.INNER_WALL],
                   sampling=samples(max(2 * math.pi * r_in, depth), h_wall or h))

    return build(make, 3, comm=comm, msh_path=msh_path, name="cell3d")
