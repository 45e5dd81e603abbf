#!/usr/bin/env bash
# The test suite: unit tests of the pure cores and integration tests that start the real node
# executables as separate processes, each in its own ROS domain. Sets everything up first if
# needed. Extra arguments go to pytest (e.g. -k lqr).
set -eo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$QUAD_ROOT"
# (pytest.ini: options and the root.) Two pytest-xdist workers (QUAD_TEST_WORKERS; 0: none,
# in this process): the integration tests wait for processes much of the time, and each
# worker has ROS domains of its own (quad_bringup/test/conftest.py). Every run lists its 15
# slowest tests and why they are slow.
python -m pytest -n "${QUAD_TEST_WORKERS:-2}" --dist loadgroup --durations=15 ros_ws/src "$@"
