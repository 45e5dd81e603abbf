"""
``campaign FILE [--scheduler ADDRESS] [--workers N] [--out DIR] [--resume] [--only K]``.

Expands the campaign file, runs every run on Dask (a local cluster, one worker per core, or
the scheduler at ``--scheduler tcp://HOST:PORT``, whose workers must have this workspace),
and writes ``results.parquet``, ``results.csv``, ``campaign.html`` and its figures in the
output folder (default ``runs/campaign-<name>``).
"""

import argparse
import json
import os
import sys
import time

from quad_core.config import ConfigError

from .campaign import expand, iter_runs, load_campaign, size
from .engine import run_runs
from .report import succeeded, write_report
from .runners import base_document, execute, metrics_of
from . import table


def run_campaign(path, out_dir=None, scheduler=None, workers=None, resume=False,
                 progress=True, campaign=None):
    """
    Run a campaign file; write its table and report.

    :param path: campaign YAML.
    :param out_dir: output folder (default ``runs/campaign-<name>``).
    :param scheduler: a Dask scheduler's address, or None for a local cluster.
    :param workers: worker processes of the local cluster.
    :param resume: go on in an output folder that holds a campaign already (its cached runs
        are not run again).
    :param progress: print a progress bar.
    :param campaign: ``path`` already loaded (:func:`quad_campaign.campaign.load_campaign`),
        or None.
    :returns: (the table's rows, the output folder).
    :raises ConfigError: for a malformed file, or a folder of another campaign without
        ``resume``.
    """
    campaign = campaign or load_campaign(path)
    out_dir = out_dir or os.path.join('runs', 'campaign-' + campaign.name)
    if os.path.exists(os.path.join(out_dir, 'results.parquet')) and not resume:
        raise ConfigError('%s holds a campaign already: --resume to go on there, or --out '
                          'another folder' % out_dir)
    os.makedirs(out_dir, exist_ok=True)
    known = metrics_of(campaign)
    metric_names = list(campaign.metrics) or list(known)
    unknown = [m for m in metric_names if m not in known]
    if unknown:
        raise ConfigError('%s: metrics: %r is not a metric of %s (known: %s)' % (
            path, unknown[0], campaign.runner if ':' in campaign.runner else campaign.scenario,
            ', '.join(known)))
    # (the runs are made as the window takes them: the driver holds no campaign of documents)
    results = run_runs(iter_runs(campaign, base_document(campaign)), out_dir, scheduler,
                       workers, progress, total=size(campaign), runner=campaign.runner)
    rows = table.rows(results, campaign, metric_names)
    del results
    table.write(rows, table.columns(campaign, metric_names), out_dir)
    write_report(campaign, rows, metric_names, out_dir)
    return rows, out_dir


def main(argv=None):
    """Entry point of ``campaign`` (``scripts/campaign.sh``)."""
    ap = argparse.ArgumentParser(description='Run an experiment campaign on Dask.')
    ap.add_argument('file', help='campaign YAML (share/quad_campaign/campaigns/ has examples)')
    ap.add_argument('--scheduler', default=None, metavar='ADDRESS',
                    help='a running Dask scheduler, tcp://HOST:PORT (default: a local '
                    'cluster)')
    ap.add_argument('--workers', type=int, default=None,
                    help='worker processes of the local cluster (default: one per core)')
    ap.add_argument('--out', default=None, help='output folder (runs/campaign-<name>)')
    ap.add_argument('--resume', action='store_true',
                    help='go on in --out: the runs cached there are not run again')
    ap.add_argument('--only', type=int, default=None, metavar='K',
                    help='fly run K alone, here, and print its metrics (a replay)')
    a = ap.parse_args(argv)
    try:
        campaign = load_campaign(a.file)
        if a.only is not None:
            runs = expand(campaign, base_document(campaign))
            if not 0 <= a.only < len(runs):
                raise ConfigError('--only: the campaign has runs 0-%d' % (len(runs) - 1))
            run = runs[a.only]
            run_dir = os.path.join(a.out or os.path.join('runs', 'campaign-' + campaign.name),
                                   'only', 'run-%d' % run.index)
            print(json.dumps({'run': run.index, 'values': run.values,
                              'result': execute(run.spec, os.path.abspath(run_dir))},
                             indent=1, default=str))
            return 0
        t0 = time.monotonic()
        rows, out = run_campaign(a.file, a.out, a.scheduler, a.workers, a.resume,
                                 campaign=campaign)
    except ConfigError as exc:
        print('error: %s' % exc, file=sys.stderr)
        return 2
    ok = sum(r['status'] == 'ok' for r in rows)
    good = sum(succeeded(r, campaign.success) for r in rows) if campaign.success else None
    print('campaign %s: %d runs, %d ok, %d failed%s, %.0f s; table: %s; report: %s' % (
        campaign.name, len(rows), ok, len(rows) - ok,
        '' if good is None else ', %d within %s' % (good, json.dumps(campaign.success)),
        time.monotonic() - t0, os.path.join(out, 'results.parquet'),
        os.path.join(out, 'campaign.html')))
    return 0 if ok == len(rows) else 3


if __name__ == '__main__':
    sys.exit(main())
