#!/usr/bin/env bash
# Run (or resume) every depth-study scene in turn: bash run_all.sh [RUNS_DIR]
# Each run writes runs/depth_study/<scene>/ (restart files every 0.025 s);
# re-running this script resumes unfinished runs and skips finished ones.
set -u
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../../.." && pwd)
runs=${1:-$root/runs/depth_study}
rheo=$root/.venv/bin/rheo
mkdir -p "$runs"
for name in depth6d_basefric depth6d_basesmooth depth10d_basesmooth depth14d_basesmooth depth20d_basesmooth; do
  scene=$here/$name.toml
  name=$(basename "$scene" .toml)
  out=$runs/$name
  if [ -f "$out/manifest.json" ] && grep -q '"state": "finished"' "$out/manifest.json"; then
    echo "$name: finished"; continue
  fi
  resume=""
  [ -f "$out/manifest.json" ] && resume="--resume"
  echo "$name: running $resume ($(date -u +%H:%M:%S))"
  "$rheo" dem run "$scene" --out "$out" --np 2 --quiet $resume || echo "$name: FAILED"
done
