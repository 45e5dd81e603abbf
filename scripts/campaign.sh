#!/usr/bin/env bash
# An experiment campaign on Dask (a local cluster, or --scheduler tcp://HOST:PORT):
#   scripts/campaign.sh FILE [--scheduler ADDRESS] [--workers N] [--out DIR] [--resume]
#                            [--only K]
# Shipped campaigns: ros_ws/src/quad_campaign/campaigns/*.yaml. Writes results.parquet,
# results.csv and campaign.html in --out (default runs/campaign-<name>).
set -eo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$QUAD_ROOT"
quad_exec quad_campaign campaign "$@"
