"""The tuner in the browser: ``workbench serve`` (issue 26), a Bokeh server app.

The same tuner as the Tk window (:mod:`.tune`), with the same logic
(:mod:`.tuner_core`): sliders and typed values for alpha, z_GB, T_C' and U0; the map
with its regions, Hopf curves coloured by criticality and the pitchfork; the design
point, which can be dragged along T_C'; a click on the map gives the readout
(eigenvalues, damping, region, nearest boundary) and simulates the nonlinear loop there
on a worker thread; Undo and Reset; Save design downloads the design file; Write report
writes a quick report in a separate process and downloads it when it is done.

The computation is on the server; the page gets arrays, not pictures: the regions as a
grid of region indices (one byte a cell, coloured in the browser), the curves as
coordinates.  Each browser session has its own tuner: sessions do not see each other's
moves.  Bad input from the page (a value out of range, text in a number box) gives a
message in the page and changes nothing; no exception reaches the page.  The server
writes nothing but a report's temporary folder, removed once the report is sent.

Requires Bokeh (``pip install ".[web]"``).
"""

from __future__ import annotations

import contextlib
import shutil
import threading
from concurrent.futures import BrokenExecutor, ThreadPoolExecutor
from functools import partial

import numpy as np

from workbench.constants import RUN_DURATION
from workbench.errors import InputError
from workbench.model.design import Design
from workbench.presentation import tuner_core as core
from workbench.presentation.web_folds import WebFolds
from workbench.presentation.web_loops import _ServerLoop, map_workers, stop_on_sigterm
from workbench.presentation.web_outputs import WebOutputs

__all__ = ["WebTuner", "make_app", "map_workers", "serve"]

#: The download of a file the server sends (``files`` source: name, mime, b64, n).
_DOWNLOAD_JS = """
const d = source.data;
if (!d.name || d.name.length === 0 || !d.b64[0]) { return; }
const raw = atob(d.b64[0]);
const bytes = new Uint8Array(raw.length);
for (let i = 0; i < raw.length; i++) { bytes[i] = raw.charCodeAt(i); }
const blob = new Blob([bytes], {type: d.mime[0]});
const a = document.createElement("a");
a.href = URL.createObjectURL(blob);
a.download = d.name[0];
document.body.appendChild(a);
a.click();
a.remove();
"""

#: What a T_C' move changes (the stable interval, the design point, the clicked point) is
#: drawn on the plot's overlay layer: the page repaints that layer alone and keeps the
#: map's image and curves (the primary layer) as they are.  Bokeh clips only the
#: primary layer's glyphs to the frame; renderers tagged so are clipped too, by this
#: page script (else a zoomed map shows the interval drawn over its axes).
_OVER = dict(level="overlay")
_CLIP_OVERLAYS_JS = """
const {GlyphRendererView} = Bokeh.require('models/renderers/glyph_renderer');
Object.defineProperty(GlyphRendererView.prototype, 'needs_clip', {configurable: true,
  get() { return this.model.level === 'overlay' && this.model.tags.includes('clip-to-frame'); }});
"""

COLOURS = {"error": "#a00000", "ok": "#1a6b1a", "busy": "#a05a00", "": "black"}


class WebTuner(WebFolds, WebOutputs):
    """One browser session's tuner (a Bokeh document).

    Parameters
    ----------
    doc : bokeh.document.Document
        The session's document (the app adds its layout to it).
    design : Design
        The starting design (also what Reset returns to).
    levels : int
        T_C' levels of the live map.
    duration : float
        Length of a simulation started by a click (s).
    loop : _ServerLoop or notebook._KernelLoop, optional
        Where its deferred work runs: the server session's document (default) or, in a
        notebook, the kernel's event loop (:func:`~workbench.presentation.notebook.tuner`).
    stretch : bool
        Fit the figures to the width of the page's container (a notebook cell) instead
        of fixed sizes.
    maps : concurrent.futures.Executor, optional
        Where the maps of the page's moves are computed (``serve`` and :func:`tuner`
        pass the worker processes every session shares).  A move that changes the map
        is then answered at once with the new design's exact stable interval over the
        old map, dimmed and titled as stale, and the new map is drawn when the worker
        has it; the event loop stays free for the other sessions meanwhile.  Without
        one (the default, and :meth:`set`), every map is computed before the reply.
    folds : bool
        Start with the curves of cycle bifurcations on (the page's checkbox): the
        fold-of-cycles, period-doubling and torus curves of
        :func:`~workbench.bifurcation.atlas.fold_atlas`, computed in a process of the
        session's own, once for each alpha, z_GB and U0, hidden the moment those move
        and drawn when ready.
    """

    def __init__(self, doc, design: Design, *, levels: int = 64, duration: float = RUN_DURATION,
                 loop=None, stretch: bool = False, maps=None, folds: bool = False):
        from bokeh.layouts import column, row
        from bokeh.models import Button, CheckboxGroup, ColumnDataSource, CustomJS, Div, Pane, PreText

        from workbench.presentation import plots

        self.doc, self.base, self.design = doc, design, design
        self._loop = loop if loop is not None else _ServerLoop(doc)
        self._stretch = bool(stretch)
        self.levels, self.duration = levels, duration
        self.history = core.History()
        self.view: core.MapView | None = None
        self.readout = None
        self.last_simulation = None
        self.messages: list[str] = []
        self._pending_update = False
        self._applying = False
        self._pool = ThreadPoolExecutor(max_workers=1)
        self._report = None  # (process, folder, pdf, stderr lines, their reader) of the report being written
        self._report_shown = None  # the progress (n, total, label) last shown
        self._report_cb = None
        self._generation = 0  # counts designs shown: a simulation of an older one is dropped
        self.fold_atlas = None  # the FoldAtlas drawn, or None
        self._fold_key = None  # the (alpha, z_GB, U0) it belongs to
        self._fold_cache = (None, None)  # (key, atlas) last computed: a toggle off and on reuses it
        self._fold_job = None  # (future, key) of the atlas being computed
        self._fold_pool = None
        self._closed = False
        self._maps = maps
        self._map_job = None  # the design whose map a worker is computing
        self._shown_stale = False  # the map on the page is dimmed as stale
        self._sim_status = ""

        d = design
        self._slider_widgets(d)
        # fixed sizes: a text that changes must not lay the page out again
        self.message = Div(text="", width=560, height=40, name="message")
        self.info = PreText(text="", width=560, height=190, name="info")
        self.buttons = {}
        for label, cb in (("Reset", self.reset), ("Undo", self.undo), ("Save design", self.save),
                          ("Write report", self.write_report)):
            size = dict(sizing_mode="stretch_width", min_width=90) if self._stretch else dict(width=120)
            b = Button(label=label, **size, name=f"button-{label.lower().replace(' ', '-')}")
            b.on_click(lambda _e=None, cb=cb: self._guarded(cb))
            self.buttons[label] = b

        self.map = self._map_figure(d)
        self.response = self._response_figure()
        schedule = design.gain_schedule is not None
        self.folds = CheckboxGroup(labels=["cycle-fold curves (LPC, PD, NS: computed in seconds)" if not schedule
                                           else "cycle-fold curves: not for a gain schedule"],
                                   active=[0] if folds and not schedule else [], disabled=schedule, name="folds")
        self.folds.on_change("active", lambda _a, _o, _n: self._guarded(self._folds_toggled))
        self._fold_legend()
        self.files = ColumnDataSource(dict(name=[], mime=[], b64=[], n=[]), name="files")
        self.files.js_on_change("data", CustomJS(args=dict(source=self.files), code=_DOWNLOAD_JS))
        self._downloads = 0

        controls = [row(self.sliders[k], self.boxes[k]) for k, *_ in core.SLIDERS]
        buttons = row(*self.buttons.values(), **(dict(sizing_mode="stretch_width") if self._stretch else {}))
        key = " ".join(f'<span style="background:{plots.REGION_COLOURS[r]};border:1px solid #888;'
                       f'padding:0 6px">&nbsp;</span> {_escape(plots.REGION_TEXT[r])}&nbsp;&nbsp;'
                       for r in plots.REGION_ORDER)
        help_ = Div(text=f"<small>{key}<br>click the map: readout and simulation; drag the star along T_C'; "
                         "type a value in a box and press Enter</small>", width=560)
        fit = dict(sizing_mode="stretch_width") if self._stretch else {}
        # the texts that change in Panes: a new text relays out its pane alone, not the figures beside it
        info, message = Pane(elements=[self.info]), Pane(elements=[self.message])
        self.layout = row(column(self.map, *controls, **fit),
                          column(self.response, info, help_, self.folds, message, buttons, **fit), name="tuner", **fit)
        doc.add_root(self.layout)
        doc.add_root(self.files)  # drawn by no glyph: a root of its own, so that the page has it
        doc.js_on_event("document_ready", CustomJS(code=_CLIP_OVERLAYS_JS))
        doc.title = f"workbench tuner: {d.name}"
        doc.on_session_destroyed(lambda _ctx: self.close())
        self.refresh(pushed_by="start")

    def _slider_widgets(self, d: Design) -> None:
        """A slider and a box for typed values for each tuned parameter."""
        from bokeh.models import Slider, TextInput

        self.sliders, self.boxes = {}, {}
        for key, label, _lo, _hi, step, _scale in core.SLIDERS:
            lo, hi = core.slider_range(d, key)
            s = Slider(start=lo, end=hi, step=step, value=core.slider_value(d, key), title=label, width=330,
                       name=f"slider-{key}")
            s.on_change("value", partial(self._slider_moved, key))
            self.sliders[key] = s
            tb = TextInput(value="", placeholder="type a value", width=110, name=f"box-{key}")
            # Enter submits (the box's "change" is not sent on Enter in a JupyterLab cell)
            tb.on_event("value_submit", lambda ev, key=key: self._typed(key, "value", None, ev.value))
            self.boxes[key] = tb

    def _map_figure(self, d: Design):
        """The map's figure and its sources: regions as byte indices coloured in the
        browser, curves as coordinates, the design point to drag."""
        from bokeh.models import ColumnDataSource, LabelSet, LinearColorMapper, PointDrawTool, TapTool
        from bokeh.plotting import figure

        from workbench.presentation import plots

        lo_u, hi_u = d.u_ratio_range
        lo_T, hi_T = d.T_C_range
        size = dict(sizing_mode="stretch_width", min_width=420) if self._stretch else dict(width=640)
        p = figure(**size, height=460, x_range=(lo_u, hi_u), y_range=(lo_T, hi_T), tools="pan,wheel_zoom,reset",
                   x_axis_label="speed ratio U / U0", y_axis_label="control time constant T_C'",
                   title=f"{d.vehicle.name}: the map at the slider values", name="map")
        palette = [plots.REGION_COLOURS[r] for r in plots.REGION_ORDER]
        self._mapper = LinearColorMapper(palette=palette, low=-0.5, high=len(palette) - 0.5)
        self.src_regions = ColumnDataSource(dict(image=[np.zeros((2, 2), dtype=np.uint8)], x=[lo_u], y=[lo_T],
                                                 dw=[hi_u - lo_u], dh=[hi_T - lo_T]))
        self._image = p.image(image="image", x="x", y="y", dw="dw", dh="dh", source=self.src_regions,
                              color_mapper=self._mapper, level="image")
        self._map_title = p.title.text
        self.src_hopf = {}
        for crit in ("supercritical", "subcritical", None):
            src = ColumnDataSource(dict(xs=[], ys=[]))
            kw = dict(legend_label=plots.CRITICALITY_TEXT[crit]) if crit else {}  # no l1: drawn, not keyed
            p.multi_line(xs="xs", ys="ys", source=src, line_width=2, color=plots.CRITICALITY_COLOURS[crit], **kw)
            self.src_hopf[crit] = src
        self.src_pitchfork = ColumnDataSource(dict(x=[], y=[]))
        p.line("x", "y", source=self.src_pitchfork, color="black", line_dash="dashed", line_width=1.8,
               legend_label="P pitchfork")
        self.src_folds, self._fold_renderers, self._fold_items = {}, [], []  # made when first asked for
        self.src_interval = ColumnDataSource(dict(x=[], y=[]))
        p.line("x", "y", source=self.src_interval, color="gold", line_width=4, alpha=0.9,
               legend_label="stable interval at T_C'", **_OVER)
        self.src_labels = ColumnDataSource(dict(x=[], y=[], text=[]))
        p.add_layout(LabelSet(x="x", y="y", text="text", source=self.src_labels, x_offset=3, y_offset=-14,
                              text_font_size="10pt", text_font_style="bold"))
        self.src_click = ColumnDataSource(dict(x=[], y=[]))
        p.scatter("x", "y", source=self.src_click, marker="circle", size=11, fill_alpha=0, line_color="black",
                  line_width=1.5, **_OVER)
        self.src_point = ColumnDataSource(dict(x=[1.0], y=[d.T_C]))
        pt = p.scatter("x", "y", source=self.src_point, marker="star", size=20, fill_color="gold",
                       line_color="black", legend_label="design point (drag it along T_C')", **_OVER)
        for r in p.renderers:  # (tags given to a glyph method go to the glyph)
            if r.level == "overlay":
                r.tags = ["clip-to-frame"]
        drag = PointDrawTool(renderers=[pt], add=False, drag=True, num_objects=1)
        p.add_tools(drag, TapTool())
        p.toolbar.active_tap = None
        p.toolbar.active_drag = drag
        p.legend.label_text_font_size = "8pt"
        p.add_layout(p.legend[0], "below")
        p.legend.orientation = "horizontal"
        p.legend.ncols = 3
        p.on_event("tap", self._tapped)
        self.src_point.on_change("data", self._point_dragged)
        return p


    def _response_figure(self):
        """The simulation's pitch angle against time."""
        from bokeh.models import ColumnDataSource
        from bokeh.plotting import figure

        size = dict(sizing_mode="stretch_width", min_width=360) if self._stretch else dict(width=560)
        r = figure(**size, height=240, x_axis_label="time (s)", y_axis_label="theta (deg)", x_range=(0, 1),
                   y_range=(-1, 1), title="click the map to simulate a point", tools="pan,wheel_zoom,reset",
                   name="response")
        self.src_response = ColumnDataSource(dict(t=[], theta=[]))
        r.line("t", "theta", source=self.src_response, color="#1f5fb4", line_width=1.2)
        return r


    # -- state ------------------------------------------------------------------------
    def current(self) -> Design:
        """The design the sliders show, with values on the slider steps (what Save writes)."""
        return core.slider_design(self.base, {k: float(s.value) for k, s in self.sliders.items()})

    def say(self, text: str, kind: str = "") -> None:
        """Show a message in the page (kind: "", "ok", "busy" or "error")."""
        self.messages.append(text)
        colour = COLOURS.get(kind, "black")
        self.message.text = f'<span style="color:{colour}">{_escape(text)}</span>' if text else ""

    def _guarded(self, fn, *args):
        """Run a callback; an error is said in the page, never raised into it."""
        try:
            return fn(*args)
        except InputError as exc:
            self.say(str(exc), "error")
        except Exception as exc:  # noqa: BLE001 - whatever goes wrong, the page says so and lives on
            self.say(f"internal error: {type(exc).__name__}: {exc}", "error")
        return None

    def _apply(self, values: dict) -> None:
        """Move sliders (design units) without a refresh per slider."""
        self._applying = True
        try:
            for key, v in values.items():
                scale = next(s[5] for s in core.SLIDERS if s[0] == key)
                lo, hi = core.slider_range(self.base, key)
                self.sliders[key].value = float(np.clip(float(v) * scale, lo, hi))
        finally:
            self._applying = False

    def set(self, **values) -> None:
        """Move sliders programmatically, in design units (z_GB in m); one refresh."""
        self._apply(values)
        self.refresh(pushed_by="set")

    def reset(self) -> None:
        """Back to the starting design."""
        self.set(**core.design_state(self.base))
        self.say("reset to the starting design", "ok")

    def undo(self) -> None:
        """Back to the state before the last change."""
        state = self.history.undo()
        if state is None:
            self.say("nothing to undo")
            return
        self._apply(state)
        self.refresh(pushed_by=None)
        self.say("undone", "ok")

    # -- events -----------------------------------------------------------------------
    def _slider_moved(self, key, _attr, _old, _new) -> None:
        if self._applying:
            return
        self._last_key = key
        if not self._pending_update:  # moves arriving while one is drawn: one refresh for all
            self._pending_update = True
            self._loop.soon(self._deferred_refresh)

    def _deferred_refresh(self) -> None:
        self._pending_update = False
        self._guarded(self._page_refresh, getattr(self, "_last_key", None))

    def _typed(self, key, _attr, _old, new) -> None:
        if self._applying or not str(new).strip():
            return
        try:
            v = core.parse_typed(key, new, self.base)
        except InputError as exc:
            self.say(str(exc), "error")
            return
        self._applying = True
        try:
            box = self.boxes[key]
            if box.value == "":  # submitted by Enter: the page's box has the text, this model not yet
                box.value = str(new)
            box.value = ""  # the box emptied in the page
            self.sliders[key].value = v
        finally:
            self._applying = False
        self._guarded(self._page_refresh, key)

    def _point_dragged(self, _attr, _old, new) -> None:
        if self._applying:
            return
        ys = list(new.get("y", []))
        if not ys:
            return
        (lo, hi), (s_lo, s_hi) = self.design.T_C_range, core.slider_range(self.base, "T_C")
        T = float(np.clip(float(ys[-1]), max(lo, s_lo), min(hi, s_hi)))  # on the map and on the slider
        self._applying = True
        try:
            self.sliders["T_C"].value = T
        finally:
            self._applying = False
        self._guarded(self._page_refresh, "T_C")

    def _tapped(self, event) -> None:
        if event.x is None or event.y is None:
            return
        self._guarded(self.simulate_at, float(event.x), float(event.y))

    # -- computing and drawing ----------------------------------------------------------
    def refresh(self, pushed_by="set") -> None:
        """Recompute the map for the slider values and send the changed data (in one
        message: the page redraws once)."""
        self._refresh(pushed_by)

    def _refresh(self, pushed_by) -> None:
        d = self.current()
        try:
            view = core.map_view(d, levels=self.levels, previous=self.view)
        except InputError as exc:  # e.g. U0 at the reversal speed: say so, keep the old map
            self.say(str(exc), "error")
            return
        self._show(d, view, pushed_by)

    def _page_refresh(self, pushed_by) -> None:
        """A move from the page.  One that keeps the map (T_C') is drawn at once; one
        that changes it, with a worker pool, is answered at once with the stale map and
        the new exact interval, and the new map is drawn when the worker has it."""
        d = self.current()
        if self._maps is None or self.view is None or core.same_map(self.view, d, levels=self.levels):
            self._refresh(pushed_by)
            return
        self._request_map(d, pushed_by)  # first: the worker computes while the interval is found here
        if self._maps is None:  # the workers had gone: computed and drawn here
            return
        try:
            view = core.stale_view(self.view, d)
        except InputError as exc:
            self.say(str(exc), "error")
            return
        self._show(d, view, pushed_by)

    def _request_map(self, d: Design, pushed_by) -> None:
        if self._map_job is not None:  # one at a time: when it ends, the newest sliders' is asked for
            return
        try:
            fut = self._maps.submit(core.map_view, d, levels=self.levels)
        except RuntimeError:  # the workers have gone (BrokenProcessPool, shut down): computed here from now on
            self._maps = None
            self._refresh(pushed_by)
            return
        self._map_job = d
        fut.add_done_callback(lambda f: self._loop.soon(partial(self._guarded, self._map_done, f, pushed_by)))

    def _map_done(self, fut, pushed_by) -> None:
        self._map_job = None
        if self._closed or fut.cancelled():
            return
        try:
            view = fut.result()
        except InputError as exc:
            self.say(str(exc), "error")
            return
        except BrokenExecutor:  # a worker died (killed, out of memory): computed here from now on
            self._maps = None
            self._refresh(pushed_by)
            return
        d = self.current()
        if not core.same_map(view, d, levels=self.levels):  # the sliders moved on: their map
            self._request_map(d, pushed_by)
            return
        if view.design != d:  # T_C' moved meanwhile: the interval at the new one
            view = core.map_view(d, levels=self.levels, previous=view)
        self._show(d, view, pushed_by)

    def _show(self, d: Design, view, pushed_by) -> None:
        """Send what differs between the view shown and ``view`` (of design ``d``)."""
        changed = self.view is None or core.design_state(d) != core.design_state(self.design)
        same_map = self.view is not None and view.bmap is self.view.bmap  # T_C' moved (or stale): the map stays
        self.design, self.view = d, view
        self.history.push(core.design_state(d), pushed_by if pushed_by in self.sliders else None)
        if not same_map:
            self._send_map(view)
        if view.stale != self._shown_stale:  # the old map dimmed while the new one comes
            self._shown_stale = view.stale  # (kept here: a notebook page echoes the alpha back as a Value)
            self._image.glyph.global_alpha = 0.35 if view.stale else 1.0
            self.map.title.text = ("computing the map at these values ... (the stable interval is theirs)"
                                   if view.stale else self._map_title)
        xs, ys = view.interval_line()
        self.src_interval.data = dict(x=xs, y=ys)
        self._applying = True
        try:
            self.src_point.data = dict(x=[1.0], y=[float(d.T_C)])
        finally:
            self._applying = False
        if changed:  # nothing from the old design stays on screen (and only what is there is sent)
            self._generation += 1
            self.readout, self.last_simulation = None, None
            if len(self.src_click.data["x"]):
                self.src_click.data = dict(x=[], y=[])
            if len(self.src_response.data["t"]):
                self.src_response.data = dict(t=[], theta=[])
            self.response.title.text = "click the map to simulate a point"
            if pushed_by != "start" and self.message.text:
                self.say("")
        if self.folds.active:  # after the message is cleared: its own says what it does
            self._fold_curves(d)
        self._info()

    def _send_map(self, view) -> None:
        """The map's regions (bytes) and curves (coordinates) to the page."""
        u, T = view.u, view.T
        h = (T[-1] - T[0]) / max(len(T) - 1, 1)
        self.src_regions.data = dict(image=[view.regions.astype(np.uint8)], x=[float(u[0])], y=[float(T[0] - h / 2)],
                                     dw=[float(u[-1] - u[0])], dh=[float(T[-1] - T[0] + h)])
        for crit, src in self.src_hopf.items():
            segs = view.segments[crit]
            src.data = dict(xs=[list(map(float, s[:, 0])) for s in segs], ys=[list(map(float, s[:, 1])) for s in segs])
        self.src_pitchfork.data = dict(x=view.pitchfork[0], y=view.pitchfork[1])
        self.src_labels.data = dict(x=[u_ for _, u_, _ in view.labels], y=[t for _, _, t in view.labels],
                                    text=[lab for lab, _, _ in view.labels])

    def _info(self) -> None:
        lines = core.info_lines(self.design, self.view.interval, self.view.reason, self.readout)
        if self.readout is not None:  # the response's title is drawn on the canvas: its news in the text too
            lines.append(f"  simulation: {self._sim_status}")
        self.info.text = "\n".join(lines)

    def close(self) -> None:
        """The session ended (a closed tab): stop its work and remove its files."""
        self._closed = True
        self._pool.shutdown(wait=False, cancel_futures=True)
        if self._fold_pool is not None:  # an atlas being computed for a closed tab is stopped
            procs = list(getattr(self._fold_pool, "_processes", {}).values())
            self._fold_pool.shutdown(wait=False, cancel_futures=True)
            for proc in procs:
                with contextlib.suppress(Exception):
                    proc.terminate()
        if self._report is not None:
            proc, folder = self._report[:2]
            with contextlib.suppress(Exception):
                proc.kill()
            shutil.rmtree(folder, ignore_errors=True)
            self._report = None


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def make_app(design: Design, **kwargs):
    """The Bokeh application: one :class:`WebTuner` per browser session.

    Parameters
    ----------
    design : Design
        The starting design of every session.
    **kwargs
        Passed to :class:`WebTuner` (``levels``, ``duration``).

    Returns
    -------
    bokeh.application.Application
    """
    from bokeh.application import Application
    from bokeh.application.handlers.function import FunctionHandler

    if "maps" not in kwargs:  # (not setdefault: that would start the workers for maps=None too)
        kwargs["maps"] = map_workers()

    def start(doc):
        doc._workbench_tuner = WebTuner(doc, design, **kwargs)  # the document keeps its tuner alive

    return Application(FunctionHandler(start))


def serve(design: Design, *, port: int = 5006, host: str = "127.0.0.1", open_browser: bool = True,
          ready: threading.Event | None = None, **kwargs):
    """Run the tuner's web app until interrupted.

    Parameters
    ----------
    design : Design
        The starting design of every session.
    port : int
        TCP port (1-65535).
    host : str
        Address to listen on (default the loopback: reach it from elsewhere through an
        SSH tunnel, see the README).
    open_browser : bool
        Open the page in the default browser.
    ready : threading.Event, optional
        Set once the server listens (tests and benchmarks run it on a thread).
    **kwargs
        Passed to :class:`WebTuner`.

    Returns
    -------
    bokeh.server.server.Server
        The stopped server (after the loop ends).
    """
    from bokeh.server.server import Server
    from tornado.ioloop import IOLoop

    loop = IOLoop()
    origins = [f"{h}:{port}" for h in {host, "localhost", "127.0.0.1"}]
    server = Server({"/": make_app(design, **kwargs)}, io_loop=loop, port=port, address=host,
                    allow_websocket_origin=origins, num_procs=1)
    server.start()
    if open_browser:
        loop.add_callback(server.show, "/")
    if ready is not None:
        ready.server = server
        loop.add_callback(ready.set)
    restore = stop_on_sigterm()
    try:
        loop.start()
    finally:
        with contextlib.suppress(Exception):
            server.stop()
        restore()
    return server

