#!/usr/bin/env bash
# Turn a formation bag (from scripts/fly.sh, or `ros2 bag record` of the same topics) into
# report.json and the figures: scripts/report.sh runs/formation-.../bag [--out DIR]
# [--config formation.yaml] [--no-offline] [--video]
set -eo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
quad_exec quad_bringup report "$@"
