#!/usr/bin/env bash
# Benchmarks (a table, not a test): offline steps per second, node-graph loop latency beside a
# bare rclpy round trip, real-time factor and CPU per node.
set -eo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$QUAD_ROOT"
quad_exec quad_bench benchmark "$@"
