"""The tuner in JupyterLab with ipympl, driven in headless Chromium (issue 10).

    pip install jupyterlab ipympl playwright      # and: apt install chromium
    python benchmarks/tune_jupyterlab.py [--width 1366 --height 900]

Starts JupyterLab on 127.0.0.1 (a free port, a token, a temporary folder: `_lab.py`),
opens a notebook that runs ``%matplotlib widget`` and ``Tuner(wb.load_design())``, and reports:

- whether the figure fits the cell beside JupyterLab's file browser (canvas width
  against the output area's);
- the time from a slider drag's mouse release to changed pixels on the canvas (polled
  by screenshots of the canvas, which take about 0.1 s themselves: an upper bound);
- a screenshot after a map click (readout and simulation), for a person to look at.

Everything stops by itself: the server is terminated at the end or on any error.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
import time
from pathlib import Path

from _lab import jupyterlab

CELL = ["%matplotlib widget\n", "import workbench as wb\n", "from workbench.tune import Tuner\n",
        "t = Tuner(wb.load_design())"]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--width", type=int, default=1366)
    ap.add_argument("--height", type=int, default=900)
    ap.add_argument("--moves", type=int, default=6)
    ap.add_argument("--screenshot", default="tune_jupyterlab.png")
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        sys.exit("no chromium: apt install chromium")
    with tempfile.TemporaryDirectory() as work, jupyterlab(Path(work), CELL, token="bench") as url, \
            sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": args.width, "height": args.height})
        page.goto(url)
        page.wait_for_selector(".jp-Notebook", timeout=60000)
        time.sleep(3)
        select = page.locator("button:has-text('Select')")
        if select.count():
            select.first.click()
            time.sleep(3)
        page.click(".jp-Cell >> nth=0")
        t0 = time.time()
        page.keyboard.press("Shift+Enter")
        page.wait_for_selector(".jupyter-matplotlib-figure canvas", timeout=120000)
        canvas = page.locator(".jupyter-matplotlib-canvas-div canvas").last
        time.sleep(5)
        print(f"figure shown {time.time() - t0:.1f} s after the cell was run")
        box = canvas.bounding_box()
        out = page.locator(".jp-Cell-outputArea").first.bounding_box()
        fits = box["x"] + box["width"] <= out["x"] + out["width"]
        print(f"viewport {args.width}x{args.height}: canvas {box['width']:.0f} px from x = {box['x']:.0f}, "
              f"output area to x = {out['x'] + out['width']:.0f}: {'fits' if fits else 'CUT OFF'}")
        sx, sy = box["x"] + 0.30 * box["width"], box["y"] + 0.83 * box["height"]  # the T_C' slider
        times = []
        for k in range(args.moves):
            before = canvas.screenshot()
            x = sx + 15 * (k + 1)
            page.mouse.move(x - 15, sy)
            page.mouse.down()
            page.mouse.move(x, sy)
            t = time.time()
            page.mouse.up()
            while canvas.screenshot() == before and time.time() - t < 10:
                pass
            times.append(time.time() - t)
            time.sleep(1.0)
        times.sort()
        print("slider release to new pixels (s): " + ", ".join(f"{x:.2f}" for x in times)
              + f"; median {times[len(times) // 2]:.2f}")
        errs = page.locator(".jp-OutputArea-output[data-mime-type=\"application/vnd.jupyter.stderr\"]")
        if errs.count():
            print("stderr in the cell:", errs.all_inner_texts()[-1][-1500:])
        page.mouse.click(box["x"] + 0.30 * box["width"], box["y"] + 0.45 * box["height"])
        time.sleep(8)
        page.screenshot(path=args.screenshot)
        print(f"screenshot after a map click: {args.screenshot}")
        browser.close()


if __name__ == "__main__":
    main()
