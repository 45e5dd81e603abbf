#!/usr/bin/env bash
# The main job: the Chapter 4 formation (virtual leader, topology manager, 5 x simulator,
# controller and estimator, recorder) as a ROS 2 node graph, each node its own process; ends
# by itself after the duration and leaves a run folder with the bag, metrics.json and figures.
# Options go to the formation_flight tool: --duration S (default 20), --rtf X (0: as fast as
# possible), --config FILE, --run-dir DIR, --domain-id N. Sets everything up first if needed.
set -eo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$QUAD_ROOT"
quad_exec quad_bringup formation_flight "$@"
