#!/usr/bin/env bash
# Run (or resume) every reference scene in turn: bash run_all.sh [RUNS_DIR]
# Each run writes runs/reference/<scene>/ (restart files every 0.02 s);
# re-running this script resumes unfinished runs and skips finished ones.
set -u
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../../.." && pwd)
runs=${1:-$root/runs/reference}
rheo=$root/.venv/bin/rheo
mkdir -p "$runs"
for name in reference_U054 reference_U170 reference_U017; do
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
