"""
Where each controller converges: a grid of initial errors for the Chapter 3 scenario (no rclpy).

``chapter3 --maps [--grid N]`` flies the chapter3 scenario offline from a grid of initial
position errors (0 to 5 m, along x from pd(0), at the reference's velocity) by initial attitude
errors (0 to 60 deg of roll from level, heading as the flying start), for the Chapter 2 LQR and
both adaptive controllers, 120 s each, in parallel over the machine's cores with a progress
bar. Each flight is classified:

* ``converged``: finite, and the position error at the end below 5 cm;
* ``bounded``: finite, the error at the end below 10 m and not above its largest value over
  the first 10 s;
* ``diverged``: anything else (non-finite, or growing).

Results are cached in ``runs/maps/cache.json`` under a key made of the flight's settings and a
hash of the scenario files and of the cores' sources, so an unchanged cell is not flown again.
"""

import glob
import hashlib
import json
import math
import multiprocessing
import os
import sys
import time

import numpy as np

import quad_control
import quad_core
import quad_offline
import quad_sim

from quad_analysis.plotting import matplotlib, plt

from .chapter3_scenario import files_for, scenario_for
from .single import fly_offline


KINDS = ('lqr', 'robust_adaptive', 'saturated_robust_adaptive')
CONVERGED_M = 0.05
BOUNDED_M = 10.0
CLASSES = ('converged', 'bounded', 'diverged')


def grid(n):
    """
    Return the grid's initial position errors (m) and attitude errors (deg).

    :param n: points per axis (>= 2).
    :returns: (array of m, array of deg).
    """
    return np.linspace(0.0, 5.0, n), np.linspace(0.0, 60.0, n)


def classify(t, err):
    """
    Return the class of a flight from its position error (see the module docstring).

    :param t: times.
    :param err: position error norms.
    :returns: one of :data:`CLASSES`.
    """
    t, err = np.asarray(t, dtype=float), np.asarray(err, dtype=float)
    if not np.all(np.isfinite(err)):
        return 'diverged'
    if err[-1] < CONVERGED_M:
        return 'converged'
    early = err[t <= 10.0].max()
    return 'bounded' if err[-1] < BOUNDED_M and err[-1] <= early else 'diverged'


def _sources_hash():
    h = hashlib.sha256()
    for pkg in (quad_core, quad_sim, quad_control, quad_offline):
        for f in sorted(glob.glob(os.path.join(os.path.dirname(pkg.__file__), '*.py'))):
            with open(f, 'rb') as fh:
                h.update(fh.read())
    for f in files_for('flying'):
        with open(f, 'rb') as fh:
            h.update(fh.read())
    return h.hexdigest()[:16]


def _scenario(kind, pos_err, att_deg):
    return scenario_for(kind, 'flying').with_params(
        sim={'initial_position_m': [100.0 - pos_err, 0.0, 0.0],
             'initial_roll_pitch_rad': [math.radians(att_deg), 0.0]})


def _fly(args):
    kind, pos_err, att_deg, duration_s = args
    with np.errstate(all='ignore'):
        log, _, _ = fly_offline(_scenario(kind, pos_err, att_deg), duration_s)
    err = np.linalg.norm(log['p'] - log['pd'], axis=1)
    return {'kind': kind, 'position_error_m': float(pos_err), 'attitude_error_deg':
            float(att_deg), 'class': classify(log['t'], err),
            'final_error_m': float(err[-1]) if np.isfinite(err[-1]) else None}


def run_maps(n=4, duration_s=120.0, cache_dir=os.path.join('runs', 'maps'), processes=None,
             progress=True):
    """
    Fly the grid for every controller (cached); return one row per flight.

    :param n: points per axis.
    :param duration_s: sim seconds per flight.
    :param cache_dir: folder of ``cache.json``.
    :param processes: worker processes (default: the machine's cores).
    :param progress: print a progress bar.
    :returns: list of dicts (kind, position_error_m, attitude_error_deg, class, final_error_m).
    """
    os.makedirs(cache_dir, exist_ok=True)
    path = os.path.join(cache_dir, 'cache.json')
    cache = {}
    if os.path.exists(path):
        with open(path) as f:
            cache = json.load(f)
    src = _sources_hash()
    pos, att = grid(n)
    jobs = [(k, float(p), float(a), float(duration_s)) for k in KINDS for a in att for p in pos]
    keys = ['%s|%s|%g|%g|%g' % (src, *j) for j in jobs]
    todo = [(key, job) for key, job in zip(keys, jobs) if key not in cache]
    t0 = time.monotonic()
    if todo:
        with multiprocessing.Pool(processes or os.cpu_count()) as pool:
            for k, (row, (key, _)) in enumerate(zip(pool.imap(_fly, [j for _, j in todo]),
                                                    todo), start=1):
                cache[key] = row
                if progress:
                    print('\r  [%-30s] %d/%d flights, %.0f s'
                          % ('#' * int(30 * k / len(todo)), k, len(todo),
                             time.monotonic() - t0), end='', file=sys.stderr, flush=True)
        if progress:
            print(file=sys.stderr)
        with open(path + '.tmp', 'w') as f:
            json.dump(cache, f)
        os.replace(path + '.tmp', path)
    elif progress:
        print('  all %d flights from the cache (%s)' % (len(jobs), path), file=sys.stderr)
    return [cache[key] for key in keys]


def format_maps(rows):
    """
    Return the maps as text tables, one per controller (C converged, B bounded, D diverged).

    :param rows: from :func:`run_maps`.
    :returns: str.
    """
    out = []
    pos = sorted({r['position_error_m'] for r in rows})
    att = sorted({r['attitude_error_deg'] for r in rows})
    cell = {(r['kind'], r['position_error_m'], r['attitude_error_deg']): r for r in rows}
    for kind in KINDS:
        out.append('%s (rows: attitude error deg; columns: position error m; C converged < '
                   '%g m, B bounded, D diverged)' % (kind, CONVERGED_M))
        out.append('%8s ' % '' + ' '.join('%6.2f' % p for p in pos))
        for a in att:
            out.append('%8.1f ' % a + ' '.join(
                '%6s' % cell[(kind, p, a)]['class'][0].upper() for p in pos))
    return '\n'.join(out)


def plot_maps(rows, path):
    """
    Draw the three maps side by side.

    :param rows: from :func:`run_maps`.
    :param path: PNG file.
    """
    pos = sorted({r['position_error_m'] for r in rows})
    att = sorted({r['attitude_error_deg'] for r in rows})
    cell = {(r['kind'], r['position_error_m'], r['attitude_error_deg']): r for r in rows}
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2), sharey=True)
    cmap = matplotlib.colors.ListedColormap(['#4caf50', '#ffc107', '#e53935'])
    for ax, kind in zip(axes, KINDS):
        z = np.array([[CLASSES.index(cell[(kind, p, a)]['class']) for p in pos] for a in att])
        ax.imshow(z, origin='lower', cmap=cmap, vmin=0, vmax=2, aspect='auto',
                  extent=(-0.5, len(pos) - 0.5, -0.5, len(att) - 0.5))
        for i, a in enumerate(att):
            for j, p in enumerate(pos):
                e = cell[(kind, p, a)]['final_error_m']
                ax.text(j, i, '%.2g' % e if e is not None and e < 1e3 else 'inf',
                        ha='center', va='center', fontsize=7)
        ax.set_xticks(range(len(pos)))
        ax.set_xticklabels(['%.1f' % p for p in pos])
        ax.set_yticks(range(len(att)))
        ax.set_yticklabels(['%.0f' % a for a in att])
        ax.set_xlabel('initial position error (m)')
        ax.set_title(kind)
    axes[0].set_ylabel('initial roll error (deg)')
    fig.suptitle('final position error at 120 s (m): green converged, amber bounded, red '
                 'diverged')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
