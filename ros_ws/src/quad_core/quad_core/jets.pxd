# the C declarations of jets.py (Cython's pure-Python mode): Jet a C type, the scalar
# functions callable from C (quad_control.lqr_kernel cimports them)
cdef class Jet:
    cdef public double v, d1, d2

cdef Jet _jet(double v, double d1, double d2)
cdef Jet _lift(object x)
cdef Jet _apply(Jet a, double f0, double f1, double f2)
cpdef Jet sin(Jet a)
cpdef Jet cos(Jet a)
cpdef Jet tan(Jet a)
cpdef Jet sqrt(Jet a)
cpdef Jet asin(Jet a)
cpdef Jet atan2(object y, object x)
