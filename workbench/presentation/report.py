"""PDF design reports: every figure and table a design review needs, reproducibly.

``build_report(designs, path)`` writes a multi-page vector PDF (A4 landscape,
matplotlib, no LaTeX).  The pages come from a registry (:data:`PAGES`: title and
builder), so their numbers and the progress total follow by themselves:

1. Design summary: the verdict, the margins (speed in U/U0, m/s and knots; T_C';
   coefficient uncertainty; the disturbance the boat survives at U0), the design, its
   gains with units, the crossings, sources and assumptions.
2. Bifurcation map, with the paper's points a-e and the codimension-2 points.
3. l1 along the Hopf boundaries (Fig. 4) and the drag term d2 at the design T_C'.
4. Root locus in U (Fig. 6) with the design poles and the axis crossings.
5. Tables 1 and 2: ours beside the paper's.
6. Time histories at a stable, a cycling and a departing point.
7. Amplitude response: whole cycle branches through their folds, simulations on top.
8. Disturbance tolerance along U/U0 (the paper's dynamic loss of stability).
9. Where this model differs from the paper, with numbers.
10. The parameter studies the design asks for (``[report] studies = [...]``).
11. How every number was computed: methods, settings, versions.

The quick analyses run first in this process; the long ones (simulations,
continuation, margins) run on two worker processes where the machine has them, and
each page is drawn as soon as what it shows is ready (page 1, which summarises
everything, is drawn last and put first).  The drawing computes nothing.  The file is
byte-identical for the same inputs and versions (no timestamps in the PDF metadata,
plotted coordinates rounded to 4 significant digits) and written atomically.
"""

from __future__ import annotations

import os
import platform
import textwrap
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_pdf import PdfPages
from matplotlib.figure import (
    Figure,  # pages are Figures, not pyplot: no backend is changed
)

from workbench import __version__
from workbench._checks import checked, designs, flag, path_like
from workbench._format import eigenvalue_text, eigenvalues_text
from workbench.linear.margins import KNOT
from workbench.model.design import Design
from workbench.presentation import plots
from workbench.progress import Progress  # noqa: F401 - the report's bar (and the name the tests use)

__all__ = ["build_report", "PAGES", "PAGE_TITLES", "verdict", "compute", "ReportData"]

PAGE = (11.69, 8.27)  # A4 landscape, inches
BLUE = "#1f3f7f"

# ----------------------------------------------------------------------------------------
# analysis: everything the pages show, computed before any page is drawn


@dataclass
class ReportData:
    """The results a report draws (see :func:`compute`)."""

    designs: list
    quick: bool
    cs: object = None
    nfs: tuple = ()
    speed: object = None
    tc: object = None
    sensitivity: object = None
    maps: list = field(default_factory=list)
    sweep: object = None
    tables: object = None
    histories: list = field(default_factory=list)  # (label, u, T, SimulationResult, why)
    amplitude: object = None
    tolerance: object = None
    studies: list = field(default_factory=list)
    summaries: tuple = ()  # several designs: their comparison rows (synthesis.compare)
    compare_tolerance: dict = field(default_factory=dict)  # design name -> DisturbanceTolerance.smallest()
    pages: dict = field(default_factory=dict)  # page title -> its number in this report
    _pending: dict = field(default_factory=dict, repr=False)  # task name -> Future

    @property
    def design(self) -> Design:
        return self.designs[0]

    def wait(self, *names: str) -> "ReportData":
        """Wait for the named long analyses (all, by default) and fill their fields.

        Names: ``tables``, ``amplitude``, ``tolerance`` (its unstable cycles come from
        the amplitude's branches), ``margins`` (``tc``, the T_C' margins),
        ``sensitivity``, ``histories``, ``studies``.
        """
        names = names or ("tables", "amplitude", "tolerance", "margins", "sensitivity", "histories", "studies",
                          "compare_tolerance")
        for name in names:
            if name == "studies":
                keys = [k for k in self._pending if k.startswith("study:")]
                if keys:
                    self.studies = [self._pending.pop(k).result() for k in keys]
                continue
            if name == "compare_tolerance":  # the first design's is page 8's own
                if self.tolerance is not None and not self.compare_tolerance:
                    self.compare_tolerance[self.design.name] = self.tolerance.smallest()
                for k in [k for k in self._pending if k.startswith("compare_tolerance:")]:
                    i = int(k.split(":")[1])
                    self.compare_tolerance[self.designs[i].name] = self._pending.pop(k).result().smallest()
                continue
            if name not in self._pending:
                continue
            if name == "tolerance":
                self.wait("amplitude")
            r = self._pending.pop(name).result()
            if name == "tolerance":
                self.tolerance = _with_cycles(r, self.amplitude.branches)
            elif name == "margins":  # T_C' below and above: two tasks
                above = self._pending.pop("margins:above").result()
                self.tc = replace(r, above=above.above)
            elif name == "sensitivity":
                self.sensitivity = r
            else:
                setattr(self, name, r)
        return self

    def page(self, title: str) -> str:
        """"page N" for the page of that title (its number follows the registry)."""
        return f"page {self.pages.get(title, '?')}"


def _task_tables(d, quick):
    from workbench.paper.verification import eigen_tables

    return eigen_tables(d, duration=600.0 if quick else 1000.0)


def _task_amplitude(d, quick):
    from workbench.paper.verification import amplitude_response

    return amplitude_response(d, n_sim=3 if quick else 6, orbit_steps=2 if quick else 4,
                              duration=1500.0 if quick else 3000.0)


def _task_tolerance(d, quick):
    """The simulations only; the unstable cycles come from the amplitude task's branches.
    The speeds are :func:`~.analysis.tolerance.tolerance_speeds` over the stable ranges
    (U0 included, clustered toward each end), as for ``workbench tolerance``."""
    from workbench.timedomain.tolerance import disturbance_tolerance

    return disturbance_tolerance(d, n_speeds=6 if quick else 8, duration=1000.0, rounds=3, cycles=False)


def _with_cycles(tol, branches):
    """The tolerance with each speed's smallest unstable cycle from the continued branches."""
    from dataclasses import replace

    pts = []
    for p in tol.points:
        amps = [q.amplitude["theta_deg"] for b in branches.branches for q in b.at(p.u_ratio) if not q.stable]
        pts.append(replace(p, unstable_cycle_theta_deg=min(amps) if amps else None))
    return replace(tol, points=tuple(pts))


def _task_histories(d, quick, cs, bmap):
    from workbench.model.control_law import family_gains
    from workbench.paper.verification import cycling_point
    from workbench.timedomain.simulate import simulate

    duration = 800.0 if quick else 2000.0
    lo, hi = cs.stable_interval() or (None, None)
    points = [("the design point", 1.0, d.T_C,
               "U0 at the design T_C'")]
    cyc = cycling_point(d, bmap)
    if cyc is not None:
        sup = [c for c in cs.crossings if c.kind == "hopf" and c.criticality == "supercritical"]
        if abs(cyc[1] - d.T_C) < 1e-9:
            why = "just past the supercritical Hopf point at the design T_C'"
        elif not sup:
            why = (f"at the design T_C' = {d.T_C:g} no Hopf crossing is supercritical, so the nearest point of the "
                   "map past a supercritical Hopf boundary with only one unstable pair is used")
        else:
            why = (f"at the design T_C' = {d.T_C:g} the supercritical Hopf point(s) at U/U0 "
                   f"{', '.join(f'{c.u_ratio:.4f}' for c in sup)} lie where another eigenvalue is already "
                   "unstable (no stable small cycle), so the nearest point of the map past a supercritical "
                   "Hopf boundary with only one unstable pair is used")
        points.append(("past the nearest supercritical Hopf point", cyc[0], cyc[1], why))
    if hi is not None:
        points.append((f"beyond the upper limit {hi:.3f}", min(hi + 0.05, d.u_ratio_range[1]), d.T_C,
                       "0.05 U0 past the upper limit"))
    return [(label, u, T, simulate(d, u, K=family_gains(d, [T])[0], duration=duration, max_extend=1.0, shorten=True),
             why) for label, u, T, why in points]


def _task_tc_margins(d, side):
    from workbench.linear.margins import tc_margins

    return tc_margins(d, sides=(side,))


def _task_sensitivity(d):
    from workbench.linear.margins import coefficient_sensitivity

    return coefficient_sensitivity(d)


def _task_study(d, name, quick):
    from workbench.paper.studies import run_study

    return run_study(d, name, levels=120 if quick else None)


class _Now:
    """The executor interface, run in this process at submission (WORKBENCH_SERIAL=1,
    one core, or no fork)."""

    def submit(self, f, *args):
        from concurrent.futures import Future

        fut = Future()
        try:
            fut.set_result(f(*args))
        except Exception as e:  # noqa: BLE001 - handed to whoever waits, as a pool would
            fut.set_exception(e)
        return fut

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


class _Pool:
    """Two forked worker processes; on an error or an interruption the tasks not yet
    started are cancelled instead of being waited for."""

    def __init__(self):
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        from workbench.synthesis.executors import _die_with_parent

        self.pool = ProcessPoolExecutor(max_workers=2, mp_context=mp.get_context("fork"), initializer=_die_with_parent)

    def submit(self, f, *args):
        return self.pool.submit(f, *args)

    def __enter__(self):
        return self

    def __exit__(self, typ, *exc):
        self.pool.shutdown(wait=True, cancel_futures=typ is not None)
        return False


def _executor():
    """Two forked processes where the machine has them; this process otherwise (the
    results are the same either way: every task is deterministic)."""
    import multiprocessing as mp

    serial = (os.environ.get("WORKBENCH_SERIAL") == "1" or (os.cpu_count() or 1) < 2
              or "fork" not in mp.get_all_start_methods())
    return _Now() if serial else _Pool()


def _start(designs, quick: bool, ex) -> ReportData:
    """The quick analyses here, the long ones submitted to ``ex``: the report draws
    pages while the rest is computed (:meth:`ReportData.wait`)."""
    from workbench.bifurcation.maps import bifurcation_map
    from workbench.bifurcation.normal_form import with_normal_forms
    from workbench.linear.crossings import find_crossings
    from workbench.linear.eigen import eigen_sweep
    from workbench.linear.margins import speed_margins

    designs = list(designs)
    d = designs[0]
    data = ReportData(designs=designs, quick=quick)
    data.cs, data.nfs = with_normal_forms(find_crossings(d))
    data.speed = speed_margins(d, data.cs)
    # longest first, so that the two workers finish together; the map is computed here
    # meanwhile, and the histories (which need it) go last
    sub = data._pending
    sub["amplitude"] = ex.submit(_task_amplitude, d, quick)
    sub["tolerance"] = ex.submit(_task_tolerance, d, quick)
    sub["margins"] = ex.submit(_task_tc_margins, d, "below")
    sub["margins:above"] = ex.submit(_task_tc_margins, d, "above")
    sub["sensitivity"] = ex.submit(_task_sensitivity, d)
    sub["tables"] = ex.submit(_task_tables, d, quick)
    for k, x in enumerate(designs[1:], start=1):  # the comparison page's tolerance of the others
        sub[f"compare_tolerance:{k}"] = ex.submit(_task_tolerance, x, quick)
    data.maps = [bifurcation_map(x, T_C_range=d.T_C_range, u_ratio_range=d.u_ratio_range,
                                 codim2=True, strips=True) for x in designs]
    if len(designs) > 1:
        from workbench.synthesis.compare import summarize

        data.summaries = tuple(summarize(x, m) for x, m in zip(designs, data.maps, strict=True))
    data.sweep = eigen_sweep(d, np.linspace(*d.u_ratio_range, 2400))
    sub["histories"] = ex.submit(_task_histories, d, quick, data.cs, data.maps[0])
    for name in getattr(d, "report_studies", ()) or ():
        sub[f"study:{name}"] = ex.submit(_task_study, d, name, quick)
    return data


def compute(designs, *, quick: bool = False) -> ReportData:
    """Every result the report shows, for ``designs`` (the first in detail).

    Parameters
    ----------
    designs : sequence of Design
    quick : bool
        Shorter simulations.
    """
    with _executor() as ex:
        data = _start(designs, quick, ex)
        data.wait()
    return data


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
    """Every text of a page that does not fit: a table cell wider than its cell, or
    any text (a line, a title, a label) reaching beyond the page.  Empty when all fit.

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
    if d.controller_type == "lqr":
        w = d.lqr
        if w.rule == "bryson":
            m = dict(w.maxima)
            parts = [f"theta {m['theta_max_deg']:g} deg", f"z {m['z_max']:g} m"]
            parts += [f"w {m['w_max']:g} m/s"] if "w_max" in m else []
            parts += [f"q {m['q_max_deg']:g} deg/s"] if "q_max_deg" in m else []
            return f"LQR, Bryson's rule ({', '.join(parts)}, plane {m['delta_max_deg']:.3g} deg)"
        return "LQR with the file's Q and R"
    if d.controller_type == "explicit":
        p = dict(d.provenance)
        if "method" in p:
            how = {"lmi": "LMI search", "direct_search": "direct search"}.get(p["method"], p["method"])
            cert = f", certified U/U0 {p['certified'][0]:.3g}-{p['certified'][1]:.3g}" if "certified" in p else ""
            return f"explicit, from workbench optimize ({how}{cert})"
        return "explicit, from the file"
    if d.controller_type == "integral":
        return "integral action, 5 poles at -1/T_C"
    return "pole placement at -1/T_C"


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


# ----------------------------------------------------------------------------------------
# pages


def _summary_page(data: ReportData, number: int) -> Figure:
    from workbench.model.control_law import design_gains, nominal_poles

    data.wait("margins", "sensitivity", "tolerance")
    d = data.design
    cs = data.cs
    v = d.vehicle
    fig = _page(PAGES[0][0], number)
    _title_block(fig, data)
    fig.text(0.04, 0.91, _wrap(verdict(d, cs), 150), fontsize=10.5, va="top", color=BLUE)
    fig.text(0.04, 0.855, _wrap(_margin_sentence(data), 175), fontsize=9, va="top", color="#7f1f1f")

    # margins
    rows = []
    sp = data.speed
    for name, u, kind in (("lower speed limit", sp.lo, sp.lo_kind), ("upper speed limit", sp.hi, sp.hi_kind)):
        if sp.status != "stable":
            continue
        rows.append([name, "edge" if u is None else f"{u:.4f}", "-" if u is None else _speed(u, d.U0),
                     "-" if u is None else f"{100 * (u - 1):+.1f} %", kind or "-"])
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
                         data.page(PAGES[7][0])])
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
    _table(fig, [0.04, 0.555, 0.58, 0.215], ["margin", "value", "speed / effect", "change", "what"],
           rows, col_widths=[0.19, 0.17, 0.33, 0.1, 0.21], fontsize=7.2, title="Margins")

    # design and gains
    K = design_gains(d)
    poles = nominal_poles(d)
    drows = [["U0", f"{d.U0:g} m/s ({d.U0 / KNOT:.2f} kn)"], ["z_GB", f"{100 * d.z_GB:g} cm"],
             ["alpha (bow/stern)", f"{d.alpha:g}"], ["T_C'", f"{d.T_C:g} (T_C = {d.T_C_seconds:.3f} s)"],
             ["x_GB", f"{d.x_GB:g} m"], ["delta_sat", f"{np.degrees(d.delta_sat):.1f} deg"],
             ["C_D, plane_scale", f"{d.C_D:g}, {d.plane_scale:g}"]]
    _table(fig, [0.04, 0.25, 0.25, 0.26], ["design", "value"], drows, col_widths=[0.45, 0.55], fontsize=7.5,
           title=f"Design {d.name}")
    units = ("rad/rad", "rad per m/s", "rad per rad/s", "rad/m", "rad per m s")
    grows = [[f"K_{n}", f"{k:.6g}", u] for n, k, u in zip(("theta", "w", "q", "z", "z_I"), K, units, strict=False)]
    ptxt = [eigenvalue_text(p) for p in poles if complex(p).imag >= 0]
    if len(set(ptxt)) == 1 and len(poles) > 1:
        grows.append(["poles at U0", f"{ptxt[0]} ({len(poles)}-fold)", "1/s"])
    else:
        grows.append(["poles at U0", ", ".join(ptxt[:2]), "1/s"])
        if len(ptxt) > 2:
            grows.append(["", ", ".join(ptxt[2:]), "1/s"])
    _table(fig, [0.31, 0.25, 0.31, 0.26], ["gain", "value", "unit"], grows,
           col_widths=[0.3, 0.45, 0.25], fontsize=7.5, title="Gains, delta = -K x: " + _controller_text(d))

    crows = [[f"{c.u_ratio:.5f}", _speed(c.u_ratio, d.U0), c.kind, f"{c.omega:.4f}", _fmt(c.l1, ".3g"),
              _fmt(c.d2, ".3g"), c.criticality or "-"] for c in cs.crossings]
    _table(fig, [0.04, 0.03, 0.58, 0.03 * (len(crows) + 1) + 0.02],
           ["U/U0", "speed", "kind", "omega (rad/s)", "l1", "d2", "criticality"], crows,
           col_widths=[0.1, 0.24, 0.12, 0.13, 0.11, 0.11, 0.19], fontsize=7.5,
           title="Crossings of the imaginary axis at the design T_C'")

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
        src.append(f"Also in this report (their boundaries on {data.page(PAGES[1][0])}):")
        for x in data.designs[1:]:
            src.append(f"  {x.name} ({file_label(x.source)})")
    fig.text(0.65, 0.79, "\n".join(src), fontsize=7.6, va="top")
    return fig


def _map_page(data: ReportData, number: int) -> Figure:
    from workbench.paper.verification import PAPER_POINTS

    fig = _page(PAGES[1][0], number)
    designs, bmaps = data.designs, data.maps
    single = len(designs) == 1
    ax = fig.add_axes([0.07, 0.09, 0.55, 0.80] if single else [0.07, 0.09 + 0.02 * len(designs) + 0.05,
                                                                0.55, 0.80 - 0.02 * len(designs) - 0.05])
    if single:
        plots.plot_map(bmaps[0], ax=ax, points={k: (u, 4.75) for k, u in PAPER_POINTS.items()},
                       points_label="the paper's points a-e (T_C' = 4.75)")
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
            lines.append(f"{s.name}: {where}, "
                         f"region I {100 * s.region_I_fraction:.1f} %, peak plane {s.peak_deflection_deg:.2f} deg")
        fig.text(0.07, 0.02, "\n".join(lines), fontsize=8, va="bottom")
    notes = []
    for p in bmaps[0].codim2:
        notes.append(p.text())
    if notes:
        fig.text(0.64, 0.30, "Codimension-2 points (solved, not read off the grid):\n" +
                 "\n".join(_wrap(n, 62) for n in notes), fontsize=7.8, va="top")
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
                     f"{100 * s.region_I_fraction:.1f} %", f"{s.peak_deflection_deg:.2f}",
                     "-" if not np.isfinite(s.peak_depth_error) else f"{s.peak_depth_error:.3g}",
                     "-" if not np.isfinite(s.steady_depth_error) else f"{s.steady_depth_error:.3g}"])
    _table(fig, [0.03, 0.86 - 0.06 * (len(rows) + 1), 0.94, 0.06 * (len(rows) + 1)],
           ["design", "controller", "stable U/U0", "speeds", "closed by", "region I", "peak plane (deg)",
            "peak depth (m)", "standing depth (m)"], rows,
           col_widths=[0.13, 0.09, 0.1, 0.19, 0.21, 0.06, 0.07, 0.07, 0.08], fontsize=7.2,
           title="The numbers that matter, per design (the map page overlays their boundaries)")
    fig.text(0.03, 0.86 - 0.06 * (len(rows) + 1) - 0.05, _wrap(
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
        g_rows.append([s.name, "[" + ", ".join(f"{k:.4g}" for k in s.K) + "]", ", ".join(poles[:3]),
                       "-" if mg.get("below_pct") is None else f"-{mg['below_pct']:.1f} %",
                       ("to the edge" if s.stable_interval is not None else "-") if mg.get("above_pct") is None
                       else f"+{mg['above_pct']:.1f} %", tol_txt])
    y2 = 0.86 - 0.06 * (len(rows) + 1) - 0.13
    _table(fig, [0.03, y2 - 0.05 * (len(g_rows) + 1), 0.94, 0.05 * (len(g_rows) + 1)],
           ["design", "gains K (SI; theta, w, q, z[, z_I])", "poles at U0 (1/s)", "below U0", "above U0",
            "smallest pitch upset not rejected (U/U0)"], g_rows,
           col_widths=[0.13, 0.27, 0.2, 0.07, 0.07, 0.26], fontsize=7.2,
           title="Gains, poles, speed margins and the disturbance each design survives")
    y3 = y2 - 0.05 * (len(g_rows) + 1) - 0.06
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


def _l1_page(data: ReportData, number: int) -> Figure:
    fig = _page(PAGES[2][0], number)
    plots.plot_l1(data.maps[0], ax=fig.add_axes([0.07, 0.09, 0.55, 0.79]))
    rows = []
    for nf in data.nfs:
        c = nf.crossing
        if c.kind != "hopf":
            continue
        Rx = abs(nf.d2) / (nf.omega0 * abs(nf.l1)) if nf.resolved and nf.l1 and nf.d2 else None
        th = nf.amplitudes(np.array([Rx]))["theta_deg"][0] if Rx else None
        rows.append([f"{c.u_ratio:.4f}", _fmt(nf.l1, ".3g"), _fmt(nf.d2, ".3g"), nf.criticality or "-",
                     nf.criticality_with_drag or "-", "-" if th is None else f"{float(np.ravel(th)[0]):.2g} deg"])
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
    from workbench.model.control_law import nominal_poles

    fig = _page(PAGES[3][0], number)
    ax = fig.add_axes([0.07, 0.09, 0.62, 0.79])
    crossings = [(c.kind, c.omega, c.u_ratio) for c in data.cs.crossings]
    plots.plot_root_locus(data.sweep, ax=ax, design_poles=nominal_poles(data.design), crossings=crossings)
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


def _table_page(data: ReportData, number: int) -> Figure:
    from workbench.paper.verification import PAPER_TABLE1, PAPER_TABLE2

    fig = _page(PAGES[4][0], number)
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
           title="Table 1: the paper's points (T_C' = 4.75 there; here the design's gains)")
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
        f"(see {data.page(PAGES[8][0])}).", 190), fontsize=8, va="top")
    return fig


def _time_history_page(data: ReportData, number: int) -> Figure:
    fig = _page(PAGES[5][0], number)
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
    fig = _page(PAGES[6][0], number)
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
        out.append(f"Branch {n + 1}: from the Hopf point at U/U0 = {start:.4f}, {len(pts)} cycles over U/U0 "
                   f"{min(u + [start]):.4f}-{max(u + [start]):.4f}, up to {max(th):.1f} deg pitch; {st} stable, "
                   f"{len(pts) - st} unstable.")
    sims = [s for s in amp.simulations]
    if sims:
        out.append("Simulations: " + "; ".join(f"{s['u_ratio']:.3f} {s['outcome'].replace('_', ' ')}"
                                                for s in sims) + ".")
    return out


def _tolerance_page(data: ReportData, number: int) -> Figure:
    fig = _page(PAGES[7][0], number)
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


def _differences_page(data: ReportData, number: int) -> Figure:
    from workbench.paper.verification import PAPER_TABLE1

    fig = _page(PAGES[8][0], number)
    d = data.design
    t = data.wait("tables").tables
    rows, ratios = [], []
    for r in t.points:
        paper = PAPER_TABLE1.get(r.label)
        if paper is None:
            continue
        ours = max((e for e in r.eigenvalues if np.imag(e) > 1e-9), key=lambda e: np.real(e), default=None)
        theirs = max((e for e in paper[0] if np.imag(e) > 0), key=lambda e: np.real(e), default=None)
        ratio = None if ours is None or theirs is None else np.imag(ours) / np.imag(theirs)
        if ratio is not None and r.u_ratio < 1.0:
            ratios.append(ratio)
        rows.append([r.label, f"{r.u_ratio:.2f}", "-" if theirs is None else eigenvalue_text(theirs),
                     "-" if ours is None else eigenvalue_text(ours), _fmt(ratio, ".2f"),
                     "unstable" if theirs is not None and np.real(theirs) > 0 else "stable",
                     "stable" if all(np.real(e) < 0 for e in r.eigenvalues) else "unstable"])
    _table(fig, [0.04, 0.55, 0.55, 0.3], ["pt", "U/U0", "paper's critical pair", "this model's", "Im ratio",
                                           "paper", "this model"], rows,
           col_widths=[0.05, 0.08, 0.24, 0.24, 0.11, 0.14, 0.14], fontsize=7.6,
           title="The critical pair at the paper's points (1/s)")
    marks = {}
    for label, (evs, _m, _p) in PAPER_TABLE1.items():
        cp = [e for e in evs if np.imag(e) > 0]
        if cp:
            from workbench.paper.verification import PAPER_POINTS

            marks[label] = (PAPER_POINTS[label], float(np.imag(max(cp, key=np.real))))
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

    def v(name):
        try:
            return version(name)
        except PackageNotFoundError:
            return "not installed"

    designs, quick = data.designs, data.quick
    fig = _page(PAGES[-1][0], number)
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
        (f"Settings: quick report (Table 1 runs of 600 s, time histories of 800 s, 3 simulated speeds on "
         f"{data.page(PAGES[6][0])}; U0 and 6 speeds clustered toward the ends of the stable range, each bracket "
         f"cut into eight in one run, on {data.page(PAGES[7][0])})." if quick else
         f"Settings: full report (Table 1 runs of 1000 s, time histories of 2000 s, 6 simulated speeds on "
         f"{data.page(PAGES[6][0])}; U0 and 8 speeds clustered toward the ends of the stable range, each bracket "
         f"cut into eight in one run, on {data.page(PAGES[7][0])})."),
        f"Versions: workbench {__version__}, Python {platform.python_version()}, numpy {v('numpy')}, scipy "
        f"{v('scipy')}, matplotlib {v('matplotlib')}, python-control {v('control')}, cvxpy {v('cvxpy')}.",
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


#: The report's pages in order: (title, builder(data, number) -> Figure).  The studies
#: the design asks for come before the last page.
PAGES = (
    ("Design summary", _summary_page),
    ("Bifurcation map", _map_page),
    ("First Lyapunov coefficient and the drag term", _l1_page),
    ("Root locus in U", _locus_page),
    ("Eigenvalues at the paper's points and at the bifurcations nearest them", _table_page),
    ("Time histories", _time_history_page),
    ("Amplitude response: cycle branches through their folds", _amplitude_page),
    ("Disturbance tolerance: the dynamic loss of stability", _tolerance_page),
    ("Where this model differs from the paper", _differences_page),
    ("How the numbers were computed", _methods_page),
)
PAGE_TITLES = tuple(t for t, _ in PAGES)

#: The order the pages are drawn in (not the order the file shows): first those whose
#: analyses are ready first, and page 1, which summarises them all, last.
_DRAW_RANK = {_table_page: 1, _differences_page: 1, _time_history_page: 2, _amplitude_page: 3,
              _tolerance_page: 4, _summary_page: 9}
_STUDY_RANK = 5


@checked(designs=designs, path=path_like, quick=flag, progress=flag)
def build_report(designs, path, *, quick: bool = False, progress: bool = True, sweep=None):
    """Write the PDF report of ``designs`` (the first is reported in detail) to ``path``.

    Parameters
    ----------
    designs : sequence of Design
        The first is reported in detail; the others' boundaries are overlaid on the map.
    path : path
        The PDF to write (atomically: all of it or nothing).
    quick : bool
        Shorter simulations (the settings are stated on the methods page).
    progress : bool
        A progress bar on standard error, when it is a terminal.
    sweep : SweepSummary, optional
        A sweep's summary (:func:`workbench.synthesis.sweep.summarize`), shown on a page
        of its own before the methods page.

    Returns
    -------
    (path, verdict sentence)
    """
    designs = list(designs)
    d = designs[0]
    studies = list(getattr(d, "report_studies", ()) or ())
    pages = list(PAGES[:-1])
    if len(designs) > 1:
        pages.insert(2, ("Comparison of the designs", _comparison_page))
    ranks = [_DRAW_RANK.get(build, 0) for _, build in pages]
    for k, name in enumerate(studies):
        pages.append((f"Parameter study: {name}",
                      lambda dt, n, k=k: _study_page(dt.wait("studies").studies[k], n)))
        ranks.append(_STUDY_RANK)
    if sweep is not None:
        pages.append((f"Coefficient uncertainty and design sweep: {sweep.spec.name}",
                      lambda dt, n: _sweep_page(sweep, n)))
        ranks.append(1)
    pages.append(PAGES[-1])
    ranks.append(0)
    prog = Progress(1 + len(pages), progress)
    path = Path(path)
    try:
        with _executor() as ex:
            prog.step("analysis")
            data = _start(designs, quick, ex)
            data.pages = {title: n for n, (title, _) in enumerate(pages, start=1)}
            _write_pdf(data, pages, ranks, path, prog)
    finally:
        prog.close()
    return path, verdict(d, data.cs)


def _page_list(pdf):
    """The list of page objects of an open PdfPages, in the order the file shows them
    (matplotlib's PdfFile.pageList; None where a matplotlib version has no such list)."""
    ensure = getattr(pdf, "_ensure_file", None)
    pages = getattr(ensure(), "pageList", None) if callable(ensure) else None
    return pages if isinstance(pages, list) else None


def _write_pdf(data: ReportData, pages, ranks, path: Path, prog) -> None:
    """Draw and write the pages as their analyses finish, in the order of ``ranks``
    (page 1, which summarises them all, last), then put the file's page list in page
    order.  The drawing order is fixed, so the bytes do not depend on which analysis
    finished first."""
    from workbench._atomic import atomic_write

    meta = {"Title": "Dive-plane stability report", "Creator": f"workbench {__version__}",
            "Producer": f"workbench {__version__} (matplotlib)", "CreationDate": None, "ModDate": None}

    def write(tmp):
        with PdfPages(tmp, metadata=meta) as pdf:
            plist = _page_list(pdf)
            order = sorted(range(len(pages)), key=lambda i: (ranks[i], i)) if plist is not None else \
                list(range(len(pages)))
            for i in order:
                title, build = pages[i]
                prog.step(title[:40])
                pdf.savefig(plots.quantize_figure(build(data, i + 1)))
            if plist is not None:
                shown = dict(zip(order, list(plist), strict=False))
                plist[:] = [shown[i] for i in range(len(pages))]

    atomic_write(path, write)
