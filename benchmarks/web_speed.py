"""The web tuner's latency as the user sees it: a slider move to changed pixels (issue 26).

    python benchmarks/web_speed.py                 # one session, 40 moves
    python benchmarks/web_speed.py --sessions 10   # ten sessions moving at once
    python benchmarks/web_speed.py --jupyterlab    # wb.tuner() in a JupyterLab cell

The server runs as its own process (``workbench serve --no-browser`` on a loopback
port); headless Chromium (Debian's) loads the page.  Each move happens in the page: the
T_C' (or z_GB) slider's handle gets an ArrowRight key, the clock starts then, and stops
at the first animation frame where the map's canvas has other pixels (a checksum of its
image data).  So a move's time is the browser's event, the round trip to the server,
the map's recomputation there, the arrays back, and the redraw.  With several sessions
every page moves at once, each round.  With ``--jupyterlab`` the app is
``wb.tuner()`` in a notebook cell: JupyterLab runs on a loopback port, the page opens
the notebook and runs its cell, and the moves go through Jupyter's widget channel to
the kernel.

Printed: the median, 95th percentile and largest latency (ms) over the moves.  A move
that changes the map (z_GB) is answered first with the old map dimmed and the new
design's exact stable interval (the first changed pixels), then with the new map: the
time to the second (the map's title back from "computing ...") is printed too.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from _lab import free_port, jupyterlab, wait_port

_SETUP = """() => {
  const m = Bokeh.documents[0].get_model_by_name('map');
  function find(v) { if (v.model === m) return v;
    for (const c of (v.child_views ?? [])) { const r = find(c); if (r) return r; } return null; }
  let pv = null; for (const r of Object.values(Bokeh.index)) { pv = find(r); if (pv) break; }
  window.__wbCanvases = [pv.canvas_view.primary.canvas, pv.canvas_view.overlays.canvas];
  return [window.__wbCanvases[0].width, window.__wbCanvases[0].height];
}"""

_MOVE = """([k, key]) => {
  function sig() { let h = 0;  // both layers: the map (primary) and what is drawn over it (overlays)
    for (const c of window.__wbCanvases) { const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      // every 4th pixel of every 4th row: the star (20 px) moved one step changes several of them
      for (let y = 0; y < c.height; y += 4) for (let i = 4 * y * c.width; i < 4 * (y + 1) * c.width; i += 16) {
        h = (h * 31 + d[i] + 7 * d[i + 1] + 3 * d[i + 3]) | 0; } }
    return h; }
  const before = sig();
  window.__wbDone = undefined;
  const h = window.__wbHandles[k];
  const t0 = performance.now();
  h.dispatchEvent(new KeyboardEvent('keydown', {key: key, bubbles: true}));
  const m = Bokeh.documents[0].get_model_by_name('map');
  window.__wbFull = undefined;
  function full() { if (!m.title.text.startsWith('computing')) { window.__wbFull = performance.now() - t0; }
                    else if (performance.now() - t0 > 20000) { window.__wbFull = -1; }
                    else { requestAnimationFrame(full); } }
  function poll() { if (sig() !== before) { window.__wbDone = performance.now() - t0; requestAnimationFrame(full); }
                    else if (performance.now() - t0 > 20000) { window.__wbDone = -1; window.__wbFull = -1; }
                    else { requestAnimationFrame(poll); } }
  // the pixels are read every frame from the server's first change on (the slider's own
  // changes are the page's): no pixel can change before it, and ten pages reading their
  // canvases every frame while they wait would take the cores from the server measured
  const doc = Bokeh.documents[0];
  const first = (ev) => { if ((ev.model?.name ?? '').startsWith('slider-')) return;
                          doc.remove_on_change(first); requestAnimationFrame(poll); };
  doc.on_change(first);
  setTimeout(() => { if (window.__wbDone === undefined) { doc.remove_on_change(first); window.__wbDone = -1;
                                                          window.__wbFull = -1; } }, 20000);
  return true;
}"""

_HANDLES = """() => {
  function all(root) { const out = []; for (const e of root.querySelectorAll('*')) { out.push(e);
    if (e.shadowRoot) out.push(...all(e.shadowRoot)); } return out; }
  window.__wbHandles = all(document).filter(e => e.classList && e.classList.contains('noUi-handle'));
  return window.__wbHandles.length;
}"""


def _open_notebook(b, url: str):
    pg = b.new_page(viewport={"width": 1400, "height": 1000})
    pg.goto(url)
    pg.wait_for_selector(".jp-Notebook .jp-Cell", timeout=120000)
    pg.wait_for_timeout(2000)
    pg.locator(".jp-Cell").first.click()
    pg.keyboard.press("Shift+Enter")
    return pg


@contextlib.contextmanager
def _serve(folder: Path):
    """``workbench serve`` on a free loopback port; yields its URL, terminates it after."""
    port = free_port()
    server = subprocess.Popen([sys.executable, "-m", "workbench", "serve", "--port", str(port), "--no-browser"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=folder)
    try:
        wait_port(port)
        yield f"http://127.0.0.1:{port}/"
    finally:
        server.terminate()
        server.wait(20)


def _measure(url: str, args, k: int) -> tuple[list[float], list[float]]:
    """Open the sessions' pages at ``url`` and move slider ``k`` in each, ``args.moves``
    times; the latencies to the first changed pixels and to the full map (ms)."""
    from playwright.sync_api import sync_playwright

    lat: list[float] = []
    full: list[float] = []
    with sync_playwright() as pw:
        path = shutil.which("chromium")
        b = pw.chromium.launch(executable_path=path, headless=True, args=["--no-sandbox"]) if path else \
            pw.chromium.launch(headless=True)
        pages = []
        for _ in range(args.sessions):
            if args.jupyterlab:
                pg = _open_notebook(b, url)
            else:
                pg = b.new_page(viewport={"width": 1300, "height": 820})
                pg.goto(url)
            pg.locator("pre", has_text="stable for U/U0").first.wait_for(timeout=120000)
            pg.evaluate(_SETUP)
            assert pg.evaluate(_HANDLES) == 4
            pages.append(pg)
        time.sleep(1.0)
        for i in range(args.moves):
            key = "ArrowRight" if (i // 10) % 2 == 0 else "ArrowLeft"  # to and fro, in range
            for pg in pages:
                pg.evaluate(_MOVE, [k, key])
            for pg in pages:
                pg.wait_for_function("() => window.__wbDone !== undefined && window.__wbFull !== undefined",
                                     timeout=30000)
                lat.append(float(pg.evaluate("() => window.__wbDone")))
                full.append(float(pg.evaluate("() => window.__wbFull")))
            time.sleep(0.15)
        b.close()
    return lat, full


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sessions", type=int, default=1)
    ap.add_argument("--moves", type=int, default=40)
    ap.add_argument("--slider", choices=["T_C", "z_GB"], default="T_C")
    ap.add_argument("--jupyterlab", action="store_true", help="the tuner in a JupyterLab cell (one session)")
    ap.add_argument("--nice-browser", action="store_true",
                    help="run the browser at the lowest CPU priority: the users' browsers are on their own "
                         "machines, and here the pages would take the server's two cores")
    args = ap.parse_args()
    k = {"z_GB": 1, "T_C": 2}[args.slider]
    with tempfile.TemporaryDirectory(prefix="web-speed-") as folder:
        if args.jupyterlab:
            args.sessions = 1
            server = jupyterlab(Path(folder), ["import workbench as wb\n", "wb.tuner()"], token="bench")
        else:
            server = _serve(Path(folder))
        with server as url:
            if args.nice_browser:  # the server has started: only the browser, started below, inherits this
                os.nice(19)
            lat, full = _measure(url, args, k)
    a = np.array(lat)
    bad = int(np.sum(a < 0))
    a = a[a >= 0]
    where = "in a JupyterLab cell" if args.jupyterlab else f"{args.sessions} session(s)"
    print(f"{where}, {len(a)} moves of {args.slider} (+-1 step): slider move -> changed pixels "
          f"median {np.median(a):.0f} ms, 95th percentile {np.percentile(a, 95):.0f} ms, largest {a.max():.0f} ms"
          + (f"; {bad} moves changed no pixel within 20 s" if bad else ""))
    f = np.array(full)
    f = f[f >= 0]
    if len(f) and args.slider != "T_C":  # a move that changes the map: its first reply is the stale map
        print(f"  the new map drawn (the title no longer 'computing ...'): median {np.median(f):.0f} ms, "
              f"95th percentile {np.percentile(f, 95):.0f} ms, largest {f.max():.0f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
