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
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from cell import scene_text  # noqa: E402

SPEEDS = {"054": 0.054, "170": 0.170, "017": 0.017}
SECOND = {"100": 0.100}          # second, smaller data set

if __name__ == "__main__":
    here = Path(__file__).parent
    runs = [("reference", SPEEDS, 0.6), ("second", SECOND, 0.3)]
    for kind, speeds, duration in runs:
        for tag, U in speeds.items():
            name = f"{kind}_U{tag}"
            text = scene_text(f"{kind} DEM run: reduced annular cell, U = {U} m/s", name, U=U,
                              depth_d=6, base_friction=0.0, duration=duration, restart=0.02)
            (here / f"{name}.toml").write_text(text)
