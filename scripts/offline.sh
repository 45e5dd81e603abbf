#!/usr/bin/env bash
# A scenario offline (no ROS graph: the same cores in one lock-step loop), with the summary the
# graph run prints for its offline half:
#   scripts/offline.sh --scenario chapter2|chapter3|formation [--duration S] [--config FILE]
#                      [--controller robust_adaptive|saturated_robust_adaptive]
#   scripts/offline.sh --scenario formation --sweep-graphs N [--seed S] [--config FILE]
#                      [--out DIR] [--scheduler tcp://HOST:PORT] [--workers N] [--resume]
#     the digraph sweep, a campaign on Dask (quad_campaign.studies)
set -eo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$QUAD_ROOT"
case " $* " in
    *" --sweep-graphs "*) quad_exec quad_campaign studies "$@" ;;
    *) quad_exec quad_bringup offline "$@" ;;
esac
