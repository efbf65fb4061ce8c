"""Codimension-2 points on a bifurcation map (issue 9, part).

Generalized Hopf (Bautin, "GH") points: where the first Lyapunov coefficient changes
sign along a Hopf curve.  There the Hopf bifurcation turns from super- to subcritical,
and a fold of cycles is born: between the Hopf curve and that fold, a large cycle
coexists with stable level flight (the paper's dynamic loss of stability).

Each GH point is located by solving its defining system  {H(u, T_C') = 0 (a Hopf
crossing, exact: :mod:`.crossings`), l1(u, T_C') = 0}  as one equation in T_C': along the
Hopf curve, u(T_C') is the exact crossing nearest the previous point of the curve,
and l1 (Kuznetsov's formula, :func:`.normal_form.hopf_l1_batch`) is bracketed between
two map points of opposite sign and solved by Brent's method to 1e-10 in T_C'.  Not a
grid: the grid only brackets.

The second Lyapunov coefficient l2, which says on which side the fold of cycles
lies, is not computed yet (``"l2": null`` in the JSON); Bogdanov-Takens, zero-Hopf and
double-Hopf points are not searched for yet.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..control_law import family_gains
from ..design import Design
from ..dynamics import reduced_model
from .charpoly import charpoly_basis
from .crossings import crossings_batch

__all__ = ["Codim2Point", "generalized_hopf_points"]


@dataclass(frozen=True)
class Codim2Point:
    """A codimension-2 point: kind ("GH"), where (U/U0, T_C'), omega (rad/s), on which
    boundary, and l2 (None: not computed)."""

    kind: str
    u_ratio: float
    T_C: float
    omega: float
    boundary: str
    l1_left: float
    l1_right: float
    l2: float | None = None

    def to_dict(self) -> dict:
        return {"kind": self.kind, "u_ratio": self.u_ratio, "T_C": self.T_C, "omega": self.omega,
                "boundary": self.boundary, "l2": self.l2}


def _hopf_at(design, P0, PK, T: float, u_guess: float, w_guess: float, lo: float, hi: float):
    """The exact Hopf crossing at T_C' = T nearest (u_guess, w_guess), or None."""
    c = P0 + np.tensordot(family_gains(design, [T]), PK, axes=(1, 0))
    b = crossings_batch(c, lo, hi)
    k = np.nonzero(b.hopf)[0]
    if len(k) == 0:
        return None
    cost = np.abs(b.u[k] - u_guess) / (hi - lo) + np.abs(np.log(b.omega[k] / w_guess))
    j = k[np.argmin(cost)]
    return float(b.u[j]), float(b.omega[j])


def generalized_hopf_points(design: Design, bmap) -> tuple:
    """Every GH point on the Hopf boundaries of a map (which must carry l1)."""
    from scipy.optimize import brentq

    from .normal_form import hopf_l1_batch

    model = reduced_model(design)
    P0, PK = charpoly_basis(model)
    lo, hi = bmap.u_ratio_range
    out = []
    for b in bmap.boundaries:
        if b.kind != "hopf" or b.l1 is None or len(b.l1) < 2:
            continue
        s = np.sign(b.l1)
        for i in np.nonzero(s[:-1] * s[1:] < 0)[0]:
            Ta, Tb = float(b.T_C[i]), float(b.T_C[i + 1])
            if Ta == Tb:
                continue
            guess = {"u": float(b.u_ratio[i]), "w": float(b.omega[i])}

            def l1_of(T):
                h = _hopf_at(design, P0, PK, T, guess["u"], guess["w"], lo, hi)
                if h is None:
                    raise ValueError("the Hopf curve leaves the window")
                guess["u"], guess["w"] = h
                K = family_gains(design, [T])
                return float(hopf_l1_batch(design, [h[0] * design.U0], K, [h[1]])[0])

            try:
                fa, fb = l1_of(Ta), l1_of(Tb)
                if fa * fb > 0:
                    continue
                T = brentq(l1_of, Ta, Tb, xtol=1e-12, rtol=1e-12)
            except ValueError:
                continue
            u, w = _hopf_at(design, P0, PK, T, guess["u"], guess["w"], lo, hi)
            out.append(Codim2Point(kind="GH", u_ratio=u, T_C=float(T), omega=w, boundary=b.label,
                                   l1_left=fa, l1_right=fb))
    return tuple(sorted(out, key=lambda p: (p.boundary, p.T_C)))

