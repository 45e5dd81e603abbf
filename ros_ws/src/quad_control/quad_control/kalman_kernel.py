# cython: infer_types=True
"""
The reference-derivative Kalman filter's step: the kernel (no rclpy).

The single source of :class:`quad_control.feedforward.KalmanDerivatives`'s per-sample
arithmetic, in Cython's pure-Python mode (:mod:`quad_core.kernels`). Per velocity component
the prediction ``x <- F x`` (4 x 4 by 4 x 3), then ``x <- x + K (f - x_0)``; the yaw rate's
``y <- Fy y``, ``y <- y + Ky (fy - y_0)``. Compiled, on C doubles, the two products by the
same BLAS functions numpy calls (:mod:`quad_core.blas`, when it found them), the rest written
out in numpy's order (``-ffp-contract=off``): the same numbers to the bit as the interpreted
form, which is the numpy code (tested on random inputs).
"""

import cython
import numpy as np

if cython.compiled:         # (numpy's BLAS, quad_core/blas.pxd)
    from cython.cimports.quad_core import blas

#: True when this module runs compiled (a C extension), False when interpreted
COMPILED = cython.compiled


@cython.cclass
class Filter:
    """
    The filter's state and constants: ``F`` (4, 4), ``K`` (4,), ``Fy`` (2, 2), ``Ky`` (2,).

    :meth:`start` sets the state at a first sample, :meth:`step` takes the next one,
    :meth:`derived` returns the derivatives held.
    """

    def __init__(self, F, K, Fy, Ky):
        self.c = cython.compiled and blas.ready
        self.nF = np.array(F, dtype=float)
        self.nK = np.array(K, dtype=float)
        self.nFy = np.array(Fy, dtype=float)
        self.nKy = np.array(Ky, dtype=float)
        self.nx = np.zeros((4, 3))
        self.ny = np.zeros(2)
        if self.c:
            i: cython.int
            for i in range(16):
                self.F[i] = self.nF.flat[i]
            for i in range(4):
                self.K[i] = self.nK[i]
                self.Fy[i] = self.nFy.flat[i]
            for i in range(2):
                self.Ky[i] = self.nKy[i]

    def start(self, f0: cython.double, f1: cython.double, f2: cython.double,
              fy: cython.double):
        """Start at velocity ``(f0, f1, f2)`` and yaw rate ``fy``, every derivative 0."""
        if self.c:
            i: cython.int
            for i in range(12):
                self.x[i] = 0.0
            self.x[0], self.x[1], self.x[2] = f0, f1, f2
            self.y[0], self.y[1] = fy, 0.0
            return
        self.nx = np.zeros((4, 3))
        self.nx[0] = [f0, f1, f2]
        self.ny = np.array([fy, 0.0])

    def step(self, f0: cython.double, f1: cython.double, f2: cython.double,
             fy: cython.double):
        """Take the next sample: velocity ``(f0, f1, f2)``, yaw rate ``fy``."""
        if self.c:
            p = cython.declare(cython.double[12])
            q = cython.declare(cython.double[2])
            d = cython.declare(cython.double[3])
            i: cython.int
            j: cython.int
            blas.gemm(4, 3, 4, self.F, self.x, p)
            d[0], d[1], d[2] = f0 - p[0], f1 - p[1], f2 - p[2]
            for i in range(4):
                for j in range(3):
                    self.x[3 * i + j] = p[3 * i + j] + self.K[i] * d[j]
            blas.gemv(2, 2, self.Fy, self.y, q)
            e: cython.double = fy - q[0]
            self.y[0] = q[0] + self.Ky[0] * e
            self.y[1] = q[1] + self.Ky[1] * e
            return
        self.nx = self.nF @ self.nx
        self.nx += self.nK[:, None] * (np.array([f0, f1, f2]) - self.nx[0])  # (np.outer's)
        self.ny = self.nFy @ self.ny
        self.ny += self.nKy * (fy - self.ny[0])

    def derived(self):
        """Return the 10 floats held: acceleration, jerk, snap (3 each), yaw acceleration."""
        if self.c:
            x = self.x
            return [x[3], x[4], x[5], x[6], x[7], x[8], x[9], x[10], x[11], self.y[1]]
        return self.nx[1:4].ravel().tolist() + [float(self.ny[1])]
