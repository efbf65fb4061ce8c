"""Redraw time of the tuner per slider move, as a user sees it (issue 10: under 100 ms).

Run by hand, on a real interactive backend:

    xvfb-run -a python benchmarks/tune_speed.py            # TkAgg on an X server
    xvfb-run -a python benchmarks/tune_speed.py --qt       # QtAgg (needs PyQt6)
    python benchmarks/tune_speed.py --agg                  # headless, for comparison
    xvfb-run -a python benchmarks/tune_speed.py designs/suboff-scheduled.toml   # another design

Each move is timed from the slider's new value to the moment the window system has
been given the new pixels (the blit done and the toolkit's pending events flushed):
the map, l1, region strips and stable interval recomputed, the changed artists drawn.
A map click (readout + start of the background simulation) is timed the same way.
"""

from __future__ import annotations

import statistics
import sys
import time


def main():
    import matplotlib

    backend = "QtAgg" if "--qt" in sys.argv else "Agg" if "--agg" in sys.argv else "TkAgg"
    matplotlib.use(backend)
    import matplotlib.pyplot as plt

    from workbench.model.design import load_design
    from workbench.presentation.tune import Tuner

    paths = [a for a in sys.argv[1:] if not a.startswith("--")]
    t = Tuner(load_design(paths[0] if paths else None))
    plt.show(block=False)
    canvas = t.fig.canvas
    for _ in range(4):  # let the window map and settle (its first resize redraws everything)
        plt.pause(0.3)
        canvas.flush_events()
    moves, parts = [], []
    for key, values in (("alpha", (0.1, 0.4, 0.7, 1.0)), ("z_GB", (0.04, 0.08, 0.12)),
                        ("T_C", (3.0, 8.0, 15.0)), ("U0", (1.5, 3.5, 4.5))):
        for v in values:
            a = time.perf_counter()
            t.set(**{key: v})
            canvas.flush_events()
            moves.append(time.perf_counter() - a)
            parts.append(t.timing)
    clicks = []
    for u, T in ((0.9, 6.0), (1.2, 10.0), (0.6, 20.0)):
        a = time.perf_counter()
        t.simulate_at(u, T)
        canvas.flush_events()
        clicks.append(time.perf_counter() - a)
        t.wait()
    full = []
    for _ in range(3):
        a = time.perf_counter()
        canvas.draw()
        canvas.flush_events()
        full.append(time.perf_counter() - a)
    print("moves (ms):", " ".join(f"{1e3 * m:.0f}" for m in moves))
    comp = statistics.median(p["compute"] for p in parts)
    draw = statistics.median(p["draw"] for p in parts)
    print(f"  of which: recompute {1e3 * comp:.0f} ms, drawing the changed artists and blitting {1e3 * draw:.0f} ms, "
          "the rest the toolkit putting the pixels on screen")
    print(f"{backend}: slider move median {1e3 * statistics.median(moves):.0f} ms, max {1e3 * max(moves):.0f} ms "
          f"({len(moves)} moves); map click (readout, simulation started) median "
          f"{1e3 * statistics.median(clicks):.0f} ms; a full redraw {1e3 * statistics.median(full):.0f} ms")
    plt.close(t.fig)


if __name__ == "__main__":
    main()
