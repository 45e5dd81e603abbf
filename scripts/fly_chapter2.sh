#!/usr/bin/env bash
# The Chapter 2 LQR flight as a node graph (clock, simulator, controller), with its summary
# beside the offline lock-step run. Options: --duration S, --rtf X, --run-dir DIR, --domain-id N.
set -eo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$QUAD_ROOT"
quad_exec quad_bringup chapter2 "$@"
