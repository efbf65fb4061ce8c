"""Truncated Taylor jets: exact derivatives of the model's smooth right-hand side.

A jet a = a_0 + a_1 t + ... + a_N t^N (mod t^(N+1)) carries the value and the first N
Taylor coefficients of a function along a direction.  Evaluating f(x0 + t v) with jet
arithmetic gives f(x0), D f[v], D^2 f[v, v] / 2, ..., D^N f[v, ..., v] / N! exactly (to
rounding), so the third-order model of Section 4.2 is *derived* from the same code as
the full model rather than typed in separately.  The order is 3 by default (the normal
forms of Section 4.2); the second Lyapunov coefficient at a generalized Hopf point
needs 5.  Coefficients may be complex and carry batch dimensions: ``c`` has shape
(order + 1, ...).
"""

from __future__ import annotations

import numpy as np

__all__ = ["Jet", "JetOps", "NumpyOps", "multilinear"]

ORDER = 3


class Jet:
    """A truncated power series in t (order ``len(c) - 1``) with array coefficients.

    Parameters
    ----------
    c : sequence of numpy.ndarray or float
        The Taylor coefficients c_0, c_1, ... (the series is sum_k c_k t^k).
    """

    __slots__ = ("c",)
    __array_priority__ = 100

    def __init__(self, c):
        self.c = np.asarray(c)

    @property
    def order(self) -> int:
        return self.c.shape[0] - 1

    @classmethod
    def variable(cls, x0, v, order: int = ORDER):
        """The jet x0 + v t, truncated after t^order."""
        x0, v = np.broadcast_arrays(np.asarray(x0), np.asarray(v))
        c = np.zeros((order + 1,) + x0.shape, dtype=np.result_type(x0, v))
        c[0], c[1] = x0, v
        return cls(c)

    @staticmethod
    def _lift(other, like):
        if isinstance(other, Jet):
            return other.c
        o = np.asarray(other)
        c = np.zeros(like.shape[:1] + np.broadcast_shapes(o.shape, like.shape[1:]),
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
        n = a.shape[0]
        shape = np.broadcast_shapes(a.shape[1:], b.shape[1:])
        out = np.zeros((n,) + shape, dtype=np.result_type(a, b))
        for i in range(n):
            for j in range(n - i):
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

    def _compose(self, d):
        """f(a) for f with derivatives ``d[k]`` = f^(k)(a_0), k = 0..order:
        the sum of d[k] e^k / k! with e = a - a_0."""
        e = Jet(np.concatenate([np.zeros_like(self.c[:1]), self.c[1:]]))
        c = np.zeros(self.c.shape, dtype=np.result_type(self.c, d[0]))
        ek, fact = None, 1.0
        for k in range(1, self.order + 1):
            ek = e if ek is None else ek * e
            fact *= k
            c = c + d[k] / fact * ek.c
        c[0] = d[0]
        return Jet(c)


class NumpyOps:
    """Elementary functions for plain arrays."""

    sin = staticmethod(np.sin)
    cos = staticmethod(np.cos)
    tanh = staticmethod(np.tanh)


class JetOps:
    """Elementary functions for jets (any order)."""

    @staticmethod
    def sin(a: Jet) -> Jet:
        s, c = np.sin(a.c[0]), np.cos(a.c[0])
        return a._compose([(s, c, -s, -c)[k % 4] for k in range(a.order + 1)])

    @staticmethod
    def cos(a: Jet) -> Jet:
        s, c = np.sin(a.c[0]), np.cos(a.c[0])
        return a._compose([(c, -s, -c, s)[k % 4] for k in range(a.order + 1)])

    @staticmethod
    def tanh(a: Jet) -> Jet:
        # d^k tanh / dx^k = P_k(tanh x), P_0(t) = t, P_(k+1)(t) = (1 - t^2) P_k'(t)
        t = np.tanh(a.c[0])
        if a.order <= 3:  # the normal forms' order, in closed form (the hot path)
            d1 = 1 - t * t
            return a._compose([t, d1, -2 * t * d1, d1 * (6 * t * t - 2)][:a.order + 1])
        P = np.polynomial.Polynomial([0.0, 1.0])
        one_minus_t2 = np.polynomial.Polynomial([1.0, 0.0, -1.0])
        d = []
        for _ in range(a.order + 1):
            d.append(P(t))
            P = one_minus_t2 * P.deriv()
        return a._compose(d)


def multilinear(f, vectors) -> np.ndarray:
    """The symmetric k-linear form D^k f(0)[v_1, ..., v_k] of a smooth map f, by polarization.

    With k = ``len(vectors)``,
    D^k f[v_1, ..., v_k] = 1 / (2^k k!) sum over signs eps of (prod eps_i) D^k f[sum eps_i v_i]^k,
    and the terms for eps and -eps are equal, so 2^(k-1) directional jets of order k
    suffice; they are evaluated in one batched call of ``f``.

    Parameters
    ----------
    f : callable
        Takes a list of n jets (one per state, batch shape (..., m)) and returns a list of
        n jets or arrays: the right-hand side, analytic near x = 0.
    vectors : sequence of k arrays (..., n)
        Complex vectors allowed; leading dimensions are a batch.

    Returns
    -------
    array (..., n): the form on the vectors.
    """
    from itertools import product

    k = len(vectors)
    V = np.stack(np.broadcast_arrays(*[np.asarray(v) for v in vectors]), axis=-2)  # (..., k, n)
    signs = np.array([(1,) + s for s in product((1, -1), repeat=k - 1)], dtype=float)  # (m, k)
    dirs = np.einsum("mk,...kn->...mn", signs, V)  # (..., m, n)
    n = V.shape[-1]
    jets = [Jet.variable(np.zeros(dirs.shape[:-1], dtype=dirs.dtype), dirs[..., i], order=k) for i in range(n)]
    out = f(jets)
    c = np.stack([o.c[k] if isinstance(o, Jet) else np.zeros(dirs.shape[:-1]) for o in out], axis=-1)
    weight = np.prod(signs, axis=1)  # (m,)
    # D^k f[d]^k = k! c_k; divide the half sum by 2^(k-1) k!
    return np.einsum("m,...mn->...n", weight, c) / 2 ** (k - 1)
