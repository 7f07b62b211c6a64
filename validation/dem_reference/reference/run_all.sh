#!/usr/bin/env bash
# Run (or resume) every reference scene in turn: bash run_all.sh [RUNS_DIR]
here=$(cd "$(dirname "$0")" && pwd)
exec bash "$here/../run_scenes.sh" "$here" "${1:-$here/../../../runs/reference}" reference_U054 reference_U170 reference_U017 second_U100
