"""The report's first pages: the design summary, the bifurcation map (with its zoom), the
comparison of several designs, the first Lyapunov coefficient and the root locus."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import (
    Figure,  # pages are Figures, not pyplot: no backend is changed
)

from workbench._format import eigenvalue_text
from workbench.constants import PAPER_T_C
from workbench.linear.margins import KNOT
from workbench.presentation import plots
from workbench.presentation.report.analyses import ReportData
from workbench.presentation.report.layout import (
    BLUE,
    TITLES,
    _controller_text,
    _fmt,
    _margin_sentence,
    _page,
    _speed,
    _table,
    _title_block,
    _wrap,
    file_label,
    verdict,
)
from workbench.progress import Progress  # noqa: F401 - the report's bar (and the name the tests use)

# ----------------------------------------------------------------------------------------
# pages


def _summary_page(data: ReportData, number: int) -> Figure:
    data.wait("margins", "sensitivity", "tolerance", "robust")
    d = data.design
    fig = _page(TITLES['summary'], number)
    _title_block(fig, data)
    fig.text(0.04, 0.91, _wrap(verdict(d, data.cs), 150), fontsize=10.5, va="top", color=BLUE)
    fig.text(0.04, 0.855, _wrap(_margin_sentence(data), 175), fontsize=9, va="top", color="#7f1f1f")
    _table(fig, [0.04, 0.555, 0.58, 0.215], ["margin", "value", "speed / effect", "change", "what"],
           _margin_rows(data), col_widths=[0.19, 0.17, 0.33, 0.1, 0.21], fontsize=7.2, title="Margins")
    _design_tables(fig, data)
    fig.text(0.65, 0.79, "\n".join(_sources_lines(data)), fontsize=7.6, va="top")
    return fig


def _margin_rows(data: ReportData) -> list[list[str]]:
    """The summary's margins table: speed limits, T_C' margins, upsets, coefficient bands."""
    d = data.design
    rows = []
    sp = data.speed
    for name, u, kind in (("lower speed limit", sp.lo, sp.lo_kind), ("upper speed limit", sp.hi, sp.hi_kind)):
        if sp.status != "stable":
            continue
        rows.append([name, "edge" if u is None else f"{u:.4f}", "-" if u is None else _speed(u, d.U0),
                     "-" if u is None else f"{100 * (u - 1):+.1f} %", kind or "-"])
    lm = data.loop_margins
    if lm is not None and np.isfinite(lm.at_U0("disk")):
        rows.append(["loop margins at U0", f"disk {lm.at_U0('disk'):.3f}",
                     f"{lm.at_U0('disk_gain_db'):.2f} dB, {lm.at_U0('disk_phase_deg'):.1f} deg (disk); "
                     f"{lm.at_U0('gain_db'):.2f} dB, {lm.at_U0('phase_deg'):.1f} deg", "",
                     data.page(TITLES['loop_margins'])])
        dips = lm.dips("disk")
        if dips:
            val, u = min(dips)
            rows.append(["loop margin dip", f"disk {val:.4f}", f"at U/U0 {u:.4f} ({_speed(u, d.U0)})", "",
                         "inside the stable range"])
    tc = data.tc
    if tc is not None:
        for name, e in (("T_C' below", tc.below), ("T_C' above", tc.above)):
            if e is None:  # each side searched from the design's T_C' outward, not over both
                a, b = (tc.search[0], tc.design_T_C) if name == "T_C' below" else (tc.design_T_C, tc.search[1])
                rows.append([name, f"none in {a:.3g}-{b:.3g}", "", "", ""])
            else:
                what = "U0 unstable" if e.kind == "lost" else "boundary enters the range"
                after = "none" if e.after is None else f"{_fmt(e.after[0], '.3f')}-{_fmt(e.after[1], '.3f')}"
                rows.append([name, f"{e.T_C:.4f}", f"U/U0 {_fmt(e.before[0], '.3f')}-{_fmt(e.before[1], '.3f')}"
                             f" -> {after}", f"{100 * (e.T_C / d.T_C - 1):+.1f} %", what])
    tol = data.tolerance
    if tol is not None and tol.points:
        sm = tol.smallest()
        th = lambda v: "none up to 80 deg" if v is None else f"{v:.1f} deg pitch"  # noqa: E731
        ww = lambda v: "none up to 5 m/s" if v is None else f"{v:.2f} m/s heave"  # noqa: E731
        if sm["U0_sampled"]:
            rows.append(["upset not rejected", "at U0", f"{th(sm['at_U0_theta_deg'])}, or {ww(sm['at_U0_w'])}", "",
                         data.page(TITLES['tolerance'])])
        if sm["n_speeds"]:
            at = sm["at_u_ratio_theta"] if sm["min_theta_deg"] is not None else sm["at_u_ratio_w"]
            rows.append(["smallest upset", "-" if at is None else f"at U/U0 {at:.3f}",
                         f"{th(sm['min_theta_deg'])}, or {ww(sm['min_w'])}", "",
                         f"{sm['n_speeds']} speeds, {sm['over_u_ratio'][0]:.2f}-{sm['over_u_ratio'][1]:.3f}"])
    if data.sensitivity is not None:
        top = data.sensitivity.upper_spread()[:2]
        lost = data.sensitivity.lost()
        rows.append(["coefficient bands", ", ".join(c for c, _ in top) + " most",
                     ("U0 unstable with " + ", ".join(lost)) if lost else "U0 stays stable", "", "one at a time"])
    r = data.robust
    if r is not None and not isinstance(r, str):
        where = data.page(TITLES['robust'])
        if r.status == "proven":
            lo, hi = r.proven_interval
            rows.append(["coefficient box", "proven robust", f"for {lo:.4f} < U/U0 < {hi:.4f}",
                         f"gap {r.gap:.4f}", where])
        elif r.status == "not_robust_at_U0":
            m = r.counterexample["multipliers"]
            top = sorted(m, key=lambda k: -abs(m[k] - 1.0))[:2]
            rows.append(["coefficient box", "not robust at U0",
                         ", ".join(f"{k} {100 * (m[k] - 1):+.0f} %" for k in top) + (" ..." if len(m) > 2 else ""),
                         "", where])
        else:
            rows.append(["coefficient box", "not resolved", "", "", where])
    return rows


def _design_tables(fig, data: ReportData) -> None:
    """The summary's design, gains and crossings tables."""
    d = data.design
    K, poles = data.gains, data.poles
    drows = [["U0", f"{d.U0:g} m/s ({d.U0 / KNOT:.2f} kn)"], ["z_GB", f"{100 * d.z_GB:g} cm"],
             ["alpha (bow/stern)", f"{d.alpha:g}"], ["T_C'", f"{d.T_C:g} (T_C = {d.T_C_seconds:.3f} s)"],
             ["x_GB", f"{d.x_GB:g} m"], ["delta_sat", f"{np.degrees(d.delta_sat):.1f} deg"],
             ["C_D, plane_scale", f"{d.C_D:g}, {d.plane_scale:g}"]]
    if d.servo:
        rate = "no rate limit" if d.rate_limit is None else f"<= {np.degrees(d.rate_limit):g} deg/s"
        drows.append(["plane servo", f"lag {d.T_a:g} s, {rate}"])
    if d.observer is not None:
        o = d.observer
        how = ("Kalman" if o.type == "kalman" else "gain given" if o.gain else
               "poles " + ", ".join(f"{p:g}" for p in o.poles) + " 1/s")
        drows.append(["observer", f"{o.type}: {', '.join(o.measured)}; {how}"])
    _table(fig, [0.04, 0.25, 0.25, 0.26], ["design", "value"], drows, col_widths=[0.45, 0.55], fontsize=7.5,
           title=f"Design {d.name}")
    units = ("rad/rad", "rad per m/s", "rad per rad/s", "rad/m", "rad per m s")
    grows = [[f"K_{n}", f"{k:.6g}", u] for n, k, u in zip(("theta", "w", "q", "z", "z_I"), K, units, strict=False)]
    extra = bool(data.loop_poles)  # a servo or an observer: the design's poles are not the loop's
    for label, pp in (("design poles" if extra else "poles at U0", poles), ("loop poles at U0", data.loop_poles)):
        ptxt = [eigenvalue_text(p) for p in pp if complex(p).imag >= 0]
        if not ptxt:
            continue
        if len(set(ptxt)) == 1 and len(pp) > 1:
            grows.append([label, f"{ptxt[0]} ({len(pp)}-fold)", "1/s"])
            continue
        per = 2 if not extra else 3
        for i in range(0, len(ptxt), per):
            grows.append([label if i == 0 else "", ", ".join(ptxt[i:i + per]), "1/s"])
    _table(fig, [0.31, 0.25, 0.31, 0.26], ["gain", "value", "unit"], grows,
           col_widths=[0.3, 0.45, 0.25], fontsize=7.5, title="Gains, delta = -K x: " + _controller_text(d))

    crows = [[f"{c.u_ratio:.5f}", _speed(c.u_ratio, d.U0), c.kind, f"{c.omega:.4f}", _fmt(c.l1, ".3g"),
              _fmt(c.d2, ".3g"), c.criticality or "-"] for c in data.cs.crossings]
    _table(fig, [0.04, 0.03, 0.58, min(0.03 * (len(crows) + 1) + 0.02, 0.18)],  # its title clear of the tables above
           ["U/U0", "speed", "kind", "omega (rad/s)", "l1", "d2", "criticality"], crows,
           col_widths=[0.1, 0.24, 0.12, 0.13, 0.11, 0.11, 0.19], fontsize=7.5,
           title="Crossings of the imaginary axis at the design T_C'")


def _sources_lines(data: ReportData) -> list[str]:
    """The summary's right column: the vehicle, its sources and the assumptions."""
    d = data.design
    v = d.vehicle
    src = [_wrap(f"Vehicle: {v.title}", 62), _wrap(f"data: {file_label(v.path)}", 62),
           f"L = {v.L:g} m, m = {v.m:.1f} kg, I_y = {v.I_y:.1f} kg m^2, G_v = {v.stability_index:.6f}",
           _wrap(f"Design file: {file_label(d.source)}", 62), "", "Sources of the vehicle data:"]
    for key, ref in v.references.items():
        src.append(_wrap(f"[{key}] {ref}", 62))
    src.append("")
    src.append("Assumptions (values no source gives):")
    assumed = v.assumptions()
    bands = [k for k in assumed if k.startswith("uncertainty.")]  # sweeps only: one line
    assumed = {k: p for k, p in assumed.items() if k not in bands}
    if not assumed and not bands:
        src.append("  none")
    for key, p in assumed.items():
        src.append(_wrap(f"- {key}: {p.note or 'assumed'}", 62))
    if bands:
        src.append(_wrap(f"- the uncertainty bands of {len(bands)} coefficients (used by workbench sweep only)", 62))
    if d.C_D != v.C_D or d.delta_sat != v.delta_sat:
        src.append(_wrap(f"- the design overrides C_D = {d.C_D:g}, delta_sat = {d.delta_sat:g} rad", 62))
    if len(data.designs) > 1:
        src.append("")
        src.append(f"Also in this report (their boundaries on {data.page(TITLES['map'])}):")
        for x in data.designs[1:]:
            src.append(f"  {x.name} ({file_label(x.source)})")
    return src


def _end_word(end: str) -> str:
    """A fold curve's end in a few words ("GH point", "window edge", ...); an end where
    the cycle shrinks but the map has no codimension-2 point there is not called one."""
    if end.split(":")[0] in ("GH", "HH", "ZH") and "has no" in end:
        return "cycle shrinks, no point of the map"
    if end.startswith("GH: the cycle shrinks to the secondary equilibrium"):
        return "GH point of " + end.split("Hopf curve ")[1].split(",")[0]
    words = {"GH": "GH point", "small_amplitude": "small cycles", "window_edge": "window edge",
             "amplitude_limit": "60 deg", "period_growth": "period growth", "max_steps": "step limit",
             "no_convergence": "no convergence"}
    return words.get(end.split(":")[0], end.split(":")[0])


def _map_page(data: ReportData, number: int) -> Figure:
    from workbench.paper.verification import PAPER_POINTS

    fig = _page(TITLES['map'], number)
    designs, bmaps = data.designs, data.maps
    single = len(designs) == 1
    ax = fig.add_axes([0.07, 0.09, 0.55, 0.80] if single else [0.07, 0.09 + 0.02 * len(designs) + 0.05,
                                                                0.55, 0.80 - 0.02 * len(designs) - 0.05])
    atlas = data.wait("folds").folds
    if single:
        plots.plot_map(bmaps[0], ax=ax, points={k: (u, PAPER_T_C) for k, u in PAPER_POINTS.items()},
                       points_label=f"the paper's points a-e (T_C' = {PAPER_T_C:g})",
                       folds=atlas.drawn if atlas is not None else ())
        _map_zoom(fig, data, bmaps[0])
    else:
        from workbench.synthesis.compare import Comparison

        cmp = Comparison(designs=tuple(designs), maps=tuple(bmaps), summaries=data.summaries)
        plots.plot_comparison(cmp, ax=ax)
        lines = []
        for s in cmp.summaries:
            lo, hi = s.stable_interval or (None, None)
            where = ("no stable interval" if s.stable_interval is None else
                     f"stable U/U0 [{_fmt(lo, '.4f')}, {_fmt(hi, '.4f')}]")
            reg = ("no map" if not np.isfinite(s.region_I_fraction) else
                   f"region I {100 * s.region_I_fraction:.1f} %")
            lines.append(f"{s.name}: {where}, {reg}, peak plane {s.peak_deflection_deg:.2f} deg")
        fig.text(0.07, 0.02, "\n".join(lines), fontsize=8, va="bottom")
    notes = []
    for p in bmaps[0].codim2:
        notes.append(p.text())
    if atlas is not None:  # report --folds: each curve's extent, ends and codim-2 points of cycles
        notes += [f"{c.label} ({c.what}, {'with' if atlas.drag else 'no'} drag): "
                  f"U/U0 {c.u_ratio.min():.3f}-{c.u_ratio.max():.3f}, "
                  f"T_C' {c.T_C.min():.2f}-{c.T_C.max():.2f}, ends: {_end_word(c.ends[0])} / {_end_word(c.ends[1])}"
                  + _special_note(c) for c in atlas.all_curves]
        notes += [f"{c.label} (Hopf points of the secondary equilibrium, depth offset {np.min(np.abs(c.z)):.3g}-"
                  f"{np.max(np.abs(c.z)):.3g} m, no drag): U/U0 {c.u_ratio.min():.4f}-{c.u_ratio.max():.4f}, "
                  f"T_C' {c.T_C.min():.2f}-{c.T_C.max():.2f}, "
                  + ("from the ZH point" if c.zh is not None else "from a Hopf point of the scan")
                  + "".join(f"; GH at ({sp['u_ratio']:.4f}, {sp['T_C']:.3f})" for sp in c.special)
                  if len(c.u_ratio) else f"{c.label} (Hopf points of a secondary equilibrium): did not start"
                  for c in atlas.secondary]
    if notes:
        # with the fold curves' lines the block starts higher (below the zoom) and smaller,
        # clear of the caption
        top, size, width = (0.325, 7.0, 70) if atlas is not None else (0.30, 7.8, 62)
        text = "\n".join(_wrap(n, width) for n in notes)
        rows = text.count("\n") + 2
        if atlas is not None and rows > NOTE_ROWS:  # a smaller type, and wider, to stay clear of the caption
            size *= NOTE_ROWS / rows
            text = "\n".join(_wrap(n, int(width * 7.0 / size)) for n in notes)
        fig.text(0.64, top, "Codimension-2 points (solved, not read off the grid):\n" + text, fontsize=size,
                 va="top")
    if single:
        caption = ("Regions are shaded level by level in T_C', each strip running exactly from one crossing to "
                   "the next (the direct eigenvalue test decides its region); the boundaries are the exact "
                   "crossings of every T_C' level.")
    else:
        caption = ("The designs' boundaries overlaid, one colour and line style per design (no region shading: "
                   "regions differ between designs); each bar is a design's stable interval at its own T_C', its "
                   f"star the design point.  The comparison ({data.page('Comparison of the designs')}) gives the "
                   "numbers.")
    fig.text(0.64, 0.12, _wrap(caption, 62), fontsize=7.8, va="top")
    return fig


#: Rows of the map page's notes (with fold curves) that fit above its caption at 7 pt.
NOTE_ROWS = 13


def _special_note(curve) -> str:
    """A curve's codim-2 points of cycles for the map page's notes: each with its (U/U0,
    T_C') where there are two at most, else how many of each kind (``map --json`` lists
    them all)."""
    sp = [(k, u, t) for k, u, t, _ in curve.special if not k.startswith("turn")]
    if len(sp) <= 2:
        return "".join(f"; {k} at ({u:.4f}, {t:.3f})" for k, u, t in sp)
    kinds = sorted({k for k, *_ in sp})
    return "; " + ", ".join(f"{sum(k == q for q, *_ in sp)} {k}" for k in kinds) + " (map --json lists them)"


def _map_zoom(fig, data: ReportData, bmap) -> None:
    """An inset around the design point: U/U0 from just below U0 to past the upper
    limit, T_C' +-25 %: the margin to the boundary above U0 (4.8 % for the baseline) is
    a sliver at full scale."""
    d, sp = data.design, data.speed
    hi = sp.hi if sp.hi is not None else 1.05
    lo_u, hi_u = max(bmap.u_ratio_range[0], 1.0 - 2.0 * max(hi - 1.0, 0.01)), min(bmap.u_ratio_range[1],
                                                                                 hi + max(hi - 1.0, 0.01))
    inset = fig.add_axes([0.70, 0.37, 0.25, 0.19])
    plots.plot_map(bmap, ax=inset, legend=False)
    inset.set_title("")
    inset.set_xlim(lo_u, hi_u)
    inset.set_ylim(max(bmap.T_C_levels[0], 0.75 * d.T_C), min(bmap.T_C_levels[-1], 1.25 * d.T_C))
    inset.set_xlabel("U/U0", fontsize=7, labelpad=1)
    inset.set_ylabel("T_C'", fontsize=7, labelpad=1)
    inset.tick_params(labelsize=6.5)
    if sp.hi is not None:
        inset.axvline(sp.hi, color="0.2", lw=0.6, ls=":")
        inset.annotate(f"upper limit {sp.hi:.4f} ({100 * (sp.hi - 1):+.1f} %)", (sp.hi, d.T_C), xytext=(-4, 10),
                       textcoords="offset points", fontsize=6.5, ha="right")
    inset.set_title("zoom on the design point", fontsize=7.5, loc="left", pad=2)


def _comparison_page(data: ReportData, number: int) -> Figure:
    """Several designs side by side (only when the report is given several)."""
    fig = _page("Comparison of the designs", number)
    rows = []
    for s, x in zip(data.summaries, data.designs, strict=True):
        if s.stable_interval is None:
            iv, speeds = "none", s.stability_reason or ""
        else:
            lo, hi = s.stable_interval
            iv = f"{_fmt(lo, '.4f')}-{'edge' if hi is None else f'{hi:.4f}'}"
            speeds = ("-" if lo is None or hi is None else
                      f"{lo * x.U0:.2f}-{hi * x.U0:.2f} m/s ({lo * x.U0 / KNOT:.1f}-{hi * x.U0 / KNOT:.1f} kn)")
        short = {"supercritical": "sup.", "subcritical": "sub."}
        closed = "; ".join(f"{b['side'][:2]}: {short.get(b['criticality'], '')} {b['kind']}".replace("  ", " ")
                           for b in s.bounds)
        rows.append([s.name, s.controller_type.replace("_", " "), iv, speeds, closed or "-",
                     "-" if not np.isfinite(s.region_I_fraction) else f"{100 * s.region_I_fraction:.1f} %",
                     f"{s.peak_deflection_deg:.2f}",
                     "-" if not np.isfinite(s.peak_depth_error) else f"{s.peak_depth_error:.3g}",
                     "-" if not np.isfinite(s.steady_depth_error) else f"{s.steady_depth_error:.3g}"])
    r1 = min(0.06, 0.2 / (len(rows) + 1))  # row heights that leave the figures their room (up to 4 designs)
    _table(fig, [0.03, 0.86 - r1 * (len(rows) + 1), 0.94, r1 * (len(rows) + 1)],
           ["design", "controller", "stable U/U0", "speeds", "closed by", "region I", "peak plane (deg)",
            "peak depth (m)", "standing depth (m)"], rows,
           col_widths=[0.13, 0.09, 0.1, 0.19, 0.21, 0.06, 0.07, 0.07, 0.08], fontsize=7.2,
           title="The numbers that matter, per design (the map page overlays their boundaries)")
    fig.text(0.03, 0.86 - r1 * (len(rows) + 1) - 0.05, _wrap(
        "Peak plane angle and depth: the linear closed loop at U0 after the standard 0.03 m/s heave disturbance.  "
        "Standing depth: the steady depth error under a constant heave force of 1 % of the weight (a buoyancy or "
        "trim error); nonzero for every four-state feedback, zero only with integral action on depth.", 190),
        fontsize=8, va="top")
    # gains, poles at U0, margins and the disturbance each survives
    data.wait("tolerance", "compare_tolerance")
    g_rows = []
    for s, x in zip(data.summaries, data.designs, strict=True):
        poles = sorted({eigenvalue_text(p) for p in s.nominal_poles if complex(p).imag >= 0})
        mg = s.margins or {}
        tol = data.compare_tolerance.get(x.name)
        tol_txt = "-" if tol is None else (
            ("none to 80 deg" if tol["min_theta_deg"] is None else f"{tol['min_theta_deg']:.1f} deg") +
            ("" if tol["at_u_ratio_theta"] is None else f" at {tol['at_u_ratio_theta']:.3f}") +
            ("" if not tol["U0_sampled"] or tol["at_U0_theta_deg"] is None else f"; U0 {tol['at_U0_theta_deg']:.1f}"))
        g_rows.append([s.name, "[" + ", ".join(f"{k:.4g}" for k in s.K) + "]"
                       + (" at U0" if x.gain_schedule is not None else ""), ", ".join(poles[:3]),
                       "-" if mg.get("below_pct") is None else f"-{mg['below_pct']:.1f} %",
                       ("to the edge" if s.stable_interval is not None else "-") if mg.get("above_pct") is None
                       else f"+{mg['above_pct']:.1f} %", tol_txt])
    y2 = 0.86 - r1 * (len(rows) + 1) - 0.13
    r2 = min(0.05, 0.16 / (len(g_rows) + 1))
    _table(fig, [0.03, y2 - r2 * (len(g_rows) + 1), 0.94, r2 * (len(g_rows) + 1)],
           ["design", "gains K (SI; theta, w, q, z[, z_I])", "poles at U0 (1/s)", "below U0", "above U0",
            "smallest pitch upset not rejected (U/U0)"], g_rows,
           col_widths=[0.13, 0.27, 0.2, 0.07, 0.07, 0.26], fontsize=7.2,
           title="Gains, poles, speed margins and the disturbance each design survives")
    y3 = y2 - r2 * (len(g_rows) + 1) - 0.06
    axes = [fig.add_axes([0.07, y3 - (k + 1) * (y3 - 0.07) / 3 + 0.012, 0.5, (y3 - 0.07) / 3 - 0.03])
            for k in range(3)]
    plots.plot_responses(data.summaries, axes)
    iv_ax = fig.add_axes([0.64, 0.08, 0.33, y3 - 0.12])
    plots.plot_stable_intervals(data.summaries, data.design.u_ratio_range, ax=iv_ax)
    iv_ax.set_title("stable speed interval around U0 (a bar to the edge: to the window's edge)", fontsize=7.5)
    fig.text(0.64, y3 + 0.01, _wrap("Smallest pitch upset: over U0 and speeds clustered toward the ends of each "
                                   "design's stable range (the same grid as page 8's); its speed in brackets.",
                                   60), fontsize=7.2, va="bottom")
    return fig


def _proof_dict(r) -> dict:
    """The robustness proof's answer as compare gives it (or why there is none)."""
    if r is None:
        return {"status": "not_computed"}
    if isinstance(r, str):
        return {"status": "no_proof", "reason": r}
    return r.to_dict()


def _proven_text(p: dict | None) -> str:
    """A proof's cell: the proven interval, or what stands in for it."""
    if not p:
        return "-"
    if p.get("status") == "proven" and p.get("proven_interval"):
        lo, hi = p["proven_interval"]
        return f"{lo:.4f}-{hi:.4f}"
    return {"not_robust_at_U0": "not at U0", "no_proof": "no bands"}.get(p.get("status"),
                                                                          str(p.get("status")).replace("_", " "))


def _envelope_page(data: ReportData, number: int) -> Figure:
    """Several designs across the speed envelope: decay and the standard disturbance at
    each speed, and a speed ramp (``compare --envelope``'s numbers)."""
    fig = _page(TITLES["envelope"], number)
    data.wait("envelopes")
    envs = [(x, data.envelopes[x.name]) for x in data.designs if x.name in data.envelopes]
    if not envs:
        return fig
    speeds = [r["u_ratio"] for r in envs[0][1]["speeds"]]
    head = ["design", "controller"] + [f"{u:g} U0" for u in speeds]
    widths = [0.16, 0.1] + [0.74 / len(speeds)] * len(speeds)
    short = {"converged": "", "departed": " departed", "not_settled": " not settled"}
    decay = [[x.name, x.controller_type.replace("_", " ")] + [f"{r['decay']:.3g}" for r in e["speeds"]]
             for x, e in envs]
    plane = [[x.name, x.controller_type.replace("_", " ")]
             + [f"{r['peak_deflection_deg']:.2f}{short.get(r['outcome'], ' ' + r['outcome'])}" for r in e["speeds"]]
             for x, e in envs]
    h = min(0.05, 0.165 / (len(envs) + 1)) * (len(envs) + 1)  # three tables on the page (up to 4 designs)
    _table(fig, [0.03, 0.84 - h, 0.94, h], head, decay, col_widths=widths, fontsize=7.4,
           title="Slowest decay (1/s; negative: unstable), from the eigenvalues with each speed's own gains")
    y = 0.84 - h - 0.09
    _table(fig, [0.03, y - h, 0.94, h], head, plane, col_widths=widths, fontsize=7.4,
           title="Largest plane angle (deg) after the standard 0.03 m/s heave disturbance, nonlinear model")
    y -= h + 0.09
    data.wait("robust")
    ramp = []
    for k, (x, e) in enumerate(envs):
        rp, w = e["ramp"], e["worst"]
        proof = _proof_dict(data.robust) if k == 0 else e.get("robust")
        ramp.append([x.name, f"{w['decay']:.3g} at {w['decay_at']:.3g}",
                     "-" if w["damping"] is None else f"{w['damping']:.3g} at {w['damping_at']:.3g}",
                     _proven_text(proof), rp["outcome"].replace("_", " "), rp["departure"] or "-",
                     f"{rp['extremes']['theta_deg']:.3g}", f"{rp['extremes']['z_m']:.3g}",
                     f"{rp['extremes']['delta_deg']:.3g}"])
    over = envs[0][1]["worst"]["over"]
    _table(fig, [0.03, y - h, 0.94, h], ["design", "slowest decay (1/s at U/U0)", "smallest damping (at U/U0)",
                                         "proven for the box (U/U0)", "ramp", "departure", "largest pitch (deg)",
                                         "largest depth error (m)", "largest plane (deg)"], ramp,
           col_widths=[0.14, 0.11, 0.11, 0.14, 0.08, 0.16, 0.08, 0.09, 0.09], fontsize=7.4,
           title=f"Worst over U/U0 {over['u_ratio'][0]:g}-{over['u_ratio'][1]:g} ({over['points']} speeds, clustered "
                 "toward the ends, U0 included), the box's proof, and a speed ramp")
    fig.text(0.03, y - h - 0.05, _wrap(
        f"The ramp: {envs[0][1]['ramp']['profile'].replace(',', ', then ')} (U/U0:U/U0:m/s^2), then 600 s held.  "
        "The proof: every vehicle of the coefficient box (the vehicle file's bands) stable on that interval "
        "(robustness proof, the first design's on its own page).  "
        "The decay and the disturbances are frozen-speed numbers at each speed; the ramp is the nonlinear model "
        "flown through the speed change with the gains of each instant (a schedule's, or the fixed ones) and the "
        "surge acceleration's pitching moment.  A frozen-speed analysis proves nothing for a changing speed; "
        "docs/scheduling.md says which design carries a rate certificate.", 190), fontsize=8, va="top")
    return fig


def _l1_page(data: ReportData, number: int) -> Figure:
    fig = _page(TITLES['l1'], number)
    plots.plot_l1(data.maps[0], ax=fig.add_axes([0.07, 0.09, 0.55, 0.79]))
    rows = []
    for nf in data.nfs:
        c = nf.crossing
        if c.kind != "hopf":
            continue
        th = nf.drag_crossover()
        rows.append([f"{c.u_ratio:.4f}", _fmt(nf.l1, ".3g"), _fmt(nf.d2, ".3g"), nf.criticality or "-",
                     nf.criticality_with_drag or "-", "-" if th is None else f"{th:.2g} deg"])
    if rows:
        _table(fig, [0.66, 0.62, 0.31, 0.035 * (len(rows) + 1)],
               ["U/U0", "l1", "d2", "by l1", "with drag", "drag = cubic at"], rows,
               col_widths=[0.14, 0.15, 0.15, 0.2, 0.18, 0.18], fontsize=7.2,
               title="Hopf points at the design T_C'")
    fig.text(0.66, 0.55, _wrap(
        "R' = mu R + d2 R^2 + omega0 l1 R^3 on the centre manifold: l1 (third-order, no drag) decides the "
        "criticality of large-enough cycles; the cross-flow drag term d2 (quadratic, beyond the paper) "
        "dominates small ones, below the amplitude in the last column.  Colours on this page name the "
        "boundaries, as on the map; l1 < 0 (below the axis) is supercritical.", 60), fontsize=8, va="top")
    return fig


def _locus_page(data: ReportData, number: int) -> Figure:
    fig = _page(TITLES['locus'], number)
    ax = fig.add_axes([0.07, 0.09, 0.62, 0.79])
    crossings = [(c.kind, c.omega, c.u_ratio) for c in data.cs.crossings]
    plots.plot_root_locus(data.sweep, ax=ax, design_poles=np.array(data.poles), crossings=crossings)
    # an inset on the crossing nearest U0: at full scale a pair crossing at omega 0.055
    # rad/s cannot be told from the origin
    near = min(data.cs.crossings, key=lambda c: abs(c.u_ratio - 1.0), default=None)
    if near is not None:
        w = max(near.omega, 0.02)
        inset = fig.add_axes([0.76, 0.12, 0.2, 0.3])
        plots.plot_root_locus(data.sweep, ax=inset, crossings=[(near.kind, near.omega, near.u_ratio)],
                              colorbar=False)
        inset.set_xlim(-1.5 * w, 0.5 * w)
        inset.set_ylim(-0.2 * w, 2.0 * w)
        leg = inset.get_legend()
        if leg is not None:
            leg.remove()
        inset.set_title("")
        inset.set_title(f"zoom on the crossing at U/U0 {near.u_ratio:.4f}", fontsize=7.5, loc="left", pad=2)
        inset.set_xlabel("Re (1/s)", fontsize=7, labelpad=1)
        inset.set_ylabel("Im (rad/s)", fontsize=7, labelpad=1)
        inset.tick_params(labelsize=6.5)
    fig.text(0.76, 0.85, _wrap("Eigenvalues of A(U) - B(U) K for the design's gains, U/U0 from "
                               f"{data.design.u_ratio_range[0]:g} to {data.design.u_ratio_range[1]:g} "
                               "(2400 speeds).  Stars: the design poles at U0 (all at -1/T_C for pole "
                               "placement).  Circles: where a root crosses the imaginary axis (the crossings "
                               "of page 1).  Diamonds: break-in and break-away points.", 40), fontsize=8.5,
             va="top")
    return fig
