"""Write the depth-study scenes (seed Fig. 7.4 finding on the reduced cell).

Reduced annular cell: inner wall-grain centres at 6 mm (r_in = 6.22 mm at the
grain faces, r_in/d = 14), gap 15 d, d = 0.44 mm, the seed's contacts
(Hooke kn = 1e4, kt = 2.85e3, e = 0.9, friction 0.1), 2000 Pa on the lid,
U = 54 mm/s.  Varied: depth (6, 10, 14, 20 d) and the friction of the flat
base and lid (0.1 or 0).  Each run shears 0.15 s and samples the last 0.05 s.
"""
from pathlib import Path

D = 0.44e-3
TEMPLATE = """# depth study: depth {n} d, base/lid friction {mu_b}
[scene]
name = "depth{n}d_base{tag}"

[geometry]
r_in = 6.22e-3
r_out = {r_out:.6e}
depth = {depth:.6e}

[material]
d = 0.44e-3
rho_s = 1050.0

[loading]
p = 2000.0
U = 0.054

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
base_friction = {mu_b}
polydispersity = 0.1
duration = 0.15
load_time = 0.06
snapshot_interval = 0.01
contact_interval = 0.01
restart_interval = 0.025
np = 2
"""

CASES = [(6, 0.1), (6, 0.0), (10, 0.0), (14, 0.0), (20, 0.0)]

if __name__ == "__main__":
    here = Path(__file__).parent
    for n, mu_b in CASES:
        tag = "fric" if mu_b else "smooth"
        text = TEMPLATE.format(n=n, mu_b=mu_b, tag=tag, r_out=6.22e-3 + 15 * D, depth=n * D)
        (here / f"depth{n}d_base{tag}.toml").write_text(text)
