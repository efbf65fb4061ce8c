"""Hull geometry: local beam b(x) and quadrature over the hull.

Body axes: x forward from the vehicle's reference origin (m).  The cross-flow drag
integrals of eqns (1)-(2) and the paper's 'waterplane' area A_w (eqn 53) are
integrals of b(x) times smooth functions of x, so the hull is represented by a set
of quadrature nodes x_k with weights W_k = w_k b(x_k) such that
``sum(W_k f(x_k)) ~= integral b(x) f(x) dx``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Hull", "suboff_radius_ft", "FT"]

FT = 0.3048  # m per international foot

# Groves, Huang & Chang (1989), DTRC/SHD-1298-01: SUBOFF hull stations in feet from the nose.
_GROVES_BREAKS_FT = (0.0, 3.333333, 10.645833, 13.979167, 14.291667)
_R_MAX_FT = 0.8333333


def suboff_radius_ft(x_n: np.ndarray | float) -> np.ndarray:
    """Local radius of the DARPA SUBOFF bare hull (Groves et al. 1989).

    Parameters
    ----------
    x_n : array_like
        Distance aft of the nose (ft), 0 <= x_n <= 14.291667.

    Returns
    -------
    numpy.ndarray
        Radius R (ft); 0 outside the hull.
    """
    x = np.atleast_1d(np.asarray(x_n, dtype=float))
    r = np.zeros_like(x)
    b0, b1, b2, b3, b4 = _GROVES_BREAKS_FT
    bow = (x >= b0) & (x < b1)
    a = 0.3 * x[bow] - 1.0
    xb = x[bow]
    inner = 1.126395101 * xb * a**4 + 0.442874707 * xb**2 * a**3 + 1.0 - a**4 * (1.2 * xb + 1.0)
    r[bow] = _R_MAX_FT * np.clip(inner, 0.0, None) ** (1.0 / 2.1)
    mid = (x >= b1) & (x < b2)
    r[mid] = _R_MAX_FT
    aft = (x >= b2) & (x < b3)
    xi = (13.979167 - x[aft]) / 3.333333
    rh, k0, k1 = 0.1175, 10.0, 44.6244
    inner = (rh**2 + rh * k0 * xi**2 + (20 - 20 * rh**2 - 4 * rh * k0 - k1 / 3) * xi**3
             + (-45 + 45 * rh**2 + 6 * rh * k0 + k1) * xi**4
             + (36 - 36 * rh**2 - 4 * rh * k0 - k1) * xi**5
             + (-10 + 10 * rh**2 + rh * k0 + k1 / 3) * xi**6)
    r[aft] = _R_MAX_FT * np.sqrt(np.clip(inner, 0.0, None))
    cap = (x >= b3) & (x <= b4)
    r[cap] = 0.1175 * _R_MAX_FT * np.sqrt(np.clip(1.0 - (3.2 * x[cap] - 44.733333) ** 2, 0.0, None))
    return r


def _graded_gauss(a: float, b: float, n: int, grade_a: bool, grade_b: bool):
    """Gauss-Legendre nodes on [a, b], graded towards square-root-type end points.

    A substitution x = a + (b-a) * s(t) with s'(end) = 0 clusters nodes where the
    beam has an infinite slope (a rounded nose or tail cap), so a few dozen nodes
    integrate b(x) f(x) to about 1e-6 relative.
    """
    t, w = np.polynomial.legendre.leggauss(n)
    t = 0.5 * (t + 1.0)
    w = 0.5 * w
    if grade_a and grade_b:
        s, ds = t * t * (3 - 2 * t), 6 * t * (1 - t)
    elif grade_a:
        s, ds = t * t, 2 * t
    elif grade_b:
        s, ds = 1 - (1 - t) ** 2, 2 * (1 - t)
    else:
        s, ds = t, np.ones_like(t)
    return a + (b - a) * s, (b - a) * w * ds


@dataclass(frozen=True)
class Hull:
    """Local beam b(x) of the hull in body axes.

    Parameters
    ----------
    profile : {"groves1989", "table"}
        ``"groves1989"``: the DARPA SUBOFF formulas, with the nose at body station
        ``x_nose`` (m).  ``"table"``: b(x) piecewise linear through the stations
        ``x`` (m, increasing, tail first) with beams ``b`` (m).
    x_nose : float
        Body station of the nose (m), for ``"groves1989"``.
    x, b : tuple of float
        Stations (m) and beams (m), for ``"table"``.
    """

    profile: str
    x_nose: float = 0.0
    x: tuple[float, ...] = ()
    b: tuple[float, ...] = ()
    n_per_piece: int = 48
    _nodes: tuple = field(default=(), init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_nodes", self._make_nodes())

    # -- geometry -----------------------------------------------------------
    @property
    def x_tail(self) -> float:
        """Body station of the tail (m)."""
        if self.profile == "groves1989":
            return self.x_nose - _GROVES_BREAKS_FT[-1] * FT
        return self.x[0]

    @property
    def x_front(self) -> float:
        """Body station of the nose (m)."""
        return self.x_nose if self.profile == "groves1989" else self.x[-1]

    @property
    def length(self) -> float:
        """Overall length of the hull (m)."""
        return self.x_front - self.x_tail

    def beam(self, x: np.ndarray | float) -> np.ndarray:
        """Local beam b(x) (m) at body stations ``x`` (m); 0 off the hull."""
        x = np.asarray(x, dtype=float)
        if self.profile == "groves1989":
            return 2.0 * FT * suboff_radius_ft((self.x_nose - x) / FT)
        return np.interp(x, self.x, self.b, left=0.0, right=0.0)

    def _make_nodes(self):
        if self.profile == "groves1989":
            br = [self.x_nose - s * FT for s in reversed(_GROVES_BREAKS_FT)]  # tail first
            grade = [(True, False), (False, False), (False, False), (False, True)]
        else:
            br = list(self.x)
            grade = [(False, False)] * (len(br) - 1)
        xs, ws = [], []
        for (a, b), (ga, gb) in zip(zip(br[:-1], br[1:], strict=True), grade, strict=True):
            if b > a:
                xk, wk = _graded_gauss(a, b, self.n_per_piece, ga, gb)
                xs.append(xk)
                ws.append(wk)
        x = np.concatenate(xs)
        w = np.concatenate(ws)
        return x, w * self.beam(x)

    def quadrature(self) -> tuple[np.ndarray, np.ndarray]:
        """Nodes x_k (m) and beam-weighted weights W_k (m^2) over the hull.

        ``sum(W_k * f(x_k))`` approximates ``integral b(x) f(x) dx`` from tail to nose.
        """
        x, w = self._nodes
        return x.copy(), w.copy()

    def planform_area(self) -> float:
        """A_w = integral of b(x) dx (m^2), the paper's 'waterplane' area (eqn 53)."""
        return float(self._nodes[1].sum())

    def planform_centroid(self) -> float:
        """x_A = integral b x dx / A_w (m), eqn (54)."""
        x, w = self._nodes
        return float((w * x).sum() / w.sum())

    def volume(self) -> float:
        """Volume of the body of revolution with radius b/2 (m^3)."""
        x, w = self._nodes
        return float((w * np.pi * self.beam(x) / 4.0).sum())
