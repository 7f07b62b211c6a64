"""Finite-element problems (dolfinx): domains, boundary data, the prescribed-stress fluidity
problem, the coupled swirl, meridional and planar problems, the Newton driver, output.
May import rheo.core, rheo.laws and meshes; dolfinx only through rheo.fe.backend."""
