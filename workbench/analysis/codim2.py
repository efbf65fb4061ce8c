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

From each GH point :func:`fold_curves` traces the curve of folds of cycles it starts.
The second Lyapunov coefficient l2, which says on which side the fold of cycles lies,
is not computed yet (``"l2": null`` in the JSON; the tracing tries both sides);
Bogdanov-Takens, zero-Hopf and double-Hopf points are not searched for yet.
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



@dataclass(frozen=True)
class FoldCurve:
    """A curve of folds of cycles (LPC) in (U/U0, T_C'), from a GH point.

    Traced level by level in T_C' (as AUTO-07p had to be on this model: the slow depth
    mode's multiplier beside the trivial one defeats two-parameter continuation of
    folds): at each level the cycle branch from the Hopf point of the GH point's
    boundary is continued and its fold nearest the previous one taken; the step in
    T_C' grows while the fold moves little and shrinks when it moves much.  The curve
    starts at the GH point itself (a fold of zero amplitude)."""

    label: str
    gh: Codim2Point
    T_C: np.ndarray
    u_ratio: np.ndarray
    theta_deg: np.ndarray
    period: np.ndarray
    drag: bool

    def to_dict(self) -> dict:
        return {"label": self.label, "kind": "LPC", "drag": self.drag,
                "from": {"kind": "GH", "u_ratio": self.gh.u_ratio, "T_C": self.gh.T_C},
                "points": [{"T_C": float(t), "u_ratio": float(u), "omega": float(2 * np.pi / p) if p > 0 else None,
                            "l1": None, "theta_deg": float(a), "period": float(p)}
                           for t, u, a, p in zip(self.T_C, self.u_ratio, self.theta_deg, self.period)]}


def _folds_at(design, T: float, u_near: float, drag: bool, max_amplitude_deg: float):
    """(u, theta_deg, period) of every fold on the branch from the Hopf crossing at T_C'
    = T nearest u_near."""
    from .crossings import find_crossings
    from .cycles import cycle_branches

    hopf = [c for c in find_crossings(design, T).crossings if c.kind == "hopf"]
    if not hopf:
        return []
    start = min(hopf, key=lambda c: abs(c.u_ratio - u_near))
    cb = cycle_branches(design, T, drag=drag, max_amplitude_deg=max_amplitude_deg,
                        hopf_filter=lambda c: c is start or abs(c.u_ratio - start.u_ratio) < 1e-12)
    return [(p.u_ratio, p.amplitude["theta_deg"], p.period) for b in cb.branches for k, p in b.special
            if k == "LPC"]


def fold_curves(design: Design, bmap, *, drag: bool = False, max_amplitude_deg: float = 60.0,
                max_levels: int = 30, gh_points=None) -> tuple:
    """The fold-of-cycles curve from each GH point of the map (see :class:`FoldCurve`).

    ``drag`` False by default: l1, and so the GH points, belong to the model without
    the cross-flow drag; with it, small cycles follow the drag term and (for the
    SUBOFF baseline) the H1 branches have no folds at all near the GH points.
    """
    tlo, thi = float(bmap.T_C_levels[0]), float(bmap.T_C_levels[-1])
    out = []
    chosen = [p for p in bmap.codim2 if p.kind == "GH"] if gh_points is None else list(gh_points)
    for n, gh in enumerate(chosen):
        best = None
        for side in (1.0, -1.0):  # the folds lie on one side of the GH point
            T, h = gh.T_C, 0.02 * side
            pts = [(gh.T_C, gh.u_ratio, 0.0, 2 * np.pi / gh.omega)]
            misses = 0
            for _ in range(max_levels):
                Tn = T + h
                if not tlo <= Tn <= thi:
                    break
                folds = _folds_at(design, Tn, pts[-1][1], drag, max_amplitude_deg)
                last = pts[-1]
                near = [f for f in folds if abs(f[0] - last[1]) < 0.05 and abs(f[1] - last[2]) < 15.0]
                if not near:
                    misses += 1
                    if misses >= 2 or len(pts) > 1:
                        break
                    h *= 2
                    continue
                f = min(near, key=lambda f: abs(f[0] - last[1]) + abs(f[1] - last[2]) / 60)
                pts.append((Tn, f[0], f[1], f[2]))
                T = Tn
                h = float(np.clip(h * (1.6 if abs(f[1] - last[2]) < 5 else 0.7), -2.0, 2.0))
            if len(pts) > 1 and (best is None or len(pts) > len(best)):
                best = pts
        if best is not None:
            a = np.array(sorted(best))
            out.append(FoldCurve(label=f"LPC{n + 1}", gh=gh, T_C=a[:, 0], u_ratio=a[:, 1], theta_deg=a[:, 2],
                                 period=a[:, 3], drag=drag))
    return tuple(out)
