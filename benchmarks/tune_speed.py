"""Redraw time of the tuner per slider move (issue 5 target: under 100 ms).

Run by hand:  python benchmarks/tune_speed.py
Headless (Agg); draw_idle is coalesced into one draw per move, as an interactive
backend does, and the time is the map, l1 and regions recomputed plus one full draw.
"""

from __future__ import annotations

import statistics
import time

import matplotlib

matplotlib.use("Agg")

from workbench.design import load_design  # noqa: E402
from workbench.tune import Tuner  # noqa: E402


def main():
    t = Tuner(load_design())
    canvas = t.fig.canvas
    canvas.draw()
    canvas.draw_idle = lambda *a, **k: None
    times = {"update": [], "draw": []}
    for key, values in (("alpha", (0.1, 0.4, 0.7, 1.0)), ("z_GB", (0.04, 0.08, 0.12)),
                        ("T_C", (3.0, 8.0, 15.0)), ("U0", (1.5, 3.5, 4.5))):
        for v in values:
            a = time.perf_counter()
            t.set(**{key: v})
            b = time.perf_counter()
            canvas.draw()
            c = time.perf_counter()
            times["update"].append(b - a)
            times["draw"].append(c - b)
    tot = [u + d for u, d in zip(times["update"], times["draw"])]
    print(f"slider move: median {1e3 * statistics.median(tot):.0f} ms, max {1e3 * max(tot):.0f} ms "
          f"(recompute {1e3 * statistics.median(times['update']):.0f} ms + draw "
          f"{1e3 * statistics.median(times['draw']):.0f} ms), {len(tot)} moves")


if __name__ == "__main__":
    main()
