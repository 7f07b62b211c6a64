#!/usr/bin/env bash
# Regenerate the committed FE-versus-DEM reports from the committed reference data
# (fits and FE solves only; the DEM runs are in validation/dem_reference).
#   bash validation/make_reports.sh
# The reference report also predicts the transfer cell (a second geometry and
# speed kept out of every fit) and shows the parameters of the report before
# issue 10 (mirrored wall branches, no base/lid contacts, sqrt(J2), free mu_i).
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
ref=validation/dem_reference/reference       # relative: the reports record their command
rheo=.venv/bin/rheo
cd "$root"
"$rheo" validate "$ref"/reference_U017 "$ref"/reference_U054 "$ref"/reference_U170 \
    --predict validation/dem_reference/transfer/transfer_U080 \
    --previous validation/reports/reference/params_before_issue10.csv \
    --out validation/reports/reference
"$rheo" validate "$ref"/second_U100 --previous validation/reports/second_U100/params_before_issue10.csv \
    --out validation/reports/second_U100
