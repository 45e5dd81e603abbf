#!/usr/bin/env bash
# Benchmarks (a table, not a test): offline steps per second, node-graph loop latency beside a
# bare rclpy round trip, real-time factor and CPU per node. --scaling, --free-running,
# --kill-stress (what a SIGKILL costs the survivors, per transport), --engines (native and
# MuJoCo: cost per step and per period, the 5-agent graph's real-time factor): see quad_bench;
# --campaign [--runs N]: a campaign's throughput against single runs (quad_campaign).
set -eo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$QUAD_ROOT"
for arg in "$@"; do
  if [ "$arg" = "--campaign" ]; then
    quad_exec quad_campaign campaign_benchmark "$@"
    exit $?
  fi
done
quad_exec quad_bench benchmark "$@"
