"""Write the transfer-test DEM scene: a second geometry kept out of every fit.

The reference cell (``../reference``) has r_in = 6.22 mm (r_in/d = 14.1), a
gap of 15 d and U in {17, 54, 100, 170} mm/s.  This cell differs by more than
30 % in both length ratios and runs at a speed not in that set:
inner wall-grain centres at 4.0 mm (r_in = 4.22 mm at the faces, r_in/d = 9.6,
-32 %), gap 10 d (-33 %), U = 80 mm/s.  Same grains, contacts, depth (6 d),
frictionless base and lid and 2000 Pa as the reference runs.  Shear 0.45 s:
averaging from 0.1 s gives 0.35 s of steady shear.

    python make_scenes.py && bash run_all.sh [RUNS_DIR]
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from cell import D, scene_text  # noqa: E402

R_IN = 4.0e-3 + D / 2
GAP_D = 10
SPEED = 0.080

if __name__ == "__main__":
    here = Path(__file__).parent
    name = "transfer_U080"
    text = scene_text(f"transfer-test DEM run: r_in/d = {R_IN / D:.2f}, gap {GAP_D} d, "
                      f"U = {SPEED} m/s", name, U=SPEED, depth_d=6, base_friction=0.0,
                      duration=0.45, restart=0.02, r_in=R_IN, gap_d=GAP_D)
    (here / f"{name}.toml").write_text(text)
