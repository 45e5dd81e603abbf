# cython: infer_types=True
"""
The Chapter 2 control law of one state and reference: the kernel (no rclpy).

The single source of the law's arithmetic (:mod:`quad_control.lqr` states the law and builds
its constants), in Cython's pure-Python mode: built as a C extension by ``colcon build`` and
interpreted where it is not (:mod:`quad_core.kernels`). The desired attitude and its
derivatives go through the jets of :mod:`quad_core.jets` (a C type when built, ``jets.pxd``).
"""

import cython
from cython.cimports.libc.math import asin as c_asin, atan2 as c_atan2, cos as c_cos
from cython.cimports.libc.math import sin as c_sin, sqrt as c_sqrt, tan as c_tan

from quad_core.rotations import wrap_angle

if cython.compiled:         # the C type and functions of jets.pxd
    from cython.cimports.quad_core.jets import _jet, asin, atan2, cos, Jet, sin, sqrt, tan
else:                       # (interpreted: the jets' source too, quad_core.kernels)
    from quad_core.kernels import load
    _jets = load('quad_core.jets', 'python')
    _jet, asin, atan2, cos, Jet, sin, sqrt, tan = (
        _jets._jet, _jets.asin, _jets.atan2, _jets.cos, _jets.Jet, _jets.sin, _jets.sqrt,
        _jets.tan)

#: True when this module runs compiled (a C extension), False when interpreted
COMPILED = cython.compiled


def jet(v, d1, d2):
    """Return a jet of value ``v`` and derivatives ``d1``, ``d2``, of this kernel's jets."""
    return _jet(float(v), float(d1), float(d2))


def _desired_attitude_jets(a1, a2, a3, psi):
    """Return the jets (phi_d, theta_d, psi_d) of (2.19)-(2.20), correction 6."""
    cp, sp = cos(psi), sin(psi)
    theta = atan2(a1 * cp + a2 * sp, a3)
    phi = asin((a1 * sp - a2 * cp) / sqrt(a1 * a1 + a2 * a2 + a3 * a3))
    return phi, theta, psi


@cython.cfunc
def _gain(K: cython.p_double, o: cython.int, a0: cython.double, a1: cython.double,
          a2: cython.double, b0: cython.double, b1: cython.double,
          b2: cython.double) -> tuple[cython.double, cython.double, cython.double]:
    """Return ``-K[:, :3] a - K[:, 3:] b`` for the 3x6 gain stored row-major at ``K[o:]``."""
    i: cython.int = o
    c0: cython.double = (-(K[i] * a0 + K[i + 1] * a1 + K[i + 2] * a2)
                         - (K[i + 3] * b0 + K[i + 4] * b1 + K[i + 5] * b2))
    i = o + 6
    c1: cython.double = (-(K[i] * a0 + K[i + 1] * a1 + K[i + 2] * a2)
                         - (K[i + 3] * b0 + K[i + 4] * b1 + K[i + 5] * b2))
    i = o + 12
    c2: cython.double = (-(K[i] * a0 + K[i + 1] * a1 + K[i + 2] * a2)
                         - (K[i + 3] * b0 + K[i + 4] * b1 + K[i + 5] * b2))
    return c0, c1, c2


@cython.cfunc
def _norm3(x0: cython.double, x1: cython.double, x2: cython.double) -> cython.double:
    return c_sqrt(x0 * x0 + x1 * x1 + x2 * x2)


@cython.cfunc
def _limited_thrust(kk: cython.p_double, rr: cython.p_double, ep0: cython.double,
                    ep1: cython.double, ep2: cython.double, ev0: cython.double,
                    ev1: cython.double, ev2: cython.double) -> tuple[
                        cython.double, cython.double, cython.double, cython.int]:
    """
    Return the thrust vector alpha of the position loop (2.9)-(2.15), limited, and the flags.

    :returns: (alpha_x, alpha_y, alpha_z, limit flags).
    """
    m: cython.double = kk[36]
    nu_max: cython.double = kk[41]
    f_min: cython.double = kk[42]
    n0, n1, n2 = _gain(kk, 0, ep0, ep1, ep2, ev0, ev1, ev2)
    flags: cython.int = 0
    nn = _norm3(n0, n1, n2)
    if nu_max > 0.0 and nn > nu_max:
        c = nu_max / nn
        n0, n1, n2 = n0 * c, n1 * c, n2 * c
        flags |= 1
    ax, ay, az = m * (n0 + rr[6]), m * (n1 + rr[7]), m * (n2 + kk[40] + rr[8])
    if az < f_min:
        az = f_min
        flags |= 2
    h = c_sqrt(ax * ax + ay * ay)
    hmax = az * kk[43]
    if h > hmax:
        c = hmax / h
        ax, ay = ax * c, ay * c
        flags |= 4
    nn = _norm3(ax, ay, az)
    if nn > kk[44]:
        c = kk[44] / nn
        ax, ay, az = ax * c, ay * c, az * c
        flags |= 8
    return ax, ay, az, flags


@cython.cfunc
def _thrust_rates(kk: cython.p_double, rr: cython.p_double, rot: cython.p_double,
                  ev0: cython.double, ev1: cython.double, ev2: cython.double,
                  w0: cython.double, w1: cython.double, ax: cython.double, ay: cython.double,
                  az: cython.double, f: cython.double) -> tuple[
                      cython.double, cython.double, cython.double, cython.double,
                      cython.double, cython.double]:
    """
    Return alpha' and alpha'' of the unlimited position loop (jerk and snap of the command).

    :returns: (alpha'_x, alpha'_y, alpha'_z, alpha''_x, alpha''_y, alpha''_z).
    """
    m: cython.double = kk[36]
    fm = f / m
    e10, e11, e12 = fm * rot[2] - rr[6], fm * rot[5] - rr[7], fm * rot[8] - kk[40] - rr[8]
    d10, d11, d12 = _gain(kk, 0, ev0, ev1, ev2, e10, e11, e12)
    d10, d11, d12 = m * (d10 + rr[9]), m * (d11 + rr[10]), m * (d12 + rr[11])
    f1 = (ax * d10 + ay * d11 + az * d12) / f
    # jerk = (f' b3 + f R (w x e3)) / m, w x e3 = (w1, -w0, 0)
    e20 = (f1 * rot[2] + f * (rot[0] * w1 - rot[1] * w0)) / m - rr[9]
    e21 = (f1 * rot[5] + f * (rot[3] * w1 - rot[4] * w0)) / m - rr[10]
    e22 = (f1 * rot[8] + f * (rot[6] * w1 - rot[7] * w0)) / m - rr[11]
    d20, d21, d22 = _gain(kk, 0, e10, e11, e12, e20, e21, e22)
    return d10, d11, d12, m * (d20 + rr[12]), m * (d21 + rr[13]), m * (d22 + rr[14])


@cython.cfunc
def _attitude_loop(kk: cython.p_double, rot: cython.p_double, w0: cython.double,
                   w1: cython.double, w2: cython.double, dphi: Jet, dtheta: Jet,
                   dpsi: Jet) -> tuple[cython.double, cython.double, cython.double,
                                       cython.double, cython.double, cython.double]:
    """
    Return the torque of the attitude loop (2.21)-(2.26) and the Euler-angle error.

    :returns: (tau_x, tau_y, tau_z, and the error of phi, theta, psi).
    """
    jsf: Jet
    jcf: Jet
    jtt: Jet
    jct: Jet
    # measured attitude (quad_core.rotations.rot_to_euler) and Euler rates W(Theta) w
    theta = -c_asin(max(-1.0, min(1.0, rot[6])))
    phi = c_atan2(rot[7], rot[8])
    psi = c_atan2(rot[3], rot[0])
    sf, cf, st, ct, tt = (c_sin(phi), c_cos(phi), c_sin(theta), c_cos(theta),
                          c_tan(theta))
    phi1 = w0 + (sf * tt) * w1 + (cf * tt) * w2
    theta1 = cf * w1 - sf * w2
    psi1 = (sf / ct) * w1 + (cf / ct) * w2
    # W' (its first column is zero)
    jf, jt = _jet(phi, phi1, 0.0), _jet(theta, theta1, 0.0)
    jsf, jcf, jtt, jct = sin(jf), cos(jf), tan(jt), cos(jt)
    wd01, wd02 = (jsf * jtt).d1, (jcf * jtt).d1
    wd11, wd12 = jcf.d1, -jsf.d1
    wd21, wd22 = (jsf / jct).d1, (jcf / jct).d1
    # attitude loop (2.21)-(2.26), correction 5
    t0, t1, t2 = phi - dphi.v, theta - dtheta.v, float(wrap_angle(psi - dpsi.v))
    u0, u1, u2 = _gain(kk, 18, t0, t1, t2, phi1 - dphi.d1, theta1 - dtheta.d1,
                       psi1 - dpsi.d1)
    y0 = (u0 - (wd01 * w1 + wd02 * w2)) + dphi.d2
    y1 = (u1 - (wd11 * w1 + wd12 * w2)) + dtheta.d2
    y2 = (u2 - (wd21 * w1 + wd22 * w2)) + dpsi.d2
    x0 = y0 - st * y2
    x1 = cf * y1 + (sf * ct) * y2
    x2 = (cf * ct) * y2 - sf * y1
    j0, j1, j2 = kk[37], kk[38], kk[39]
    h0, h1, h2 = j0 * w0, j1 * w1, j2 * w2
    return (j0 * x0 + (w1 * h2 - w2 * h1), j1 * x1 + (w2 * h0 - w0 * h2),
            j2 * x2 + (w0 * h1 - w1 * h0), t0, t1, t2)


@cython.cfunc
def _rotation(qw: cython.double, qx: cython.double, qy: cython.double, qz: cython.double,
              rot: cython.p_double) -> cython.void:
    """Write the rotation matrix of a unit quaternion, row-major (``quat_to_rot``)."""
    rot[0] = 1.0 - 2.0 * (qy * qy + qz * qz)
    rot[1] = 2.0 * (qx * qy - qw * qz)
    rot[2] = 2.0 * (qx * qz + qw * qy)
    rot[3] = 2.0 * (qx * qy + qw * qz)
    rot[4] = 1.0 - 2.0 * (qx * qx + qz * qz)
    rot[5] = 2.0 * (qy * qz - qw * qx)
    rot[6] = 2.0 * (qx * qz - qw * qy)
    rot[7] = 2.0 * (qy * qz + qw * qx)
    rot[8] = 1.0 - 2.0 * (qx * qx + qy * qy)


def law(s, r, k):
    """
    Return the Chapter 2 command of one state and reference, in plain floats.

    ``W^-1`` in closed form:
    ``[[1, 0, -s_theta], [0, c_phi, s_phi c_theta], [0, -s_phi, c_phi c_theta]]``.

    :param s: state, 13 floats: p, v, q (w, x, y, z), body rates.
    :param r: reference, 18 floats: p, v, a, j, s, psi, psi', psi''.
    :param k: constants, 45 floats: K1 (3x6 row-major), K2 (3x6), mass, inertia (3), g,
        max |nu| (0: none), thrust min, tan(max tilt), thrust max.
    :returns: 23 numbers: f, tau (3), limit flags (bits of ``_LIMIT_BITS``), e_p (3),
        Theta error (3), Theta_d (3), alpha (3), alpha' (3), alpha'' (3).
    """
    if cython.compiled:
        rr = cython.declare(cython.double[18])
        kk = cython.declare(cython.double[45])
        rot = cython.declare(cython.double[9])
        ss = cython.declare(cython.double[13])
    else:
        rr, kk, rot, ss = [0.0] * 18, [0.0] * 45, [0.0] * 9, [0.0] * 13
    i: cython.int
    for i in range(13):
        ss[i] = s[i]
    for i in range(18):
        rr[i] = r[i]
    for i in range(45):
        kk[i] = k[i]
    w0, w1, w2 = ss[10], ss[11], ss[12]
    _rotation(ss[6], ss[7], ss[8], ss[9], rot)
    # position loop (2.9)-(2.15)
    ep0, ep1, ep2 = ss[0] - rr[0], ss[1] - rr[1], ss[2] - rr[2]
    ev0, ev1, ev2 = ss[3] - rr[3], ss[4] - rr[4], ss[5] - rr[5]
    ax, ay, az, flags = _limited_thrust(kk, rr, ep0, ep1, ep2, ev0, ev1, ev2)
    f = _norm3(ax, ay, az)
    if flags:
        d10 = d11 = d12 = d20 = d21 = d22 = 0.0
    else:
        d10, d11, d12, d20, d21, d22 = _thrust_rates(kk, rr, rot, ev0, ev1, ev2, w0, w1,
                                                     ax, ay, az, f)
    # desired attitude (2.19)-(2.20) with its derivatives
    dphi: Jet
    dtheta: Jet
    dpsi: Jet
    dphi, dtheta, dpsi = _desired_attitude_jets(
        _jet(ax, d10, d20), _jet(ay, d11, d21), _jet(az, d12, d22),
        _jet(rr[15], rr[16], rr[17]))
    tau0, tau1, tau2, t0, t1, t2 = _attitude_loop(kk, rot, w0, w1, w2, dphi, dtheta, dpsi)
    return (f, tau0, tau1, tau2, flags, ep0, ep1, ep2, t0, t1, t2,
            dphi.v, dtheta.v, dpsi.v, ax, ay, az, d10, d11, d12, d20, d21, d22)
