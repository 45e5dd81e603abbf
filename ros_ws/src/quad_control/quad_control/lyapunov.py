"""
The Lyapunov functions of Theorems 3.1 and 3.2 evaluated along a flight (no ROS imports).

Thesis (3.18)-(3.19) and the definitions after them: with ``Lambda1 = k1 e_p + k2 e_v``,
``Lambda2 = k2 e_v`` and ``beta~ = 1/m - beta``::

    V1 = int_0^Lambda1 sigma1 + int_0^Lambda2 sigma2 + k1/2 |e_v|^2 + beta~^2 / (2 gamma1)
    V3 = V1 + 2 (1 - eta~) + 1/2 w~^T J w~ + |a - a^|^2 / (2 gamma2)                 (Thm 3.1)
    V5 = V1 + 2 (1 - eta~) + 1/2 |w~|^2 + |theta - theta^|^2 / (2 gamma2)
         + |Pi - Pi^|^2 / (2 gamma3)                                                 (Thm 3.2)

with sigma_i = M_i tanh, so ``int_0^L sigma_i = M_i log cosh(L)`` per component; ``a`` is the
true inertia diagonal, ``theta = 1/a``, ``Pi = [(J2 - J3)/J1, (J3 - J1)/J2, (J1 - J2)/J3]``;
``eta~`` the scalar part of the error quaternion the law uses and ``w~`` its body-rate error
(``info['omega_err']``). The theorems give V' <= 0 up to the terms the smooth sign h(G, delta)
leaves, so with the floor on delta(t) V settles in an ultimate bound instead of reaching 0.
"""

import numpy as np


def log_cosh(x):
    """
    Return ``log(cosh(x))`` without overflow.

    :param x: array.
    :returns: array.
    """
    a = np.abs(np.asarray(x, dtype=float))
    return a + np.log1p(np.exp(-2.0 * a)) - np.log(2.0)


def v1(e_p, e_v, beta, inv_mass, k1, k2, m1, m2, gamma1):
    """
    Return V1 of the position loop.

    :param e_p: position error (3,).
    :param e_v: velocity error (3,).
    :param beta: estimate of 1/m.
    :param inv_mass: true 1/m.
    :param k1: gain k1.
    :param k2: gain k2.
    :param m1: bound M1 of sigma1.
    :param m2: bound M2 of sigma2.
    :param gamma1: adaptation gain of 1/m.
    :returns: float.
    """
    lam1 = k1 * np.asarray(e_p) + k2 * np.asarray(e_v)
    lam2 = k2 * np.asarray(e_v)
    return float(m1 * log_cosh(lam1).sum() + m2 * log_cosh(lam2).sum()
                 + 0.5 * k1 * float(np.dot(e_v, e_v))
                 + (inv_mass - beta) ** 2 / (2.0 * gamma1))


def _position_attitude(e_p, e_v, info, p, mass):
    """Return V1 + 2 (1 - eta~), the part V3 and V5 share (V2 and V4 of the thesis)."""
    return (v1(e_p, e_v, info['inv_mass_est'], 1.0 / mass, p.k1, p.k2, p.m1, p.m2, p.gamma1)
            + 2.0 * (1.0 - float(info['q_err'][0])))


def v3(e_p, e_v, info, params, mass, inertia, parts=False):
    """
    Return V3 (Theorem 3.1) at one step.

    :param e_p: position error.
    :param e_v: velocity error.
    :param info: the step's ``ControlOutput.info`` of the robust adaptive core.
    :param params: its :class:`~quad_control.adaptive.AdaptiveParams`.
    :param mass: true mass (kg).
    :param inertia: true inertia diagonal (3,).
    :param parts: return (tracking part, inertia-estimate part) instead of their sum.
    :returns: float, or a pair.
    """
    p = params
    J = np.asarray(inertia, dtype=float)
    w = np.asarray(info['omega_err'])
    da = J - np.asarray(info['inertia_est'])
    track = _position_attitude(e_p, e_v, info, p, mass) + 0.5 * float(w @ (J * w))
    est = float(da @ da) / (2.0 * p.gamma2)
    return (track, est) if parts else track + est


def v5(e_p, e_v, info, params, mass, inertia, parts=False):
    """
    Return V5 (Theorem 3.2) at one step.

    :param e_p: position error.
    :param e_v: velocity error.
    :param info: the step's ``ControlOutput.info`` of the saturated core.
    :param params: its :class:`~quad_control.adaptive.SaturatedParams`.
    :param mass: true mass (kg).
    :param inertia: true inertia diagonal (3,).
    :param parts: return (tracking part, inertia-estimate part) instead of their sum.
    :returns: float, or a pair.
    """
    p = params
    J = np.asarray(inertia, dtype=float)
    pi = np.array([(J[1] - J[2]) / J[0], (J[2] - J[0]) / J[1], (J[0] - J[1]) / J[2]])
    w = np.asarray(info['omega_err'])
    dth = 1.0 / J - np.asarray(info['inv_inertia_est'])
    dpi = pi - np.asarray(info['pi_est'])
    track = _position_attitude(e_p, e_v, info, p, mass) + 0.5 * float(w @ w)
    est = float(dth @ dth) / (2.0 * p.gamma2) + float(dpi @ dpi) / (2.0 * p.gamma3)
    return (track, est) if parts else track + est
