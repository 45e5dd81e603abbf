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

from quad_core import kernels
from quad_core.state import GRAVITY
from quad_core.vehicles import DEFAULT_VEHICLE, load_vehicle

from .base import ControlOutput, Controller

#: the law's kernel, :func:`quad_control.lqr_kernel.law` (compiled when built)
_kernel = kernels.load('quad_control.lqr_kernel')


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


#: the nominal model's default: the Chapter 2 vehicle's file (quad_core/vehicles)
_DEFAULT_VEHICLE = load_vehicle(DEFAULT_VEHICLE)


@dataclass
class LqrParams:
    """
    Parameters of the Chapter 2 controller.

    :param mass_kg: nominal mass used by the control law (default: the Chapter 2 vehicle's).
    :param inertia_kgm2: nominal diagonal inertia (default: the Chapter 2 vehicle's).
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

    mass_kg: float = _DEFAULT_VEHICLE['mass_kg']
    inertia_kgm2: tuple = _DEFAULT_VEHICLE['inertia_kgm2']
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
        # the law's constants as one tuple of floats (the layout of lqr_kernel.law's k)
        self.k = tuple(float(c) for c in self.K1.ravel()) + tuple(
            float(c) for c in self.K2.ravel()) + (
            self.mass, float(self.J[0]), float(self.J[1]), float(self.J[2]), GRAVITY,
            float(p.max_virtual_accel_mps2), float(p.thrust_min_n), self.tan_tilt,
            float(p.thrust_max_n))

    def desired_attitude(self, alpha, alpha_d1, alpha_d2, ref):
        """
        Return Theta_d and its first two derivatives from alpha and the yaw reference.

        :param alpha: desired thrust vector (N).
        :param alpha_d1: its time derivative.
        :param alpha_d2: its second time derivative.
        :param ref: RefSample (yaw and its derivatives).
        :returns: three 3-vectors (Theta_d, Theta_d', Theta_d'').
        """
        out = _kernel._desired_attitude_jets(
            *(_kernel.jet(alpha[i], alpha_d1[i], alpha_d2[i]) for i in range(3)),
            _kernel.jet(ref.psi, ref.psi_d1, ref.psi_d2))
        return (np.array([j.v for j in out]), np.array([j.d1 for j in out]),
                np.array([j.d2 for j in out]))

    def compute(self, t, state, ref):
        """
        Return the Chapter 2 command (the module docstring; :func:`quad_control.lqr_kernel.law`).

        :param t: time in s (unused: the law is static).
        :param state: QuadState.
        :param ref: RefSample.
        :returns: ControlOutput with ``info`` holding ``e_p``, ``theta_err``, ``theta_d``,
            ``alpha``, ``alpha_d1`` and ``alpha_d2``.
        """
        s = (state.p.tolist() + state.v.tolist() + state.q.tolist() + state.w.tolist())
        r = (ref.p.tolist() + ref.v.tolist() + ref.a.tolist() + ref.j.tolist()
             + ref.s.tolist() + [float(ref.psi), float(ref.psi_d1), float(ref.psi_d2)])
        return self.output(self.law_values(s, r))

    def law_values(self, s, r):
        """
        Return the law's outputs on floats (:func:`quad_control.lqr_kernel.law`).

        :meth:`compute` is this and :meth:`output`; a node that holds the state and the
        reference as floats calls it directly.

        :param s: the state's 13 floats ``[p, v, q, w]``
            (:func:`quad_core.msgs.wire_to_values`).
        :param r: the reference's 18 floats ``[p, v, a, j, s, psi, psi', psi'']``.
        :returns: tuple: thrust, torque (3), the limit flags (:func:`limits_of`), then the 18
            values of :meth:`compute`'s ``info`` in its order.
        """
        return _kernel.law(s, r, self.k)

    @staticmethod
    def law_reference(flat):
        """
        Return :meth:`law_values`'s reference floats from a reference's 20 values.

        :param flat: the values in :func:`quad_core.msgs.reference_values`'s ``extended``
            order (x, y, z, yaw of each order).
        :returns: list of 18 floats, the order :meth:`compute` builds from a RefSample.
        """
        return (flat[0:3] + flat[4:7] + flat[8:11] + flat[12:15] + flat[16:19]
                + [flat[3], flat[7], flat[11]])

    @staticmethod
    def output(o):
        """
        Return the :class:`~quad_control.base.ControlOutput` of :meth:`law_values`'s outputs.

        :param o: the outputs.
        :returns: ControlOutput.
        """
        limits = limits_of(o)
        a = np.array(o[5:])
        return ControlOutput(o[0], np.array(o[1:4]), limits, {
            'e_p': a[0:3], 'theta_err': a[3:6], 'theta_d': a[6:9], 'alpha': a[9:12],
            'alpha_d1': a[12:15], 'alpha_d2': a[15:18]})


#: the bits of the ``flags`` output of the law and the names of the limits, in report order
_LIMIT_BITS = ((1, 'virtual_input'), (2, 'thrust_min'), (4, 'tilt'), (8, 'thrust_max'))
#: the names of the limits of each value of ``flags`` (the law's four bits)
_LIMITS = tuple(tuple(name for bit, name in _LIMIT_BITS if flags & bit) for flags in range(16))


def limits_of(o):
    """
    Return the limits active in outputs ``o`` of :meth:`LqrTrackingController.law_values`.

    :param o: the law's outputs (``o[4]``: its flags).
    :returns: tuple of names, in report order.
    """
    return _LIMITS[int(o[4])]


def attitude_error_of(o):
    """
    Return the attitude error of the law's outputs ``o`` (``info['theta_err']``, 3 floats).

    :param o: the outputs of :meth:`LqrTrackingController.law_values`.
    :returns: tuple of 3 floats.
    """
    return o[8:11]
