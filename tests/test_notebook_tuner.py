"""The tuner in a notebook cell (issue 26): ``wb.tuner(design)``.

Two levels.  Without a notebook: the widget is driven by the messages its page would
send (jupyter_bokeh's "jsevent" ModelChanged), on an event loop standing in for the
kernel's; what it sends back is read off its ``send``.  In JupyterLab: a JupyterLab
server on a loopback port, a notebook whose cell is ``wb.tuner()``, headless Chromium
running the cell and moving a slider (skipped locally without JupyterLab or a browser;
under CI, where the test extra installs both, a missing one fails).

jupyter_bokeh 4.1's page sends every change the kernel makes back as if the user had
made it (its patch handler queues the document's change events while it applies a
patch and sends them all afterwards).  Unfiltered, a T_C' move made the tuner refresh
for ever, five to ten times a second (measured 932 refreshes for 226 moves).
"""

from __future__ import annotations

import asyncio
import importlib.util
import json
import os
import shutil
from pathlib import Path

import pytest

from workbench.errors import InputError

pytest.importorskip("jupyter_bokeh")


def _drive(coro_fn):
    """Run ``coro_fn()`` on an asyncio loop (the tuner's loop is the one running)."""
    return asyncio.run(coro_fn())


class _Page:
    """The messages a notebook page would send to a tuner widget, and what it got back."""

    def __init__(self, widget):
        self.widget, self.sent = widget, []
        widget.send = lambda content, buffers=None: self.sent.append((content, buffers))

    def change(self, model, attr, new) -> None:
        msg = {"event": "jsevent", "kind": "ModelChanged", "model": {"id": model.id}, "attr": attr, "new": new}
        self.widget._handle_custom_msg(msg, [])

    def patches(self) -> list[dict]:
        """The PATCH-DOC contents received (header, metadata, content: every third)."""
        parts = [c["payload"] for c, _ in self.sent if c.get("msg") == "patch" and "payload" in c]
        return [json.loads(p) for p in parts[2::3]]


def test_notebook_tuner_answers_a_move_with_one_patch_and_drops_the_pages_echo():
    import workbench as wb

    async def run():
        w = wb.tuner()
        t, page = w.tuner, _Page(w)
        refreshes = []
        real = t._refresh
        t._refresh = lambda pushed_by: (refreshes.append(pushed_by), real(pushed_by))
        page.change(t.sliders["T_C"], "value", 4.8)
        await asyncio.sleep(0.5)
        assert refreshes == ["T_C"] and t.design.T_C == 4.8
        assert "T_C' = 4.8," in t.info.text
        patches = page.patches()
        assert len(patches) == 1  # the interval, the star and the text in one patch
        changed = {(e["model"]["id"], e.get("attr")) for e in patches[0]["events"]}
        assert (t.info.id, "text") in changed and (t.src_interval.id, "data") in changed
        # the page's echo of what it was sent: nothing moves, nothing is sent again
        page.sent.clear()
        page.change(t.sliders["T_C"], "value", 4.8)
        page.change(t.info, "text", t.info.text)
        page.change(t.src_point, "data", {"type": "map", "entries": [["x", [1]], ["y", [4.8]]]})
        await asyncio.sleep(0.5)
        assert refreshes == ["T_C"] and page.sent == []
        # a real drag of the star still moves the design
        page.change(t.src_point, "data", {"type": "map", "entries": [["x", [1]], ["y", [6.0]]]})
        await asyncio.sleep(0.5)
        assert refreshes[-1] == "T_C" and t.design.T_C == 6.0 and "T_C' = 6," in t.info.text
        # and a z_GB move computes a new map
        # and a z_GB move: at once the new exact interval over the old map, marked stale;
        # the new map from a worker process when it is ready
        page.change(t.sliders["z_GB"], "value", 4.0)
        await asyncio.sleep(0.5)
        # the page echoes the dimmed map's alpha back as a Value (it broke every later move)
        page.change(t._image.glyph, "global_alpha", {"type": "map", "entries": [["value", 0.35]]})
        assert t.design.z_GB == pytest.approx(0.04) and t.view.design.z_GB == pytest.approx(0.04)
        for _ in range(600):
            if not t.view.stale:
                break
            assert t.map.title.text.startswith("computing the map") and t._image.glyph.global_alpha < 1
            await asyncio.sleep(0.1)
        assert not t.view.stale and t._image.glyph.global_alpha == 1.0 and t.view.bmap.design.z_GB == 0.04
        page.change(t.sliders["z_GB"], "value", 5.0)  # a move after the echo
        for _ in range(600):
            await asyncio.sleep(0.1)
            if t.view.bmap.design.z_GB == 0.05:
                break
        assert t.view.bmap.design.z_GB == 0.05 and not t.view.stale
        assert not any("internal error" in m for m in t.messages), t.messages

    _drive(run)


def test_notebook_tuner_bad_design_is_one_line():
    import workbench as wb

    with pytest.raises(InputError) as exc:
        wb.tuner(42)
    assert "workbench.tuner" in str(exc.value) and "int is not a Design" in str(exc.value)
    assert "\n" not in str(exc.value)
    with pytest.raises(InputError):
        wb.tuner("no-such-design.toml")


# -- in JupyterLab ---------------------------------------------------------------------------

def _lab_helpers():
    """benchmarks/_lab.py, loaded by its path (the benchmarks start JupyterLab the same way)."""
    spec = importlib.util.spec_from_file_location("_wb_lab", Path(__file__).parents[1] / "benchmarks" / "_lab.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """JupyterLab on a loopback port, serving a notebook whose cell shows the tuner."""
    if os.environ.get("CI"):
        import jupyterlab  # noqa: F401 - CI installs the test extra: a missing one fails
    else:
        pytest.importorskip("jupyterlab")
    with _lab_helpers().jupyterlab(tmp_path_factory.mktemp("lab"), ["import workbench as wb\n", "wb.tuner()"],
                                   token="wbtest") as url:
        yield url


@pytest.fixture(scope="module")
def chromium():
    if os.environ.get("CI"):
        from playwright.sync_api import sync_playwright
    else:
        pytest.importorskip("playwright.sync_api")
        from playwright.sync_api import sync_playwright
    path = next((p for p in map(shutil.which, ("chromium", "chromium-browser", "google-chrome")) if p), None)
    if path is None and not os.environ.get("CI"):
        pytest.skip("no chromium here")
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=path, headless=True, args=["--no-sandbox"]) if path else \
            pw.chromium.launch(headless=True)
        yield b
        b.close()


#: Counts the widget messages the page sends to the kernel (jupyter_bokeh's "jsevent"s)
#: on JupyterLab's kernel websocket (text or binary frames), and among them the echoes:
#: changes of a text or of a source's data, which only the kernel makes here.
_COUNT_SENT_JS = """(() => { window.__wb_sent = 0; window.__wb_echoes = 0; const send = WebSocket.prototype.send;
  const dec = new TextDecoder();
  WebSocket.prototype.send = function (d) {
    const text = typeof d === 'string' ? d : dec.decode(d instanceof ArrayBuffer ? new Uint8Array(d) : d);
    if (text.includes('jsevent')) {
      window.__wb_sent += 1;
      if (/ColumnDataChanged|"attr":\\s*"(text|data)"/.test(text)) window.__wb_echoes += 1; }
    return send.call(this, d); }; })()"""


def test_tuner_in_a_jupyterlab_cell_shows_the_map_and_follows_a_slider(lab, chromium):
    """In a JupyterLab cell: the tuner at the cell's width, a typed T_C' and z_GB (a new
    map) shown, and the kernel's changes not sent back by the page."""
    page = chromium.new_page(viewport={"width": 1400, "height": 1000})
    errors = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.add_init_script(_COUNT_SENT_JS)
    page.goto(lab)
    page.wait_for_selector(".jp-Notebook .jp-Cell", timeout=120000)
    page.wait_for_timeout(2000)
    page.locator(".jp-Cell").first.click()
    page.keyboard.press("Shift+Enter")
    page.locator("pre", has_text="stable for U/U0").first.wait_for(timeout=120000)
    assert page.locator("text=javascript error").count() == 0
    # at the cell's width: the map's canvas spans more than half the cell
    cell = page.locator(".jp-Cell .jp-OutputArea-output").first.bounding_box()
    canvas = page.locator(".jp-OutputArea-output canvas").first.bounding_box()
    assert canvas["width"] > 0.35 * cell["width"]
    box = page.locator("input[placeholder='type a value']").nth(2)  # T_C'
    box.fill("12")
    box.press("Enter")
    page.locator("pre", has_text="T_C' = 12,").first.wait_for(timeout=30000)
    page.wait_for_timeout(1500)  # no echo of the kernel's changes (and one would be dropped: the text stays)
    assert page.locator("pre", has_text="T_C' = 12,").count() >= 1
    assert page.evaluate("() => [window.__wb_sent > 0, window.__wb_echoes]") == [True, 0]
    text = page.locator("pre").first.inner_text()
    box = page.locator("input[placeholder='type a value']").nth(1)  # z_GB (cm): a new map
    box.fill("4")
    box.press("Enter")
    page.wait_for_function("""(old) => { const m = Bokeh.documents[0].get_model_by_name('map');
        const info = Bokeh.documents[0].get_model_by_name('info');
        return info.text !== old && !m.title.text.startsWith('computing'); }""", arg=text, timeout=60000)
    page.wait_for_timeout(1000)  # and the later echoes
    assert page.locator("text=internal error").count() == 0
    assert errors == []
    page.close()
