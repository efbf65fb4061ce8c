"""Interactive tuning of alpha, z_GB, T_C' and U0 on the live bifurcation map.

A matplotlib figure in the manner of python-control's ``sisotool``: sliders (with
steps, and a box beside each for a typed value) for the bow-to-stern plane ratio
alpha, the metacentric height z_GB (cm), the time constant T_C' and the nominal speed
U0 (m/s); the map (regions with exact edges, boundaries coloured by criticality)
redraws on every move, with the design point, which can be dragged along T_C', and
its stable speed interval in U/U0, m/s and knots.  A click on the map gives a readout
of that point (eigenvalues, damping, region, nearest boundary) and simulates the
nonlinear closed loop there; the response panel is cleared as soon as the design
changes, so nothing stale stays on screen.  With ``folds=True`` (``workbench tune
--folds``) the curves of folds of cycles, period doublings and tori of
:func:`~workbench.bifurcation.atlas.fold_atlas` are drawn too: the capture region is the
band between a subcritical Hopf curve and its fold curve.  They take seconds, so they
are computed off the hot path (in a separate process on an interactive backend), once
for each alpha, z_GB and U0 (the map does not depend on T_C'), hidden as soon as those
move and drawn when they are ready.  Reset and Undo buttons; keys 1-4 select a
slider, - and + nudge it by one step, ctrl+z undoes, escape resets.  Save design
writes a design file (asking before it overwrites one), Write report a quick report.

Redraws blit: every artist that changes is drawn over a cached background, so a
slider move costs the recomputation and the changed artists, not a full redraw
(measured under TkAgg on a real X server: ``benchmarks/tune_speed.py``).  On an
interactive backend the simulation runs on a worker thread and the report in a
separate process, with a busy message, so the window never freezes; headless (Agg,
the tests) both run at once.  Works in any interactive backend, in Jupyter with
ipympl (``%matplotlib widget``), and headless under Agg.
"""

from __future__ import annotations

import contextlib
import time
from pathlib import Path

import numpy as np
from matplotlib.widgets import Button, Slider, TextBox

from workbench.constants import RUN_DURATION
from workbench.errors import InputError
from workbench.model.design import Design
from workbench.presentation import tuner_core as core
from workbench.presentation.tune_folds import TunerFolds
from workbench.presentation.tune_outputs import TunerOutputs

__all__ = ["Tuner"]

COLOURS = {"error": "#a00000", "ok": "#1a6b1a", "busy": "#a05a00", "": "black"}
_NON_INTERACTIVE = ("backend_agg", "backend_pdf", "backend_svg", "backend_ps", "backend_pgf",
                    "backend_cairo", "backend_template", "backend_bases")


def _notebook_backend() -> bool:
    """True under ipympl (``%matplotlib widget``) or another Jupyter backend."""
    import matplotlib

    name = str(matplotlib.get_backend()).lower()
    return "ipympl" in name or name in ("widget", "nbagg") or "backend_nbagg" in name


def _interactive(fig) -> bool:
    """True on a backend with an event loop (Tk, Qt, ipympl, ...), False on Agg & co."""
    return type(fig.canvas).__module__.rsplit(".", 1)[-1] not in _NON_INTERACTIVE


class Tuner(TunerOutputs, TunerFolds):
    """The tuner window.

    Parameters
    ----------
    design : Design
        Starting design (also what Reset returns to).
    fig : matplotlib Figure, optional
        Figure to draw in (default: a new pyplot figure, 10 x 6.4 in; 9 x 6 in under
        ipympl, which fits JupyterLab's cell beside its file browser).
    levels : int
        T_C' levels of the live map (fewer than a report's, for speed).
    save_path, report_path : path, optional
        Where the buttons write (default designs/NAME-tuned.toml, reports/NAME-tuned.pdf).
    duration : float
        Length of a simulation started by a click (s).
    background : bool, optional
        Run simulations and reports off the event loop (default: on interactive
        backends).
    folds : bool
        Also draw the fold-of-cycles, period-doubling and torus curves (computed in the
        background on an interactive backend; at once, in ``update``, headless).
    """

    #: key, label, lo, hi, step, scale (slider value = scale x design value): the front ends' own
    SLIDERS = core.SLIDERS

    def __init__(self, design: Design, fig=None, *, levels: int = 64, save_path=None,
                 report_path=None, duration: float = RUN_DURATION, background: bool | None = None,
                 folds: bool = False):
        import matplotlib.pyplot as plt

        self.base = design
        self.design = design
        self.levels = levels
        self.duration = duration
        self.save_path = Path(save_path or Path("designs") / f"{design.name}-tuned.toml")
        self.report_path = Path(report_path or Path("reports") / f"{design.name}-tuned.pdf")
        notebook = fig is None and _notebook_backend()
        self.fig = fig or plt.figure(figsize=(9.0, 6.0) if notebook else (10.0, 6.4))
        f = self.fig
        if notebook:  # ipympl: a cell is about 930 px wide beside JupyterLab's file browser
            for name, value in (("header_visible", False), ("toolbar_position", "top"),
                                ("toolbar_visible", "fade-in-fade-out"), ("resizable", False)):
                with contextlib.suppress(Exception):
                    setattr(f.canvas, name, value)
        self.background = _interactive(f) if background is None else bool(background)
        # matplotlib holds widget callbacks weakly: the figure keeps its tuner alive, so
        # ``Tuner(design)`` works without the caller keeping a reference.
        f._workbench_tuner = self
        self.ax_map = f.add_axes([0.07, 0.36, 0.47, 0.57])
        self.ax_resp = f.add_axes([0.62, 0.67, 0.35, 0.26])
        self.ax_info = f.add_axes([0.60, 0.08, 0.39, 0.52])
        self.ax_info.axis("off")
        self.sliders: dict[str, Slider] = {}
        self.boxes: dict[str, TextBox] = {}
        for k, (key, label, _lo, _hi, step, _scale) in enumerate(self.SLIDERS):
            ax = f.add_axes([0.14, 0.245 - 0.05 * k, 0.30, 0.03])
            lo, hi = core.slider_range(design, key)  # no bow planes: alpha stays 0
            s = Slider(ax, label, lo, hi, valinit=core.slider_value(design, key), valstep=step)
            s.drawon = False  # the tuner blits; a slider must not ask for full redraws
            s.on_changed(lambda _v, key=key: self._changed(key))
            self.sliders[key] = s
            tb = TextBox(f.add_axes([0.50, 0.245 - 0.05 * k, 0.06, 0.03]), "", initial="")
            tb.on_submit(lambda text, key=key: self._typed(key, text))
            self.boxes[key] = tb
        f.text(0.50, 0.285, "type a value", fontsize=7, color="0.35")
        self.buttons = {}
        for name, rect, cb in (("Reset", [0.07, 0.025, 0.09, 0.045], lambda _e: self.reset()),
                               ("Undo", [0.17, 0.025, 0.09, 0.045], lambda _e: self.undo()),
                               ("Save design", [0.62, 0.025, 0.15, 0.045], lambda _e: self.save()),
                               ("Write report", [0.80, 0.025, 0.17, 0.045], lambda _e: self.write_report())):
            b = Button(f.add_axes(rect), name)
            b.on_clicked(cb)
            self.buttons[name] = b
        self.cids = [f.canvas.mpl_connect("button_press_event", self._pressed),
                     f.canvas.mpl_connect("motion_notify_event", self._moved),
                     f.canvas.mpl_connect("button_release_event", self._released),
                     f.canvas.mpl_connect("key_press_event", self._key),
                     f.canvas.mpl_connect("draw_event", self._on_draw)]
        self.message, self.message_kind = "", ""
        self.bmap = None
        self.strips = None
        self.interval = (None, None)
        self.interval_reason = None
        self.last_click = None
        self.last_simulation = None
        self.readout = None
        self.active = "T_C"
        self._history = core.History()
        self._dragging = False
        self._applying = False
        self._bg = None
        self._pending = None  # (kind, future or process, extra)
        self._confirm = None  # (path, time) of a save that would overwrite
        self._timer = None
        self.folds = bool(folds)
        if self.folds and design.gain_schedule is not None:
            raise InputError("fold curves are continued in (U/U0, T_C') for fixed gains at each T_C'; "
                             "this design is a gain schedule", source="folds")
        self.fold_atlas = None  # the FoldAtlas drawn, or None
        self._fold_key = None  # the (alpha, z_GB, U0) it belongs to
        self._fold_job = None  # (future, key) of the atlas being computed
        self.update()

    # -- state --------------------------------------------------------------------
    @property
    def history(self) -> list[dict]:
        """The states undo goes back through (slider key -> design value), oldest first."""
        return self._history.states

    def current(self) -> Design:
        """The design the sliders show, with values on the slider steps (what Save writes)."""
        return core.slider_design(self.base, {k: float(s.val) for k, s in self.sliders.items()})

    def _changed(self, key: str) -> None:
        if self._applying:
            return
        self.active = key
        self.update(pushed_by=key)

    def set(self, **values) -> None:
        """Move sliders programmatically, in design units (z_GB in m), e.g.
        ``tuner.set(alpha=0.5, z_GB=0.06)``; one update."""
        self._apply(values)
        self.update(pushed_by="set")

    def _apply(self, values: dict) -> None:
        scale = {k: sc for k, _l, _lo, _hi, _s, sc in self.SLIDERS}
        self._applying = True
        try:
            for k, v in values.items():
                self.sliders[k].set_val(float(v) * scale[k])
        finally:
            self._applying = False

    def reset(self) -> None:
        """Back to the starting design."""
        self.set(**{k: getattr(self.base, k) for k in self.sliders})
        self._say("reset to the starting design", "ok")

    def undo(self) -> None:
        """Back to the state before the last change."""
        state = self._history.undo()
        if state is None:
            self._say("nothing to undo", "")
            return
        self._apply(state)
        self.update(pushed_by=None)
        self._say("undone", "ok")

    def _push(self, key) -> None:
        self._history.push(core.design_state(self.design), key if key in self.sliders else None)

    # -- computing and drawing --------------------------------------------------------
    def _setup_map(self) -> None:
        """Create the map's artists once; ``update`` only changes their data."""
        from matplotlib.collections import LineCollection
        from matplotlib.patches import Patch

        from workbench.presentation import plots

        d, ax = self.design, self.ax_map
        from matplotlib.colors import to_rgba

        self._lut = (255 * np.array([to_rgba(plots.REGION_COLOURS[r]) for r in plots.REGION_ORDER])).astype(np.uint8)
        T = self.bmap.T_C_levels
        # the regions as an RGBA image (no colour mapping per draw): strips with exact edges
        # read on 800 columns (1/800 of the window at most across a boundary) and on four
        # rows a level, their edges interpolated between levels (no staircase one level high):
        # core.map_view's grid
        n_rows = 4 * (len(T) - 1) + 1 if len(T) > 1 else 1
        h = (T[-1] - T[0]) / max(n_rows - 1, 1)
        self.strips = ax.imshow(self._lut[np.zeros((n_rows, 800), dtype=int)],
                                origin="lower", aspect="auto", interpolation="none", zorder=0,
                                extent=(d.u_ratio_range[0], d.u_ratio_range[1], T[0] - h / 2, T[-1] + h / 2))
        self.lc = {crit: LineCollection([], colors=plots.CRITICALITY_COLOURS[crit], linewidths=1.8,
                                        label=plots.CRITICALITY_TEXT[crit] + ("" if crit else " (no l1: linear only)"))
                   for crit in ("supercritical", "subcritical", None)}
        for lc in self.lc.values():
            ax.add_collection(lc)
        (self.pitchfork_line,) = ax.plot([], [], color="black", ls="--", lw=1.6, label="P pitchfork")
        (self.interval_line,) = ax.plot([], [], color="gold", lw=3, alpha=0.9, gid="stable-interval",
                                        label="stable interval at T_C'")
        (self.point,) = ax.plot([], [], marker="*", ms=14, color="gold", mec="black", ls="none",
                                label="design point (drag it along T_C')", picker=True)
        (self.click_marker,) = ax.plot([], [], "o", mfc="none", mec="black", ms=9, ls="none",
                                       label="clicked point")
        self.fold_lines = {}
        if self.folds:
            for kind, (ls, colour, _) in plots.CYCLE_CURVE_STYLES.items():
                self.fold_lines[kind] = LineCollection([], colors=colour, linestyles=[ls], linewidths=1.6,
                                                       gid=f"cycles-{kind}")
                ax.add_collection(self.fold_lines[kind])
            # one key entry (the info panel has room for no more): LPC's style, naming the others
            self.fold_lines["LPC"].set_label("fold of cycles LPC (PD -., NS -..)")
        self.labels: list = []
        self.knots = plots.mark_knots(ax, d)  # a schedule's knots: static (the sliders do not move them)
        ax.set_xlim(*d.u_ratio_range)
        ax.set_ylim(*d.T_C_range)
        ax.set_xlabel("speed ratio U / U0")
        ax.set_ylabel("control time constant T_C'")
        self.map_title = ax.set_title(f"{d.vehicle.name}: the map at the slider values", fontsize=9.5)
        handles = [self.lc["supercritical"], self.lc["subcritical"], self.pitchfork_line,
                   self.interval_line, self.point] + ([self.knots] if self.knots is not None else [])
        handles += [self.fold_lines["LPC"]] if self.fold_lines else []
        handles += [Patch(facecolor=plots.REGION_COLOURS[r], edgecolor="0.5", label=plots.REGION_TEXT[r])
                    for r in plots.REGION_ORDER]
        self.ax_info.legend(handles=handles, loc="lower left", fontsize=7, frameon=False, ncol=2,
                            bbox_to_anchor=(0.0, 0.0))
        self.info_text = self.ax_info.text(0.0, 1.0, "", va="top", fontsize=8.5, family="monospace")
        self.help_text = self.ax_info.text(0.0, 0.52, "click the map: readout and simulation;\n"
                                           "drag the star along T_C'; keys: 1-4 select a slider,\n"
                                           "- and + one step, ctrl+z undo, escape reset",
                                           va="top", fontsize=7.5, color="0.35")
        self.msg_text = self.ax_info.text(0.0, 0.36, "", va="top", fontsize=8.5, wrap=True)
        self.resp_line, = self.ax_resp.plot([], [], lw=0.9, color="#1f5fb4", gid="response")
        self.resp_title = self.ax_resp.set_title("click the map to simulate a point", fontsize=8.5)
        self.ax_resp.set_xlabel("time (s)", fontsize=8)
        self.ax_resp.set_ylabel("theta (deg)", fontsize=8)
        self.ax_resp.tick_params(labelsize=7)
        self.ax_resp.grid(True, lw=0.3)
        for a in self._animated():
            a.set_animated(True)

    def _animated(self) -> list:
        """Every artist that changes between redraws (drawn over the cached background)."""
        arts = [self.strips, *self.lc.values(), *getattr(self, "fold_lines", {}).values(), self.pitchfork_line,
                self.interval_line, self.point,
                self.click_marker, self.info_text, self.msg_text, self.resp_line, *self.labels]
        for s in self.sliders.values():
            arts += [s.poly, s.valtext, getattr(s, "_handle", None)]
        return [a for a in arts if a is not None]

    def update(self, pushed_by="set") -> None:
        """Recompute the map for the slider values and redraw the changed artists."""
        t0 = time.perf_counter()
        try:
            d = self.current()
            view = core.map_view(d, levels=self.levels, previous=getattr(self, "_view", None))
        except InputError as exc:  # e.g. U0 at the reversal speed: say so, keep the old map
            self._say(str(exc), "error")
            return
        first = self.strips is None
        changed = first or any(getattr(d, k) != getattr(self.design, k) for k in self.sliders)
        self.design, self.bmap, self._view = d, view.bmap, view
        if first:
            self._setup_map()
        self._push(pushed_by)
        self.interval = view.interval
        self.interval_reason = view.reason
        self.strips.set_data(self._lut[view.regions])
        for t in self.labels:
            t.remove()
        self.labels = [self.ax_map.annotate(label, (u, T), xytext=(3, -11), textcoords="offset points", fontsize=9,
                                            fontweight="bold", clip_on=True, animated=True)
                       for label, u, T in view.labels]
        for crit, lc in self.lc.items():
            lc.set_segments(view.segments[crit])
        self.pitchfork_line.set_data(*view.pitchfork)
        self.interval_line.set_data(*view.interval_line())
        self.point.set_data([1.0], [d.T_C])
        if self.folds:
            self._fold_curves(d)
        self._mark_active()
        if changed and not first:  # nothing from the old design stays on screen
            self._clear_response("click the map to simulate a point")
            self.message, self.message_kind = "", ""
        self._info()
        t1 = time.perf_counter()
        self._redraw()
        self.timing = {"compute": t1 - t0, "draw": time.perf_counter() - t1}  # s, for the benchmark

    def _set_static(self, text_artist, value: str) -> None:
        """Change a text drawn in the cached background: only then is a full redraw due."""
        if text_artist.get_text() != value:
            text_artist.set_text(value)
            self._bg = None

    def _mark_active(self) -> None:
        """The selected slider's label in bold (a static artist: a full redraw if it changes)."""
        changed = False
        for key, s in self.sliders.items():
            w = "bold" if key == self.active else "normal"
            if s.label.get_fontweight() != w:
                s.label.set_fontweight(w)
                changed = True
        if changed:
            self._bg = None

    def _clear_response(self, title: str) -> None:
        self.resp_line.set_data([], [])
        self._set_static(self.resp_title, title)
        self.click_marker.set_data([], [])
        self.last_click, self.last_simulation, self.readout = None, None, None

    def _wrap(self, lines: list[str]) -> list[str]:
        """Lines folded to the width of the text panel (monospace, about 0.6 em a
        character), continued with a deeper indent."""
        import textwrap

        width_px = self.ax_info.get_position().width * self.fig.get_figwidth() * self.fig.dpi
        chars = max(30, int(width_px / (0.6 * self.info_text.get_fontsize() * self.fig.dpi / 72.0)))
        out = []
        for line in lines:
            indent = " " * (len(line) - len(line.lstrip()))
            out += textwrap.wrap(line, chars, subsequent_indent=indent + "  ", drop_whitespace=True) or [""]
        return out

    def _info(self) -> None:
        lines = core.info_lines(self.design, self.interval, self.interval_reason, self.readout)
        self.info_text.set_text("\n".join(self._wrap("\n".join(lines).split("\n"))))
        if self.help_text.get_visible() != (self.readout is None):  # a static artist: full redraw
            self.help_text.set_visible(self.readout is None)
            self._bg = None
        self.msg_text.set_text(self.message)
        self.msg_text.set_color(COLOURS.get(self.message_kind, "black"))

    def _say(self, text: str, kind: str = "") -> None:
        self.message, self.message_kind = text, kind
        if self.bmap is not None:
            self._info()
            self._redraw()

    # -- blitting -------------------------------------------------------------------
    def _on_draw(self, event) -> None:
        """After a full draw (first show, resize, savefig): cache the background of the
        screen canvas and draw the animated artists with the draw's renderer (so a saved
        figure has them too)."""
        if self.bmap is None:
            return
        canvas = self.fig.canvas
        renderer = event.renderer if event is not None else None
        try:
            screen = renderer is canvas.get_renderer()
        except Exception:  # canvases without a renderer of their own
            screen = False
        if screen and getattr(canvas, "supports_blit", False):
            self._bg = canvas.copy_from_bbox(self.fig.bbox)
        if renderer is not None:
            for a in self._animated():
                if a.get_visible():
                    a.draw(renderer)

    def _redraw(self) -> None:
        canvas = self.fig.canvas
        if self._bg is None or not getattr(canvas, "supports_blit", False):
            canvas.draw_idle()
            return
        canvas.restore_region(self._bg)
        for a in self._animated():
            if a.get_visible():
                self.fig.draw_artist(a)
        canvas.blit(self.fig.bbox)

    # -- events ---------------------------------------------------------------------
    def _near_point(self, event) -> bool:
        if event.x is None:
            return False
        px, py = self.ax_map.transData.transform((1.0, self.design.T_C))
        return (event.x - px) ** 2 + (event.y - py) ** 2 < 12 ** 2

    def _pressed(self, event) -> None:
        self._slider_drag = next((k for k, sl in self.sliders.items() if event.inaxes is sl.ax), None)
        if event.inaxes is not self.ax_map or event.xdata is None:
            return
        if self._near_point(event):
            self._dragging = True
            return
        self.simulate_at(float(event.xdata), float(event.ydata))

    def _moved(self, event) -> None:
        if not self._dragging or event.inaxes is not self.ax_map or event.ydata is None:
            return
        self.active = "T_C"
        self.sliders["T_C"].set_val(float(np.clip(event.ydata, *self.design.T_C_range)))

    def _released(self, event) -> None:
        """End a drag where the mouse was let go.  A browser backend (ipympl) may drop
        the last motion events of a drag while a frame is on its way, and matplotlib's
        Slider ignores the release's position: without this the slider (or the design
        point) would stay where the last delivered motion left it."""
        key, self._slider_drag = getattr(self, "_slider_drag", None), None
        if self._dragging:
            self._dragging = False
            if event.inaxes is self.ax_map and event.ydata is not None:
                T = float(np.clip(event.ydata, *self.design.T_C_range))
                if abs(T - self.sliders["T_C"].val) > 1e-9:
                    self.active = "T_C"
                    self.sliders["T_C"].set_val(T)
            return
        if key is None:
            return
        sl = self.sliders[key]
        _k, _label, lo, hi, step, _scale = next(x for x in self.SLIDERS if x[0] == key)
        x = float(sl.ax.transData.inverted().transform((event.x, event.y))[0])
        v = float(np.clip(lo + round((x - lo) / step) * step, lo, hi))
        if abs(v - sl.val) > 0.5 * step:
            sl.set_val(v)

    def _key(self, event) -> None:
        if any(tb.capturekeystrokes for tb in self.boxes.values()):
            return  # the keys are being typed into a box
        k = event.key or ""
        names = [key for key, *_ in self.SLIDERS]
        if k in ("1", "2", "3", "4"):
            self.active = names[int(k) - 1]
            self.update(pushed_by=None)
        elif k in ("-", "+", "=", "shift+left", "shift+right"):
            step = dict((key, st) for key, _l, _lo, _hi, st, _sc in self.SLIDERS)[self.active]
            s = self.sliders[self.active]
            sign = -1 if k in ("-", "shift+left") else 1
            s.set_val(float(np.clip(s.val + sign * step, s.valmin, s.valmax)))
        elif k in ("ctrl+z", "cmd+z"):
            self.undo()
        elif k == "escape":
            self.reset()

    def _typed(self, key: str, text: str) -> None:
        if self._applying or not text.strip():
            return
        try:
            v = core.parse_typed(key, text)
        except InputError as exc:
            self._say(str(exc), "error")
            return
        self.active = key
        self.sliders[key].set_val(v)
        self._applying = True
        try:
            self.boxes[key].set_val("")
        finally:
            self._applying = False

    # -- actions ----------------------------------------------------------------------
