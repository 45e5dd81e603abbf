"""
Chapter 3: robust adaptive (Theorem 3.1) and saturated robust adaptive (Theorem 3.2) tracking.

Both controllers are quaternion based and behind the :class:`~quad_control.base.Controller`
interface. Notation follows thesis sections 3.4-3.5 with docs/theory.md, corrections 7-10.

Position loop (both), (3.13)-(3.17): ``Lambda1 = k1 e_p + k2 e_v``, ``Lambda2 = k2 e_v``,
``G = k2 sigma1(Lambda1) + k2 sigma2(Lambda2) + k1 e_v``,
``alpha = (-sigma1(Lambda1) - sigma2(Lambda2) - D1 h(G, delta) + g e3 + pd'') / beta`` and
``f = |alpha|`` (3.21), with ``beta`` the estimate of 1/m updated by (3.14) with projection onto
``[1/m_max, 1/m_min]``; ``h(G, delta)_j = G_j / sqrt(G_j^2 + delta^2)``,
``delta(t) = max(exp(-delta1 t), delta_floor)`` (``delta_floor = 0`` is the thesis).

Desired attitude (3.22)-(3.24): ``r3 = alpha / |alpha|`` (Theorem 3.2: ``R_a^T alpha``,
(3.44)-(3.45)), ``r2`` from ``b2d`` and ``b3d = (pd'' + g e3) / |pd'' + g e3|``, ``r1 = r2 x r3``
normalised. ``b2d = [-sin psi_d, cos psi_d, 0]`` is the heading of the reference's yaw
(the chapter3 trajectory's ``psi_d = 0.05 t + pi`` gives the thesis's ``b2d``). ``q_d`` is
Shepperd's conversion of ``R_d`` with the sign closest to the previous ``q_d`` (continuous in
time, item 10).

Derivatives (item 10), analytic: the thrust vector ``alpha`` is evaluated as a second-order
:class:`quad_core.jets.ArrayJet` (``e_v' = beta f R e3 - g e3 - pd''`` and its derivative use
the model with the current estimates, the measured attitude and body rates, the estimate
update laws and the reference's jerk and snap; disturbances are taken as zero), so ``R_d``,
``R_d'`` and ``R_d''`` are exact functions of the state. ``omega_d = vee(R_d^T R_d')``, equal
to (3.25) ``2 A(q_d)^T q_d'``, and ``omega_d' = vee(R_d'^T R_d' + R_d^T R_d'')``. ``mu'`` is the
first-order jet of (3.31) / (3.49), with ``q~' `` from (3.28) / (3.47).

Theorem 3.1, (3.31), (3.34)-(3.35): ``mu = -k3 eps~ + R~^T omega_d
+ 2 beta |alpha| S(e3)^T (eta~ I + S(eps~))^T R_d^T G``, ``omega~ = omega - mu``,
``Y = S(omega) Gamma(omega) + Gamma(mu')``, ``tau = -k4 omega~ - eps~ + Y a^ - D2 h(omega~,
delta)`` and ``a^' = Proj_[J_min, J_max](-gamma2 Y^T omega~)``.

Theorem 3.2, (3.37)-(3.52): the auxiliary system ``q_a' = A(q_a)(R~_a omega_a - k5 eps_a)/2``,
``omega_a' = -k4 omega_a + Gamma(theta^)(tau - tau_d)`` is integrated inside the controller;
``q~ = q_d^-1 (x) q_a^-1 (x) q``, ``mu`` of (3.49), ``omega~ = omega - mu - omega_a``, ``tau_d``
of (3.50), ``tau = sigma3(tau_d)`` with ``sigma3(x) = M_tau tanh(x / M_tau)`` (slope 1 at zero;
``sigma3_slope`` changes it), ``theta^' = Proj_[1/J_max, 1/J_min](gamma2 tau omega~)`` (item 9),
``Pi^' = gamma3 B omega~`` (item 9). The chain for ``mu'`` needs ``omega_a'``, which depends on
``tau_d`` itself: the chain leaves the saturation deficit out (``omega_a' = -k4 omega_a``
there; docs/theory.md says why: the previous step's deficit instead diverged from 2 m off).

Integration: at each call, the adaptive states (and the auxiliary system) are advanced from the
previous call's time with explicit Euler using the previous call's derivatives, then clipped to
their projection sets (the discrete form of Proj); ``q_a`` is advanced with the exponential map,
so it stays a unit quaternion.

Thrust condition (item 8): ``|alpha| <= m_max (sqrt(3) (M1 + M2 + D1 + Mp) + g)``; for Theorem
3.2 the parameters are refused unless ``M1 + M2 < (M_f / m_max - g) / sqrt(3) - D1 - Mp``, and
Lemma 1 (3.19) ``g - Mp - M1 - M2 - D1 > 0`` is required of both. ``f`` is in any case clamped
to ``M_f`` (the ``thrust_max`` limit, which the condition keeps inactive).
"""

import math
from dataclasses import dataclass

import numpy as np

from quad_core.jets import ArrayJet, acolumns, across, adot, anorm, askew, asqrt, tanh_array
from quad_core.rotations import E3, cross3, quat_conj, quat_mul, quat_to_rot, rot_to_euler, \
    rot_to_quat, skew, wrap_angle
from quad_core.state import GRAVITY

from .base import ControlOutput, Controller


def saturation(x, bound, slope=None):
    """
    Smooth monotone saturation ``bound tanh(slope x / bound)``.

    Meets (a)-(c) of thesis section 3.3. ``slope=None`` is the thesis's ``M tanh(x)`` (slope
    ``M`` at zero).

    :param x: array, or :class:`~quad_core.jets.ArrayJet`.
    :param bound: M > 0.
    :param slope: slope at zero (default: ``bound``).
    :returns: same kind as ``x``.
    """
    c = 1.0 if slope is None else slope / bound
    if isinstance(x, ArrayJet):
        return bound * tanh_array(c * x)
    return bound * np.tanh(c * np.asarray(x, dtype=float))


def smooth_sign(g, delta):
    """
    Return ``h(G, delta)`` of (3.17), element-wise ``G / sqrt(G^2 + delta^2)``.

    :param g: array or ArrayJet.
    :param delta: positive number or scalar ArrayJet.
    :returns: same kind as ``g``.
    """
    if isinstance(g, ArrayJet):
        return g / asqrt(g * g + ArrayJet.lift(delta) * delta)
    g = np.asarray(g, dtype=float)
    return g / np.sqrt(g * g + delta * delta)


def projection(x, rate, lo, hi):
    """
    Projection operator of (3.14): the rate, or 0 where it would leave ``[lo, hi]``.

    :param x: current estimate(s).
    :param rate: unconstrained rate(s).
    :param lo: lower bound(s).
    :param hi: upper bound(s).
    :returns: projected rate (array).
    """
    x, rate = np.asarray(x, dtype=float), np.asarray(rate, dtype=float)
    keep = ((x > lo) & (x < hi)) | ((x <= lo) & (rate > 0.0)) | ((x >= hi) & (rate < 0.0))
    return np.where(keep, rate, 0.0)


def project_step(x, rate, dt, lo, hi):
    """
    One explicit Euler step of a projected update law, clipped to ``[lo, hi]``.

    :param x: estimate(s).
    :param rate: rate(s) from :func:`projection`.
    :param dt: step (s).
    :param lo: lower bound(s).
    :param hi: upper bound(s).
    :returns: new estimate(s), always inside the set.
    """
    return np.clip(np.asarray(x, dtype=float) + dt * np.asarray(rate), lo, hi)


def quat_rate_matrix(q):
    """
    Return ``A(q)`` of (3.10), with ``q' = A(q) omega / 2``.

    :param q: unit quaternion (w, x, y, z).
    :returns: 4x3 array.
    """
    return np.vstack([-q[1:], q[0] * np.eye(3) + skew(q[1:])])


def quat_exp_step(q, nu, dt):
    """
    Advance ``q' = q (x) (0, nu) / 2`` over ``dt`` with constant body rate ``nu``.

    :param q: unit quaternion.
    :param nu: body rate (rad/s).
    :param dt: step (s).
    :returns: unit quaternion.
    """
    nu = np.asarray(nu, dtype=float)
    n = float(np.linalg.norm(nu))
    if n < 1e-12:
        dq = np.concatenate([[1.0], 0.5 * dt * nu])
    else:   # numpy functions: a non-finite rate propagates as NaN instead of raising
        dq = np.concatenate([[np.cos(0.5 * n * dt)], np.sin(0.5 * n * dt) * nu / n])
    out = quat_mul(q, dq)
    return out / np.linalg.norm(out)


def vee(M):
    """
    Return the vector of the skew part of a 3x3 matrix (inverse of ``skew``).

    :param M: 3x3 array.
    :returns: 3-vector.
    """
    return 0.5 * np.array([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])


def heading_jets(ref):
    """
    Return the jets of ``b2d`` (from the yaw) and ``b3d`` (from pd'') of a reference.

    :param ref: RefSample.
    :returns: (b2d, b3d) ArrayJets.
    """
    c, s = math.cos(ref.psi), math.sin(ref.psi)
    w1, w2 = ref.psi_d1, ref.psi_d2
    b2d = ArrayJet([-s, c, 0.0], [-c * w1, -s * w1, 0.0],
                   [s * w1 * w1 - c * w2, -c * w1 * w1 - s * w2, 0.0])
    acc = ArrayJet(ref.a + GRAVITY * E3, ref.j, ref.s)
    return b2d, acc / anorm(acc)


def desired_rotation(r3, b2d, b3d):
    """
    Return ``R_d = [r1, r2, r3]`` of (3.22)-(3.24) as a matrix ArrayJet.

    :param r3: unit thrust direction, ArrayJet.
    :param b2d: desired heading direction, ArrayJet.
    :param b3d: reference thrust direction, ArrayJet.
    :returns: ArrayJet of shape (3, 3).
    """
    r2n = adot(r3, b3d) * b2d - adot(r3, b2d) * b3d
    r2 = r2n / anorm(r2n)
    r1n = across(r2, r3)
    r1 = r1n / anorm(r1n)
    return acolumns(r1, r2, r3)


def body_rate_jet(Rj):
    """
    Return ``omega`` and ``omega'`` of a rotation jet, ``S(omega) = R^T R'``.

    :param Rj: ArrayJet of a rotation matrix with two derivatives.
    :returns: (omega, omega') 3-vectors.
    """
    return vee(Rj.v.T @ Rj.d1), vee(Rj.d1.T @ Rj.d1 + Rj.v.T @ Rj.d2)


def thrust_bound(m1, m2, d1, mp, mass_max):
    """
    Upper bound (3.20), corrected (docs/theory.md, correction 8), on ``|alpha|``.

    :param m1: M1.
    :param m2: M2.
    :param d1: D1.
    :param mp: Mp.
    :param mass_max: m_max (kg).
    :returns: N.
    """
    return mass_max * (math.sqrt(3.0) * (m1 + m2 + d1 + mp) + GRAVITY)


@dataclass
class AdaptiveParams:
    """
    Parameters of the Theorem 3.1 controller (defaults: thesis section 3.6 where given).

    :param mass_kg: nominal mass: the initial estimate ``beta(0) = 1/mass_kg``.
    :param inertia_kgm2: nominal diagonal inertia: the initial inertia estimate.
    :param mass_min_kg: m_min of Assumption 1.
    :param mass_max_kg: m_max of Assumption 1.
    :param inertia_min_kgm2: J_min of Assumption 2.
    :param inertia_max_kgm2: J_max of Assumption 2.
    :param d1_bound_mps2: D1 of Assumption 3.
    :param d2_bound_nm: D2 of Assumption 3.
    :param accel_bound_mps2: Mp of Assumption 4 (bound on each component of pd'').
    :param m1: M1 of sigma1.
    :param m2: M2 of sigma2.
    :param k1: position gain.
    :param k2: velocity gain.
    :param k3: attitude gain.
    :param k4: rate gain.
    :param gamma1: adaptation gain of beta.
    :param gamma2: adaptation gain of the inertia estimate.
    :param delta1: decay rate of delta(t) (1/s).
    :param delta_floor: lower bound on delta(t) (0: the thesis).
    :param thrust_max_n: M_f, the clamp on f.
    """

    mass_kg: float = 0.85
    inertia_kgm2: tuple = (0.075, 0.075, 0.075)
    mass_min_kg: float = 0.7
    mass_max_kg: float = 1.0
    inertia_min_kgm2: float = 0.03
    inertia_max_kgm2: float = 0.12
    d1_bound_mps2: float = 0.05
    d2_bound_nm: float = 0.05
    accel_bound_mps2: float = 0.25
    m1: float = 4.0
    m2: float = 4.0
    k1: float = 0.1
    k2: float = 0.5
    k3: float = 8.0
    k4: float = 1.0
    gamma1: float = 0.5
    gamma2: float = 0.5
    delta1: float = 0.1
    delta_floor: float = 0.05
    thrust_max_n: float = 50.0

    positive = ('mass_kg', 'mass_min_kg', 'mass_max_kg', 'inertia_min_kgm2', 'inertia_max_kgm2',
                'm1', 'm2', 'k1', 'k2', 'k3', 'k4', 'gamma1', 'gamma2', 'delta1',
                'thrust_max_n')
    nonnegative = ('d1_bound_mps2', 'd2_bound_nm', 'accel_bound_mps2', 'delta_floor')

    def validate(self):
        """Raise ValueError naming the first parameter out of its range."""
        for name in self.positive:
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError('%s must be > 0 (got %r)' % (name, v))
        for name in self.nonnegative:
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError('%s must be >= 0 (got %r)' % (name, v))
        if len(self.inertia_kgm2) != 3 or not all(j > 0.0 for j in self.inertia_kgm2):
            raise ValueError('inertia_kgm2 must be three values > 0 (got %r)'
                             % (self.inertia_kgm2,))
        if not self.mass_min_kg < self.mass_max_kg:
            raise ValueError('mass_min_kg must be below mass_max_kg')
        if not self.inertia_min_kgm2 < self.inertia_max_kgm2:
            raise ValueError('inertia_min_kgm2 must be below inertia_max_kgm2')
        if not self.delta_floor < 1.0:
            raise ValueError('delta_floor must be below 1 (delta(0) = 1)')
        margin = GRAVITY - self.accel_bound_mps2 - self.m1 - self.m2 - self.d1_bound_mps2
        if not margin > 0.0:
            raise ValueError('m1 + m2 = %g violates Lemma 1 (3.19): g - Mp - M1 - M2 - D1 = %g '
                             'must be > 0, or alpha may vanish' % (self.m1 + self.m2, margin))

    def bound(self):
        """
        Return the thrust bound of (3.20), corrected (docs/theory.md, correction 8).

        :returns: N.
        """
        return thrust_bound(self.m1, self.m2, self.d1_bound_mps2, self.accel_bound_mps2,
                            self.mass_max_kg)


@dataclass
class SaturatedParams(AdaptiveParams):
    """
    Parameters of the Theorem 3.2 controller (adds to :class:`AdaptiveParams`).

    :param torque_max_nm: M_tau = M3, the bound on each torque component.
    :param sigma3_slope: slope of sigma3 at zero (1: tau = tau_d below saturation).
    :param k5: gain of the auxiliary attitude.
    :param gamma3: adaptation gain of Pi^.
    """

    m1: float = 0.4
    m2: float = 0.4
    k1: float = 0.1
    k2: float = 0.3
    k3: float = 2.0
    k4: float = 4.0
    k5: float = 1.0
    gamma2: float = 1.0
    gamma3: float = 0.1
    thrust_max_n: float = 12.0
    torque_max_nm: float = 0.05
    sigma3_slope: float = 1.0

    positive = AdaptiveParams.positive + ('torque_max_nm', 'sigma3_slope', 'k5', 'gamma3')

    def validate(self):
        """Raise ValueError naming the first parameter out of its range (adds item 8)."""
        super().validate()
        limit = ((self.thrust_max_n / self.mass_max_kg - GRAVITY) / math.sqrt(3.0)
                 - self.d1_bound_mps2 - self.accel_bound_mps2)
        if not self.m1 + self.m2 < limit:
            raise ValueError(
                'm1 + m2 = %g cannot keep f <= thrust_max_n = %g N (docs/theory.md, correction '
                '8): needs '
                'm1 + m2 < (M_f/m_max - g)/sqrt(3) - D1 - Mp = %.4g'
                % (self.m1 + self.m2, self.thrust_max_n, limit))


def _first_order(j):
    return ArrayJet(j.v, j.d1)


class _AdaptiveBase(Controller):
    """Shared position loop, desired attitude and bookkeeping of the Chapter 3 laws."""

    def __init__(self, params):
        params.validate()
        self.params = params
        p = params
        self.beta_lo, self.beta_hi = 1.0 / p.mass_max_kg, 1.0 / p.mass_min_kg
        self.bound_n = p.bound()
        self.reset()

    def reset(self):
        """Return every adaptive state to its initial value."""
        p = self.params
        self.beta = float(np.clip(1.0 / p.mass_kg, self.beta_lo, self.beta_hi))
        self.beta_dot = 0.0
        self.t_prev = None
        self.qd_prev = None

    def _delta(self, t):
        p = self.params
        d = math.exp(-p.delta1 * t)
        if d <= p.delta_floor:
            return ArrayJet(p.delta_floor)
        return ArrayJet(d, -p.delta1 * d, p.delta1 * p.delta1 * d)

    def _alpha(self, ep, ev, beta, delta, acc):
        """Return the jets of alpha (3.13) and G (3.16)."""
        p = self.params
        s1 = saturation(p.k1 * ep + p.k2 * ev, p.m1)
        s2 = saturation(p.k2 * ev, p.m2)
        G = p.k2 * s1 + p.k2 * s2 + p.k1 * ev
        h = smooth_sign(G, delta)
        alpha = (-s1 - s2 - p.d1_bound_mps2 * h + GRAVITY * E3 + acc) / beta
        return alpha, G

    def _thrust_vector(self, t, state, ref, R):
        """
        Position loop with analytic derivatives (see the module docstring).

        :returns: (alpha jet, G jet, f, f', beta jet, delta jet, e_p).
        """
        p = self.params
        b3 = R[:, 2]
        w = state.w
        e_p, e_v = state.p - ref.p, state.v - ref.v
        delta = self._delta(t)
        beta = self.beta
        alpha0, G0 = self._alpha(ArrayJet(e_p), ArrayJet(e_v), ArrayJet(beta), delta,
                                 ArrayJet(ref.a))
        f = float(np.linalg.norm(alpha0.v))
        fb3 = f * b3
        e_v1 = beta * fb3 - GRAVITY * E3 - ref.a
        beta_rate = float(projection(beta, p.gamma1 * float(G0.v @ fb3), self.beta_lo,
                                     self.beta_hi))
        alpha1, G1 = self._alpha(ArrayJet(e_p, e_v), ArrayJet(e_v, e_v1),
                                 ArrayJet(beta, beta_rate), delta, ArrayJet(ref.a, ref.j))
        f1 = float(alpha1.v @ alpha1.d1) / f
        fb3_1 = f1 * b3 + f * (R @ cross3(w, E3))
        e_v2 = beta_rate * fb3 + beta * fb3_1 - ref.j
        beta_acc = p.gamma1 * float(G1.d1 @ fb3 + G1.v @ fb3_1) if beta_rate != 0.0 else 0.0
        beta_j = ArrayJet(beta, beta_rate, beta_acc)
        alpha, G = self._alpha(ArrayJet(e_p, e_v, e_v1), ArrayJet(e_v, e_v1, e_v2), beta_j,
                               delta, ArrayJet(ref.a, ref.j, ref.s))
        self.beta_dot = beta_rate
        return alpha, G, f, f1, beta_j, delta, e_p

    def _desired(self, r3_source, ref):
        """Return (R_d jet, omega_d, omega_d', q_d); ``r3_source`` is alpha or R_a^T alpha."""
        b2d, b3d = heading_jets(ref)
        Rd = desired_rotation(r3_source / anorm(r3_source), b2d, b3d)
        wd, wd1 = body_rate_jet(Rd)
        qd = rot_to_quat(Rd.v, self.qd_prev)
        self.qd_prev = qd
        return Rd, wd, wd1, qd

    def _limits(self, f, est, rate, lo, hi, saturated=False):
        """
        Clamp f to M_f and name the active limits.

        :param f: thrust from (3.21).
        :param est: inertia estimate (a^ or theta^), ``rate`` its projected rate, ``lo`` and
            ``hi`` its set.
        :param saturated: the torque demand exceeded M_tau (Theorem 3.2).
        :returns: (f, tuple of limit names).
        """
        limits = []
        if f > self.params.thrust_max_n:
            f = self.params.thrust_max_n
            limits.append('thrust_max')
        if saturated:
            limits.append('torque_saturation')
        if self.beta_dot == 0.0 and not self.beta_lo < self.beta < self.beta_hi:
            limits.append('mass_projection')
        if np.any((rate == 0.0) & ((est <= lo) | (est >= hi))):
            limits.append('inertia_projection')
        return f, tuple(limits)

    @staticmethod
    def _euler_error(R, R_target):
        err = rot_to_euler(R) - rot_to_euler(R_target)
        err[2] = float(wrap_angle(err[2]))
        return err

    def _step_time(self, t):
        dt = 0.0 if self.t_prev is None else t - self.t_prev
        self.t_prev = t
        return max(dt, 0.0)

    def _mu(self, qt, qt_dot, Rt, Rt_dot, wd, wd1, beta_j, f, f1, Rm, G, aux=None):
        """
        Return the first-order jet of the virtual rate (3.31) or, with ``aux``, (3.49).

        :param qt: tracking-error quaternion q~ and ``qt_dot`` its derivative.
        :param Rt: R~ and ``Rt_dot`` its derivative.
        :param wd: omega_d and ``wd1`` its derivative.
        :param beta_j: jet of beta; ``f``, ``f1``: |alpha| and its derivative.
        :param Rm: jet of the rotation whose transpose multiplies ``G`` (R_d, or R_a R_d).
        :param G: jet of G.
        :param aux: jet of ``k5 R~_a^T eps_a`` (Theorem 3.2), subtracted.
        :returns: ArrayJet (value and first derivative).
        """
        eta = ArrayJet(qt[0], qt_dot[0])
        eps = ArrayJet(qt[1:], qt_dot[1:])
        Mq = eta * np.eye(3) + askew(eps)
        gain = 2.0 * ArrayJet(beta_j.v, beta_j.d1) * ArrayJet(f, f1)
        mu = (-self.params.k3 * eps + ArrayJet(Rt, Rt_dot).T @ ArrayJet(wd, wd1)
              + gain * (skew(E3).T @ (Mq.T @ (_first_order(Rm).T @ _first_order(G)))))
        return mu if aux is None else mu - aux


class RobustAdaptiveController(_AdaptiveBase):
    """
    Thesis Theorem 3.1 controller; see the module docstring.

    :param params: :class:`AdaptiveParams`.
    """

    name = 'robust_adaptive'

    def __init__(self, params=None):
        super().__init__(params or AdaptiveParams())

    def reset(self):
        """Return every adaptive state to its initial value."""
        super().reset()
        p = self.params
        self.a_hat = np.clip(np.asarray(p.inertia_kgm2, dtype=float), p.inertia_min_kgm2,
                             p.inertia_max_kgm2)
        self.a_hat_dot = np.zeros(3)

    def compute(self, t, state, ref):
        """
        Return the Theorem 3.1 command.

        :param t: time in s.
        :param state: QuadState.
        :param ref: RefSample.
        :returns: ControlOutput; ``info`` holds ``e_p``, ``q_err``, ``inv_mass_est``,
            ``inertia_est``, ``theta_err``.
        """
        p = self.params
        dt = self._step_time(t)
        if dt > 0.0:
            self.beta = float(project_step(self.beta, self.beta_dot, dt, self.beta_lo,
                                           self.beta_hi))
            self.a_hat = project_step(self.a_hat, self.a_hat_dot, dt, p.inertia_min_kgm2,
                                      p.inertia_max_kgm2)
        R = quat_to_rot(state.q)
        w = state.w
        alpha, G, f, f1, beta_j, delta, e_p = self._thrust_vector(t, state, ref, R)
        Rd, wd, wd1, qd = self._desired(alpha, ref)
        qt = quat_mul(quat_conj(qd), state.q)
        Rt = Rd.v.T @ R
        qt_dot = 0.5 * quat_rate_matrix(qt) @ (w - Rt.T @ wd)
        Rt_dot = Rd.d1.T @ R + Rd.v.T @ R @ skew(w)
        mu = self._mu(qt, qt_dot, Rt, Rt_dot, wd, wd1, beta_j, f, f1, Rd, G)
        w_err = w - mu.v
        Y = skew(w) @ np.diag(w) + np.diag(mu.d1)
        dl = float(delta.v)
        tau = (-p.k4 * w_err - qt[1:] + Y @ self.a_hat
               - p.d2_bound_nm * smooth_sign(w_err, dl))
        self.a_hat_dot = projection(self.a_hat, -p.gamma2 * (Y.T @ w_err), p.inertia_min_kgm2,
                                    p.inertia_max_kgm2)
        f, limits = self._limits(f, self.a_hat, self.a_hat_dot, p.inertia_min_kgm2,
                                 p.inertia_max_kgm2)
        return ControlOutput(f, tau, limits, {
            'e_p': e_p, 'e_v': state.v - ref.v, 'q_err': qt, 'inv_mass_est': self.beta,
            'inertia_est': self.a_hat.copy(), 'theta_err': self._euler_error(R, Rd.v),
            'omega_err': w_err,
            'mu': mu.v, 'mu_dot': mu.d1})


class SaturatedAdaptiveController(_AdaptiveBase):
    """
    Thesis Theorem 3.2 controller; see the module docstring.

    :param params: :class:`SaturatedParams`.
    """

    name = 'saturated_robust_adaptive'

    def __init__(self, params=None):
        super().__init__(params or SaturatedParams())

    def reset(self):
        """Return every adaptive and auxiliary state to its initial value."""
        super().reset()
        p = self.params
        J = np.clip(np.asarray(p.inertia_kgm2, dtype=float), p.inertia_min_kgm2,
                    p.inertia_max_kgm2)
        self.theta_lo, self.theta_hi = 1.0 / p.inertia_max_kgm2, 1.0 / p.inertia_min_kgm2
        self.theta_hat = 1.0 / J
        self.pi_hat = np.array([(J[1] - J[2]) / J[0], (J[2] - J[0]) / J[1],
                                (J[0] - J[1]) / J[2]])
        self.theta_dot = np.zeros(3)
        self.pi_dot = np.zeros(3)
        self.q_a = np.array([1.0, 0.0, 0.0, 0.0])
        self.w_a = np.zeros(3)
        self.nu_a = np.zeros(3)
        self.w_a_dot = np.zeros(3)

    def _integrate(self, dt):
        """
        Advance the estimates and the auxiliary system by the rates of the last command.

        :param dt: time since the last command (s; nothing moves when it is not positive).
        """
        if dt > 0.0:
            self.beta = float(project_step(self.beta, self.beta_dot, dt, self.beta_lo,
                                           self.beta_hi))
            self.theta_hat = project_step(self.theta_hat, self.theta_dot, dt, self.theta_lo,
                                          self.theta_hi)
            self.pi_hat = self.pi_hat + dt * self.pi_dot
            self.q_a = quat_exp_step(self.q_a, self.nu_a, dt)
            self.w_a = self.w_a + dt * self.w_a_dot

    def compute(self, t, state, ref):
        """
        Return the Theorem 3.2 command.

        :param t: time in s.
        :param state: QuadState.
        :param ref: RefSample.
        :returns: ControlOutput; ``info`` holds ``e_p``, ``q_err``, ``inv_mass_est``,
            ``inv_inertia_est``, ``pi_est``, ``q_aux``, ``tau_d``, ``theta_err``.
        """
        p = self.params
        self._integrate(self._step_time(t))
        R = quat_to_rot(state.q)
        w = state.w
        qa, wa = self.q_a, self.w_a
        Ra = quat_to_rot(qa)
        eps_a = qa[1:]
        Rta = Ra.T @ R
        nu = Rta @ wa - p.k5 * eps_a
        wa1 = -p.k4 * wa          # deficit left out (module docstring)
        eps_a1 = 0.5 * (quat_rate_matrix(qa) @ nu)[1:]
        Ra1 = Ra @ skew(nu)
        Rta1 = Ra1.T @ R + Ra.T @ R @ skew(w)
        nu1 = Rta1 @ wa + Rta @ wa1 - p.k5 * eps_a1
        Ra_j = ArrayJet(Ra, Ra1, Ra1 @ skew(nu) + Ra @ skew(nu1))
        alpha, G, f, f1, beta_j, delta, e_p = self._thrust_vector(t, state, ref, R)
        Rd, wd, wd1, qd = self._desired(Ra_j.T @ alpha, ref)
        qta = quat_mul(quat_conj(qa), state.q)
        qt = quat_mul(quat_conj(qd), qta)
        Rad = Ra_j @ Rd
        Rt = Rad.v.T @ R
        qt_dot = 0.5 * quat_rate_matrix(qt) @ (w - wa - Rt.T @ wd + p.k5 * (Rta.T @ eps_a))
        Rt_dot = Rad.d1.T @ R + Rad.v.T @ R @ skew(w)
        aux = p.k5 * (ArrayJet(Rta, Rta1).T @ ArrayJet(eps_a, eps_a1))
        mu = self._mu(qt, qt_dot, Rt, Rt_dot, wd, wd1, beta_j, f, f1, Rad, G, aux)
        w_err = w - mu.v - wa
        B = np.array([w[1] * w[2], w[0] * w[2], w[0] * w[1]])
        dl = float(delta.v)
        tau_d = (-p.k4 * (w - mu.v) - qt[1:] - self.pi_hat * B + mu.d1
                 - p.d2_bound_nm / p.inertia_min_kgm2 * smooth_sign(w_err, dl)) / self.theta_hat
        tau = saturation(tau_d, p.torque_max_nm, p.sigma3_slope)
        self.theta_dot = projection(self.theta_hat, p.gamma2 * tau * w_err, self.theta_lo,
                                    self.theta_hi)
        self.pi_dot = p.gamma3 * B * w_err
        self.w_a_dot = -p.k4 * wa + self.theta_hat * (tau - tau_d)
        self.nu_a = nu
        f, limits = self._limits(f, self.theta_hat, self.theta_dot, self.theta_lo,
                                 self.theta_hi, bool(np.any(np.abs(tau_d) > p.torque_max_nm)))
        err = self._euler_error(R, Ra @ Rd.v)
        return ControlOutput(f, tau, limits, {
            'e_p': e_p, 'e_v': state.v - ref.v, 'q_err': qt, 'inv_mass_est': self.beta,
            'inv_inertia_est': self.theta_hat.copy(), 'inertia_est': 1.0 / self.theta_hat,
            'pi_est': self.pi_hat.copy(), 'q_aux': qa.copy(), 'w_aux': wa.copy(),
            'tau_d': tau_d, 'q_err_thesis': quat_mul(quat_conj(qd), state.q),
            'theta_err': err, 'omega_err': w_err, 'mu': mu.v, 'mu_dot': mu.d1})
