"""
The one matplotlib set-up of the reports: the file-only backend, chosen before pyplot loads.

Every figure module imports ``plt`` (and ``matplotlib``) from here, and the agents' colours
and legends (any number of agents: 1 to 64 and beyond).
"""

import math

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402  (after choosing the file-only backend)

__all__ = ['matplotlib', 'plt', 'agent_colors', 'agent_label', 'agent_legend', 'AGENTS_IN_FULL']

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
