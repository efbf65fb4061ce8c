"""The seed paper's verification figures for any design, as data.

- :func:`eigen_tables`: Table 1 (eigenvalues at chosen points, predicted and simulated
  period) and Table 2 (eigenvalues at the exact bifurcation nearest each point).
- :func:`amplitude_response`: Fig. 5: equilibria, stable cycles from simulation, stable
  and unstable cycles from the periodic-orbit solver, and the normal-form predictions
  with and without the cross-flow drag.
- Fig. 4 (l1 along the boundaries) is :meth:`BifurcationMap.to_dict` / ``plots.plot_l1``;
  Fig. 6 (root locus in U with break-in points) is :func:`~.eigen.eigen_sweep`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from workbench._checks import T_C_PRIME, checked, flag, instance, integer, is_design, optional, real, real_range
from workbench._format import complex_text
from workbench.bifurcation.normal_form import HopfNormalForm, normal_forms
from workbench.constants import IMAG_ZERO, RUN_DURATION
from workbench.linear.eigen import closed_loop_eigenvalues
from workbench.model.design import Design
from workbench.timedomain.simulate import _extrema, simulate

__all__ = ["TableRow", "EigenTables", "PairComparison", "eigen_tables", "paper_frequency_marks",
           "AmplitudeResponse", "amplitude_response",
           "PAPER_POINTS", "PAPER_TABLE1", "PAPER_TABLE2", "cycling_point"]

#: The seed paper's points a-e of Fig. 2 (U/U0), at its T_C' = 4.75.
PAPER_POINTS = {"a": 0.50, "b": 0.62, "c": 0.94, "d": 1.03, "e": 1.50}

#: The normal-form amplitude laws are drawn up to this pitch amplitude (deg): beyond a
#: few degrees the continued branch, not the law, is the answer (docs/nonlinear.md).
PREDICTION_LIMIT_DEG = 5.0

#: The seed paper's Table 1: eigenvalues (1/s; one of each pair), measured and predicted
#: non-dimensional period T' = T U / L (None: "NA"), as printed.
PAPER_TABLE1 = {
    "a": ((-0.4581, -0.0001, complex(-0.0515, 0.4938)), 4.13, 5.00),
    "b": ((-0.6226, -0.0003, complex(0.0052, 0.4463)), 5.59, 5.62),
    "c": ((-0.5888, -0.0046, complex(0.0067, 0.2983)), 12.86, 12.75),
    "d": ((complex(-0.3000, 0.2889), complex(0.0387, 0.0268)), 80.00, 155.4),
    "e": ((-27.890, -1.7300, complex(0.7100, 4.1700)), None, 1.46),
}
#: Table 2: the exact bifurcation points nearest b, c, d: (U_C/U0, eigenvalues, measured
#: T', predicted T').
PAPER_TABLE2 = {
    "b": (0.61, (-0.6070, -0.0002, complex(0.0, 0.4506)), 6.11, 5.57),
    "c": (0.93, (-0.5710, -0.0054, complex(0.0, 0.2884)), 13.13, 13.18),
    "d": (1.02, (complex(-0.2675, 0.2063), complex(0.0, 0.0558)), 74.93, 74.67),
}


def _critical_pair(ev: np.ndarray) -> complex | None:
    cplx = ev[ev.imag > IMAG_ZERO]
    return complex(cplx[np.argmax(cplx.real)]) if len(cplx) else None


def _oscillation_period(t, theta) -> float | None:
    """Mean spacing of the pitch maxima over the second half of a run (s)."""
    h = len(t) // 2
    ext = _extrema(theta[h:])
    if len(ext) < 3:
        return None
    maxima = ext[np.diff(np.sign(np.diff(theta[h:])))[ext - 1] < 0]
    return float(np.mean(np.diff(t[h:][maxima]))) if len(maxima) >= 2 else None


@dataclass(frozen=True)
class TableRow:
    """One row of Table 1 or Table 2."""

    label: str
    u_ratio: float
    eigenvalues: tuple
    predicted_period: float | None
    predicted_period_nd: float | None
    measured_period: float | None
    outcome: str | None = None
    U: float = 0.0  # the actual speed (m/s), for T' = T U / L
    L: float = 1.0  # the vehicle's length (m)

    @property
    def measured_period_nd(self) -> float | None:
        """The measured period as the paper's T' = T U / L (dimensionless), or None."""
        return None if self.measured_period is None else self.measured_period * self.U / self.L

    def to_dict(self) -> dict:
        return {"label": self.label, "u_ratio": self.u_ratio,
                "eigenvalues": [{"re": e.real, "im": e.imag} for e in self.eigenvalues],
                "predicted_period": self.predicted_period,
                "predicted_period_nd": self.predicted_period_nd,
                "measured_period": self.measured_period, "measured_period_nd": self.measured_period_nd,
                "outcome": self.outcome}


@dataclass(frozen=True)
class PairComparison:
    """The critical pair (the oscillatory pair of largest real part, 1/s) at one of the
    paper's points: the paper's Table 1 and this model's."""

    label: str
    u_ratio: float
    paper_pair: complex | None
    our_pair: complex | None
    paper_stable: bool  #: the paper's pair has a negative real part (or there is none)
    stable: bool  #: every eigenvalue of this model at the point has a negative real part

    @property
    def im_ratio(self) -> float | None:
        """This model's oscillation frequency over the paper's (None without both pairs)."""
        if self.our_pair is None or self.paper_pair is None:
            return None
        return float(np.imag(self.our_pair) / np.imag(self.paper_pair))


def paper_frequency_marks() -> dict:
    """The frequencies of the paper's critical pairs at its points.

    Returns
    -------
    dict
        label -> (U/U0, Im of the paper's critical pair in rad/s), for the points of
        Table 1 that have an oscillatory pair.
    """
    marks = {}
    for label, (evs, _m, _p) in PAPER_TABLE1.items():
        cp = [e for e in evs if np.imag(e) > 0]
        if cp:
            marks[label] = (PAPER_POINTS[label], float(np.imag(max(cp, key=np.real))))
    return marks


@dataclass(frozen=True)
class EigenTables:
    """The Table 1 / Table 2 analogue of a design."""

    design: Design
    T_C: float
    points: tuple[TableRow, ...]
    critical: tuple[TableRow, ...]

    def paper_comparison(self) -> tuple[PairComparison, ...]:
        """The critical pair at each of the paper's Table 1 points, the paper's beside
        this model's (the report's page of differences).

        Returns
        -------
        tuple of PairComparison
            One per row of Table 1 that the paper prints, in the rows' order.
        """
        out = []
        for r in self.points:
            paper = PAPER_TABLE1.get(r.label)
            if paper is None:
                continue
            ours = max((e for e in r.eigenvalues if np.imag(e) > IMAG_ZERO), key=lambda e: np.real(e), default=None)
            theirs = max((e for e in paper[0] if np.imag(e) > 0), key=lambda e: np.real(e), default=None)
            out.append(PairComparison(label=r.label, u_ratio=r.u_ratio, paper_pair=theirs, our_pair=ours,
                                      paper_stable=not (theirs is not None and np.real(theirs) > 0),
                                      stable=all(np.real(e) < 0 for e in r.eigenvalues)))
        return tuple(out)

    def to_dict(self) -> dict:
        return {"design": self.design.to_dict(), "T_C": self.T_C,
                "table1": [r.to_dict() for r in self.points],
                "table2": [r.to_dict() for r in self.critical],
                "notes": "eigenvalues in 1/s; periods in s; *_period_nd = period U / L with the actual U "
                         "(the paper's dimensionless period T'); table2's measured period is simulated at "
                         "the bifurcation's own speed (null for a pitchfork: no oscillation)"}

    def text(self) -> str:
        """The two tables as aligned text, periods as the paper's T' = T U / L (as the
        report's page of tables; seconds are in the JSON)."""
        lines = [f"{self.design.name}, T_C' = {self.T_C:g}; periods as T' = T U / L (dimensionless; "
                 "NA: no oscillation)", "Table 1: eigenvalues at the points"]
        fmt = lambda v: "NA" if v is None else f"{v:.2f}"  # noqa: E731
        for r in self.points:
            ev = ", ".join(complex_text(e, 4, sign=True) for e in r.eigenvalues if e.imag >= 0)
            lines.append(f"  {r.label}  U = {r.u_ratio:.3f} U0  [{ev}]  T' measured {fmt(r.measured_period_nd)}"
                         f", predicted {fmt(r.predicted_period_nd)} ({r.outcome})")
        lines.append("Table 2: eigenvalues at the exact bifurcation nearest each point")
        for r in self.critical:
            ev = ", ".join(complex_text(e, 4, sign=True) for e in r.eigenvalues if e.imag >= 0)
            lines.append(f"  {r.label}  U_C = {r.u_ratio:.4f} U0  [{ev}]  T' measured {fmt(r.measured_period_nd)}"
                         f", predicted {fmt(r.predicted_period_nd)} ({r.outcome})")
        return "\n".join(lines)


@checked(design=is_design, T_C=optional(T_C_PRIME), points=optional(instance('builtins:dict')),
         duration=real(0.0, 20000.0, lo_open=True, unit='s'), simulate_points=flag)
def eigen_tables(design: Design, T_C: float | None = None, points: dict | None = None, *,
                 duration: float = RUN_DURATION, simulate_points: bool = True) -> EigenTables:
    """Eigenvalues, predicted and simulated periods at chosen points and at the exact
    bifurcation points nearest them (the paper's Tables 1 and 2).

    Parameters
    ----------
    design : Design
        The design.
    T_C : float, optional
        T_C' of the design's controller family (default: the design's own gains).
    points : dict, optional
        {label: U/U0} (default: the paper's points a-e).
    duration : float
        Length of each simulation (s).
    simulate_points : bool
        Simulate each point (the measured period).

    Returns
    -------
    EigenTables
        Table 1 (the chosen points) and Table 2 (the bifurcation points): eigenvalues
        (1/s), predicted and measured periods (s).
    """
    cs, nfs = normal_forms(design, T_C=T_C)  # T_C None: the design's own gains
    T_C = design.T_C if T_C is None else T_C
    points = points or PAPER_POINTS
    L = design.vehicle.L
    rows, crit = [], []
    runs_at: dict = {}  # Table 2's runs by speed (several points can share a bifurcation)
    for label, u in points.items():
        ev = closed_loop_eigenvalues(design, u, K=cs.K)
        ev = ev[np.lexsort((ev.imag, ev.real))]
        pair = _critical_pair(ev)
        Tp = 2 * np.pi / pair.imag if pair is not None else None
        meas, outcome = None, None
        if simulate_points:
            sim = simulate(design, u, K=cs.K, duration=duration, max_extend=1.0, shorten=True)
            outcome = sim.outcome
            meas = sim.period or _oscillation_period(sim.t, sim.x[0])
        rows.append(TableRow(label, float(u), tuple(complex(e) for e in ev), Tp,
                             Tp * u * design.U0 / L if Tp else None, meas, outcome, U=u * design.U0, L=L))
        if cs.crossings:  # the nearest bifurcation of any kind (a pitchfork included)
            c = min(cs.crossings, key=lambda c: abs(c.u_ratio - u))
            evc = closed_loop_eigenvalues(design, c.u_ratio, K=cs.K)
            evc = evc[np.lexsort((evc.imag, evc.real))]
            per = c.period if c.kind == "hopf" else None
            meas_c = None  # measured at the bifurcation's own speed: its own run, not Table 1's
            if simulate_points and c.kind == "hopf":
                key = round(c.u_ratio, 12)
                if key not in runs_at:
                    sim = simulate(design, c.u_ratio, K=cs.K, duration=duration, max_extend=1.0, shorten=True)
                    runs_at[key] = sim.period or _oscillation_period(sim.t, sim.x[0])
                meas_c = runs_at[key]
            crit.append(TableRow(label, c.u_ratio, tuple(complex(e) for e in evc), per,
                                 per * c.U / L if per else None, meas_c,
                                 f"{c.criticality or ''} {'Hopf' if c.kind == 'hopf' else c.kind}".strip(),
                                 U=c.U, L=L))
    return EigenTables(design=design, T_C=T_C, points=tuple(rows), critical=tuple(crit))


@dataclass(frozen=True)
class AmplitudeResponse:
    """Data of the paper's Fig. 5 (pitch amplitude, deg, against U/U0)."""

    design: Design
    T_C: float
    equilibria: tuple = ()
    predictions: dict = field(default_factory=dict)
    orbits: tuple = ()
    simulations: tuple = ()
    hopf: tuple = ()
    branches: object = field(default=None, compare=False, repr=False)  # the CycleBranches behind orbits

    def to_dict(self) -> dict:
        from workbench._format import strict_json

        return strict_json({"design": self.design.to_dict(), "T_C": self.T_C,
                      "equilibria": list(self.equilibria), "predictions": self.predictions,
                      "orbits": list(self.orbits), "simulations": list(self.simulations),
                      "hopf": list(self.hopf)})

    def text(self) -> str:
        """What Fig. 5 holds: Hopf points, orbits and simulations, one line each kind."""
        lines = [f"{self.design.name}: amplitude response at T_C' = {self.T_C:g}"]
        for h in self.hopf:
            lines.append(f"  Hopf point at U/U0 = {h['u_ratio']:.5f}, omega {h['omega']:.4g} rad/s, "
                         f"l1 {h['l1']:.3g} ({h['criticality']})")
        if self.orbits:
            amps = [o["theta_deg"] for o in self.orbits if o.get("theta_deg") is not None]
            lines.append(f"  {len(self.orbits)} periodic orbits (continued)"
                         + (f", pitch {min(amps):.3g}-{max(amps):.3g} deg" if amps else ""))
        if self.simulations:
            kinds = sorted({s.get("outcome", "?") for s in self.simulations})
            lines.append(f"  {len(self.simulations)} simulations: " + ", ".join(kinds))
        return "\n".join(lines)

    def plot(self, ax=None):
        from workbench.presentation import plots

        return plots.ResultPlot.of(plots.plot_amplitude_response(self, ax=ax))


@checked(design=is_design, T_C=optional(T_C_PRIME), u_ratio_range=optional(real_range(1e-6, 10.0, 'U/U0')),
         n_sim=integer(0, 200), orbit_steps=integer(0, 200), window=real(0.0, 1.0, lo_open=True, unit='U/U0'),
         duration=real(0.0, 20000.0, lo_open=True, unit='s'))
def amplitude_response(design: Design, T_C: float | None = None, *,
                       u_ratio_range: tuple[float, float] | None = None, n_sim: int = 10,
                       orbit_steps: int = 6, window: float = 0.06, duration: float = 3000.0,
                       branches=None) -> AmplitudeResponse:
    """Fig. 5 for a design: equilibria, predicted, solved and simulated cycles.

    Parameters
    ----------
    design : Design
        The design.
    T_C : float, optional
        T_C' of the design's controller family (default: the design's own gains).
    duration : float
        Length of each simulation (s).
    u_ratio_range : (lo, hi), optional
        Speeds to cover (default: from 0.9 x the first to 1.1 x the last Hopf crossing
        within the design's range).
    n_sim : int
        Number of simulated speeds (0: none).
    branches : CycleBranches, optional
        The design's cycle branches, if already computed (default: continued here to
        80 deg).
    orbit_steps : int
        0: no periodic orbits; otherwise the whole cycle branches from every Hopf
        point (:func:`.cycles.cycle_branches`, collocation and pseudo-arclength).
    window : float
        Half-width (in U/U0) of the normal-form prediction around each Hopf point.

    Returns
    -------
    AmplitudeResponse
        Equilibria, the normal forms' predicted amplitudes, the continued cycle branches
        and the simulated amplitudes (pitch in deg) along U/U0.
    """
    cs, nfs = normal_forms(design, T_C=T_C)  # T_C None: the design's own gains
    T_C = design.T_C if T_C is None else T_C
    hopf_nf: list[HopfNormalForm] = [n for n in nfs if isinstance(n, HopfNormalForm)]
    if u_ratio_range is None:
        if hopf_nf:
            us = [n.crossing.u_ratio for n in hopf_nf]
            u_ratio_range = (max(design.u_ratio_range[0], min(us) - window),
                             min(design.u_ratio_range[1], max(us) + window))
        else:
            u_ratio_range = design.u_ratio_range
    lo, hi = u_ratio_range
    # equilibria: x = 0, stable where all eigenvalues are stable
    u = np.linspace(lo, hi, 400)
    stable = np.all(closed_loop_eigenvalues(design, u, K=cs.K).real < 0, axis=-1)
    segs, start = [], 0
    for i in range(1, len(u) + 1):
        if i == len(u) or stable[i] != stable[start]:
            segs.append({"u_ratio": u[start:i].tolist(), "stable": bool(stable[start])})
            start = i
    preds = {"paper": {"u_ratio": [], "stable": [], "unstable": []},
             "with_drag": {"u_ratio": [], "stable": [], "unstable": []}}
    orbits, hopf_rows = [], []
    for nf in hopf_nf:
        uc = nf.crossing.u_ratio
        if not lo <= uc <= hi:
            continue
        uu = np.linspace(max(lo, uc - window), min(hi, uc + window), 121)
        # a cycle the normal form calls stable is stable only if the equilibrium's other
        # eigenvalues are: where they are not (a real divergence beside), it is unstable
        ev = closed_loop_eigenvalues(design, uc, K=cs.K)
        others_unstable = int(np.sum(ev.real > 1e-7))
        for name, drag in (("paper", False), ("with_drag", True)):
            R = nf.radius(uu, drag=drag)
            th = np.array(nf.amplitudes(R)["theta_deg"], dtype=float)
            th[th > PREDICTION_LIMIT_DEG] = np.nan  # the small-cycle law, not beyond its range
            st, un = th[:, 0], th[:, 1]
            if others_unstable:
                un = np.where(np.isfinite(un), un, st)
                st = np.full_like(st, np.nan)
            preds[name]["u_ratio"] += uu.tolist() + [np.nan]
            preds[name]["stable"] += st.tolist() + [np.nan]
            preds[name]["unstable"] += un.tolist() + [np.nan]
        hopf_rows.append(nf.to_dict())
    if orbit_steps:
        # whole branches from the continuation engine, stable and unstable, through folds
        from workbench.bifurcation.cycles import cycle_branches

        cb = branches if branches is not None else cycle_branches(design, K=cs.K, max_amplitude_deg=80.0)
        for n_b, b in enumerate(cb.branches):
            for p in b.points:
                orbits.append({"branch": n_b, "u_ratio": p.u_ratio, "theta_deg": p.amplitude["theta_deg"],
                               "w": p.amplitude["w"], "z": p.amplitude["z"], "period": p.period,
                               "stable": p.stable})
    sims = []
    for us in (np.linspace(lo, hi, n_sim) if n_sim else []):
        r = simulate(design, us, K=cs.K, duration=duration, shorten=True)
        sims.append({"u_ratio": float(us), "outcome": r.outcome, "theta_deg": r.amplitude["theta_deg"],
                     "period": r.period})
    return AmplitudeResponse(design=design, T_C=T_C, equilibria=tuple(segs), predictions=preds,
                             orbits=tuple(orbits), simulations=tuple(sims), hopf=tuple(hopf_rows),
                             branches=cb if orbit_steps else None)


def cycling_point(design: Design, bmap) -> tuple[float, float] | None:
    """Where a small limit cycle is expected: just past the nearest supercritical Hopf point.

    The point of the map just past the supercritical Hopf point nearest the design
    point, beyond which exactly one oscillatory pair is unstable (a direct eigenvalue
    test, not the map's regions).

    Parameters
    ----------
    design : Design
        The design.
    bmap : BifurcationMap
        Its map, with l1 on the Hopf curves.

    Returns
    -------
    (float, float) or None
        (U/U0, T_C') of the point, or None if the map has no such Hopf point.
    """
    from workbench.linear.eigen import classify_unstable
    from workbench.model.family import family_gains_at

    best = None
    for b in bmap.boundaries:
        if b.kind != "hopf" or b.l1 is None:
            continue
        for T, u, tr, l1 in zip(b.T_C, b.u_ratio, b.transversality, b.l1, strict=True):
            if l1 >= 0:
                continue
            dist = abs(u - 1.0) + abs(T - design.T_C) / max(design.T_C, 1.0)
            if best is None or dist < best[0]:
                up = u + 0.01 * np.sign(tr)
                K = family_gains_at(design, T, up)  # a schedule's frozen at that speed
                nr, npair = classify_unstable(closed_loop_eigenvalues(design, up, K=K))
                if nr == 0 and npair == 1:
                    best = (dist, float(up), float(T))
    return None if best is None else best[1:]
