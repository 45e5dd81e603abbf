#!/usr/bin/env bash
# Turn a Chapter 3 bag (from scripts/fly_chapter3.sh, or `ros2 bag record` of /quad1/odom,
# /quad1/cmd_wrench, /quad1/adaptive_diagnostics) into the summary and Figures 3.1-3.8:
#   scripts/report_chapter3.sh runs/chapter3-.../bag [--controller KIND] [--out DIR]
set -eo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
quad_exec quad_bringup chapter3_report "$@"
