#!/usr/bin/env bash
# Agent N of the formation in this terminal: its simulator, controller and estimator (each with
# `ros2 run` where ros2cli is installed), from the same graph description as scripts/fly.sh;
# they stop when the flight started by scripts/run_ground.sh ends. Usage: run_agent.sh N
# [same options as run_ground.sh].
set -eo pipefail
if [ $# -lt 1 ] || ! [[ "$1" =~ ^[0-9]+$ ]]; then
  echo "usage: $0 N [--domain-id D] [--config FILE] [fly options]" >&2
  exit 2
fi
agent=$1
shift
. "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$QUAD_ROOT"
quad_exec quad_bringup formation_flight --plan terminals --host "agent$agent" "$@"
