"""
The one matplotlib set-up of the reports: the file-only backend, chosen before pyplot loads.

Every figure module imports ``plt`` (and ``matplotlib``) from here, and the agents' colours
and legends (any number of agents: 1 to 64 and beyond).
"""

import math

import matplotlib
import numpy as np

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402  (after choosing the file-only backend)

__all__ = ['matplotlib', 'plt', 'agent_colors', 'agent_label', 'agent_legend', 'AGENTS_IN_FULL',
           'plot_engine_overlay']

#: up to this many agents every line has its own legend entry and the default colour cycle
#: (the figures of the default file stay as they were); more get a colour map and a legend
#: of the node-graph lines only, beside the axes
AGENTS_IN_FULL = 10


def agent_colors(n):
    """
    Return ``n`` distinct colours, one per agent.

    :param n: number of agents (>= 0).
    :returns: list of matplotlib colours.
    """
    cycle = plt.rcParams['axes.prop_cycle'].by_key()['color']
    if n <= min(AGENTS_IN_FULL, len(cycle)):
        return list(cycle[:n])
    cmap = plt.get_cmap('tab20' if n <= 20 else 'turbo')
    return [cmap(k / max(n - 1, 1)) if n > 20 else cmap(k) for k in range(n)]


def agent_label(i, run, n, first_run=True):
    """
    Return the legend label of agent ``i``'s line of ``run``, or None (no entry).

    :param i: agent index (0-based).
    :param run: the run's name (``graph``, ``offline``) or None.
    :param n: number of agents.
    :param first_run: whether ``run`` is the first of the figure's runs (past
        :data:`AGENTS_IN_FULL` agents only its lines are listed).
    :returns: str or None.
    """
    if n > AGENTS_IN_FULL and not first_run:
        return None
    return 'agent %d' % (i + 1) + (' (%s)' % run if run else '')


def agent_legend(ax, n, **kw):
    """
    Draw ``ax``'s legend for ``n`` agents.

    In the axes up to :data:`AGENTS_IN_FULL` agents, beside them in columns of 16 past it.

    :param ax: matplotlib Axes.
    :param n: number of agents.
    :param kw: legend arguments for the small case (default ``fontsize=7, ncol=3``).
    """
    if n <= AGENTS_IN_FULL:
        ax.legend(**dict({'fontsize': 7, 'ncol': 3}, **kw))
    else:
        ax.legend(fontsize=5, ncol=int(math.ceil((n + 1) / 16.0)), loc='upper left',
                  bbox_to_anchor=(1.0, 1.0), borderaxespad=0.2)


def plot_engine_overlay(t, err_mujoco, err_native, gap, path, labels=None):
    """
    Draw a MuJoCo run's tracking errors over its native twin's, and their positions' distance.

    The one overlay of every scenario's report on MuJoCo (the formation's per agent, a single
    vehicle's as one line).

    :param t: times (s), (T,).
    :param err_mujoco: the MuJoCo run's error norms, (T,) or (T, n) (m).
    :param err_native: the native run's at the same times, the same shape (m).
    :param gap: |p_mujoco - p_native| at the same times, the same shape (m).
    :param path: PNG file.
    :param labels: one label per column (default: agent labels, or none for one column).
    :returns: ``path``.
    """
    em, en, gp = (np.atleast_2d(np.asarray(x, dtype=float).T).T
                  for x in (err_mujoco, err_native, gap))
    n = em.shape[1]
    colors = agent_colors(n)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for i in range(n):
        name = (labels[i] if labels else 'agent %d' % (i + 1)) if n > 1 else 'error'
        a1.semilogy(t, np.maximum(em[:, i], 1e-9), '-', color=colors[i], lw=1,
                    label='%s (mujoco)' % name if i < AGENTS_IN_FULL else None)
        a1.semilogy(t, np.maximum(en[:, i], 1e-9), '--', color=colors[i], lw=1,
                    label='%s (native)' % name if i < AGENTS_IN_FULL else None)
        a2.semilogy(t, np.maximum(gp[:, i], 1e-12), color=colors[i], lw=1)
    a1.set_ylabel('tracking error (m)')
    a1.set_title('MuJoCo (solid) against the native model (dashed), the same scenario')
    a1.legend(fontsize=7, ncol=3, loc='upper right')
    a2.set_ylabel('|p_mujoco - p_native| (m)')
    a2.set_xlabel('t (s)')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
