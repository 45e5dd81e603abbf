"""
``scripts/benchmark.sh --campaign [--runs N] [--single K] [--workers W]``: campaign throughput.

A table, not a test, both halves measured in the same run: the single-run rate (K runs of the
digraph campaign flown one after the other in this process) and the campaign's throughput
(N runs of it on a local Dask cluster of W workers, the cluster's start included, nothing
cached), and their ratio to W times the single-run rate (the floor: 0.85). Also the driver's
peak memory before and after the campaign (results stream to the cache, so it should not grow
with N).
"""

import argparse
import dataclasses
import itertools
import os
import resource
import shutil
import sys
import tempfile
import time

from .campaign import iter_runs, load_campaign, size
from .engine import run_runs
from .runners import base_document, execute

#: the campaign flown: the shipped digraph campaign, its repeat set by ``--runs``
CAMPAIGN = os.path.join('campaigns', 'graph_pairs.yaml')
#: throughput floor: the share of W x the single-run rate
FLOOR = 0.85


def _shipped():
    from quad_bringup.scenario import share_file
    return share_file('quad_campaign', CAMPAIGN)


def _peak_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def main(argv=None):
    """Entry point of ``campaign_benchmark``: print the table."""
    ap = argparse.ArgumentParser(description='Campaign throughput against single runs.')
    ap.add_argument('--campaign', action='store_true', help='(the switch benchmark.sh passes)')
    ap.add_argument('--runs', type=int, default=1000, help='runs of the campaign (1000)')
    ap.add_argument('--single', type=int, default=10, help='runs flown one by one (10)')
    ap.add_argument('--workers', type=int, default=os.cpu_count(),
                    help='local cluster workers (default: the cores)')
    a = ap.parse_args(argv)
    c = dataclasses.replace(load_campaign(_shipped()), repeat=a.runs)
    t0 = time.monotonic()
    for r in itertools.islice(iter_runs(c, base_document(c)), a.single):
        execute(r.spec)
    single = a.single / (time.monotonic() - t0)
    mem0 = _peak_mb()
    out = tempfile.mkdtemp(prefix='quad-campaign-bench-')
    try:
        t0 = time.monotonic()
        results = run_runs(iter_runs(c, base_document(c)), out, workers=a.workers,
                           progress=True, total=size(c))
        wall = time.monotonic() - t0
    finally:
        shutil.rmtree(out, ignore_errors=True)
    failed = sum(r['status'] != 'ok' for r in results)
    rate = len(results) / wall
    ratio = rate / (a.workers * single)
    rows = [('single runs, one after the other (runs/s, %d runs of %g s)'
             % (a.single, c.duration_s), '%.3f' % single),
            ('campaign on a local cluster of %d workers (runs/s, %d runs, %d failed, %.0f s '
             'wall with the start)' % (a.workers, len(results), failed, wall), '%.3f' % rate),
            ('campaign / (%d x single)   floor %.2f' % (a.workers, FLOOR),
             '%.2f %s' % (ratio, 'met' if ratio >= FLOOR else 'NOT met')),
            ('driver peak memory before / after the campaign (MB)',
             '%.0f / %.0f' % (mem0, _peak_mb()))]
    width = max(len(r[0]) for r in rows)
    print('%-*s  %s' % (width, 'measure', 'value'))
    print('-' * (width + 14))
    for r in rows:
        print('%-*s  %s' % (width, r[0], r[1]))
    return 0 if ratio >= FLOOR and not failed else 1


if __name__ == '__main__':
    sys.exit(main())
