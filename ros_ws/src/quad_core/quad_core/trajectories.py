"""
Named reference trajectories with analytic time derivatives (no ROS imports).

Each trajectory is a sum of elementary terms per axis, so position derivatives up to the fourth
(snap) and yaw derivatives up to the second are exact. The thesis scenarios:

* ``chapter2``: pd = [10(1 - cos(pi t/360)), 10 sin(pi t/180), 10 - 9 exp(-0.2 t)],
  psi_d = (pi/2) sin(0.1 t).
* ``chapter3``: pd = [100 cos(0.05 t), 100 sin(0.05 t), 10 - 10 exp(-0.1 t)] with heading
  b2d = [sin(0.05 t), -cos(0.05 t), 0], i.e. psi_d = 0.05 t + pi.
* ``formation_leader``: p0 = [sin(2t) + t/5, sin(1.5 t) + 2 t, cos(2 t)],
  psi0 = (pi/2) sin(0.2 t).
* ``hover``: constant position ``[0, 0, 1]`` and zero yaw.
"""

import math
from dataclasses import dataclass

import numpy as np

POSITION_ORDER = 5  # value and derivatives 1..4
YAW_ORDER = 3       # value and derivatives 1..2


@dataclass
class RefSample:
    """
    A reference at one instant.

    :param p: position (m), world ENU.
    :param v: velocity (m/s).
    :param a: acceleration (m/s^2).
    :param j: jerk (m/s^3).
    :param s: snap (m/s^4).
    :param psi: yaw (rad).
    :param psi_d1: yaw rate (rad/s).
    :param psi_d2: yaw acceleration (rad/s^2).
    """

    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    j: np.ndarray
    s: np.ndarray
    psi: float
    psi_d1: float
    psi_d2: float


#: what the virtual leader offers the agents (docs/theory.md, correction 16): ``thesis``, the
#: states (4.7) and (4.10) estimate (position, velocity, yaw, yaw rate); ``extended``, also
#: acceleration, jerk, snap and yaw acceleration (an extension beyond the thesis).
INFORMATION = ('thesis', 'extended')


def leader_information(ref, information):
    """
    Return what the leader offers of its state ``ref`` under an information pattern.

    :param ref: RefSample (the leader's full state).
    :param information: one of :data:`INFORMATION`.
    :returns: RefSample; with ``thesis`` the acceleration, jerk, snap and yaw acceleration are 0.
    :raises ValueError: for an unknown pattern.
    """
    if information == 'extended':
        return ref
    if information != 'thesis':
        raise ValueError('information must be one of %s (got %r)' % (INFORMATION, information))
    z = np.zeros(3)
    return RefSample(ref.p, ref.v, z, z.copy(), z.copy(), ref.psi, ref.psi_d1, 0.0)


def _term_derivs(term, t, order):
    kind = term[0]
    if kind == 'const':
        return [term[1]] + [0.0] * (order - 1)
    if kind == 'lin':
        return [term[1] * t, term[1]] + [0.0] * (order - 2)
    if kind in ('cos', 'sin'):
        amp, w = term[1], term[2]
        f = math.cos if kind == 'cos' else math.sin
        return [amp * w ** n * f(w * t + n * math.pi / 2.0) for n in range(order)]
    if kind == 'exp':
        amp, lam = term[1], term[2]
        e = math.exp(lam * t)
        return [amp * lam ** n * e for n in range(order)]
    raise ValueError('unknown term kind %r' % (kind,))


def _axis_derivs(terms, t, order):
    out = np.zeros(order)
    for term in terms:
        out += _term_derivs(term, t, order)
    return out


class TermTrajectory:
    """
    A trajectory given as sums of terms per axis.

    A term is ``('const', c)``, ``('lin', c)`` (c t), ``('cos', A, w)`` (A cos(w t)),
    ``('sin', A, w)`` or ``('exp', A, lam)`` (A exp(lam t)).

    :param axes: three lists of terms for x, y, z.
    :param yaw: list of terms for the yaw angle.
    """

    def __init__(self, axes, yaw):
        self.axes = axes
        self.yaw = yaw

    def sample(self, t):
        """
        Return the :class:`RefSample` at time ``t``.

        :param t: time in s.
        :returns: RefSample.
        """
        d = np.array([_axis_derivs(ax, t, POSITION_ORDER) for ax in self.axes])
        y = _axis_derivs(self.yaw, t, YAW_ORDER)
        return RefSample(d[:, 0].copy(), d[:, 1].copy(), d[:, 2].copy(), d[:, 3].copy(),
                         d[:, 4].copy(), float(y[0]), float(y[1]), float(y[2]))


def _chapter2():
    return TermTrajectory(
        [[('const', 10.0), ('cos', -10.0, math.pi / 360.0)],
         [('sin', 10.0, math.pi / 180.0)],
         [('const', 10.0), ('exp', -9.0, -0.2)]],
        [('sin', math.pi / 2.0, 0.1)])


def _chapter3():
    return TermTrajectory(
        [[('cos', 100.0, 0.05)],
         [('sin', 100.0, 0.05)],
         [('const', 10.0), ('exp', -10.0, -0.1)]],
        [('const', math.pi), ('lin', 0.05)])


def _formation_leader():
    return TermTrajectory(
        [[('sin', 1.0, 2.0), ('lin', 0.2)],
         [('sin', 1.0, 1.5), ('lin', 2.0)],
         [('cos', 1.0, 2.0)]],
        [('sin', math.pi / 2.0, 0.2)])


def _hover():
    return TermTrajectory([[('const', 0.0)], [('const', 0.0)], [('const', 1.0)]],
                          [('const', 0.0)])


TRAJECTORIES = {
    'chapter2': _chapter2,
    'chapter3': _chapter3,
    'formation_leader': _formation_leader,
    'hover': _hover,
}


def make_trajectory(name):
    """
    Return the named trajectory.

    :param name: one of :data:`TRAJECTORIES`.
    :returns: TermTrajectory.
    :raises ValueError: for an unknown name, listing the known ones.
    """
    if name not in TRAJECTORIES:
        raise ValueError('unknown trajectory %r (known: %s)'
                         % (name, ', '.join(sorted(TRAJECTORIES))))
    return TRAJECTORIES[name]()
