"""Second-order time jets: exact first and second time derivatives by the chain rule.

A :class:`Jet` carries ``(value, d/dt value, d2/dt2 value)`` of a scalar signal. Arithmetic and
the elementary functions propagate the derivatives exactly (truncated Taylor arithmetic), so a
formula written once, such as the desired roll and pitch (2.19)-(2.20) of the thesis, also
yields its analytic first and second time derivatives. No ROS imports.
"""

import math


class Jet:
    """A scalar with its first and second time derivatives.

    :param v: value.
    :param d1: first time derivative.
    :param d2: second time derivative.
    """

    __slots__ = ('v', 'd1', 'd2')

    def __init__(self, v, d1=0.0, d2=0.0):
        self.v = float(v)
        self.d1 = float(d1)
        self.d2 = float(d2)

    def __repr__(self):
        return 'Jet(%r, %r, %r)' % (self.v, self.d1, self.d2)

    @staticmethod
    def lift(x):
        """Return ``x`` as a Jet (a constant if it is a number).

        :param x: Jet or number.
        :returns: Jet.
        """
        return x if isinstance(x, Jet) else Jet(x)

    def __add__(self, o):
        o = Jet.lift(o)
        return Jet(self.v + o.v, self.d1 + o.d1, self.d2 + o.d2)

    __radd__ = __add__

    def __neg__(self):
        return Jet(-self.v, -self.d1, -self.d2)

    def __sub__(self, o):
        return self + (-Jet.lift(o))

    def __rsub__(self, o):
        return Jet.lift(o) - self

    def __mul__(self, o):
        o = Jet.lift(o)
        return Jet(self.v * o.v, self.d1 * o.v + self.v * o.d1,
                   self.d2 * o.v + 2.0 * self.d1 * o.d1 + self.v * o.d2)

    __rmul__ = __mul__

    def __truediv__(self, o):
        o = Jet.lift(o)
        c0 = self.v / o.v
        c1 = (self.d1 - c0 * o.d1) / o.v
        c2 = (self.d2 - 2.0 * c1 * o.d1 - c0 * o.d2) / o.v
        return Jet(c0, c1, c2)

    def __rtruediv__(self, o):
        return Jet.lift(o) / self

    def apply(self, f0, f1, f2):
        """Return ``f(self)`` given ``f``, ``f'`` and ``f''`` evaluated at the value.

        :param f0: f(v).
        :param f1: f'(v).
        :param f2: f''(v).
        :returns: Jet.
        """
        return Jet(f0, f1 * self.d1, f2 * self.d1 * self.d1 + f1 * self.d2)


def sin(a):
    """Sine of a Jet.

    :param a: Jet.
    :returns: Jet.
    """
    s, c = math.sin(a.v), math.cos(a.v)
    return a.apply(s, c, -s)


def cos(a):
    """Cosine of a Jet.

    :param a: Jet.
    :returns: Jet.
    """
    s, c = math.sin(a.v), math.cos(a.v)
    return a.apply(c, -s, -c)


def tan(a):
    """Tangent of a Jet.

    :param a: Jet.
    :returns: Jet.
    """
    t = math.tan(a.v)
    sec2 = 1.0 + t * t
    return a.apply(t, sec2, 2.0 * t * sec2)


def sqrt(a):
    """Square root of a positive Jet.

    :param a: Jet.
    :returns: Jet.
    """
    r = math.sqrt(a.v)
    return a.apply(r, 0.5 / r, -0.25 / (r * a.v))


def asin(a):
    """Arc sine of a Jet with ``|value| < 1``.

    :param a: Jet.
    :returns: Jet.
    """
    x = max(-1.0, min(1.0, a.v))
    k = max(1.0 - x * x, 1e-12)
    return a.apply(math.asin(x), 1.0 / math.sqrt(k), x / (k * math.sqrt(k)))


def atan2(y, x):
    """Four-quadrant arc tangent of two Jets.

    :param y: Jet.
    :param x: Jet.
    :returns: Jet.
    """
    y, x = Jet.lift(y), Jet.lift(x)
    den = x.v * x.v + y.v * y.v
    num = x.v * y.d1 - y.v * x.d1
    dnum = x.v * y.d2 - y.v * x.d2
    dden = 2.0 * (x.v * x.d1 + y.v * y.d1)
    return Jet(math.atan2(y.v, x.v), num / den, (dnum * den - num * dden) / (den * den))
