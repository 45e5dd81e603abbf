"""
One exchange period of the thesis's estimators (4.7) and (4.10): the kernel (no rclpy).

The single source of these equations' arithmetic, in Cython's pure-Python mode: built as a C
extension by ``colcon build`` and interpreted where it is not (:mod:`quad_core.kernels`; the
caller is :meth:`quad_estimator.smc.LeaderEstimator.step`). Per Euler substep k of ``h``
(tau = k h): each neighbour's sample extrapolated by :func:`quad_estimator.smc.predict`
(p + tau v + (tau^2 / 2) a, v + tau a; the same for yaw), the weighted disagreements summed
in neighbour order, then the component-wise sign and a forward Euler step::

    p <- p + h (v - alpha1 sgn(sum_j a_ij (p - p_j)))
    v <- v - h beta1 sgn(sum_j a_ij (v - v_j))
    psi <- psi + h (psi' - alpha2 sgn(sum_j a_ij (psi - psi_j)))
    psi' <- psi' - h beta2 sgn(sum_j a_ij (psi' - psi'_j))
"""

from array import array

import cython

#: True when this module runs compiled (a C extension), False when interpreted
COMPILED = cython.compiled
#: floats per neighbour in ``step``'s ``nb``: w, p (3), v (3), a (3), psi, psi', psi''
STRIDE = 13


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
def _sgn(x: cython.double) -> cython.double:
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


@cython.boundscheck(False)
@cython.wraparound(False)
def step(nb, p0: cython.double, p1: cython.double, p2: cython.double, v0: cython.double,
         v1: cython.double, v2: cython.double, psi: cython.double, psi1: cython.double,
         h: cython.double, substeps: cython.int, a1: cython.double, b1h: cython.double,
         a2: cython.double, b2h: cython.double):
    """
    Advance (4.7) and (4.10) by ``substeps`` Euler steps of ``h``.

    :param nb: flat sequence of floats, :data:`STRIDE` per in-neighbour (weight a_ij, then
        its sample at the period's start).
    :param p0: own position estimate, x (and ``p1``, ``p2``: y, z).
    :param v0: own velocity estimate, x (and ``v1``, ``v2``).
    :param psi: own yaw estimate; ``psi1`` its rate.
    :param h: substep (s); ``substeps`` their number.
    :param a1: alpha1; ``b1h``: h beta1; ``a2``: alpha2; ``b2h``: h beta2.
    :returns: (p0, p1, p2, v0, v1, v2, psi, psi1) after the period.
    :raises ValueError: when ``nb`` does not hold :data:`STRIDE` floats per neighbour.
    """
    r: cython.double[:] = array('d', nb)
    count: cython.Py_ssize_t = len(r) // STRIDE
    if len(r) != STRIDE * count:
        raise ValueError('nb must hold %d floats per neighbour (got %d)' % (STRIDE, len(nb)))
    k: cython.int
    n: cython.Py_ssize_t
    o: cython.Py_ssize_t
    tau: cython.double
    c: cython.double
    w: cython.double
    s0: cython.double
    s1: cython.double
    s2: cython.double
    u0: cython.double
    u1: cython.double
    u2: cython.double
    sy: cython.double
    sr: cython.double
    for k in range(substeps):
        tau = k * h
        c = 0.5 * tau * tau
        s0 = s1 = s2 = u0 = u1 = u2 = sy = sr = 0.0
        for n in range(count):
            o = STRIDE * n
            w = r[o]
            s0 += w * (p0 - (r[o + 1] + tau * r[o + 4] + c * r[o + 7]))
            s1 += w * (p1 - (r[o + 2] + tau * r[o + 5] + c * r[o + 8]))
            s2 += w * (p2 - (r[o + 3] + tau * r[o + 6] + c * r[o + 9]))
            u0 += w * (v0 - (r[o + 4] + tau * r[o + 7]))
            u1 += w * (v1 - (r[o + 5] + tau * r[o + 8]))
            u2 += w * (v2 - (r[o + 6] + tau * r[o + 9]))
            sy += w * (psi - (r[o + 10] + tau * r[o + 11] + c * r[o + 12]))
            sr += w * (psi1 - (r[o + 11] + tau * r[o + 12]))
        p0 = p0 + h * (v0 - a1 * _sgn(s0))
        p1 = p1 + h * (v1 - a1 * _sgn(s1))
        p2 = p2 + h * (v2 - a1 * _sgn(s2))
        v0 = v0 - b1h * _sgn(u0)
        v1 = v1 - b1h * _sgn(u1)
        v2 = v2 - b1h * _sgn(u2)
        psi = psi + h * (psi1 - a2 * _sgn(sy))
        psi1 = psi1 - b2h * _sgn(sr)
    return (p0, p1, p2, v0, v1, v2, psi, psi1)
