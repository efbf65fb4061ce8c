"""Design-synthesis figures: the gain search's intervals, a sweep's robust answers, and the
comparison's stable intervals and linear responses."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from workbench.constants import STANDARD_HEAVE_DISTURBANCE
from workbench.presentation.plots.base import (
    _axes,
)


def plot_optimization(r, ax=None):
    """The stable U/U0 intervals of the gain search: pole placement (verified), LMI
    (certified and verified) and the direct search (verified); the Axes.

    Parameters
    ----------
    r : OptimizationResult
        The gain search's result.
    ax : matplotlib.axes.Axes, optional
        Where to draw (default a new figure).

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _axes(ax)
    rows = [("pole placement, verified", r.pole_placement.get("verified"), "#7f7f7f"),
            ("LMI, certified", r.certified, "#9ecae1"), ("LMI, verified", r.verified, "#1f5fb4")]
    if r.direct_search:
        rows.append(("direct search, verified", r.direct_search.get("verified"), "#2ca02c"))
    for k, (label, iv, colour) in enumerate(rows):
        if iv is not None:
            ax.plot([iv[0], iv[1]], [k, k], color=colour, lw=6, solid_capstyle="butt", label=label)
    ax.axvline(1.0, color="0.4", lw=0.8, ls=":")
    ax.set_yticks(range(len(rows)), [r_[0] for r_ in rows])
    ax.set_ylim(-0.7, len(rows) - 0.3)
    ax.set_xlabel("speed ratio U / U0")
    ax.set_title(f"{r.design.name}: stable speed ranges of the gain search", fontsize=10)
    ax.grid(True, axis="x", lw=0.3)
    return ax


def plot_sweep(summary, axes=None):
    """Two panels: the probability of stability (over U/U0 for each design point, or over
    U/U0 and T_C' with region data) and the tornado chart of the coefficients (Spearman
    rank correlation with the margins above and below U0); the two Axes.

    Parameters
    ----------
    summary : SweepSummary
        A sweep's robust answers.
    axes : sequence of two Axes, optional
        Where to draw (default a new figure).

    Returns
    -------
    numpy.ndarray of matplotlib.axes.Axes
        The two Axes.
    """
    if axes is None:
        fig, axes = plt.subplots(1, 2, figsize=(12.5, 4.8), layout="constrained",
                                 gridspec_kw={"width_ratios": [1.5, 1.0]})
    ax, tx = axes
    pts = summary.points
    p0 = pts[0] if pts else None
    if p0 is not None and p0.p_map is not None and summary.T_C_levels is not None:
        m = ax.pcolormesh(summary.u_ratio, summary.T_C_levels, p0.p_map, cmap="Blues", vmin=0, vmax=1,
                          shading="nearest")
        cs = ax.contour(summary.u_ratio, summary.T_C_levels, p0.p_map, levels=[0.5, 0.95], colors=["0.3", "k"],
                        linewidths=[0.8, 1.2])
        ax.clabel(cs, fmt={0.5: "50 %", 0.95: "95 %"}, fontsize=7)
        ax.set_yscale("log")
        ax.set_ylabel("control time constant T_C'")
        ax.figure.colorbar(m, ax=ax, label="probability of stability")
        ax.set_title(f"{summary.spec.name}: probability of stability over the map", fontsize=10)
    else:
        for p in pts[:8]:
            label = ", ".join(f"{k} = {v:g}" for k, v in p.params.items()) or "base design"
            ax.plot(summary.u_ratio, p.p_stable, lw=1.5, label=label)
        ax.set_ylim(-0.02, 1.02)
        ax.set_ylabel("probability of stability")
        ax.set_title(f"{summary.spec.name}: probability of stability at the design T_C'", fontsize=10)
        if len(pts) > 1:
            ax.legend(fontsize=7, loc="best")
    ax.axvline(1.0, color="0.5", lw=0.8, ls=":")
    ax.set_xlabel("speed ratio U / U0")
    ax.grid(True, lw=0.3)
    sens = p0.sensitivity if p0 is not None else None
    if sens:
        items = sorted(sens.items(), key=lambda kv: abs(kv[1]["hi"]) + abs(kv[1]["lo"]))
        y = np.arange(len(items))
        tx.barh(y + 0.18, [v["hi"] for _, v in items], height=0.36, color="#d62728", label="margin above U0")
        tx.barh(y - 0.18, [v["lo"] for _, v in items], height=0.36, color="#1f5fb4", label="margin below U0")
        tx.set_yticks(y, [k for k, _ in items])
        tx.axvline(0.0, color="0.3", lw=0.8)
        tx.set_xlim(-1, 1)
        tx.legend(fontsize=7, loc="lower right")
    else:
        tx.text(0.5, 0.5, "fewer than 10 draws: no rank correlation", ha="center", va="center",
                transform=tx.transAxes, fontsize=8)
    tx.set_xlabel("Spearman rank correlation with the margin")
    tx.set_title("which coefficients matter (first design point)", fontsize=10)
    tx.grid(True, axis="x", lw=0.3)
    return axes


def plot_stable_intervals(summaries, window, ax=None):
    """The stable speed interval of each design as a bar along U/U0 (U0 marked); the Axes."""
    ax = _axes(ax)
    lo_w, hi_w = window
    for k, s in enumerate(summaries):
        if s.stable_interval is None:
            ax.text(lo_w, k, "  no verified stable interval", va="center", fontsize=8)
            continue
        lo, hi = s.stable_interval
        lo = lo_w if lo is None else lo
        hi = hi_w if hi is None else hi
        ax.barh(k, hi - lo, left=lo, height=0.5, color="#9fc5e8", edgecolor="#1f5fb4")
    ax.axvline(1.0, color="black", lw=1.0, ls="--", label="U0")
    ax.set_yticks(range(len(summaries)), [s.name for s in summaries], fontsize=8)
    ax.set_xlim(lo_w, hi_w)
    ax.set_xlabel("U/U0")
    ax.set_title("stable speed interval around U0 (a bar to the edge: stable to the map's edge)", fontsize=9)
    ax.invert_yaxis()
    ax.legend(fontsize=8, loc="lower right")
    return ax


def plot_responses(summaries, axes):
    """The linear responses at U0 to the standard disturbance of several designs: pitch
    (deg), depth (m) and plane angle (deg) against time, one colour per design, on the
    three Axes ``axes``; returns them."""
    colours = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")
    for n, s in enumerate(summaries):
        if s.response is None:
            continue
        t, th, z, dl = s.response
        for ax, y in zip(axes, (th, z, dl), strict=True):
            ax.plot(t, y, color=colours[n % len(colours)], lw=1.1, label=s.name)
    for ax, lab in zip(axes, ("pitch (deg)", "depth z (m)", "plane (deg)"), strict=True):
        ax.set_ylabel(lab, fontsize=8)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
    axes[-1].set_xlabel(f"time after the {STANDARD_HEAVE_DISTURBANCE:g} m/s heave disturbance, at U0 (s)", fontsize=8)
    axes[0].legend(fontsize=7, loc="upper right")
    return axes


def plot_robust(r, ax=None):
    """The robustness proof along U/U0: the nominal vehicle's stable interval, the
    interval proven for every vehicle of the coefficient box, the worst ends found by
    search (vehicles of the box unstable just outside) and, when U0 is not robust, the
    counterexample's speed; the Axes.

    Parameters
    ----------
    r : RobustStability
        The result of :func:`workbench.linear.robust.robust_interval`.
    ax : matplotlib.axes.Axes, optional
        Where to draw (default a new figure).

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _axes(ax)
    box_label = {"proven": "every vehicle of the box (proven)",
                 "not_robust_at_U0": "every vehicle of the box:\nnot robust at U0",
                 }.get(r.status, "every vehicle of the box:\nnot resolved")
    rows = [("nominal vehicle", r.nominal_interval, "#7f7f7f"), (box_label, r.proven_interval, "#2ca02c")]
    for k, (label, iv, colour) in enumerate(rows):
        if iv is not None:
            ax.plot([iv[0], iv[1]], [k, k], color=colour, lw=8, solid_capstyle="butt", label=label)
    if r.worst_found is not None:
        for u in r.worst_found:
            if u not in r.u_ratio_range:
                ax.plot([u, u], [0.7, 1.3], color="#d62728", lw=1.6)
        ax.plot([], [], color="#d62728", lw=1.6, label="worst vehicles found (unstable beyond)")
    if r.counterexample is not None:
        ax.plot([r.counterexample["u_ratio"]], [1], "x", color="#d62728", ms=10, mew=2,
                label="an unstable vehicle of the box")
    ax.axvline(1.0, color="0.4", lw=0.8, ls=":")
    if r.sampled is not None:  # a sweep's sampled share on a second axis, 0-1 over the rows
        sm = r.sampled
        tw = ax.twinx()
        tw.plot(sm["u_ratio"], sm["p_stable"], color="#1f77b4", lw=1.2)
        tw.set_ylim(-0.05, 1.05)
        tw.set_ylabel(f"P(stable), {sm['draws']} draws of sweep {sm['spec']}", fontsize=8, color="#1f77b4")
        ax.plot([], [], color="#1f77b4", lw=1.2, label=f"sampled share stable (sweep {sm['spec']})")
    ax.set_yticks(range(len(rows)), [row[0] for row in rows])
    ax.set_ylim(-0.7, len(rows) - 0.3)
    ax.set_xlim(*r.u_ratio_range)
    ax.set_xlabel("speed ratio U / U0")
    names = ", ".join(n for n, _, _ in r.box)
    ax.set_title(f"{r.design.name}: robust stability over the bands of {len(r.box)} coefficients "
                 f"({r.status.replace('_', ' ')})\n{names}", fontsize=9)
    ax.legend(fontsize=7.5, loc="lower right")
    ax.grid(True, axis="x", lw=0.3)
    return ax


def plot_schedule(r, axes=None):
    """A scheduled autopilot: each gain along U/U0 (relative to its value at U0, knots
    marked) and the nominal loop's slowest decay against the requirement; the Axes.

    Parameters
    ----------
    r : ScheduleResult
        The result of :func:`workbench.synthesis.schedule.design_schedule`.
    axes : sequence of 2 Axes, optional
        Where to draw (default a new figure).

    Returns
    -------
    sequence of matplotlib.axes.Axes
        The two panels.
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(2, 1, figsize=(7.5, 6.5), sharex=True, layout="constrained")
    lo, hi = r.requirements.envelope
    if r.knots:
        K = np.array(r.K)
        k1 = np.array([np.interp(1.0, r.knots, K[:, j]) for j in range(K.shape[1])])
        for j, name in enumerate(["K_theta", "K_w", "K_q", "K_z"]):
            axes[0].plot(r.knots, K[:, j] / k1[j], marker="o", ms=4, lw=1.1, label=f"{name} / {name}(U0)")
        axes[0].legend(fontsize=7.5, ncol=2)
    axes[0].set_ylabel("gain / gain at U0")
    axes[0].grid(True, lw=0.3)
    axes[1].plot(r.u_ratio, r.decay, color="#1f5fb4", lw=1.2, label="slowest decay, nominal loop")
    axes[1].plot(r.u_ratio, r.decay_required, color="#d62728", lw=1.0, ls="--",
                 label=f"required: {r.requirements.decay_per_length:g} (U/U0) / T_C")
    axes[1].set_ylabel("decay (1/s)")
    axes[1].set_xlabel("speed ratio U / U0")
    axes[1].set_xlim(lo, hi)
    axes[1].grid(True, lw=0.3)
    axes[1].legend(fontsize=7.5)
    for ax in axes:
        for u in r.knots:
            ax.axvline(u, color="0.75", lw=0.6, zorder=0)
    ok = r.verification.get("passed") if r.verification else None
    axes[0].set_title(f"{r.design.name}: gains scheduled on speed ({len(r.knots)} knots; "
                      f"{'verified' if ok else 'not verified' if ok is not None else 'not checked'})", fontsize=10)
    return axes
