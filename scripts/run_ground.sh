#!/usr/bin/env bash
# The formation one terminal at a time, the user's way: this terminal runs the clock, the
# virtual leader, the topology manager and the recorder (each with `ros2 run` where ros2cli is
# installed); `scripts/run_agent.sh N` in other terminals runs agent N's simulator, controller
# and estimator. The flight starts once every agent is up (within 300 s) and is reported here.
# Give every terminal the same options (--domain-id, --config, --duration, --rtf, --layout).
set -eo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$QUAD_ROOT"
quad_exec quad_bringup formation_flight --plan terminals --host ground "$@"
