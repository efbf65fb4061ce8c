"""The exact core per design: find_crossings on 200 SUBOFF vehicles with Z_w scaled by
up to 2 % (each a new model, so no cache helps), best of three.

    python benchmarks/crossings_speed.py
"""

from __future__ import annotations

import dataclasses
import time

from workbench.linear.crossings import find_crossings
from workbench.model.design import load_design


def main() -> None:
    d = load_design()
    v = d.vehicle

    def run(n: int) -> None:
        for i in range(n):
            vi = dataclasses.replace(v, Z_w=v.Z_w * (1 + 0.02 * i / n))
            find_crossings(dataclasses.replace(d, vehicle=vi))

    run(10)
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        run(200)
        best = min(best, time.perf_counter() - t0)
    print(f"find_crossings: {best / 200 * 1e3:.2f} ms per design (best of three runs of 200)")


if __name__ == "__main__":
    main()
