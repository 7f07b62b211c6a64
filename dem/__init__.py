"""DEM of the annular Couette cell with LIGGGHTS (see docs/dem.md).

Modules: ``config`` (the ``[dem]`` table), ``contact`` (Hooke contact
relations), ``cell`` (geometry and the lid STL), ``script`` (LIGGGHTS inputs),
``run`` (the driver and run directories), ``cli`` (``rheo dem``),
``readers`` (dump files), ``walls`` (wall torque and stress), ``steady``
(torque plateau).  May import rheo.core (scenes, table checkers, provenance,
profiles) and rheo.laws; never rheo.fe, rheo.solvers or validation.
"""
