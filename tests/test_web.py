"""The tuner in the browser (issue 26): ``workbench serve``, driven in headless Chromium.

The server runs on a thread on a loopback port; Playwright drives Debian's chromium (or
the one Playwright installs).  Locally the browser tests are skipped when there is no
browser; under CI (``CI`` set) a missing browser is a failure, since .ci/run installs it.
Each test moves something and checks that the page shows the new state: the text panel,
the slider's own title, the map's pixels, a download.
"""

from __future__ import annotations

import os
import re
import shutil
import socket
import threading
from pathlib import Path

import numpy as np
import pytest

from workbench.errors import InputError
from workbench.model.design import load_design
from workbench.presentation import tuner_core as core

#: A gain schedule (absolute: the server fixture runs from an empty folder)
_SCHEDULED = Path(__file__).resolve().parents[1] / "designs" / "suboff-scheduled.toml"

# -- the shared core, without a browser --------------------------------------------------


def test_core_slider_design_snaps_to_the_steps_and_keeps_alpha_zero_without_bow_planes():
    d = load_design()
    got = core.slider_design(d, {"z_GB": 6.1234, "T_C": 4.7549, "U0": 2.7, "alpha": 0.5})
    assert got.z_GB == 0.061 and got.T_C == 4.75 and got.U0 == 2.7
    assert got.alpha == (0.5 if d.vehicle.has_bow_planes else 0.0)
    assert core.slider_value(got, "z_GB") == pytest.approx(6.1)


@pytest.mark.parametrize("text", ["abc", "", "nan", "inf", "99", "-1", "1e400", "0x10"])
def test_core_typed_values_out_of_range_or_not_numbers_are_one_message(text):
    with pytest.raises(InputError) as exc:
        core.parse_typed("z_GB", text)
    assert "z_GB (cm)" in str(exc.value) and "0.5 to 25" in str(exc.value) and "\n" not in str(exc.value)
    assert core.parse_typed("z_GB", " 6 ") == 6.0


def test_core_history_counts_one_drag_as_one_step():
    h = core.History()
    h.push({"T_C": 4.75}, None, now=0.0)
    for i, t in enumerate((4.8, 4.9, 5.0)):  # one drag: moves 0.1 s apart
        h.push({"T_C": t}, "T_C", now=1.0 + 0.1 * i)
    h.push({"T_C": 6.0}, "T_C", now=10.0)  # a new move, later
    assert h.undo() == {"T_C": 5.0} and h.undo() == {"T_C": 4.75} and h.undo() is None


# -- the app in a browser ------------------------------------------------------------------

def _browser_path():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


@pytest.fixture(scope="module")
def browser():
    if os.environ.get("CI"):
        from playwright.sync_api import sync_playwright  # CI installs both: a missing one fails
    else:
        pytest.importorskip("playwright.sync_api")
        pytest.importorskip("bokeh")
        from playwright.sync_api import sync_playwright
        if _browser_path() is None:
            pytest.skip("no chromium here")
    with sync_playwright() as pw:
        path = _browser_path()
        b = pw.chromium.launch(executable_path=path, headless=True, args=["--no-sandbox"]) if path else \
            pw.chromium.launch(headless=True)
        yield b
        b.close()


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """The app on a free loopback port, run from an empty folder (which must stay empty)."""
    from workbench.presentation.web import serve

    folder = tmp_path_factory.mktemp("serve-cwd")
    old = os.getcwd()
    os.chdir(folder)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    ready = threading.Event()
    th = threading.Thread(target=serve, args=(load_design(),), daemon=True,
                          kwargs=dict(port=port, host="127.0.0.1", open_browser=False, ready=ready))
    th.start()
    assert ready.wait(60)
    yield f"http://127.0.0.1:{port}/", folder
    ready.server.io_loop.add_callback(ready.server.io_loop.stop)
    os.chdir(old)


_FRAME_JS = """([u, T]) => {
  const m = Bokeh.documents[0].get_model_by_name('map');
  const roots = Object.values(Bokeh.index);
  function find(v) { if (v.model === m) return v;
    for (const c of (v.child_views ?? [])) { const r = find(c); if (r) return r; } return null; }
  let pv = null; for (const r of roots) { pv = find(r); if (pv) break; }
  const box = pv.canvas_view.el.getBoundingClientRect();
  return [box.left + pv.frame.x_scale.compute(u), box.top + pv.frame.y_scale.compute(T)];
}"""


def _page(browser, url):
    page = browser.new_page(viewport={"width": 1300, "height": 820}, accept_downloads=True)
    errors = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(url)
    page.wait_for_selector("text=stable for U/U0", timeout=60000)
    page._workbench_errors = errors
    return page


def _info(page) -> str:
    return page.locator("pre").first.inner_text()


def _wait_info(page, words, timeout=20000):
    """Wait until the text panel says ``words`` (Playwright's locators see through Bokeh's
    shadow roots)."""
    page.locator("pre", has_text=words).first.wait_for(timeout=timeout)


def _map_pixels(page) -> bytes:
    return page.locator("canvas").first.screenshot()


def _type(page, k: int, text: str) -> None:
    box = page.locator("input[placeholder='type a value']").nth(k)
    box.fill(text)
    box.press("Enter")


def test_each_slider_moves_and_the_page_shows_the_new_map_and_interval(browser, server):
    """Each slider moved three steps with the keyboard: its title shows the new value, the
    text panel the new design (T_C' or U0 in its first line) and, for alpha, z_GB and
    U0, the map's pixels change (T_C' moves the interval line and the star)."""
    url, _ = server
    page = _page(browser, url)
    names = [k for k, *_ in core.SLIDERS]
    d = load_design()
    for k, key in enumerate(names):
        if key == "alpha" and not d.vehicle.has_bow_planes:
            continue
        before_pixels, before_info = _map_pixels(page), _info(page)
        handle = page.locator(".noUi-handle").nth(k)
        handle.focus()
        for _ in range(3):
            handle.press("ArrowRight")
        page.wait_for_function("(b) => true", arg=None)
        page.wait_for_timeout(300)
        step = core.SLIDERS[k][4]
        want = core.slider_value(d, key) + 3 * step
        page.wait_for_selector(f"text={core.SLIDERS[k][1]}: {want:g}", timeout=20000)
        for _ in range(50):  # the server's reply
            if _map_pixels(page) != before_pixels:
                break
            page.wait_for_timeout(100)
        assert _map_pixels(page) != before_pixels, key
        if key in ("T_C", "U0"):
            assert _info(page) != before_info
    assert page._workbench_errors == []
    page.close()


def test_typed_values_change_the_design_and_bad_ones_give_a_message_and_change_nothing(browser, server):
    url, _ = server
    page = _page(browser, url)
    _type(page, 1, "6")  # z_GB in cm
    page.wait_for_selector("text=z_GB (cm): 6", timeout=20000)
    info = _info(page)
    for bad, words in (("abc", "'abc' is not a number from 0.5 to 25"), ("99", "'99' is not a number"),
                       ("1e400", "is not a number")):
        _type(page, 1, bad)
        page.wait_for_selector(f"text={words}", timeout=20000)
        assert _info(page) == info
    page.wait_for_selector("text=z_GB (cm): 6")
    _type(page, 2, "10")  # T_C'
    _wait_info(page, "T_C' = 10,")
    # undo goes back to T_C' 4.75, reset to the starting z_GB
    page.get_by_role("button", name="Undo").click()
    _wait_info(page, "T_C' = 4.75,")
    page.get_by_role("button", name="Reset").click()
    page.wait_for_selector("text=z_GB (cm): 3", timeout=20000)
    assert page._workbench_errors == []
    page.close()


def test_dragging_the_design_point_moves_T_C_and_clicking_the_map_reads_out_and_simulates(browser, server):
    url, _ = server
    page = _page(browser, url)
    x, y = page.evaluate(_FRAME_JS, [1.0, 4.75])
    page.mouse.move(x, y)
    page.mouse.down()
    for k in range(1, 6):
        page.mouse.move(x, y - 12 * k)
    page.mouse.up()
    page.wait_for_function("() => true")
    for _ in range(100):
        info = _info(page)
        if not info.startswith("T_C' = 4.75,"):
            break
        page.wait_for_timeout(100)
    T = float(info.split("T_C' = ")[1].split(",")[0])
    assert T > 5.0  # dragged up the map
    # a click on the map: the readout now, the simulation when it is done
    cx, cy = page.evaluate(_FRAME_JS, [0.8, 12.0])
    page.mouse.click(cx, cy)
    _wait_info(page, "clicked point:")
    assert "region" in _info(page) and "eigenvalues" in _info(page)
    page.locator("pre", has_text=re.compile(r"simulation: (?!running)\w")).first.wait_for(timeout=120000)
    assert page._workbench_errors == []
    page.close()


def test_save_downloads_a_design_file_that_loads_back_to_the_page_state(browser, server, tmp_path):
    url, folder = server
    page = _page(browser, url)
    _type(page, 1, "5")
    page.wait_for_selector("text=z_GB (cm): 5", timeout=20000)
    with page.expect_download(timeout=30000) as dl:
        page.get_by_role("button", name="Save design").click()
    path = tmp_path / dl.value.suggested_filename
    dl.value.save_as(path)
    d = load_design(path)
    assert d.z_GB == pytest.approx(0.05) and d.T_C == 4.75 and d.name.endswith("-tuned")
    assert list(folder.iterdir()) == []  # nothing written on the server
    page.close()


def test_write_report_downloads_a_pdf_and_leaves_nothing_on_the_server(browser, server, tmp_path):
    url, folder = server
    page = _page(browser, url)
    with page.expect_download(timeout=300000) as dl:
        page.get_by_role("button", name="Write report").click()
        page.wait_for_selector("text=writing the report", timeout=20000)
        # its progress: the report's own stages, counted (WORKBENCH_PROGRESS=lines)
        page.wait_for_selector(r"text=/writing the report: .+ \(\d+ of \d+ steps, \d+ %\)/", timeout=120000)
    path = tmp_path / dl.value.suggested_filename
    dl.value.save_as(path)
    assert path.read_bytes()[:5] == b"%PDF-" and path.name.endswith("-tuned.pdf")
    page.wait_for_selector("text=downloaded", timeout=20000)
    assert list(folder.iterdir()) == []
    page.close()


_LAYERS_JS = """(what) => {
  const m = Bokeh.documents[0].get_model_by_name('map');
  function find(v) { if (v.model === m) return v;
    for (const c of (v.child_views ?? [])) { const r = find(c); if (r) return r; } return null; }
  let pv = null; for (const r of Object.values(Bokeh.index)) { pv = find(r); if (pv) break; }
  if (what === 'zoom') { m.x_range.start = 0.9; m.x_range.end = 1.3; m.y_range.start = 4.5; m.y_range.end = 6;
                         return null; }
  const sig = (c) => { const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data; let h = 0;
    for (let i = 0; i < d.length; i += 4) { h = (h * 31 + d[i] + 7 * d[i + 1] + 3 * d[i + 3]) | 0; } return h; };
  const ov = pv.canvas_view.overlays.canvas, r = ov.width / ov.clientWidth, f = pv.frame.bbox;
  const d = ov.getContext('2d').getImageData(0, 0, ov.width, ov.height).data;
  let outside = 0;  // painted overlay pixels outside the frame (the axes, the title, the key)
  for (let y = 0; y < ov.height; y++) for (let x = 0; x < ov.width; x++) {
    const inside = x >= f.left * r && x < f.right * r && y >= f.top * r && y < f.bottom * r;
    if (!inside && d[4 * (y * ov.width + x) + 3] > 0) outside++; }
  return [sig(pv.canvas_view.primary.canvas), sig(ov), outside];
}"""


def test_a_T_C_move_repaints_only_the_overlay_layer_and_it_stays_inside_a_zoomed_frame(browser, server):
    """What makes a T_C' move cheap in the page (the map's image and curves are not
    repainted: benchmarks/README.md) and what the page script keeps right (the interval
    line and the star clipped to the frame when the map is zoomed in)."""
    url, _ = server
    page = _page(browser, url)
    primary, overlay, outside = page.evaluate(_LAYERS_JS, "sig")
    assert outside == 0
    _type(page, 2, "5.5")
    _wait_info(page, "T_C' = 5.5,")
    page.wait_for_timeout(300)
    primary2, overlay2, _ = page.evaluate(_LAYERS_JS, "sig")
    assert primary2 == primary and overlay2 != overlay
    page.evaluate(_LAYERS_JS, "zoom")  # U/U0 0.9-1.3: the interval (from about 0.2) runs past the frame's left
    page.wait_for_timeout(500)
    primary3, overlay3, outside = page.evaluate(_LAYERS_JS, "sig")
    assert primary3 != primary2 and overlay3 != overlay2 and outside == 0
    assert page._workbench_errors == []
    page.close()


def test_two_sessions_at_once_do_not_see_each_others_changes(browser, server):
    url, _ = server
    a, b = _page(browser, url), _page(browser, url)
    info_b = _info(b)
    _type(a, 2, "12")
    _wait_info(a, "T_C' = 12,")
    _type(a, 3, "3.5")
    _wait_info(a, "U0 = 3.5 m/s")
    b.wait_for_timeout(500)
    assert _info(b) == info_b
    assert b.locator("text=T_C': 4.75").count() >= 1
    a.close()
    # the server survives a closed tab: the other session still works
    _type(b, 2, "6")
    _wait_info(b, "T_C' = 6,")
    b.close()


# -- the command -------------------------------------------------------------------------

@pytest.mark.parametrize("args, words", [(["--port", "0"], "is not a TCP port"),
                                         (["--port", "70000"], "is not a TCP port"),
                                         (["--host", "example.com"], "is not an IP address"),
                                         (["--host", "10.255.255.1"], "cannot listen on")])
def test_serve_refuses_bad_ports_and_hosts_in_one_line(cli, args, words):
    r = cli("serve", *args, "--no-browser")
    assert r.code == 2 and words in r.err and r.err.count("\n") == 1


def test_serve_refuses_fold_curves_for_a_gain_schedule_in_one_line(cli):
    r = cli("serve", str(_SCHEDULED), "--folds", "--no-browser")
    assert r.code == 2 and "gain schedule" in r.err and "--folds" in r.err and r.err.count("\n") == 1


def test_serve_refuses_a_port_in_use(cli):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen(1)
        port = s.getsockname()[1]
        r = cli("serve", "--port", str(port), "--no-browser")
    assert r.code == 2 and "cannot listen on 127.0.0.1" in r.err


def _descendants(pid: int) -> set[int]:
    """The processes below ``pid`` (from /proc: the map workers, their forkserver)."""
    parents = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                parents[int(d.name)] = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                pass
    out, todo = set(), [pid]
    while todo:
        p = todo.pop()
        kids = {c for c, pp in parents.items() if pp == p}
        out |= kids
        todo += kids
    return out


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
@pytest.mark.parametrize("how", ["SIGTERM", "SIGKILL"])
def test_a_terminated_or_killed_server_leaves_no_map_worker_behind(how):
    """``kill`` (a service manager's stop) ends ``workbench serve`` as ctrl+c does, with
    its map workers; after ``kill -9`` (its zombie not yet reaped) the workers notice
    and end within seconds.  Before: they ran on for ever, holding the terminal."""
    import signal
    import subprocess
    import sys
    import time

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    p = subprocess.Popen([sys.executable, "-m", "workbench", "serve", "--port", str(port), "--no-browser"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        kids: set[int] = set()
        for _ in range(150):  # the forkserver and at least one worker below it
            kids = _descendants(p.pid)
            if len(kids) >= 3:
                break
            time.sleep(0.2)
        assert len(kids) >= 3, kids
        time.sleep(1.0)
        kids = _descendants(p.pid)
        p.send_signal(getattr(signal, how))
        if how == "SIGTERM":
            assert p.wait(30) == 128 + signal.SIGTERM
        for _ in range(100):
            left = {k for k in kids if core._alive(k)}
            if not left:
                break
            time.sleep(0.1)
        assert not left, left
    finally:
        p.kill()
        p.wait(10)


def test_map_view_regions_match_the_maps_own_strips():
    """The bytes the page colours are the map's exact strips read on the grid."""
    d = load_design()
    v = core.map_view(d, levels=16)
    assert v.regions.shape == (len(v.T), len(v.u)) and v.regions.dtype.kind == "i"
    np.testing.assert_array_equal(v.regions, v.bmap.strips.sample(v.u, v.T))
    assert v.interval is not None and v.interval[0] < 1.0 < v.interval[1]


def test_map_view_keeps_the_map_when_only_T_C_moves_and_its_interval_is_the_fresh_one():
    """The map spans every T_C' of the window, so a T_C' move keeps it (both front ends
    then recompute only the stable interval); the interval equals a fresh view's, and
    any other move computes a new map."""
    d = load_design()
    v = core.map_view(d, levels=16)
    w = core.map_view(d.with_(T_C=6.0), levels=16, previous=v)
    fresh = core.map_view(d.with_(T_C=6.0), levels=16)
    assert w.bmap is v.bmap and w.design.T_C == 6.0
    assert w.interval == pytest.approx(fresh.interval, abs=1e-12)
    np.testing.assert_array_equal(w.regions, fresh.regions)
    assert core.map_view(d.with_(z_GB=0.05), levels=16, previous=v).bmap is not v.bmap


def test_fuzzed_typed_text_gives_a_message_or_a_new_value_and_never_an_exception():
    """Whatever is typed into any box (hypothesis: text, numbers, unicode, huge and tiny
    values), the app either moves that slider to a value inside its range or says why
    not in the page; the other sliders never move and nothing raises."""
    pytest.importorskip("bokeh")
    hypothesis = pytest.importorskip("hypothesis")
    st = hypothesis.strategies
    from bokeh.document import Document

    from workbench.presentation.web import WebTuner

    tuner = WebTuner(Document(), load_design(), levels=16)

    @hypothesis.settings(max_examples=40, deadline=None, derandomize=True)
    @hypothesis.given(key=st.sampled_from([k for k, *_ in core.SLIDERS]),
                      text=st.one_of(st.text(max_size=12), st.floats(allow_nan=True).map(str),
                                     st.integers(-10**6, 10**6).map(str)))
    def check(key, text):
        before = {k: s.value for k, s in tuner.sliders.items()}
        n = len(tuner.messages)
        tuner._typed(key, "value", "", text)
        after = {k: s.value for k, s in tuner.sliders.items()}
        assert all(after[k] == before[k] for k in after if k != key)
        lo, hi = core.slider_range(tuner.base, key)
        assert lo <= after[key] <= hi
        if after[key] == before[key] and text.strip():
            try:
                v = float(text)
                ok = np.isfinite(v) and lo <= v <= hi
            except ValueError:
                ok = False
            if not ok:
                assert len(tuner.messages) > n and "is not a number" in tuner.messages[-1]

    check()


# -- the curves of cycle bifurcations (the checkbox), without a browser ----------------------

class _Loop:
    """A session's scheduling run by hand: what the server's loop would run next."""

    def __init__(self):
        self.queue, self.lock = [], threading.Lock()

    def soon(self, fn):
        with self.lock:
            self.queue.append(fn)

    def every(self, ms, fn):
        return None

    def cancel(self, handle):
        pass

    def run(self, until, timeout=20.0):
        import time

        t0 = time.monotonic()
        while True:
            with self.lock:
                q, self.queue = self.queue, []
            for fn in q:
                fn()
            if until() or time.monotonic() - t0 > timeout:
                return until()
            time.sleep(0.01)


def test_fold_curves_checkbox_computes_once_per_alpha_zgb_u0_and_draws_the_newest(monkeypatch):
    """The Tk tuner's rules (tune_folds), through the shared core: a T_C' move keeps the
    curves; a z_GB move hides them at once and computes the new ones; moves while one
    job runs start one job, for the newest sliders; off and on again reuses the last."""
    from concurrent.futures import ThreadPoolExecutor
    from types import SimpleNamespace

    pytest.importorskip("bokeh")
    from bokeh.document import Document

    from workbench.presentation import web

    jobs, gate = [], threading.Event()

    def fake_atlas(d):  # one LPC curve whose T_C' tells which design it was computed for
        jobs.append(d.z_GB)
        gate.wait(10)
        c = SimpleNamespace(kind="LPC", u_ratio=np.array([0.5, 1.0]), T_C=np.array([1.0, 1.0]) * 100 * d.z_GB)
        return SimpleNamespace(all_curves=(c,))

    monkeypatch.setattr(core, "fold_job", lambda d: (fake_atlas, (d,), {}))
    monkeypatch.setattr(web.WebTuner, "_fold_executor", staticmethod(lambda: ThreadPoolExecutor(max_workers=1)))
    loop = _Loop()
    t = web.WebTuner(Document(), load_design(), loop=loop, folds=True)
    lpc = t.src_folds["LPC"]
    assert t.messages[-1].startswith("fold-of-cycles curves: computing")
    gate.set()
    assert loop.run(lambda: len(lpc.data["xs"]) == 1)
    assert lpc.data["ys"][0][0] == pytest.approx(3.0) and t.messages[-1] == "fold-of-cycles curves: 1 drawn"
    t.set(T_C=10.0)  # T_C' only: kept, nothing computed
    assert len(lpc.data["xs"]) == 1 and jobs == [0.03]
    gate.clear()
    t.set(z_GB=0.04)  # hidden at once, computed anew
    assert lpc.data["xs"] == [] and t.messages[-1].startswith("fold-of-cycles curves: computing")
    t.set(z_GB=0.05)
    t.set(z_GB=0.06)  # while one job runs: no second job yet
    assert jobs == [0.03, 0.04]
    gate.set()
    assert loop.run(lambda: len(lpc.data["xs"]) == 1 and t._fold_job is None)
    assert jobs == [0.03, 0.04, 0.06] and lpc.data["ys"][0][0] == pytest.approx(6.0)
    assert all(r.visible for r in t._fold_renderers) and len(t._fold_items) == 3
    assert [it.visible for it in t._fold_items] == [True, False, False]  # a key for the kinds drawn
    t.folds.active = []
    assert lpc.data["xs"] == [] and not any(r.visible for r in (*t._fold_renderers, *t._fold_items))
    t.folds.active = [0]  # the same sliders: drawn from the last atlas, no job
    assert len(lpc.data["xs"]) == 1 and jobs == [0.03, 0.04, 0.06] and t._fold_job is None
    t.close()


def test_fold_curves_checkbox_is_off_and_disabled_for_a_gain_schedule():
    pytest.importorskip("bokeh")
    from bokeh.document import Document

    from workbench.presentation import web

    t = web.WebTuner(Document(), load_design(_SCHEDULED), loop=_Loop(), folds=True)
    assert t.folds.disabled and t.folds.active == [] and "gain schedule" in t.folds.labels[0]
    t.close()


class _HeldExecutor:
    """An executor whose jobs run when the test says so (a worker still computing)."""

    def __init__(self):
        self.jobs = []

    def submit(self, fn, *args, **kwargs):
        from concurrent.futures import Future

        fut = Future()
        self.jobs.append((fut, fn, args, kwargs))
        return fut

    def release(self):
        fut, fn, args, kwargs = self.jobs.pop(0)
        fut.set_result(fn(*args, **kwargs))


def test_a_map_move_answers_at_once_with_the_exact_interval_over_the_stale_map():
    """With worker processes (serve, the notebook): a z_GB move shows the new design's
    own stable interval (exactly find_crossings') over the old map, dimmed and titled
    stale, then the new map; moves while a map is computed ask for one map, the
    newest sliders'."""
    pytest.importorskip("bokeh")
    from bokeh.document import Document

    from workbench.linear.crossings import find_crossings
    from workbench.presentation import web

    ex, loop = _HeldExecutor(), _Loop()
    t = web.WebTuner(Document(), load_design(), loop=loop, maps=ex)
    old_image, title = t.src_regions.data["image"][0].copy(), t.map.title.text
    t.sliders["z_GB"].value = 4.0  # a move in the page
    loop.run(lambda: len(ex.jobs) == 1)
    assert t.view.stale and t.design.z_GB == pytest.approx(0.04)
    assert t.view.interval == find_crossings(t.design).stable_interval()  # exact, not the old map's
    assert t.map.title.text.startswith("computing the map") and t._image.glyph.global_alpha < 1.0
    np.testing.assert_array_equal(t.src_regions.data["image"][0], old_image)
    assert "T_C' = 4.75" in t.info.text
    t.sliders["z_GB"].value = 5.0
    t.sliders["z_GB"].value = 6.0
    loop.run(lambda: t.design.z_GB == pytest.approx(0.06))
    assert len(ex.jobs) == 1 and t.view.stale  # one map at a time
    ex.release()  # the 4 cm map arrives: the sliders have moved on, the 6 cm one is asked for
    loop.run(lambda: len(ex.jobs) == 1 and ex.jobs[0][2][0].z_GB == pytest.approx(0.06))
    assert t.view.stale
    ex.release()
    assert loop.run(lambda: not t.view.stale)
    assert t.view.bmap.design.z_GB == pytest.approx(0.06) and t.map.title.text == title
    assert t._image.glyph.global_alpha == 1.0 and not np.array_equal(t.src_regions.data["image"][0], old_image)
    assert t.view.interval == find_crossings(t.design).stable_interval()
    t.close()
