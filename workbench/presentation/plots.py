"""Figures: one function per figure, each drawing on (and returning) a matplotlib Axes.

This is the presentation layer: nothing in the numerical core imports it except
lazily, from the results' ``plot()`` methods.  Every result's ``plot()`` returns a
:class:`ResultPlot` (python-control's ``ControlPlot`` is the model): the figure, the
axes drawn on (a 2-D array) and the lines on them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.patches import Patch

from workbench.constants import STANDARD_HEAVE_DISTURBANCE

__all__ = ["ResultPlot", "plot_sweep", "plot_eigenvalues", "plot_dynamic_loss", "plot_optimization", "plot_map",
           "plot_family", "plot_comparison", "plot_criticality_panels", "plot_trim_map", "plot_root_locus",
           "plot_time_history", "plot_l1", "plot_amplitude_response", "plot_cycle_branches", "plot_tolerance",
           "quantize_figure", "save_figure", "REGION_COLOURS", "CRITICALITY_COLOURS"]

REGION_ORDER = ("I", "II", "III", "IV", "V")
CODIM2_MARKS = (("GH", "D", "generalized Hopf (GH): l1 changes sign"),
                ("BT", "s", "Bogdanov-Takens (BT): double zero eigenvalue"),
                ("ZH", "^", "zero-Hopf (ZH): Hopf curve meets the real crossing"),
                ("HH", "v", "double Hopf (HH): two Hopf curves cross"))
REGION_COLOURS = {"I": "#ffffff", "II": "#f6d7a7", "III": "#cfe3f3", "IV": "#d9c8ea", "V": "#f4b6b6"}
REGION_TEXT = {"I": "I stable", "II": "II real divergence", "III": "III one oscillatory pair",
               "IV": "IV pair + real divergence", "V": "V two oscillatory pairs"}
_HOPF_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b", "#17becf", "#e377c2")
# branch colours where red and blue would read as criticality (the l1 page)
_L1_COLOURS = ("#2ca02c", "#9467bd", "#8c564b", "#17becf", "#e377c2", "#bcbd22", "#ff7f0e")
CRITICALITY_COLOURS = {"supercritical": "#1f5fb4", "subcritical": "#d62728", None: "#555555"}
CRITICALITY_TEXT = {"supercritical": "supercritical Hopf (l1 < 0)",
                    "subcritical": "subcritical Hopf (l1 > 0)", None: "Hopf"}


@dataclass(frozen=True)
class ResultPlot:
    """What every result's ``plot()`` returns.

    Attributes
    ----------
    figure : matplotlib.figure.Figure
    axes : ndarray of Axes, 2-D
        The axes drawn on, in the layout of the figure's panels (one row per panel
        of a time history, one column per map of a family).
    lines : ndarray of list, the shape of ``axes``
        The Line2D artists on each axes (boundaries, branches, series).
    """

    figure: object
    axes: np.ndarray
    lines: np.ndarray

    @property
    def ax(self):
        """The first (often the only) axes."""
        return self.axes.flat[0]

    @classmethod
    def of(cls, drawn) -> "ResultPlot":
        """From what a ``plot_*`` function returned: an Axes, or an array or list of them."""
        axes = np.atleast_2d(np.array(drawn, dtype=object))
        if axes.ndim > 2:
            axes = axes.reshape(axes.shape[0], -1)
        lines = np.empty(axes.shape, dtype=object)
        for idx, a in np.ndenumerate(axes):
            lines[idx] = list(a.get_lines())
        return cls(figure=axes.flat[0].figure, axes=axes, lines=lines)


def _runs(sign: np.ndarray):
    """Index ranges [i, j] (inclusive, overlapping by one point) of constant sign."""
    cuts = np.nonzero(np.diff(sign) != 0)[0]
    starts = np.r_[0, cuts]
    ends = np.r_[cuts, len(sign) - 1]
    return [(int(a), int(b)) for a, b in zip(starts, ends, strict=True)]


def _draw_hopf(ax, b, colour_by_criticality: bool, fallback: str):
    """Draw a Hopf boundary; with l1 known, coloured by criticality run by run."""
    if not colour_by_criticality or b.l1 is None:
        (ln,) = ax.plot(b.u_ratio, b.T_C, color=fallback, lw=1.8, label=f"{b.label} Hopf", gid=b.label)
        return [ln], fallback
    sign = np.sign(b.l1)
    lines = []
    for i, j in _runs(sign):
        crit = "supercritical" if sign[min(j, i + 1)] < 0 else "subcritical"
        (ln,) = ax.plot(b.u_ratio[i:j + 1], b.T_C[i:j + 1], color=CRITICALITY_COLOURS[crit],
                        lw=1.8, gid=b.label)
        ln.set_label("_" + CRITICALITY_TEXT[crit])
        lines.append(ln)
    top = CRITICALITY_COLOURS["supercritical" if b.l1[int(np.argmax(b.T_C))] < 0 else "subcritical"]
    return lines, top


def _axes(ax):
    if ax is None:
        _, ax = plt.subplots(figsize=(7.5, 5.2), layout="constrained")
    return ax


def _region_index(grid) -> np.ndarray:
    lab = grid.labels
    idx = np.zeros(lab.shape, dtype=int)
    for k, name in enumerate(REGION_ORDER):
        idx[lab == name] = k
    return idx


def plot_map(bmap, ax=None, *, regions: bool = True, design_point: bool = True,
             legend: bool = True, title: str | None = None, criticality: bool = True, loss=None,
             folds=(), points: dict | None = None, points_label: str | None = None):
    """The bifurcation map: shaded regions, labelled boundaries and the design point.

    Parameters
    ----------
    bmap : BifurcationMap
        The map.
    ax : matplotlib.axes.Axes, optional
        Where to draw (default a new figure).
    regions : bool
        Shade regions I-V (computed on a grid if the map has none).
    design_point : bool
        Mark (U/U0 = 1, T_C' of the design).
    legend : bool
        Draw the legend.
    title : str, optional
        The Axes' title (default: the design's name and every parameter that differs from its defaults).
    folds : sequence of FoldCurve
        Curves of folds of cycles (LPC) to draw, dotted.
    points : dict, optional
        {name: (U/U0, T_C')} to mark and label (the paper's points a-e), with
        ``points_label`` in the legend.
    points_label : str, optional
        The legend entry of ``points``.
    loss : DynamicLoss, optional
        Hatch the cells where the standard disturbance is not rejected although the
        loop is linearly stable (the paper's Fig. 14).
    criticality : bool
        Colour Hopf boundaries by the sign of l1 (the paper's Fig. 4 convention) when
        the map carries l1; each line's ``gid`` is its boundary's label.

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _axes(ax)
    d = bmap.design
    (ulo, uhi), T = bmap.u_ratio_range, bmap.T_C_levels
    grid = None
    present = set(REGION_ORDER)
    split_handle = None
    if regions and getattr(bmap, "strips", None) is not None:  # exact edges in U/U0
        add_region_strips(ax, bmap.strips)
        present = set(np.unique(bmap.strips.labels))
        su = getattr(bmap.strips, "split_u", ())
        if len(su):  # region edges that are no boundary of stability: drawn and explained
            (split_handle,) = ax.plot(su, bmap.strips.split_T, ls="none", marker=".", ms=1.6, color="0.3",
                                      label="two unstable real roots meet into an unstable pair\n"
                                            "(region II/III changes; no boundary of stability)")
    elif regions and bmap.regions is not None:
        grid = bmap.regions
        cmap = ListedColormap([REGION_COLOURS[r] for r in REGION_ORDER])
        ax.pcolormesh(grid.u_ratio, grid.T_C, _region_index(grid), cmap=cmap,
                      norm=BoundaryNorm(np.arange(-0.5, 5.5), 5), shading="nearest", rasterized=True)
        present = set(np.unique(grid.labels))
    handles = []
    crit_seen: set = set()
    k = 0
    for b in bmap.boundaries:
        if b.kind == "pitchfork":
            (line,) = ax.plot(b.u_ratio, b.T_C, color="black", ls="--", lw=1.6,
                              label=f"{b.label} pitchfork", gid=b.label)
            handles.append(line)
            colour = "black"
        else:
            lines, colour = _draw_hopf(ax, b, criticality, _HOPF_COLOURS[k % len(_HOPF_COLOURS)])
            k += 1
            for ln in lines:
                name = ln.get_label().lstrip("_")
                if ln.get_label().startswith("_") and name not in crit_seen:
                    crit_seen.add(name)
                    ln.set_label(name)
                    handles.append(ln)
                elif not ln.get_label().startswith("_"):
                    handles.append(ln)
        _label_curve(ax, b, colour)
    if loss is not None:
        it, iu = np.nonzero(loss.lost)
        (pt,) = ax.plot(loss.u_ratio[iu], loss.T_C[it], "x", color="black", ms=5, mew=1.2, ls="none", zorder=4,
                        label=f"stable, but {loss.disturbance_w:g} m/s heave not rejected "
                              f"({len(it)} of {int((loss.status > 0).sum())} stable cells)")
        handles.append(pt)
    for n, c in enumerate(folds):
        (ln,) = ax.plot(c.u_ratio, c.T_C, ls=":", lw=1.8, color="#444444", gid=c.label,
                        label="fold of cycles (LPC, no drag)" if n == 0 else None)
        if n == 0:
            handles.append(ln)
    for kind, marker, text in CODIM2_MARKS:
        pts = [p for p in getattr(bmap, "codim2", ()) if p.kind == kind]
        if pts:
            (pt,) = ax.plot([p.u_ratio for p in pts], [p.T_C for p in pts], marker=marker, ms=6, color="white",
                            mec="black", ls="none", zorder=6, label=text)
            handles.append(pt)
    if design_point:
        (pt,) = ax.plot([1.0], [d.T_C], marker="*", ms=13, color="gold", mec="black", ls="none",
                        label=f"design point (T_C' = {d.T_C:g})", zorder=5)
        handles.append(pt)
    if points:
        mark_points(ax, points, label=points_label)
        handles.append(ax.lines[-1])
    ax.set_xlim(ulo, uhi)
    ax.set_ylim(T[0], T[-1])
    ax.set_xlabel("speed ratio U / U0")
    ax.set_ylabel("control time constant T_C' = T_C U0 / L")
    ax.set_title(title or design_title(d), fontsize=10)
    if legend:
        if regions:  # only the regions the map has: a key entry must mean something on the page
            handles += [Patch(facecolor=REGION_COLOURS[r], edgecolor="0.5", label=REGION_TEXT[r])
                        for r in REGION_ORDER if r in present]
            if split_handle is not None:
                handles.append(split_handle)
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8,
                  frameon=False, borderaxespad=0.0)
    return ax


def _label_curve(ax, b, colour) -> None:
    """Write a boundary's label beside the curve, at its point of highest T_C'."""
    i = int(np.argmax(b.T_C))
    u = b.u_ratio[i]
    ax.annotate(b.label, (u, b.T_C[i]), xytext=(3, -11), textcoords="offset points",
                color=colour, fontsize=9, fontweight="bold", clip_on=True)


def plot_family(family, ax=None, *, title: str | None = None):
    """Boundaries of several maps overlaid, one line style per member, with a legend.

    Parameters
    ----------
    family : MapFamily
        The members' maps.
    ax : matplotlib.axes.Axes, optional
        Where to draw (default a new figure).
    title : str, optional
        The Axes' title (default: the design's name and the varied parameter).

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _axes(ax)
    styles = ("-", "--", ":", "-.", (0, (5, 1, 1, 1)), (0, (3, 1)))
    colours = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")
    for n, (v, m) in enumerate(zip(family.values, family.maps, strict=True)):
        for j, b in enumerate(m.boundaries):
            ax.plot(b.u_ratio, b.T_C, ls=styles[n % len(styles)], color=colours[n % len(colours)],
                    lw=1.5, label=f"{family.parameter} = {v:g}" if j == 0 else None)
    m0 = family.maps[0]
    ax.set_xlim(*m0.u_ratio_range)
    ax.set_ylim(m0.T_C_levels[0], m0.T_C_levels[-1])
    ax.set_xlabel("speed ratio U / U0")
    ax.set_ylabel("control time constant T_C' = T_C U0 / L")
    ax.set_title(title or f"{m0.design.name}: boundaries for several {family.parameter}", fontsize=10)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    return ax


def plot_comparison(cmp, ax=None):
    """Boundaries of several designs overlaid, one style per design, design points and
    stable intervals marked, with a legend.

    Parameters
    ----------
    cmp : Comparison
        The designs' maps and summaries.
    ax : matplotlib.axes.Axes, optional
        Where to draw (default a new figure).

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _axes(ax)
    styles = ("-", "--", ":", "-.", (0, (5, 1, 1, 1)), (0, (3, 1)))
    colours = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")
    # the reversal speed (a pitchfork) does not depend on the gains: where every design
    # has the same one it is drawn once, named so, instead of one line hiding another
    pf = [[float(np.median(b.u_ratio)) for b in m.boundaries if b.kind == "pitchfork"] for m in cmp.maps]
    shared = len(cmp.maps) > 1 and all(len(p) == len(pf[0]) and np.allclose(p, pf[0], rtol=0, atol=1e-9)
                                       for p in pf)
    n_designs = len(cmp.designs)
    for n, (d, m, s) in enumerate(zip(cmp.designs, cmp.maps, cmp.summaries, strict=True)):
        col, ls = colours[n % len(colours)], styles[n % len(styles)]
        first = True
        for b in m.boundaries:
            if b.kind == "pitchfork" and shared:
                if n == 0:
                    ax.plot(b.u_ratio, b.T_C, ls="--", color="black", lw=1.6, gid=f"all:{b.label}",
                            label=f"{b.label}: every design (the reversal speed does not depend on the gains)")
                continue
            ax.plot(b.u_ratio, b.T_C, ls=ls, color=col, lw=1.5, gid=f"{d.name}:{b.label}",
                    label=d.name if first else None)
            first = False
        if first:  # no curve of its own in the window: still in the legend, and why
            ax.plot([], [], ls=ls, color=col, lw=1.5, label=f"{d.name} (no boundary in the window"
                    + (" but the shared P)" if shared else ")"))
        if s.stable_interval is None:  # unstable at U0 or not resolved: no bar
            ax.plot([1.0], [d.T_C], marker="X", ms=10, color=col, mec="black", ls="none")
            continue
        lo, hi = s.stable_interval
        lo = m.u_ratio_range[0] if lo is None else lo
        hi = m.u_ratio_range[1] if hi is None else hi
        # every bar on its design's own T_C' (widths decreasing, so each shows over the last)
        ax.plot([lo, hi], [d.T_C] * 2, color=col, lw=3 + 3 * (n_designs - 1 - n), alpha=0.45,
                solid_capstyle="butt", gid=f"{d.name}:stable")
        ax.plot([1.0], [d.T_C], marker="*", ms=12, color=col, mec="black", ls="none", zorder=5)
    m0 = cmp.maps[0]
    ax.plot([], [], color="0.5", lw=4, alpha=0.35, label="stable interval at the design T_C'")
    ax.set_xlim(*m0.u_ratio_range)
    ax.set_ylim(m0.T_C_levels[0], m0.T_C_levels[-1])
    ax.set_xlabel("speed ratio U / U0")
    ax.set_ylabel("control time constant T_C' = T_C U0 / L")
    ax.set_title("design comparison: bifurcation boundaries", fontsize=10)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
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


def plot_criticality_panels(family):
    """One map per member, boundaries coloured by criticality, side by side (Fig. 14).

    Parameters
    ----------
    family : MapFamily
        The members' maps, with l1.

    Returns
    -------
    numpy.ndarray of matplotlib.axes.Axes
        One Axes per member.
    """
    n = len(family.maps)
    fig, axes = plt.subplots(1, n, figsize=(5.2 * n, 4.6), layout="constrained", sharey=True)
    axes = np.atleast_1d(axes)
    for ax, v, m in zip(axes, family.values, family.maps, strict=True):
        plot_map(m, ax=ax, legend=False, title=f"{family.parameter} = {v:g}")
    handles = [plt.Line2D([], [], color=CRITICALITY_COLOURS[k], lw=2, label=CRITICALITY_TEXT[k])
               for k in ("supercritical", "subcritical")]
    axes[-1].legend(handles=handles, fontsize=8, loc="lower right", framealpha=0.9)
    return axes


def plot_trim_map(tm, ax=None):
    """Crossing points of trimmed designs in the (U/U0, T_C') plane (Fig. 15).

    Parameters
    ----------
    tm : TrimMap
        The trimmed designs' crossing points.
    ax : matplotlib.axes.Axes, optional
        Where to draw (default a new figure).

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _axes(ax)
    colours = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e")
    markers = {"hopf": "o", "fold": "s", "pitchfork": "^", "multiple": "x"}
    for n, xg in enumerate(tm.x_GB):
        pts = tm.points[xg]
        for kind, mk in markers.items():
            sel = [(u, T) for T, u, k in pts if k == kind]
            if sel:
                u, T = zip(*sel, strict=True)
                ax.plot(u, T, mk, ms=3.5, color=colours[n % len(colours)], ls="none", gid=f"{xg}:{kind}",
                        label=f"x_GB = {xg:g} m, {kind}")
    d = tm.design
    ax.set_xlim(*d.u_ratio_range)
    ax.set_ylim(*d.T_C_range)
    ax.set_xlabel("speed ratio U / U0")
    ax.set_ylabel("control time constant T_C'")
    ax.set_title(f"{d.name}: crossings of the trimmed closed loop (Hopf: circles, fold: squares)", fontsize=10)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)
    return ax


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


def design_title(d, extra: str = "", width: int = 90) -> str:
    """A figure title naming the design and every parameter that differs from the
    vehicle's defaults (so a ``--set plane_scale=0.1`` shows), wrapped to ``width``.

    Parameters
    ----------
    d : Design
    extra : str
        Text appended after the parameters.
    width : int
        Characters per line.

    Returns
    -------
    str
    """
    import textwrap

    parts = [f"U0 = {d.U0:g} m/s", f"z_GB = {100 * d.z_GB:g} cm", f"alpha = {d.alpha:g}"]
    v = d.vehicle
    for name, val, default, fmt in (("plane_scale", d.plane_scale, 1.0, "{:g}"), ("C_D", d.C_D, v.C_D, "{:g}"),
                                    ("delta_sat", d.delta_sat, v.delta_sat, "{:g} rad"),
                                    ("x_GB", d.x_GB, v.x_G - v.x_B, "{:g} m")):
        if val != default:
            parts.append(f"{name} = {fmt.format(val)}")
    if d.controller_type != "pole_placement":
        parts.append(d.controller_type.replace("_", " "))
    text = f"{d.name}: {v.name}, " + ", ".join(parts) + (f"; {extra}" if extra else "")
    return "\n".join(textwrap.wrap(text, width))


def plot_dynamic_loss(loss, ax=None):
    """Where the linearly stable loop does not reject the standard disturbance: cells
    (U/U0, T_C') unstable (grey), rejected (white) and not rejected (red); the Axes.
    When no cell is lost the figure says so.

    Parameters
    ----------
    loss : DynamicLoss
        The cells' status.
    ax : matplotlib.axes.Axes, optional
        Where to draw (default a new figure).

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _axes(ax)
    cmap = ListedColormap(["#bdbdbd", "#ffffff", "#f4b6b6"])
    ax.pcolormesh(loss.u_ratio, loss.T_C, loss.status, cmap=cmap, norm=BoundaryNorm([-0.5, 0.5, 1.5, 2.5], 3),
                  shading="nearest")
    ax.set_xlabel("speed ratio U / U0")
    ax.set_ylabel("control time constant T_C'")
    ax.set_title(design_title(loss.design, f"the {loss.disturbance_w:g} m/s heave disturbance "
                                           f"({loss.duration:g} s runs)"), fontsize=10)
    stable, lost = int(np.sum(loss.status > 0)), int(np.sum(loss.status == 2))
    if not lost:
        ax.text(0.5, 0.5, f"no cell where the disturbance is not rejected\n(of {stable} linearly stable cells "
                f"on this {len(loss.T_C)} x {len(loss.u_ratio)} grid)", transform=ax.transAxes, ha="center",
                va="center", fontsize=10, bbox={"facecolor": "white", "edgecolor": "0.5"})
    ax.legend(handles=[Patch(facecolor=c, edgecolor="0.5", label=t) for c, t in
                       (("#bdbdbd", "linearly unstable"), ("#ffffff", "rejected"), ("#f4b6b6", "not rejected"))],
              fontsize=8, loc="upper right", framealpha=0.9)
    return ax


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


def plot_l1(bmap, ax=None):
    """First Lyapunov coefficient along each Hopf boundary against T_C' (the paper's
    Fig. 4); symmetric-log scale, negative = supercritical.

    Parameters
    ----------
    bmap : BifurcationMap
        A map with l1 on its Hopf curves.
    ax : matplotlib.axes.Axes, optional
        Where to draw (default a new figure).

    Returns
    -------
    matplotlib.axes.Axes
        The Axes drawn on.
    """
    ax = _axes(ax)
    k = 0
    for b in bmap.boundaries:
        if b.kind != "hopf" or b.l1 is None:
            continue
        order = np.argsort(b.T_C, kind="stable") if np.all(np.diff(b.T_C) >= 0) else np.arange(len(b.T_C))
        ax.plot(b.T_C[order], b.l1[order], color=_L1_COLOURS[k % len(_L1_COLOURS)], lw=1.5,
                label=b.label, gid=b.label)
        k += 1
    ax.axhline(0.0, color="0.3", lw=0.8)
    ax.set_yscale("symlog", linthresh=1e-4)
    if k == 0:
        ax.text(0.5, 0.5, "no Hopf boundary in the window", transform=ax.transAxes, ha="center", fontsize=10)
        lo, hi = -1.0, 1.0
    else:
        lo, hi = ax.dataLim.y0, ax.dataLim.y1
    # the half-planes in the map's criticality colours (red subcritical, blue supercritical)
    ax.axhspan(0.0, 1e6, color=CRITICALITY_COLOURS["subcritical"], alpha=0.07, zorder=0,
               label="l1 > 0: subcritical")
    ax.axhspan(-1e6, 0.0, color=CRITICALITY_COLOURS["supercritical"], alpha=0.07, zorder=0,
               label="l1 < 0: supercritical")
    ax.set_ylim(lo * 1.5 if lo < 0 else lo, hi * 1.5 if hi > 0 else max(hi, lo + 1e-3))
    ax.set_xlabel("control time constant T_C'")
    ax.set_ylabel("first Lyapunov coefficient l1")
    ax.set_title(f"{bmap.design.name}: l1 along the Hopf boundaries (l1 < 0 supercritical)", fontsize=10)
    ax.legend(fontsize=8, loc="best")
    return ax


def _envelope(t, y, n: int = 2000):
    """At most 2n points keeping each bucket's minimum and maximum, in time order: a
    long oscillation drawn at page resolution looks the same, with a fraction of the
    points (the envelope is kept exactly)."""
    t, y = np.asarray(t), np.asarray(y)
    if len(t) <= 2 * n:
        return t, y
    edges = np.linspace(0, len(t), n + 1).astype(int)
    idx = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        seg = y[a:b]
        i, j = a + int(np.argmin(seg)), a + int(np.argmax(seg))
        idx += sorted((i, j))
    idx = np.array(idx)
    return t[idx], y[idx]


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
    h1, l1 = ax.get_legend_handles_labels()
    h2, l2 = ax2.get_legend_handles_labels()
    ax.legend(h1 + h2, l1 + l2, fontsize=7, loc="best")
    ax.set_title(f"{tol.design.name}: disturbance tolerance at T_C' = {tol.T_C:g}", fontsize=10)
    ax.grid(alpha=0.3)
    return ax


#: Significant digits kept in plotted coordinates: 1e-4 of an axis is 0.02 mm on an A4
#: page, far below what can be seen, and far above the 1e-12..1e-9 relative by which
#: results differ between CPUs and BLAS kernels (issue 13).
PLOT_DIGITS = 4


def _quantize(values, digits: int = PLOT_DIGITS, span: float | None = None):
    """``values`` rounded to ``digits`` significant digits of their largest magnitude,
    or, given the axis' ``span``, to a power of ten at most 10^-digits of it (so a
    zoomed axis, 0.98-1.01 say, is not drawn in steps of 0.001)."""
    a = np.asarray(values)
    if a.dtype.kind != "f" or a.size == 0:
        return values
    if span is not None and np.isfinite(span) and span > 0:
        step = 10.0 ** (np.floor(np.log10(span)) - digits)
        return np.round(a / step) * step
    finite = np.abs(a[np.isfinite(a)])
    top = finite.max() if finite.size else 0.0
    if top == 0:
        return a
    step = 10.0 ** (np.floor(np.log10(top)) - digits + 1)
    return np.round(a / step) * step


def _xy(a, sx, sy):
    """An (n, 2) array of coordinates quantized column by column on the axes' spans."""
    a = np.asarray(a, dtype=float)
    if a.ndim != 2 or a.shape[1] != 2 or a.size == 0:
        return _quantize(a)
    return np.column_stack([_quantize(a[:, 0], span=sx), _quantize(a[:, 1], span=sy)])


def quantize_figure(fig, digits: int = PLOT_DIGITS):
    """Round every plotted coordinate of ``fig`` to ``digits`` significant digits.

    A figure's bytes then depend on the numbers only to the precision a page can show,
    not on their last bits, so the same design gives the same PDF on another CPU or
    BLAS kernel unless a value lies within about 1e-9 of a rounding boundary.  Lines,
    scatter offsets and colour values, polygons and annotation anchors are rounded;
    autoscaled limits are recomputed from the rounded data.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure, changed in place.
    digits : int
        Significant digits kept.

    Returns
    -------
    matplotlib.figure.Figure
        ``fig``.
    """
    from matplotlib.collections import Collection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Polygon, Rectangle
    from matplotlib.table import Table
    from matplotlib.text import Annotation

    for ax in fig.axes:
        arts = [a for a in ax.get_children() if not isinstance(a, Table)]  # tables hold no data
        sx, sy = (abs(float(np.diff(lim)[0])) for lim in (ax.get_xlim(), ax.get_ylim()))
        if ax.get_xscale() != "linear":
            sx = None
        if ax.get_yscale() != "linear":
            sy = None
        found = []
        for a in arts:
            found += a.findobj(lambda o: isinstance(o, (Line2D, Collection, Polygon, Annotation)))
        for a in found:
            data = a.get_transform() == ax.transData if hasattr(a, "get_transform") else False
            ux, uy = (sx, sy) if data else (None, None)
            if isinstance(a, Line2D):
                x, y = a.get_xdata(orig=True), a.get_ydata(orig=True)
                a.set_data(_quantize(np.asarray(x, dtype=float), span=ux) if np.ndim(x) else x,
                           _quantize(np.asarray(y, dtype=float), span=uy) if np.ndim(y) else y)
            elif isinstance(a, Collection):
                offs = a.get_offsets()
                if len(offs):
                    a.set_offsets(_xy(offs, sx, sy) if a.get_offset_transform() == ax.transData
                                  else _quantize(np.asarray(offs, dtype=float)))
                arr = a.get_array()
                if arr is not None and arr.dtype.kind == "f":
                    a.set_array(_quantize(arr))
            elif isinstance(a, Polygon):
                a.set_xy(_xy(a.get_xy(), ux, uy))
            elif isinstance(a, Annotation):
                a.xy = (float(_quantize(np.array([a.xy[0]], dtype=float), span=ux)[0]),
                        float(_quantize(np.array([a.xy[1]], dtype=float), span=uy)[0]))
        for rc in ax.patches:
            if isinstance(rc, Rectangle):  # axvspan and bars (a Polygon before matplotlib 3.9)
                x0, w = _quantize(np.array([rc.get_x(), rc.get_width()], dtype=float))
                y0, h = _quantize(np.array([rc.get_y(), rc.get_height()], dtype=float))
                rc.set_bounds(x0, y0, w, h)
        for tx in ax.texts:
            if tx.get_transform() == ax.transData:
                x, y = tx.get_position()
                tx.set_position((float(_quantize(np.array([x], dtype=float), span=sx)[0]),
                                 float(_quantize(np.array([y], dtype=float), span=sy)[0])))
        if ax.get_autoscalex_on() or ax.get_autoscaley_on():
            ax.relim()
            ax.autoscale_view()
        if not ax.get_autoscalex_on():
            ax.set_xlim(*_quantize(np.asarray(ax.get_xlim(), dtype=float)))
        if not ax.get_autoscaley_on():
            ax.set_ylim(*_quantize(np.asarray(ax.get_ylim(), dtype=float)))
    return fig


def save_figure(fig, path: str | Path) -> None:
    """Write a figure atomically (a temporary file in the same folder, then rename).

    PDF and PNG metadata carry no timestamps, so the same inputs give the same bytes.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or Path
        The file; its suffix picks the format (pdf, png, svg).

    Returns
    -------
    None
        The file is written (or nothing is, on an error).
    """
    from workbench._atomic import atomic_write

    path = Path(path)
    fmt = path.suffix.lstrip(".").lower()
    meta = {"pdf": {"CreationDate": None, "ModDate": None}, "png": {"Software": None},
            "svg": {"Date": None}}.get(fmt, {})
    quantize_figure(fig)
    # "tight": a long (wrapped) title or label is never cut at the figure's edge
    atomic_write(path, lambda tmp: fig.savefig(tmp, format=fmt, metadata=meta, dpi=150, bbox_inches="tight",
                                               pad_inches=0.1))


def mark_points(ax, points: dict, *, label: str | None = None):
    """Labelled markers at {name: (x, y)} (the paper's points a-e on a map)."""
    xs = [p[0] for p in points.values()]
    ys = [p[1] for p in points.values()]
    ax.plot(xs, ys, "o", ms=5, color="black", mfc="white", ls="none", zorder=6, label=label)
    for name, (x, y) in points.items():
        ax.annotate(name, (x, y), xytext=(3, 4), textcoords="offset points", fontsize=9, fontweight="bold")
    return ax


def strip_polygons(strips) -> tuple[list, list]:
    """Rectangles (vertices) and face colours of :class:`RegionStrips`, each row one
    level high, centred on its level."""
    T = np.asarray(strips.T_C)
    h = np.diff(T) if len(T) > 1 else np.array([1.0])
    lo_edge = np.concatenate([[T[0] - h[0] / 2], T[:-1] + h / 2])
    hi_edge = np.concatenate([T[:-1] + h / 2, [T[-1] + h[-1] / 2]])
    a, b = lo_edge[strips.row], hi_edge[strips.row]
    verts = [[(u0, t0), (u1, t0), (u1, t1), (u0, t1)] for u0, u1, t0,
             t1 in zip(strips.u_lo, strips.u_hi, a, b, strict=True)]
    colours = [REGION_COLOURS[REGION_ORDER[c]] for c in strips.code]
    return verts, colours


def add_region_strips(ax, strips):
    """Shade the regions from :class:`RegionStrips` (a PolyCollection, returned)."""
    from matplotlib.collections import PolyCollection

    verts, colours = strip_polygons(strips)
    pc = PolyCollection(verts, facecolors=colours, edgecolors="face", linewidths=0.3, zorder=0, rasterized=True)
    ax.add_collection(pc)
    return pc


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
