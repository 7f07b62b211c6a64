"""rheo: dense granular flow in annular shear cells, in pipeline order
scene (core) -> laws -> FE problems (fe) -> scene solvers (solvers) -> CLI.

``rheo.solve(scene)`` and ``rheo.sweep(scene, out)`` do what ``rheo solve``
does; they are loaded on first use, so ``import rheo.core.scene`` needs no dolfinx.
Rooms and what each may import (checked by tests/test_layout.py):

* :mod:`rheo.laws` - nothing of rheo;
* :mod:`rheo.core` - laws;
* :mod:`rheo.fe` - core, laws, :mod:`meshes`;
* :mod:`rheo.solvers` - core, laws, fe, :mod:`meshes`;
* :mod:`rheo.cli` - everything, and the only module that imports ``dem`` and ``validation``.
"""
__all__ = ["solve", "sweep", "choose", "Result"]


def __getattr__(name):
    if name in __all__:
        from .solvers import base
        return getattr(base, name)
    raise AttributeError(f"module 'rheo' has no attribute {name!r}")
