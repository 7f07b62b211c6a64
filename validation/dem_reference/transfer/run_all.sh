#!/usr/bin/env bash
# Run (or resume) the transfer-test scene: bash run_all.sh [RUNS_DIR]
here=$(cd "$(dirname "$0")" && pwd)
runs=${1:-$here/../../../runs/transfer}
bash "$here/../run_scenes.sh" "$here" "$runs" transfer_U080
