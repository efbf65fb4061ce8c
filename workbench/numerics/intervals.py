"""Interval arithmetic with outward rounding, and its first-order (gradient) extension:
the rigorous enclosures of the robustness proof (``linear.robust``).

An :class:`Interval` holds arrays ``lo <= hi`` (any shape: one interval per cell of a
batch).  Every operation rounds its result outward by one unit in the last place
(``numpy.nextafter``): IEEE round-to-nearest errs by at most half a unit, so the exact
result of the operation on any reals in the operands lies inside.  The enclosures are
therefore rigorous for the arithmetic the proof uses (+, -, *), as long as nothing
overflows (a result that is not finite is an infinite interval: never proven).

A :class:`Dual` is a value interval with the intervals of its partial derivatives
(forward mode): over a box X, ``f(X)`` lies in ``f(c) + sum_k [df/dx_k](X) (X_k - c_k)``
(the mean-value form), which is second-order tight where the natural interval extension
is only first-order (:func:`mean_value_bounds`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Interval", "Dual", "point", "variables", "active", "mean_value_bounds"]

_INF = np.inf


def _down(x: np.ndarray) -> np.ndarray:
    return np.nextafter(x, -_INF)


def _up(x: np.ndarray) -> np.ndarray:
    return np.nextafter(x, _INF)


@dataclass(frozen=True)
class Interval:
    """Closed intervals [lo, hi], elementwise over arrays of one shape.

    Attributes
    ----------
    lo, hi : numpy.ndarray
        The ends (lo <= hi; NaN never appears: a non-finite result is [-inf, inf]).
    """

    lo: np.ndarray
    hi: np.ndarray

    @staticmethod
    def of(lo, hi=None) -> "Interval":
        """The interval [lo, hi] (a point when ``hi`` is None), as given (no rounding).

        Parameters
        ----------
        lo, hi : array_like
            The ends.

        Returns
        -------
        Interval
        """
        lo = np.asarray(lo, dtype=float)
        return Interval(lo, lo if hi is None else np.asarray(hi, dtype=float))

    def _clean(self) -> "Interval":
        """Any end that is not finite makes its interval [-inf, inf] (one check when all are)."""
        with np.errstate(invalid="ignore", over="ignore"):
            if np.isfinite(np.sum(self.lo) + np.sum(self.hi)):
                return self
        bad = ~(np.isfinite(self.lo) & np.isfinite(self.hi))
        return Interval(np.where(bad, -_INF, self.lo), np.where(bad, _INF, self.hi))

    def __add__(self, other) -> "Interval":
        o = _as_interval(other)
        return Interval(_down(self.lo + o.lo), _up(self.hi + o.hi))._clean()

    __radd__ = __add__

    def __neg__(self) -> "Interval":
        return Interval(-self.hi, -self.lo)

    def __sub__(self, other) -> "Interval":
        return self + (-_as_interval(other))

    def __rsub__(self, other) -> "Interval":
        return _as_interval(other) + (-self)

    def __mul__(self, other) -> "Interval":
        if isinstance(other, (float, int)):  # an exact constant: two products, no min/max
            c = float(other)
            a, b = (self.lo * c, self.hi * c) if c >= 0 else (self.hi * c, self.lo * c)
            return Interval(_down(a), _up(b))._clean()
        o = _as_interval(other)
        with np.errstate(invalid="ignore", over="ignore"):
            p1, p2, p3, p4 = self.lo * o.lo, self.lo * o.hi, self.hi * o.lo, self.hi * o.hi
            lo = np.minimum(np.minimum(p1, p2), np.minimum(p3, p4))
            hi = np.maximum(np.maximum(p1, p2), np.maximum(p3, p4))
        # NaN (0 * inf) and overflow propagate to a non-finite end: [-inf, inf] by _clean
        return Interval(_down(lo), _up(hi))._clean()

    __rmul__ = __mul__

    def __getitem__(self, idx) -> "Interval":
        return Interval(self.lo[idx], self.hi[idx])

    @property
    def shape(self) -> tuple:
        """The shape of the arrays of ends."""
        return np.broadcast_shapes(np.shape(self.lo), np.shape(self.hi))

    @property
    def mid(self) -> np.ndarray:
        """The midpoints (rounded: not an enclosure)."""
        return 0.5 * (self.lo + self.hi)

    @property
    def width(self) -> np.ndarray:
        """hi - lo (rounded up)."""
        return _up(self.hi - self.lo)

    def contains(self, x) -> np.ndarray:
        """lo <= x <= hi, elementwise.

        Parameters
        ----------
        x : array_like
            Values.

        Returns
        -------
        numpy.ndarray of bool
        """
        x = np.asarray(x, dtype=float)
        return (self.lo <= x) & (x <= self.hi)


def _as_interval(v) -> Interval:
    if isinstance(v, Interval):
        return v
    a = np.asarray(v, dtype=float)
    return Interval(a, a)


def _sum(xs) -> Interval:
    """Sum of intervals, rounded outward at every step."""
    it = iter(xs)
    out = next(it)
    for x in it:
        out = out + x
    return out


@dataclass(frozen=True)
class Dual:
    """A value interval and the intervals of its partial derivatives.

    Attributes
    ----------
    value : Interval
        Shape (...,): the function's range over each cell.
    grad : Interval or None
        Shape (d, ...): d f / d x_k over each cell, for the d variables (None: a constant).
    """

    value: Interval
    grad: Interval | None = None

    def __add__(self, other) -> "Dual":
        o = _as_dual(other)
        if self.grad is None:
            g = o.grad
        elif o.grad is None:
            g = self.grad
        else:
            g = self.grad + o.grad
        return Dual(self.value + o.value, g)

    __radd__ = __add__

    def __neg__(self) -> "Dual":
        return Dual(-self.value, None if self.grad is None else -self.grad)

    def __sub__(self, other) -> "Dual":
        return self + (-_as_dual(other))

    def __rsub__(self, other) -> "Dual":
        return _as_dual(other) + (-self)

    def __mul__(self, other) -> "Dual":
        if isinstance(other, (float, int)):
            return Dual(self.value * other, None if self.grad is None else self.grad * other)
        o = _as_dual(other)
        g = None if self.grad is None else self.grad * o.value
        if o.grad is not None:
            h = o.grad * self.value
            g = h if g is None else g + h
        return Dual(self.value * o.value, g)

    __rmul__ = __mul__


def _as_dual(v) -> Dual:
    if isinstance(v, Dual):
        return v
    return Dual(_as_interval(v))


def point(x) -> list[Interval]:
    """Degenerate intervals at the points ``x``, one per variable.

    Parameters
    ----------
    x : array_like, shape (d, ...)
        The points: variable k of cell i at ``x[k, i]``.

    Returns
    -------
    list of Interval
        d intervals of shape x.shape[1:].
    """
    x = np.asarray(x, dtype=float)
    return [Interval(x[k], x[k]) for k in range(x.shape[0])]


def variables(lo, hi) -> list[Dual]:
    """The box's coordinates as duals: x_k over [lo_k, hi_k] with gradient e_k.

    A coordinate of no width in every cell is a constant (no gradient), so that a
    coefficient held fixed costs nothing.

    Parameters
    ----------
    lo, hi : array_like, shape (d, ...)
        The box of each cell.

    Returns
    -------
    list of Dual
        d duals; their gradients have one row per coordinate of positive width, in order
        (see :func:`active`).
    """
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    act = active(lo, hi)
    out = []
    for k in range(lo.shape[0]):
        if k in act:
            g = np.zeros((len(act),) + lo.shape[1:])
            g[act.index(k)] = 1.0
            out.append(Dual(Interval(lo[k], hi[k]), Interval(g, g)))
        else:
            out.append(Dual(Interval(lo[k], hi[k])))
    return out


def active(lo, hi) -> list[int]:
    """The coordinates of positive width in some cell: the rows of the gradients.

    Parameters
    ----------
    lo, hi : array_like, shape (d, ...)
        The cells.

    Returns
    -------
    list of int
    """
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    return [k for k in range(lo.shape[0]) if np.any(hi[k] > lo[k])]


def mean_value_bounds(at_centre: Interval, dual: Dual, lo, hi, centre) -> Interval:
    """The enclosure of f over each cell: the mean-value form f(c) + sum_k G_k (X_k - c_k),
    intersected with the natural extension ``dual.value``.

    Parameters
    ----------
    at_centre : Interval
        f at the centres c (an enclosure, shape (...)).
    dual : Dual
        f over the cells, with the intervals G_k of its partial derivatives.
    lo, hi : array_like, shape (d, ...)
        The cells.
    centre : array_like, shape (d, ...)
        The points c (inside the cells).

    Returns
    -------
    Interval
        Shape (...): f's range over each cell lies inside.
    """
    lo, hi, centre = (np.asarray(a, dtype=float) for a in (lo, hi, centre))
    dx = Interval(_down(lo - centre), _up(hi - centre))  # contains X - c
    mv = at_centre
    if dual.grad is not None:
        act = active(lo, hi)
        mv = mv + _sum(dual.grad[i] * dx[k] for i, k in enumerate(act))
    nat = dual.value
    return Interval(np.maximum(mv.lo, nat.lo), np.minimum(mv.hi, nat.hi))
