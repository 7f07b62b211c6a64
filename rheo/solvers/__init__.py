"""Scene solvers (scene -> mesh -> FE problem -> Result), one contract
``Solver(scene).solve(U=... | mu_i=...) -> Result``, and ``choose``/``solve``/``sweep``.
May import rheo.core, rheo.laws, rheo.fe and meshes."""
