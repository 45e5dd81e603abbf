#!/usr/bin/env bash
# The test suite: unit tests of the pure cores and integration tests that start the real node
# executables as separate processes, each in its own ROS domain. Sets everything up first if
# needed. Extra arguments go to pytest (e.g. -k lqr).
set -eo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$QUAD_ROOT"
# (pytest.ini: options and the root; every run lists its 15 slowest tests)
python -m pytest --durations=15 ros_ws/src "$@"
