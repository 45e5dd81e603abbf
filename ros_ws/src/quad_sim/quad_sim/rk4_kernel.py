"""
The quadrotor model and its RK4 step: the kernel (no rclpy).

The single source of the model's arithmetic (:mod:`quad_sim.dynamics` states the model), in
Cython's pure-Python mode: built as a C extension by ``colcon build`` and interpreted where
it is not (:mod:`quad_core.kernels`). The state x is 13 floats: p (3), v (3), the unit
quaternion q (scalar first, 4), the body rate w (3)::

    p' = v
    v' = (f / m) R(q) e3 - g e3 + d1
    q' = 1/2 q (x) (0, w)
    w' = J^-1 (tau + d2 - w x (J w))

One step of ``dt``: k1 = f(x), k2 = f(x + dt/2 k1), k3 = f(x + dt/2 k2), k4 = f(x + dt k3),
x <- x + dt/6 (k1 + 2 k2 + 2 k3 + k4), then the quaternion divided by its norm.
"""

import cython
from cython.cimports.libc.math import sqrt

#: True when this module runs compiled (a C extension), False when interpreted
COMPILED = cython.compiled
#: the state's length
N = 13


@cython.cfunc
@cython.boundscheck(False)
@cython.wraparound(False)
@cython.exceptval(check=False)
def _derivative(b: cython.p_double, xo: cython.Py_ssize_t, ko: cython.Py_ssize_t,
                f: cython.double, t0: cython.double, t1: cython.double, t2: cython.double,
                m: cython.double, j0: cython.double, j1: cython.double, j2: cython.double,
                e0: cython.double, e1: cython.double, e2: cython.double, e3: cython.double,
                e4: cython.double, e5: cython.double, g: cython.double) -> cython.void:
    # the model's derivative at b[xo:xo + 13], written to b[ko:ko + 13]
    qw: cython.double = b[xo + 6]
    qx: cython.double = b[xo + 7]
    qy: cython.double = b[xo + 8]
    qz: cython.double = b[xo + 9]
    w1: cython.double = b[xo + 10]
    w2: cython.double = b[xo + 11]
    w3: cython.double = b[xo + 12]
    a: cython.double = f / m
    b3x: cython.double = 2.0 * (qx * qz + qw * qy)
    b3y: cython.double = 2.0 * (qy * qz - qw * qx)
    b3z: cython.double = 1.0 - 2.0 * (qx * qx + qy * qy)
    h1: cython.double = j0 * w1
    h2: cython.double = j1 * w2
    h3: cython.double = j2 * w3
    b[ko] = b[xo + 3]
    b[ko + 1] = b[xo + 4]
    b[ko + 2] = b[xo + 5]
    b[ko + 3] = a * b3x + e0
    b[ko + 4] = a * b3y + e1
    b[ko + 5] = a * b3z - g + e2
    b[ko + 6] = 0.5 * (-qx * w1 - qy * w2 - qz * w3)
    b[ko + 7] = 0.5 * (qw * w1 + qy * w3 - qz * w2)
    b[ko + 8] = 0.5 * (qw * w2 - qx * w3 + qz * w1)
    b[ko + 9] = 0.5 * (qw * w3 + qx * w2 - qy * w1)
    b[ko + 10] = (t0 + e3 - (w2 * h3 - w3 * h2)) / j0
    b[ko + 11] = (t1 + e4 - (w3 * h1 - w1 * h3)) / j1
    b[ko + 12] = (t2 + e5 - (w1 * h2 - w2 * h1)) / j2


@cython.boundscheck(False)
@cython.wraparound(False)
def rk4(x, dt: cython.double, f: cython.double, t0: cython.double, t1: cython.double,
        t2: cython.double, m: cython.double, j0: cython.double, j1: cython.double,
        j2: cython.double, e0: cython.double, e1: cython.double, e2: cython.double,
        e3: cython.double, e4: cython.double, e5: cython.double, g: cython.double,
        steps: cython.int = 1):
    """
    Return the state after ``steps`` RK4 steps of ``dt`` with the inputs held.

    :param x: state, 13 floats.
    :param dt: step (s).
    :param f: thrust (N); ``t0``, ``t1``, ``t2``: torque (N m).
    :param m: mass (kg); ``j0``, ``j1``, ``j2``: the inertia's diagonal (kg m^2).
    :param e0: force disturbance per unit mass, x (m/s^2; ``e1``, ``e2``: y, z); ``e3``,
        ``e4``, ``e5``: torque disturbance (N m).
    :param g: gravity (m/s^2).
    :param steps: number of steps.
    :returns: list of 13 floats.
    :raises ValueError: when ``x`` does not hold 13 floats.
    """
    if len(x) != N:
        raise ValueError('x must have %d elements (got %d)' % (N, len(x)))
    # one buffer: x, y, k1, k2, k3, k4 at offsets 0, 13, 26, 39, 52, 65
    if cython.compiled:
        b = cython.declare(cython.double[78])
    else:                   # (interpreted: a list is faster than Cython's array shadow)
        b = [0.0] * 78
    i: cython.Py_ssize_t
    for i in range(N):
        b[i] = float(x[i])
    h: cython.double = 0.5 * dt
    c: cython.double = dt / 6.0
    n: cython.double
    s: cython.int
    for s in range(steps):
        _derivative(b, 0, 26, f, t0, t1, t2, m, j0, j1, j2, e0, e1, e2, e3, e4, e5, g)
        for i in range(N):
            b[13 + i] = b[i] + h * b[26 + i]
        _derivative(b, 13, 39, f, t0, t1, t2, m, j0, j1, j2, e0, e1, e2, e3, e4, e5, g)
        for i in range(N):
            b[13 + i] = b[i] + h * b[39 + i]
        _derivative(b, 13, 52, f, t0, t1, t2, m, j0, j1, j2, e0, e1, e2, e3, e4, e5, g)
        for i in range(N):
            b[13 + i] = b[i] + dt * b[52 + i]
        _derivative(b, 13, 65, f, t0, t1, t2, m, j0, j1, j2, e0, e1, e2, e3, e4, e5, g)
        for i in range(N):
            b[i] = b[i] + c * (b[26 + i] + 2.0 * b[39 + i] + 2.0 * b[52 + i] + b[65 + i])
        n = sqrt(b[6] * b[6] + b[7] * b[7] + b[8] * b[8] + b[9] * b[9])
        for i in range(6, 10):
            b[i] = b[i] / n
    return [b[i] for i in range(N)]
