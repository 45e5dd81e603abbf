#!/usr/bin/env bash
# The main job: fly the Chapter 2 scenario as a ROS 2 node graph (clock, simulator and
# controller processes), then print its summary beside the offline lock-step run.
# Options go to the flight tool: --duration S, --rtf X (0: as fast as possible),
# --run-dir DIR, --domain-id N. Sets everything up first if needed.
set -eo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$QUAD_ROOT"
quad_exec quad_bringup flight "$@"
