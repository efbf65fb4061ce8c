"""The report's page furniture: A4 pages, tables that fit their cells, the title block,
the verdict sentence and the small formatting helpers every page uses."""

from __future__ import annotations

import os
import textwrap
from pathlib import Path

from matplotlib.figure import (
    Figure,  # pages are Figures, not pyplot: no backend is changed
)

from workbench import __version__
from workbench.linear.margins import KNOT
from workbench.model.design import Design
from workbench.presentation.report.analyses import ReportData
from workbench.progress import Progress  # noqa: F401 - the report's bar (and the name the tests use)

PAGE = (11.69, 8.27)  # A4 landscape, inches
BLUE = "#1f3f7f"

#: The title of each page, by key (the pages refer to each other by these keys).
TITLES = {
    "summary": "Design summary",
    "map": "Bifurcation map",
    "comparison": "Comparison of the designs",
    "envelope": "The designs across the speed envelope",
    "l1": "First Lyapunov coefficient and the drag term",
    "locus": "Root locus in U",
    "table": "Eigenvalues at the paper's points and at the bifurcations nearest them",
    "histories": "Time histories",
    "amplitude": "Amplitude response: cycle branches through their folds",
    "tolerance": "Disturbance tolerance: the dynamic loss of stability",
    "loop_margins": "Loop margins at the plane input along the speed",
    "robust": "Robust stability over the coefficient bands, proven",
    "differences": "Where this model differs from the paper",
    "methods": "How the numbers were computed",
}

# ----------------------------------------------------------------------------------------
# presentation helpers


def _page(title: str, number: int) -> Figure:
    fig = Figure(figsize=PAGE)
    fig.text(0.04, 0.955, f"{number}. {title}", fontsize=16, fontweight="bold", va="top")
    return fig


def _wrap(s: str, w: int = 95) -> str:
    return "\n".join(textwrap.wrap(s, w))


def _table(fig, rect, header, rows, *, col_widths=None, fontsize=8.0, title=None, row_height=None):
    """A typeset table (matplotlib's ``table``) in ``rect`` = [left, bottom, width, height]
    of the page, header shaded, no axes."""
    ax = fig.add_axes(rect)
    ax.set_axis_off()
    if title:
        ax.set_title(title, fontsize=fontsize + 1.5, loc="left", fontweight="bold", pad=4)
    if not rows:  # matplotlib cannot typeset a table without a body row
        rows = [["(none)"] + [""] * (len(header) - 1)]
    n = len(rows) + 1
    t = ax.table(cellText=[list(map(str, r)) for r in rows], colLabels=header, loc="upper left",
                 colWidths=col_widths, cellLoc="left", colLoc="left", bbox=[0, 1 - (row_height or 1 / n) * n, 1,
                                                                              (row_height or 1 / n) * n])
    t.auto_set_font_size(False)
    t.set_fontsize(fontsize)
    for (r, _), cell in t.get_celld().items():
        cell.set_linewidth(0.4)
        cell.set_edgecolor("0.6")
        if r == 0:
            cell.set_facecolor("#e8eef7")
            cell.set_text_props(fontweight="bold")
    _fit_table(fig, ax, t, fontsize)
    return ax


#: The smallest font a table is shrunk to before its long cells are wrapped (pt).
TABLE_MIN_FONTSIZE = 6.0


def _renderer(fig):
    """A renderer to measure text on (the page's own, or an Agg one for a bare Figure)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = fig.canvas if hasattr(fig.canvas, "get_renderer") else FigureCanvasAgg(fig)
    return canvas.get_renderer()


def _cell_room(ax, table, key, renderer) -> tuple[float, float]:
    """(width the text of cell ``key`` needs, width it has), in pixels."""
    cell = table.get_celld()[key]
    axw = ax.get_window_extent(renderer).width
    have = cell.get_width() * axw * (1 - 2 * cell.PAD)
    need = cell.get_text().get_window_extent(renderer).width
    return need, have


def _fit_table(fig, ax, table, fontsize: float) -> None:
    """Make every cell's text fit its cell: shrink the table's font (to at least
    TABLE_MIN_FONTSIZE), then wrap the cells that still do not fit onto two or more
    lines (matplotlib draws a cell's overflow under its neighbour: "supercritica")."""
    import textwrap

    r = _renderer(fig)
    cells = table.get_celld()
    size = fontsize
    while size > TABLE_MIN_FONTSIZE and any(n > h for n, h in (_cell_room(ax, table, k, r) for k in cells)):
        size = max(TABLE_MIN_FONTSIZE, size - 0.3)
        table.set_fontsize(size)
    for k, cell in cells.items():
        need, have = _cell_room(ax, table, k, r)
        if need <= have:
            continue
        text = cell.get_text().get_text().replace("\n", " ")
        width = max(4, int(len(text) * have / need))
        while width > 4:
            cell.get_text().set_text("\n".join(textwrap.wrap(text, width)) or text)
            if _cell_room(ax, table, k, r)[0] <= have:
                break
            width -= 1


def overflowing_texts(fig) -> list[str]:
    """Every text of a page that does not fit: a table cell's text wider or taller than
    its cell, or any text (a line, a title, a label) reaching beyond the page.  Empty
    when all fit.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        A report page.

    Returns
    -------
    list of str
        One entry per overflowing text, naming it.
    """
    from matplotlib.table import Table
    from matplotlib.text import Text

    r = _renderer(fig)
    page = fig.bbox
    out = []
    for ax in fig.axes:
        for t in ax.findobj(Table):
            for k, cell in t.get_celld().items():
                need, have = _cell_room(ax, t, k, r)
                if need > have + 0.5:
                    out.append(f"cell {k}: {cell.get_text().get_text()!r}")
                tall = cell.get_text().get_window_extent(r).height
                if tall > cell.get_height() * ax.get_window_extent(r).height + 0.5:  # rows drawn over each other
                    out.append(f"cell {k} (too low for its text): {cell.get_text().get_text()!r}")
    drawn = list(fig.texts)
    for ax in fig.axes:
        drawn += [ax.title, ax._left_title, ax._right_title] + [t for t in ax.texts if not t.get_clip_on()]
        leg = ax.get_legend()
        if leg is not None:
            drawn += list(leg.get_texts())
        if ax.axison:
            drawn += [ax.xaxis.label, ax.yaxis.label]
            for axis, (lo, hi) in ((ax.xaxis, sorted(ax.get_xlim())), (ax.yaxis, sorted(ax.get_ylim()))):
                for tick in axis.get_major_ticks():
                    if lo - 1e-12 * abs(hi - lo) <= tick.get_loc() <= hi + 1e-12 * abs(hi - lo):
                        drawn += [tick.label1, tick.label2]
    for txt in drawn:
        if not isinstance(txt, Text) or not txt.get_visible() or not txt.get_text().strip():
            continue
        e = txt.get_window_extent(r)
        if e.x0 < page.x0 - 0.5 or e.x1 > page.x1 + 0.5 or e.y0 < page.y0 - 0.5 or e.y1 > page.y1 + 0.5:
            out.append(f"beyond the page: {txt.get_text()[:60]!r}")
    return out


def _fmt(v, spec=".4g"):
    return "-" if v is None else format(v, spec)


def _speed(u: float, U0: float) -> str:
    return f"{u * U0:.2f} m/s ({u * U0 / KNOT:.2f} kn)"


def file_label(source: str) -> str:
    """A file named by its name and content hash, not by the path it was given by, so
    that the same design read by a relative or an absolute path gives the same bytes."""
    import hashlib

    p = Path(source)
    if source == "built-in" or source.startswith("preset:") or not p.is_file():
        return source
    return f"{p.name} (sha256 {hashlib.sha256(p.read_bytes()).hexdigest()[:12]})"


def report_date() -> str:
    """The date a report states (UTC, ISO): ``SOURCE_DATE_EPOCH`` if set (the
    reproducible-builds convention: the same inputs then give the same bytes on any
    day), else today."""
    import datetime

    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    if epoch and epoch.strip().isdigit():
        when = datetime.datetime.fromtimestamp(int(epoch), tz=datetime.timezone.utc)
    else:
        when = datetime.datetime.now(datetime.timezone.utc)
    return when.strftime("%Y-%m-%d")


def _title_block(fig, data: ReportData) -> None:
    """Page 1's title block: date, version, every input file with its sha256, and lines
    for the reviewer's approval."""
    import hashlib

    files = []
    for x in data.designs:
        resolved = hashlib.sha256(x.to_toml().encode()).hexdigest()[:12]
        files.append(f"design {file_label(x.source)}, resolved parameters sha256 {resolved}")
        if not x.vehicle.path.startswith("preset:"):
            files.append(f"vehicle {file_label(x.vehicle.path)}")
        else:
            files.append(f"vehicle {x.vehicle.path}")
    lines = [f"Dive-plane stability report, {report_date()}, workbench {__version__}",
             _wrap("Inputs: " + "; ".join(files), 92),
             "Checked: ____________________   Approved: ____________________   Date: ____________"]
    fig.text(0.965, 0.985, "\n".join(lines), fontsize=6.6, va="top", ha="right", color="0.15",
             bbox={"facecolor": "white", "edgecolor": "0.6", "linewidth": 0.5, "pad": 3})


def verdict(design: Design, cs) -> str:
    """The one-sentence verdict: stable interval, in U/U0, m/s and knots, and what closes it."""
    iv = cs.stable_interval()
    if iv is None:
        return f"At T_C' = {design.T_C:g} the closed loop has no verified stable speed range: {cs.stability.reason}."
    lo, hi = iv
    by = {c.u_ratio: c for c in cs.crossings}

    def side(u, default):
        if u is None:
            return default
        c = by[u]
        name = "stern-plane reversal (pitchfork)" if c.kind == "pitchfork" else "Hopf bifurcation"
        return f"a {c.criticality or ''} {name} at U/U0 = {u:.4f}".replace("  ", " ")

    lo_s = "the map's lower edge" if lo is None else f"{lo:.4f}"
    hi_s = "the map's upper edge" if hi is None else f"{hi:.4f}"
    speeds = ""
    if lo is not None and hi is not None:
        speeds = (f" ({lo * design.U0:.2f} to {hi * design.U0:.2f} m/s, "
                  f"{lo * design.U0 / KNOT:.1f} to {hi * design.U0 / KNOT:.1f} kn)")
    return (f"At T_C' = {design.T_C:g} the closed loop is stable for {lo_s} < U/U0 < {hi_s}{speeds}; "
            f"the range is closed below by {side(lo, 'nothing within the map')} and above by "
            f"{side(hi, 'nothing within the map')}.")


def _controller_text(d: Design) -> str:
    """What kind of controller a design has, in a few words."""
    return d.controller.text()


def _margin_sentence(data: ReportData) -> str:
    d, sp = data.design, data.speed
    parts = []
    if sp.hi is not None:
        parts.append(f"The upper limit is only {100 * (sp.hi - 1):.1f} % above U0." if sp.hi < 1.1 else
                     f"The upper limit is {100 * (sp.hi - 1):.1f} % above U0.")
    if data.tc is not None and data.tc.above is not None and data.tc.above.kind == "jump":
        e = data.tc.above
        parts.append(f"Slowing the controller by {100 * (e.T_C / d.T_C - 1):.1f} % (to T_C' = {e.T_C:.4f}) lets "
                     f"another Hopf boundary into the speed range: the stable range becomes U/U0 "
                     f"{_fmt(e.after[0], '.4f')}-{_fmt(e.after[1], '.4f')}.")
    lost = data.sensitivity.lost() if data.sensitivity is not None else []
    if lost:
        parts.append(f"With {', '.join(lost)} (each within its band in the vehicle file: "
                     f"{data.sensitivity.sources()}) U0 itself is unstable.")
    return " ".join(parts)
