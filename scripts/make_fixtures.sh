#!/usr/bin/env bash
# Reference trajectories of today's cores as test fixtures (ros_ws/src/quad_offline/test/
# fixtures/*.npz): short offline runs of Chapter 2, Chapter 3 (both adaptive cores) and the
# formation (thesis and extended information) with the shipped configuration. Run it only
# for a change meant to change results; a change meant to make a core faster must reproduce
# the stored ones (test_fixtures.py).
set -eo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$QUAD_ROOT"
quad_exec quad_offline make_fixtures ros_ws/src/quad_offline/test/fixtures --src ros_ws/src "$@"
