#!/usr/bin/env bash
# The Chapter 3 flights (thesis section 3.6) as a node graph (clock, simulator, controller,
# recorder) beside the offline lock-step run, with figures like thesis Figures 3.1-3.8:
#   scripts/fly_chapter3.sh --controller robust_adaptive|saturated_robust_adaptive
#   scripts/fly_chapter3.sh --compare     (offline: LQR vs both adaptive, nominal model off)
# Options: --duration S (120), --rtf X (0: as fast as possible), --offline-only, --run-dir DIR.
set -eo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$QUAD_ROOT"
quad_exec quad_bringup chapter3 "$@"
