"""Map figures: the bifurcation map, families and comparisons of maps, criticality panels,
trim maps, the dynamic loss and the first Lyapunov coefficient (the paper's Figs 2-4, 7-9, 14, 15)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.patches import Patch

from workbench.presentation.plots.base import (
    _HOPF_COLOURS,
    _L1_COLOURS,
    CODIM2_MARKS,
    CRITICALITY_COLOURS,
    CRITICALITY_TEXT,
    REGION_COLOURS,
    REGION_ORDER,
    REGION_TEXT,
    _axes,
    _draw_hopf,
    _label_curve,
    _region_index,
    add_region_strips,
    design_title,
    mark_knots,
    mark_points,
)

#: Codimension-2 points of cycles on the fold curves: marker and legend text.
#: How each kind of curve of cycle bifurcations is drawn: (line style, colour, key text).
CYCLE_CURVE_STYLES = {"LPC": (":", "#444444", "fold of cycles (LPC"),
                      "PD": ("-.", "#7b3294", "period doubling (PD"),
                      "NS": ((0, (5, 2, 1, 2, 1, 2)), "#1b7837", "torus, Neimark-Sacker (NS")}
CYCLE_CODIM2_MARKS = {"CPC": ("v", "cusp of cycles (CPC)"), "LPPD": ("D", "fold-flip (LPPD)"),
                      "LPNS": ("s", "fold-Neimark-Sacker (LPNS)"), "R1": ("^", "1:1 resonance (R1)"),
                      "R2": ("<", "1:2 resonance (R2)")}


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
    folds : sequence of FoldCurve, LPCCurve or SecondaryHopfCurve
        Curves of folds of cycles (LPC, dotted) and of period doublings (an LPCCurve of
        kind "PD", dash-dotted) to draw, with their codimension-2 points of cycles (CPC,
        LPPD, LPNS) marked, and the secondary equilibria's Hopf curves (thin, solid,
        with their GH points).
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
    handles += _draw_cycle_curves(ax, folds)
    handles += _marks(ax, bmap, design_point, points, points_label)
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
        # a long key (an atlas with its special points) is set tighter, clear of the
        # report's zoom below it
        tight = len(handles) > 16
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7 if tight else 8,
                  labelspacing=0.25 if tight else 0.5, frameon=False, borderaxespad=0.0)
    return ax


def _draw_cycle_curves(ax, folds) -> list:
    """The atlas's curves (cycles' LPC, PD and NS; the secondary equilibria's Hopf
    curves) with their codimension-2 points; the legend's handles."""
    handles = []
    cycle_marks, keyed = {}, set()
    for c in folds:
        kind = getattr(c, "kind", "LPC")
        if kind == "secondary_hopf":
            handles += _draw_secondary(ax, c, keyed)
            continue
        style = CYCLE_CURVE_STYLES.get(kind, CYCLE_CURVE_STYLES["LPC"])
        (ln,) = ax.plot(c.u_ratio, c.T_C, ls=style[0], lw=1.8, color=style[1], gid=c.label,
                        label=None if kind in keyed else f"{style[2]}, {'with' if c.drag else 'no'} drag)")
        if kind not in keyed:
            keyed.add(kind)
            handles.append(ln)
        for kind, u, t, _ in getattr(c, "special", ()):
            if kind in CYCLE_CODIM2_MARKS:
                cycle_marks.setdefault(kind, []).append((u, t))
    for kind, pts in cycle_marks.items():
        marker, text = CYCLE_CODIM2_MARKS[kind]
        u, t = np.array(pts).T
        (pt,) = ax.plot(u, t, marker, color="#444444", ms=6, mfc="white", ls="none", zorder=5, label=text)
        handles.append(pt)
    return handles


def _draw_secondary(ax, c, keyed: set) -> list:
    """A secondary equilibrium's Hopf curve (thin, solid), the unfolding's prediction
    near its ZH point (dotted over it) and its GH points (diamonds in the curve's colour);
    one legend entry for all of them, the first time."""
    colour = "#b35806"
    first = "secondary_hopf" not in keyed
    keyed.add("secondary_hopf")
    (ln,) = ax.plot(c.u_ratio, c.T_C, ls="-", lw=1.0, color=colour, gid=c.label, zorder=3, marker="D", ms=5,
                    mec="black", markevery=[], label="Hopf of a secondary equilibrium (Hs, no drag;\n"
                                                     "diamonds: its GH points; dotted: the ZH unfolding)"
                    if first else None)
    if len(c.predicted):
        ax.plot(c.predicted[:, 0], c.predicted[:, 1], ls=":", lw=2.2, color="black", zorder=3)
    if c.special:
        ax.plot([sp["u_ratio"] for sp in c.special], [sp["T_C"] for sp in c.special], "D", ms=5,
                color=colour, mec="black", ls="none", zorder=6)
    return [ln] if first else []


def _marks(ax, bmap, design_point: bool, points, points_label) -> list:
    """The map's points: codimension-2 points, the design point, given points and a
    schedule's knots; their legend handles."""
    d, handles = bmap.design, []
    for kind, marker, text in CODIM2_MARKS:
        pts = [p for p in getattr(bmap, "codim2", ()) if p.kind == kind]
        if pts:
            (pt,) = ax.plot([p.u_ratio for p in pts], [p.T_C for p in pts], marker=marker, ms=6, color="white",
                            mec="black", ls="none", zorder=6, label=text)
            handles.append(pt)
    handles += _predicted_tori(ax, bmap)
    if design_point:
        (pt,) = ax.plot([1.0], [d.T_C], marker="*", ms=13, color="gold", mec="black", ls="none",
                        label=f"design point (T_C' = {d.T_C:g})", zorder=5)
        handles.append(pt)
    if points:
        mark_points(ax, points, label=points_label)
        handles.append(ax.lines[-1])
    knots = mark_knots(ax, d)
    return handles + ([knots] if knots is not None else [])


def _predicted_tori(ax, bmap) -> list:
    """At each double-Hopf point, the two torus curves its normal form predicts: short
    dotted segments along their directions (a twentieth of the window)."""
    pts = [p for p in getattr(bmap, "codim2", ()) if getattr(p, "unfolding", None) is not None
           and p.unfolding.torus_directions]
    if not pts:
        return []
    du = float(np.subtract(*bmap.u_ratio_range[::-1]))
    dT = float(bmap.T_C_levels[-1] - bmap.T_C_levels[0])
    line = None
    for p in pts:
        for a, b in p.unfolding.torus_directions:
            t = 0.05 / max(np.hypot(a / du, b / dT), 1e-300)
            (line,) = ax.plot([p.u_ratio, p.u_ratio + t * a], [p.T_C, p.T_C + t * b], ls=":", lw=1.6,
                              color="tab:green", zorder=5, label="torus curves predicted at HH (normal form)")
    return [line]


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
    maps = [m for m in cmp.maps if m is not None]
    pf = [[float(np.median(b.u_ratio)) for b in m.boundaries if b.kind == "pitchfork"] for m in maps]
    shared = len(maps) > 1 and all(len(p) == len(pf[0]) and np.allclose(p, pf[0], rtol=0, atol=1e-9)
                                       for p in pf)
    n_designs = len(cmp.designs)
    for n, (d, m, s) in enumerate(zip(cmp.designs, cmp.maps, cmp.summaries, strict=True)):
        col, ls = colours[n % len(colours)], styles[n % len(styles)]
        first = True
        for b in (() if m is None else m.boundaries):
            if b.kind == "pitchfork" and shared:
                if n == 0:
                    ax.plot(b.u_ratio, b.T_C, ls="--", color="black", lw=1.6, gid=f"all:{b.label}",
                            label=f"{b.label}: every design (the reversal speed does not depend on the gains)")
                continue
            ax.plot(b.u_ratio, b.T_C, ls=ls, color=col, lw=1.5, gid=f"{d.name}:{b.label}",
                    label=d.name if first else None)
            first = False
        if first:  # no curve of its own in the window: still in the legend, and why
            why = ("no map" if m is None else
                   "no boundary in the window" + (" but the shared P" if shared else ""))
            ax.plot([], [], ls=ls, color=col, lw=1.5, label=f"{d.name} ({why})")
        if s.stable_interval is None:  # unstable at U0 or not resolved: no bar
            ax.plot([1.0], [d.T_C], marker="X", ms=10, color=col, mec="black", ls="none")
            continue
        lo, hi = s.stable_interval
        window = d.u_ratio_range if m is None else m.u_ratio_range
        lo = window[0] if lo is None else lo
        hi = window[1] if hi is None else hi
        # every bar on its design's own T_C' (widths decreasing, so each shows over the last)
        ax.plot([lo, hi], [d.T_C] * 2, color=col, lw=3 + 3 * (n_designs - 1 - n), alpha=0.45,
                solid_capstyle="butt", gid=f"{d.name}:stable")
        ax.plot([1.0], [d.T_C], marker="*", ms=12, color=col, mec="black", ls="none", zorder=5)
    ax.plot([], [], color="0.5", lw=4, alpha=0.35, label="stable interval at the design T_C'")
    if maps:
        ax.set_xlim(*maps[0].u_ratio_range)
        ax.set_ylim(maps[0].T_C_levels[0], maps[0].T_C_levels[-1])
    else:
        ax.set_xlim(*cmp.designs[0].u_ratio_range)
        ax.set_ylim(*cmp.designs[0].T_C_range)
    ax.set_xlabel("speed ratio U / U0")
    ax.set_ylabel("control time constant T_C' = T_C U0 / L")
    ax.set_title("design comparison: bifurcation boundaries", fontsize=10)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    return ax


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
