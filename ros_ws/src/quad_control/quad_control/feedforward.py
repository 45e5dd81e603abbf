"""
The follower's own feed-forward from an estimated reference (no ROS imports).

With the thesis's information (docs/theory.md, correction 16) a follower's reference is its
estimate of the leader (position, velocity, yaw, yaw rate) plus d_i0; the Chapter 2 law also
needs the reference's acceleration and, for Theta_d' and Theta_d'', its jerk and snap. The
follower derives them itself from the estimated velocity and yaw rate it receives once per
control period: a least-squares polynomial of degree ``degree`` through the last ``window_n``
samples, differentiated at the newest sample (a Savitzky-Golay differentiator evaluated at the
window's end: exact, without lag, for a polynomial signal of that degree; the chattering of the
sign() estimator averages out over the window). Until the window has filled the derivatives
are 0.
"""

import math
from collections import deque

import numpy as np

from quad_core.trajectories import RefSample


class ReferenceDerivatives:
    """
    Derivatives of a reference's velocity and yaw rate by a sliding polynomial fit.

    :param window_n: samples in the window (>= degree + 1).
    :param degree: polynomial degree (1..4); derivatives above it are 0.
    :param period_s: sample period (s): samples must come at this spacing.
    """

    def __init__(self, window_n=50, degree=3, period_s=0.01):
        if not 1 <= degree <= 4:
            raise ValueError('reference_fit_degree must be in 1..4 (got %r)' % (degree,))
        if window_n < degree + 1:
            raise ValueError('reference_fit_window_n must be >= degree + 1 (got %r)'
                             % (window_n,))
        if not period_s > 0.0:
            raise ValueError('period must be > 0 (got %r)' % (period_s,))
        self.window_n, self.degree, self.period_s = int(window_n), int(degree), float(period_s)
        t = (np.arange(self.window_n) - (self.window_n - 1)) * self.period_s
        pinv = np.linalg.pinv(np.vander(t, self.degree + 1, increasing=True))
        #: row k: the k-th derivative at the newest sample as weights over the window
        self.weights = np.array([pinv[k] * math.factorial(k) for k in range(self.degree + 1)])
        self.reset()

    def reset(self):
        """Forget the window."""
        self.t = None
        self.samples = deque(maxlen=self.window_n)

    def update(self, t, ref):
        """
        Take the reference of time ``t``; return it with the derived feed-forward.

        A sample that does not follow the previous one by one period restarts the window.

        :param t: time (s).
        :param ref: RefSample (its ``a``, ``j``, ``s`` and ``psi_d2`` are ignored).
        :returns: RefSample with ``a``, ``j``, ``s`` and ``psi_d2`` from the fit.
        """
        if self.t is not None and abs(t - self.t - self.period_s) > 1e-6 * self.period_s:
            if t != self.t:
                self.samples.clear()
        if self.t is None or t != self.t:
            self.samples.append(np.append(np.asarray(ref.v, dtype=float), ref.psi_d1))
            self.t = t
        d = np.zeros((4, 4))
        if len(self.samples) == self.window_n:
            d[:self.degree] = (self.weights @ np.array(self.samples))[1:]
        return RefSample(ref.p, ref.v, d[0, :3], d[1, :3], d[2, :3], ref.psi, ref.psi_d1,
                         float(d[0, 3]))
