"""Write the depth-study scenes (seed Fig. 7.4 finding on the reduced cell).

Reduced annular cell: inner wall-grain centres at 6 mm (r_in = 6.22 mm at the
grain faces, r_in/d = 14), gap 15 d, d = 0.44 mm, the seed's contacts
(Hooke kn = 1e4, kt = 2.85e3, e = 0.9, friction 0.1), 2000 Pa on the lid,
U = 54 mm/s.  Varied: depth (6, 10, 14, 20 d) and the friction of the flat
base and lid (0.1 or 0).  Each run shears 0.15 s and samples the last 0.05 s.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from cell import scene_text  # noqa: E402

CASES = [(6, 0.1), (6, 0.0), (10, 0.0), (14, 0.0), (20, 0.0)]

if __name__ == "__main__":
    here = Path(__file__).parent
    for n, mu_b in CASES:
        tag = "fric" if mu_b else "smooth"
        name = f"depth{n}d_base{tag}"
        text = scene_text(f"depth study: depth {n} d, base/lid friction {mu_b}", name, U=0.054,
                          depth_d=n, base_friction=mu_b, duration=0.15, restart=0.025)
        (here / f"{name}.toml").write_text(text)
