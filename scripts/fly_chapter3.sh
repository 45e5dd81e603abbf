#!/usr/bin/env bash
# The Chapter 3 flights (thesis section 3.6) as a node graph (clock, simulator, controller,
# recorder) beside the offline lock-step run, with figures like thesis Figures 3.1-3.8:
#   scripts/fly_chapter3.sh --controller robust_adaptive|saturated_robust_adaptive
#   scripts/fly_chapter3.sh --compare     (offline: LQR vs both adaptive, nominal model off)
#   scripts/fly_chapter3.sh --maps [--grid N] | --disturbances   (offline campaigns on Dask,
#     quad_campaign.studies: --scheduler tcp://HOST:PORT, --workers N, --run-dir DIR)
# Options: --duration S (120), --rtf X (0: as fast as possible), --offline-only, --run-dir DIR.
set -eo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$QUAD_ROOT"
case " $* " in
    *" --maps "* | *" --disturbances "*) quad_exec quad_campaign studies "$@" ;;
    *) quad_exec quad_bringup chapter3 "$@" ;;
esac
