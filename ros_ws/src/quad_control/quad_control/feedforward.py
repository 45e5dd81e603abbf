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

Or (``reference_derivatives: kalman``, :class:`KalmanDerivatives`) a steady-state Kalman
filter on a chain of integrators: causal, it weighs all past samples with a forgetting set by
the ratio of the signal's snap rate to the measurement's noise; on deep digraphs its
derivatives bring the formation closer to the leader than the fit's (docs/theory.md,
Chapter 4).
"""

import math
from collections import deque

import numpy as np
from scipy.linalg import solve_discrete_are

from quad_core import kernels
from quad_core.trajectories import RefSample

#: the filter's per-sample arithmetic (compiled when built)
_kalman = kernels.load('quad_control.kalman_kernel')

#: the ways a follower obtains its reference's acceleration, jerk and snap
#: (``reference_derivatives``): given with the reference, a polynomial fit, a Kalman filter
DERIVATIVE_SOURCES = ('given', 'fit', 'kalman')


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


def _steady_gain(order, h, density, noise_var):
    """
    Return the transition and the steady-state Kalman gain of a chain of integrators.

    State x = (f, f', ..., f^(order-1)), sampled every ``h``; f^(order) is white noise of
    spectral density ``density`` (the discretised process noise is ``density * G G^T / h``
    with G the exact input column of a held f^(order)); the measurement is f plus white noise
    of variance ``noise_var``.

    :returns: (F, K): (order, order) transition and (order,) gain.
    """
    F = np.array([[h ** (c - r) / math.factorial(c - r) if c >= r else 0.0
                   for c in range(order)] for r in range(order)])
    G = np.array([[h ** (order - r) / math.factorial(order - r)] for r in range(order)])
    H = np.zeros((1, order))
    H[0, 0] = 1.0
    P = solve_discrete_are(F.T, H.T, density * (G @ G.T) / h, np.array([[noise_var]]))
    return F, (P @ H.T).ravel() / float((H @ P @ H.T)[0, 0] + noise_var)


class KalmanDerivatives:
    """
    Derivatives of a reference's velocity and yaw rate by a steady-state Kalman filter.

    Per velocity component f = v_k: the state (f, f', f'', f''') = (v, a, j, s) of a chain of
    four integrators driven by white snap rate of density ``snap_rate_psd``, measured with
    white noise of standard deviation ``velocity_noise_mps``; per period a prediction
    x <- F x, then the correction x <- x + K (f - x_0) with the steady-state gain K (discrete
    algebraic Riccati equation). The yaw rate: (psi', psi'') of two integrators driven by
    white yaw jerk of density ``yaw_jerk_psd``. Exact, without lag, once converged, for a
    signal whose snap (yaw acceleration) is constant; only the ratio of density to noise
    variance matters. A sample that does not follow the previous one by one period restarts
    it at that sample, derivatives 0.

    :param snap_rate_psd: spectral density of the snap rate (m^2/s^9), > 0.
    :param velocity_noise_mps: standard deviation of the velocity's noise (m/s), > 0.
    :param yaw_jerk_psd: spectral density of the yaw jerk (rad^2/s^5), > 0.
    :param yaw_rate_noise_radps: standard deviation of the yaw rate's noise (rad/s), > 0.
    :param period_s: sample period (s).

    The defaults are the controller node's parameters (``reference_kalman_*``,
    :data:`quad_control.factory.NODE_PARAMS`).
    """

    def __init__(self, snap_rate_psd, velocity_noise_mps, yaw_jerk_psd, yaw_rate_noise_radps,
                 period_s):
        for name, v in (('reference_kalman_snap_rate_psd', snap_rate_psd),
                        ('reference_kalman_velocity_noise_mps', velocity_noise_mps),
                        ('reference_kalman_yaw_jerk_psd', yaw_jerk_psd),
                        ('reference_kalman_yaw_rate_noise_radps', yaw_rate_noise_radps),
                        ('period', period_s)):
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v)
                                           and v > 0.0):
                raise ValueError('%s must be a number > 0 (got %r)' % (name, v))
        self.period_s = float(period_s)
        self.F, self.K = _steady_gain(4, self.period_s, float(snap_rate_psd),
                                      float(velocity_noise_mps) ** 2)
        self.Fy, self.Ky = _steady_gain(2, self.period_s, float(yaw_jerk_psd),
                                        float(yaw_rate_noise_radps) ** 2)
        # (the per-sample arithmetic: quad_control.kalman_kernel, compiled when built)
        self.filter = _kalman.Filter(self.F, self.K, self.Fy, self.Ky)
        self.reset()

    def reset(self):
        """Forget the state: the next sample starts it."""
        self.t = None

    def update(self, t, ref):
        """
        Take the reference of time ``t``; return it with the derived feed-forward.

        :param t: time (s).
        :param ref: RefSample (its ``a``, ``j``, ``s`` and ``psi_d2`` are ignored).
        :returns: RefSample with ``a``, ``j``, ``s`` and ``psi_d2`` from the filter.
        """
        v = np.asarray(ref.v, dtype=float).tolist()
        d = self._step(t, v[0], v[1], v[2], float(ref.psi_d1))
        return RefSample(ref.p, ref.v, np.array(d[0:3]), np.array(d[3:6]), np.array(d[6:9]),
                         ref.psi, ref.psi_d1, d[9])

    def update_values(self, t, flat):
        """
        :meth:`update` on a reference's 20 values (:func:`quad_core.msgs.reference_values`).

        The same filter step on the same floats, so every value equals :meth:`update`'s to
        the bit (tested); for a node that keeps the values as read.

        :param t: time (s).
        :param flat: the reference's 20 values, ``extended`` order (its accelerations, jerk,
            snap and yaw acceleration are ignored).
        :returns: list of 20 floats: ``flat`` with those from the filter.
        """
        d = self._step(t, float(flat[4]), float(flat[5]), float(flat[6]), float(flat[7]))
        return flat[0:8] + d[0:3] + [d[9]] + d[3:6] + [0.0] + d[6:9] + [0.0]

    def _step(self, t, f0, f1, f2, fy):
        """
        Take the velocity ``(f0, f1, f2)`` and yaw rate ``fy`` of time ``t``.

        :returns: the 10 derived floats (:meth:`quad_control.kalman_kernel.Filter.derived`).
        """
        if self.t is not None and t != self.t and \
                abs(t - self.t - self.period_s) > 1e-6 * self.period_s:
            self.reset()
        if self.t is None:
            self.filter.start(f0, f1, f2, fy)
            self.t = t
        elif t != self.t:
            self.filter.step(f0, f1, f2, fy)
            self.t = t
        return self.filter.derived()


def make_reference_derivatives(params, period_s):
    """
    Return the follower's derivative filter its controller parameters ask for, or None.

    :param params: controller_node parameters (``reference_derivatives`` and the
        ``reference_fit_*`` or ``reference_kalman_*`` ones).
    :param period_s: the control period (s): one reference sample per period.
    :returns: :class:`ReferenceDerivatives`, :class:`KalmanDerivatives` or None (``given``).
    :raises ValueError: for an unknown source or a bad parameter, naming it.
    """
    how = params['reference_derivatives']
    if how == 'fit':
        return ReferenceDerivatives(params['reference_fit_window_n'],
                                    params['reference_fit_degree'], period_s)
    if how == 'kalman':
        return KalmanDerivatives(params['reference_kalman_snap_rate_psd'],
                                 params['reference_kalman_velocity_noise_mps'],
                                 params['reference_kalman_yaw_jerk_psd'],
                                 params['reference_kalman_yaw_rate_noise_radps'], period_s)
    if how == 'given':
        return None
    raise ValueError('parameter reference_derivatives must be one of %s (got %r)'
                     % (', '.join(DERIVATIVE_SOURCES), how))
