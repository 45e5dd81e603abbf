"""Offline reference of the Chapter 4 estimation: n estimators on a switching graph (no ROS).

Every agent's estimator steps in lock-step with the values of its current in-neighbours from
the previous step (the leader's true state for j = 0), exactly what the estimator nodes do at
their fixed rate.
"""

import numpy as np

from quad_estimator.smc import SmcEstimator
from quad_topology.graphs import graph_index, in_neighbours


def run_network(graphs, period_s, leader, x_init, y_init, alpha, beta, dt, duration_s):
    """Run n estimators on a switching graph.

    :param graphs: list of adjacency matrices (n, n + 1).
    :param period_s: switching period.
    :param leader: callable ``t -> (x0, y0)`` (arrays of the same length k).
    :param x_init: initial estimates, one row per agent.
    :param y_init: initial rate estimates.
    :param alpha: position gain.
    :param beta: rate gain.
    :param dt: step.
    :param duration_s: duration.
    :returns: dict with ``t`` (steps,), ``x`` and ``y`` (steps, n, k), ``x0`` and ``y0``
        (steps, k), ``graph`` (steps,) the active graph index.
    """
    est = [SmcEstimator(x, y, alpha, beta) for x, y in zip(x_init, y_init)]
    steps = int(round(duration_s / dt))
    log = {k: [] for k in ('t', 'x', 'y', 'x0', 'y0', 'graph')}
    for s in range(steps + 1):
        t = s * dt
        x0, y0 = (np.atleast_1d(np.asarray(v, dtype=float)) for v in leader(t))
        g = graph_index(t, period_s, len(graphs))
        log['t'].append(t)
        log['x'].append([e.x.copy() for e in est])
        log['y'].append([e.y.copy() for e in est])
        log['x0'].append(x0)
        log['y0'].append(y0)
        log['graph'].append(g)
        xs = [x0] + [e.x.copy() for e in est]
        ys = [y0] + [e.y.copy() for e in est]
        for i, e in enumerate(est, start=1):
            nb = in_neighbours(graphs[g], i)
            e.step(dt, [(w, xs[j]) for j, w in nb], [(w, ys[j]) for j, w in nb])
    return {k: np.array(v) for k, v in log.items()}


def convergence_time(log, tol):
    """Return, per agent, the first time after which its estimate stays within ``tol``.

    :param log: result of :func:`run_network`.
    :param tol: tolerance on the largest component error of x.
    :returns: numpy array (n,), inf where it never settles.
    """
    err = np.abs(log['x'] - log['x0'][:, None, :]).max(axis=2)   # (steps, n)
    out = []
    for i in range(err.shape[1]):
        bad = np.nonzero(err[:, i] > tol)[0]
        if len(bad) == 0:
            out.append(0.0)
        elif bad[-1] == len(err) - 1:
            out.append(float('inf'))
        else:
            out.append(float(log['t'][bad[-1] + 1]))
    return np.array(out)
