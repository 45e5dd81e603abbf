# the C declarations of wire_kernel.py (Cython's pure-Python mode)
cpdef tuple rotation(double w, double x, double y, double z)
