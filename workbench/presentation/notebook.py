"""The tuner in a notebook cell: ``wb.tuner(design)`` (issue 26).

The web app of :mod:`.web` (one :class:`~workbench.presentation.web.WebTuner`), shown in
a JupyterLab cell through jupyter_bokeh's widget channel instead of a Bokeh server: the
kernel computes, the page draws, and the two talk over Jupyter's own connection (no
port of its own, so a remote JupyterLab needs no second tunnel).  What a cell needs
that a server session does not: the kernel's event loop for the tuner's deferred work
(:class:`_KernelLoop`), BokehJS in the page, the page's echo of the kernel's changes
dropped, one patch per callback, and the notebook's shortcuts kept out of the tuner's
text boxes.

Requires Bokeh and jupyter_bokeh (``pip install ".[web]"``).
"""

from __future__ import annotations

import numpy as np

from workbench._checks import checked
from workbench.errors import InputError
from workbench.model.design import Design
from workbench.presentation.web import WebTuner, map_workers

__all__ = ["tuner"]

#: In JupyterLab, keys typed in the tuner's boxes must not be the notebook's shortcuts.
#: Bokeh's widgets live in shadow roots, so JupyterLab sees the key's target as the
#: tuner's outer element, not a text box, and took Enter (the box's commit) for "edit
#: this cell".  Lumino skips shortcuts for targets inside an element with this attribute.
#:
#: And the page must not send the kernel's own changes back: jupyter_bokeh 4.1's view
#: listens to every change of its document, those it applied from the kernel too
#: (BokehJS marks them ``sync = false``, and its own server client skips them), and
#: encodes each with a reference map of all the document's models and sends it back:
#: about a third of a move's time in the page.  Its listener is wrapped to skip them
#: (now, and after the view has finished registering it).  The kernel drops such an
#: echo as well (:func:`_echo_free`), should a page not run this.
_PAGE_JS = """
for (const v of Object.values(Bokeh.index)) { v.el.setAttribute('data-lm-suppress-shortcuts', 'true'); }
const unechoed = (doc) => {
  for (const [cb, batches] of [...doc._callbacks]) {
    if (cb.__wb_unechoed) continue;
    const f = (ev) => { if (ev.sync !== false) cb(ev); };
    f.__wb_unechoed = true;
    doc._callbacks.delete(cb);
    doc._callbacks.set(f, batches);
  }
};
for (const doc of Bokeh.documents) {
  if (doc.get_model_by_name('tuner') != null && doc._callbacks instanceof Map) {
    unechoed(doc);
    setTimeout(() => unechoed(doc), 0);
  }
}
"""


class _KernelLoop:
    """A notebook's scheduling: the kernel's own event loop (a document shown in a
    notebook cell has no server session to run its callbacks)."""

    def __init__(self):
        from tornado.ioloop import IOLoop

        self.loop = IOLoop.current()

    def soon(self, fn) -> None:
        self.loop.add_callback(fn)  # thread-safe

    def every(self, ms: int, fn):
        from tornado.ioloop import PeriodicCallback

        pc = PeriodicCallback(fn, ms)
        pc.start()
        return pc

    def cancel(self, handle) -> None:
        handle.stop()


def _design_or_file(v):
    """None, a Design, or the path of a design file (checked when it is read)."""
    import os as _os

    if v is None or isinstance(v, Design | str | _os.PathLike):
        return v
    raise TypeError(f"{type(v).__name__} is not a Design or a design file (a path)")


@checked(design=_design_or_file)
def tuner(design=None, **kwargs):
    """The tuner in a notebook cell: ``wb.tuner(design)`` as a cell's last line shows it
    at the cell's width, computing in the notebook's kernel.

    The same app as ``workbench serve`` (:class:`WebTuner`), shown through Jupyter's
    widget channel (jupyter_bokeh) rather than a port of its own, so it works wherever
    the notebook does (a remote JupyterLab too, with no second tunnel).

    Parameters
    ----------
    design : Design, str or path, optional
        The starting design, or a design file (default: the built-in baseline).
    **kwargs
        Passed to :class:`WebTuner` (``levels``, ``duration``).

    Returns
    -------
    jupyter_bokeh.BokehModel
        The cell's widget; its ``tuner`` attribute is the :class:`WebTuner` (for
        scripting: ``w.tuner.set(z_GB=0.03)``, ``w.tuner.design``).

    Raises
    ------
    InputError
        A design that is neither a Design nor a readable design file, or the notebook
        extension missing (``pip install ".[web]"`` installs it).
    """
    from workbench.model.design import default_design, load_design

    if design is None:
        design = default_design()
    elif not isinstance(design, Design):
        design = load_design(design)
    try:
        from bokeh.document import Document
        from jupyter_bokeh import BokehModel
    except ImportError as exc:
        raise InputError(f"tuner: needs Bokeh and jupyter_bokeh ({exc.name} is missing): "
                         'pip install "workbench[web]"') from None
    _load_bokehjs()
    from bokeh.models import CustomJS

    doc = Document()
    if "maps" not in kwargs:  # (not setdefault: that would start the workers for maps=None too)
        kwargs["maps"] = map_workers()
    t = WebTuner(doc, design, loop=_KernelLoop(), stretch=True, **kwargs)
    doc.js_on_event("document_ready", CustomJS(code=_PAGE_JS))
    widget = _echo_free(BokehModel)(t.layout)
    widget.tuner = t  # the widget keeps its tuner alive (the models' callbacks hold it too)
    return widget


def _same(a, b) -> bool:
    """Whether two property values are equal (data dicts of lists or arrays too)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    try:
        return bool(a == b)
    except (ValueError, TypeError):  # arrays: elementwise
        try:
            return bool(np.array_equal(np.asarray(a), np.asarray(b)))
        except (ValueError, TypeError):
            return False


def _echo_free(base):
    """jupyter_bokeh's widget, without the echo: its page sends back every change the
    kernel made (a slider's value, a source's data) as if the user had made it, and
    each would call the tuner again, which sends the same values again, for ever.  A
    change to the value a property already has is dropped here."""
    from bokeh.core.serialization import Deserializer, Serialized
    from tornado.ioloop import IOLoop

    class EchoFree(base):
        def __init__(self, *args, **kwargs):
            self._io_loop = IOLoop.current()  # the kernel's loop, where the tuner's callbacks run
            self._queued = []
            super().__init__(*args, **kwargs)

        def _sync_model(self, model, content, buffers):
            """A message from the page, handled on the kernel's loop (ipykernel may
            deliver widget messages on another thread: the tuner must not be changed
            from two)."""
            self._io_loop.add_callback(self._apply_message, model, content, buffers)

        def _apply_message(self, model, content, buffers):
            if content.get("event", "") == "jsevent" and content.get("kind") == "ModelChanged":
                try:
                    body = {k: v for k, v in content.items() if k != "event"}
                    ev = Deserializer(list(self._document.models), setter=self).deserialize(
                        Serialized(content=body, buffers=[]))
                    target = ev["model"]
                    desc = target.lookup(ev["attr"])
                    new = desc.property.prepare_value(target, desc.name, ev["new"])
                    if _same(desc._get(target), new):
                        return
                except Exception:  # noqa: BLE001 - not comparable: let jupyter_bokeh handle it as it would
                    pass
            super()._sync_model(model, content, buffers)

        def _document_patched(self, event) -> None:
            """The changes of one callback sent as one patch at the end of its tick (the
            page applies and draws them once), not one patch of three messages each."""
            if event.setter is self:
                return
            self._queued.append(event)
            if len(self._queued) == 1:
                self._io_loop.add_callback(self._flush)

        def _flush(self) -> None:
            import json

            from bokeh.protocol import Protocol

            events, self._queued = self._queued, []
            if not events:
                return
            msg = Protocol().create("PATCH-DOC", events)
            for part in (msg.header_json, msg.metadata_json, msg.content_json):
                self.send({"msg": "patch", "payload": part})
            for buffer in msg.buffers:
                self.send({"msg": "patch", "payload": json.dumps(buffer.ref)})
                self.send({"msg": "patch"}, [buffer.to_bytes()])

    return EchoFree


def _load_bokehjs() -> None:
    """Put BokehJS in the notebook's page (the widget's view needs it), from the
    installed Bokeh: no network (a shared server may have none)."""
    from bokeh.io import output_notebook
    from bokeh.resources import INLINE

    output_notebook(resources=INLINE, hide_banner=True)
