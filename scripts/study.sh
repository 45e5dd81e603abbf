#!/usr/bin/env bash
# The thesis's information on formations nobody tuned: N seeded random formations flown
# offline with the thesis's information (Kalman filter, and the polynomial fit as baseline)
# and with the extended information; a table, a figure and the floors.
# Usage: scripts/study.sh [--count 100] [--seed 1] [--rate HZ] [--flights thesis,thesis_fit,extended]
#                         [--out runs/formation_study]
set -eo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$QUAD_ROOT"
quad_exec quad_study formation_study "$@"
