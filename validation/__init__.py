"""Fits of the models to coarse-grained DEM and FE-versus-DEM reports (``rheo validate``).
May import rheo (core, laws, fe, solvers) and dem; rheo imports validation only from rheo.cli.
"""
