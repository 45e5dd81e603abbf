"""
Rotation conventions used everywhere in the workspace (no ROS imports).

Conventions (docs/theory.md, corrections 1-3):

* World frame ENU (REP 103), body frame FLU, ``R`` maps body vectors to world vectors.
* Euler angles ``Theta = (phi, theta, psi)`` are roll, pitch, yaw with
  ``R = Rz(psi) @ Ry(theta) @ Rx(phi)`` (intrinsic Z-Y-X).
* Quaternions are scalar first, ``q = (w, x, y, z)`` (the thesis's ``(eta, eps)``); ROS
  messages store them as ``x, y, z, w`` and :mod:`quad_core.msgs` converts.
* ``skew(a) @ b == cross(a, b)``.
"""

import math

import numpy as np

from quad_core import kernels

#: the rotation matrix's entries (compiled when built)
_wire = kernels.load('quad_core.wire_kernel')

E3 = np.array([0.0, 0.0, 1.0])


def skew(a):
    """
    Return the skew matrix S(a) with ``S(a) @ b == a x b``.

    :param a: 3-vector.
    :returns: 3x3 numpy array.
    """
    return np.array([[0.0, -a[2], a[1]],
                     [a[2], 0.0, -a[0]],
                     [-a[1], a[0], 0.0]])


def cross3(a, b):
    """
    Return the cross product ``a x b`` of two 3-vectors.

    The arithmetic of ``numpy.cross`` (``a1 b2 - a2 b1``, ...), without its axis handling,
    which dominates its cost for one pair of 3-vectors; the result is the same to the bit.

    :param a: 3-vector.
    :param b: 3-vector.
    :returns: numpy array (3,).
    """
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def euler_to_rot(phi, theta, psi):
    """
    Return ``Rz(psi) Ry(theta) Rx(phi)`` (body to world).

    :param phi: roll in rad.
    :param theta: pitch in rad.
    :param psi: yaw in rad.
    :returns: 3x3 rotation matrix.
    """
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return np.array([
        [ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
        [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
        [-st, sf * ct, cf * ct]])


def rot_to_euler(R):
    """
    Return (phi, theta, psi) of a rotation matrix, the inverse of :func:`euler_to_rot`.

    :param R: 3x3 rotation matrix.
    :returns: numpy array ``[phi, theta, psi]``, pitch in [-pi/2, pi/2].
    """
    theta = -math.asin(max(-1.0, min(1.0, R[2, 0])))
    phi = math.atan2(R[2, 1], R[2, 2])
    psi = math.atan2(R[1, 0], R[0, 0])
    return np.array([phi, theta, psi])


def quat_to_rot(q):
    """
    Return the rotation matrix of a unit quaternion ``(w, x, y, z)``.

    Equal to the thesis's ``I + 2 eta S(eps) + 2 S(eps)^2``.

    :param q: 4-vector, scalar first.
    :returns: 3x3 rotation matrix.
    """
    # (the entries as Python floats: quad_core.wire_kernel, compiled when built)
    w, x, y, z = q.tolist() if isinstance(q, np.ndarray) else q
    return np.array(_wire.rotation(w, x, y, z)).reshape(3, 3)


def rot_to_quat(R, prev=None):
    """
    Return the unit quaternion ``(w, x, y, z)`` of a rotation matrix.

    Shepperd's method (the standard conversion cited as (166)-(168) in the thesis). The sign is
    chosen with ``w >= 0``, or, when ``prev`` is given, to be closest to ``prev`` so that a
    sequence of conversions is continuous in time (docs/theory.md, correction 10).

    :param R: 3x3 rotation matrix.
    :param prev: optional previous quaternion to keep the sign continuous.
    :returns: numpy array of 4.
    """
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0.0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = np.array([0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s,
                      (R[1, 0] - R[0, 1]) / s])
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q = np.array([(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s,
                      (R[0, 2] + R[2, 0]) / s])
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q = np.array([(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s,
                      (R[1, 2] + R[2, 1]) / s])
    else:
        s = 2.0 * math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q = np.array([(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s,
                      (R[1, 2] + R[2, 1]) / s, 0.25 * s])
    q /= np.linalg.norm(q)
    ref = prev if prev is not None else np.array([1.0, 0.0, 0.0, 0.0])
    if float(np.dot(q, ref)) < 0.0:
        q = -q
    return q


def quat_mul(a, b):
    """
    Return the Hamilton product ``a (x) b`` of two scalar-first quaternions.

    :param a: 4-vector.
    :param b: 4-vector.
    :returns: numpy array of 4.
    """
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw])


def quat_conj(q):
    """
    Return the inverse of a unit quaternion.

    :param q: 4-vector, scalar first.
    :returns: numpy array of 4.
    """
    return np.array([q[0], -q[1], -q[2], -q[3]])


def yaw_quat(psi):
    """
    Return the quaternion of a pure yaw rotation.

    :param psi: yaw in rad.
    :returns: numpy array of 4, scalar first.
    """
    return np.array([math.cos(0.5 * psi), 0.0, 0.0, math.sin(0.5 * psi)])


def quat_yaw(q):
    """
    Return the yaw (Z-Y-X convention) of scalar-first quaternion(s).

    :param q: array (..., 4) as (w, x, y, z).
    :returns: yaw in rad, shape (...).
    """
    q = np.asarray(q, dtype=float)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def euler_rate_matrix(phi, theta):
    """
    Return W(Theta) with ``Theta_dot = W @ omega`` (docs/theory.md, correction 3).

    :param phi: roll in rad.
    :param theta: pitch in rad, away from +-pi/2.
    :returns: 3x3 numpy array.
    """
    sf, cf = math.sin(phi), math.cos(phi)
    ct, tt = math.cos(theta), math.tan(theta)
    return np.array([[1.0, sf * tt, cf * tt],
                     [0.0, cf, -sf],
                     [0.0, sf / ct, cf / ct]])


def wrap_angle(a):
    """
    Wrap an angle (or array of angles) to [-pi, pi).

    :param a: angle in rad.
    :returns: wrapped angle.
    """
    # (a float stays one: Python's float % rounds as numpy's, in a twentieth of the time)
    x = a if isinstance(a, float) else np.asarray(a)
    return (x + math.pi) % (2.0 * math.pi) - math.pi
