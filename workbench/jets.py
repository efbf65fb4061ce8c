"""Truncated Taylor jets: exact derivatives of the model's smooth right-hand side.

A jet a = a_0 + a_1 t + a_2 t^2 + a_3 t^3 (mod t^4) carries the value and the first
three Taylor coefficients of a function along a direction.  Evaluating f(x0 + t v) with
jet arithmetic gives f(x0), D f[v], D^2 f[v, v] / 2 and D^3 f[v, v, v] / 6 exactly (to
rounding), so the third-order model of Section 4.2 is *derived* from the same code as
the full model rather than typed in separately.  Coefficients may be complex and carry
batch dimensions: ``c`` has shape (order + 1, ...).
"""

from __future__ import annotations

import numpy as np

__all__ = ["Jet", "JetOps", "NumpyOps"]

ORDER = 3


class Jet:
    """A truncated power series in t of order 3 with array coefficients."""

    __slots__ = ("c",)
    __array_priority__ = 100

    def __init__(self, c):
        self.c = np.asarray(c)

    @classmethod
    def variable(cls, x0, v):
        """The jet x0 + v t."""
        x0, v = np.broadcast_arrays(np.asarray(x0), np.asarray(v))
        c = np.zeros((ORDER + 1,) + x0.shape, dtype=np.result_type(x0, v))
        c[0], c[1] = x0, v
        return cls(c)

    @staticmethod
    def _lift(other, like):
        if isinstance(other, Jet):
            return other.c
        o = np.asarray(other)
        c = np.zeros((ORDER + 1,) + np.broadcast_shapes(o.shape, like.shape[1:]),
                     dtype=np.result_type(o, like))
        c[0] = o
        return c

    def __add__(self, other):
        return Jet(self.c + self._lift(other, self.c))

    __radd__ = __add__

    def __sub__(self, other):
        return Jet(self.c - self._lift(other, self.c))

    def __rsub__(self, other):
        return Jet(self._lift(other, self.c) - self.c)

    def __neg__(self):
        return Jet(-self.c)

    def __mul__(self, other):
        if not isinstance(other, Jet):
            return Jet(self.c * np.asarray(other))
        a, b = self.c, other.c
        shape = np.broadcast_shapes(a.shape[1:], b.shape[1:])
        out = np.zeros((ORDER + 1,) + shape, dtype=np.result_type(a, b))
        for i in range(ORDER + 1):
            for j in range(ORDER + 1 - i):
                out[i + j] += a[i] * b[j]
        return Jet(out)

    __rmul__ = __mul__

    def __truediv__(self, other):
        if isinstance(other, Jet):
            raise TypeError("division by a jet is not needed by the model")
        return Jet(self.c / np.asarray(other))

    def __pow__(self, n: int):
        out = self
        for _ in range(n - 1):
            out = out * self
        return out

    def _compose(self, d0, d1, d2, d3):
        """f(a) for f with derivatives d0..d3 at a_0: f(a0) + f' e + f'' e^2/2 + f''' e^3/6."""
        e = Jet(np.concatenate([np.zeros_like(self.c[:1]), self.c[1:]]))
        e2 = e * e
        e3 = e2 * e
        c = d1 * e.c + d2 / 2 * e2.c + d3 / 6 * e3.c
        c[0] = d0
        return Jet(c)


class NumpyOps:
    """Elementary functions for plain arrays."""

    sin = staticmethod(np.sin)
    cos = staticmethod(np.cos)
    tanh = staticmethod(np.tanh)


class JetOps:
    """Elementary functions for jets."""

    @staticmethod
    def sin(a: Jet) -> Jet:
        s, c = np.sin(a.c[0]), np.cos(a.c[0])
        return a._compose(s, c, -s, -c)

    @staticmethod
    def cos(a: Jet) -> Jet:
        s, c = np.sin(a.c[0]), np.cos(a.c[0])
        return a._compose(c, -s, -c, s)

    @staticmethod
    def tanh(a: Jet) -> Jet:
        t = np.tanh(a.c[0])
        d1 = 1 - t * t
        return a._compose(t, d1, -2 * t * d1, d1 * (6 * t * t - 2))
