"""
Distributed second-order sliding-mode estimators of the virtual leader (no ROS imports).

Thesis (4.7) and (4.10) with docs/theory.md, corrections 11-12, component-wise sign::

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
This is the project's single-hop bound in the place of (4.8)-(4.9) (the printed (4.8) mixes
units; docs/theory.md states both); for agents further from the leader the
cited result (Cao and Ren, IEEE TAC 2012) gives convergence in finite time without this explicit
constant, and the project measures it.
"""

from dataclasses import dataclass

import numpy as np

from quad_core import kernels
from quad_core.msgs import reference_sample, reference_values
from quad_core.trajectories import INFORMATION, RefSample

#: the kernel of (4.7) and (4.10) with the thesis's information (compiled when built)
_kernel = kernels.load('quad_estimator.smc_kernel')


def finite_time_bound(x_err0, y_err0, alpha, beta, xi):
    """
    Return the convergence-time bound of a directly connected agent (see module doc).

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


def network_bound(x_err0, y_err0, alpha, beta, xi):
    """
    Return a convergence-time bound of the whole estimator network (the project's, not (4.8)).

    The printed (4.8) is not consistent in its units (a position error times t1 over alpha1
    is s^2) and has terms this bound does not (``2 t1``, ``(xi + beta1) t1^2 / (2 alpha1)``):
    a unit-consistent reading of it gives about 12 s on the default file, this bound 5.1 s.
    Implemented, per component, with the max-norm argument of the cited estimator
    (Cao and Ren, IEEE TAC 2012) on digraphs in which the leader reaches every agent at every
    instant: the largest rate error ``V0 = max_i |y^_i(0) - y0(0)|`` decreases at least at
    ``beta - xi``, so every rate estimate is exact by ``t1 = V0 / (beta - xi)`` (this is
    (4.9)); until then the largest position-like error grows at most at ``V0``, so it is at
    most ``X0 + V0 t1`` at t1 (``X0 = max_i |x^_i(0) - x0(0)|``), and afterwards it decreases
    at ``alpha``: every estimate is exact by ``T = t1 + (X0 + V0 t1) / alpha``, the largest
    over the components. The same T holds for every agent (the max-norm argument does not
    separate them).

    :param x_err0: initial position-like errors, (n, k) (agent, component).
    :param y_err0: initial rate errors, (n, k).
    :param alpha: position gain.
    :param beta: rate gain, must exceed ``xi``.
    :param xi: bound on the leader's |y0'| per component.
    :returns: the bound in s (inf if beta <= xi).
    """
    ex = np.abs(np.atleast_2d(np.asarray(x_err0, dtype=float)))
    ey = np.abs(np.atleast_2d(np.asarray(y_err0, dtype=float)))
    if beta <= xi:
        return float('inf')
    v0 = ey.max(axis=0)
    t1 = v0 / (beta - xi)
    return float(np.max(t1 + (ex.max(axis=0) + v0 * t1) / alpha))


def disagreement(x_i, neighbours):
    """
    Return ``sum_j a_ij (x_i - x_j)``.

    :param x_i: own value (array).
    :param neighbours: list of (weight, value).
    :returns: array.
    """
    s = np.zeros_like(np.asarray(x_i, dtype=float))
    for w, x_j in neighbours:
        s += w * (x_i - np.asarray(x_j, dtype=float))
    return s


class SmcEstimator:
    """
    One agent's estimator of a second-order leader signal.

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
        """
        Advance one Euler step with the neighbours' current values.

        With no neighbour the estimate coasts (``x' = y``, ``y' = 0``).

        :param dt: step in s.
        :param x_neighbours: list of (a_ij, x_j).
        :param y_neighbours: list of (a_ij, y_j), the same neighbours.
        """
        sx = np.sign(disagreement(self.x, x_neighbours))
        sy = np.sign(disagreement(self.y, y_neighbours))
        self.x = self.x + dt * (self.y - self.alpha * sx)
        self.y = self.y - dt * self.beta * sy


def first_order_step(z, dt, beta, neighbours):
    """
    Advance a first-order sign consensus ``z' = -beta sgn(sum_j a_ij (z - z_j))`` one step.

    It reaches a leader signal z0 in finite time when ``beta`` exceeds the bound on |z0'|
    (Cao and Ren 2012, first-order case).

    :param z: own value.
    :param dt: step.
    :param beta: gain.
    :param neighbours: list of (a_ij, z_j).
    :returns: new value.
    """
    return z - dt * beta * np.sign(disagreement(z, neighbours))


@dataclass
class EstimatorGains:
    """
    Gains of one agent's leader estimator.

    :param alpha1: position gain of (4.7) (m/s).
    :param beta1: velocity gain of (4.7) (m/s^2), > the leader's acceleration bound.
    :param alpha2: yaw gain of (4.10) (rad/s).
    :param beta2: yaw-rate gain of (4.10) (rad/s^2), > the leader's yaw-acceleration bound.
    :param beta_acc: acceleration feed-forward gain (m/s^3), > the leader's jerk bound.
    :param beta_jerk: jerk feed-forward gain (m/s^4), > the leader's snap bound.
    :param beta_snap: snap feed-forward gain (m/s^5), > the bound on the snap's rate.
    :param beta_yaw_acc: yaw-acceleration feed-forward gain (rad/s^3).
    """

    alpha1: float = 5.0
    beta1: float = 10.0
    alpha2: float = 2.0
    beta2: float = 0.5
    beta_acc: float = 12.0
    beta_jerk: float = 24.0
    beta_snap: float = 48.0
    beta_yaw_acc: float = 0.05

    def validate(self):
        """Raise ValueError naming the first gain that is not > 0."""
        for k, v in self.__dict__.items():
            if not (v > 0.0 and np.isfinite(v)):
                raise ValueError('estimator gain %s must be > 0 (got %r)' % (k, v))


def predict(ref, tau):
    """Return a neighbour's sample ``tau`` seconds after it was taken (Taylor, held inputs)."""
    return RefSample(ref.p + tau * ref.v + 0.5 * tau * tau * ref.a, ref.v + tau * ref.a,
                     ref.a + tau * ref.j, ref.j + tau * ref.s, ref.s,
                     ref.psi + tau * ref.psi_d1 + 0.5 * tau * tau * ref.psi_d2,
                     ref.psi_d1 + tau * ref.psi_d2, ref.psi_d2)


def predict_values(f, tau):
    """
    Return :func:`predict` of a sample given by its 20 values, as its 20 values.

    The values are :func:`quad_core.msgs.reference_values`' with ``extended`` (x, y, z and
    yaw of each derivative order; the yaw entries of jerk and snap are 0). The same products
    and sums as :func:`predict`'s, on floats: equal to the bit (tested).

    :param f: the sample's values.
    :param tau: seconds after the sample was taken.
    :returns: list of 20 floats.
    """
    h = 0.5 * tau * tau
    out = [f[i] + tau * f[i + 4] + h * f[i + 8] for i in range(3)]
    out.append(f[3] + tau * f[7] + h * f[11])
    out += [f[i + 4] + tau * f[i + 8] for i in range(3)]
    out.append(f[7] + tau * f[11])
    out += [f[i + 8] + tau * f[i + 12] for i in range(3)]
    out.append(f[11])
    out += [f[i + 12] + tau * f[i + 16] for i in range(3)]
    out.append(0.0)
    out += f[16:19]
    out.append(0.0)
    return out


class NeighbourRate:
    """
    A neighbour's acceleration and yaw acceleration, estimated from its samples (no ROS).

    With the thesis's information a neighbour offers only position, velocity, yaw and yaw rate,
    which an estimator must hold over each exchange period; held constant, a velocity that
    changes lags by half a period at every hop. The receiver therefore estimates the rates of
    what it receives itself: the difference quotient of consecutive samples, smoothed by a
    first-order low-pass filter of time constant ``tau_s``, used only to extrapolate the
    neighbour's sample within the period (:func:`predict`). The first sample after a
    (re)start gives 0.

    :param tau_s: filter time constant (s); 0 takes the difference quotient unfiltered.
    """

    def __init__(self, tau_s):
        self.tau_s = float(tau_s)
        self.prev = None
        self.a = None
        self.psi_d2 = 0.0

    def update_values(self, t, f):
        """
        Take the neighbour's sample of time ``t``; return it with the estimated rates.

        The sample is given by its 20 values (:func:`predict_values`); component by
        component, the differences, quotients and filter of floats.

        :param t: time (s), one period after the previous call.
        :param f: the sample's values (position, velocity, yaw, yaw rate used).
        :returns: list of 20 floats: ``f``'s position, yaw, velocity and yaw rate, the
            estimated acceleration and yaw acceleration, jerk and snap 0.
        """
        prev = self.prev
        if prev is not None and t > prev[0]:
            dt = t - prev[0]
            pv = prev[1]
            a = [(f[4] - pv[0]) / dt, (f[5] - pv[1]) / dt, (f[6] - pv[2]) / dt]
            w2 = (f[7] - prev[2]) / dt
            if self.a is not None and self.tau_s > 0.0:
                k = dt / (self.tau_s + dt)
                old = self.a
                a = [old[0] + k * (a[0] - old[0]), old[1] + k * (a[1] - old[1]),
                     old[2] + k * (a[2] - old[2])]
                w2 = self.psi_d2 + k * (w2 - self.psi_d2)
            self.a, self.psi_d2 = a, float(w2)
        if prev is None or t > prev[0]:
            self.prev = (t, (float(f[4]), float(f[5]), float(f[6])), float(f[7]))
        if self.a is None:
            return list(f[0:8]) + _ZEROS12
        return list(f[0:8]) + self.a + [self.psi_d2] + _ZEROS8


_ZEROS8 = [0.0] * 8
_ZEROS12 = [0.0] * 12


class LeaderEstimator:
    """
    One agent's estimate of the virtual leader: (4.7), (4.10) and feed-forward channels.

    Position and velocity follow (4.7) with (alpha1, beta1); yaw and yaw rate follow (4.10) with
    (alpha2, beta2). The thesis's controller needs the second derivative of the estimated
    trajectory (correction 13), and the Chapter 2 attitude law needs two more for Theta_d' and
    Theta_d''; differentiating the chattering sign() estimates is useless, so the estimator is
    extended with first-order sign consensus channels for the leader's acceleration, jerk and
    snap and its yaw acceleration, which the leader publishes like its position. Each reaches
    the leader's value in finite time when its gain exceeds the bound on that signal's rate.

    One call of :meth:`step` covers one exchange period: the neighbours' samples of the period's
    start are extrapolated by their own derivatives (:func:`predict`) over ``substeps`` Euler
    steps, so the estimator can exchange messages at the control rate and integrate at 1 kHz.

    With ``information='thesis'`` (the default) only (4.7) and (4.10) run: the estimate has
    position, velocity, yaw and yaw rate, and its acceleration, jerk, snap and yaw acceleration
    stay 0 (the follower derives what it needs itself, docs/theory.md, Chapter 4). With
    ``'extended'`` the four feed-forward channels run as well.

    :param p0: initial position estimate.
    :param psi0: initial yaw estimate.
    :param gains: :class:`EstimatorGains`.
    :param v0: initial velocity estimate (default 0).
    :param information: ``thesis`` or ``extended``.
    :param neighbour_rate_tau_s: with ``thesis``, the filter of :class:`NeighbourRate` that
        estimates each neighbour's rates for the extrapolation (None: neighbours held linear).
    """

    def __init__(self, p0, psi0, gains, v0=None, information='thesis',
                 neighbour_rate_tau_s=None):
        gains.validate()
        if information not in INFORMATION:
            raise ValueError('information must be one of %s (got %r)'
                             % (', '.join(INFORMATION), information))
        self.extended = information == 'extended'
        self.rate_tau_s = None if self.extended else neighbour_rate_tau_s
        self.rates = {}
        self.g = gains
        z = np.zeros(3)
        self.est = RefSample(np.array(p0, dtype=float),
                             z.copy() if v0 is None else np.array(v0, dtype=float),
                             z.copy(), z.copy(), z.copy(), float(psi0), 0.0, 0.0)

    def estimate(self):
        """Return a copy of the current estimate as a RefSample."""
        e = self.est
        return RefSample(e.p.copy(), e.v.copy(), e.a.copy(), e.j.copy(), e.s.copy(), e.psi,
                         e.psi_d1, e.psi_d2)

    def step(self, period, substeps, neighbours, ids=None, t=None, stamps=None):
        """
        Advance one exchange period.

        :param period: period in s.
        :param substeps: Euler steps in the period.
        :param neighbours: list of (a_ij, sample) of the in-neighbours (the leader's state
            for j = 0) at the period's start, or taken at ``stamps``; a sample is a RefSample
            or the list of its 20 values (:func:`quad_core.msgs.reference_values`, as the
            node reads them, :func:`quad_core.msgs.reference_values_from_msg`; with the
            thesis's information the period is stepped on the values, the same arithmetic on
            floats). Empty: the estimate coasts.
        :param ids: the neighbours' node numbers (j), parallel to ``neighbours``; with the
            thesis's information and ``neighbour_rate_tau_s`` set, each one's rates are
            estimated (:class:`NeighbourRate`, restarted when j becomes a neighbour again).
        :param t: the period's start (s), with ``ids``.
        :param stamps: when each neighbour's sample was taken (s), parallel to
            ``neighbours`` (default: all at ``t``). An older sample enters its rate estimate
            at its own time and is then extrapolated to ``t`` by :func:`predict` (a late
            neighbour in lock-step, every neighbour that has not delivered yet when
            free-running).
        """
        if stamps is None:
            stamps = [t] * len(neighbours)
        if not self.extended:
            # (the thesis's path on the samples' values: the same arithmetic on floats)
            nb = [(w, r if isinstance(r, list) else reference_values(r))
                  for w, r in neighbours]
            if self.rate_tau_s is not None and ids is not None:
                for j in [j for j in self.rates if j not in ids]:
                    del self.rates[j]
                nb = [(w, self._rate(j).update_values(s, f))
                      for j, s, (w, f) in zip(ids, stamps, nb)]
            self._step_thesis(period, substeps, [
                (w, f if s == t else predict_values(f, t - s)) for s, (w, f) in zip(stamps, nb)])
            return
        neighbours = [(w, reference_sample(r) if isinstance(r, list) else r)
                      for w, r in neighbours]
        neighbours = [(w, r if s == t else predict(r, t - s))
                      for s, (w, r) in zip(stamps, neighbours)]
        g, e = self.g, self.est
        h = period / substeps
        for k in range(substeps):
            nb = [(w, predict(r, k * h)) for w, r in neighbours]
            sp = np.sign(disagreement(e.p, [(w, r.p) for w, r in nb]))
            sv = np.sign(disagreement(e.v, [(w, r.v) for w, r in nb]))
            sy = np.sign(disagreement(np.array([e.psi]), [(w, [r.psi]) for w, r in nb]))[0]
            sr = np.sign(disagreement(np.array([e.psi_d1]),
                                      [(w, [r.psi_d1]) for w, r in nb]))[0]
            a = first_order_step(e.a, h, g.beta_acc, [(w, r.a) for w, r in nb])
            j = first_order_step(e.j, h, g.beta_jerk, [(w, r.j) for w, r in nb])
            s = first_order_step(e.s, h, g.beta_snap, [(w, r.s) for w, r in nb])
            ya = first_order_step(np.array([e.psi_d2]), h, g.beta_yaw_acc,
                                  [(w, [r.psi_d2]) for w, r in nb])[0]
            p = e.p + h * (e.v - g.alpha1 * sp)
            v = e.v - h * g.beta1 * sv
            psi = e.psi + h * (e.psi_d1 - g.alpha2 * sy)
            psi_d1 = e.psi_d1 - h * g.beta2 * sr
            e = RefSample(p, v, a, j, s, float(psi), float(psi_d1), float(ya))
        self.est = e

    def _rate(self, j):
        """Return neighbour j's :class:`NeighbourRate`, started when j is new."""
        rate = self.rates.get(j)
        if rate is None:
            rate = self.rates[j] = NeighbourRate(self.rate_tau_s)
        return rate

    def _step_thesis(self, period, substeps, neighbours):
        """
        Advance one period of (4.7) and (4.10) only, by :mod:`quad_estimator.smc_kernel`.

        The same equations as the extended loop of :meth:`step` without its four feed-forward
        channels, in the kernel's plain double arithmetic.

        :param neighbours: list of (a_ij, the sample's 20 values, :func:`predict_values`).
        """
        g, e = self.g, self.est
        h = period / substeps
        flat = []
        for w, f in neighbours:
            flat += (float(w), f[0], f[1], f[2], f[4], f[5], f[6], f[8], f[9], f[10], f[3],
                     f[7], f[11])
        out = _kernel.step(flat, float(e.p[0]), float(e.p[1]), float(e.p[2]), float(e.v[0]),
                           float(e.v[1]), float(e.v[2]), float(e.psi), float(e.psi_d1), h,
                           int(substeps), g.alpha1, h * g.beta1, g.alpha2, h * g.beta2)
        self.est = RefSample(np.array(out[:3]), np.array(out[3:6]), e.a, e.j, e.s, out[6],
                             out[7], e.psi_d2)
