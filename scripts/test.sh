#!/usr/bin/env bash
# The test suite: unit tests of the pure cores and integration tests that start the real node
# executables as separate processes, each in its own ROS domain. Sets everything up first if
# needed. Extra arguments go to pytest (e.g. -k lqr).
set -eo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$QUAD_ROOT"
python -m pytest -p no:cacheprovider --import-mode=importlib ros_ws/src "$@"
