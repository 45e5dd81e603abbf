# the C declarations of kalman_kernel.py (Cython's pure-Python mode): the filter's numbers in
# C arrays, its products by numpy's own BLAS (quad_core.blas)
cdef class Filter:
    cdef double F[16]
    cdef double K[4]
    cdef double Fy[4]
    cdef double Ky[2]
    cdef double x[12]
    cdef double y[2]
    cdef bint c
    cdef object nF, nK, nFy, nKy, nx, ny
