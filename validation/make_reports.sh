#!/usr/bin/env bash
# Regenerate the committed FE-versus-DEM reports from the committed reference data
# (fits and FE solves only; the DEM runs are in validation/dem_reference).
#   bash validation/make_reports.sh
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
ref=$root/validation/dem_reference/reference
rheo=$root/.venv/bin/rheo
cd "$root"
"$rheo" validate "$ref"/reference_U017 "$ref"/reference_U054 "$ref"/reference_U170 \
    --out validation/reports/reference
"$rheo" validate "$ref"/second_U100 --out validation/reports/second_U100
