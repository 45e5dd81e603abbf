#!/usr/bin/env bash
# A scenario offline (no ROS graph: the same cores in one lock-step loop), with the summary the
# graph run prints for its offline half:
#   scripts/offline.sh --scenario chapter2|chapter3|formation [--duration S] [--config FILE]
#                      [--controller robust_adaptive|saturated_robust_adaptive]
set -eo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$QUAD_ROOT"
quad_exec quad_bringup offline "$@"
