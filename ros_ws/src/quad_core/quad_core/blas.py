# cython: infer_types=True
"""
numpy's own BLAS, called from C: the message paths' small products, to numpy's bit (no rclpy).

numpy computes ``a.dot(b)`` and ``A @ x`` with the BLAS it was built with (the wheel's
OpenBLAS, ILP64), whose kernels (their order of sums, their fused multiply-adds) the machine
decides; the same products written out in C would differ in the last bit. A compiled kernel
(:mod:`quad_core.kernels`) that must give numpy's numbers calls the same functions of the same
library instead, through the pointers this module finds once (:data:`READY`); where it finds
none, or they do not reproduce numpy on random inputs at import, or it runs interpreted, the
kernels take numpy's own route (:func:`dot`, :func:`gemv`, :func:`gemm` here on arrays).
"""

import ctypes
import os

import cython
import numpy as np

#: True when this module runs compiled (a C extension), False when interpreted
COMPILED = cython.compiled

#: the ILP64 CBLAS names of numpy's wheels, without their common prefix and suffix
_NAMES = ('ddot', 'dgemv', 'dgemm')
#: prefixes and suffix of those names (numpy >= 2: scipy-openblas)
_PREFIXES = ('scipy_cblas_', 'cblas_')
_SUFFIX = '64_'
_ROW_MAJOR, _NO_TRANS, _TRANS = 101, 111, 112


def _libraries():
    """Return the paths of the shared libraries of this process whose name says BLAS."""
    seen = []
    try:
        with open('/proc/self/maps') as f:
            for ln in f:
                path = ln.split(None, 5)[5].strip() if len(ln.split(None, 5)) == 6 else ''
                if 'blas' in os.path.basename(path).lower() and '.so' in path \
                        and path not in seen:
                    seen.append(path)
    except OSError:
        pass
    return seen


def addresses():
    """
    Return the addresses of numpy's ``ddot``, ``dgemv``, ``dgemm`` (ILP64 CBLAS), or None.

    :returns: tuple of 3 ints, or None when no library loaded with numpy has all three.
    """
    for path in _libraries():
        try:
            lib = ctypes.CDLL(path, mode=getattr(os, 'RTLD_NOLOAD', 0) | ctypes.RTLD_GLOBAL)
        except OSError:
            continue
        for prefix in _PREFIXES:
            try:
                return tuple(ctypes.cast(getattr(lib, prefix + n + _SUFFIX), ctypes.c_void_p)
                             .value for n in _NAMES)
            except AttributeError:
                continue
    return None


@cython.cfunc
@cython.exceptval(check=False)
def dot(n: cython.int, x: cython.p_double, y: cython.p_double) -> cython.double:
    """Return ``x . y`` of ``n`` doubles (numpy's ``ndarray.dot`` of 1-D arrays)."""
    return _ddot(n, x, 1, y, 1)


@cython.cfunc
@cython.exceptval(check=False)
def gemv(m: cython.int, n: cython.int, a: cython.p_double, x: cython.p_double,
         y: cython.p_double) -> cython.void:
    """Set ``y = A x`` for the ``m`` x ``n`` row-major ``A`` (numpy's ``A @ x``)."""
    _dgemv(_ROW_MAJOR, _NO_TRANS, m, n, 1.0, a, n, x, 1, 0.0, y, 1)


@cython.cfunc
@cython.exceptval(check=False)
def gemv_t(m: cython.int, n: cython.int, a: cython.p_double, x: cython.p_double,
           y: cython.p_double) -> cython.void:
    """Set ``y = A^T x`` for the ``m`` x ``n`` row-major ``A`` (numpy's ``A.T @ x``)."""
    _dgemv(_ROW_MAJOR, _TRANS, m, n, 1.0, a, n, x, 1, 0.0, y, 1)


@cython.cfunc
@cython.exceptval(check=False)
def gemm(m: cython.int, n: cython.int, k: cython.int, a: cython.p_double, b: cython.p_double,
         c: cython.p_double) -> cython.void:
    """Set ``C = A B`` (row-major, ``A`` m x k, ``B`` k x n; numpy's ``A @ B``)."""
    _dgemm(_ROW_MAJOR, _NO_TRANS, _NO_TRANS, m, n, k, 1.0, a, k, b, n, 0.0, c, n)


def agrees(seed=0, trials=200):
    """
    Return whether the pointers give numpy's products on random inputs, bit for bit.

    The sizes of the message paths: a dot of 4, ``A x`` of 3 x 3 and 2 x 2, ``A^T x`` of
    3 x 3, ``A B`` of 4 x 4 by 4 x 3. Interpreted, or without the pointers: False.
    """
    if not ready:
        return False
    rng = np.random.default_rng(seed)
    for _ in range(trials):
        x = np.ascontiguousarray(rng.standard_normal(4))
        y = np.ascontiguousarray(rng.standard_normal(4))
        if _call_dot(x, y) != x.dot(y):
            return False
        for n in (3, 2):
            a = np.ascontiguousarray(rng.standard_normal((n, n)))
            v = np.ascontiguousarray(rng.standard_normal(n))
            if not np.array_equal(_call_gemv(a, v), a @ v) or \
                    not np.array_equal(_call_gemv(a, v, True), a.T @ v):
                return False
        a = np.ascontiguousarray(rng.standard_normal((4, 4)))
        b = np.ascontiguousarray(rng.standard_normal((4, 3)))
        if not np.array_equal(_call_gemm(a, b), a @ b):
            return False
    return True


def _call_dot(x, y):
    """Return :func:`dot` of two 1-D arrays (for :func:`agrees`)."""
    xv: cython.double[::1] = x
    yv: cython.double[::1] = y
    return dot(xv.shape[0], cython.address(xv[0]), cython.address(yv[0]))


def _call_gemv(a, x, transposed=False):
    """Return :func:`gemv` (or :func:`gemv_t`) of a 2-D and a 1-D array (for :func:`agrees`)."""
    out = np.empty(a.shape[1] if transposed else a.shape[0])
    av: cython.double[:, ::1] = a
    xv: cython.double[::1] = x
    ov: cython.double[::1] = out
    (gemv_t if transposed else gemv)(av.shape[0], av.shape[1], cython.address(av[0, 0]),
                                     cython.address(xv[0]), cython.address(ov[0]))
    return out


def _call_gemm(a, b):
    """Return :func:`gemm` of two 2-D arrays (for :func:`agrees`)."""
    out = np.empty((a.shape[0], b.shape[1]))
    av: cython.double[:, ::1] = a
    bv: cython.double[:, ::1] = b
    ov: cython.double[:, ::1] = out
    gemm(av.shape[0], bv.shape[1], av.shape[1], cython.address(av[0, 0]),
         cython.address(bv[0, 0]), cython.address(ov[0, 0]))
    return out


ready = False
if cython.compiled:
    _found = addresses()
    if _found is not None:
        _ddot = cython.cast(ddot_t, cython.cast(cython.size_t, _found[0]))     # noqa: F821
        _dgemv = cython.cast(dgemv_t, cython.cast(cython.size_t, _found[1]))   # noqa: F821
        _dgemm = cython.cast(dgemm_t, cython.cast(cython.size_t, _found[2]))   # noqa: F821
        ready = True
        ready = agrees()

#: True when the compiled kernels call numpy's BLAS through the pointers (else numpy's route)
READY = bool(ready)
