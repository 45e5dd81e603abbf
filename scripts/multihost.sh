#!/usr/bin/env bash
# The formation split over three hosts on one machine: network namespaces ground (clock,
# leader, topology manager, recorder), a (agents 1-2) and b (agents 3-5) joined by veth links
# to a bridge, UDP only (no shared memory). Options: --discovery multicast|server,
# --netem "delay 5ms loss 1%" (host b's link), --partition-b AT:FOR (wall s), and any
# formation_flight option (--duration, --rtf, --no-lockstep, --run-dir). Needs root. Always
# removes the namespaces and links it made.
set -eo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$QUAD_ROOT"
quad_exec quad_netlab multihost "$@"
