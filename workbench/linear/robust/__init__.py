"""Robust stability over the coefficient bands, proven: the speed interval around U0 on
which every vehicle whose banded coefficients lie in the box is stable.

The closed loop in descriptor form.  With x = (theta, w, q, z[, z_I]) and the planes
driven by delta = -K x (the gains designed for the nominal vehicle), the linearised
equations (the paper's eqns 1-4 about level flight, before the mass matrix is
inverted as in eqns 6-8) are E x' = N(U) x with

- E = 1 on theta, z (and z_I), and the mass matrix [[m - Z_wdot, -(m x_G + Z_qdot)],
  [-(m x_G + M_wdot), I_y - M_qdot]] on (w, q);
- theta' = q, z' = w - U theta (z_I' = z);
- the (w, q) rows: Z_w U w + (m + Z_q) U q and M_w U w + (M_q - m x_G) U q - W z_GB theta,
  plus (Z_delta, M_delta) U^2 delta.

Every entry of E and N is affine in each coefficient's multiplier mu_k (a coefficient
is mu_k times its nominal value; m scales m, m x_G and W = m g together; x_G is fixed in
metres) and polynomial in U.  So det(s E - N) = D_v p(s), with p the monic closed-loop
characteristic polynomial and D_v = det E > 0, has coefficients polynomial in
(U, mu).  The loop is stable exactly when D_v > 0 and p is Hurwitz: all coefficients of
det(s E - N) positive and the Lienard-Chipart minors Delta_(n-1), Delta_(n-3), ...
positive (the leading coefficient D_v included in the Hurwitz matrix).

The proof is a branch and bound over cells (U/U0 interval x multiplier box): each
condition is enclosed over a cell by the mean-value form with interval arithmetic
rounded outward (:mod:`workbench.numerics.intervals`); a cell is proven when every
condition's lower bound is positive, refuted when a condition is negative at a point
of it (that vehicle is a counterexample, checked by eigenvalues), and split along the
direction that contributes most to the enclosure's width otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.linear.robust.bound import Search, branch_and_bound, cell_bounds
from workbench.linear.robust.pencil import Pencil, charpoly, conditions, matrices, max_real_eigenvalue, pencil
from workbench.linear.robust.pieces import PencilPieces, pencil_pieces
from workbench.model.design import Design
from workbench.numerics.intervals import Dual, Interval

__all__ = ["Pencil", "pencil", "charpoly", "conditions", "cell_bounds", "Search", "branch_and_bound", "matrices",
           "max_real_eigenvalue", "RobustStability", "robust_interval", "SampledShare", "sampled_share", "PencilPieces",
           "pencil_pieces"]


# ----------------------------------------------------------------------------------------
# the worst vehicles found by search, and the robust interval


def _vehicle_interval(design: Design, K, names, mu, window) -> tuple[float, float] | None:
    """The exact stable interval around U0 (U/U0, ends at the window's edges) of the
    vehicle with multipliers ``mu``, flown with the gains K (None: the design's own, a
    schedule); None if unstable at U0."""
    from dataclasses import replace

    from workbench.linear.crossings import find_crossings

    d = replace(design, vehicle=design.vehicle.scaled(dict(zip(names, (float(x) for x in mu), strict=True))))
    iv = find_crossings(d, K=K, u_ratio_range=window).stable_interval()
    if iv is None:
        return None
    return (window[0] if iv[0] is None else iv[0], window[1] if iv[1] is None else iv[1])


def _shifted_interval(pcs: PencilPieces, mu, window, n: int = 400) -> tuple[float, float] | None:
    """The interval around U0 (U/U0) where every eigenvalue of the (shifted) pencil of the
    vehicle ``mu`` has a negative real part: a grid of ``n`` speeds, each end bisected to
    1e-10 on the eigenvalues (the decay mode, where the exact crossings do not apply)."""
    mu = np.asarray(mu, dtype=float)[:, None]

    def ok(u):
        u = np.atleast_1d(u)
        return pcs.max_real_eigenvalue(u, np.repeat(mu, len(u), axis=1)) < 0

    if not ok(1.0)[0]:
        return None
    ends = []
    for edge in window:
        g = np.linspace(1.0, edge, n)
        good = ok(g)
        if good.all():
            ends.append(edge)
            continue
        j = int(np.argmin(good))
        a, b = g[j - 1], g[j]
        for _ in range(60):
            if abs(b - a) < 1e-10:
                break
            m = 0.5 * (a + b)
            a, b = (m, b) if ok(m)[0] else (a, m)
        ends.append(float(a))
    return (ends[0], ends[1])


def _vertices(lo: np.ndarray, hi: np.ndarray, limit: int = 4096, seed: int = 0) -> np.ndarray:
    """The box's vertices (d, 2^d), or ``limit`` of them drawn at random (with the
    one-coefficient vertices) when there are more."""
    d = len(lo)
    if 2**d <= limit:
        bits = (np.arange(2**d)[None, :] >> np.arange(d)[:, None]) & 1
    else:
        rng = np.random.default_rng(seed)
        bits = rng.integers(0, 2, size=(d, limit - 2 * d))
        one = np.zeros((d, 2 * d), dtype=int)
        for k in range(d):
            one[:, 2 * k] = 0
            one[k, 2 * k + 1] = 1
        bits = np.concatenate([one, bits], axis=1)
    return np.where(bits == 1, hi[:, None], lo[:, None])


@dataclass
class _Worst:
    """The worst vehicles found so far, one per end (U/U0 of the end, multipliers)."""

    lo: float
    lo_mu: np.ndarray | None
    hi: float
    hi_mu: np.ndarray | None
    evaluated: int = 0

    def offer(self, iv, mu) -> None:
        self.evaluated += 1
        if iv[0] > self.lo:
            self.lo, self.lo_mu = float(iv[0]), np.array(mu, dtype=float)
        if iv[1] < self.hi:
            self.hi, self.hi_mu = float(iv[1]), np.array(mu, dtype=float)


def _search(interval_of, pcs: PencilPieces, box_lo, box_hi, window, worst: _Worst, rounds: int = 1) -> None:
    """Search the box for the vehicles with the narrowest stable interval around U0: the
    vertices first (by eigenvalues on a grid of speeds, the most promising refined
    exactly), then coordinate by coordinate from the worst ones."""
    V = np.unique(_vertices(box_lo, box_hi), axis=1)  # a coefficient with no width: one vertex, not two
    nv = V.shape[1]
    for grid in (np.linspace(1.0, window[1], 97)[1:], np.linspace(1.0, window[0], 97)[1:]):
        u = np.repeat(grid, nv)
        mu = np.tile(V, len(grid))
        unstable = (pcs.max_real_eigenvalue(u, mu) > 0).reshape(len(grid), nv)
        first = np.where(unstable.any(axis=0), np.argmax(unstable, axis=0), len(grid))
        for j in np.argsort(first, kind="stable")[:6]:
            iv = interval_of(V[:, j])
            if iv is not None:
                worst.offer(iv, V[:, j])
    for _ in range(rounds):  # coordinate search from each end's worst vehicle
        for end in ("lo", "hi"):
            mu0 = getattr(worst, f"{end}_mu")
            if mu0 is None:  # no vehicle found unstable on that side: the proof decides
                continue
            for k in range(len(mu0)):
                if box_hi[k] == box_lo[k]:
                    continue
                for x in np.linspace(box_lo[k], box_hi[k], 5):
                    if x == mu0[k]:
                        continue
                    mu = mu0.copy()
                    mu[k] = x
                    iv = interval_of(mu)
                    if iv is not None:
                        worst.offer(iv, mu)


@dataclass(frozen=True)
class RobustStability:
    """The speed interval around U0 on which every vehicle in the coefficient box is
    stable: proven by :func:`robust_interval`.

    Attributes
    ----------
    design : Design
        The nominal design (its gains are flown by every vehicle of the box).
    box : tuple of (str, float, float)
        Each banded coefficient and the multipliers of its nominal value at the box's ends.
    u_ratio_range : (float, float)
        The window (U/U0).
    status : str
        ``"proven"``, ``"not_robust_at_U0"`` or ``"not_resolved"``.
    proven_interval : (float, float) or None
        Every vehicle of the box is stable for U/U0 in this interval (an end at the
        window's edge is the edge).
    worst_found : (float, float) or None
        The narrowest ends found by search: vehicles of the box are unstable just
        outside; the true robust interval lies between the two.
    counterexample : dict or None
        With ``not_robust_at_U0``: an unstable vehicle at U0 (multipliers, U/U0, the largest
        real part of its eigenvalues in 1/s).
    worst_vehicles : dict
        ``"lower"``/``"upper"``: the multipliers of the vehicle found at each end of
        ``worst_found`` (absent at a window edge).
    nominal_interval : (float, float) or None
        The nominal vehicle's exact stable interval (U/U0).
    K : tuple of float
        The gains (SI, delta = -K x).
    cells : int
        Cells bounded by the proof.
    elapsed_s : float
        Wall time (s).
    reason : str or None
        Why a result is ``not_resolved``.
    decay : (float, bool) or None
        With a decay: (sigma in 1/s, whether it grows as U/U0); "stable" then means every
        pole has a real part below -sigma.
    sampled : dict or None
        A sweep's sampled answer over the same box, beside the proof (:meth:`with_sampled`):
        ``spec``, ``draws``, ``u_ratio`` (U/U0 grid), ``p_stable`` (share of the draws stable
        at each), ``p_stable_U0`` and its 95 % Wilson interval ``p_stable_U0_ci``.
    """

    design: Design
    box: tuple
    u_ratio_range: tuple
    status: str
    proven_interval: tuple | None
    worst_found: tuple | None
    counterexample: dict | None
    worst_vehicles: dict
    nominal_interval: tuple | None
    K: tuple
    cells: int
    elapsed_s: float
    reason: str | None = None
    decay: tuple | None = None
    sampled: dict | None = None

    @property
    def gap(self) -> float | None:
        """The largest distance in U/U0 between a proven end and the worst end found."""
        if self.proven_interval is None or self.worst_found is None:
            return None
        return float(max(self.proven_interval[0] - self.worst_found[0], self.worst_found[1] - self.proven_interval[1]))

    def to_dict(self) -> dict:
        """The JSON of ``workbench robust`` (docs/json.md)."""
        def pair(x):
            return None if x is None else [float(x[0]), float(x[1])]

        return {"design": self.design.name, "box": {n: [lo, hi] for n, lo, hi in self.box},
                "u_ratio_range": pair(self.u_ratio_range), "status": self.status,
                "proven_interval": pair(self.proven_interval), "worst_found": pair(self.worst_found),
                "counterexample": self.counterexample, "cells": self.cells, "elapsed_s": self.elapsed_s,
                "gap": self.gap, "nominal_interval": pair(self.nominal_interval),
                "worst_vehicles": self.worst_vehicles, "K": list(self.K), "reason": self.reason,
                "decay": None if self.decay is None else {"sigma": self.decay[0], "per_u_ratio": self.decay[1]},
                "sampled": self.sampled}

    def with_sampled(self, summary, point: int = 0) -> RobustStability:
        """This result with a sweep's sampled P(stable) beside it.

        Parameters
        ----------
        summary : SweepSummary
            A sweep over the same design point and box (:func:`workbench.synthesis.sweep.summarize`).
        point : int
            Which of the sweep's design points.

        Returns
        -------
        RobustStability
        """
        from dataclasses import replace

        from workbench.numerics.statistics import wilson_interval

        p = next(q for q in summary.points if q.point == point)
        n = max(p.cases - 1, 1) if summary.spec.draws > 0 else p.cases
        lo, hi = wilson_interval(round(p.p_stable_U0 * n), n)
        return replace(self, sampled={"spec": summary.spec.name, "point": point, "draws": int(n),
                                      "u_ratio": [float(x) for x in summary.u_ratio],
                                      "p_stable": [float(x) for x in p.p_stable],
                                      "p_stable_U0": float(p.p_stable_U0), "p_stable_U0_ci": [lo, hi]})

    def text(self) -> str:
        """The answer in a few lines."""
        body = self._text()
        if self.sampled is not None:
            sm = self.sampled
            lo, hi = sm["p_stable_U0_ci"]
            body += (f"\n  sampled (sweep {sm['spec']}, {sm['draws']} draws): {100 * sm['p_stable_U0']:.1f} % stable "
                     f"at U0 (95 % {100 * lo:.1f}-{100 * hi:.1f} %)")
        return body

    def _text(self) -> str:
        names = ", ".join(f"{n} x[{lo:.4g}, {hi:.4g}]" for n, lo, hi in self.box)
        head = f"{self.design.name}: every vehicle with {names}"
        stable = "is stable"
        if self.decay is not None:
            sigma, per_u = self.decay
            stable = f"has every pole's real part below -{sigma:g}{' U/U0' if per_u else ''} 1/s"
        if self.status == "proven":
            lo, hi = self.proven_interval
            wl, wh = self.worst_found
            return (f"{head}\n  {stable} for {lo:.4f} < U/U0 < {hi:.4f} (proven; {self.cells} cells, "
                    f"{self.elapsed_s:.1f} s)\n  vehicles of the box found unstable below {wl:.4f} and above "
                    f"{wh:.4f} (gap {self.gap:.4f})")
        if self.status == "not_robust_at_U0":
            c = self.counterexample
            mult = ", ".join(f"{k} {100 * (v - 1):+.1f} %" for k, v in c["multipliers"].items() if v != 1.0)
            return (f"{head}\n  is NOT robustly stable at U0: the vehicle with {mult} is unstable at U/U0 "
                    f"{c['u_ratio']:.4f} (largest real part {c['max_real_eig']:.3g} 1/s)")
        return f"{head}\n  not resolved: {self.reason}"

    def plot(self, **kwargs):
        """The intervals along U/U0 (:func:`workbench.presentation.plots.plot_robust`).

        Parameters
        ----------
        **kwargs
            Passed on.

        Returns
        -------
        ResultPlot
        """
        from workbench.presentation import plots

        return plots.ResultPlot.of(plots.plot_robust(self, **kwargs))


def _box(design: Design, coefficients, scale: float, bands: dict | None):
    """(names, lower multipliers, upper multipliers) of the coefficient box, checked."""
    from workbench.errors import InputError

    bands = dict(design.vehicle.bands) if bands is None else {k: float(v) for k, v in bands.items()}
    names = tuple(k for k, b in bands.items() if b > 0) if coefficients is None else tuple(coefficients)
    for k in names:
        if bands.get(k, 0.0) <= 0:
            raise InputError(f"has no uncertainty band in the vehicle file; banded: {', '.join(bands) or 'none'}",
                             key="coefficients", value=k)
    if not names:
        raise InputError("the vehicle file gives no uncertainty band", key="uncertainty")
    band = np.array([bands[k] for k in names]) * float(scale)
    if not (np.isfinite(scale) and scale >= 0 and np.all(band < 1.0)):
        raise InputError(f"must keep every multiplier positive: scale x band < 1 (the widest band is "
                         f"{max(bands[k] for k in names):g})", key="scale", value=scale)
    return names, 1.0 - band, 1.0 + band


@dataclass(frozen=True)
class SampledShare:
    """The share of random vehicles of the coefficient box stable at one speed
    (:func:`sampled_share`): the sampled answer beside the proof.

    Attributes
    ----------
    design : str
    u_ratio : float
        The speed (U/U0).
    draws, stable, unstable, undecided : int
        Vehicles drawn, and how many the exact conditions call stable, unstable, or
        cannot decide (a condition's rounding bound straddles zero).
    box : tuple of (str, float, float)
        The coefficients and their multipliers' ends.
    seed : int
    """

    design: str
    u_ratio: float
    draws: int
    stable: int
    unstable: int
    undecided: int
    box: tuple
    seed: int

    @property
    def share(self) -> float:
        """The stable share (0-1)."""
        return self.stable / self.draws

    def to_dict(self) -> dict:
        """Strict-JSON fields; shares 0-1."""
        from workbench.numerics.statistics import standard_error, wilson_interval

        return {"design": self.design, "u_ratio": self.u_ratio, "draws": self.draws, "stable": self.stable,
                "unstable": self.unstable, "undecided": self.undecided, "share": self.share,
                "standard_error": standard_error(self.stable, self.draws),
                "ci95": list(wilson_interval(self.stable, self.draws)), "seed": self.seed,
                "box": {n: [lo, hi] for n, lo, hi in self.box}}

    def text(self) -> str:
        """One line."""
        d = self.to_dict()
        return (f"{self.design}: {100 * self.share:.1f} +- {100 * d['standard_error']:.1f} % of {self.draws} "
                f"vehicles drawn uniformly in the box are stable at U/U0 {self.u_ratio:g} (95 % "
                f"{100 * d['ci95'][0]:.1f}-{100 * d['ci95'][1]:.1f} %; {self.undecided} undecided)")


def sampled_share(design: Design, *, draws: int = 20_000, seed: int = 0, u_ratio: float = 1.0,
                  coefficients=None, scale: float = 1.0, bands: dict | None = None) -> SampledShare:
    """How many vehicles drawn independently and uniformly in the coefficient box are
    stable at one speed, each decided by the exact conditions at its point (the
    Hurwitz conditions of :func:`conditions` in outward-rounded interval arithmetic),
    all draws in one vectorised evaluation.

    Parameters
    ----------
    design : Design
        The nominal design; every vehicle flies its gains.
    draws : int
        Vehicles to draw.
    seed : int
        Of the random generator (numpy's default).
    u_ratio : float
        The speed (U/U0).
    coefficients, scale, bands
        The box, as in :func:`robust_interval`.

    Returns
    -------
    SampledShare
    """
    from workbench.model.loop import Loop

    names, lo, hi = _box(design, coefficients, scale, bands)
    mu = np.random.default_rng(seed).uniform(lo[:, None], hi[:, None], (len(names), int(draws)))
    pc = pencil_pieces(Loop.of(design), names).at(float(u_ratio))
    u = Interval.of(np.full(int(draws), float(u_ratio)))
    conds = [c.value if isinstance(c, Dual) else c for c in conditions(charpoly(pc, u, [Interval.of(m) for m in mu]))]
    good = np.all([c.lo > 0 for c in conds], axis=0)
    bad = np.any([c.hi < 0 for c in conds], axis=0)
    return SampledShare(design=design.name, u_ratio=float(u_ratio), draws=int(draws), stable=int(good.sum()),
                        unstable=int(bad.sum()), undecided=int(draws - good.sum() - bad.sum()),
                        box=tuple((k, float(a), float(b)) for k, a, b in zip(names, lo, hi, strict=True)), seed=seed)


def robust_interval(design: Design, *, coefficients=None, scale: float = 1.0, u_ratio_range=None,
                    max_cells: int = 200_000, gap: float = 0.0005, decay: float = 0.0,
                    decay_per_u: bool = False, bands: dict | None = None) -> RobustStability:
    """The speed interval around U0 on which every vehicle of the coefficient box is stable.

    The box: each banded coefficient of the vehicle file (or ``coefficients``) times a
    multiplier in [1 - scale band, 1 + scale band], independently; x_G fixed in metres,
    W = m g; every vehicle flies the gains designed for the nominal one.

    Parameters
    ----------
    design : Design
        The nominal design (level flight).
    coefficients : sequence of str, optional
        Band names to vary (default: every coefficient the vehicle file gives a band).
    scale : float
        Multiplies every band (1: the file's bands).
    u_ratio_range : (float, float), optional
        The window in U/U0 (default the design's map range).
    max_cells : int
        The proof's budget of cells per end.
    gap : float
        How far inside the worst end found each proof aims (U/U0).
    decay : float
        Prove instead that every pole has a real part below -decay (1/s; 0: stability).
    decay_per_u : bool
        The decay grows with the speed: decay U/U0 (1/s).
    bands : dict, optional
        Band name -> relative half-width, instead of the vehicle file's (a sweep's own).

    Returns
    -------
    RobustStability
    """
    import time

    from workbench.errors import InputError
    from workbench.linear.crossings import find_crossings
    from workbench.model.loop import Loop

    t0 = time.perf_counter()
    lp = Loop.of(design)
    K = None if lp.schedule is not None else lp.gains  # a schedule: each vehicle flies the design's schedule
    names, box_lo, box_hi = _box(design, coefficients, scale, bands)
    window = tuple(float(x) for x in (u_ratio_range or design.u_ratio_range))
    box = tuple((k, float(a), float(b)) for k, a, b in zip(names, box_lo, box_hi, strict=True))
    if not (np.isfinite(decay) and decay >= 0):
        raise InputError("must be a finite number >= 0 (1/s)", key="decay", value=decay)
    if design.observer is not None:
        raise InputError(f"is beyond the robustness proof: its bound expands det(s E - N) over every permutation "
                         f"of the loop's {design.n_states} states (8 or more with an observer; minutes per cell); "
                         f"remove [observer] to prove the state-feedback loop", source=design.source_of("observer"),
                         key="observer", value=design.observer.type)
    pcs = pencil_pieces(lp, names, decay=decay, decay_per_u=decay_per_u)

    def interval_of(mu):  # a vehicle's interval: exact crossings, or the shifted eigenvalues with a decay
        if decay:
            return _shifted_interval(pcs, mu, window)
        return _vehicle_interval(design, K, names, mu, window)

    if decay:
        nominal = interval_of(np.ones(len(names)))
    else:
        nominal = find_crossings(lp, u_ratio_range=window).stable_interval()
        if nominal is not None:  # an end at the window's edge is the edge
            nominal = (window[0] if nominal[0] is None else nominal[0],
                       window[1] if nominal[1] is None else nominal[1])

    def done(status, **kw):
        return RobustStability(design=design, box=box, u_ratio_range=window, status=status, K=tuple(lp.K),
                               decay=(float(decay), bool(decay_per_u)) if decay else None,
                               nominal_interval=nominal, elapsed_s=round(time.perf_counter() - t0, 3), **kw)

    cells = 0
    # U0 first: the vertices by eigenvalues, then the proof over the box at U0
    V = _vertices(box_lo, box_hi)
    re = pcs.max_real_eigenvalue(np.ones(V.shape[1]), V)
    cand = V[:, [int(np.argmax(re))]] if np.max(re) > 0 else None
    if cand is None:
        s0 = pcs.prove(np.r_[1.0, box_lo], np.r_[1.0, box_hi], max_cells=max_cells)
        cells += s0.cells
        if s0.counterexamples.shape[1]:
            cand = s0.counterexamples[1:]
        elif not s0.complete:
            return done("not_resolved", proven_interval=None, worst_found=None, counterexample=None,
                        worst_vehicles={}, cells=cells, reason=f"the proof at U0 did not finish in {max_cells} cells")
    if cand is not None:
        cex = _counterexample(pcs.at(1.0), names, cand, 1.0)
        return done("not_robust_at_U0", proven_interval=None, worst_found=None, counterexample=cex,
                    worst_vehicles={}, cells=cells)
    worst = _Worst(lo=window[0], lo_mu=None, hi=window[1], hi_mu=None)
    if nominal is not None:
        worst.offer(nominal, np.ones(len(names)))
    _search(interval_of, pcs, box_lo, box_hi, window, worst)
    proven = []
    for side in (1, -1):
        to, n = _prove_side(pcs, side, worst, window, box_lo, box_hi, gap, max_cells, interval_of)
        proven.append(to)
        cells += n
    wv = {}
    for end, mu in (("lower", worst.lo_mu), ("upper", worst.hi_mu)):
        if mu is not None and not np.all(mu == 1.0):
            wv[end] = {k: float(x) for k, x in zip(names, mu, strict=True)}
    return done("proven", proven_interval=(proven[1], proven[0]), worst_found=(worst.lo, worst.hi),
                counterexample=None, worst_vehicles=wv, cells=cells)


def _prove_side(pcs: PencilPieces, side: int, worst: _Worst, window, box_lo, box_hi, gap: float, max_cells: int,
                interval_of) -> tuple[float, int]:
    """Prove one side from U0 toward the worst end found (``gap`` inside it); a
    counterexample the search missed moves that end, and the proof runs again.
    Returns (how far it is proven in U/U0, cells bounded)."""
    cells = 0
    for _ in range(4):
        end = worst.hi if side > 0 else worst.lo
        edge = end == (window[1] if side > 0 else window[0])
        target = end if edge else (end - gap if side > 0 else end + gap)
        target = max(target, 1.0) if side > 0 else min(target, 1.0)
        lo = np.r_[1.0 if side > 0 else target, box_lo]
        hi = np.r_[target if side > 0 else 1.0, box_hi]
        s = pcs.prove(lo, hi, side=side, max_cells=max_cells)
        cells += s.cells
        if not s.counterexamples.shape[1]:
            break
        for x in s.counterexamples.T[:8]:
            iv = interval_of(x[1:])
            if iv is not None:
                worst.offer(iv, x[1:])
    return s.proven_to, cells


def _counterexample(pc: Pencil, names, mu: np.ndarray, u: float) -> dict:
    """The most unstable of the candidate vehicles ``mu`` (d, c) at U/U0 = u, checked by
    eigenvalues and by the rigorous conditions."""
    mu = np.asarray(mu, dtype=float).reshape(len(names), -1)
    re = max_real_eigenvalue(pc, np.full(mu.shape[1], u), mu)
    j = int(np.argmax(re))
    x = mu[:, j]
    pts = [Dual(Interval.of(np.array([u])))] + [Dual(Interval.of(np.array([v]))) for v in x]
    neg = any(float(c.value.hi[0]) < 0 for c in conditions(charpoly(pc, pts[0], pts[1:])))
    E, N = matrices(pc, np.array([u]), x[:, None])
    ev = np.linalg.eigvals(np.linalg.solve(E[0], N[0]))
    ev = ev[np.lexsort((-ev.imag, -ev.real))]
    return {"multipliers": {k: float(v) for k, v in zip(names, x, strict=True)}, "u_ratio": float(u),
            "max_real_eig": float(re[j]), "verified": bool(neg and re[j] > 0),
            "eigenvalues": [{"re": float(e.real), "im": float(e.imag)} for e in ev]}
