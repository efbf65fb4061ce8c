"""Figures: one function per figure, each drawing on (and returning) a matplotlib Axes.

This is the presentation layer: nothing in the numerical core imports it except
lazily, from the results' ``plot()`` methods.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.patches import Patch

__all__ = ["plot_map", "plot_family", "plot_root_locus", "save_figure", "REGION_COLOURS"]

REGION_ORDER = ("I", "II", "III", "IV", "V")
REGION_COLOURS = {"I": "#ffffff", "II": "#f6d7a7", "III": "#cfe3f3", "IV": "#d9c8ea", "V": "#f4b6b6"}
REGION_TEXT = {"I": "I stable", "II": "II real divergence", "III": "III one oscillatory pair",
               "IV": "IV pair + real divergence", "V": "V two oscillatory pairs"}
_HOPF_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b", "#17becf", "#e377c2")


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
             legend: bool = True, title: str | None = None):
    """The bifurcation map: shaded regions, labelled boundaries and the design point.

    Parameters
    ----------
    bmap : BifurcationMap
    ax : matplotlib Axes, optional
    regions : bool
        Shade regions I-V (computed on a grid if the map has none).
    design_point : bool
        Mark (U/U0 = 1, T_C' of the design).
    """
    from .analysis.maps import region_grid

    ax = _axes(ax)
    d = bmap.design
    (ulo, uhi), T = bmap.u_ratio_range, bmap.T_C_levels
    if regions:
        grid = bmap.regions or region_grid(d, np.linspace(ulo, uhi, 320), np.linspace(T[0], T[-1], 200))
        cmap = ListedColormap([REGION_COLOURS[r] for r in REGION_ORDER])
        ax.pcolormesh(grid.u_ratio, grid.T_C, _region_index(grid), cmap=cmap,
                      norm=BoundaryNorm(np.arange(-0.5, 5.5), 5), shading="nearest", rasterized=True)
    handles = []
    k = 0
    for b in bmap.boundaries:
        if b.kind == "pitchfork":
            (line,) = ax.plot(b.u_ratio, b.T_C, color="black", ls="--", lw=1.6, label=f"{b.label} pitchfork")
        else:
            (line,) = ax.plot(b.u_ratio, b.T_C, color=_HOPF_COLOURS[k % len(_HOPF_COLOURS)], lw=1.8,
                              label=f"{b.label} Hopf")
            k += 1
        handles.append(line)
        _label_curve(ax, b, line.get_color())
    if design_point:
        (pt,) = ax.plot([1.0], [d.T_C], marker="*", ms=13, color="gold", mec="black", ls="none",
                        label=f"design point (T_C' = {d.T_C:g})", zorder=5)
        handles.append(pt)
    ax.set_xlim(ulo, uhi)
    ax.set_ylim(T[0], T[-1])
    ax.set_xlabel("speed ratio U / U0")
    ax.set_ylabel("control time constant T_C' = T_C U0 / L")
    ax.set_title(title or f"{d.name}: {d.vehicle.name}, U0 = {d.U0:g} m/s, "
                 f"z_GB = {100 * d.z_GB:g} cm, alpha = {d.alpha:g}", fontsize=10)
    if legend:
        if regions:
            handles += [Patch(facecolor=REGION_COLOURS[r], edgecolor="0.5", label=REGION_TEXT[r])
                        for r in REGION_ORDER]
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
    """Boundaries of several maps overlaid, one line style per member, with a legend."""
    ax = _axes(ax)
    styles = ("-", "--", ":", "-.", (0, (5, 1, 1, 1)), (0, (3, 1)))
    colours = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")
    for n, (v, m) in enumerate(zip(family.values, family.maps)):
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


def plot_root_locus(sweep, ax=None):
    """Closed-loop eigenvalues along U/U0 (the paper's Fig. 6), coloured by U/U0."""
    ax = _axes(ax)
    u = np.repeat(sweep.u_ratio, sweep.eigenvalues.shape[1])
    ev = sweep.eigenvalues.ravel()
    sc = ax.scatter(ev.real, ev.imag, c=u, s=4, cmap="viridis")
    ax.axvline(0.0, color="0.3", lw=0.8)
    ax.axhline(0.0, color="0.3", lw=0.8)
    ax.figure.colorbar(sc, ax=ax, label="U / U0")
    ax.set_xlabel("Re lambda (1/s)")
    ax.set_ylabel("Im lambda (rad/s)")
    ax.set_title(f"closed-loop eigenvalues along U (T_C' = {sweep.T_C:g})", fontsize=10)
    return ax


def save_figure(fig, path: str | Path) -> None:
    """Write a figure atomically (a temporary file in the same folder, then rename).

    PDF and PNG metadata carry no timestamps, so the same inputs give the same bytes.
    """
    path = Path(path)
    fmt = path.suffix.lstrip(".").lower()
    meta = {"pdf": {"CreationDate": None, "ModDate": None}, "png": {"Software": None},
            "svg": {"Date": None}}.get(fmt, {})
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fig.savefig(fh, format=fmt, metadata=meta, dpi=150)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
