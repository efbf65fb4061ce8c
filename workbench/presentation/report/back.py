"""The report's later pages: eigenvalue tables, time histories, the amplitude response,
the disturbance tolerance, where the model differs from the paper, the methods, and the
optional study and sweep pages."""

from __future__ import annotations

import platform
import textwrap
from pathlib import Path

import numpy as np
from matplotlib.figure import (
    Figure,  # pages are Figures, not pyplot: no backend is changed
)

from workbench import __version__
from workbench._format import eigenvalue_text, eigenvalues_text
from workbench.constants import PAPER_T_C
from workbench.presentation import plots
from workbench.presentation.report.analyses import ReportData, settings
from workbench.presentation.report.layout import (
    TITLES,
    _controller_text,
    _fmt,
    _page,
    _speed,
    _table,
    _wrap,
    file_label,
)
from workbench.progress import Progress  # noqa: F401 - the report's bar (and the name the tests use)


def _table_page(data: ReportData, number: int) -> Figure:
    from workbench.paper.verification import PAPER_TABLE1, PAPER_TABLE2

    fig = _page(TITLES['table'], number)
    t = data.wait("tables").tables

    ev_text = eigenvalues_text

    rows = []
    for r in t.points:
        paper = PAPER_TABLE1.get(r.label)
        stable = all(np.real(e) < 0 for e in r.eigenvalues)
        rows.append([r.label, f"{r.u_ratio:.2f}", ev_text(r.eigenvalues), _fmt(r.measured_period_nd, ".4g"),
                     _fmt(r.predicted_period_nd, ".4g"), ("stable" if stable else "unstable") +
                     f", {(r.outcome or '-').replace('_', ' ')}",
                     "" if paper is None else ev_text(paper[0]),
                     "" if paper is None else f"{_fmt(paper[1], '.4g')} / {_fmt(paper[2], '.4g')}"])
    _table(fig, [0.03, 0.52, 0.94, 0.36],
           ["pt", "U/U0", "eigenvalues, this model (1/s)", "T' meas.", "T' pred.", "this model",
            "eigenvalues, paper", "paper T' meas./pred."], rows,
           col_widths=[0.03, 0.05, 0.3, 0.065, 0.065, 0.15, 0.23, 0.11], fontsize=7.2,
           title=f"Table 1: the paper's points (T_C' = {PAPER_T_C:g} there; here the design's gains)")
    rows2 = []
    for r in t.critical:
        paper = PAPER_TABLE2.get(r.label)
        rows2.append([r.label, f"{r.u_ratio:.4f}", r.outcome or "-", ev_text(r.eigenvalues),
                      _fmt(r.measured_period_nd, ".4g"), _fmt(r.predicted_period_nd, ".4g"),
                      "" if paper is None else f"{paper[0]:.2f}: " + ev_text(paper[1]),
                      "" if paper is None else f"{_fmt(paper[2], '.4g')} / {_fmt(paper[3], '.4g')}"])
    _table(fig, [0.03, 0.14, 0.94, 0.30],
           ["pt", "U_C/U0", "nearest bifurcation", "eigenvalues there (1/s)", "T' meas.", "T' pred.",
            "paper: U_C/U0, eigenvalues", "paper T'"], rows2,
           col_widths=[0.03, 0.06, 0.15, 0.29, 0.065, 0.065, 0.25, 0.09], fontsize=7.2,
           title="Table 2: the exact bifurcation nearest each point (any kind, the pitchfork included)")
    stable_pts = [r.label for r in t.points if all(np.real(e) < 0 for e in r.eigenvalues)]
    paper_unstable = [k for k, row in PAPER_TABLE1.items() if k in {r.label for r in t.points}
                      and any(np.real(e) > 0 for e in row[0])]
    fig.text(0.03, 0.09, _wrap(
        "T' = T U / L, non-dimensional as in the paper.  Predicted T' = 2 pi / Im(lambda) of the critical pair "
        "at the point (Table 1) or 2 pi / omega0 at the crossing (Table 2); measured T' from the simulated pitch "
        "maxima at the point (Table 1) or in a run of its own at the bifurcation's speed (Table 2; NA for a "
        "pitchfork, which has no oscillation).  Eigenvalues in 1/s, one of each conjugate pair.  "
        f"In this model the points {', '.join(stable_pts) or 'none'} are linearly stable; in the paper's Table 1 "
        f"{', '.join(paper_unstable) or 'none'} have an eigenvalue with positive real part "
        f"(see {data.page(TITLES['differences'])}).", 190), fontsize=8, va="top")
    return fig


def _time_history_page(data: ReportData, number: int) -> Figure:
    fig = _page(TITLES['histories'], number)
    hs = data.wait("histories").histories
    gs = fig.add_gridspec(4, len(hs), left=0.07, right=0.98, top=0.84, bottom=0.13, hspace=0.35, wspace=0.3)
    for j, (label, u, T, r, _why) in enumerate(hs):
        axes = [fig.add_subplot(gs[i, j]) for i in range(4)]
        plots.plot_time_history(r, axes=axes)
        extra = f", period {r.period:.1f} s" if r.period else ""
        axes[0].set_title(f"{label}\nU/U0 = {u:.3f}, T_C' = {T:.3g}: {r.outcome.replace('_', ' ')}{extra}",
                          fontsize=8.5)
        for ax in axes:
            ax.tick_params(labelsize=7)
            ax.yaxis.label.set_size(8)
    notes = [f"{label}: {why}." for label, u, T, r, why in hs]
    fig.text(0.07, 0.07, _wrap("Grey band: the part of the run the outcome was judged on (its last 40 %, from "
                               "the pitch envelope's trend).  " + "  ".join(notes), 190), fontsize=8, va="top")
    return fig


def _amplitude_page(data: ReportData, number: int) -> Figure:
    fig = _page(TITLES['amplitude'], number)
    amp = data.wait("amplitude", "margins").amplitude
    plots.plot_amplitude_response(amp, ax=fig.add_axes([0.07, 0.09, 0.47, 0.79]))
    lines = []
    for b in _branches(amp):
        lines.append(b)
    d = data.design
    e = data.tc.above if data.tc is not None else None
    if e is not None and e.kind == "jump":
        lines.append(f"At T_C' = {e.T_C:.4f}, {100 * (e.T_C / d.T_C - 1):.1f} % above the design's, another Hopf "
                     "boundary enters the speed range (the bottom of H1 on the map): at the design T_C' no "
                     "cycle is born there, and none is drawn.")
    lines.append("Small-cycle laws (normal form, with and without the drag term) are drawn only up to 5 deg; "
                 "above a few degrees the continued branches are the answer.  A cycle is labelled stable only "
                 "if all its non-trivial Floquet multipliers are inside the unit circle; a law born where the "
                 "equilibrium already has another unstable eigenvalue is drawn as unstable.")
    fig.text(0.795, 0.88, "\n\n".join(_wrap(x, 38) for x in lines), fontsize=7.8, va="top")
    return fig


def _branches(amp) -> list[str]:
    out = []
    by = {}
    for o in amp.orbits:
        by.setdefault(o.get("branch", 0), []).append(o)
    cb = getattr(amp, "branches", None)
    for n, pts in sorted(by.items()):
        u = [p["u_ratio"] for p in pts]
        th = [p["theta_deg"] for p in pts]
        st = sum(p["stable"] for p in pts)
        # the branch starts at its Hopf point (the exact crossing of page 1), not at its first computed cycle
        start = cb.branches[n].hopf_u_ratio if cb is not None and n < len(cb.branches) else u[0]
        line = (f"Branch {n + 1}: from the Hopf point at U/U0 = {start:.4f}, {len(pts)} cycles over U/U0 "
                f"{min(u + [start]):.4f}-{max(u + [start]):.4f}, up to {max(th):.1f} deg pitch; {st} stable, "
                f"{len(pts) - st} unstable.")
        eq = cb.branches[n].end_equilibrium if cb is not None and n < len(cb.branches) else None
        if eq is not None:  # the branch's cycle shrank onto another equilibrium, not level flight
            line += (f" It ends on the equilibrium at {np.degrees(eq['x'][0]):.1f} deg pitch, "
                     f"{eq['x'][3]:.0f} m depth offset, at its Hopf point U/U0 = {eq['u_ratio']:.4f}.")
        out.append(line)
    sims = [s for s in amp.simulations]
    if sims:
        out.append("Simulations: " + "; ".join(f"{s['u_ratio']:.3f} {s['outcome'].replace('_', ' ')}"
                                                for s in sims) + ".")
    return out


def _tolerance_page(data: ReportData, number: int) -> Figure:
    fig = _page(TITLES['tolerance'], number)
    tol = data.wait("tolerance").tolerance
    plots.plot_tolerance(tol, ax=fig.add_axes([0.07, 0.12, 0.5, 0.74]))
    d = data.design
    rows = [[f"{p.u_ratio:.4f}" + (" *" if p.at_boundary else ""), _speed(p.u_ratio, d.U0),
             "none to 80" if p.theta_deg is None else f"{p.theta_deg:.1f}",
             "none to 5" if p.w is None else f"{p.w:.3g}",
             "-" if p.unstable_cycle_theta_deg is None else f"{p.unstable_cycle_theta_deg:.1f}"] for p in tol.points]
    _table(fig, [0.62, 0.84 - 0.04 * (len(rows) + 1), 0.35, 0.04 * (len(rows) + 1)],
           ["U/U0", "speed", "pitch (deg)", "heave (m/s)", "cycle (deg)"], rows,
           col_widths=[0.14, 0.32, 0.18, 0.18, 0.18], fontsize=7.5,
           title=f"Smallest disturbance not rejected, T_C' = {tol.T_C:g}")
    fig.text(0.62, 0.84 - 0.04 * (len(rows) + 1) - 0.04, _wrap(
        "The level flight is linearly stable at every speed on this page, yet a large enough disturbance is not "
        "rejected: the boat departs or is captured by a large oscillation (the paper's dynamic loss of "
        "stability).  Pitch: an initial pitch angle with w = q = z = 0; heave: an initial heave velocity with "
        "theta = q = z = 0; either sign, the smaller answer.  Speeds: U0 and points clustered toward each end of "
        "the stable range; *: a stability boundary, where the tolerance is 0 exactly.  Found by simulating a grid "
        f"of disturbances at all speeds at once (runs of {tol.duration:.0f} s), then the bracket cut into eight in "
        "one more run; "
        "cycle: the pitch amplitude of the smallest unstable cycle on the continued branches, which bounds the "
        "basin of the level flight.", 62), fontsize=8, va="top")
    return fig


def _loop_margins_page(data: ReportData, number: int) -> Figure:
    fig = _page(TITLES['loop_margins'], number)
    lm = data.loop_margins
    plots.plot_loop_margins(lm, ax=fig.add_axes([0.07, 0.12, 0.5, 0.74]))
    d = data.design
    names = (("disk", "disk margin alpha", "{:.3f}"), ("disk_gain_db", "disk gain margin", "{:.2f} dB"),
             ("disk_phase_deg", "disk phase margin", "{:.1f} deg"), ("gain_db", "gain margin", "{:.2f} dB"),
             ("phase_deg", "phase margin", "{:.1f} deg"))
    rows = []
    for key, label, fmt in names:
        at0, worst = lm.at_U0(key), lm.worst(key)
        dips = lm.dips(key)
        rows.append([label, fmt.format(at0) if np.isfinite(at0) else "-",
                     "-" if worst is None else f"{fmt.format(worst[0])} at {worst[1]:.4f}",
                     "; ".join(f"{fmt.format(v)} at {u:.4f}" for v, u in dips) or "none"])
    _table(fig, [0.62, 0.60, 0.36, 0.24], ["margin", "at U0", "smallest (U/U0)", "interior dips (U/U0)"], rows,
           col_widths=[0.28, 0.16, 0.28, 0.28], fontsize=7.2, title="At the plane input, loop broken at the command")
    span = (f"{'the edge' if lm.lo is None else format(lm.lo, '.4f')} to "
            f"{'the edge' if lm.hi is None else format(lm.hi, '.4f')}")
    fig.text(0.62, 0.56, _wrap(
        f"L(s) = K (sI - A(U))^-1 B(U), the gains {'scheduled on' if d.gain_schedule is not None else 'fixed over'} "
        f"the speed, wherever the closed loop is stable by its own eigenvalues (the stable interval around U0 is "
        f"U/U0 {span}, shaded).  Disk margin: balanced skew, 1 / max |S - 1/2| over all frequencies, with its gain "
        "and phase margins as python-control's disk_margins states them; gain and phase margins: the classical "
        "ones, the gain margin the smaller of the upper and lower in size.  Each is the exact extremum over "
        "frequency, from the roots of polynomials in omega; a classical margin jumps where the crossover "
        "nearest instability changes.  Smallest: over the speeds sampled inside the "
        "interval (U0 and Chebyshev points toward both ends) and the refined interior dips.  The margins vanish "
        "at an end closed by a Hopf crossing; at the reversal-speed pitchfork they do not, since no change of "
        "gain or phase at the planes moves that root.", 62), fontsize=8, va="top")
    return fig


def _robust_page(data: ReportData, number: int) -> Figure:
    fig = _page(TITLES['robust'], number)
    r = data.wait("robust").robust
    if isinstance(r, str) or r is None:
        fig.text(0.07, 0.85, _wrap(f"No proof: {r or 'the vehicle file gives no uncertainty band'}.", 120),
                 fontsize=10, va="top")
        return fig
    plots.plot_robust(r, ax=fig.add_axes([0.22, 0.62, 0.42, 0.25]))
    box = [[n, f"{100 * (hi - lo) / 2:.1f} %", f"{lo:.4g}", f"{hi:.4g}"] for n, lo, hi in r.box]
    _table(fig, [0.70, 0.86 - 0.03 * (len(box) + 1), 0.27, 0.03 * (len(box) + 1)],
           ["coefficient", "band", "lowest", "highest"], box, col_widths=[0.34, 0.2, 0.23, 0.23], fontsize=7.2,
           title="The box: multipliers of the nominal values")
    lines = []
    if r.status == "proven":
        lo, hi = r.proven_interval
        wl, wh = r.worst_found
        lines += [f"Every vehicle of the box is stable for {lo:.4f} < U/U0 < {hi:.4f} ({_speed(lo, data.design.U0)} "
                  f"to {_speed(hi, data.design.U0)}): proven, {r.cells} cells.",
                  f"Vehicles of the box found unstable below U/U0 {wl:.4f} and above {wh:.4f} (an end at the "
                  f"window's edge, U/U0 {r.u_ratio_range[0]:g}-{r.u_ratio_range[1]:g}, is the edge): the true "
                  f"robust interval lies between; the gap is {r.gap:.4f}."]
        for end, m in r.worst_vehicles.items():
            lines.append(f"The {end} worst vehicle: " + ", ".join(f"{k} {100 * (v - 1):+.1f} %"
                                                               for k, v in m.items() if v != 1.0) + ".")
    elif r.status == "not_robust_at_U0":
        c = r.counterexample
        lines += ["U0 itself is not robustly stable.  A vehicle of the box, unstable at U0: "
                  + ", ".join(f"{k} {100 * (v - 1):+.1f} %" for k, v in c["multipliers"].items() if v != 1.0) + ".",
                  "Its eigenvalues at U0 (1/s): " + ", ".join(
                      eigenvalue_text(complex(e["re"], e["im"])) for e in c["eigenvalues"] if e["im"] >= 0)
                  + (" (checked by the eigenvalues and by the rigorous Hurwitz conditions)." if c["verified"] else ".")]
    else:
        lines.append(f"Not resolved: {r.reason}.")
    assumed = ("The loop is the linear one about level flight with the gains designed for the nominal vehicle; "
               "the banded coefficients vary independently; x_G is fixed in metres and W = m g.")
    method = ("Method: branch and bound with the mean-value form in interval arithmetic rounded outward "
              "(docs/robust.md).")
    if r.status == "proven":
        lines += ["", "What is proven: for every U/U0 in the interval and every vehicle whose banded coefficients "
                  "lie in the box, all coefficients of det(s E - N) and its Lienard-Chipart Hurwitz minors are "
                  f"positive, so every eigenvalue has a negative real part.  {assumed}  {method}"]
    elif r.status == "not_robust_at_U0":
        lines += ["", "What is shown: no speed interval around U0 holds for the whole box, because the vehicle "
                  "above is in the box and unstable at U0 itself.  Nothing is claimed for the other vehicles; "
                  f"a narrower box (workbench robust --scale S) may be robust.  {assumed}"]
    else:
        lines += ["", f"Nothing is proven: the proof stopped before it could decide U0.  {assumed}  {method}"]
    fig.text(0.07, 0.54, "\n".join(_wrap(x, 110) for x in lines), fontsize=8.5, va="top", linespacing=1.45)
    return fig


def _differences_page(data: ReportData, number: int) -> Figure:
    from workbench.paper.verification import paper_frequency_marks

    fig = _page(TITLES['differences'], number)
    d = data.design
    comparison = data.wait("tables").tables.paper_comparison()
    ratios = [c.im_ratio for c in comparison if c.im_ratio is not None and c.u_ratio < 1.0]
    rows = [[c.label, f"{c.u_ratio:.2f}", "-" if c.paper_pair is None else eigenvalue_text(c.paper_pair),
             "-" if c.our_pair is None else eigenvalue_text(c.our_pair), _fmt(c.im_ratio, ".2f"),
             "stable" if c.paper_stable else "unstable", "stable" if c.stable else "unstable"] for c in comparison]
    _table(fig, [0.04, 0.55, 0.55, 0.3], ["pt", "U/U0", "paper's critical pair", "this model's", "Im ratio",
                                           "paper", "this model"], rows,
           col_widths=[0.05, 0.08, 0.24, 0.24, 0.11, 0.14, 0.14], fontsize=7.6,
           title="The critical pair at the paper's points (1/s)")
    marks = paper_frequency_marks()
    ax = fig.add_axes([0.66, 0.55, 0.31, 0.33])
    plots.plot_frequencies(data.sweep, marks, ax=ax)
    ax.set_title("oscillatory frequencies along U/U0 (design gains)", fontsize=8.5)
    hopf = [b for b in data.maps[0].boundaries if b.kind == "hopf"]
    low_hopf = [c for c in data.cs.crossings if c.kind == "hopf" and c.u_ratio < 1.0]
    items = [
        "The paper's hydrodynamic coefficients are not published; this workbench uses the DARPA SUBOFF data of "
        "Roddy (1990) (docs/vehicles.md lists every value and assumption), so agreement is in kind, not in number.",
        (f"At T_C' = {d.T_C:g} this model has no Hopf crossing below U0 (the paper's points b and c lie just past "
         "a low-speed Hopf pair): here b and c are linearly stable." if not low_hopf else
         f"At T_C' = {d.T_C:g} this model has {len(low_hopf)} Hopf crossing(s) below U0."),
        (f"Its oscillatory frequencies below U0 are {min(ratios):.2f}-{max(ratios):.2f} times the paper's "
         "Table 1 values." if ratios else "No oscillatory pair to compare below U0."),
        (f"The map has {len(hopf)} Hopf boundaries ({', '.join(b.label for b in hopf)}); the paper's fourth, H4, "
         "does not appear in the window." if len(hopf) < 4 else f"The map has {len(hopf)} Hopf boundaries."),
        _region_v_text(data.maps[0].strips),
        "The cross-flow drag moment is signed by M = -x Z (the printed eqn 2 has the opposite sign, which would "
        "make the drag destabilise pitch); eqn 17 is used with its missing U0^2 restored.",
    ]
    fig.text(0.04, 0.45, "\n".join(_wrap("- " + x, 150) for x in items), fontsize=9, va="top", linespacing=1.5)
    return fig


def _region_v_text(strips) -> str:
    if strips is None:
        return "Regions were not classified."
    v = strips.code == 4
    if not np.any(v):
        return (f"Region V (two unstable oscillatory pairs) does not appear on any of the {len(strips.T_C)} T_C' "
                "levels, and neither does the cusp C where the paper's H curves meet.")
    T = strips.T_C[strips.row[v]]
    frac = 100 * strips.area_fraction(4)
    return (f"Region V (two unstable oscillatory pairs) appears only as a sliver at the window's edge, U/U0 "
            f"{strips.u_lo[v].min():.2f}-{strips.u_hi[v].max():.2f} and T_C' {T.min():.2f}-{T.max():.2f} "
            f"({frac:.2f} % of the window), where H2 and H3 overlap; the paper's large region V, and the "
            "cusp C where its H curves meet, do not appear.")


def _methods_page(data: ReportData, number: int) -> Figure:
    from importlib.metadata import PackageNotFoundError, version

    data.wait("sensitivity")  # the bands each coefficient was moved by

    def v(*names):  # the first distribution installed: cvxpy comes as "cvxpy-base" too
        for name in names:
            try:
                return version(name)
            except PackageNotFoundError:
                continue
        return "not installed"

    designs, quick = data.designs, data.quick
    rs = settings(quick)
    fig = _page(TITLES['methods'], number)
    items = [
        "Model: vertical-plane heave and pitch (eqns 1-4), neutrally buoyant, speed U held constant; reduced "
        "coefficients from the constant mass matrix (eqns 6-8); cross-flow drag -1/2 rho C_D int b v|v| dx over "
        "the hull quadrature (moment signed by M = -x Z); plane saturation delta_sat tanh(delta/delta_sat).",
        "Gains: Ackermann's formula placing all four poles at -1/T_C at U0 (checked against python-control's "
        "acker and the paper's eqns 16-19), the design's explicit gains, or an LQR (the stabilising Riccati "
        "solution at U0, checked against python-control's lqr; the map's rows scale R by (T_C'/T_C)^4).  This "
        "design: " + _controller_text(designs[0]) + ".",
        "Crossings: the closed-loop characteristic polynomial is computed exactly as a polynomial in s and U/U0; "
        "pitchforks are the real roots of c0(u), Hopf points those of the Hurwitz determinant c1 c2 c3 - c1^2 - "
        "c0 c3^2 with c1/c3 > 0.  Every stable interval is decided by a direct Hurwitz test with rounding bounds.",
        "Maps: the same for every T_C' level (400 by default), joined into curves; regions from the eigenvalues on "
        "a grid; codimension-2 points (GH with l2, BT, ZH, HH) solved on their defining systems.",
        "Normal forms: l1 by Kuznetsov's invariant formula on the third-order model (Taylor jets of the full "
        "model); the paper's K by its own route; d2, the drag term, by a 720-point cycle average.",
        "Periodic orbits: orthogonal collocation (24 intervals x 4 Gauss points, adaptive mesh) and "
        "pseudo-arclength continuation in U/U0 through folds; Floquet multipliers from the collocation matrix.",
        "Simulation: scipy solve_ivp, DOP853, rtol 1e-9, max_step a twentieth of the shortest closed-loop period; "
        "disturbance ensembles by fixed-step RK4 on all runs at once (step from the fastest eigenvalue).",
        "Margins: T_C' events by bisection to 1e-5 on the direct stable interval; coefficient sensitivity by "
        "scaling one hydrodynamic derivative at a time by 1 -+ its band in the vehicle file with the nominal "
        f"gains ({data.sensitivity.bands_text() if data.sensitivity is not None else '-'}).",
        (f"Settings: {'quick' if quick else 'full'} report (Table 1 runs of {rs.table_duration:g} s, time histories "
         f"of {rs.history_duration:g} s, {rs.amplitude_speeds} simulated speeds on "
         f"{data.page(TITLES['amplitude'])}; U0 and {rs.tolerance_speeds} speeds clustered toward the ends of the "
         f"stable range, each bracket cut into eight in one run, on {data.page(TITLES['tolerance'])})."),
        f"Versions: workbench {__version__}, Python {platform.python_version()}, numpy {v('numpy')}, scipy "
        f"{v('scipy')}, matplotlib {v('matplotlib')}, python-control {v('control')}, cvxpy {v('cvxpy', 'cvxpy-base')}.",
        "Inputs: " + "; ".join(f"{x.name} from {file_label(x.source)}" for x in designs) + ".",
        "Reproduce: workbench report " + " ".join(Path(x.source).name for x in designs if x.source != "built-in")
        + (" --quick" if quick else "") + " with the resolved parameters listed on page 1 (pass any that differ "
        "from the file with --set); the same inputs and versions give the same bytes.",
    ]
    # the whole list on the page: a smaller font (and narrower lines) while it would run off
    for size in (8.8, 8.2, 7.6, 7.0, 6.5):
        width = int(150 * 8.8 / size)
        texts = ["\n".join(textwrap.wrap("- " + it, width)) for it in items]
        step = 0.028 * size / 8.8
        if 0.88 - sum(step * (t.count("\n") + 1) + 0.02 * size / 8.8 for t in texts) > 0.02:
            break
    y = 0.88
    for txt in texts:
        fig.text(0.04, y, txt, fontsize=size, va="top")
        y -= step * (txt.count("\n") + 1) + 0.02 * size / 8.8
    return fig


def _study_page(st, number: int) -> Figure:
    fig = _page(f"Parameter study: {st.title}", number)
    if st.name == "trim":
        st.plot(ax=fig.add_axes([0.07, 0.25, 0.62, 0.62]))
    elif st.name == "planes":
        for k, (v, m) in enumerate(zip(st.family.values, st.family.maps, strict=True)):
            ax = fig.add_axes([0.06 + k * 0.47, 0.25, 0.42, 0.62])
            plots.plot_map(m, ax=ax, legend=False, title=f"{st.family.parameter} = {v:g}")
    else:
        plots.plot_family(st.family, ax=fig.add_axes([0.07, 0.25, 0.62, 0.62]), title=st.title)
    fig.text(0.04, 0.19, st.text(), fontsize=8.2, va="top", family="monospace")
    return fig


def _sweep_page(summary, number: int) -> Figure:
    """A sweep's robust answers: probability of stability, tornado chart, summary text."""
    fig = _page(f"Coefficient uncertainty and design sweep: {summary.spec.name}", number)
    plots.plot_sweep(summary, axes=(fig.add_axes([0.06, 0.47, 0.5, 0.4]), fig.add_axes([0.68, 0.47, 0.28, 0.4])))
    txt = summary.text().splitlines()
    body = "\n".join(_wrap(line, 150) for line in txt[:24])
    fig.text(0.04, 0.38, body, fontsize=7.4, va="top", family="monospace")
    gains = ("the autopilot's gains those designed for the nominal vehicle"
             if summary.spec.outputs.get("gains", "nominal") == "nominal"
             else "the autopilot's gains designed on each vehicle's own coefficients (gains = \"retuned\")")
    fig.text(0.04, 0.06, _wrap(
        "Every case is the exact analysis of one vehicle: the coefficients scaled within the bands of the vehicle file "
        f"(their sources on page 1), {gains}.  The worst case is the worst found by bounded optimisation from the "
        "worst draws, each point analysed exactly: a case found, not a bound.", 190), fontsize=7.6, va="top")
    return fig
