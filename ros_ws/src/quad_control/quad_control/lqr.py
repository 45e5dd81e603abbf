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

from quad_core import jets, kernels
from quad_core.rotations import wrap_angle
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
        # the law's constants as one tuple of floats (the layout of lqr_law_python's k)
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
        out = _desired_attitude_jets(
            *(jets.Jet(alpha[i], alpha_d1[i], alpha_d2[i]) for i in range(3)),
            jets.Jet(ref.psi, ref.psi_d1, ref.psi_d2))
        return (np.array([j.v for j in out]), np.array([j.d1 for j in out]),
                np.array([j.d2 for j in out]))

    def compute(self, t, state, ref):
        """
        Return the Chapter 2 command; see the module docstring and :func:`lqr_law_python`.

        :param t: time in s (unused: the law is static).
        :param state: QuadState.
        :param ref: RefSample.
        :returns: ControlOutput with ``info`` holding ``e_p``, ``theta_err``, ``theta_d``,
            ``alpha``, ``alpha_d1`` and ``alpha_d2``.
        """
        s = (state.p.tolist() + state.v.tolist() + state.q.tolist() + state.w.tolist())
        r = (ref.p.tolist() + ref.v.tolist() + ref.a.tolist() + ref.j.tolist()
             + ref.s.tolist() + [float(ref.psi), float(ref.psi_d1), float(ref.psi_d2)])
        o = _law(s, r, self.k)
        flags = int(o[4])
        limits = tuple(name for bit, name in _LIMIT_BITS if flags & bit)
        a = np.array(o[5:])
        return ControlOutput(o[0], np.array(o[1:4]), limits, {
            'e_p': a[0:3], 'theta_err': a[3:6], 'theta_d': a[6:9], 'alpha': a[9:12],
            'alpha_d1': a[12:15], 'alpha_d2': a[15:18]})


#: the bits of the ``flags`` output of the law and the names of the limits, in report order
_LIMIT_BITS = ((1, 'virtual_input'), (2, 'thrust_min'), (4, 'tilt'), (8, 'thrust_max'))


def _desired_attitude_jets(a1, a2, a3, psi):
    """Return the jets (phi_d, theta_d, psi_d) of (2.19)-(2.20), correction 6."""
    cp, sp = jets.cos(psi), jets.sin(psi)
    theta = jets.atan2(a1 * cp + a2 * sp, a3)
    phi = jets.asin((a1 * sp - a2 * cp) / jets.sqrt(a1 * a1 + a2 * a2 + a3 * a3))
    return phi, theta, psi


def _gain(K, o, a0, a1, a2, b0, b1, b2):
    """Return ``-K[:, :3] a - K[:, 3:] b`` for the 3x6 gain stored row-major at ``K[o:]``."""
    return tuple(-(K[i] * a0 + K[i + 1] * a1 + K[i + 2] * a2)
                 - (K[i + 3] * b0 + K[i + 4] * b1 + K[i + 5] * b2)
                 for i in (o, o + 6, o + 12))


def _norm3(x0, x1, x2):
    return math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)


def lqr_law_python(s, r, k):
    """
    Return the Chapter 2 command of one state and reference, in plain floats.

    The reference of the C kernel ``quad_control._lqr`` (the same operations in the same
    order; ``test_lqr.py`` requires equality to the bit). ``W^-1`` in closed form:
    ``[[1, 0, -s_theta], [0, c_phi, s_phi c_theta], [0, -s_phi, c_phi c_theta]]``.

    :param s: state, 13 floats: p, v, q (w, x, y, z), body rates.
    :param r: reference, 18 floats: p, v, a, j, s, psi, psi', psi''.
    :param k: constants, 45 floats: K1 (3x6 row-major), K2 (3x6), mass, inertia (3), g,
        max |nu| (0: none), thrust min, tan(max tilt), thrust max.
    :returns: 23 numbers: f, tau (3), limit flags (bits of ``_LIMIT_BITS``), e_p (3),
        Theta error (3), Theta_d (3), alpha (3), alpha' (3), alpha'' (3).
    """
    px, py, pz, vx, vy, vz, qw, qx, qy, qz, w0, w1, w2 = s
    m, j0, j1, j2, g, nu_max, f_min, tan_tilt, f_max = k[36:45]
    # rotation matrix (quad_core.rotations.quat_to_rot)
    r00 = 1.0 - 2.0 * (qy * qy + qz * qz)
    r01 = 2.0 * (qx * qy - qw * qz)
    r02 = 2.0 * (qx * qz + qw * qy)
    r10 = 2.0 * (qx * qy + qw * qz)
    r11 = 1.0 - 2.0 * (qx * qx + qz * qz)
    r12 = 2.0 * (qy * qz - qw * qx)
    r20 = 2.0 * (qx * qz - qw * qy)
    r21 = 2.0 * (qy * qz + qw * qx)
    r22 = 1.0 - 2.0 * (qx * qx + qy * qy)
    # position loop (2.9)-(2.15)
    ep0, ep1, ep2 = px - r[0], py - r[1], pz - r[2]
    ev0, ev1, ev2 = vx - r[3], vy - r[4], vz - r[5]
    n0, n1, n2 = _gain(k, 0, ep0, ep1, ep2, ev0, ev1, ev2)
    flags = 0
    nn = _norm3(n0, n1, n2)
    if nu_max > 0.0 and nn > nu_max:
        c = nu_max / nn
        n0, n1, n2 = n0 * c, n1 * c, n2 * c
        flags |= 1
    ax, ay, az = m * (n0 + r[6]), m * (n1 + r[7]), m * (n2 + g + r[8])
    if az < f_min:
        az = f_min
        flags |= 2
    h = math.sqrt(ax * ax + ay * ay)
    hmax = az * tan_tilt
    if h > hmax:
        c = hmax / h
        ax, ay = ax * c, ay * c
        flags |= 4
    nn = _norm3(ax, ay, az)
    if nn > f_max:
        c = f_max / nn
        ax, ay, az = ax * c, ay * c, az * c
        flags |= 8
    f = _norm3(ax, ay, az)
    if flags:
        d10 = d11 = d12 = d20 = d21 = d22 = 0.0
    else:
        fm = f / m
        e10, e11, e12 = fm * r02 - r[6], fm * r12 - r[7], fm * r22 - g - r[8]
        d10, d11, d12 = _gain(k, 0, ev0, ev1, ev2, e10, e11, e12)
        d10, d11, d12 = m * (d10 + r[9]), m * (d11 + r[10]), m * (d12 + r[11])
        f1 = (ax * d10 + ay * d11 + az * d12) / f
        # jerk = (f' b3 + f R (w x e3)) / m, w x e3 = (w1, -w0, 0)
        e20 = (f1 * r02 + f * (r00 * w1 - r01 * w0)) / m - r[9]
        e21 = (f1 * r12 + f * (r10 * w1 - r11 * w0)) / m - r[10]
        e22 = (f1 * r22 + f * (r20 * w1 - r21 * w0)) / m - r[11]
        d20, d21, d22 = _gain(k, 0, e10, e11, e12, e20, e21, e22)
        d20, d21, d22 = m * (d20 + r[12]), m * (d21 + r[13]), m * (d22 + r[14])
    # desired attitude (2.19)-(2.20) with its derivatives
    dphi, dtheta, dpsi = _desired_attitude_jets(
        jets.Jet(ax, d10, d20), jets.Jet(ay, d11, d21), jets.Jet(az, d12, d22),
        jets.Jet(r[15], r[16], r[17]))
    # measured attitude (quad_core.rotations.rot_to_euler) and Euler rates W(Theta) w
    theta = -math.asin(max(-1.0, min(1.0, r20)))
    phi = math.atan2(r21, r22)
    psi = math.atan2(r10, r00)
    sf, cf, st, ct, tt = (math.sin(phi), math.cos(phi), math.sin(theta), math.cos(theta),
                          math.tan(theta))
    phi1 = w0 + (sf * tt) * w1 + (cf * tt) * w2
    theta1 = cf * w1 - sf * w2
    psi1 = (sf / ct) * w1 + (cf / ct) * w2
    # W' (its first column is zero)
    jf, jt = jets.Jet(phi, phi1), jets.Jet(theta, theta1)
    jsf, jcf, jtt, jct = jets.sin(jf), jets.cos(jf), jets.tan(jt), jets.cos(jt)
    wd01, wd02 = (jsf * jtt).d1, (jcf * jtt).d1
    wd11, wd12 = jcf.d1, -jsf.d1
    wd21, wd22 = (jsf / jct).d1, (jcf / jct).d1
    # attitude loop (2.21)-(2.26), correction 5
    t0, t1, t2 = phi - dphi.v, theta - dtheta.v, float(wrap_angle(psi - dpsi.v))
    u0, u1, u2 = _gain(k, 18, t0, t1, t2, phi1 - dphi.d1, theta1 - dtheta.d1,
                       psi1 - dpsi.d1)
    y0 = (u0 - (wd01 * w1 + wd02 * w2)) + dphi.d2
    y1 = (u1 - (wd11 * w1 + wd12 * w2)) + dtheta.d2
    y2 = (u2 - (wd21 * w1 + wd22 * w2)) + dpsi.d2
    x0 = y0 - st * y2
    x1 = cf * y1 + (sf * ct) * y2
    x2 = (cf * ct) * y2 - sf * y1
    h0, h1, h2 = j0 * w0, j1 * w1, j2 * w2
    return (f, j0 * x0 + (w1 * h2 - w2 * h1), j1 * x1 + (w2 * h0 - w0 * h2),
            j2 * x2 + (w0 * h1 - w1 * h0), flags, ep0, ep1, ep2, t0, t1, t2,
            dphi.v, dtheta.v, dpsi.v, ax, ay, az, d10, d11, d12, d20, d21, d22)


try:
    from ._lqr import law as _law_c          # the C kernel of lqr_law_python (see _lqr.c)
except ImportError:                          # pragma: no cover - built without a C compiler
    _law_c = None
# (the one backend switch of quad_core.kernels: QUAD_KERNELS=python runs the reference)
_law = (_law_c if kernels.default_backend() == 'compiled' else None) or lqr_law_python
