"""The disturbance a boat survives: the seed paper's *dynamic* loss of stability (issue 9).

Near a subcritical boundary the level flight is linearly stable, yet a large enough
disturbance throws the boat onto a large oscillation or into a departure.  Along
U/U0 (inside the stable ranges at the design T_C'), this module finds

- the smallest initial pitch theta0 (deg; w = q = z = 0), of either sign, and
- the smallest initial heave velocity w0 (m/s; theta = q = z = 0), of either sign,

that is not rejected (the run departs, or is captured by a cycle, instead of returning
to level flight), by simulating a grid of disturbances at every speed at once
(:mod:`.ensemble`) and refining, on a finer grid in one more run, between the largest rejected and the smallest not
rejected one; and the amplitude of the smallest unstable cycle there (from the
continued branches, :mod:`.cycles`), which bounds the basin of the level flight.
Runs last ``duration`` seconds (2000 by default); a motion still decaying more slowly
than by half in the last 400 s counts as not rejected, which errs on the safe side.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench._checks import (
    T_C_PRIME,
    checked,
    design_or_loop,
    finite_array,
    flag,
    gains,
    integer,
    optional,
    real,
)
from workbench.constants import SIMULATION_DURATION
from workbench.errors import InputError
from workbench.linear.crossings import find_crossings
from workbench.model.design import Design
from workbench.numerics.ensemble import integrate_ensemble, stable_step

__all__ = ["TolerancePoint", "DisturbanceTolerance", "disturbance_tolerance", "tolerance_speeds", "smallest_text"]

THETA_GRID_DEG = np.array([0.25, 0.5, 1, 2, 3, 5, 7.5, 10, 15, 20, 30, 45, 60, 80])
# the work of the ensemble: RK4 steps per run (every run of a stage advances together).
# The baseline needs 9,700 (8000 s at 0.83 s); 100,000 is about two minutes of this VM
MAX_STEPS = 100_000
W_GRID = np.array([0.01, 0.02, 0.03, 0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 5.0])


def tolerance_speeds(ranges, n_speeds: int, *, include=(1.0,)) -> np.ndarray:
    """The speeds at which a tolerance is computed: in each stable range (a, b), points
    clustered toward both ends (Chebyshev points of the second kind, ends excluded; the
    ranges share ``n_speeds`` by length, at least 1 each), plus every value of
    ``include`` (U0) that lies inside a range.

    Parameters
    ----------
    ranges : sequence of (float, float)
        Stable ranges of U/U0.
    n_speeds : int
        Interior points over all ranges (before ``include`` is added).
    include : sequence of float
        U/U0 values always sampled when inside a range (default: U0 itself).

    Returns
    -------
    numpy.ndarray
        Sorted, distinct U/U0 values strictly inside the ranges.
    """
    ranges = [(float(a), float(b)) for a, b in ranges if b - a > 1e-3]
    if not ranges:
        return np.zeros(0)
    span = sum(b - a for a, b in ranges)
    us = []
    for a, b in ranges:
        k = max(1, int(round(n_speeds * (b - a) / span)))
        j = np.arange(1, k + 1)
        us += list(0.5 * (a + b) - 0.5 * (b - a) * np.cos(np.pi * j / (k + 1)))
    us += [x for x in include if any(a < x < b for a, b in ranges)]
    return np.unique(np.round(np.array(us), 12))


@dataclass(frozen=True)
class TolerancePoint:
    """At one speed: the smallest pitch (deg) and heave (m/s) disturbance not rejected
    (None: every one up to the search limit is rejected), and the smallest unstable
    cycle's pitch amplitude (deg; None: no unstable cycle at this speed).

    ``at_boundary``: the point is an end of a stable range where the equilibrium loses
    stability (a crossing, not the window's edge): there the tolerance is exactly 0,
    without a simulation."""

    u_ratio: float
    theta_deg: float | None
    w: float | None
    unstable_cycle_theta_deg: float | None
    at_boundary: bool = False

    def to_dict(self) -> dict:
        return {"u_ratio": self.u_ratio, "theta_deg": self.theta_deg, "w": self.w,
                "unstable_cycle_theta_deg": self.unstable_cycle_theta_deg, "at_boundary": self.at_boundary}


@dataclass(frozen=True)
class DisturbanceTolerance:
    """The tolerance along U/U0 (:func:`disturbance_tolerance`).

    ``duration`` is the length of the runs actually made (s): the requested one,
    lengthened (up to 4x) so that the slowest linear mode decays by e^5;
    ``requested_duration`` is the one asked for."""

    design: Design
    T_C: float
    points: tuple
    duration: float
    limits: dict
    requested_duration: float | None = None

    def to_dict(self) -> dict:
        return {"design": self.design.to_dict(), "T_C": self.T_C,
                "points": [p.to_dict() for p in self.points], "duration": self.duration,
                "requested_duration": self.requested_duration, "search_limits": self.limits,
                "smallest": self.smallest(),
                "units": "u_ratio U/U0; theta_deg deg; w m/s; duration s"}

    def _runs_text(self) -> str:
        req = self.requested_duration
        if req is None or req == self.duration:
            return f"runs of {self.duration:g} s"
        return f"runs of {self.duration:g} s: {req:g} s asked, lengthened so the slowest mode decays by e^5"

    def text(self) -> str:
        f = lambda v, spec: "none up to the limit" if v is None else format(v, spec)  # noqa: E731
        lines = [f"{self.design.name}: the smallest disturbance not rejected at T_C' = {self.T_C:g}"
                 f" ({self._runs_text()})",
                 f"{'U/U0':>8} {'U (m/s)':>8} {'pitch (deg)':>20} {'heave (m/s)':>20} {'unstable cycle (deg)':>21}"]
        for p in self.points:
            mark = "  (stability boundary: 0 exactly)" if p.at_boundary else ""
            lines.append(f"{p.u_ratio:8.4f} {p.u_ratio * self.design.U0:8.3f} {f(p.theta_deg, '.3g'):>20} "
                         f"{f(p.w, '.3g'):>20} {f(p.unstable_cycle_theta_deg, '.3g'):>21}{mark}")
        if not self.points:
            lines.append("  no speed in the window where the level flight is linearly stable")
        else:
            lines.append(smallest_text(self.smallest()))
        return "\n".join(lines)

    def smallest(self) -> dict:
        """The smallest pitch (deg) and heave (m/s) disturbance not rejected over the
        simulated speeds (the boundary points, where it is 0, left out), where (U/U0),
        the values at U0, and over which speeds it was taken; None where every one up to
        ``limits`` is rejected."""
        inner = [p for p in self.points if not p.at_boundary]
        th = [(p.theta_deg, p.u_ratio) for p in inner if p.theta_deg is not None]
        ww = [(p.w, p.u_ratio) for p in inner if p.w is not None]
        at0 = next((p for p in inner if abs(p.u_ratio - 1.0) < 1e-12), None)
        us = [p.u_ratio for p in inner]
        return {"min_theta_deg": min(th)[0] if th else None, "at_u_ratio_theta": min(th)[1] if th else None,
                "min_w": min(ww)[0] if ww else None, "at_u_ratio_w": min(ww)[1] if ww else None,
                "at_U0_theta_deg": None if at0 is None else at0.theta_deg,
                "at_U0_w": None if at0 is None else at0.w, "U0_sampled": at0 is not None,
                "n_speeds": len(inner), "over_u_ratio": [min(us), max(us)] if us else None,
                "boundaries": [p.u_ratio for p in self.points if p.at_boundary],
                "limits": self.limits}

    def plot(self, ax=None):
        from workbench.presentation import plots

        return plots.ResultPlot.of(plots.plot_tolerance(self, ax=ax))


def _slowest_rate(field, u: float) -> float:
    """-max Re(lambda) (1/s) of the linearisation at x = 0: > 0 where stable."""
    return float(-np.max(np.linalg.eigvals(field.jac(np.zeros((field.n, 1)), u)[0]).real))


def _smallest_not_rejected(field, u: np.ndarray, sigma: np.ndarray, searches, duration: float,
                           rounds: int = 6, progress=None) -> list:
    """For every search (grid, state index) and every speed u[i]: the smallest
    |disturbance| of that state (either sign) not rejected, or None (every one in the
    grid is rejected).  All searches, speeds, signs and disturbances are one ensemble;
    so is each round of the bisection (the cost of a round is the number of steps, not
    the number of runs)."""
    nu = len(u)
    cols, meta = [], []  # meta: (search, speed, sign, grid index)
    for k, (grid, which) in enumerate(searches):
        for i in range(nu):
            for s, sign in enumerate((1.0, -1.0)):
                for j, g in enumerate(grid):
                    x = np.zeros(field.n)
                    x[which] = sign * g
                    cols.append(x)
                    meta.append((k, i, s, j))
    meta = np.array(meta)
    if progress is not None:
        progress.step(f"{len(cols)} runs of {duration:g} s")
    ok = integrate_ensemble(field, np.array(cols).T, u[meta[:, 1]], duration).returned(sigma[meta[:, 1]])
    lo = np.zeros((len(searches), nu, 2))
    hi = np.full((len(searches), nu, 2), np.nan)
    for k, (grid, _) in enumerate(searches):
        for i in range(nu):
            for s in range(2):
                sel = (meta[:, 0] == k) & (meta[:, 1] == i) & (meta[:, 2] == s)
                bad = np.nonzero(~ok[sel])[0]
                if len(bad):
                    j = bad[0]
                    hi[k, i, s], lo[k, i, s] = grid[j], (grid[j - 1] if j > 0 else 0.0)
    kk, ii, ss = np.nonzero(np.isfinite(hi))
    if len(ii) and rounds > 0:
        # the bracket [lo, hi] of each search cut into 2^rounds parts in one ensemble:
        # the same points as ``rounds`` bisections reach (the same answer where the
        # outcome is monotone in the disturbance, the smaller one where it is not), in
        # one run instead of ``rounds`` runs one after the other
        which = np.array([searches[k][1] for k in kk], dtype=int)
        m = 2 ** rounds
        frac = np.arange(1, m) / m
        pts = lo[kk, ii, ss][:, None] + frac[None, :] * (hi[kk, ii, ss] - lo[kk, ii, ss])[:, None]
        n_b = len(ii)
        if progress is not None:
            progress.step(f"refining: {n_b * (m - 1)} runs")
        X0 = np.zeros((field.n, n_b * (m - 1)))
        col = np.arange(n_b * (m - 1))
        X0[np.repeat(which, m - 1), col] = (pts * np.where(ss == 0, 1.0, -1.0)[:, None]).ravel()
        r = integrate_ensemble(field, X0, np.repeat(u[ii], m - 1), duration).returned(
            np.repeat(sigma[ii], m - 1)).reshape(n_b, m - 1)
        first_bad = np.where(~r.all(axis=1), np.argmax(~r, axis=1), m - 1)  # m - 1: hi itself
        grid = np.concatenate([pts, hi[kk, ii, ss][:, None]], axis=1)
        hi[kk, ii, ss] = grid[np.arange(n_b), first_bad]
    out = []
    for k in range(len(searches)):
        row = []
        for i in range(nu):
            h = hi[k, i][np.isfinite(hi[k, i])]
            row.append(float(h.min()) if len(h) else None)
        out.append(row)
    return out


@checked(design=design_or_loop, T_C=optional(T_C_PRIME), n_speeds=integer(1, 200),
         duration=real(0.0, 20000.0, lo_open=True, unit='s'), cycles=flag, K=optional(gains()),
         u_ratios=optional(finite_array(lo=0.0, lo_open=True, hi=10.0)), rounds=integer(0, 12))
def disturbance_tolerance(design: Design, T_C: float | None = None, *, n_speeds: int = 12,
                          duration: float = SIMULATION_DURATION, cycles: bool = True, K=None,
                          u_ratios=None, rounds: int = 6, branches=None, progress=None) -> DisturbanceTolerance:
    """The disturbance tolerance along U/U0 at T_C' (see the module docstring).

    Parameters
    ----------
    design : Design
        The design.
    T_C : float, optional
        T_C' of the design's controller family instead of its own gains.
    n_speeds : int
        Speeds sampled across the stable ranges of U/U0, clustered toward their ends
        (:func:`tolerance_speeds`); U0 is always added when it is stable, and each end
        that is a crossing gets its exact value 0.
    duration : float
        Length of each run (s).
    cycles : bool
        Also give the smallest unstable cycle's amplitude (continuation).
    u_ratios : array_like, optional
        Speeds to use instead (those outside the stable ranges are dropped; no
        boundary points are added).
    branches : CycleBranches, optional
        The design's cycle branches at this T_C' (continued to at least 80 deg), if
        already computed.
    K : array_like (4,), optional
        Explicit gains (delta = -K x, SI) instead of the design's.
    rounds : int
        Refinement between the grid's largest rejected and smallest not rejected
        disturbance: the bracket is cut into 2^rounds parts, all run in one ensemble
        (the points that many bisections reach).
    progress : workbench.progress.Progress, optional
        Told of each stage (the grid's runs, the refinement, the cycles).

    Returns
    -------
    DisturbanceTolerance
        At each speed, the smallest pitch (deg) and heave (m/s) disturbance not rejected
        and the smallest unstable cycle's amplitude.
    """
    from workbench.model.loop import as_loop
    from workbench.model.vectorfield import dive_plane_field

    lp = as_loop(design, T_C, K)  # a schedule's field flies the gains of each speed
    design = lp.design
    cs = find_crossings(lp)
    field = dive_plane_field(lp, rate="exact")  # simulations: the rate limit clipped exactly
    ranges = [r for r in cs.stable_ranges if r[1] - r[0] > 1e-3]
    u = tolerance_speeds(ranges, n_speeds)
    if u_ratios is not None:
        u = np.array([x for x in np.atleast_1d(np.asarray(u_ratios, dtype=float))
                      if any(a < x < b for a, b in ranges)])
    # the ends of the stable ranges that are crossings (not the window's edges): there
    # the equilibrium is not asymptotically stable, and the tolerance is 0 exactly
    crossing_u = np.array([c.u_ratio for c in cs.crossings])
    ends = [] if u_ratios is not None else sorted(
        {e for r in ranges for e in r if len(crossing_u) and np.min(np.abs(crossing_u - e)) < 1e-9})
    requested = duration
    th, ww = [], []
    if progress is not None:
        progress.begin(2 + bool(cycles), "tolerance")
    if len(u):
        sigma = np.array([_slowest_rate(field, float(ui)) for ui in u])
        # long enough for the slowest linear mode to decay by e^5 (returning told from
        # captured), within 4 x the requested duration
        D = float(np.clip(5.0 / max(sigma.min(), 1e-12), duration, 4 * duration))
        duration = D
        dt = stable_step(field, u)
        if D / dt > MAX_STEPS:
            raise InputError(
                f"the tolerance runs ({D:g} s at RK4 steps of {dt:.3g} s, set by the fastest closed-loop "
                f"eigenvalue) need {D / dt:.3g} steps, at most {MAX_STEPS:,}: these gains are too fast "
                "for the ensemble; raise T_C'", key="T_C", value=float(cs.T_C))
        th, ww = _smallest_not_rejected(field, u, sigma, [(np.radians(THETA_GRID_DEG), 0), (W_GRID, 1)], D,
                                        rounds=rounds, progress=progress)
    cyc = [None] * len(u)
    if cycles and len(u):
        from workbench.bifurcation.cycles import cycle_branches

        if progress is not None:
            progress.step("unstable cycles")
        cb = branches if branches is not None else cycle_branches(lp, max_amplitude_deg=80.0)
        for i, ui in enumerate(u):
            amps = [p.amplitude["theta_deg"] for b in cb.branches for p in b.at(float(ui)) if not p.stable]
            cyc[i] = min(amps) if amps else None
    pts = [TolerancePoint(u_ratio=float(ui), theta_deg=None if t is None else float(np.degrees(t)),
                          w=w_, unstable_cycle_theta_deg=c)
           for ui, t, w_, c in zip(u, th, ww, cyc, strict=True)]
    pts += [TolerancePoint(u_ratio=float(e), theta_deg=0.0, w=0.0, unstable_cycle_theta_deg=None, at_boundary=True)
            for e in ends]
    return DisturbanceTolerance(design=design, T_C=cs.T_C, points=tuple(sorted(pts, key=lambda p: p.u_ratio)),
                                duration=duration, requested_duration=requested,
                                limits={"theta_deg": float(THETA_GRID_DEG[-1]), "w": float(W_GRID[-1])})


def smallest_text(s: dict) -> str:
    """One sentence for :meth:`DisturbanceTolerance.smallest`: the smallest pitch and
    heave disturbance not rejected, at which speed, over which speeds, and at U0.

    Parameters
    ----------
    s : dict
        The dictionary :meth:`DisturbanceTolerance.smallest` returns.

    Returns
    -------
    str
    """
    if not s.get("n_speeds"):
        return "no speed where the level flight is linearly stable"

    def one(v, at, unit, spec):
        return "none up to the limit" if v is None else f"{v:{spec}} {unit} (at U/U0 {at:.4f})"

    lo, hi = s["over_u_ratio"]
    txt = (f"smallest not rejected: pitch {one(s['min_theta_deg'], s['at_u_ratio_theta'], 'deg', '.3g')}, "
           f"heave {one(s['min_w'], s['at_u_ratio_w'], 'm/s', '.3g')}, over {s['n_speeds']} speeds "
           f"from U/U0 {lo:.4f} to {hi:.4f} clustered toward the ends")
    if s.get("U0_sampled"):
        th = "none up to the limit" if s["at_U0_theta_deg"] is None else f"{s['at_U0_theta_deg']:.3g} deg"
        ww = "none up to the limit" if s["at_U0_w"] is None else f"{s['at_U0_w']:.3g} m/s"
        txt += f"; at U0: pitch {th}, heave {ww}"
    if s.get("boundaries"):
        txt += "; 0 at the stability boundaries U/U0 " + ", ".join(f"{b:.4f}" for b in s["boundaries"])
    return txt
