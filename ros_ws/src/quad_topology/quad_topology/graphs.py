"""
Directed communication graphs over a virtual leader (node 0) and n agents (no ROS).

A graph is an ``(n, n + 1)`` adjacency matrix ``A`` with rows for agents 1..n and columns for
nodes 0..n: ``A[i-1, j] > 0`` means agent i receives node j's state (docs/theory.md,
correction 14; a digraph's matrix need not be symmetric). The diagonal entries ``A[i-1, i]``
must be 0.
"""

import math

import numpy as np

from quad_core import names
from quad_core.errors import TopologyError


def as_adjacency(matrix, n, name='graph'):
    """
    Validate and return an adjacency matrix as a float array.

    :param matrix: nested list or array, shape (n, n + 1).
    :param n: number of agents.
    :param name: name used in error messages.
    :returns: numpy array (n, n + 1).
    :raises TopologyError: naming the problem.
    """
    try:
        a = np.array(matrix, dtype=float)
    except (TypeError, ValueError):
        raise TopologyError('%s: not a numeric matrix' % name)
    if a.shape != (n, n + 1):
        raise TopologyError('%s: adjacency must be %d x %d (agents x [leader, agents]), got %s'
                            % (name, n, n + 1, 'x'.join(str(s) for s in a.shape)))
    if not np.all(np.isfinite(a)):
        raise TopologyError('%s: adjacency has NaN or inf' % name)
    if np.any(a < 0.0):
        raise TopologyError('%s: adjacency entries must be >= 0' % name)
    if any(a[i, i + 1] != 0.0 for i in range(n)):
        raise TopologyError('%s: an agent cannot be its own neighbour (diagonal must be 0)' % name)
    return a


def unreachable_agents(a):
    """
    Return the agents (1-based) with no directed path from the leader.

    :param a: adjacency (n, n + 1).
    :returns: sorted list of agent numbers.
    """
    n = a.shape[0]
    reached = {0}
    frontier = [0]
    while frontier:
        j = frontier.pop()
        for i in range(1, n + 1):
            if i not in reached and a[i - 1, j] > 0.0:
                reached.add(i)
                frontier.append(i)
    return [i for i in range(1, n + 1) if i not in reached]


def check_graphs(graphs, n, allow_unreachable=False):
    """
    Validate a list of graphs; each must let the leader reach every agent.

    :param graphs: list of matrices.
    :param n: number of agents.
    :param allow_unreachable: return the problems instead of raising on unreachable agents.
    :returns: (list of arrays, dict graph index (1-based) -> unreachable agents).
    :raises TopologyError: naming the graph and the agents cut off.
    """
    if not graphs:
        raise TopologyError('no graphs given')
    out, problems = [], {}
    for k, g in enumerate(graphs, start=1):
        a = as_adjacency(g, n, 'graph %d' % k)
        cut = unreachable_agents(a)
        if cut:
            problems[k] = cut
            if not allow_unreachable:
                raise TopologyError('graph %d: the leader does not reach agent(s) %s'
                                    % (k, ', '.join(str(i) for i in cut)))
        out.append(a)
    return out, problems


def parse_schedule(text):
    """
    Return (period_s, graphs) of a ``/topology/graphs`` message, checked.

    :param text: its JSON text (:func:`quad_core.names.encode_schedule`).
    :returns: tuple (float, list of adjacency arrays).
    :raises ValueError: when malformed (:class:`TopologyError` is one).
    """
    try:
        n, period, raw = names.decode_schedule(text)
        graphs, _ = check_graphs(raw, n, allow_unreachable=True)
    except TypeError as exc:
        raise ValueError('malformed schedule: %s' % exc)
    return period, graphs


def graph_index(t, period_s, count):
    """
    Return the index (0-based) of the active graph at time ``t``: 0, 1, ..., 0, 1, ...

    :param t: time in s.
    :param period_s: switching period.
    :param count: number of graphs.
    :returns: int.
    """
    return int(math.floor(t / period_s + 1e-9)) % count


def in_neighbours(a, agent):
    """
    Return the nodes (0 = leader) that ``agent`` (1-based) receives.

    :param a: adjacency (n, n + 1).
    :param agent: agent number.
    :returns: list of (node, weight).
    """
    row = a[agent - 1]
    return [(j, float(w)) for j, w in enumerate(row) if w > 0.0]


def out_neighbours(a, node):
    """
    Return the agents that receive ``node`` (0 = leader, else an agent number).

    :param a: adjacency (n, n + 1).
    :param node: sender.
    :returns: list of agent numbers (1-based).
    """
    return [i + 1 for i in range(a.shape[0]) if a[i, node] > 0.0]


def random_reaching_graph(n, rng, extra_edge_p=0.15):
    """
    Return a random digraph in which the leader reaches every agent.

    A random spanning tree rooted at the leader (agents taken in a random order, each one
    receiving from the leader or an agent placed before it, chosen uniformly), plus each other
    possible edge j -> i with probability ``extra_edge_p``. Weights are 1.

    :param n: number of agents.
    :param rng: numpy Generator.
    :param extra_edge_p: probability of each extra edge.
    :returns: numpy array (n, n + 1).
    """
    a = np.zeros((n, n + 1))
    placed = [0]
    for i in rng.permutation(np.arange(1, n + 1)):
        a[i - 1, placed[rng.integers(len(placed))]] = 1.0
        placed.append(int(i))
    extra = rng.random((n, n + 1)) < extra_edge_p
    for i in range(1, n + 1):
        extra[i - 1, i] = False
    a[extra] = 1.0
    return a


def depth(a):
    """
    Return, per agent, the number of hops from the leader (inf if unreachable).

    :param a: adjacency matrix (n, n + 1).
    :returns: numpy array (n,).
    """
    n = a.shape[0]
    d = np.full(n + 1, np.inf)
    d[0] = 0.0
    for _ in range(n):
        for i in range(1, n + 1):
            for j in np.nonzero(a[i - 1] > 0)[0]:
                d[i] = min(d[i], d[j] + 1.0)
    return d[1:]


def cut_off_intervals(graphs, period_s, gone_since, t_end_s):
    """
    Return the intervals in which agents have no directed path from the leader.

    Nodes that stop relaying (a dead estimator, a dead leader) are taken out of the switching
    schedule from the moment they stop: nobody hears them any more.

    :param graphs: the schedule's adjacencies (n, n + 1), switched every ``period_s``.
    :param period_s: switching period (s).
    :param gone_since: dict node -> sim time (s) it stopped: 0 the leader, i agent i.
    :param t_end_s: end of the run (s).
    :returns: dict agent (1-based, not gone) -> list of [t0, t1] in s (agents that never lost
        their path are absent).
    """
    cuts = {round(k * period_s, 9) for k in range(int(t_end_s / period_s) + 1)}
    cuts |= {float(t) for t in gone_since.values() if t < t_end_s}
    cuts = sorted(c for c in cuts if c < t_end_s) + [float(t_end_s)]
    out = {}
    for t0, t1 in zip(cuts[:-1], cuts[1:]):
        a = np.array(graphs[graph_index(t0, period_s, len(graphs))], dtype=float)
        gone = [j for j, t in gone_since.items() if t <= t0]
        for j in gone:
            a[:, j] = 0.0
        for i in unreachable_agents(a):
            if i in gone:
                continue
            spans = out.setdefault(i, [])
            if spans and abs(spans[-1][1] - t0) < 1e-9:
                spans[-1][1] = t1
            else:
                spans.append([t0, t1])
    return out
