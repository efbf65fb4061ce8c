"""The tuner's curves of cycle bifurcations (``Tuner(..., folds=True)``, ``workbench tune
--folds``), off the hot path: the fold-of-cycles, period-doubling and torus curves of
:func:`~workbench.bifurcation.atlas.fold_atlas`, computed once for each alpha, z_GB and
U0 (in a separate process on an interactive backend; at once headless), hidden the
moment those sliders move and drawn when ready (mixed into
:class:`~workbench.presentation.tune.Tuner`)."""

from __future__ import annotations

from workbench.model.design import Design
from workbench.presentation import tuner_core as core

__all__: list[str] = []


class TunerFolds:
    """The tuner's fold-curve jobs (a mixin: uses the tuner's design, fold_lines, background,
    _say, _info, _redraw and _start_polling)."""

    def _fold_curves(self, d: Design) -> None:
        """Show the atlas of these alpha, z_GB and U0 if it is ready; otherwise hide the
        old one and have it computed (at once headless, in a process otherwise)."""
        key = core.fold_key(d)
        if key == self._fold_key:
            return
        self.fold_atlas, self._fold_key = None, None
        self._draw_fold_curves()
        if self._fold_job is not None:  # one at a time: the newest key is started when it ends
            return
        fn, args, kwargs = core.fold_job(d)  # the curves do not depend on T_C': a drag recomputes nothing
        if not self.background:
            self._fold_done(fn(*args, **kwargs), key)
            return
        pool = core.worker_pool(1, start=None)
        fut = pool.submit(fn, *args, **kwargs)
        pool.shutdown(wait=False)
        self._fold_job = (fut, key)
        self._say("fold-of-cycles curves: computing in the background ...", "busy")
        self._start_polling()

    def _fold_done(self, atlas, key) -> None:
        d = self.design
        if key != core.fold_key(d):  # the sliders moved on: compute theirs
            self._fold_curves(d)
            return
        self.fold_atlas, self._fold_key = atlas, key
        self._draw_fold_curves()
        n = len(atlas.all_curves)
        if self.message_kind == "busy" and self.message.startswith("fold-of-cycles"):
            self.message, self.message_kind = f"fold-of-cycles curves: {n} drawn", "ok"

    def _draw_fold_curves(self) -> None:
        segs = core.fold_segments(self.fold_atlas)
        for kind, lc in self.fold_lines.items():
            lc.set_segments(segs[kind])

    def _poll_folds(self) -> bool:
        """Finish the atlas job if it is done; True while one is still running."""
        if self._fold_job is None:
            return False
        fut, key = self._fold_job
        if not fut.done():
            return True
        self._fold_job = None
        try:
            self._fold_done(fut.result(), key)
        except Exception as exc:  # the curves failing says so and leaves the map as it is
            self._say(f"fold-of-cycles curves failed: {exc}", "error")
            return self._fold_job is not None
        self._info()
        self._redraw()
        return self._fold_job is not None

