"""The reduced annular cell shared by the depth study and the reference runs.

Inner wall-grain centres at 6 mm (r_in = 6.22 mm at the grain faces,
r_in/d = 14), gap 15 d, d = 0.44 mm with 10 % polydispersity, rho_s = 1050,
the seed's contacts (Hooke kn = 1e4, kt = 2.85e3, e = 0.9, friction 0.1),
2000 Pa on the lid.  :func:`scene_text` writes one scene of it.
"""
D = 0.44e-3
R_IN = 6.22e-3

TEMPLATE = """# {header}
[scene]
name = "{name}"

[geometry]
r_in = {r_in_text}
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
base_friction = {base_friction}
polydispersity = 0.1
duration = {duration}
load_time = 0.06
snapshot_interval = 0.01
contact_interval = 0.01
restart_interval = {restart}
np = 2
"""


def scene_text(header: str, name: str, *, U: float, depth_d: int, base_friction: float,
               duration: float, restart: float, r_in: float = R_IN, gap_d: float = 15) -> str:
    """TOML of the cell at ``depth_d`` grain diameters deep (``r_in`` at the
    inner wall-grain faces, gap ``gap_d`` diameters)."""
    r_in_text = "6.22e-3" if r_in == R_IN else f"{r_in:.6e}"   # reference scenes unchanged
    return TEMPLATE.format(header=header, name=name, U=U, r_in_text=r_in_text, r_out=r_in + gap_d * D,
                           depth=depth_d * D, base_friction=base_friction, duration=duration,
                           restart=restart)
