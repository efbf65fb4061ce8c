"""What every figure shares: colours and labels, ResultPlot (what a result's ``plot()``
returns), the Hopf-curve drawing, titles, region strips, and figures rounded and saved
byte-reproducibly."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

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
    """Draw a Hopf boundary; with l1 known, coloured by criticality run by run
    (:func:`~workbench.bifurcation.normal_form.criticality_runs`, as the tuner)."""
    from workbench.bifurcation.normal_form import criticality_label, criticality_runs

    if not colour_by_criticality or b.l1 is None:
        (ln,) = ax.plot(b.u_ratio, b.T_C, color=fallback, lw=1.8, label=f"{b.label} Hopf", gid=b.label)
        return [ln], fallback
    lines = []
    for i, j, crit in criticality_runs(b.l1):
        (ln,) = ax.plot(b.u_ratio[i:j + 1], b.T_C[i:j + 1], color=CRITICALITY_COLOURS[crit],
                        lw=1.8, gid=b.label)
        ln.set_label("_" + CRITICALITY_TEXT[crit])
        lines.append(ln)
    top = CRITICALITY_COLOURS[criticality_label(b.l1[int(np.argmax(b.T_C))])]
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


def _label_curve(ax, b, colour) -> None:
    """Write a boundary's label beside the curve, at its point of highest T_C'."""
    i = int(np.argmax(b.T_C))
    u = b.u_ratio[i]
    ax.annotate(b.label, (u, b.T_C[i]), xytext=(3, -11), textcoords="offset points",
                color=colour, fontsize=9, fontweight="bold", clip_on=True)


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


def mark_knots(ax, design):
    """A scheduled design's knots as ticks on the speed axis (triangles standing on it,
    labelled once); nothing for fixed gains.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        An Axes whose x axis is U/U0.
    design : Design
        The design.

    Returns
    -------
    matplotlib.lines.Line2D or None
        The ticks (for a legend), or None.
    """
    sched = design.gain_schedule
    if sched is None:
        return None
    knots = list(sched.u_ratio)
    from matplotlib.transforms import Bbox, TransformedBbox

    (ln,) = ax.plot(knots, [0.0] * len(knots), marker="^", ms=9, color="#333333", mec="white", ls="none",
                    transform=ax.get_xaxis_transform(), zorder=7, gid="knots",
                    label=f"knots of the gain schedule (U/U0 {', '.join(f'{k:g}' for k in knots)})")
    # clipped to the x limits whatever they are set to later (a zoom), but not at the
    # bottom spine the triangles stand on
    ln.set_clip_box(TransformedBbox(Bbox([[-0.01, -0.1], [1.01, 1.0]]), ax.transAxes))
    return ln
