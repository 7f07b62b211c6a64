#!/usr/bin/env bash
# Run (or resume) every reference scene in turn: bash run_all.sh [RUNS_DIR]
# U = 17 mm/s is then extended from 0.6 to 0.9 s of shear: its torque settles
# within 5 % only after 0.3 s, and the averaging window must be >= 0.5 s.
here=$(cd "$(dirname "$0")" && pwd)
runs=${1:-$here/../../../runs/reference}
bash "$here/../run_scenes.sh" "$here" "$runs" reference_U054 reference_U170 reference_U017 second_U100
rheo=$here/../../../.venv/bin/rheo
if grep -Eq '"duration": 0\.6,?$' "$runs/reference_U017/manifest.json" 2>/dev/null; then
  "$rheo" dem run "$here/reference_U017.toml" --out "$runs/reference_U017" --np 2 --quiet --resume --extend 0.9
fi
