"""
Where each controller converges: a grid of initial errors for the Chapter 3 scenario (no rclpy).

``scripts/fly_chapter3.sh --maps [--grid N]`` flies the chapter3 scenario offline from a grid
of initial position errors (0 to 5 m, along x from pd(0), at the reference's velocity) by
initial attitude errors (0 to 60 deg of roll from level, heading as the flying start), for the
Chapter 2 LQR and both adaptive controllers, 120 s each, as a campaign on Dask
(``share/quad_campaign/campaigns/chapter3_maps.yaml``, :mod:`quad_campaign.studies`; cached
there). Each flight is classified:

* ``converged``: finite, and the position error at the end below 5 cm;
* ``bounded``: finite, the error at the end below 10 m and not above its largest value over
  the first 10 s;
* ``diverged``: anything else (non-finite, or growing).

This module holds the grid, each cell's start and its class (no rclpy, no Dask).
"""

import math

import numpy as np

from quad_analysis.plotting import matplotlib, plt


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


def start_params(pos_err, att_deg):
    """
    Return the ``sim_node`` parameters of a grid cell's start (the flying start of chapter3).

    :param pos_err: initial position error along x (m).
    :param att_deg: initial roll error (deg).
    :returns: dict.
    """
    return {'initial_position_m': [100.0 - pos_err, 0.0, 0.0],
            'initial_roll_pitch_rad': [math.radians(att_deg), 0.0]}


def cell_result(log):
    """
    Return a grid cell's class and final position error from its flight.

    :param log: :func:`quad_bringup.single.fly_offline`'s log (``t``, ``p``, ``pd``).
    :returns: dict (``class``, ``final_error_m``: None when not finite).
    """
    err = np.linalg.norm(log['p'] - log['pd'], axis=1)
    return {'class': classify(log['t'], err),
            'final_error_m': float(err[-1]) if np.isfinite(err[-1]) else None}


def format_maps(rows):
    """
    Return the maps as text tables, one per controller (C converged, B bounded, D diverged).

    :param rows: one per flight: ``kind``, ``position_error_m``, ``attitude_error_deg``,
        ``class`` (the maps campaign, :mod:`quad_campaign.studies`).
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

    :param rows: one per flight: ``kind``, ``position_error_m``, ``attitude_error_deg``,
        ``class`` (the maps campaign, :mod:`quad_campaign.studies`).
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
