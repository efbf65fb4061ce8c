"""The secondary equilibria followed at fixed T_C' levels and searched for Hopf points
(issue 24, items 1 and 5).

The Hopf curves of the pitchfork's secondary equilibria (:mod:`.secondary`) are started
at the map's ZH points.  A curve that meets no ZH point in the window would be missed,
so the atlas also follows, at each of its scan levels and at T_C' 2 % either side of
each BT and ZH point, every branch of secondary equilibria from its pitchfork crossing
(x = w0 q0 at first, then pseudo-arclength in (x, U/U0) on f = 0, T_C' held; each step
grows |z| by at most 30 % and moves the planes' command a = K x / delta_sat by at most
1 and their deflection tanh(a) by at most 0.1, since the loop's gain falls as sech(a)^2
and the eigenvalues move fast while it does) until

- the planes are hard over (|a| > ``SAT``, where tanh' < 1e-15: beyond, the
  equilibrium's Jacobian no longer depends on its depth offset, so no further Hopf point
  can appear),
- the branch leaves the window, or comes back to level flight (another pitchfork).

The other side's branch is the first one's mirror image x -> -x wherever every mirrored
point is an equilibrium to rounding (the smooth model's equilibrium equations are odd in
x: its even terms hold the pitch rate, zero at an equilibrium); its Jacobians are
computed at the mirrored points.  Otherwise it is followed on its own.

Along a branch, every sign change of the Hurwitz determinant Delta_3 of the Jacobian is
told by the eigenvalues either side: a complex pair changing side is a Hopf point,
located by Newton's method on (f = 0, Delta_3 = 0) with T_C' held and confirmed by the
eigenvalues there; a real eigenvalue changing side, and a neutral saddle (a real pair
+-a: no eigenvalue changes side), are counted, not drawn.  Each located Hopf point is
then matched to the continued curves (:func:`on_curve`: the curve's own chord across
that level, corrected with T_C' held, lands on it); one that lies on none starts a
curve of its own (:func:`.secondary.curve_through`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from workbench.bifurcation.secondary import (
    _confirmed,
    _Defining,
    _hopf_value,
    _scales,
    _through_level,
    _Tracer,
    _z_sat,
    curve_through,
)
from workbench.model.design import Design
from workbench.model.family import family_gains_at
from workbench.numerics.continuation import SMALLEST_STEP_FAILED

__all__ = ["SecondaryBranch", "scan_level", "secondary_levels", "settle_scan", "on_curve"]

#: |K x| / delta_sat beyond which the planes are hard over (tanh' = sech^2 < 1e-15)
SAT = 18.5
#: the first point's |z|, as a fraction of z_sat (the depth offset that saturates the planes)
FIRST = 1e-4
#: the largest step along a branch, in the norm of (x / its scales, U/U0); z's scale is
#: max(|z|, FIRST z_sat), so |z| grows by a factor of up to 1 + DS_MAX a step
DS_MAX = 0.3
#: steps allowed to one branch
MAX_STEPS = 400
#: the levels beside each BT and ZH point: its T_C' times 1 -+ BESIDE
BESIDE = 0.02
#: the largest change in one step of the planes' deflection tanh(a), a = K x / delta_sat
#: (a fraction of delta_sat), and of a itself: the loop's gain falls as sech(a)^2, and the
#: equilibrium's eigenvalues move fast while it does
PLANE_STEP = 0.1
COMMAND_STEP = 1.0
#: a scanned Hopf point lies on a curve if the curve's corrected chord point is within this of it
#: (U/U0; z relative to max(|z|, z_sat); T_C' is held)
SAME_POINT = 1e-7


@dataclass(frozen=True)
class SecondaryBranch:
    """One branch of secondary equilibria at one T_C' level, from its pitchfork crossing.

    Attributes
    ----------
    T_C : float
        The level (dimensionless).
    pitchfork_u_ratio : float
        U/U0 of the pitchfork crossing the branch leaves.
    side : int
        +1: the equilibrium whose depth offset z is positive (down) at first; -1 the other.
    steps : int
        Points along the branch.
    end : str
        Why it ended ("saturated: ...", "window_edge", "level_flight: ...", "max_steps",
        "no_convergence: ...").
    u_range : (float, float)
        U/U0 the branch covered.
    z_max : float
        The largest |z| on it (m).
    theta_max_deg : float
        The largest |pitch| on it (deg).
    hopf : tuple of dict
        Its Hopf points: u_ratio, T_C, omega (rad/s), z (m), theta_deg (deg) and, once
        matched (:func:`settle_scan`), ``curve``: the label of the curve through it.
    neutral_saddles : int
        Sign changes of Delta_3 where no eigenvalue changes side (a real pair +-a).
    real_crossings : int
        Sign changes where a real eigenvalue changes side (through zero: a fold or branch
        point of the secondary equilibria, beside their slow depth mode).
    unlocated : int
        Sign changes where a complex pair changes side but Newton's method or the
        eigenvalues there did not confirm a Hopf point (said, not dropped).
    """

    T_C: float
    pitchfork_u_ratio: float
    side: int
    steps: int
    end: str
    u_range: tuple
    z_max: float
    theta_max_deg: float = 0.0
    hopf: tuple = ()
    neutral_saddles: int = 0
    real_crossings: int = 0
    unlocated: int = 0

    def to_dict(self) -> dict:
        """The branch as an entry of the map's ``atlas_scan.secondary.branches`` (docs/json.md)."""
        return {"T_C": float(self.T_C), "pitchfork_u_ratio": float(self.pitchfork_u_ratio), "side": int(self.side),
                "steps": int(self.steps), "end": self.end, "u_ratio_range": [float(u) for u in self.u_range],
                "z_max": float(self.z_max), "theta_max_deg": float(self.theta_max_deg),
                "hopf": [dict(h) for h in self.hopf],
                "neutral_saddles": int(self.neutral_saddles), "real_crossings": int(self.real_crossings),
                "unlocated": int(self.unlocated)}


def secondary_levels(levels, codim2, window) -> tuple:
    """The levels at which the secondary equilibria are scanned.

    Parameters
    ----------
    levels : sequence of float
        The atlas's scan levels T_C' (dimensionless).
    codim2 : sequence of Codim2Point
        The map's codimension-2 points; each BT and ZH point adds T_C' (1 -+ BESIDE).
    window : ((u_lo, u_hi), (T_lo, T_hi))
        The map's window; levels outside its T_C' range are left out.

    Returns
    -------
    tuple of float
        The levels, sorted.
    """
    lo, hi = window[1]
    extra = {round(p.T_C * (1 + s * BESIDE), 6) for p in codim2 if p.kind in ("BT", "ZH") for s in (-1, 1)}
    return tuple(sorted(t for t in set(map(float, levels)) | extra if lo <= t <= hi))


def scan_level(design: Design, T_C: float, window, *, max_steps: int = MAX_STEPS) -> tuple:
    """Every branch of secondary equilibria at one level, with its Hopf points.

    Parameters
    ----------
    design : Design
        A four-state design (none is scanned for more states).
    T_C : float
        The level T_C' (dimensionless).
    window : ((u_lo, u_hi), (T_lo, T_hi))
        The map's window; a branch ends at its U/U0 edge.
    max_steps : int
        Steps allowed to each branch.

    Returns
    -------
    tuple of SecondaryBranch
        Two per pitchfork crossing of level flight at T_C' (one per side).
    """
    if design.n_states != 4:
        return ()
    from workbench.linear.crossings import find_crossings
    from workbench.model.loop import family_member

    F = _Defining(design)
    cs = find_crossings(family_member(design, T_C), u_ratio_range=tuple(window[0]))  # the map's row
    out = []
    for c in (c for c in cs.crossings if c.kind == "pitchfork"):
        plus, pts = _branch(F, T_C, c.u_ratio, 1, window, max_steps)
        out += [plus, _mirrored(F, T_C, plus, pts) or _branch(F, T_C, c.u_ratio, -1, window, max_steps)[0]]
    return tuple(out)


def _mirrored(F: _Defining, T_C: float, plus: SecondaryBranch, pts: np.ndarray) -> SecondaryBranch | None:
    """The other side's branch as the mirror image x -> -x of ``plus`` (points ``pts``),
    where every mirrored point is an equilibrium (|f| at rounding, in the branch's
    units); its Jacobians, and so its Hopf points, are computed there, not mirrored.
    None where a mirrored point is no equilibrium (the other side is then followed)."""
    if not len(pts):
        return None
    M = pts * np.array([-1.0, -1.0, -1.0, -1.0, 1.0])
    f, _, cs = F(M[:, :4], M[:, 4], np.full(len(M), T_C))
    sx = _scales(F.design, _z_sat(F.design, M[0, 4], T_C))
    if not np.all(np.abs(f / sx) <= 1e-9):
        return None
    end = _saturated(F.design, T_C, M[-1]) if plus.end.startswith("saturated") else plus.end
    hopf, saddles, real, unlocated = _hopf_on(F, T_C, M, cs)
    return replace(plus, side=-plus.side, end=end, hopf=tuple(hopf), neutral_saddles=saddles, real_crossings=real,
                   unlocated=unlocated)


def _saturated(design: Design, T_C: float, P: np.ndarray) -> str:
    """The end where the planes are hard over, at P = (x, U/U0)."""
    a = abs(_command(design, T_C, P))
    return (f"saturated: the planes hard over (|K x| = {a:.3g} delta_sat) at U/U0 {P[4]:.6g}, depth offset "
            f"{P[3]:.4g} m, pitch {np.degrees(P[0]):.3g} deg")


class _Branch:
    """Newton's method and the tangent on f(x; U/U0) = 0 at one level, unknowns (x, U/U0)."""

    def __init__(self, F: _Defining, T_C: float, sx: np.ndarray):
        self.F, self.T, self.sx = F, T_C, sx

    def scale(self, P) -> np.ndarray:
        return np.concatenate([self.sx[:3], [max(FIRST * self.sx[3], abs(P[3]))], [1.0]])

    def values(self, P, h: float = 1e-7):
        """(f, d f / d(x, U/U0) (4, 5), c0..c3) at P; the U/U0 column by central differences."""
        X = np.repeat(P[None, :4], 3, axis=0)
        f, J, c = self.F(X, np.array([P[4], P[4] + h, P[4] - h]), np.full(3, self.T))
        return f[0], np.hstack([J[0], ((f[1] - f[2]) / (2 * h))[:, None]]), c[0]

    def newton(self, P, row, value, S=None):
        """P corrected onto f = 0 with <row, P / S> = value (S: the scales, by default at
        P), the unit tangent (in the scaled norm, physical units) and c0..c3 there; (None,
        None, None) if it does not converge."""
        S = self.scale(P) if S is None else S
        for _ in range(12):
            f, A, _ = self.values(P)
            M = np.vstack([A * S[None, :] / self.sx[:, None], row])
            try:
                dY = np.linalg.solve(M, -np.concatenate([f / self.sx, [row @ (P / S) - value]]))
            except np.linalg.LinAlgError:
                return None, None, None
            P = P + dY * S
            if np.linalg.norm(dY) < 1e-11 * (1 + np.linalg.norm(P / S)):
                _, A, c = self.values(P)
                t = np.linalg.solve(np.vstack([A * S[None, :] / self.sx[:, None], row]), np.eye(5)[-1])
                return P, t / np.linalg.norm(t) * S, c
        return None, None, None


def _branch(F: _Defining, T_C: float, u_P: float, side: int, window, max_steps: int = MAX_STEPS):
    """One branch from the pitchfork at (u_P, T_C'), its Hopf points located: (the
    SecondaryBranch, its points (k, 5): x and U/U0)."""
    from workbench.bifurcation.unfolding import _eigvec

    design = F.design
    _, J, _ = F(np.zeros((1, 4)), np.array([u_P]), np.array([T_C]))
    q0 = np.real(_eigvec(J[0], 0.0))
    q0 *= side * np.sign(q0[3]) if q0[3] else side
    z_sat = _z_sat(design, u_P, T_C)
    br = _Branch(F, T_C, _scales(design, z_sat))
    P = np.concatenate([FIRST * z_sat / max(abs(q0[3]), 1e-12) * q0, [u_P]])
    P, t, c = br.newton(P, np.eye(5)[3], P[3] / br.scale(P)[3])  # z held
    if P is None:
        return SecondaryBranch(T_C, u_P, side, 0, "no_start: the first point did not correct", (u_P, u_P),
                               0.0), np.empty((0, 5))
    t *= np.sign(t[3] * side)  # outwards: |z| grows
    pts, cs, ds, end = [], [], 0.1, "max_steps"
    a = _command(design, T_C, P)
    while len(pts) < max_steps:
        pts.append(P)
        cs.append(c)
        u = P[4]
        if not window[0][0] <= u <= window[0][1]:
            end = "window_edge"
            break
        if abs(a) > SAT:
            end = _saturated(design, T_C, P)
            break
        if len(pts) > 2 and _through_level(pts[-2][:4], P[:4], br.sx):
            end = f"level_flight: back to level flight at U/U0 {u:.6g} (another pitchfork crossing)"
            break
        S = br.scale(P)
        ts = t / S
        ts /= np.linalg.norm(ts)
        while True:
            Pn, tn, cn = br.newton(P + ds * ts * S, ts, ts @ (P / S) + ds, S)
            an = _command(design, T_C, Pn) if Pn is not None else np.nan
            if Pn is not None and _plane_step_ok(a, an):
                break
            ds /= 2  # no convergence, or the planes' command moved too far in one step
            if ds < 1e-8:
                Pn = None
                break
        if Pn is None:
            end = SMALLEST_STEP_FAILED
            break
        t = tn * np.sign((tn / S) @ ts)
        P, c, a, ds = Pn, cn, an, min(ds * 1.5, DS_MAX)
    pts, cs = np.array(pts), np.array(cs)
    hopf, saddles, real, unlocated = _hopf_on(F, T_C, pts, cs)
    return SecondaryBranch(T_C=T_C, pitchfork_u_ratio=u_P, side=side, steps=len(pts), end=end,
                           u_range=(float(pts[:, 4].min()), float(pts[:, 4].max())),
                           z_max=float(np.max(np.abs(pts[:, 3]))),
                           theta_max_deg=float(np.degrees(np.max(np.abs(pts[:, 0])))), hopf=tuple(hopf),
                           neutral_saddles=saddles, real_crossings=real, unlocated=unlocated), pts


def _unstable(F: _Defining, P: np.ndarray, T_C: float) -> tuple:
    """(complex eigenvalues, real eigenvalues) with positive real part at P = (x, U/U0)."""
    lam = np.linalg.eigvals(F(P[None, :4], P[4:5], np.array([T_C]))[1][0])
    cplx = np.abs(lam.imag) > 1e-9 * np.max(np.abs(lam))
    return int(np.sum(cplx & (lam.real > 0))), int(np.sum(~cplx & (lam.real > 0)))


def _command(design: Design, T_C: float, P: np.ndarray) -> float:
    """The planes' command a = K x / delta_sat at P = (x, U/U0)."""
    K = family_gains_at(design, [T_C], [P[4]])[0]
    return float(K @ P[:4] / design.delta_sat)


def _plane_step_ok(a0: float, a1: float) -> bool:
    """Whether a step from command a0 to a1 is short enough (PLANE_STEP, COMMAND_STEP);
    beyond SAT either way the planes stay hard over and nothing changes."""
    if min(abs(a0), abs(a1)) > SAT and a0 * a1 > 0:
        return True
    return abs(np.tanh(a1) - np.tanh(a0)) <= PLANE_STEP and abs(a1 - a0) <= COMMAND_STEP


def _hopf_on(F: _Defining, T_C: float, pts: np.ndarray, cs: np.ndarray):
    """What each sign change of Delta_3 between the branch's points is, by the eigenvalues
    either side: a pair changing side (a Hopf point: located, confirmed; dicts), a real
    eigenvalue through zero (counted), or neither (a neutral saddle, counted); and the
    pairs not confirmed."""
    h = _hopf_value(cs)
    hopf, saddles, real, unlocated = [], 0, 0, 0
    for i in np.flatnonzero(np.sign(h[:-1]) * np.sign(h[1:]) < 0):
        (ca, ra), (cb, rb) = _unstable(F, pts[i], T_C), _unstable(F, pts[i + 1], T_C)
        real += ra != rb
        saddles += ca == cb and ra == rb
        if ca == cb:
            continue
        frac = h[i] / (h[i] - h[i + 1])
        P6 = np.concatenate([pts[i] + frac * (pts[i + 1] - pts[i]), [T_C]])
        w2 = cs[i:i + 2, 1] / cs[i:i + 2, 3]
        tr = _Tracer.at_point(F, P6, float(np.sqrt(max(np.max(w2), 0.0))))
        scale = tr.scale(P6)
        P6, _ = tr.newton(P6, scale, np.eye(6)[5], T_C / scale[5])
        om = _confirmed(F, P6, tr.sx) if P6 is not None else None
        if om is None:
            unlocated += 1
            continue
        hopf.append({"u_ratio": float(P6[4]), "T_C": float(T_C), "omega": om, "z": float(P6[3]),
                     "theta_deg": float(np.degrees(P6[0])), "x": [float(v) for v in P6[:4]]})
    return hopf, saddles, real, unlocated


def on_curve(F: _Defining, hopf: dict, curve) -> bool:
    """Whether a curve passes through a scanned Hopf point.

    Parameters
    ----------
    F : _Defining
        The design's defining system.
    hopf : dict
        The point (a :class:`SecondaryBranch`'s ``hopf`` entry): ``x`` (theta rad, w m/s,
        q rad/s, z m), u_ratio, T_C, omega (rad/s), z (m).
    curve : SecondaryHopfCurve
        The curve.

    Returns
    -------
    bool
        True if a chord of the curve across the point's level, on its side (the sign of
        z), corrected with T_C' held, lands within SAME_POINT of it (U/U0; z relative to
        max(|z|, z_sat)).
    """
    T = hopf["T_C"]
    if len(curve.T_C) < 2:
        return False
    P_curve = np.column_stack([np.radians(curve.theta_deg), np.zeros(len(curve.T_C)),
                               np.zeros(len(curve.T_C)), curve.z, curve.u_ratio, curve.T_C])
    x = np.array(hopf["x"])
    z_sat = _z_sat(F.design, hopf["u_ratio"], T)
    for i in np.flatnonzero((curve.T_C[:-1] - T) * (curve.T_C[1:] - T) <= 0):
        if np.sign(curve.z[i]) != np.sign(x[3]):
            continue
        a, b = curve.T_C[i], curve.T_C[i + 1]
        frac = 0.5 if a == b else (T - a) / (b - a)
        guess = P_curve[i] + frac * (P_curve[i + 1] - P_curve[i])
        guess[1:3] = x[1:3]  # the curve keeps (theta, z); w and q start from the scan's point
        tr = _Tracer.at_point(F, guess, hopf["omega"])
        scale = tr.scale(guess)
        P, _ = tr.newton(guess, scale, np.eye(6)[5], T / scale[5])
        if P is not None and (abs(P[4] - hopf["u_ratio"]) < SAME_POINT
                              and abs(P[3] - x[3]) < SAME_POINT * max(abs(x[3]), z_sat)):
            return True
    return False


def settle_scan(design: Design, branches, curves, window, *, max_steps: int = 600):
    """Match every scanned Hopf point to a curve; start a curve at each that is on none.

    Parameters
    ----------
    design : Design
        The design.
    branches : sequence of SecondaryBranch
        The scan's branches (:func:`scan_level`), in the levels' order.
    curves : sequence of SecondaryHopfCurve
        The curves continued so far (from the ZH points).
    window : ((u_lo, u_hi), (T_lo, T_hi))
        The map's window.
    max_steps : int
        Steps allowed to each direction of a new curve.

    Returns
    -------
    (tuple of SecondaryBranch, tuple of SecondaryHopfCurve)
        The branches with each Hopf point's ``curve`` label, and the curves started here
        (labelled after ``curves``).
    """
    F = _Defining(design)
    known, new, out = list(curves), [], []
    for br in branches:
        points = []
        for hp in br.hopf:
            hit = next((c.label for c in known if on_curve(F, hp, c)), None)
            if hit is None:
                c = curve_through(F, hp, window, f"Hs{len(known) + 1}", max_steps=max_steps)
                if c is not None:
                    known.append(c)
                    new.append(c)
                    hit = c.label if on_curve(F, hp, c) or len(c.u_ratio) else None
            points.append({**hp, "curve": hit})
        out.append(replace(br, hopf=tuple(points)))
    return tuple(out), tuple(new)


def _bt_prediction(design: Design, bt, rel: float, z: float = 1e-4) -> float:
    """At T_C' = T_BT (1 - rel), the secondary equilibrium of depth offset z (m) against
    the BT point's cubic unfolding: w0^2 / (-beta1 / c), with w0 = <p0, x>, beta1 =
    <p1, J q0> of level flight at the equilibrium's U/U0 and c the point's coefficient
    (:func:`.unfolding.bt_coefficients`); 1 where the unfolding holds."""
    from workbench.bifurcation.unfolding import _eigvec, jordan_chain
    from workbench.linear.crossings import find_crossings
    from workbench.model.loop import family_member

    F = _Defining(design)
    _, J, _ = F(np.zeros((1, 4)), np.array([bt.u_ratio]), np.array([bt.T_C]))
    q0, q1, p0, p1 = jordan_chain(J[0])
    T = bt.T_C * (1 - rel)
    u_P = min((c.u_ratio for c in find_crossings(family_member(design, T)).crossings if c.kind == "pitchfork"),
              key=lambda u: abs(u - bt.u_ratio))
    _, J, _ = F(np.zeros((1, 4)), np.array([u_P]), np.array([T]))
    q = np.real(_eigvec(J[0], 0.0))
    br = _Branch(F, T, _scales(design, z))
    P = np.concatenate([z / q[3] * q, [u_P]])
    P, _, _ = br.newton(P, np.eye(5)[3], P[3] / br.scale(P)[3])  # z held
    _, J, _ = F(np.zeros((1, 4)), P[4:5], np.array([T]))
    beta1 = p1 @ J[0] @ q0
    w0 = p0 @ P[:4]
    return float(w0 * w0 / (-beta1 / bt.unfolding.coefficients["c"]))
