#!/usr/bin/env bash
# The test suite: unit tests of the pure cores and integration tests that start the real node
# executables as separate processes, each in its own ROS domain. Sets everything up first if
# needed. Extra arguments go to pytest (e.g. -k lqr).
set -eo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$QUAD_ROOT"
# (pytest.ini: options and the root.) Two pytest-xdist workers (QUAD_TEST_WORKERS; one on a
# one-core machine, 0: in this process): one runs the integration tests one after the other (one
# group, ros_ws/src/conftest.py: one graph of processes at a time), the other the pure tests
# beside it; each worker has ROS domains of its own (quad_bringup/test/conftest.py). Every run
# lists its 15 slowest tests and why they are slow.
workers=${QUAD_TEST_WORKERS:-$(( $(nproc) > 1 ? 2 : 0 ))}
python -m pytest -n "$workers" --dist loadgroup --durations=15 ros_ws/src "$@"
