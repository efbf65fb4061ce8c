"""Curves of folds of cycles (LPC) over the map, continued in two parameters (issue 24).

Where :func:`workbench.bifurcation.codim2.fold_curves` follows a fold level by level in
T_C' (and so stops where the curve turns back in T_C'), :func:`fold_atlas` continues the
fold's defining system in (U/U0, T_C') (:mod:`workbench.numerics.fold_continuation`,
MatCont's minimally augmented system on the collocation equations).  Each curve is
continued both ways from one fold, through its turning points in either parameter,
until each end says why it stops: the window's edge, a generalized Hopf point (the
cycle shrinks onto the equilibrium), the amplitude limit, period growth, or the step
limit.

The starting folds, so that no curve is missed:

- (a) next to every GH point of the map, on the side l2 gives: the fold on the branch
  from the Hopf point of the GH point's boundary a little way into that side;
- (b) every fold on every cycle branch of every Hopf point at a coarse set of T_C'
  levels (``scan_levels``, geometric over the window, plus the design's own T_C').

Each scanned branch ends where it returns to the equilibrium at another Hopf point of
its level (a bridge), and where Newton's method fails on the scan's coarse mesh its
tail is followed again on a finer one (:data:`TAIL_NTST`).  How each branch ended is
kept (``FoldAtlas.scanned``, the map JSON's ``atlas_scan``): a branch that stops short
(the step limit, or no convergence even on the finer mesh) was not seen to its end.

A starting fold that already lies on a curve (within 2e-3 in U/U0 and T_C'/10, and 2
deg in pitch amplitude) starts none.  The model is the one without cross-flow drag by
default, as for the GH points (l1 and l2 belong to the smooth model).

Along each curve the cusp of cycles (CPC), the fold-flip (LPPD), the
fold-Neimark-Sacker (LPNS) and the 1:1 resonance (R1) points are recorded where the
continuation detects them, and the turning points in U/U0 and in T_C'.

Curves of period doublings (PD: a Floquet multiplier -1) are found the same way: every
PD point on a scanned branch starts one (``condition="flip"``, on a finer mesh, since
its cycles can be strongly unstable), unless it lies on a PD curve already.  A curve
that comes back to its start is closed, and one way round is all of it.  They are
``FoldAtlas.pd_curves``, labelled PD1, PD2, ...
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from workbench._checks import checked, flag, instance, is_design, optional, real
from workbench.bifurcation.atlas_ends import _drag_small_end, _name_gh_end
from workbench.bifurcation.atlas_scan import (
    SAME_FOLD,
    SAME_THETA_DEG,
    _branch_folds,
    _hopf_points,
    _scan_task,
    _split,
    _theta_deg,
)
from workbench.bifurcation.secondary import secondary_hopf_curves
from workbench.bifurcation.secondary_cycles import gh_start, level_starts
from workbench.bifurcation.secondary_scan import scan_level, secondary_levels, settle_scan
from workbench.model.design import Design
from workbench.numerics.continuation import SMALLEST_STEP_FAILED

__all__ = ["LPCCurve", "FoldAtlas", "fold_atlas"]

@dataclass(frozen=True)
class LPCCurve:
    """One curve of folds of cycles in (U/U0, T_C'), in continuation order.

    Attributes
    ----------
    label : str
    u_ratio, T_C : numpy.ndarray
        The folds' U/U0 and T_C' (dimensionless).
    theta_deg : numpy.ndarray
        Pitch amplitude (half peak-to-peak, deg) of the cycle at each fold.
    period : numpy.ndarray
        Its period (s).
    start : dict
        Where it was started: {"kind": "GH" or "scan", "u_ratio", "T_C"} (the GH point,
        or the scanned fold), and "fold_u_ratio", "fold_T_C": the fold the continuation
        started from (next to the GH point, or the scanned fold itself).
    ends : tuple of str
        Why each end stopped (the first end of the arrays, then the last).
    tails : tuple of int
        Each way, how many times the curve was followed on twice the mesh after Newton's
        method failed at the smallest step (:data:`CURVE_TAILS`).
    special : tuple of (kind, u_ratio, T_C, theta_deg)
        Turning points ("turn_u", "turn_T_C") and codimension-2 points of cycles
        ("CPC", "LPPD", "LPNS", "R1"; a torus curve's end "R1" or "R2") along the curve.
    drag : bool
    """

    label: str
    u_ratio: np.ndarray
    T_C: np.ndarray
    theta_deg: np.ndarray
    period: np.ndarray
    start: dict
    ends: tuple
    special: tuple
    drag: bool
    kind: str = "LPC"  # or "PD": a curve of period doublings (a Floquet multiplier -1)
    tails: tuple = (0, 0)  # each way, how often it was followed on twice the mesh after a failure
    _points: tuple = field(default=(), repr=False)  # FoldPoint per point (for corrections)
    _field: object = field(default=None, repr=False)
    _scale: np.ndarray = field(default=None, repr=False)

    def to_dict(self) -> dict:
        return {"label": self.label, "kind": self.kind, "drag": self.drag, "from": dict(self.start),
                "ends": list(self.ends), "tails": [int(t) for t in self.tails],
                "special": [{"kind": k, "u_ratio": float(u), "T_C": float(t), "theta_deg": float(a)}
                            for k, u, t, a in self.special],
                "points": [{"T_C": float(t), "u_ratio": float(u), "omega": float(2 * np.pi / p) if p > 0 else None,
                            "l1": None, "theta_deg": float(a), "period": float(p)}
                           for t, u, a, p in zip(self.T_C, self.u_ratio, self.theta_deg, self.period, strict=True)]}

    @property
    def on_secondary(self) -> bool:
        """Whether the curve was started on the cycles of a secondary equilibrium."""
        return self.start.get("equilibrium") == "secondary"

    @property
    def what(self) -> str:
        """What a point of the curve is, in words ("fold of cycles", "fold of cycles of a
        secondary equilibrium" for a curve started on such cycles, "period doubling", "torus")."""
        base = {"LPC": "fold of cycles", "PD": "period doubling", "NS": "torus"}.get(self.kind, self.kind)
        return base + (" of a secondary equilibrium" if self.on_secondary else "")

    def text(self) -> str:
        turns = sum(1 for k, *_ in self.special if k.startswith("turn"))
        cod = [f"{k} at U/U0 {u:.5f}, T_C' {t:.4f}" for k, u, t, _ in self.special if not k.startswith("turn")]
        what = {"LPC": "folds", "PD": "period doublings", "NS": "Neimark-Sacker points"}.get(self.kind, "points")
        if self.on_secondary:
            what += " of cycles of a secondary equilibrium"
        return (f"{self.label}: {len(self.u_ratio)} {what}, U/U0 {self.u_ratio.min():.4f}-{self.u_ratio.max():.4f}, "
                f"T_C' {self.T_C.min():.3f}-{self.T_C.max():.3f}, pitch {self.theta_deg.min():.1f}-"
                f"{self.theta_deg.max():.1f} deg, {turns} turning points"
                + (f"; {'; '.join(cod)}" if cod else "") + f"; ends: {self.ends[0]} / {self.ends[1]}"
                + (f" (followed on twice the mesh {sum(self.tails)} times after Newton's method failed)"
                   if any(self.tails) else ""))

    def _nearest(self, u_ratio: float, T_C: float):
        """The distance (U/U0, and T_C'/10) from a point to each segment of the polyline,
        and the pitch amplitude (deg) interpolated at the segment's nearest point."""
        P = np.column_stack([self.u_ratio, self.T_C / 10])
        q = np.array([u_ratio, T_C / 10])
        if len(P) == 1:
            return np.array([np.linalg.norm(P[0] - q)]), self.theta_deg[:1]
        a, b = P[:-1], P[1:]
        d = b - a
        t = np.clip(np.einsum("ij,ij->i", q - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300), 0, 1)
        return (np.linalg.norm(a + t[:, None] * d - q, axis=1),
                self.theta_deg[:-1] + t * (self.theta_deg[1:] - self.theta_deg[:-1]))

    def distance(self, u_ratio: float, T_C: float) -> float:
        """The distance (U/U0, and T_C'/10) from a point to this curve's polyline."""
        return float(np.min(self._nearest(u_ratio, T_C)[0]))

    def holds(self, u_ratio: float, T_C: float, theta_deg: float) -> bool:
        """Whether a fold (U/U0, T_C', pitch amplitude in deg) lies on this curve: within
        SAME_FOLD of a point of its polyline (U/U0, and T_C'/10) whose amplitude is within
        SAME_THETA_DEG of its own.  Both at one point: on ``suboff-slow`` two fold curves run
        within 1e-4 of each other in U/U0 beside the pitchfork line, at 0.6 and 5 deg."""
        dist, theta = self._nearest(u_ratio, T_C)
        return bool(np.any((dist < SAME_FOLD) & (np.abs(theta - theta_deg) < SAME_THETA_DEG)))

    def folds_at_T_C(self, T_C: float) -> list:
        """Every fold of this curve at exactly T_C' = ``T_C`` (one per pass), each
        corrected by Newton's method from the nearest point: list of (U/U0, theta_deg)."""
        from workbench.numerics.fold_continuation import fold_at

        out = []
        t = self.T_C
        for k in np.nonzero(np.diff(t >= T_C))[0]:  # each pass once, a point exactly at T_C' too
            for near in sorted((k, k + 1), key=lambda i: abs(t[i] - T_C)):  # the nearer first
                pt = self._points[near]
                got = fold_at(self._field, pt.orbit, pt.p2, T_C, scale=self._scale,
                              condition={"PD": "flip", "NS": "torus"}.get(self.kind, "fold"))
                if got is not None:
                    out.append((float(got.orbit.p), float(np.degrees(got.orbit.half_swing(400)[0]))))
                    break
        return out


@dataclass(frozen=True)
class FoldAtlas:
    """Every fold-of-cycles curve of a design's map, and every period-doubling curve
    (see :func:`fold_atlas`).  ``curves`` are the LPC curves, ``pd_curves`` the curves
    of period doublings and of tori (each curve's ``kind`` says which: "PD" or "NS")."""

    design: Design
    bmap: object  # the BifurcationMap the curves were started from
    drag: bool
    curves: tuple
    scan_levels: tuple
    starts: int  # starting folds and period doublings tried (GH and scan)
    max_amplitude_deg: float
    pd_curves: tuple = ()
    scanned: tuple = ()  # one record (dict) per scanned branch: where it started and how it ended
    secondary: tuple = ()  # SecondaryHopfCurve: the secondary equilibria's Hopf curves (smooth model)
    secondary_scanned: tuple = ()  # SecondaryBranch: the secondary equilibria followed at fixed levels
    secondary_cycles: tuple = ()  # one record (dict) per cycle branch of a secondary equilibrium's Hopf point

    def scan_summary(self, records=None) -> str:
        """How the scanned branches ended: "18 branches at 7 levels: 8 amplitude_limit, ..."
        (``records``: those of the secondary equilibria's cycles instead)."""
        records = self.scanned if records is None else records
        if not records:
            return "no branch scanned"
        ends: dict = {}
        for r in records:
            key = r["end"].split(":")[0]
            ends[key] = ends.get(key, 0) + 1
        tails = sum(r["tails"] > 0 for r in records)
        refused = sum(len(r.get("refused_folds", ())) for r in records)
        return (f"{len(records)} branches at {len({r['T_C'] for r in records})} levels, ending "
                + ", ".join(f"{v} {k}" for k, v in sorted(ends.items(), key=lambda kv: (-kv[1], kv[0])))
                + (f" ({tails} followed again on a finer mesh after Newton's method failed)" if tails else "")
                + (f"; {refused} folds refused (no fold on a finer mesh, or none resolved)" if refused else ""))

    @property
    def all_curves(self) -> tuple:
        return tuple(self.curves) + tuple(self.pd_curves)

    @property
    def drawn(self) -> tuple:
        """Every curve a map of the atlas draws: the curves of cycles, then the secondary
        equilibria's Hopf curves."""
        return self.all_curves + tuple(self.secondary)

    def to_dict(self) -> dict:
        return {"drag": self.drag, "scan_levels": list(self.scan_levels), "starts": self.starts,
                "max_amplitude_deg": self.max_amplitude_deg, "curves": [c.to_dict() for c in self.all_curves],
                "secondary_hopf": [c.to_dict() for c in self.secondary],
                "secondary_scan": self.secondary_scan_dict(),
                "secondary_cycles": [dict(r) for r in self.secondary_cycles],
                "codim2": self.codim2_dicts(), "scanned": [dict(r) for r in self.scanned],
                "units": "u_ratio U/U0; T_C dimensionless; theta_deg deg; period s; omega rad/s"}

    def secondary_scan_dict(self) -> dict:
        """The scan of the secondary equilibria (:mod:`.secondary_scan`): its levels and branches."""
        return {"levels": sorted({float(b.T_C) for b in self.secondary_scanned}),
                "branches": [b.to_dict() for b in self.secondary_scanned]}

    def secondary_summary(self) -> str:
        """How the scan of the secondary equilibria came out, in one line."""
        brs = self.secondary_scanned
        if not brs:
            return "secondary equilibria: not scanned"
        ends: dict = {}
        for b in brs:
            ends[b.end.split(":")[0]] = ends.get(b.end.split(":")[0], 0) + 1
        hopf = [h for b in brs for h in b.hopf]
        on = sorted({h["curve"] for h in hopf if h.get("curve")})
        extra = [f"{n} {w}" for n, w in ((sum(b.neutral_saddles for b in brs), "neutral saddles"),
                                         (sum(b.real_crossings for b in brs), "real eigenvalues through 0"),
                                         (sum(b.unlocated for b in brs), "pairs not confirmed")) if n]
        return (f"secondary equilibria: {len(brs)} branches at {len({b.T_C for b in brs})} levels, ending "
                + ", ".join(f"{v} {k}" for k, v in sorted(ends.items(), key=lambda kv: (-kv[1], kv[0])))
                + f"; {len(hopf)} Hopf points" + (f", on {', '.join(on)}" if on else "")
                + (f"; {', '.join(extra)}" if extra else ""))

    def codim2_dicts(self) -> list:
        """The codimension-2 points of cycles on the curves (CPC, LPPD, LPNS, R1, R2) with the
        keys of the map's ``codim2`` entries (``boundary`` is the curve's label, omega
        the cycle's frequency 2 pi / period) and the cycle's pitch amplitude."""
        out = []
        for c in self.all_curves:
            for k, u, t, a in c.special:
                if k.startswith("turn"):
                    continue
                i = int(np.argmin(np.hypot(c.u_ratio - u, (c.T_C - t) / 10)))
                out.append({"kind": k, "u_ratio": float(u), "T_C": float(t),
                            "omega": float(2 * np.pi / c.period[i]), "boundary": c.label, "l2": None,
                            "theta_deg": float(a)})
        for c in self.secondary:  # GH points of the secondary equilibria: "theta_deg" is the equilibrium's pitch
            out += [{"kind": sp["kind"], "u_ratio": sp["u_ratio"], "T_C": sp["T_C"], "omega": sp["omega"],
                     "boundary": c.label, "l2": None, "theta_deg": sp["theta_deg"], "equilibrium": "secondary",
                     "z": sp["z"]} for sp in c.special]
        return out

    def text(self) -> str:
        n_pd = sum(c.kind == "PD" for c in self.pd_curves)
        n_ns = sum(c.kind == "NS" for c in self.pd_curves)
        pd = (f", {n_pd} of period doublings" if n_pd else "") + (f", {n_ns} of tori (NS)" if n_ns else "")
        lines = [f"{self.design.name}: {len(self.curves)} curves of folds of cycles{pd} "
                 f"({'with' if self.drag else 'without'} cross-flow drag), continued in (U/U0, T_C') "
                 f"from {self.starts} starting points"]
        lines += ["  " + c.text() for c in self.all_curves]
        lines += ["  " + c.text() for c in self.secondary]
        lines.append(f"  scan: {self.scan_summary()}")
        if self.secondary_scanned:
            lines.append(f"  {self.secondary_summary()}")
        if self.secondary_cycles:
            lines.append(f"  their cycles: {self.scan_summary(self.secondary_cycles)}")
        return "\n".join(lines)

    def distance(self, u_ratio: float, T_C: float) -> float:
        """The distance (U/U0, and T_C'/10) from a point to the nearest curve."""
        return min((c.distance(u_ratio, T_C) for c in self.curves), default=float("inf"))

    def fold_at_T_C(self, T_C: float, u_near: float) -> float | None:
        """U/U0 of the fold at exactly T_C' = ``T_C`` nearest ``u_near`` on any curve."""
        got = [u for c in self.curves if c.distance(u_near, T_C) < 0.05 for u, _ in c.folds_at_T_C(T_C)]
        return min(got, key=lambda u: abs(u - u_near)) if got else None

    def plot(self, ax=None):
        """The curves over the map of the design (a ResultPlot)."""
        from workbench.presentation import plots

        return plots.ResultPlot.of(plots.plot_map(self.bmap, ax=ax, folds=self.drawn))


def _curve(label, runs, start, drag, field2, scale, kind: str = "LPC") -> LPCCurve:
    """One curve from the two runs (each starting at the same fold)."""
    back, fwd = runs
    pts = list(reversed(back.points[1:])) + list(fwd.points)
    nb = len(back.points) - 1

    def where(run, i, reverse):
        return nb - 1 - i if reverse else nb + i + 1

    names = {"turn_p1": "turn_u", "turn_p2": "turn_T_C"}
    special = []
    for run, rev in ((back, True), (fwd, False)):
        for k, i, p in run.special:
            special.append((where(run, i, rev), names.get(k, k), p))
    special.sort(key=lambda s: s[0])
    return LPCCurve(label=label,
                    u_ratio=np.array([p.orbit.p for p in pts]), T_C=np.array([p.p2 for p in pts]),
                    theta_deg=np.array([_theta_deg(p.orbit) for p in pts]),
                    period=np.array([p.orbit.T for p in pts]), start=start, ends=(back.end, fwd.end),
                    tails=(back.tails, fwd.tails),
                    special=tuple((k, float(p.orbit.p), float(p.p2), _theta_deg(p.orbit)) for _, k, p in special),
                    drag=drag, kind=kind, _points=tuple(pts), _field=field2, _scale=scale)


def _start_task(item) -> list:
    """The starting fold of one GH point: on the branch of its Hopf curve at the first
    level beside it (on the side l2 gives) that has one: [(T_C', orbit, scale, start)]."""
    _, design, gh, drag, max_amplitude_deg, (_, (tlo, thi)) = item
    side = gh.fold_side or 1.0
    for h in (0.1, 0.3, 1.0):
        T = gh.T_C + side * h
        hopf = _hopf_points(design, T) if tlo <= T <= thi else []
        if not hopf:
            continue
        near = min(hopf, key=lambda c: abs(c[0] - gh.u_ratio))
        folds = [f for f in _branch_folds(design, T, near, drag, min(max_amplitude_deg, 30.0),
                                          others=[c[0] for c in hopf])
                 if abs(f[0].p - gh.u_ratio) < 0.1]
        if folds:
            o, sc = min(folds, key=lambda f: _theta_deg(f[0]))
            return [(T, o, sc, {"kind": "GH", "u_ratio": gh.u_ratio, "T_C": gh.T_C,
                                "fold_u_ratio": float(o.p), "fold_T_C": float(T), "curve": "LPC"})]
    return []


def _gh_task(item) -> list:
    """The starting fold beside one GH point and its curve's two directions, in one task
    (the longest of the atlas's, so they run first, beside the scans):
    [(T_C', orbit, scale, start, (backward, forward))]."""
    design, drag, max_amplitude_deg, window = item[1], item[3], item[4], item[5]
    return [(T, o, sc, start, tuple(_continue_task((design, drag, o, T, sc, d, window, max_amplitude_deg, "fold"))
                                    for d in (-1.0, 1.0)))
            for T, o, sc, start in _start_task(item)]


def _atlas_task(item) -> tuple:
    """A GH point's curve (:func:`_gh_task`), one scanned Hopf point's folds
    (:func:`_scan_task`), the secondary equilibria's Hopf curves from the ZH points
    (:func:`.secondary.secondary_hopf_curves`), their branches at one level
    (:func:`.secondary_scan.scan_level`) with their cycles' folds
    (:func:`.secondary_cycles.level_starts`), or the fold beside a GH point of theirs
    (:func:`.secondary_cycles.gh_start`): (starts, records of scanned branches, secondary
    curves, secondary branches, records of their cycle branches)."""
    kind = item[0]
    if kind == "secondary":
        return [], [], secondary_hopf_curves(*item[1:]), (), []
    if kind == "secondary_scan":
        _, design, T, window, max_amplitude_deg = item
        branches = scan_level(design, T, window)
        starts, records = level_starts(design, T, branches, max_amplitude_deg=max_amplitude_deg)
        return starts, [], (), branches, records
    if kind == "secondary_gh":
        return gh_start(*item[1:6], max_amplitude_deg=item[6]), [], (), (), []
    return (_gh_task(item), [], (), (), []) if kind == "GH" else (*_scan_task(item), (), (), [])


#: The levels scanned beside an HH point: T_C' of the point times 1 -+ HH_LEVEL, the branch
#: of every Hopf point of the level.  The torus curves born there cross those levels near
#: the point, but on branches that may start far from it: on designs/codim2-hh-suboff.toml
#: at -2 % the fast pair's branch starts 0.08 in U/U0 from the point and the slow pair's
#: 0.42 (whose NS point, 0.12 from the HH point, a reach of 0.3 had left unseen).
HH_LEVEL = 0.02


#: Where a curve's Newton's method fails at the smallest step, the curve is followed on
#: from :data:`TAIL_BACK` points before the failure on twice the mesh (each interval cut
#: in two), up to this many times: on ``suboff-servo`` the fold curve from T_C' 15.19
#: failed both ways on 80 intervals (at T_C' 14.08 and 22.78) and on 160 runs to the
#: window's edge.
CURVE_TAILS = 2
TAIL_BACK = 4


def _continue_task(item):
    """One direction of one curve (a FoldRun), followed on twice the mesh where Newton's
    method fails at the smallest step (:data:`CURVE_TAILS`)."""
    from workbench.model.vectorfield import two_parameter_field
    from workbench.numerics.fold_continuation import continue_fold

    design, drag, orbit, T, scale, direction, (urange, trange), max_amplitude_deg, condition = item
    limit = np.radians(max_amplitude_deg)
    field2 = two_parameter_field(design, drag=drag)

    def follow(o, p2, way):
        return continue_fold(field2, o, p2, scale=scale, direction=way, p1_range=urange, p2_range=trange,
                             stop_amplitude=lambda o: o.half_swing(200)[0] > limit, condition=condition)

    run = follow(orbit, T, direction)
    while run.tails < CURVE_TAILS and run.end == SMALLEST_STEP_FAILED and len(run.points) > TAIL_BACK:
        tail = _tail(run, follow)
        if tail is None:
            break
        run = tail
    return run


def _tail(run, follow):
    """The run with its last :data:`TAIL_BACK` points followed again on twice the mesh, or
    None where the tail makes no headway (or goes back along the curve both ways)."""
    from dataclasses import replace

    k = len(run.points) - TAIL_BACK
    a, b, before = run.points[k], run.points[k + 1], run.points[k - 1]

    def gap(p, q):
        return np.hypot(p.orbit.p - q.orbit.p, (p.p2 - q.p2) / 10)

    way = 1.0 if b.p2 >= a.p2 else -1.0
    for w in (way, -way):
        tail = follow(_split(a.orbit, 2), a.p2, w)
        if len(tail.points) < 2 or gap(tail.points[1], b) > gap(tail.points[1], before):
            continue  # it went back along the curve
        if len(tail.points) <= TAIL_BACK:
            return None  # no further than before
        special = [sp for sp in run.special if sp[1] < k] + [(kd, i + k, p) for kd, i, p in tail.special]
        return replace(tail, points=run.points[:k] + tail.points, special=special,
                       newton_steps=run.newton_steps + tail.newton_steps, tails=run.tails + 1)
    return None


def _default_levels(design, own: bool = True) -> tuple:
    """The scan's T_C' levels: six geometric over the window from T_C' = 1, and (with
    ``own``) the design's own T_C'."""
    lo, hi = design.T_C_range
    lv = set(np.round(np.geomspace(max(lo, 1.0), hi, 6), 4).tolist()) | ({float(design.T_C)} if own else set())
    return tuple(sorted(t for t in lv if lo <= t <= hi))


def _tasks(design, bmap, levels, window, drag, max_amplitude_deg) -> list:
    """The atlas's tasks (:func:`_atlas_task`) in the order submitted: the secondary
    equilibria's Hopf curves from the ZH points (smooth model: a fold curve's end can name
    one); (a) beside each GH point, on the side l2 gives, its fold and curve; (b) every
    fold of every branch at the scan levels; (c) at the two levels beside each HH point,
    the branches of every Hopf point (their NS points start torus curves); and, smooth model only,
    the secondary equilibria at the scan levels and beside each BT and ZH point
    (:mod:`.secondary_scan`)."""
    ghs = [p for p in bmap.codim2 if p.kind == "GH"]
    beside_hh = [T for hh in bmap.codim2 if hh.kind == "HH" for T in (hh.T_C * (1 - HH_LEVEL), hh.T_C * (1 + HH_LEVEL))
                 if window[1][0] <= T <= window[1][1]]
    scans = []
    for T in (*levels, *beside_hh):
        hopf = _hopf_points(design, T)
        scans += [(T, h, tuple(c[0] for c in hopf)) for h in hopf]
    zh = [p for p in bmap.codim2 if p.kind == "ZH"]
    smooth = not drag and design.n_states == 4
    return (([("secondary", design, zh, window)] if zh and smooth else [])
            + [("GH", design, gh, drag, max_amplitude_deg, window) for gh in ghs]
            + [("scan", design, sc, drag, max_amplitude_deg, window) for sc in scans]
            + ([("secondary_scan", design, T, window, max_amplitude_deg)
                for T in secondary_levels(levels, bmap.codim2, window)]
               if smooth else []))


@checked(design=is_design, drag=flag, max_amplitude_deg=real(0.0, 89.0, lo_open=True, unit="deg"),
         bmap=optional(instance('.linear.maps:BifurcationMap')))
def fold_atlas(design: Design, bmap=None, *, drag: bool = False, max_amplitude_deg: float = 60.0,
               scan_levels=None, progress=None, executor=None) -> FoldAtlas:
    """Every curve of folds of cycles in the map's window, continued in (U/U0, T_C').

    Parameters
    ----------
    design : Design
        The design (fixed gains at each T_C'; not a gain schedule).
    bmap : BifurcationMap, optional
        Its map with codim-2 points (default: computed); its GH points start curves.
    drag : bool
        Keep the cross-flow drag (default False: the smooth model of the GH points).
    max_amplitude_deg : float
        Pitch amplitude (deg) at which branches and curves end.
    scan_levels : sequence of float, optional
        T_C' levels whose cycle branches are searched for folds (default: six
        geometric levels over the window from T_C' = 1, and the design's T_C').
    progress : workbench.progress.Progress, optional
        Told of each starting fold.
    executor : optional
        Where the scans and the two directions of each curve run: anything with
        ``map_unordered(fn, items)`` (:mod:`workbench.synthesis.executors`; default: here,
        one after the other).  The result does not depend on it.

    Returns
    -------
    FoldAtlas
        The curves, each with its ends, turning points and codim-2 points of cycles;
        without drag also the Hopf curves of the secondary equilibria from each ZH
        point (:mod:`.secondary`), which name the fold curves' ends at their GH points.
    """
    from workbench.model.vectorfield import two_parameter_field

    if bmap is None:
        from workbench.bifurcation.maps import bifurcation_map

        bmap = bifurcation_map(design, codim2=True)
    field2 = two_parameter_field(design, drag=drag)
    window = (tuple(bmap.u_ratio_range), tuple(design.T_C_range))
    levels = _default_levels(design) if scan_levels is None else tuple(float(t) for t in scan_levels)

    def run_all(fn, items):  # results in the items' order, wherever they ran
        if executor is None:
            return [fn(it) for it in items]
        return [r for _, r in sorted(executor.map_unordered(fn, items), key=lambda x: x[0])]

    found = run_all(_atlas_task, _tasks(design, bmap, levels, window, drag, max_amplitude_deg))
    starts = [st for group, *_ in found for st in group]
    scanned = tuple(r for _, records, *_ in found for r in records)
    secondary = tuple(c for _, _, cs, _, _ in found for c in cs)
    cycles_scanned = tuple(r for *_, records in found for r in records)
    # every Hopf point of the scanned secondary equilibria on a curve, or the start of one
    branches, more = settle_scan(design, [b for *_, brs, _ in found for b in brs], secondary, window)
    secondary += more
    # beside each GH point of theirs, the fold its curve starts from (after the scans' starts,
    # so that the curves found before keep their labels)
    starts += [st for group, *_ in run_all(_atlas_task, [("secondary_gh", design, c.label, c.side, sp, window,
                                                          max_amplitude_deg)
                                                         for c in secondary for sp in c.special
                                                         if sp["kind"] == "GH"]) for st in group]
    if progress is not None:
        progress.begin(len(starts), "fold curves")
    curves: list[LPCCurve] = []
    pd_curves: list[LPCCurve] = []  # and the NS curves, kind told by the start's "curve"

    def task(st, d):
        condition = {"PD": "flip", "NS": "torus"}.get(st[3].get("curve"), "fold")
        return (design, drag, st[1], st[0], st[2], d, window, max_amplitude_deg, condition)

    # the GH points' curves, then each scanned fold not already on a curve
    for st in starts:
        T, o, sc, start = st[:4]
        if progress is not None:
            progress.step(f"fold at U/U0 {o.p:.3f}, T_C' {T:.3g}")
        kind = start.get("curve", "LPC")
        is_pd = kind != "LPC"
        if len(st) > 4:  # a GH point of the map's: both directions continued in its task
            runs = list(st[4])
        else:
            th = _theta_deg(o)
            if any(c.holds(o.p, T, th) for c in (pd_curves if is_pd else curves) if c.kind == kind):
                continue  # already on a curve
            runs = run_all(_continue_task, [task(st, d) for d in (-1.0, 1.0)])
        closed = [r for r in runs if r.end.startswith("closed")]
        if closed:  # one way round is the whole curve
            runs = [_empty_run(closed[0]), closed[0]]
        if len(runs[0].points) + len(runs[1].points) < 3:
            continue
        for r in runs:
            if drag and not is_pd:  # the map's GH points are the smooth model's: not drag's
                _drag_small_end(r, design)
            else:
                _name_gh_end(r, bmap.codim2, secondary)
        if is_pd:
            label = f"{kind}{sum(c.kind == kind for c in pd_curves) + 1}"
            pd_curves.append(_curve(label, runs, start, drag, field2, sc, kind=kind))
        else:
            curves.append(_curve(f"LPC{len(curves) + 1}", runs, start, drag, field2, sc))
    return FoldAtlas(design=design, bmap=bmap, drag=drag, curves=tuple(curves), scan_levels=levels, starts=len(starts),
                     max_amplitude_deg=max_amplitude_deg, pd_curves=tuple(pd_curves), scanned=scanned,
                     secondary=secondary, secondary_scanned=branches, secondary_cycles=cycles_scanned)


def _empty_run(run):
    """The other direction of a closed curve: its start alone, ending where the curve closes."""
    from workbench.numerics.fold_continuation import FoldRun

    return FoldRun(points=run.points[:1], special=[], end=run.end)
