"""Distributed second-order sliding-mode estimators of the virtual leader (no ROS imports).

Thesis (4.7) and (4.10) with SPEC.md corrections 11-12, component-wise sign::

    x^_i' = y^_i - alpha sgn( sum_j a_ij (x^_i - x^_j) )
    y^_i' =      - beta  sgn( sum_j a_ij (y^_i - y^_j) )

with j = 0 the leader (its true x0, y0). For the position estimator x = p, y = v (alpha1,
beta1); for the attitude estimator x = yaw, y = yaw rate (alpha2, beta2): its position-like term
is the estimated angle rate, not v^ (correction 11). The sign is taken per component.

Integration: forward Euler at a fixed step (the estimator's own rate); in sliding the estimate
chatters by about ``alpha dt`` (positions) and ``beta dt`` (rates).

Bound (:func:`finite_time_bound`): for an agent that receives the leader directly, per
component, with xi the bound on the leader's |y0'| and beta > xi: the rate error reaches 0 by
``t1 = |y^(0) - y0(0)| / (beta - xi)`` (it decreases at least at beta - xi), during which the
position error grows at most at ``max(0, |y^(0) - y0(0)| - alpha)``; it then decreases at rate
alpha, so it is 0 by ``T = t1 + (|x^(0) - x0(0)| + t1 max(0, |y^(0) - y0(0)| - alpha)) / alpha``.
This is the corrected single-hop form of (4.8)-(4.9); for agents further from the leader the
cited result (Cao and Ren, IEEE TAC 2012) gives convergence in finite time without this explicit
constant, and the project measures it.
"""

import numpy as np


def finite_time_bound(x_err0, y_err0, alpha, beta, xi):
    """Return the convergence-time bound of a directly connected agent (see module doc).

    :param x_err0: initial position-like error per component.
    :param y_err0: initial rate error per component.
    :param alpha: position gain.
    :param beta: rate gain, must exceed ``xi``.
    :param xi: bound on the leader's acceleration per component.
    :returns: bound in s (the largest over components); inf if beta <= xi.
    """
    if beta <= xi:
        return float('inf')
    ex, ey = np.abs(np.atleast_1d(x_err0)), np.abs(np.atleast_1d(y_err0))
    t1 = ey / (beta - xi)
    return float(np.max(t1 + (ex + t1 * np.maximum(0.0, ey - alpha)) / alpha))


def disagreement(x_i, neighbours):
    """Return ``sum_j a_ij (x_i - x_j)``.

    :param x_i: own value (array).
    :param neighbours: list of (weight, value).
    :returns: array.
    """
    s = np.zeros_like(np.asarray(x_i, dtype=float))
    for w, x_j in neighbours:
        s += w * (x_i - np.asarray(x_j, dtype=float))
    return s


class SmcEstimator:
    """One agent's estimator of a second-order leader signal.

    :param x0: initial estimate of the position-like signal.
    :param y0: initial estimate of its rate.
    :param alpha: position gain.
    :param beta: rate gain.
    """

    def __init__(self, x0, y0, alpha, beta):
        self.x = np.array(x0, dtype=float)
        self.y = np.array(y0, dtype=float)
        self.alpha = float(alpha)
        self.beta = float(beta)

    def step(self, dt, x_neighbours, y_neighbours):
        """Advance one Euler step with the neighbours' current values.

        With no neighbour the estimate coasts (``x' = y``, ``y' = 0``).

        :param dt: step in s.
        :param x_neighbours: list of (a_ij, x_j).
        :param y_neighbours: list of (a_ij, y_j), the same neighbours.
        """
        sx = np.sign(disagreement(self.x, x_neighbours))
        sy = np.sign(disagreement(self.y, y_neighbours))
        self.x = self.x + dt * (self.y - self.alpha * sx)
        self.y = self.y - dt * self.beta * sy
