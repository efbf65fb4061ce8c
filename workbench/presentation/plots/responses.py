"""Response figures: eigenvalues and the root locus, time histories, the amplitude response,
cycle branches, the disturbance tolerance and the frequencies along U/U0 (Figs 5, 6)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from workbench.presentation.plots.base import (
    _axes,
    _envelope,
    _runs,
)


def plot_eigenvalues(pe, ax=None):
    """Closed-loop eigenvalues at one speed in the complex plane; the Axes.

    Parameters
    ----------
    pe : PointEigenvalues
        The eigenvalues (1/s) at one speed.
    ax : matplotlib.axes.Axes, optional
        Where to draw (default a new figure).

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _axes(ax)
    ev = np.asarray(pe.eigenvalues)
    ax.axvline(0.0, color="0.6", lw=0.8)
    ax.axhline(0.0, color="0.85", lw=0.6)
    right = ev.real >= 0
    for sel, colour, label in ((~right, "#1f5fb4", "stable"), (right, "#d62728", "unstable (Re >= 0)")):
        if sel.any():
            ax.plot(ev.real[sel], ev.imag[sel], "x", color=colour, ms=8, mew=1.6, label=label)
    ax.legend(fontsize=8, loc="best")
    ax.set_xlabel("Re lambda (1/s)")
    ax.set_ylabel("Im lambda (rad/s)")
    ax.set_title(f"{pe.design.name}: U/U0 = {pe.u_ratio:g}, T_C' = {pe.T_C:g} "
                 f"({'stable' if pe.stable else 'unstable'})", fontsize=10)
    ax.grid(True, lw=0.3)
    return ax


def plot_root_locus(sweep, ax=None, *, design_poles=(), crossings=(), colorbar: bool = True):
    """Closed-loop eigenvalues along U/U0 (the paper's Fig. 6), coloured by U/U0.

    ``design_poles``: the poles at U0 (1/s), starred; ``crossings``: (kind, omega, u)
    of the axis crossings, circled on the axis.

    Parameters
    ----------
    sweep : EigenSweep
        The eigenvalues along U/U0.
    ax : matplotlib.axes.Axes, optional
        Where to draw (default a new figure).
    design_poles : sequence of complex
        The poles at U0 (1/s), starred.
    crossings : sequence of (str, float, float)
        (kind, omega rad/s, U/U0) of the axis crossings, circled on the axis.
    colorbar : bool
        Add a colour bar of U/U0.

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _axes(ax)
    u = np.repeat(sweep.u_ratio, sweep.eigenvalues.shape[1])
    ev = sweep.eigenvalues.ravel()
    sc = ax.scatter(ev.real, ev.imag, c=u, s=1.2, lw=0, cmap="viridis", rasterized=True)
    ax.axvline(0.0, color="0.3", lw=0.8)
    ax.axhline(0.0, color="0.3", lw=0.8)
    if colorbar:
        ax.figure.colorbar(sc, ax=ax, label="U / U0")
    legend = False
    for lam in getattr(sweep, "break_points", ()):
        ax.plot([lam.real], [0.0], "D", color="#d62728", ms=6, mfc="none")
    if getattr(sweep, "break_points", ()):
        ax.plot([], [], "D", color="#d62728", mfc="none", ls="none", label="break-in / break-away")
        legend = True
    if len(design_poles):
        p = np.asarray(design_poles)
        ax.plot(p.real, p.imag, "*", color="gold", mec="black", ms=12, ls="none", zorder=5,
                label="design poles at U0")
        legend = True
    for n, (kind, w, uc) in enumerate(crossings):
        ys = [0.0] if kind != "hopf" else [w, -w]
        ax.plot([0.0] * len(ys), ys, "o", mfc="none", mec="black", ms=8, ls="none", zorder=5,
                label="axis crossing (U/U0 on page 1)" if n == 0 else None)
        ax.annotate(f"{uc:.4f}", (0.0, ys[0]), xytext=(5, 4), textcoords="offset points", fontsize=7)
        legend = True
    if legend:
        ax.legend(fontsize=8, loc="best")
    ax.set_xlabel("Re lambda (1/s)")
    ax.set_ylabel("Im lambda (rad/s)")
    ax.set_title(f"closed-loop eigenvalues along U (T_C' = {sweep.T_C:g})", fontsize=10)
    return ax


def plot_time_history(sim, axes=None):
    """theta (deg), w (m/s), z (m) and the plane angle (deg) against time; the Axes.

    Parameters
    ----------
    sim : SimulationResult
        A run with its time series.
    axes : sequence of Axes, optional
        One per panel (default a new figure).

    Returns
    -------
    sequence of matplotlib.axes.Axes
        The panels.
    """
    if axes is None:
        fig, axes = plt.subplots(4, 1, figsize=(7.5, 7.0), sharex=True, layout="constrained")
    series = [(np.degrees(sim.x[0]), "theta (deg)"), (sim.x[1], "w (m/s)"), (sim.x[3], "z (m)"),
              (np.degrees(sim.delta), "delta' (deg)")]
    for ax, (y, lab) in zip(axes, series, strict=True):
        ax.plot(*_envelope(sim.t, y), lw=0.9, color="#1f5fb4")
        ax.set_ylabel(lab)
        ax.grid(True, lw=0.3)
    if sim.settled_from:
        for ax in axes:
            ax.axvspan(sim.settled_from, sim.t_end, color="0.9", zorder=0)
    axes[-1].set_xlabel("time (s)")
    extra = (f", period {sim.period:.1f} s" if sim.period else "") + (
        f" ({sim.departure})" if sim.departure else "")
    axes[0].set_title(f"{sim.design.name} at U/U0 = {sim.u_ratio:g}: {sim.outcome.replace('_', ' ')}{extra}",
                      fontsize=10)
    return axes


def plot_profile(run, axes=None):
    """A flight through a speed profile: U/U0, pitch (deg), depth error (m) and the plane
    angle (deg, with the saturation) against time; the Axes.

    Parameters
    ----------
    run : ProfileRun
        The flight (:func:`workbench.timedomain.profile.fly_profile`).
    axes : sequence of 4 Axes, optional
        One per panel (default a new figure).

    Returns
    -------
    sequence of matplotlib.axes.Axes
        The panels.
    """
    if axes is None:
        fig, axes = plt.subplots(4, 1, figsize=(7.5, 7.5), sharex=True, layout="constrained")
    series = [(run.u_ratio, "U / U0"), (np.degrees(run.x[0]), "theta (deg)"), (run.x[3], "z (m)"),
              (np.degrees(run.delta), "delta' (deg)")]
    for ax, (y, lab) in zip(axes, series, strict=True):
        ax.plot(run.t, y, lw=0.9, color="#1f5fb4")
        ax.set_ylabel(lab)
        ax.grid(True, lw=0.3)
    sat = np.degrees(run.design.delta_sat)
    for s in (sat, -sat):
        axes[3].axhline(s, color="#d62728", lw=0.8, ls="--")
    for ax in axes:
        ax.axvspan(run.profile.duration, run.t[-1], color="0.93", zorder=0)
    axes[-1].set_xlabel("time (s)")
    gains = "scheduled gains" if run.scheduled else "fixed gains"
    axes[0].set_title(f"{run.design.name} through a speed profile ({gains}): {run.outcome.replace('_', ' ')}"
                      + (f" ({run.departure})" if run.departure else ""), fontsize=10)
    return axes


def plot_amplitude_response(resp, ax=None):
    """Pitch amplitude against U/U0 (the paper's Fig. 5): equilibria, cycles from
    simulation and from the orbit solver, and the normal-form predictions.

    Parameters
    ----------
    resp : AmplitudeResponse
        The amplitude response (Fig. 5).
    ax : matplotlib.axes.Axes, optional
        Where to draw (default a new figure).

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _axes(ax)
    for seg in resp.equilibria:
        ax.plot(seg["u_ratio"], np.zeros(len(seg["u_ratio"])), color="black",
                ls="-" if seg["stable"] else ":", lw=2.0)
    ax.plot([], [], color="black", lw=2, label="equilibrium, stable")
    ax.plot([], [], color="black", ls=":", lw=2, label="equilibrium, unstable")
    for name, pred in resp.predictions.items():
        u = np.asarray(pred["u_ratio"])
        for key, ls in (("stable", "-"), ("unstable", "--")):
            y = np.asarray(pred[key], dtype=float)
            if np.any(np.isfinite(y)):
                ax.plot(u, y, color="#2ca02c" if name.endswith("drag") else "#9467bd", ls=ls, lw=1.0,
                        label=f"prediction {name.replace('_', ' ')}, {key}")
    if resp.orbits:  # whole branches, in continuation order: solid stable, dashed unstable
        branches = sorted({o.get("branch", 0) for o in resp.orbits})
        for n_b in branches:
            pts = [o for o in resp.orbits if o.get("branch", 0) == n_b]
            u = np.array([o["u_ratio"] for o in pts])
            th = np.array([o["theta_deg"] for o in pts])
            st = np.array([o["stable"] for o in pts]).astype(int)
            for i, j in _runs(st):
                stable = bool(st[min(i + 1, j)])
                ax.plot(u[i:j + 1], th[i:j + 1], color="#1f5fb4" if stable else "#d62728",
                        ls="-" if stable else "--", lw=1.6)
        ax.plot([], [], color="#1f5fb4", lw=1.6, label="stable cycle (continuation)")
        ax.plot([], [], color="#d62728", ls="--", lw=1.6, label="unstable cycle (continuation)")
    if resp.simulations:
        cyc = [s for s in resp.simulations if s["outcome"] == "limit_cycle"]
        dep = [s for s in resp.simulations if s["outcome"] == "departed"]
        if cyc:
            ax.plot([s["u_ratio"] for s in cyc], [s["theta_deg"] for s in cyc], "x", color="black",
                    ms=7, label="stable cycle (simulation)")
        for n, s in enumerate(dep):
            ax.axvline(s["u_ratio"], color="#d62728", lw=0.6, alpha=0.5,
                       label="simulation departed (at this U/U0)" if n == 0 else None)
        conv = [s for s in resp.simulations if s["outcome"] == "converged"]
        if conv:
            ax.plot([s["u_ratio"] for s in conv], [0.0] * len(conv), "o", color="black", mfc="white", ms=5,
                    ls="none", label="simulation returned to level flight", clip_on=False, zorder=5)
    ax.set_yscale("symlog", linthresh=0.1)
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel("speed ratio U / U0")
    ax.set_ylabel("pitch amplitude (deg)")
    ax.set_title(f"{resp.design.name}: amplitude response at T_C' = {resp.T_C:g}", fontsize=10)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    return ax


def plot_cycle_branches(cb, ax=None):
    """Limit-cycle branches: pitch amplitude against U/U0, stable solid, unstable dashed,
    folds (LPC), period doublings (PD) and torus points (NS) marked; the Axes.

    Parameters
    ----------
    cb : CycleBranches
        The continued branches.
    ax : matplotlib.axes.Axes, optional
        Where to draw (default a new figure).

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _axes(ax)
    colours = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b", "#17becf")
    marks = {"LPC": ("o", "fold of cycles (LPC)"), "PD": ("s", "period doubling (PD)"),
             "NS": ("D", "torus (NS)")}
    seen = set()
    for n, b in enumerate(cb.branches):
        a = b.arrays()
        col = colours[n % len(colours)]
        x = a["parameter"]
        if len(x) == 0:
            continue
        for i, j in _runs(a["stable"].astype(int)):
            stable = bool(a["stable"][i if i == j else i + 1])
            ax.plot(x[i:j + 1], a["theta_deg"][i:j + 1], color=col, lw=1.6,
                    ls="-" if stable else "--")
        start = (f"T_C' = {b.hopf_T_C:.4f}" if cb.parameter == "T_C" else f"U/U0 = {b.hopf_u_ratio:.4f}")
        ax.plot([], [], color=col, lw=1.6, label=f"from Hopf at {start}")
        for kind, p in b.special:
            m, text = marks[kind]
            ax.plot([p.parameter(cb.parameter)], [p.amplitude["theta_deg"]], marker=m, ls="none", mfc="white",
                    mec="black", label=None if kind in seen else text)
            seen.add(kind)
    ax.plot([], [], color="0.3", ls="-", label="stable cycle")
    ax.plot([], [], color="0.3", ls="--", label="unstable cycle")
    ax.set_xlabel("T_C' = T_C U0 / L" if cb.parameter == "T_C" else "U/U0")
    ax.set_ylabel("pitch amplitude (deg, half peak-to-peak)")
    ax.set_title(f"{cb.design.name}: limit cycles at {cb.where}"
                 f" ({'with' if cb.drag else 'without'} cross-flow drag)", fontsize=10)
    ax.legend(fontsize=7, loc="best")
    ax.grid(alpha=0.3)
    return ax


def plot_tolerance(tol, ax=None):
    """The smallest disturbance not rejected along U/U0: pitch (deg, left axis) and
    heave velocity (m/s, right axis), with the unstable cycle's amplitude; the Axes.

    Parameters
    ----------
    tol : DisturbanceTolerance
        The tolerance along U/U0.
    ax : matplotlib.axes.Axes, optional
        Where to draw (default a new figure).

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _axes(ax)
    u = np.array([p.u_ratio for p in tol.points])
    th = np.array([np.nan if p.theta_deg is None else p.theta_deg for p in tol.points])
    cyc = np.array([np.nan if p.unstable_cycle_theta_deg is None else p.unstable_cycle_theta_deg
                    for p in tol.points])
    w = np.array([np.nan if p.w is None else p.w for p in tol.points])
    ax.plot(u, th, "o-", color="#1f5fb4", label="pitch disturbance not rejected (deg)")
    ax.plot(u, cyc, "s--", color="#d62728", mfc="white", label="unstable cycle, pitch amplitude (deg)")
    none = np.isnan(th)
    if none.any():
        ax.plot(u[none], np.full(none.sum(), tol.limits["theta_deg"]), "^", color="#1f5fb4", mfc="white",
                label=f"all rejected up to {tol.limits['theta_deg']:g} deg")
    ax.set_xlabel("U/U0")
    ax.set_ylabel("pitch (deg)")
    ax2 = ax.twinx()
    ax2.plot(u, w, "d:", color="#2ca02c", label="heave disturbance not rejected (m/s)")
    ax2.set_ylabel("heave velocity (m/s)")
    _twin_legend(ax, ax2)
    ax.set_title(f"{tol.design.name}: disturbance tolerance at T_C' = {tol.T_C:g}", fontsize=10)
    ax.grid(alpha=0.3)
    return ax


def plot_frequencies(sweep, marks: dict | None = None, ax=None, *, mark_label: str = "the paper's Table 1"):
    """Imaginary parts of the closed-loop eigenvalues (rad/s) against U/U0, with
    reference values {name: (U/U0, omega)} marked; the Axes."""
    ax = _axes(ax)
    u = np.repeat(sweep.u_ratio, sweep.eigenvalues.shape[1])
    ev = sweep.eigenvalues.ravel()
    keep = ev.imag > 1e-9
    unstable = keep & (ev.real > 0)
    ax.plot(u[keep & ~unstable], ev.imag[keep & ~unstable], ".", ms=1.2, color="#1f5fb4", ls="none",
            label="this model, stable pair", rasterized=True)
    ax.plot(u[unstable], ev.imag[unstable], ".", ms=1.2, color="#d62728", ls="none",
            label="this model, unstable pair", rasterized=True)
    if marks:
        ax.plot([m[0] for m in marks.values()], [m[1] for m in marks.values()], "s", mfc="white", mec="black",
                ms=6, ls="none", label=mark_label)
        for name, (x, y) in marks.items():
            ax.annotate(name, (x, y), xytext=(4, 3), textcoords="offset points", fontsize=8)
    ax.set_yscale("log")
    ax.set_xlabel("U/U0")
    ax.set_ylabel("Im lambda (rad/s)")
    ax.legend(fontsize=7, loc="best")
    ax.grid(alpha=0.3)
    return ax


def _twin_legend(ax, ax2) -> None:
    """One legend on ``ax`` for its lines and those of its twin ``ax2``."""
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=7, loc="best")


def plot_loop_margins(lm, ax=None):
    """Loop margins at the plane input along U/U0: the disk-based and classical gain
    margins (dB, left axis) and phase margins (deg, right axis), the stable interval
    around U0 shaded; the Axes.

    Parameters
    ----------
    lm : LoopMargins
        The margins along U/U0.
    ax : matplotlib.axes.Axes, optional
        Where to draw (default a new figure).

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _axes(ax)
    u, v = lm.u_ratio, lm.values
    lo = lm.lo if lm.lo is not None else float(u[0])
    hi = lm.hi if lm.hi is not None else float(u[-1])
    if np.any(lm.in_interval):
        ax.axvspan(lo, hi, color="#e8f1e0", zorder=0, label="stable interval around U0")
    ax.plot(u, v["disk_gain_db"], "-", color="#1f5fb4", label="disk gain margin (dB)")
    ax.plot(u, v["gain_db"], "--", color="#1f5fb4", label="gain margin (dB)")
    ax.axvline(1.0, color="0.5", lw=0.8, ls=":")
    ax.set_xlabel("U/U0")
    ax.set_ylabel("gain margin (dB)")
    ax.set_ylim(bottom=0.0)
    ax2 = ax.twinx()
    ax2.plot(u, v["disk_phase_deg"], "-", color="#d62728", label="disk phase margin (deg)")
    ax2.plot(u, v["phase_deg"], "--", color="#d62728", label="phase margin (deg)")
    ax2.set_ylabel("phase margin (deg)")
    ax2.set_ylim(0.0, 180.0)
    _twin_legend(ax, ax2)
    ax.set_title(f"{lm.design.name}: loop margins at the plane input", fontsize=10)
    ax.grid(alpha=0.3)
    return ax
