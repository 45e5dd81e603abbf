#!/usr/bin/env bash
# The test suite: unit tests of the pure cores and integration tests that start the real node
# executables as separate processes, each in its own ROS domain. Sets everything up first if
# needed. Extra arguments go to pytest (e.g. -k lqr).
set -eo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$QUAD_ROOT"
# (pytest.ini: options and the root.) QUAD_TEST_WORKERS=2 runs the tests on two pytest-xdist
# workers, each with ROS domains of its own (quad_bringup/test/conftest.py); the default, 0,
# runs them in this process, one after the other (two workers on 2 cores loaded the machine
# so much that a recorder missed a 2 s lock-step wait). Every run lists its 15 slowest tests
# and why they are slow.
python -m pytest -n "${QUAD_TEST_WORKERS:-0}" --dist loadgroup --durations=15 ros_ws/src "$@"
