"""
Chapter 2: LQR tracking controller (thesis section 2.3 with docs/theory.md, corrections).

Position loop (2.9)-(2.15): ``e = [p - pd, v - pd']``, ``nu = -K1 e`` with
``K1 = R1^-1 B1^T P1`` from the continuous algebraic Riccati equation (correction 4),
``alpha = m (nu + g e3 + pd'')`` and ``f = |alpha|``.

Desired attitude (2.19)-(2.20), correction 6: ``theta_d = atan2(a1 cos psi_d + a2 sin psi_d,
a3)`` and ``phi_d = asin((a1 sin psi_d - a2 cos psi_d) / |alpha|)``.

Their time derivatives are analytic: alpha' and alpha'' follow from the error dynamics using
the model with the controller's nominal mass (the applied thrust, the measured attitude and
body rates, and the reference's jerk and snap); :mod:`quad_core.jets` then carries them through
atan2 and asin exactly.

Attitude loop (2.21)-(2.26), correction 5:
``tau = J W^-1 (u - W' w + Theta_d'') + w x (J w)`` with ``u = -K2 [Theta~, Theta~']``, so
that ``Theta~'' = u``.

Limits: ``nu`` is kept within ``max_virtual_accel_mps2`` in norm (when set); ``alpha`` is kept
inside a cone of half angle ``max_tilt_rad`` about e3 (so the pitch
stays away from the W singularity) and ``thrust_min_n <= f <= thrust_max_n``. While a limit is
active the feed-forward derivatives of the desired angles are dropped (the limited ``alpha`` is
not differentiable there); the names of active limits are returned with every command.
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_continuous_are

from quad_core import jets
from quad_core.rotations import (E3, cross3, euler_rate_matrix, quat_to_rot, rot_to_euler,
                                 wrap_angle)
from quad_core.state import GRAVITY

from .base import ControlOutput, Controller


def double_integrator(n=3):
    """
    Return (A, B) of ``n`` decoupled double integrators, state ``[x, x']``.

    :param n: number of axes.
    :returns: (A, B).
    """
    z, eye = np.zeros((n, n)), np.eye(n)
    return np.block([[z, eye], [z, z]]), np.vstack([z, eye])


def lqr_gain(A, B, Q, R):
    """
    Return the infinite-horizon LQR gain ``K = R^-1 B^T P`` and ``P``.

    :param A: state matrix.
    :param B: input matrix.
    :param Q: state weight, positive semi-definite.
    :param R: input weight, positive definite.
    :returns: (K, P).
    """
    P = solve_continuous_are(A, B, Q, R)
    K = np.linalg.solve(R, B.T @ P)
    return K, P


@dataclass
class LqrParams:
    """
    Parameters of the Chapter 2 controller.

    :param mass_kg: nominal mass used by the control law.
    :param inertia_kgm2: nominal diagonal inertia.
    :param q_pos: Q1 weight on each position error.
    :param q_vel: Q1 weight on each velocity error.
    :param r_pos: R1 weight on each virtual input.
    :param q_att: Q2 weight on each angle error.
    :param q_rate: Q2 weight on each angle-rate error.
    :param r_att: R2 weight on each attitude input.
    :param thrust_min_n: smallest thrust commanded.
    :param thrust_max_n: largest thrust commanded.
    :param max_tilt_rad: largest angle between the thrust direction and e3.
    :param max_virtual_accel_mps2: largest norm of the virtual input nu (0: unbounded); a
        stiff position loop stays inside the vehicle's limits while the error is large.
    """

    mass_kg: float = 3.5
    inertia_kgm2: tuple = (0.13, 0.13, 0.13)
    q_pos: float = 10.0
    q_vel: float = 1.0
    r_pos: float = 1.0
    q_att: float = 400.0
    q_rate: float = 10.0
    r_att: float = 1.0
    thrust_min_n: float = 0.5
    thrust_max_n: float = 150.0
    max_tilt_rad: float = 1.0
    max_virtual_accel_mps2: float = 0.0

    def validate(self):
        """Raise ValueError naming the first parameter out of its range."""
        for name in ('mass_kg', 'q_pos', 'r_pos', 'q_att', 'r_att', 'thrust_max_n'):
            if not getattr(self, name) > 0.0:
                raise ValueError('%s must be > 0 (got %r)' % (name, getattr(self, name)))
        for name in ('q_vel', 'q_rate', 'thrust_min_n', 'max_virtual_accel_mps2'):
            if not getattr(self, name) >= 0.0:
                raise ValueError('%s must be >= 0 (got %r)' % (name, getattr(self, name)))
        if len(self.inertia_kgm2) != 3 or not all(j > 0.0 for j in self.inertia_kgm2):
            raise ValueError('inertia_kgm2 must be three values > 0 (got %r)'
                             % (self.inertia_kgm2,))
        if not 0.0 < self.max_tilt_rad < 0.5 * math.pi - 0.05:
            raise ValueError('max_tilt_rad must be in (0, pi/2 - 0.05) (got %r)'
                             % (self.max_tilt_rad,))
        if not self.thrust_min_n < self.thrust_max_n:
            raise ValueError('thrust_min_n must be below thrust_max_n')


def _w_and_wdot(phi, theta, phi_d1, theta_d1):
    """Return W(Theta) and its time derivative, via jets."""
    f, t = jets.Jet(phi, phi_d1), jets.Jet(theta, theta_d1)
    sf, cf, tt, ct = jets.sin(f), jets.cos(f), jets.tan(t), jets.cos(t)
    entries = [[1.0, sf * tt, cf * tt], [0.0, cf, -sf], [0.0, sf / ct, cf / ct]]
    W = np.array([[jets.Jet.lift(e).v for e in row] for row in entries])
    Wd = np.array([[jets.Jet.lift(e).d1 for e in row] for row in entries])
    return W, Wd


class LqrTrackingController(Controller):
    """
    Thesis Theorem 2.1 controller.

    :param params: :class:`LqrParams`.
    """

    name = 'lqr'

    def __init__(self, params=None):
        self.params = params or LqrParams()
        self.params.validate()
        p = self.params
        A, B = double_integrator(3)
        self.K1, _ = lqr_gain(A, B, np.diag([p.q_pos] * 3 + [p.q_vel] * 3),
                              np.eye(3) * p.r_pos)
        self.K2, _ = lqr_gain(A, B, np.diag([p.q_att] * 3 + [p.q_rate] * 3),
                              np.eye(3) * p.r_att)
        self.mass = float(p.mass_kg)
        self.J = np.asarray(p.inertia_kgm2, dtype=float)
        self.tan_tilt = math.tan(p.max_tilt_rad)

    def _limit_alpha(self, alpha):
        p = self.params
        limits = []
        a = alpha.copy()
        if a[2] < p.thrust_min_n:
            a[2] = p.thrust_min_n
            limits.append('thrust_min')
        h = math.hypot(a[0], a[1])
        hmax = a[2] * self.tan_tilt
        if h > hmax:
            a[:2] *= hmax / h
            limits.append('tilt')
        n = float(np.linalg.norm(a))
        if n > p.thrust_max_n:
            a *= p.thrust_max_n / n
            limits.append('thrust_max')
        return a, tuple(limits)

    def desired_attitude(self, alpha, alpha_d1, alpha_d2, ref):
        """
        Return Theta_d and its first two derivatives from alpha and the yaw reference.

        :param alpha: desired thrust vector (N).
        :param alpha_d1: its time derivative.
        :param alpha_d2: its second time derivative.
        :param ref: RefSample (yaw and its derivatives).
        :returns: three 3-vectors (Theta_d, Theta_d', Theta_d'').
        """
        a1, a2, a3 = (jets.Jet(alpha[i], alpha_d1[i], alpha_d2[i]) for i in range(3))
        psi = jets.Jet(ref.psi, ref.psi_d1, ref.psi_d2)
        cp, sp = jets.cos(psi), jets.sin(psi)
        theta = jets.atan2(a1 * cp + a2 * sp, a3)
        phi = jets.asin((a1 * sp - a2 * cp) / jets.sqrt(a1 * a1 + a2 * a2 + a3 * a3))
        out = (phi, theta, psi)
        return (np.array([j.v for j in out]), np.array([j.d1 for j in out]),
                np.array([j.d2 for j in out]))

    def compute(self, t, state, ref):
        """
        Return the Chapter 2 command; see the module docstring.

        :param t: time in s (unused: the law is static).
        :param state: QuadState.
        :param ref: RefSample.
        :returns: ControlOutput with ``info`` holding ``e_p``, ``theta_err`` and ``theta_d``.
        """
        m, J = self.mass, self.J
        R = quat_to_rot(state.q)
        w = state.w
        e_p = state.p - ref.p
        e_v = state.v - ref.v
        K1p, K1v = self.K1[:, :3], self.K1[:, 3:]
        nu = -K1p @ e_p - K1v @ e_v
        nu_max = self.params.max_virtual_accel_mps2
        nu_norm = float(np.linalg.norm(nu))
        saturated = nu_max > 0.0 and nu_norm > nu_max
        if saturated:
            nu = nu * (nu_max / nu_norm)
        alpha_raw = m * (nu + GRAVITY * E3 + ref.a)
        alpha, limits = self._limit_alpha(alpha_raw)
        if saturated:
            limits = ('virtual_input',) + limits
        f = float(np.linalg.norm(alpha))
        b3 = R[:, 2]
        if limits:
            alpha_d1 = np.zeros(3)
            alpha_d2 = np.zeros(3)
        else:
            e_v_d1 = (f / m) * b3 - GRAVITY * E3 - ref.a
            alpha_d1 = m * (-K1p @ e_v - K1v @ e_v_d1 + ref.j)
            f_d1 = float(alpha @ alpha_d1) / f
            jerk = (f_d1 * b3 + f * (R @ cross3(w, E3))) / m
            e_v_d2 = jerk - ref.j
            alpha_d2 = m * (-K1p @ e_v_d1 - K1v @ e_v_d2 + ref.s)
        th_d, th_d1, th_d2 = self.desired_attitude(alpha, alpha_d1, alpha_d2, ref)
        theta = rot_to_euler(R)
        theta_dot = euler_rate_matrix(theta[0], theta[1]) @ w
        W, Wd = _w_and_wdot(theta[0], theta[1], theta_dot[0], theta_dot[1])
        err = theta - th_d
        err[2] = float(wrap_angle(err[2]))
        err_d1 = theta_dot - th_d1
        u = -self.K2[:, :3] @ err - self.K2[:, 3:] @ err_d1
        tau = J * np.linalg.solve(W, u - Wd @ w + th_d2) + cross3(w, J * w)
        return ControlOutput(f, tau, limits, {'e_p': e_p, 'theta_err': err, 'theta_d': th_d,
                                              'alpha': alpha, 'alpha_d1': alpha_d1,
                                              'alpha_d2': alpha_d2})
