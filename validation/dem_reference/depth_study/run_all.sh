#!/usr/bin/env bash
# Run (or resume) every depth_study scene in turn: bash run_all.sh [RUNS_DIR]
here=$(cd "$(dirname "$0")" && pwd)
exec bash "$here/../run_scenes.sh" "$here" "${1:-$here/../../../runs/depth_study}" depth6d_basefric depth6d_basesmooth depth10d_basesmooth depth14d_basesmooth depth20d_basesmooth
