"""The web tuner's curves of cycle bifurcations (the page's checkbox, ``workbench serve
--folds``): the fold-of-cycles, period-doubling and torus curves, computed in a process
of the session's own once for each alpha, z_GB and U0 (the rules of the Tk tuner's
:mod:`.tune_folds`, through the shared core), hidden the moment those sliders move and
drawn when ready (mixed into :class:`~workbench.presentation.web.WebTuner`)."""

from __future__ import annotations

from functools import partial

from workbench.model.design import Design
from workbench.presentation import tuner_core as core

__all__: list[str] = []

#: Bokeh's dash patterns for the curves of cycle bifurcations (the Tk window's styles).
_DASH = {"LPC": "dotted", "PD": "dashdot", "NS": [5, 2, 1, 2, 1, 2]}


class WebFolds:
    """The web tuner's fold-curve jobs (a mixin: uses the tuner's map, folds checkbox,
    design, say, _guarded, _loop and _closed)."""

    def _add_fold_renderers(self) -> None:
        """The cycle-fold curves' lines and key, added to the map the first time the
        checkbox is on (a page without them draws nothing more on each move)."""
        from bokeh.models import ColumnDataSource

        from workbench.presentation import plots

        p = self.map
        for kind, (_ls, colour, text) in plots.CYCLE_CURVE_STYLES.items():
            src = ColumnDataSource(dict(xs=[], ys=[]))
            self._fold_renderers.append(p.multi_line(xs="xs", ys="ys", source=src, color=colour, line_width=1.6,
                                                     line_dash=_DASH[kind], legend_label=f"{text})",
                                                     level="underlay"))
            self.src_folds[kind] = src
        self._fold_items = [it for it in p.legend[0].items if it.renderers[0] in self._fold_renderers]

    def _fold_legend(self) -> None:
        """The cycle-fold curves and their key shown only while the checkbox is on."""
        on = bool(self.folds.active)
        if on and not self._fold_renderers:
            self._add_fold_renderers()
        for r in self._fold_renderers:
            if r.visible != on:
                r.visible = on
        self._fold_keys()

    def _fold_keys(self) -> None:
        """A kind's key entry shown while its curves are (PD and NS are often none)."""
        on = bool(self.folds.active)
        for kind, item in zip(self.src_folds, self._fold_items, strict=True):
            show = on and bool(len(self.src_folds[kind].data["xs"]))
            if item.visible != show:
                item.visible = show

    def _folds_toggled(self) -> None:
        self._fold_legend()
        if self.folds.active:
            self._fold_curves(self.design)
        else:
            self._draw_folds(None, None)

    def _draw_folds(self, atlas, key) -> None:
        self.fold_atlas, self._fold_key = atlas, key
        for kind, segs in core.fold_segments(atlas).items():
            src = self.src_folds.get(kind)
            if src is None:  # never shown: nothing to clear
                continue
            if segs or len(src.data["xs"]):
                src.data = dict(xs=[s[:, 0].tolist() for s in segs], ys=[s[:, 1].tolist() for s in segs])
        self._fold_keys()

    def _fold_curves(self, d: Design) -> None:
        """Draw the curves of these alpha, z_GB and U0 if they are known; otherwise hide
        the old ones and have them computed in the session's process (one job at a
        time: the newest sliders' when it ends)."""
        key = core.fold_key(d)
        if key == self._fold_key:
            return
        if self._fold_cache[0] == key:
            self._draw_folds(self._fold_cache[1], key)
            return
        self._draw_folds(None, None)
        if self._fold_job is not None:
            return
        fn, args, kwargs = core.fold_job(d)
        if self._fold_pool is None:
            self._fold_pool = self._fold_executor()
        fut = self._fold_pool.submit(fn, *args, **kwargs)
        self._fold_job = (fut, key)
        fut.add_done_callback(lambda f: self._loop.soon(partial(self._guarded, self._fold_done, f, key)))
        self.say("fold-of-cycles curves: computing in the background ...", "busy")

    @staticmethod
    def _fold_executor():
        """The session's executor of atlas jobs: a process of its own (the server's
        event loop and the other sessions go on while it computes)."""
        return core.worker_pool(1)

    def _fold_done(self, fut, key) -> None:
        self._fold_job = None
        if self._closed or fut.cancelled():
            return
        try:
            atlas = fut.result()
        except Exception as exc:  # noqa: BLE001 - the curves failing says so and leaves the map as it is
            self.say(f"fold-of-cycles curves failed: {exc}", "error")
            return
        self._fold_cache = (key, atlas)
        if not self.folds.active:
            return
        if key != core.fold_key(self.design):  # the sliders moved on: compute theirs
            self._fold_curves(self.design)
            return
        self._draw_folds(atlas, key)
        self.say(f"fold-of-cycles curves: {len(atlas.all_curves)} drawn", "ok")
