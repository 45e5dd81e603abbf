# the C declarations of blas.py (Cython's pure-Python mode): numpy's own BLAS functions,
# called through pointers from the kernels that cimport these (quad_control.kalman_kernel,
# quad_core.wire_kernel)
from libc.stdint cimport int64_t

ctypedef double (*ddot_t)(int64_t, const double *, int64_t, const double *,
                          int64_t) noexcept nogil
ctypedef void (*dgemv_t)(int, int, int64_t, int64_t, double, const double *, int64_t,
                         const double *, int64_t, double, double *, int64_t) noexcept nogil
ctypedef void (*dgemm_t)(int, int, int, int64_t, int64_t, int64_t, double, const double *,
                         int64_t, const double *, int64_t, double, double *,
                         int64_t) noexcept nogil

cdef ddot_t _ddot
cdef dgemv_t _dgemv
cdef dgemm_t _dgemm
cdef public bint ready

cdef double dot(int n, double *x, double *y) noexcept
cdef void gemv(int m, int n, double *a, double *x, double *y) noexcept
cdef void gemv_t(int m, int n, double *a, double *x, double *y) noexcept
cdef void gemm(int m, int n, int k, double *a, double *b, double *c) noexcept
