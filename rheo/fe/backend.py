"""The one place that loads dolfinx.

The binary wheel ships its MPI and PETSc libraries in ``dolfinx_solver``;
that module must be imported before ``dolfinx`` or loading fails with
``libmpi.so.12`` not found.  Every module of this project imports dolfinx
from here (``rheo.fe.backend``) and never directly; so does
:mod:`meshes`.
"""
import dolfinx_solver  # noqa: F401  (must precede dolfinx)
import dolfinx
import dolfinx.fem
import dolfinx.fem.petsc
import dolfinx.geometry
import dolfinx.io
import dolfinx.mesh
from mpi4py import MPI
from petsc4py import PETSc
import ufl

__all__ = ["dolfinx", "MPI", "PETSc", "ufl"]
