"""
Today's studies as campaigns: the digraph sweep, the convergence maps, the disturbance study.

Each is a shipped campaign file run on Dask like any other (:func:`quad_campaign.cli.run_campaign`:
a local cluster or ``--scheduler``, a cache, ``--resume``, the table and ``campaign.html``),
then turned into the study's own outputs:

* ``scripts/offline.sh --scenario formation --sweep-graphs N [--seed S] [--config F]``:
  ``campaigns/graph_pairs.yaml`` with N pairs; ``sweep.json`` (its summary: the distribution of
  the worst agent's settle time and formation RMS), ``sweep.png``;
* ``scripts/fly_chapter3.sh --maps [--grid N]``: ``campaigns/chapter3_maps.yaml``, its grid
  made N x N (:func:`quad_bringup.maps.grid`); ``maps.json``, ``maps.png``;
* ``scripts/fly_chapter3.sh --disturbances``: ``campaigns/chapter3_disturbances.yaml``; the
  table of errors at 60 and 120 s.

No ROS here (the runs are offline).
"""

import argparse
import dataclasses
import itertools
import json
import os
import sys
import time

import numpy as np

from quad_core.config import ConfigError

from .campaign import load_campaign, with_axis_values
from .cli import run_campaign

#: the shipped campaign of each study
SWEEP_FILE = 'graph_pairs.yaml'
MAPS_FILE = 'chapter3_maps.yaml'
DISTURBANCES_FILE = 'chapter3_disturbances.yaml'


def shipped(name):
    """
    Return the path of a shipped campaign file.

    :param name: file name in ``share/quad_campaign/campaigns``.
    :returns: str.
    """
    from quad_bringup.scenario import share_file
    return share_file('quad_campaign', 'campaigns', name)


def sweep_campaign(count, seed=1, duration_s=20.0, config=None):
    """
    Return the digraph campaign of ``count`` pairs.

    :param count: pairs of digraphs.
    :param seed: the campaign's seed.
    :param duration_s: sim seconds per flight.
    :param config: formation file (None: the installed one).
    :returns: :class:`quad_campaign.campaign.Campaign`.
    """
    c = load_campaign(shipped(SWEEP_FILE))
    return dataclasses.replace(c, name='sweep', base=config, repeat=int(count), seed=int(seed),
                               duration_s=float(duration_s),
                               metrics=('formation_rms_m', 'settle_s', 'max_depth', 'thrust_min_n',
                                        'thrust_max_n', 'bound_s'))


def summarize(rows):
    """
    Return the distribution of settle times and RMS over the sweep (worst agent per pair).

    :param rows: the sweep campaign's rows.
    :returns: dict.
    """
    settle = np.array([r['settle_s'] for r in rows], dtype=float)
    rms = np.array([r['formation_rms_m'] for r in rows], dtype=float)

    def dist(x):
        return {'min': float(np.min(x)), 'median': float(np.median(x)),
                'p90': float(np.percentile(x, 90)), 'max': float(np.max(x))}
    return {'pairs': len(rows), 'worst_agent_settle_s': dist(settle),
            'worst_agent_rms_m': dist(rms),
            'pairs_with_rms_above_2cm': int(np.sum(rms > 0.02)),
            'pairs_with_settle_above_3s': int(np.sum(settle > 3.0))}


def plot_sweep(rows, path):
    """
    Draw the sweep: worst-agent RMS against worst-agent settle time, by the graphs' depth.

    :param rows: the sweep campaign's rows.
    :param path: PNG file.
    """
    from quad_analysis.plotting import plt
    fig, ax = plt.subplots(figsize=(7, 4.5))
    sc = ax.scatter([r['settle_s'] for r in rows], [100 * r['formation_rms_m'] for r in rows],
                    c=[r['max_depth'] for r in rows], cmap='viridis')
    fig.colorbar(sc, ax=ax, label='largest depth of the two digraphs (hops)')
    ax.axhline(2.0, color='k', lw=0.8, ls=':')
    ax.axvline(3.0, color='k', lw=0.8, ls=':')
    ax.set_xlabel('worst agent: estimate settle time to 5 cm (s)')
    ax.set_ylabel('worst agent: formation RMS over [10, 20] s (cm)')
    ax.set_title('%d random pairs of digraphs (leader reaches every agent)' % len(rows))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run_sweep(count, seed, duration_s, out_dir, config=None, **engine):
    """
    Run, print and save the digraph sweep (``sweep.json``, ``sweep.png`` in ``out_dir``).

    :param count: pairs.
    :param seed: seed.
    :param duration_s: sim seconds per flight.
    :param out_dir: output folder (the campaign's: its table, report and cache too).
    :param config: formation file (None: the installed one).
    :param engine: ``scheduler``, ``workers``, ``resume``, ``progress`` of
        :func:`quad_campaign.cli.run_campaign`.
    :returns: (summary dict, rows).
    """
    from quad_bringup.scenario import formation_config
    campaign = sweep_campaign(count, seed, duration_s, config)
    rows, _ = run_campaign(campaign.path, out_dir, campaign=campaign, **engine)
    _raise_failed(rows)
    s = summarize(rows)
    with open(os.path.join(out_dir, 'sweep.json'), 'w') as f:
        json.dump({'seed': seed, 'information': formation_config(config).information,
                   'summary': s, 'rows': rows}, f, indent=1)
    plot_sweep(rows, os.path.join(out_dir, 'sweep.png'))
    print('%-6s %-14s %-14s %s' % ('pair', 'settle s', 'RMS cm', 'depths'))
    for r in rows:
        print('%-6d %-14.2f %-14.2f %s' % (r['run'], r['settle_s'], 100 * r['formation_rms_m'],
                                           r['max_depths']))
    print(json.dumps(s, indent=1))
    print('figure: %s' % os.path.join(out_dir, 'sweep.png'))
    return s, rows


def maps_campaign(n=4, duration_s=120.0):
    """
    Return the convergence-map campaign on an ``n`` x ``n`` grid.

    :param n: points per axis (>= 2).
    :param duration_s: sim seconds per flight.
    :returns: :class:`quad_campaign.campaign.Campaign`.
    :raises ConfigError: for ``n`` < 2.
    """
    from quad_bringup import maps
    if n < 2:
        raise ConfigError('--grid: at least 2 points per axis (got %d)' % n)
    c = load_campaign(shipped(MAPS_FILE))
    pos, att = maps.grid(n)
    roll = [maps.start_params(0.0, float(a))['initial_roll_pitch_rad'] for a in att]
    start = [maps.start_params(float(p), 0.0)['initial_position_m'] for p in pos]
    return with_axis_values(c, {'initial_roll_pitch_rad': roll, 'initial_position_m': start},
                            duration_s=float(duration_s))


def map_rows(rows, n):
    """
    Return the maps' rows (kind, position and attitude error, class, final error) of a run.

    The campaign's runs are in grid order: controller, then roll, then position innermost.

    :param rows: the maps campaign's rows.
    :param n: its grid's points per axis.
    :returns: list of dicts (:func:`quad_bringup.maps.format_maps`, ``plot_maps``).
    """
    from quad_bringup import maps
    pos, att = maps.grid(n)
    cells = itertools.product(maps.KINDS, att, pos)
    return [{'kind': k, 'position_error_m': float(p), 'attitude_error_deg': float(a),
             'class': r['convergence'], 'final_error_m': r['final_error_m']}
            for r, (k, a, p) in zip(rows, cells)]


def run_maps(n, duration_s, out_dir, **engine):
    """
    Run, print and save the convergence maps (``maps.json``, ``maps.png`` in ``out_dir``).

    :param n: points per axis.
    :param duration_s: sim seconds per flight.
    :param out_dir: output folder (the campaign's too).
    :param engine: see :func:`run_sweep`.
    :returns: the maps' rows.
    """
    from quad_bringup import maps
    campaign = maps_campaign(n, duration_s)
    rows, _ = run_campaign(campaign.path, out_dir, campaign=campaign, **engine)
    _raise_failed(rows)
    out = map_rows(rows, n)
    print(maps.format_maps(out))
    maps.plot_maps(out, os.path.join(out_dir, 'maps.png'))
    with open(os.path.join(out_dir, 'maps.json'), 'w') as f:
        json.dump(out, f, indent=1)
    print('figure: %s' % os.path.join(out_dir, 'maps.png'))
    return out


def run_disturbances(duration_s, out_dir, **engine):
    """
    Run and print the disturbance study.

    :param duration_s: sim seconds per flight.
    :param out_dir: output folder (the campaign's).
    :param engine: see :func:`run_sweep`.
    :returns: rows (``case``, ``controller``, errors at 60 and 120 s, peak |torque|).
    """
    from quad_bringup.chapter3 import format_disturbance_table
    campaign = dataclasses.replace(load_campaign(shipped(DISTURBANCES_FILE)),
                                   duration_s=float(duration_s))
    rows, _ = run_campaign(campaign.path, out_dir, campaign=campaign, **engine)
    _raise_failed(rows)
    print(format_disturbance_table(rows))
    return rows


def _raise_failed(rows):
    # (a run whose metrics are not finite is an answer here, as a flight that diverges: only
    # a run that raised or ran out of time fails the study)
    bad = [r for r in rows if r['status'] not in ('ok', 'nan')]
    if bad:
        raise RuntimeError('%d run(s) failed, the first: run %d, %s'
                           % (len(bad), bad[0]['run'], bad[0]['error']))


def _parser():
    ap = argparse.ArgumentParser(description='Today\'s studies as campaigns on Dask.')
    ap.add_argument('--scenario', default='formation',
                    help='formation (with --sweep-graphs), as scripts/offline.sh gives it')
    ap.add_argument('--sweep-graphs', type=int, default=0, metavar='N',
                    help='the formation over N seeded random pairs of digraphs')
    ap.add_argument('--seed', type=int, default=1, help='seed of --sweep-graphs')
    ap.add_argument('--config', default=None, help='--sweep-graphs: formation file')
    ap.add_argument('--maps', action='store_true',
                    help='the Chapter 3 convergence maps: a grid of initial errors per '
                    'controller')
    ap.add_argument('--grid', type=int, default=4, help='--maps: points per axis')
    ap.add_argument('--disturbances', action='store_true',
                    help='the Chapter 3 disturbance study: every controller under every '
                    'profile')
    ap.add_argument('--duration', type=float, default=None,
                    help='sim seconds per flight (20 for the sweep, 120 for Chapter 3)')
    ap.add_argument('--out', '--run-dir', dest='out', default=None, help='output folder')
    ap.add_argument('--scheduler', default=None, metavar='ADDRESS',
                    help='a running Dask scheduler (default: a local cluster)')
    ap.add_argument('--workers', type=int, default=None,
                    help='worker processes of the local cluster (default: one per core)')
    ap.add_argument('--resume', action='store_true', help='go on in --out (its cache)')
    return ap


def main(argv=None):
    """Entry point of ``studies``."""
    a = _parser().parse_args(argv)
    # (the maps go on in their folder, as they always did: only cells not cached are flown)
    engine = {'scheduler': a.scheduler, 'workers': a.workers, 'resume': a.resume or a.maps}
    stamp = time.strftime('%Y%m%d-%H%M%S')
    try:
        if a.sweep_graphs > 0:
            if a.scenario != 'formation':
                raise ConfigError('--sweep-graphs flies the formation (got --scenario %s)'
                                  % a.scenario)
            run_sweep(a.sweep_graphs, a.seed, a.duration or 20.0,
                      a.out or os.path.join('runs', 'sweep-' + stamp), a.config, **engine)
        elif a.maps:
            print('convergence maps: %d x %d grid, %.0f s offline per flight, 3 controllers'
                  % (a.grid, a.grid, a.duration or 120.0), flush=True)
            run_maps(a.grid, a.duration or 120.0, a.out or os.path.join('runs', 'maps'),
                     **engine)
        elif a.disturbances:
            print('disturbance study: %.0f s offline, D1 = D2 = 0.05 unless none'
                  % (a.duration or 120.0), flush=True)
            run_disturbances(a.duration or 120.0,
                             a.out or os.path.join('runs', 'disturbances-' + stamp), **engine)
        else:
            raise ConfigError('one of --sweep-graphs N, --maps, --disturbances')
    except ConfigError as exc:
        print('error: %s' % exc, file=sys.stderr)
        return 2
    except RuntimeError as exc:
        print('error: %s' % exc, file=sys.stderr)
        return 3
    return 0


if __name__ == '__main__':
    sys.exit(main())
