#!/usr/bin/env bash
# Run (or resume) DEM scenes in turn: bash run_scenes.sh STUDY_DIR RUNS_DIR NAME...
# Each run writes RUNS_DIR/<NAME>/ (with restart files); re-running resumes
# unfinished runs and skips finished ones.
set -u
here=$(cd "$1" && pwd)
runs=$2
shift 2
root=$(cd "$(dirname "$0")/../.." && pwd)
rheo=$root/.venv/bin/rheo
mkdir -p "$runs"
for name in "$@"; do
  scene=$here/$name.toml
  out=$runs/$name
  if [ -f "$out/manifest.json" ] && grep -q '"state": "finished"' "$out/manifest.json"; then
    echo "$name: finished"; continue
  fi
  resume=""
  [ -f "$out/manifest.json" ] && resume="--resume"
  echo "$name: running $resume ($(date -u +%H:%M:%S))"
  "$rheo" dem run "$scene" --out "$out" --np 2 --quiet $resume || echo "$name: FAILED"
done
