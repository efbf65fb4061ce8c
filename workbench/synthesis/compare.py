"""Design comparison: overlaid maps and a table of the numbers that matter."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench._checks import checked, designs, flag, grid_or_flag, integer, optional
from workbench._format import complex_text
from workbench.bifurcation.maps import bifurcation_map
from workbench.bifurcation.normal_form import with_normal_forms
from workbench.linear.crossings import find_crossings
from workbench.linear.maps import BifurcationMap
from workbench.model.design import Design

__all__ = ["DesignSummary", "Comparison", "compare", "summarize"]

from workbench.constants import OFFSET_FRACTION_OF_WEIGHT, REGION_GRID_COARSE, RUN_DURATION, STANDARD_DISTURBANCE


@dataclass(frozen=True)
class DesignSummary:
    """The comparison row of one design."""

    name: str
    source: str
    K: tuple
    nominal_poles: tuple
    stable_interval: tuple | None  # None: unstable at U0 or not resolved (see stability_reason)
    region_I_fraction: float
    bounds: tuple
    peak_deflection_deg: float
    stability_status: str = "stable"
    stability_reason: str | None = None
    controller_type: str = "pole_placement"
    peak_depth_error: float = float("nan")  # m, linear, for the standard disturbance
    steady_depth_error: float = float("nan")  # m, under a heave force of 1 % of the weight
    offset_force: float = float("nan")  # N
    tolerance: dict | None = None  # the disturbance tolerance (None: not computed)
    response: tuple | None = None  # (t s, theta deg, z m, delta deg) after the standard disturbance, linear, at U0
    margins: dict | None = None  # the upper and lower ends' distance from U0, percent
    robust: dict | None = None  # the robustness proof over the coefficient bands (None: not computed)
    envelope: dict | None = None  # across the speed envelope (None: not computed)
    loop_margins: dict | None = None  # at the plane input: at U0, the worst over the interval, the dips

    def to_dict(self) -> dict:
        return {"name": self.name, "source": self.source, "K": list(self.K),
                "nominal_poles": [{"re": p.real, "im": p.imag} for p in self.nominal_poles],
                "stable_interval": None if self.stable_interval is None else list(self.stable_interval),
                "stable_interval_status": self.stability_status,
                "stable_interval_reason": self.stability_reason,
                "region_I_fraction": _num(self.region_I_fraction), "bounding_crossings": list(self.bounds),
                "peak_deflection_deg": _num(self.peak_deflection_deg),
                "controller_type": self.controller_type,
                "margins_pct": self.margins,
                "peak_depth_error": _num(self.peak_depth_error),
                "steady_depth_error": _num(self.steady_depth_error),
                "offset_force": _num(self.offset_force), "tolerance": self.tolerance, "robust": self.robust,
                "envelope": self.envelope, "loop_margins": self.loop_margins}


def _num(v):
    return float(v) if np.isfinite(v) else None


#: Speeds of ``compare --tolerance`` (besides U0), clustered toward each end.
COMPARE_TOLERANCE_SPEEDS = 8


def summarize(design: Design, bmap: BifurcationMap | None, *, tolerance: bool = False, robust: bool = False,
              envelope: bool = False) -> DesignSummary:
    """The comparison row of one design.

    With ``tolerance``, also the smallest pitch and heave disturbance not rejected over its
    stable speeds (:func:`workbench.timedomain.tolerance.disturbance_tolerance`, U0 and
    ``COMPARE_TOLERANCE_SPEEDS`` speeds clustered toward the ends of the stable ranges, no
    cycle continuation: a few seconds per design).

    Parameters
    ----------
    design : Design
        The design.
    bmap : BifurcationMap or None
        Its map (gives the region I fraction); None for a gain schedule, whose family
        over T_C' is not defined.
    tolerance : bool
        Also the disturbance tolerance.
    robust : bool
        Also the robustness proof over the vehicle file's coefficient bands
        (:func:`workbench.linear.robust.robust_interval`: seconds).
    envelope : bool
        Also :func:`envelope_summary` (decay and simulated disturbances across the speed
        envelope, and a speed ramp).

    Returns
    -------
    DesignSummary
        Stable interval, margins, poles, gains, peak plane angle, steady depth error and
        region I fraction.
    """
    from workbench.linear.responses import peak_response, steady_depth_offset
    from workbench.model.dynamics import reduced_model
    from workbench.model.loop import Loop

    lp = Loop.of(design)
    K = np.array(lp.K)  # a schedule's gains at U0: the responses below are at U0
    poles = lp.nominal_poles()
    cs, nfs = with_normal_forms(find_crossings(lp))
    iv = cs.stable_interval()
    lo, hi = (None, None) if iv is None else iv
    bounds = []
    for c in cs.crossings:
        if iv is not None and c.u_ratio in (lo, hi):
            bounds.append({"u_ratio": c.u_ratio, "side": "lower" if c.u_ratio == lo else "upper",
                           "kind": c.kind, "criticality": c.criticality, "l1": c.l1, "d2": c.d2})
    from workbench.linear.responses import linear_response

    peak = peak_response(design, K, STANDARD_DISTURBANCE)
    lr = linear_response(design, K, STANDARD_DISTURBANCE, n=800)
    response = None if lr is None else (lr[0], np.degrees(lr[1][0]), lr[1][3], np.degrees(lr[2]))
    force = OFFSET_FRACTION_OF_WEIGHT * reduced_model(design).W
    frac = float("nan") if bmap is None else bmap.region_I_fraction()
    tol = None
    if tolerance and iv is not None:
        from workbench.timedomain.tolerance import disturbance_tolerance

        t = disturbance_tolerance(design, n_speeds=COMPARE_TOLERANCE_SPEEDS, duration=RUN_DURATION, cycles=False,
                                  K=None if lp.schedule is not None else K)  # a schedule flies its own gains
        tol = {**t.smallest(), "speeds": [p.u_ratio for p in t.points], "duration": t.duration}
    rob = _robust(design) if robust else None
    from workbench.linear.loop_margins import loop_margins

    lm = loop_margins(design).to_dict()
    lmd = {k: lm[k] for k in ("at_U0", "worst", "dips", "worst_over", "units")}
    return DesignSummary(name=design.name, source=design.source, K=tuple(float(k) for k in K), robust=rob,
                         loop_margins=lmd,
                         envelope=envelope_summary(design) if envelope else None,
                         nominal_poles=tuple(complex(p) for p in poles),
                         stable_interval=iv, stability_status=cs.stability.status,
                         stability_reason=cs.stability.reason, region_I_fraction=frac, bounds=tuple(bounds),
                         peak_deflection_deg=float(np.degrees(peak[0])), controller_type=design.controller_type,
                         peak_depth_error=peak[1], steady_depth_error=steady_depth_offset(design, K, force),
                         offset_force=force, tolerance=tol, response=response,
                         margins=None if iv is None else {"below_pct": None if iv[0] is None else 100 * (1 - iv[0]),
                                                          "above_pct": None if iv[1] is None else 100 * (iv[1] - 1)})


#: The speeds (U/U0) and the ramp of ``compare --envelope``.
ENVELOPE_SPEEDS = (0.35, 0.5, 1.0, 1.5, 2.0)
ENVELOPE_RAMP = "0.35:2.0:0.05,0.35:0.05"


def envelope_summary(design: Design, speeds=ENVELOPE_SPEEDS, ramp: str = ENVELOPE_RAMP) -> dict:
    """The design across the speed envelope: at each speed the slowest decay (1/s, from
    the eigenvalues with the gains of that speed) and the standard heave disturbance
    (0.03 m/s) simulated by the nonlinear model (outcome, largest plane angle in deg and
    depth error in m); and a speed ramp flown (:func:`~workbench.timedomain.profile.fly_profile`).

    Parameters
    ----------
    design : Design
        The design (fixed or scheduled gains).
    speeds : sequence of float
        U/U0.
    ramp : str
        The speed profile flown.

    Returns
    -------
    dict
        {"speeds": [{"u_ratio", "decay", "outcome", "peak_deflection_deg", "peak_depth_error"}],
        "ramp": {"profile", "outcome", "extremes"}}
    """
    from workbench.linear.eigen import closed_loop_eigenvalues
    from workbench.timedomain.profile import fly_profile
    from workbench.timedomain.simulate import simulate

    rows = []
    worst = envelope_worst(design, (min(speeds), max(speeds)))
    for u in speeds:
        decay = -float(np.max(closed_loop_eigenvalues(design, float(u)).real))
        s = simulate(design, float(u), duration=RUN_DURATION, shorten=True)
        rows.append({"u_ratio": float(u), "decay": decay, "outcome": s.outcome,
                     "peak_deflection_deg": float(np.degrees(np.max(np.abs(s.delta)))),
                     "peak_depth_error": float(np.max(np.abs(s.x[3])))})
    r = fly_profile(design, ramp, hold=600.0, sample_dt=1.0)
    return {"speeds": rows, "ramp": {"profile": ramp, "outcome": r.outcome, "extremes": r.extremes(),
                                     "departure": r.departure}, "worst": worst,
            "units": "u_ratio U/U0; decay 1/s (> 0 stable); damping ratio; deflection deg; depth error m"}


#: Speeds of the envelope's worst decay and damping: Chebyshev points (clustered toward
#: both ends), the design speed and the table's speeds.
ENVELOPE_WORST_POINTS = 161


def envelope_worst(design: Design, envelope: tuple[float, float]) -> dict:
    """The slowest decay and the smallest damping ratio over the envelope, from the
    eigenvalues with each speed's own gains.

    Parameters
    ----------
    design : Design
        The design (fixed or scheduled gains).
    envelope : (float, float)
        U/U0.

    Returns
    -------
    dict
        {"decay" (1/s; the largest real part negated), "decay_at", "damping" (the
        smallest -Re/|lambda| of a complex pair; null without one), "damping_at" (U/U0),
        "over": {"u_ratio", "points", "spacing"}}.
    """
    from workbench.linear.eigen import closed_loop_eigenvalues

    lo, hi = envelope
    x = 0.5 - 0.5 * np.cos(np.linspace(0.0, np.pi, ENVELOPE_WORST_POINTS))
    u = np.unique(np.r_[lo + (hi - lo) * x, [1.0] if lo <= 1.0 <= hi else [], ENVELOPE_SPEEDS])
    u = u[(u >= lo) & (u <= hi)]
    ev = closed_loop_eigenvalues(design, u)
    decay = -np.max(ev.real, axis=1)
    zeta = np.where(np.abs(ev.imag) > 0, -ev.real / np.maximum(np.abs(ev), 1e-300), np.inf).min(axis=1)
    i, j = int(np.argmin(decay)), int(np.argmin(zeta))
    return {"decay": float(decay[i]), "decay_at": float(u[i]),
            "damping": float(zeta[j]) if np.isfinite(zeta[j]) else None,
            "damping_at": float(u[j]) if np.isfinite(zeta[j]) else None,
            "over": {"u_ratio": [float(lo), float(hi)], "points": int(len(u)),
                     "spacing": "Chebyshev, clustered toward both ends; U0 and the table's speeds included"}}


def _robust(design: Design) -> dict:
    """The proof's answer for a summary: status, proven interval, worst found, gap (or why none)."""
    from workbench.errors import InputError
    from workbench.linear.robust import robust_interval

    try:
        r = robust_interval(design).to_dict()
    except InputError as e:
        return {"status": "no_proof", "reason": str(e)}
    return {k: r[k] for k in ("status", "proven_interval", "worst_found", "gap", "counterexample", "box")}


@dataclass(frozen=True)
class Comparison:
    designs: tuple
    maps: tuple
    summaries: tuple

    def to_dict(self) -> dict:
        return {"designs": [d.to_dict() for d in self.designs],
                "summaries": [s.to_dict() for s in self.summaries],
                "maps": [None if m is None else m.to_dict() for m in self.maps]}

    def text(self) -> str:
        rows = []
        for s in self.summaries:
            crit = ", ".join(f"{b['side']} {b['kind']} ({b['criticality'] or '-'})" for b in s.bounds)
            poles = ", ".join(complex_text(p, 3) for p in s.nominal_poles)
            rows.append(f"{s.name} ({s.source}), {s.controller_type.replace('_', ' ')}\n"
                        f"  K = [{', '.join(f'{k:.5g}' for k in s.K)}]\n"
                        f"  nominal poles: {poles} 1/s\n"
                        + (f"  no stable interval: {s.stability_reason}\n" if s.stable_interval is None else
                           f"  stable for U/U0 in [{_f(s.stable_interval[0])}, {_f(s.stable_interval[1])}]; "
                           f"bounded by {crit or 'nothing in range'}\n")
                        + ("  region I: - (no map); " if not np.isfinite(s.region_I_fraction)
                           else f"  region I: {100 * s.region_I_fraction:.1f} % of the map window; ")
                        +
                        f"peak plane deflection for w0 = 0.03 m/s: {s.peak_deflection_deg:.3g} deg\n"
                        f"  peak depth error for w0 = 0.03 m/s: {s.peak_depth_error:.3g} m; standing depth error "
                        f"under a heave force of 1 % of the weight ({s.offset_force:.0f} N): "
                        + (f"{abs(s.steady_depth_error):.2g} m (integral action)" if s.controller_type == "integral"
                           else f"{s.steady_depth_error:.3g} m (no integral action)")
                        + ("" if s.loop_margins is None else "\n  " + _loop_margins_text(s.loop_margins))
                        + ("" if s.tolerance is None else "\n  disturbance " + _tol_text(s.tolerance))
                        + ("" if s.robust is None else "\n  coefficient bands: " + _robust_text(s.robust))
                        + ("" if s.envelope is None else "\n" + _envelope_text(s.envelope)))
        return "\n".join(rows)

    def plot(self, ax=None):
        from workbench.presentation import plots

        return plots.ResultPlot.of(plots.plot_comparison(self, ax=ax))


def _loop_margins_text(m: dict) -> str:
    a = m["at_U0"]
    if a["disk"] is None:
        return "loop margins at the plane input: - (unstable at U0)"
    dips = m["dips"]["disk"]
    dip = "" if not dips else "; disk margin dips to " + ", ".join(
        f"{x['value']:.4f} at U/U0 {x['u_ratio']:.4f}" for x in dips)
    g = "inf" if a["gain_db"] is None else f"{a['gain_db']:.2f} dB"
    p = "inf" if a["phase_deg"] is None else f"{a['phase_deg']:.1f} deg"
    return (f"loop margins at the plane input, at U0: disk {a['disk']:.3f} ({a['disk_gain_db']:.2f} dB, "
            f"{a['disk_phase_deg']:.1f} deg); gain {g}, phase {p}{dip}")


def _f(v):
    return "-" if v is None else f"{v:.4f}"


def _robust_text(r: dict) -> str:
    if r["status"] == "proven":
        (a, b), (c, d) = r["proven_interval"], r["worst_found"]
        return f"every vehicle of the box stable for U/U0 in [{a:.4f}, {b:.4f}] (proven; found unstable beyond " \
               f"[{c:.4f}, {d:.4f}])"
    if r["status"] == "not_robust_at_U0":
        return "not robust at U0 (a vehicle of the box is unstable there)"
    return r.get("reason") or r["status"].replace("_", " ")


def _envelope_text(e: dict) -> str:
    cells = [f"{r['u_ratio']:g}: decay {r['decay']:.3g} 1/s, {r['outcome'].replace('_', ' ')}, plane "
             f"{r['peak_deflection_deg']:.3g} deg" for r in e["speeds"]]
    rp, w = e["ramp"], e["worst"]
    damp = "no complex pair" if w["damping"] is None else f"{w['damping']:.3g} at {w['damping_at']:.4g}"
    return ("  across the envelope (U/U0): " + "; ".join(cells)
            + f"\n  over U/U0 {w['over']['u_ratio'][0]:g}-{w['over']['u_ratio'][1]:g} ({w['over']['points']} speeds, "
              f"clustered toward the ends, U0 included): slowest decay {w['decay']:.3g} 1/s at "
              f"{w['decay_at']:.4g}, smallest damping {damp}"
            + f"\n  ramp {rp['profile']} (m/s^2): {rp['outcome'].replace('_', ' ')}"
            + (f" ({rp['departure']})" if rp["departure"] else f", depth error up to {rp['extremes']['z_m']:.3g} m"))


def _tol_text(t: dict) -> str:
    from workbench.timedomain.tolerance import smallest_text

    if t.get("status") == "not_computed":
        return f"tolerance: not computed ({t['reason']})"
    return smallest_text(t)


@checked(designs=designs, levels=optional(integer(2, 20000)), regions=grid_or_flag, tolerance=flag, robust=flag,
         envelope=flag)
def compare(designs, *, levels: int | None = None, regions=REGION_GRID_COARSE, tolerance: bool = False,
            robust: bool = False, envelope: bool = False, progress=None) -> Comparison:
    """Maps and summaries of several designs (in the first design's map window).

    Parameters
    ----------
    designs : sequence of Design
        The designs, the first giving the window.
    levels : int, optional
        T_C' levels of each map (default: the first design's).
    regions : (n_T, n_u) or False
        The region grid of each map (its region I fraction is in the summary).
    tolerance : bool
        Also each design's disturbance tolerance (nonlinear ensembles; seconds each).
    robust : bool
        Also each design's robustness proof over its coefficient bands (seconds each).
    envelope : bool
        Also each design across the speed envelope (:func:`envelope_summary`).
    progress : workbench.progress.Progress, optional
        Told of each design as it is summarised.

    Returns
    -------
    Comparison
        The maps and one :class:`DesignSummary` per design.
    """
    designs = tuple(designs)
    d0 = designs[0]
    maps = tuple(bifurcation_map(d, levels=levels, T_C_range=d0.T_C_range, u_ratio_range=d0.u_ratio_range,
                                 regions=regions) for d in designs)
    if progress is not None:
        progress.begin(len(designs), "designs")
    summaries = []
    for d, m in zip(designs, maps, strict=True):
        if progress is not None:
            progress.step(d.name + (" (tolerance)" if tolerance else ""))
        summaries.append(summarize(d, m, tolerance=tolerance, robust=robust, envelope=envelope))
    return Comparison(designs=designs, maps=maps, summaries=tuple(summaries))
