#!/usr/bin/env bash
# Run one node as `ros2 run PKG EXE [ARGS...]` would (uses ros2 when present), e.g.
#   scripts/run_node.sh quad_sim sim_node --ros-args -r __ns:=/quad1 -p use_sim_time:=true
set -eo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
quad_exec "$@"
