"""Physical-group names and ids of the Couette-cell meshes.

This module is the single place that names boundaries and domains.  Every
builder tags its gmsh physical groups with these names *and* the fixed
integer ids of :data:`IDS`, so ``.msh``/``.xdmf`` files written today can be
read back by id tomorrow.  Nothing else in the package spells an id.

=============  ====  ======================================================
name           id    meaning
=============  ====  ======================================================
``domain``     1     the flow domain (cells)
``inner_wall`` 11    inner cylinder, r = r_in (the moving wall)
``outer_wall`` 12    outer cylinder, r = r_out
``base``       13    fixed bottom, z = 0 (r > R_s when split)
``top``        14    free surface / lid, z = depth
``disc``       15    rotating split-bottom disc, z = 0 and r < R_s
``axis``       16    symmetry axis r = 0 of a full cylinder (r_in = 0)
=============  ====  ======================================================
"""

DOMAIN = "domain"
INNER_WALL = "inner_wall"
OUTER_WALL = "outer_wall"
BASE = "base"
TOP = "top"
DISC = "disc"
AXIS = "axis"

#: Fixed physical-group id of every name (do not renumber: files depend on it).
IDS: dict[str, int] = {
    DOMAIN: 1,
    INNER_WALL: 11,
    OUTER_WALL: 12,
    BASE: 13,
    TOP: 14,
    DISC: 15,
    AXIS: 16,
}

#: Names of cell (top-dimensional) groups; all others tag facets.
CELL_NAMES = frozenset({DOMAIN})

__all__ = ["DOMAIN", "INNER_WALL", "OUTER_WALL", "BASE", "TOP", "DISC", "AXIS",
           "IDS", "CELL_NAMES"]
