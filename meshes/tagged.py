"""The :class:`TaggedMesh` every builder returns."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from rheo.fe.backend import dolfinx

from .tags import CELL_NAMES


@dataclass
class TaggedMesh:
    """A dolfinx mesh with named physical tags.

    Attributes
    ----------
    mesh : dolfinx.mesh.Mesh
        The (distributed) mesh; coordinates in metres.
    cell_tags, facet_tags : dolfinx.mesh.MeshTags
        Cell and facet markers whose values are the ids of :data:`names`.
    names : dict[str, int]
        Physical-group name -> id for the groups present in this mesh
        (a subset of :data:`meshes.tags.IDS`).
    msh : bytes or None
        Text of gmsh's own ``.msh`` file, kept on rank 0 (``None`` elsewhere)
        so that :meth:`write` works after gmsh has been finalised.
    """

    mesh: dolfinx.mesh.Mesh
    cell_tags: dolfinx.mesh.MeshTags
    facet_tags: dolfinx.mesh.MeshTags
    names: dict[str, int]
    msh: bytes | None = field(default=None, repr=False)

    def _id(self, name: str, cell: bool) -> int:
        valid = sorted(n for n in self.names if (n in CELL_NAMES) == cell)
        if name not in valid:
            kind = "cell" if cell else "facet"
            raise KeyError(f"unknown {kind} tag {name!r}; valid names: {valid}")
        return self.names[name]

    def facets(self, name: str):
        """Local indices of the facets tagged ``name`` (e.g. ``"inner_wall"``).

        Raises
        ------
        KeyError
            If ``name`` is not a facet tag of this mesh; the message lists
            the valid names.
        """
        return self.facet_tags.find(self._id(name, cell=False))

    def cells(self, name: str = "domain"):
        """Local indices of the cells tagged ``name`` (default ``"domain"``)."""
        return self.cell_tags.find(self._id(name, cell=True))

    def write(self, path_stem) -> tuple[Path, Path]:
        """Write ``<stem>.msh`` (gmsh) and ``<stem>.xdmf`` (+ ``.h5``).

        The XDMF file holds the mesh (``"mesh"``) and the tags
        ``"facet_tags"`` and ``"cell_tags"``; read it back with
        ``XDMFFile.read_mesh`` / ``read_meshtags``.  Collective in MPI.

        Returns
        -------
        (Path, Path)
            Paths of the ``.msh`` and ``.xdmf`` files.
        """
        comm = self.mesh.comm
        msh_path, xdmf_path = Path(f"{path_stem}.msh"), Path(f"{path_stem}.xdmf")
        if not comm.bcast(self.msh is not None, root=0):
            raise RuntimeError("no gmsh .msh text stored; build the mesh with "
                               "a meshes builder to be able to write it")
        if comm.rank == 0:
            msh_path.parent.mkdir(parents=True, exist_ok=True)
            msh_path.write_bytes(self.msh)
        comm.barrier()
        tdim = self.mesh.topology.dim
        self.mesh.topology.create_connectivity(tdim - 1, tdim)
        with dolfinx.io.XDMFFile(comm, str(xdmf_path), "w") as xdmf:
            xdmf.write_mesh(self.mesh)
            self.facet_tags.name = "facet_tags"
            self.cell_tags.name = "cell_tags"
            xdmf.write_meshtags(self.facet_tags, self.mesh.geometry)
            xdmf.write_meshtags(self.cell_tags, self.mesh.geometry)
        return msh_path, xdmf_path
