"""Write the reference DEM scenes (one per inner-wall speed).

Reduced annular cell of the depth study (validation/dem_reference/depth_study):
inner wall-grain centres at 6 mm (r_in = 6.22 mm at the grain faces,
r_in/d = 14), gap 15 d, depth 6 d (the smallest depth whose coarse-grained
stress follows the torque balance within 5 % without base friction), d =
0.44 mm with 10 % polydispersity, rho_s = 1050, Hooke kn = 1e4, kt = 2.85e3,
e = 0.9 (damping derived from e), friction 0.1, frictionless base and lid,
2000 Pa on the lid, dt derived (<= 20 % of t_c).  U = 17, 54, 170 mm/s.
Shear 0.6 s: a torque plateau within ~0.05 s, then >= 0.5 s of averaging.

A second, smaller data set (issue 6: the pipeline must be general) comes
from the same driver and cell at another speed, U = 100 mm/s, sheared for
0.3 s only: ``second_U100.toml``.
"""
from pathlib import Path

D = 0.44e-3
TEMPLATE = """# {kind} DEM run: reduced annular cell, U = {U} m/s
[scene]
name = "{kind}_U{tag}"

[geometry]
r_in = 6.22e-3
r_out = {r_out:.6e}
depth = {depth:.6e}

[material]
d = 0.44e-3
rho_s = 1050.0

[loading]
p = 2000.0
U = {U}

[model]
name = "cooperative"
mu_s = 0.26
b = 1.38
A = 0.401

[dem]
kn = 1.0e4
kt = 2.85e3
restitution = 0.9
friction = 0.1
base_friction = 0.0
polydispersity = 0.1
duration = {duration}
load_time = 0.06
snapshot_interval = 0.01
contact_interval = 0.01
restart_interval = 0.02
np = 2
"""

SPEEDS = {"054": 0.054, "170": 0.170, "017": 0.017}
SECOND = {"100": 0.100}          # second, smaller data set

if __name__ == "__main__":
    here = Path(__file__).parent
    runs = [("reference", SPEEDS, 0.6), ("second", SECOND, 0.3)]
    for kind, speeds, duration in runs:
        for tag, U in speeds.items():
            text = TEMPLATE.format(kind=kind, U=U, tag=tag, r_out=6.22e-3 + 15 * D, depth=6 * D,
                                   duration=duration)
            (here / f"{kind}_U{tag}.toml").write_text(text)
