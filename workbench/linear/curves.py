"""Joining a map's crossing points into curves in the (U/U0, T_C') plane.

Each level's crossings (all levels at once, :func:`~workbench.linear.crossings.crossings_batch`)
are points; a point continues the track whose predicted position (linear extrapolation in u
and log omega) is nearest; two tracks that start (or end) at the same level side by side
with the same omega are the two halves of one curve turning back in T_C' (a fold), and
are joined there.  The ends of each curve are then followed between the levels, tracks
that meet are joined, and the turning points are solved for on the curve's defining
system (c_0 = 0 or Delta_(n-1) = 0), so that a curve is drawn through its folds.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from workbench.linear.charpoly import hopf_omega2, hurwitz_values
from workbench.linear.eigen import _frozen

__all__ = ["Boundary"]


@dataclass(frozen=True)
class Boundary:
    """One labelled curve of a bifurcation map.

    Attributes
    ----------
    label : str
        ``"P"`` or ``"H1"``, ``"H2"``, ...
    kind : {"pitchfork", "hopf"}
    T_C, u_ratio, omega, transversality : ndarray
        Points along the curve in order: T_C', U_C/U0, omega_0 (rad/s) and
        d Re(lambda)/d(U/U0) (1/s).
    l1 : ndarray or None
        First Lyapunov coefficient at each point (nonlinear analysis).
    """

    label: str
    kind: str
    T_C: np.ndarray
    u_ratio: np.ndarray
    omega: np.ndarray
    transversality: np.ndarray
    l1: np.ndarray | None = None

    def to_dict(self) -> dict:
        l1 = [None] * len(self.T_C) if self.l1 is None else [float(v) for v in self.l1]
        return {"label": self.label, "kind": self.kind,
                "points": [{"T_C": float(t), "u_ratio": float(u), "omega": float(w), "l1": lyap,
                            "transversality": float(d)}
                           for t, u, w, d, lyap in zip(self.T_C, self.u_ratio, self.omega,
                                                    self.transversality, l1, strict=True)]}


# -- joining points into curves ------------------------------------------------------

@dataclass
class _Points:
    """All crossing points of a map: the coarse levels, then refined ones appended."""

    T: np.ndarray
    level: np.ndarray  # coarse level index; -1 for refined points
    u: np.ndarray
    omega: np.ndarray
    dlam: np.ndarray
    hopf: np.ndarray

    def append(self, T, u, omega, dlam, hopf) -> np.ndarray:
        start = len(self.T)
        self.T = np.concatenate([self.T, T])
        self.level = np.concatenate([self.level, np.full(len(T), -1)])
        self.u = np.concatenate([self.u, u])
        self.omega = np.concatenate([self.omega, omega])
        self.dlam = np.concatenate([self.dlam, dlam])
        self.hopf = np.concatenate([self.hopf, hopf])
        return np.arange(start, len(self.T))


def _logw(omega: np.ndarray) -> np.ndarray:
    return np.log(np.maximum(omega, 1e-300))


def _track(level: np.ndarray, u: np.ndarray, logw: np.ndarray, n_levels: int, span: float,
           gate: float = 0.3) -> list[list[int]]:
    """Link points of successive levels (``level`` sorted) into tracks of positions.

    A point continues the track whose predicted position (linear extrapolation of u and
    log omega) is nearest, by the cost |du|/span + |d log omega|, within ``gate``.
    """
    starts = np.searchsorted(level, np.arange(n_levels + 1))
    tracks: list[list[int]] = []
    active: list[int] = []
    for i in range(n_levels):
        pts = range(starts[i], starts[i + 1])
        pairs = []
        for a, t in enumerate(active):
            tr = tracks[t]
            up, wp = u[tr[-1]], logw[tr[-1]]
            if len(tr) >= 2:
                up, wp = 2 * up - u[tr[-2]], 2 * wp - logw[tr[-2]]
            for p in pts:
                cost = abs(u[p] - up) / span + abs(logw[p] - wp)
                if cost < gate:
                    pairs.append((cost, a, p))
        pairs.sort()
        used_t, used_p, new_active = set(), set(), []
        for _, a, p in pairs:
            if a not in used_t and p not in used_p:
                used_t.add(a)
                used_p.add(p)
                tracks[active[a]].append(p)
                new_active.append(active[a])
        for p in pts:
            if p not in used_p:
                tracks.append([p])
                new_active.append(len(tracks) - 1)
        active = new_active
    return tracks


def _track_points(P: _Points, pts: np.ndarray, levels: np.ndarray, n_levels: int,
                  span: float) -> list[list[int]]:
    """Tracks (lists of indices into P) through the points ``pts`` at ``levels``."""
    order = np.argsort(levels, kind="stable")
    pts, levels = pts[order], levels[order]
    local = _track(levels, P.u[pts], _logw(P.omega[pts]), n_levels, span)
    return [[int(pts[i]) for i in tr] for tr in local]


def _bridge(tracks: list[list[int]], P: _Points, kind_hopf: bool, crossings_at, span: float,
            n_sub: int = 24) -> list[list[int]]:
    """Join a track ending at level i - 1 to one starting at level i when crossings at
    ``n_sub`` intermediate T_C' show them to be one curve.  (A stretch of curve nearly
    parallel to the U axis moves too far between levels to be matched directly.)  The
    intermediate points become part of the curve."""
    tried: set[int] = set()
    while True:
        ends: dict[int, list[int]] = {}
        for k, tr in enumerate(tracks):
            ends.setdefault(int(P.level[tr[-1]]), []).append(k)
        join = None
        for k_b, tr_b in enumerate(tracks):
            j = int(P.level[tr_b[0]])
            if j < 1 or j in tried or (j - 1) not in ends:
                continue
            tried.add(j)
            T_lo, T_hi = P.T[tracks[ends[j - 1][0]][-1]], P.T[tr_b[0]]
            Ts = np.linspace(T_lo, T_hi, n_sub + 2)[1:-1]
            T, u, w, d, h = crossings_at(Ts)
            keep = h == kind_hopf
            new = P.append(T[keep], u[keep], w[keep], d[keep], h[keep])
            same = (P.hopf == kind_hopf)
            coarse_a = np.nonzero(same & (P.level == j - 1))[0]
            coarse_b = np.nonzero(same & (P.level == j))[0]
            pts = np.concatenate([coarse_a, new, coarse_b])
            levels = np.concatenate([np.zeros(len(coarse_a), int),
                                     np.searchsorted(Ts, P.T[new]) + 1,
                                     np.full(len(coarse_b), n_sub + 1)])
            heads = {tracks[k][-1]: k for k in ends[j - 1] if k != k_b}
            for st in _track_points(P, pts, levels, n_sub + 2, span):
                if st[-1] == tr_b[0] and st[0] in heads:
                    join = (heads[st[0]], k_b, st[1:-1])
                    break
            if join:
                break
        if join is None:
            return tracks
        k_a, k_b, middle = join
        tracks[k_a] = tracks[k_a] + middle + tracks[k_b]
        del tracks[k_b]


def _join_folds(tracks: list[list[int]], P: _Points, n_levels: int) -> list[list[int]]:
    """Join two tracks that start (or end) at the same level side by side with similar
    omega: the two halves of one curve turning back in T_C' (a fold)."""
    while True:
        join = None
        for end in (0, -1):  # 0: tracks starting together; -1: ending together
            groups: dict[int, list[int]] = {}
            for k, tr in enumerate(tracks):
                lv = int(P.level[tr[end]])
                if 0 < lv < n_levels - 1:
                    groups.setdefault(lv, []).append(k)
            for lv, ks in groups.items():
                ks = sorted(ks, key=lambda k: P.u[tracks[k][end]])
                for k1, k2 in pairwise(ks):
                    p1, p2 = tracks[k1][end], tracks[k2][end]
                    between = np.sum((P.level == lv) & (P.hopf == P.hopf[p1])
                                     & (P.u > P.u[p1]) & (P.u < P.u[p2]))
                    if between == 0 and abs(_logw(P.omega[[p1]]) - _logw(P.omega[[p2]]))[0] < 1.0:
                        join = (k1, k2, end)
                        break
                if join:
                    break
            if join:
                break
        if join is None:
            return tracks
        k1, k2, end = join
        a, b = tracks[k1], tracks[k2]
        tracks = [t for k, t in enumerate(tracks) if k not in (k1, k2)]
        tracks.append(a[::-1] + b if end == 0 else a + b[::-1])


def _boundaries(T: np.ndarray, b, span: float, crossings_at) -> tuple[Boundary, ...]:
    P = _Points(T=T[b.rows], level=b.rows.copy(), u=b.u, omega=b.omega, dlam=b.dlam, hopf=b.hopf)
    out = []
    for kind, hopf in (("pitchfork", False), ("hopf", True)):
        pts = np.nonzero(P.hopf == hopf)[0]
        tracks = _track_points(P, pts, P.level[pts], len(T), span)
        if hopf:
            tracks = _bridge(tracks, P, True, crossings_at, span)
            tracks = _join_folds(tracks, P, len(T))
        tracks.sort(key=lambda tr: float(np.median(P.u[tr])))
        for n, tr in enumerate(tracks, start=1):
            label = ("P" if n == 1 else f"P{n}") if kind == "pitchfork" else f"H{n}"
            out.append(Boundary(label=label, kind=kind, T_C=_frozen(P.T[tr]),
                                u_ratio=_frozen(P.u[tr]), omega=_frozen(P.omega[tr]),
                                transversality=_frozen(P.dlam[tr].real)))
    return tuple(out)


def _follow_ends(bounds, T: np.ndarray, refined, window: tuple[float, float], sub: int = 16) -> tuple[Boundary, ...]:
    """Follow each curve's ends that stop between the window's edges and its first and
    last levels (in mid-air) on ``sub`` sub-levels towards the next level, where the
    curve is not found: it leaves through the window's side between the two levels,
    or turns.  Each sub-level's crossing is the one of the same kind nearest the
    linear prediction (frequency within 30 %); the walk stops where there is none.
    Without it a curve that leaves through a side of the window in the same cell as
    another curve (the two cancel in the sign test at the edge) ends in mid-air."""
    from dataclasses import replace

    ulo, uhi = window
    span = uhi - ulo
    if len(T) < 2:
        return tuple(bounds)
    dT = float(T[1] - T[0])
    out = []
    for b in bounds:
        if len(b.T_C) < 2:
            out.append(b)
            continue
        arrays = {k: list(getattr(b, k)) for k in ("T_C", "u_ratio", "omega", "transversality")}
        for end in (0, -1):
            Te, ue, we = arrays["T_C"][end], arrays["u_ratio"][end], arrays["omega"][end]
            nxt = 1 if end == 0 else -2
            Tn, un = arrays["T_C"][nxt], arrays["u_ratio"][nxt]
            at_edge = min(abs(ue - ulo), abs(ue - uhi)) < 1e-9 * max(1.0, span)
            if at_edge or Te == Tn or Te in (T[0], T[-1]):
                continue
            Tb = Te + (dT if Te > Tn else -dT)
            if not T[0] <= Tb <= T[-1]:
                continue
            if not ulo < ue + (ue - un) * (Tb - Te) / (Te - Tn) < uhi:
                continue  # heading out through the side: _extend_ends solves that exactly
            Ts = np.linspace(Te, Tb, sub + 2)[1:-1]
            rT, ru, rw, rd, rh = refined(Ts)
            want = b.kind == "hopf"
            pts, (tp, up), (tq, uq), wq = [], (Tn, un), (Te, ue), we
            for t in Ts:
                sel = np.nonzero((rT == t) & (rh == want))[0]
                if not len(sel):
                    break
                slope = (uq - up) / (tq - tp) if tq != tp else 0.0
                pred = uq + slope * (t - tq)
                cost = np.abs(ru[sel] - pred)
                if want:
                    ok = (rw[sel] > 0.7 * wq) & (rw[sel] < 1.3 * wq)
                    cost = np.where(ok, cost, np.inf)
                k = sel[int(np.argmin(cost))]
                if not np.isfinite(np.min(cost)) or abs(ru[k] - pred) > 0.1 * span:
                    break
                pts.append((float(t), float(ru[k]), float(rw[k]), float(rd[k].real)))
                (tp, up), (tq, uq), wq = (tq, uq), (float(t), float(ru[k])), float(rw[k])
            _add_at_end(arrays, end, pts)
        out.append(replace(b, **{k: _frozen(np.array(v)) for k, v in arrays.items()}))
    return tuple(out)


def _add_at_end(arrays: dict, end: int, pts) -> None:
    """Append (end -1) or prepend (end 0) points (T_C, u_ratio, omega, transversality),
    each further from the curve than the last, to a curve's columns."""
    for p in pts:
        for key, v in zip(("T_C", "u_ratio", "omega", "transversality"), p, strict=True):
            if end == 0:
                arrays[key].insert(0, v)
            else:
                arrays[key].append(v)


def _join_followed(bounds, T: np.ndarray, window: tuple[float, float]) -> tuple[Boundary, ...]:
    """Join a curve followed on sub-levels (:func:`_follow_ends`) to the track that
    starts where it leads, on the next level (a steep stretch the level-by-level
    tracker cut in two), and relabel the Hopf curves by their median speed as
    :func:`_boundaries` does."""
    from dataclasses import replace

    span = window[1] - window[0]
    keys = ("T_C", "u_ratio", "omega", "transversality")
    items = [{k: list(getattr(b, k)) for k in keys} | {"b": b} for b in bounds]
    levels = set(np.asarray(T).tolist())
    merged = True
    while merged:
        merged = False
        for a in items:
            if a["b"].kind != "hopf" or len(a["T_C"]) < 2:
                continue
            for end in (0, -1):
                Te = a["T_C"][end]
                if Te in levels:
                    continue  # not an end followed on sub-levels
                nxt = 1 if end == 0 else -2
                slope = (a["u_ratio"][end] - a["u_ratio"][nxt]) / (Te - a["T_C"][nxt])
                for c in items:
                    if c is a or c["b"].kind != "hopf":
                        continue
                    for cend in (0, -1):
                        Tc, uc, wc = c["T_C"][cend], c["u_ratio"][cend], c["omega"][cend]
                        if Tc not in levels or abs(Tc - Te) > float(T[1] - T[0]):
                            continue
                        pred = a["u_ratio"][end] + slope * (Tc - Te)
                        we = a["omega"][end]
                        if abs(uc - pred) < 0.02 * span and 0.7 * we < wc < 1.3 * we:
                            tail = {k: (c[k] if cend == 0 else c[k][::-1]) for k in keys}
                            for k in keys:
                                a[k] = (tail[k][::-1] + a[k]) if end == 0 else (a[k] + tail[k])
                            items.remove(c)
                            merged = True
                            break
                    if merged:
                        break
                if merged:
                    break
            if merged:
                break
    out = [replace(it["b"], **{k: _frozen(np.array(it[k])) for k in keys}) for it in items]
    hopf = sorted((b for b in out if b.kind == "hopf"), key=lambda b: float(np.median(b.u_ratio)))
    names = {id(b): f"H{n}" for n, b in enumerate(hopf, start=1)}
    return tuple(replace(b, label=names[id(b)]) if b.kind == "hopf" else b for b in out)


def _extend_ends(bounds, T: np.ndarray, coeffs_at, window: tuple[float, float]) -> tuple[Boundary, ...]:
    """Carry each curve's ends that leave through the side of the window between two
    map levels (a near-horizontal curve) to the window's edge.

    If the last two points extrapolate past the edge before the next level, the end is
    solved exactly: H(u_edge, T_C') = 0 (Hopf) or c0(u_edge, T_C') = 0 (pitchfork) for
    T_C' between the end's level and the next, by the Illinois method on the exact
    coefficients (plain floats: no scipy import on the CLI's path), and kept if it is a
    crossing of the same kind (omega^2 = c1/c3 > 0)."""
    from dataclasses import replace

    from workbench.linear.charpoly import peval
    from workbench.numerics.roots import _illinois_scalar

    ulo, uhi = window
    dT = float(T[1] - T[0]) if len(T) > 1 else 0.0

    def f_at(C, k, kind, u):
        return _defining_from(C[k], kind, u)

    def f(kind, u, t):
        return _defining_value(coeffs_at, kind, u, t)

    out = []
    for b in bounds:
        if len(b.T_C) < 2 or dT == 0.0:
            out.append(b)
            continue
        arrays = {k: list(getattr(b, k)) for k in ("T_C", "u_ratio", "omega", "transversality")}
        for end in (0, -1):
            nxt = 1 if end == 0 else -2
            Te, ue = arrays["T_C"][end], arrays["u_ratio"][end]
            Tn, un = arrays["T_C"][nxt], arrays["u_ratio"][nxt]
            if Te == Tn:
                continue
            on_level = bool(np.any(np.abs(T - Te) <= 1e-12 * max(1.0, abs(Te))))
            step = dT if on_level else min(dT, abs(Te - Tn))  # an end followed on sub-levels steps as finely
            Tb = Te + (step if Te > Tn else -step)
            if not T[0] <= Tb <= T[-1]:
                continue
            u_pred = ue + (ue - un) * (Tb - Te) / (Te - Tn)
            edge = uhi if u_pred > uhi else (ulo if u_pred < ulo else None)
            columns = 0
            if edge is None and ue != un:
                # a curve that flattens: it may still leave through the side it moves
                # towards before the next level.  Accepted only if every column between
                # its end and that edge crosses it once between the two levels (a curve
                # that turns back between the levels does not)
                edge, columns = (uhi if ue > un else ulo), 8
            if edge is None:
                continue
            pts = []
            we = arrays["omega"][end]
            ts = np.linspace(Te, Tb, 17)
            C17 = coeffs_at(ts)  # the 17 sub-levels' coefficients at once, for every column
            for uc in list(np.linspace(ue, edge, columns + 2)[1:-1]) + [edge]:
                # the first sign change from the end's level (sub-levels: another curve may
                # cross the same column between the two levels, and two changes cancel)
                fs = [f_at(C17, k, b.kind, uc) for k in range(17)]
                ch = [i for i in range(16) if np.sign(fs[i]) * np.sign(fs[i + 1]) < 0]
                found = None
                for i in ch:  # from the end's level on: the first change that is this curve's
                    (ta, fa), (tb, fb) = sorted(((ts[i], fs[i]), (ts[i + 1], fs[i + 1])))
                    t = _illinois_scalar(lambda x, uc=uc, b=b: float(f(b.kind, uc, x)), float(ta), float(tb),
                                         float(fa), float(fb), 1e-13)
                    # a hair toward the end's level, past the solve's 1e-13: the crossing then
                    # lies just inside the window (not on its edge), where find_crossings sees it
                    t += np.sign(Te - t) * 1e-12 * max(1.0, abs(t))
                    c = peval(coeffs_at(np.array([t]))[0], uc)
                    w = 0.0
                    if b.kind == "hopf":
                        w2 = float(hopf_omega2(c[:-1, None])[0])
                        if not w2 > 0 or not 0.7 * we < np.sqrt(w2) < 1.3 * we:
                            continue  # no crossing, or another curve's (another frequency)
                        w = float(np.sqrt(w2))
                    found = (float(t), float(uc), w)
                    break
                if found is None:
                    break
                pts.append(found)
            if len(pts) != columns + 1 or (columns and np.any(np.diff([p[0] for p in pts]) * (Tb - Te) < 0)):
                continue  # not one curve running on to the edge between the levels
            tr = arrays["transversality"][end]  # the nearest known value (drawing only)
            _add_at_end(arrays, end, [(t, uc, w, tr) for t, uc, w in pts])
        out.append(replace(b, **{k: _frozen(np.array(v)) for k, v in arrays.items()}))
    return tuple(out)


def _defining_value(coeffs_at, kind: str, u: float, t: float) -> float:
    """The defining function of a boundary at (U/U0 = u, T_C' = t): c0 (pitchfork) or
    the Hurwitz determinant whose zero is a Hopf crossing."""
    return _defining_from(coeffs_at(np.array([t]))[0], kind, u)


def _defining_from(coeffs: np.ndarray, kind: str, u):
    """:func:`_defining_value` from one level's coefficients c_i(u) (array (n + 1, deg));
    a complex ``u`` (a complex step) gives a complex value."""
    from workbench.linear.charpoly import peval

    c = peval(coeffs, u)  # c_i(u), i = 0..n
    if kind == "pitchfork":
        val = c[0]
    elif len(c) == 5:
        # delta3_quartic's terms associated as c0 (c3^2): the map's points keep their last bits
        val = c[1] * c[2] * c[3] - c[1] ** 2 - c[0] * c[3] ** 2
    elif np.iscomplexobj(c):  # a complex step in u: the same monomials, complex arithmetic
        from workbench.linear.charpoly import hurwitz_monomials

        val = 0j
        for coef, exps in hurwitz_monomials(len(c) - 1, len(c) - 2):
            term = complex(coef)
            for i, p in enumerate(exps):
                term *= c[i] ** p if p else 1.0
            val += term
    else:
        val = hurwitz_values(c[:-1, None], len(c) - 2)[0]
    return complex(val) if np.iscomplexobj(c) else float(val)


def _tip_newton(coeffs_at, u1: float, u2: float, t_in: float, t_out: float):
    """The turning point (u, T_C') of a Hopf curve between its two points (u1, u2) on
    level t_in, by Newton's method on H = 0, dH/du = 0 (H the Hurwitz polynomial in u at
    T_C'; its u-derivatives exact, its T_C'-derivatives by central differences, which
    slow the convergence a little but do not move the solution); None when Newton
    leaves the cell or does not converge (the caller then bisects)."""
    from workbench.linear.charpoly import hurwitz_h, hurwitz_poly, pder, peval

    def polys(Ts):
        c = coeffs_at(np.asarray(Ts, dtype=float))
        n = c.shape[-2] - 1
        return hurwitz_h(c) if n == 4 else hurwitz_poly(c, n - 1)

    u, t = 0.5 * (u1 + u2), t_in
    lo_t, hi_t = min(t_in, t_out), max(t_in, t_out)
    last = np.inf
    for _ in range(30):
        h = 1e-6 * max(1.0, abs(t))
        Hm, H0, Hp = polys([t - h, t, t + h])
        d0, dm, dp = pder(H0), pder(Hm), pder(Hp)
        F = np.array([peval(H0, u), peval(d0, u)])
        J = np.array([[peval(d0, u), (peval(Hp, u) - peval(Hm, u)) / (2 * h)],
                      [peval(pder(d0), u), (peval(dp, u) - peval(dm, u)) / (2 * h)]])
        try:
            du, dt = np.linalg.solve(J, -F)
        except np.linalg.LinAlgError:
            return None
        u, t = u + du, t + dt
        if not (min(u1, u2) <= u <= max(u1, u2) and lo_t - 1e-12 <= t <= hi_t + 1e-12):
            return None
        step = max(abs(du) / max(1.0, abs(u)), abs(dt) / max(1.0, abs(t)))
        # converged: the step is at the rounding level, or has stopped shrinking below 1e-12
        if step <= 4e-16 or (step < 1e-12 and step >= 0.5 * last):
            return float(u), float(t)
        last = step
    return (float(u), float(t)) if last < 1e-12 else None


def _insert_turning_points(bounds, T: np.ndarray, coeffs_at) -> tuple[Boundary, ...]:
    """Insert each Hopf curve's exact turning points in T_C' (its bottom or top between
    two map levels) into its points, as :func:`_extend_ends` does for the window's edges.

    A turning point shows in a track as two neighbouring points on one level with both
    further neighbours on the same side.  Between that level and the next one beyond,
    T_C'(u) on the curve is solved at each u by the Illinois method (one crossing of
    the defining function along T_C' for u between the two points), and its extremum
    over u where dH/du = 0 on the curve (H the defining function; dH/du by a complex
    step, so exact to rounding), by the same method: both to rounding.
    Without it a curve's tip is drawn flat at the nearest level (H1 of the baseline:
    4.862 instead of 4.8276)."""
    from dataclasses import replace

    from workbench.linear.charpoly import peval
    from workbench.numerics.roots import _illinois_scalar

    out = []
    for b in bounds:
        Tb, ub = np.asarray(b.T_C), np.asarray(b.u_ratio)
        if b.kind != "hopf" or len(Tb) < 4:
            out.append(b)
            continue
        inserts = []
        for i in range(1, len(Tb) - 2):
            if Tb[i] != Tb[i + 1]:
                continue
            lower = Tb[i - 1] > Tb[i] and Tb[i + 2] > Tb[i]
            upper = Tb[i - 1] < Tb[i] and Tb[i + 2] < Tb[i]
            if not (lower or upper):
                continue
            k = int(np.argmin(np.abs(T - Tb[i])))
            j = k - 1 if lower else k + 1
            if not 0 <= j < len(T):
                continue  # the turning point lies outside the window
            t_in, t_out = float(Tb[i]), float(T[j])
            u1, u2 = sorted((float(ub[i]), float(ub[i + 1])))

            def t_of(u, t_in=t_in, t_out=t_out):
                f_in, f_out = _defining_value(coeffs_at, "hopf", u, t_in), _defining_value(coeffs_at, "hopf", u,
                                                                                            t_out)
                if not f_in * f_out < 0:
                    return None
                a, bb = min(t_in, t_out), max(t_in, t_out)
                fa, fb = (f_in, f_out) if t_in < t_out else (f_out, f_in)
                return _illinois_scalar(lambda t, u=u: _defining_value(coeffs_at, "hopf", u, t), a, bb, fa, fb,
                                        1e-15)

            def slope(u, t=None):  # dH/du on the curve (complex step: exact to rounding); 0 at the tip
                t = t_of(u) if t is None else t
                return None if t is None else _defining_value(coeffs_at, "hopf", complex(u, 1e-30), t).imag

            tip = _tip_newton(coeffs_at, u1, u2, t_in, t_out)
            if tip is not None:
                u_star, t_star = tip
                w2 = float(hopf_omega2(peval(coeffs_at(np.array([t_star]))[0], u_star)[:-1, None])[0])
                if w2 > 0:
                    inserts.append((i + 1, t_star, u_star, float(np.sqrt(w2))))
                    continue
            s1, s2 = slope(u1, t_in), slope(u2, t_in)  # the two level points lie on the curve
            if s1 is None or s2 is None or not s1 * s2 < 0:
                continue
            u_star = _illinois_scalar(lambda u: slope(u) or 0.0, u1, u2, s1, s2, 1e-15)
            t_star = t_of(u_star)
            if t_star is None:
                continue
            w2 = float(hopf_omega2(peval(coeffs_at(np.array([t_star]))[0], u_star)[:-1, None])[0])
            if not w2 > 0:
                continue
            inserts.append((i + 1, t_star, u_star, float(np.sqrt(w2))))
        if not inserts:
            out.append(b)
            continue
        arrays = {k: list(getattr(b, k)) for k in ("T_C", "u_ratio", "omega", "transversality")}
        for pos, t_star, u_star, w in reversed(inserts):
            tr = 0.5 * (arrays["transversality"][pos - 1] + arrays["transversality"][pos])  # drawing only
            for k, v in zip(("T_C", "u_ratio", "omega", "transversality"), (t_star, u_star, w, tr), strict=True):
                arrays[k].insert(pos, v)
        out.append(replace(b, **{k: _frozen(np.array(v)) for k, v in arrays.items()}))
    return tuple(out)
