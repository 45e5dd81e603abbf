"""
Second-order time jets: exact first and second time derivatives by the chain rule.

A :class:`Jet` carries ``(value, d/dt value, d2/dt2 value)`` of a scalar signal. Arithmetic and
the elementary functions propagate the derivatives exactly (truncated Taylor arithmetic), so a
formula written once, such as the desired roll and pitch (2.19)-(2.20) of the thesis, also
yields its analytic first and second time derivatives. :class:`ArrayJet` does the same for
numpy arrays (vectors and matrices). No ROS imports.
"""

import math

import cython
import numpy as np

#: True when this module runs compiled (a C extension), False when interpreted
COMPILED = cython.compiled


class Jet:
    """
    A scalar with its first and second time derivatives.

    Compiled, a C type (``jets.pxd``: its fields are C doubles); the arithmetic of the
    kernels that use it (:mod:`quad_control.lqr_kernel`) then runs without Python objects
    but the jets themselves.

    :param v: value.
    :param d1: first time derivative.
    :param d2: second time derivative.
    """

    def __init__(self, v, d1=0.0, d2=0.0):
        self.v = float(v)
        self.d1 = float(d1)
        self.d2 = float(d2)

    def __repr__(self):
        return 'Jet(%r, %r, %r)' % (self.v, self.d1, self.d2)

    @staticmethod
    def lift(x):
        """
        Return ``x`` as a Jet (a constant if it is a number).

        :param x: Jet or number.
        :returns: Jet.
        """
        return _lift(x)

    def __add__(self, o):
        b: Jet = _lift(o)
        return _jet(self.v + b.v, self.d1 + b.d1, self.d2 + b.d2)

    def __radd__(self, o):
        b: Jet = _lift(o)
        return _jet(self.v + b.v, self.d1 + b.d1, self.d2 + b.d2)

    def __neg__(self):
        return _jet(-self.v, -self.d1, -self.d2)

    def __sub__(self, o):
        b: Jet = _lift(o)
        return self + _jet(-b.v, -b.d1, -b.d2)

    def __rsub__(self, o):
        b: Jet = _lift(o)
        return b - self

    def __mul__(self, o):
        b: Jet = _lift(o)
        return _jet(self.v * b.v, self.d1 * b.v + self.v * b.d1,
                    self.d2 * b.v + 2.0 * self.d1 * b.d1 + self.v * b.d2)

    def __rmul__(self, o):
        b: Jet = _lift(o)
        return _jet(self.v * b.v, self.d1 * b.v + self.v * b.d1,
                    self.d2 * b.v + 2.0 * self.d1 * b.d1 + self.v * b.d2)

    def __truediv__(self, o):
        b: Jet = _lift(o)
        c0: cython.double = self.v / b.v
        c1: cython.double = (self.d1 - c0 * b.d1) / b.v
        c2: cython.double = (self.d2 - 2.0 * c1 * b.d1 - c0 * b.d2) / b.v
        return _jet(c0, c1, c2)

    def __rtruediv__(self, o):
        b: Jet = _lift(o)
        return b / self

    def apply(self, f0, f1, f2):
        """
        Return ``f(self)`` given ``f``, ``f'`` and ``f''`` evaluated at the value.

        :param f0: f(v).
        :param f1: f'(v).
        :param f2: f''(v).
        :returns: Jet.
        """
        return _apply(self, f0, f1, f2)


@cython.cfunc
def _jet(v: cython.double, d1: cython.double, d2: cython.double) -> Jet:
    # a Jet from three floats (compiled: without the constructor's argument parsing)
    j: Jet = Jet.__new__(Jet)
    j.v = v
    j.d1 = d1
    j.d2 = d2
    return j


@cython.cfunc
def _lift(x) -> Jet:
    return x if isinstance(x, Jet) else _jet(float(x), 0.0, 0.0)


@cython.cfunc
def _apply(a: Jet, f0: cython.double, f1: cython.double, f2: cython.double) -> Jet:
    return _jet(f0, f1 * a.d1, f2 * a.d1 * a.d1 + f1 * a.d2)


def sin(a):
    """
    Sine of a Jet.

    :param a: Jet.
    :returns: Jet.
    """
    s, c = math.sin(a.v), math.cos(a.v)
    return _apply(a, s, c, -s)


def cos(a):
    """
    Cosine of a Jet.

    :param a: Jet.
    :returns: Jet.
    """
    s, c = math.sin(a.v), math.cos(a.v)
    return _apply(a, c, -s, -c)


def tan(a):
    """
    Tangent of a Jet.

    :param a: Jet.
    :returns: Jet.
    """
    t = math.tan(a.v)
    sec2 = 1.0 + t * t
    return _apply(a, t, sec2, 2.0 * t * sec2)


def sqrt(a):
    """
    Square root of a positive Jet.

    :param a: Jet.
    :returns: Jet.
    """
    r = math.sqrt(a.v)
    return _apply(a, r, 0.5 / r, -0.25 / (r * a.v))


def asin(a):
    """
    Arc sine of a Jet with ``|value| < 1``.

    :param a: Jet.
    :returns: Jet.
    """
    x = max(-1.0, min(1.0, a.v))
    k = max(1.0 - x * x, 1e-12)
    return _apply(a, math.asin(x), 1.0 / math.sqrt(k), x / (k * math.sqrt(k)))


def atan2(y, x):
    """
    Four-quadrant arc tangent of two Jets.

    :param y: Jet.
    :param x: Jet.
    :returns: Jet.
    """
    b: Jet = _lift(y)
    a: Jet = _lift(x)
    den: cython.double = a.v * a.v + b.v * b.v
    num: cython.double = a.v * b.d1 - b.v * a.d1
    dnum: cython.double = a.v * b.d2 - b.v * a.d2
    dden: cython.double = 2.0 * (a.v * a.d1 + b.v * b.d1)
    return _jet(math.atan2(b.v, a.v), num / den, (dnum * den - num * dden) / (den * den))


class ArrayJet:
    """
    An array signal with its first and second time derivatives (element-wise jets).

    Arithmetic broadcasts like numpy and follows the product and quotient rules; ``@`` is the
    matrix product with ``(AB)' = A'B + AB'`` and ``(AB)'' = A''B + 2A'B' + AB''``. Used by the
    Chapter 3 controllers to carry the thrust vector through the desired rotation.

    :param v: value (array or number).
    :param d1: first time derivative (default zeros).
    :param d2: second time derivative (default zeros).
    """

    __slots__ = ('v', 'd1', 'd2')
    __array_ufunc__ = None   # numpy defers to the reflected operators below

    def __init__(self, v, d1=None, d2=None):
        self.v = np.asarray(v, dtype=float)
        # (np.zeros of the shape: the same zeros as np.zeros_like, a tenth of its cost)
        self.d1 = np.zeros(self.v.shape) if d1 is None else np.asarray(d1, dtype=float)
        self.d2 = np.zeros(self.v.shape) if d2 is None else np.asarray(d2, dtype=float)

    def __repr__(self):
        return 'ArrayJet(%r, %r, %r)' % (self.v, self.d1, self.d2)

    @staticmethod
    def lift(x):
        """
        Return ``x`` as an ArrayJet (a constant unless it is one).

        :param x: ArrayJet, array or number.
        :returns: ArrayJet.
        """
        return x if isinstance(x, ArrayJet) else ArrayJet(x)

    def __getitem__(self, i):
        return ArrayJet(self.v[i], self.d1[i], self.d2[i])

    @property
    def T(self):
        """Return the transpose."""
        return ArrayJet(self.v.T, self.d1.T, self.d2.T)

    def __add__(self, o):
        o = ArrayJet.lift(o)
        return ArrayJet(self.v + o.v, self.d1 + o.d1, self.d2 + o.d2)

    __radd__ = __add__

    def __neg__(self):
        return ArrayJet(-self.v, -self.d1, -self.d2)

    def __sub__(self, o):
        return self + (-ArrayJet.lift(o))

    def __rsub__(self, o):
        return ArrayJet.lift(o) - self

    def __mul__(self, o):
        o = ArrayJet.lift(o)
        return ArrayJet(self.v * o.v, self.d1 * o.v + self.v * o.d1,
                        self.d2 * o.v + 2.0 * self.d1 * o.d1 + self.v * o.d2)

    __rmul__ = __mul__

    def __truediv__(self, o):
        o = ArrayJet.lift(o)
        c0 = self.v / o.v
        c1 = (self.d1 - c0 * o.d1) / o.v
        c2 = (self.d2 - 2.0 * c1 * o.d1 - c0 * o.d2) / o.v
        return ArrayJet(c0, c1, c2)

    def __rtruediv__(self, o):
        return ArrayJet.lift(o) / self

    def __matmul__(self, o):
        o = ArrayJet.lift(o)
        return ArrayJet(self.v @ o.v, self.d1 @ o.v + self.v @ o.d1,
                        self.d2 @ o.v + 2.0 * (self.d1 @ o.d1) + self.v @ o.d2)

    def __rmatmul__(self, o):
        return ArrayJet.lift(o) @ self

    def apply(self, f0, f1, f2):
        """
        Return ``f(self)`` element-wise given ``f``, ``f'`` and ``f''`` at the value.

        :param f0: f(v).
        :param f1: f'(v).
        :param f2: f''(v).
        :returns: ArrayJet.
        """
        return ArrayJet(f0, f1 * self.d1, f2 * self.d1 * self.d1 + f1 * self.d2)

    def sum(self):
        """
        Return the sum of the elements.

        :returns: ArrayJet of shape ().
        """
        return ArrayJet(self.v.sum(), self.d1.sum(), self.d2.sum())


def tanh_array(a):
    """
    Element-wise hyperbolic tangent of an ArrayJet.

    :param a: ArrayJet.
    :returns: ArrayJet.
    """
    t = np.tanh(a.v)
    s = 1.0 - t * t
    return a.apply(t, s, -2.0 * t * s)


def asqrt(a):
    """
    Element-wise square root of a positive ArrayJet.

    :param a: ArrayJet.
    :returns: ArrayJet.
    """
    r = np.sqrt(a.v)
    return a.apply(r, 0.5 / r, -0.25 / (r * a.v))


def adot(a, b):
    """
    Dot product of two 3-vector ArrayJets.

    :param a: ArrayJet.
    :param b: ArrayJet.
    :returns: ArrayJet of shape ().
    """
    return (ArrayJet.lift(a) * b).sum()


def anorm(a):
    """
    Euclidean norm of a vector ArrayJet (nonzero).

    :param a: ArrayJet.
    :returns: ArrayJet of shape ().
    """
    return asqrt(adot(a, a))


def across(a, b):
    """
    Cross product of two 3-vector ArrayJets.

    :param a: ArrayJet.
    :param b: ArrayJet.
    :returns: ArrayJet.
    """
    a, b = ArrayJet.lift(a), ArrayJet.lift(b)
    return ArrayJet(_cross3(a.v, b.v), _cross3(a.d1, b.v) + _cross3(a.v, b.d1),
                    _cross3(a.d2, b.v) + 2.0 * _cross3(a.d1, b.d1) + _cross3(a.v, b.d2))


def _cross3(a, b):
    # np.cross's own products and differences in its order (the same bits), without its
    # axis handling, which cost 20 times the arithmetic on 3-vectors
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def askew(a):
    """
    Return the skew matrix ``S(a)`` of a 3-vector ArrayJet (linear, so derivative-wise).

    :param a: ArrayJet.
    :returns: ArrayJet of shape (3, 3).
    """
    def s(x):
        return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])
    return ArrayJet(s(a.v), s(a.d1), s(a.d2))


def acolumns(*cols):
    """
    Stack 3-vector ArrayJets as the columns of a matrix.

    :param cols: ArrayJets.
    :returns: ArrayJet of shape (3, len(cols)).
    """
    return ArrayJet(np.column_stack([c.v for c in cols]), np.column_stack([c.d1 for c in cols]),
                    np.column_stack([c.d2 for c in cols]))
