"""The robust answers of a sweep: the probability of stability at each U/U0, quantiles
of the stable interval's ends, sensitivities (Spearman; Sobol with SALib) and the
worst case found."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from workbench._format import strict_json
from workbench.synthesis.sweep.cases import SweepRun, _margins
from workbench.synthesis.sweep.spec import SweepSpec
from workbench.synthesis.sweep.worst import worst_case


def _ranks(x: np.ndarray) -> np.ndarray:
    """Ranks 1..n, ties given their average rank (as scipy.stats.rankdata)."""
    order = np.argsort(x, kind="mergesort")
    r = np.empty(len(x))
    r[order] = np.arange(1, len(x) + 1)
    xs = x[order]
    start = np.r_[0, np.nonzero(np.diff(xs))[0] + 1]
    end = np.r_[start[1:], len(x)]
    for a, b in zip(start, end, strict=True):
        if b - a > 1:
            r[order[a:b]] = 0.5 * (a + 1 + b)
    return r


def spearman(x, y) -> float:
    """Spearman's rank correlation: Pearson's on the ranks (ties averaged)."""
    rx, ry = _ranks(np.asarray(x, float)), _ranks(np.asarray(y, float))
    rx, ry = rx - rx.mean(), ry - ry.mean()
    den = math.sqrt(float(rx @ rx) * float(ry @ ry))
    return float(rx @ ry / den) if den > 0 else 0.0


# -- the robust answers ---------------------------------------------------------------------

QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)


@dataclass(frozen=True)
class PointSummary:
    """The answers for one design point over its coefficient draws.

    Attributes
    ----------
    point : int
    params : dict
        The design parameters of the point.
    cases : int
        Cases stored for it (the nominal vehicle and the draws).
    statuses : dict
        How many cases of each status.
    p_stable_U0 : float
        Share of the draws (nominal excluded when there are draws) stable at U0 with a
        verified interval.
    nominal : dict
        The nominal vehicle's status and interval (lo, hi; None: to the window's edge).
    lo_quantiles, hi_quantiles : dict
        Quantiles (keys "5", "25", "50", "75", "95" %) of the interval's ends over the
        draws with an interval (an end stable to the window's edge counts as the edge).
    p_stable : ndarray
        Share of the draws stable at each U/U0 of the summary's grid.
    sensitivity : dict
        {coefficient: {"hi": rho, "lo": rho}}: Spearman rank correlation of each
        coefficient's multiplier with the margin above U0 (hi - 1) and below (1 - lo);
        an unstable draw counts as margin 0.  None with fewer than 10 draws.
    sobol : dict or None
        First-order and total Sobol indices of the margin above U0 (method "sobol").
    worst : dict or None
        The worst case found over the coefficient box for each end (see
        :func:`worst_case`), checked by the exact analysis.
    region_I : dict or None
        Quantiles of the stable share of the map window (with region data).
    """

    point: int
    params: dict
    cases: int
    statuses: dict
    p_stable_U0: float
    nominal: dict
    lo_quantiles: dict
    hi_quantiles: dict
    p_stable: np.ndarray
    sensitivity: dict | None
    sobol: dict | None = None
    worst: dict | None = None
    region_I: dict | None = None
    p_map: np.ndarray | None = None  # (levels, n_u) share stable over (T_C', U/U0), region data
    proven: dict | None = None  # the robustness proof over the sweep's box (linear.robust), beside the samples

    def to_dict(self) -> dict:
        return strict_json({"point": self.point, "params": self.params, "cases": self.cases, "statuses": self.statuses,
                       "p_stable_U0": self.p_stable_U0, "nominal": self.nominal,
                       "lo_quantiles": self.lo_quantiles, "hi_quantiles": self.hi_quantiles,
                       "p_stable": self.p_stable.tolist(), "sensitivity": self.sensitivity, "sobol": self.sobol,
                       "worst_case": self.worst, "region_I_fraction": self.region_I,
                       "p_map": None if self.p_map is None else self.p_map.tolist(), "proven": self.proven})


@dataclass(frozen=True)
class SweepSummary:
    """The robust answers of a sweep (:func:`summarize`): one :class:`PointSummary` per
    design point, on a common U/U0 grid."""

    spec: SweepSpec
    u_ratio: np.ndarray
    points: tuple
    run: SweepRun | None = None
    missing: int = 0
    T_C_levels: np.ndarray | None = None

    def to_dict(self) -> dict:
        return strict_json({"spec": self.spec.to_dict(), "run": None if self.run is None else self.run.to_dict(),
                       "missing": self.missing, "u_ratio": self.u_ratio.tolist(),
                       "T_C_levels": None if self.T_C_levels is None else self.T_C_levels.tolist(),
                       "points": [p.to_dict() for p in self.points],
                       "units": "u_ratio, lo, hi U/U0; T_C dimensionless T_C'; p_* shares 0-1; "
                                "sensitivity Spearman rho"})

    def text(self) -> str:
        s = self.spec
        n = sum(p.cases for p in self.points)
        lines = [f"sweep {s.name}: {len(self.points)} design point(s) x {1 + s.draws} vehicle(s) "
                 f"({s.draws} coefficient draws, {s.method}, seed {s.seed}): {n} cases"
                 + (f", {self.missing} not stored yet" if self.missing else "")]
        if self.run is not None:
            r = self.run
            rate = r.computed / r.seconds if r.seconds > 0 and r.computed else 0.0
            where = {"serial": "here", "processes": f"{r.workers} local processes",
                     "dask": f"a Dask cluster of {r.workers} threads"}.get(r.executor, r.executor)
            lines.append(f"  this run: {r.computed} computed ({rate:.0f}/s, {where}), "
                         f"{r.reused} reused from the store" + (f", {r.errors} failed" if r.errors else ""))
        for p in self.points[:20]:
            head = ", ".join(f"{k} = {v:g}" for k, v in p.params.items()) or "the base design"
            nom = p.nominal
            nom_t = (f"nominal stable {_end(nom.get('lo'), 'lo')}-{_end(nom.get('hi'), 'hi')}"
                     if nom.get("status") == "stable" else f"nominal {nom.get('status')}")
            lines.append(f"  {head}: {nom_t}; P(stable at U0) = {p.p_stable_U0:.3f}")
            if p.proven:
                lines.append("    proven over the box (every vehicle, workbench robust): " + _proven_text(p.proven))
            if p.hi_quantiles:
                q = p.hi_quantiles
                lines.append(f"    upper end U/U0: 5 % {_q(q, '5')}, median {_q(q, '50')}, 95 % {_q(q, '95')}; "
                             f"lower end: median {_q(p.lo_quantiles, '50')}, 95 % {_q(p.lo_quantiles, '95')}")
            if p.worst:
                for side, w in p.worst.items():
                    if w:
                        lines.append(f"    worst case found ({'upper' if side == 'hi' else 'lower'} end): "
                                     f"{_worst_text(side, w, p.sensitivity, 1.0 - p.p_stable_U0)}")
            if p.sensitivity:
                top = sorted(p.sensitivity.items(), key=lambda kv: -abs(kv[1]["hi"]))[:4]
                lines.append("    what moves the upper end most (Spearman rho): "
                             + ", ".join(f"{k} {v['hi']:+.2f}" for k, v in top))
            if p.sobol:
                top = sorted(p.sobol.items(), key=lambda kv: -kv[1]["ST"])[:4]
                lines.append("    Sobol total indices of the upper margin: "
                             + ", ".join(f"{k} {v['ST']:.2f}" for k, v in top))
            if p.region_I:
                lines.append(f"    region I share of the map: median {p.region_I['50']:.3f} "
                             f"(5-95 %: {p.region_I['5']:.3f}-{p.region_I['95']:.3f})")
        if len(self.points) > 20:
            lines.append(f"  ... and {len(self.points) - 20} more design points (in the JSON)")
        return "\n".join(lines)

    def plot(self, ax=None):
        """Probability of stability over U/U0 (or over U/U0 and T_C' with region data)
        and the tornado chart of the coefficients (a ResultPlot)."""
        from workbench.presentation import plots

        return plots.ResultPlot.of(plots.plot_sweep(self, axes=ax))


def _worst_text(side: str, w: dict, sens: dict | None = None, p_unstable: float = 0.0) -> str:
    """The worst case in a line: the end it reaches, and the three coefficients that
    matter most for that end (by rank correlation; else those moved furthest)."""
    if sens:
        order = sorted(w["multipliers"], key=lambda k: -abs(sens.get(k, {}).get(side, 0.0)))
    else:
        order = sorted(w["multipliers"], key=lambda k: -abs(w["multipliers"][k] - 1.0))
    moved = [(k, w["multipliers"][k]) for k in order[:3]]
    where = ", ".join(f"{k} x {v:.3f}" for k, v in moved)
    if w.get("status") == "stable":
        end = w["hi"] if side == "hi" else w["lo"]
        return f"U/U0 {'edge' if end is None else f'{end:.4f}'} (margin {w['margin']:.4f}) at {where}"
    what = str(w.get("status")).replace("_", " ")
    share = f", as {100 * p_unstable:.3g} % of the draws are" if p_unstable > 0 else ""
    return f"{what}{share}; one such vehicle: {where}"


def _proven_text(r: dict) -> str:
    if r["status"] == "proven":
        a, b = r["proven_interval"]
        return f"stable for {a:.4f} < U/U0 < {b:.4f} (vehicles found unstable beyond {r['worst_found'][0]:.4f}, " \
               f"{r['worst_found'][1]:.4f})"
    if r["status"] == "not_robust_at_U0":
        return "not robust at U0 (a vehicle of the box is unstable there)"
    return r.get("reason") or r["status"].replace("_", " ")


#: The proof runs beside the samples for sweeps of at most this many design points.
MAX_PROVEN_POINTS = 8


def _proof(spec: SweepSpec, params: dict) -> dict | None:
    """The robustness proof of one design point over the sweep's box, or None (retuned
    gains: not covered by the proof)."""
    from workbench.errors import InputError
    from workbench.linear.robust import robust_interval
    from workbench.synthesis.sweep.spec import design_point

    if spec.outputs.get("gains", "nominal") != "nominal":
        return None
    try:
        r = robust_interval(design_point(spec.base, params), bands=dict(spec.bands)).to_dict()
    except InputError as e:
        return {"status": "no_proof", "reason": str(e)}
    return {k: r[k] for k in ("status", "proven_interval", "worst_found", "gap", "counterexample", "cells")}


def _end(v, side):
    return ("edge" if v is None else f"{v:.4f}")


def _q(q, k):
    v = q.get(k)
    return "-" if v is None else f"{v:.4f}"


def summarize(spec: SweepSpec, store, *, run: SweepRun | None = None, executor=None,
              n_u: int = 400) -> SweepSummary:
    """The robust answers from the stored cases of ``spec`` (see :class:`PointSummary`);
    the worst-case searches run on ``executor`` (default: here) and are stored too."""
    cases = spec.cases()
    got = store.get(c.key for c in cases)
    window = spec.base.u_ratio_range
    u = np.linspace(window[0], window[1], n_u)
    by_point: dict[int, list] = {}
    for c in cases:
        if c.key in got:
            by_point.setdefault(c.point, []).append((c, got[c.key][1]))
    points = spec.design_points()
    out = []
    T_levels = None
    for p, params in enumerate(points):
        rows = sorted(by_point.get(p, []), key=lambda cr: cr[0].draw)
        if not rows:
            continue
        draws = [r for r in rows if r[0].draw > 0] or rows
        statuses: dict[str, int] = {}
        for _, r in rows:
            statuses[r["status"]] = statuses.get(r["status"], 0) + 1
        ok = [r for _, r in draws if r["status"] == "stable"]
        p_u0 = len(ok) / len(draws)
        nominal = next((r for c, r in rows if c.draw == 0), None) or {}
        los = np.array([window[0] if r["lo"] is None else r["lo"] for r in ok])
        his = np.array([window[1] if r["hi"] is None else r["hi"] for r in ok])
        qd = lambda a: {f"{100 * q:g}": float(np.quantile(a, q)) for q in QUANTILES} if len(a) else {}  # noqa: E731
        inside = np.zeros((len(draws), n_u), bool)
        for i, (_, r) in enumerate(draws):
            for a, b in r.get("stable_ranges", []):  # a crossing is not stable; the window's edge is
                inside[i] |= ((u >= a) if a <= window[0] else (u > a)) & ((u <= b) if b >= window[1] else (u < b))
        sens = _sensitivity(spec, draws, window)
        sob = _sobol(spec, draws, window) if spec.method == "sobol" else None
        reg, pmap = None, None
        if spec.outputs.get("region"):
            fr = [r["region"]["region_I_fraction"] for _, r in draws if "region" in r]
            reg = qd(np.array(fr)) if fr else None
            T_levels = np.array(next(r["region"]["T_C"] for _, r in draws if "region" in r)) if fr else None
            if fr:
                pm = np.zeros((len(T_levels), n_u))
                for _, r in draws:
                    for i, row in enumerate(r.get("region", {}).get("stable", [])):
                        for a, b in row:
                            pm[i] += (u > a) & (u < b)
                pmap = pm / len(draws)
        worst = None
        if spec.worst_case_starts and spec.draws > 0 and spec.bands:
            worst = worst_case(spec, store, p, params, draws, executor=executor)
        proven = _proof(spec, params) if spec.draws > 0 and spec.bands and len(points) <= MAX_PROVEN_POINTS else None
        out.append(PointSummary(point=p, params=dict(params), cases=len(rows), statuses=statuses, p_stable_U0=p_u0,
                                nominal={k: nominal.get(k) for k in ("status", "lo", "hi")},
                                lo_quantiles=qd(los), hi_quantiles=qd(his), p_stable=inside.mean(axis=0),
                                sensitivity=sens, sobol=sob, worst=worst, region_I=reg, p_map=pmap, proven=proven))
    return SweepSummary(spec=spec, u_ratio=u, points=tuple(out), run=run,
                        missing=len(cases) - len(got), T_C_levels=T_levels)


def _sensitivity(spec: SweepSpec, draws, window) -> dict | None:
    if len(draws) < 10 or not spec.bands:
        return None
    X = np.array([[f for _, f in c.multipliers] for c, _ in draws])
    M = np.array([_margins(r, window) for _, r in draws])
    out = {}
    for j, k in enumerate(spec.coefficients):
        row = {}
        for side, col in (("hi", 0), ("lo", 1)):
            if np.ptp(X[:, j]) == 0 or np.ptp(M[:, col]) == 0:
                row[side] = 0.0
            else:
                row[side] = spearman(X[:, j], M[:, col])
        out[k] = row
    return out


def _sobol(spec: SweepSpec, draws, window) -> dict | None:
    from SALib.analyze import sobol as sobol_analyze

    Y = np.array([_margins(r, window)[0] for c, r in draws if c.draw > 0])
    k = len(spec.bands)
    if len(Y) != spec.draws * (k + 2) or len(Y) == 0:
        return None
    res = sobol_analyze.analyze(spec._salib_problem(), Y, calc_second_order=False, print_to_console=False,
                                seed=int(spec.seed))
    return {name: {"S1": float(res["S1"][j]), "ST": float(res["ST"][j]), "ST_conf": float(res["ST_conf"][j])}
            for j, name in enumerate(spec.coefficients)}
