# cython: infer_types=True
"""
A unit quaternion's rotation matrix and the odometry's wire conversion: the kernel (no rclpy).

The single source of :func:`quad_core.rotations.quat_to_rot`'s entries, of the body velocity
that :func:`quad_core.msgs.odometry_values` writes of a state, and of the attitude and world
velocity that :func:`quad_core.msgs.wire_to_state` makes of a message's orientation and body
velocity, in Cython's pure-Python mode (:mod:`quad_core.kernels`). Compiled, on C doubles,
the dot product and the matrix-vector products by the same BLAS functions numpy calls
(:mod:`quad_core.blas`, when it found them): the same numbers to the bit as the interpreted
form, numpy's (tested on random inputs).
"""

import math

import cython
import numpy as np

if cython.compiled:         # (numpy's BLAS, quad_core/blas.pxd)
    from cython.cimports.libc.math import sqrt as c_sqrt
    from cython.cimports.quad_core import blas

#: True when this module runs compiled (a C extension), False when interpreted
COMPILED = cython.compiled


@cython.ccall
def rotation(w: cython.double, x: cython.double, y: cython.double,
             z: cython.double) -> tuple:
    """
    Return the 9 entries, row by row, of the rotation matrix of unit quaternion (w, x, y, z).

    Equal to the thesis's ``I + 2 eta S(eps) + 2 S(eps)^2``.
    """
    return (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y),
            2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x),
            2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y))


def attitude_and_velocity(qx: cython.double, qy: cython.double, qz: cython.double,
                          qw: cython.double, vx: cython.double, vy: cython.double,
                          vz: cython.double):
    """
    Return the renormalised quaternion and the world velocity of a message's values.

    :param qx: orientation x (and ``qy``, ``qz``, ``qw``: as the message orders them).
    :param vx: body linear velocity x (and ``vy``, ``vz``).
    :returns: tuple of 7 floats: ``w, x, y, z`` of the unit quaternion, the velocity
        ``R(q) v`` in the world.
    """
    if cython.compiled and blas.ready:
        q = cython.declare(cython.double[4])
        r = cython.declare(cython.double[9])
        v = cython.declare(cython.double[3])
        o = cython.declare(cython.double[3])
        q[0], q[1], q[2], q[3] = qw, qx, qy, qz
        n: cython.double = c_sqrt(blas.dot(4, q, q))
        q[0], q[1], q[2], q[3] = q[0] / n, q[1] / n, q[2] / n, q[3] / n
        e = rotation(q[0], q[1], q[2], q[3])
        i: cython.int
        for i in range(9):
            r[i] = e[i]
        v[0], v[1], v[2] = vx, vy, vz
        blas.gemv(3, 3, r, v, o)
        return (q[0], q[1], q[2], q[3], o[0], o[1], o[2])
    qa = np.array([qw, qx, qy, qz], dtype=float)
    qa /= math.sqrt(qa.dot(qa))         # (what np.linalg.norm computes, without its checks)
    w, x, y, z = qa.tolist()
    R = np.array(rotation(w, x, y, z)).reshape(3, 3)
    return (w, x, y, z) + tuple((R @ np.array([vx, vy, vz])).tolist())


def body_velocity(w: cython.double, x: cython.double, y: cython.double, z: cython.double,
                  vx: cython.double, vy: cython.double, vz: cython.double):
    """
    Return the world velocity ``(vx, vy, vz)`` in the body frame of unit quaternion (w, x, y, z).

    :returns: tuple of 3 floats, ``R(q)^T v``.
    """
    e = rotation(w, x, y, z)
    if cython.compiled and blas.ready:
        r = cython.declare(cython.double[9])
        v = cython.declare(cython.double[3])
        o = cython.declare(cython.double[3])
        i: cython.int
        for i in range(9):
            r[i] = e[i]
        v[0], v[1], v[2] = vx, vy, vz
        blas.gemv_t(3, 3, r, v, o)
        return (o[0], o[1], o[2])
    return tuple((np.array(e).reshape(3, 3).T @ np.array([vx, vy, vz])).tolist())
