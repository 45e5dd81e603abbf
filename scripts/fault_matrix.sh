#!/usr/bin/env bash
# The fault matrix: the default formation flown once per fault (SIGKILL of each node kind and
# SIGSTOP of an estimator at 5 s, a second /clock publisher, a second graph in the same
# domain, NaN and garbage on every input topic, an estimate that goes silent), one table of
# what happened. Options: --rows a,b (see --help), --duration S, --out DIR.
set -eo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$QUAD_ROOT"
quad_exec quad_bench fault_matrix "$@"
