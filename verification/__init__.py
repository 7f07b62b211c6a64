"""Independent reference solutions (scipy's solve_bvp, no finite elements) that the
tests and benchmarks check the FE solvers against.  May import rheo.laws only."""
