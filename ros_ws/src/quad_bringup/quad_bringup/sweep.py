"""
Sensitivity to the digraphs: the formation offline over random pairs of digraphs (no rclpy).

The thesis does not print its Figure 4.2, so the two default digraphs are ours. ``offline
--scenario formation --sweep-graphs N`` flies the formation offline (the default file, its
graphs replaced) over N seeded random pairs of digraphs in which the leader reaches every
agent (:func:`quad_topology.graphs.random_reaching_graph`), in parallel over the machine's
cores, and reports the distribution of estimate settle times (5 cm) and of formation RMS over
[10, 20] s, with a figure.
"""

import json
import multiprocessing
import os
import sys
import time

import numpy as np

from quad_analysis.metrics import formation_metrics
from quad_analysis.plotting import plt
from quad_offline.lockstep import run_formation
from quad_topology.graphs import depth, random_reaching_graph


def sweep_pairs(n, count, seed):
    """
    Return ``count`` seeded random pairs of digraphs over ``n`` agents.

    :param n: number of agents.
    :param count: number of pairs.
    :param seed: seed of the generator.
    :returns: list of [graph1, graph2] arrays.
    """
    rng = np.random.default_rng(seed)
    return [[random_reaching_graph(n, rng), random_reaching_graph(n, rng)]
            for _ in range(count)]


def _fly(args):
    cfg, pair, duration_s = args
    cfg = cfg.replace(graphs=pair)
    m = formation_metrics(run_formation(cfg, duration_s), cfg.offsets)
    return {'settle_s': m['estimate_settle_time_5cm_s'],
            'rms_m': m['formation_error_rms_10_20s_m'],
            'max_depth': [int(max(depth(g))) for g in pair],
            'thrust_n': [m['thrust_min_n'], m['thrust_max_n']]}


def run_sweep(cfg, count, seed=1, duration_s=20.0, processes=None, progress=True):
    """
    Fly the formation over ``count`` random pairs of digraphs; return one row per pair.

    :param cfg: formation config (its graphs are replaced).
    :param count: pairs.
    :param seed: generator seed.
    :param duration_s: sim seconds per flight.
    :param processes: worker processes (default: the machine's cores).
    :param progress: print a progress bar.
    :returns: list of dicts (``settle_s``, ``rms_m`` per agent, ``max_depth`` per graph,
        ``thrust_n``, ``graphs``).
    """
    pairs = sweep_pairs(cfg.n, count, seed)
    jobs = [(cfg, pair, duration_s) for pair in pairs]
    rows = []
    t0 = time.monotonic()
    with multiprocessing.Pool(processes or os.cpu_count()) as pool:
        for k, row in enumerate(pool.imap(_fly, jobs), start=1):
            rows.append(row)
            if progress:
                bar = '#' * int(30 * k / count)
                print('\r  [%-30s] %d/%d pairs, %.0f s'
                      % (bar, k, count, time.monotonic() - t0),
                      end='', file=sys.stderr, flush=True)
    if progress:
        print(file=sys.stderr)
    for row, pair in zip(rows, pairs):
        row['graphs'] = [g.tolist() for g in pair]
    return rows


def summarize(rows):
    """
    Return the distribution of settle times and RMS over the sweep (worst agent per pair).

    :param rows: from :func:`run_sweep`.
    :returns: dict.
    """
    settle = np.array([max(r['settle_s']) for r in rows], dtype=float)
    rms = np.array([max(r['rms_m']) for r in rows], dtype=float)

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

    :param rows: from :func:`run_sweep`.
    :param path: PNG file.
    """
    settle = [max(r['settle_s']) for r in rows]
    rms = [100 * max(r['rms_m']) for r in rows]
    deep = [max(r['max_depth']) for r in rows]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    sc = ax.scatter(settle, rms, c=deep, cmap='viridis')
    fig.colorbar(sc, ax=ax, label='largest depth of the two digraphs (hops)')
    ax.axhline(2.0, color='k', lw=0.8, ls=':')
    ax.axvline(3.0, color='k', lw=0.8, ls=':')
    ax.set_xlabel('worst agent: estimate settle time to 5 cm (s)')
    ax.set_ylabel('worst agent: formation RMS over [10, 20] s (cm)')
    ax.set_title('%d random pairs of digraphs (leader reaches every agent)' % len(rows))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def sweep_main(cfg, count, seed, duration_s, out_dir):
    """
    Run, print and save a sweep (``sweep.json``, ``sweep.png`` in ``out_dir``).

    :param cfg: formation config.
    :param count: pairs.
    :param seed: seed.
    :param duration_s: sim seconds per flight.
    :param out_dir: output folder (created).
    :returns: the summary dict.
    """
    os.makedirs(out_dir, exist_ok=True)
    rows = run_sweep(cfg, count, seed, duration_s)
    s = summarize(rows)
    with open(os.path.join(out_dir, 'sweep.json'), 'w') as f:
        json.dump({'seed': seed, 'information': cfg.information, 'summary': s,
                   'rows': rows}, f, indent=1)
    plot_sweep(rows, os.path.join(out_dir, 'sweep.png'))
    print('%-6s %-28s %-30s %s' % ('pair', 'settle time per agent (s)', 'RMS [10,20] s (cm)',
                                   'depth'))
    for k, r in enumerate(rows):
        print('%-6d %-28s %-30s %s' % (k, ' '.join('%.2f' % x for x in r['settle_s']),
                                       ' '.join('%.2f' % (100 * x) for x in r['rms_m']),
                                       r['max_depth']))
    print(json.dumps(s, indent=1))
    print('figure: %s' % os.path.join(out_dir, 'sweep.png'))
    return s
