"""Speed of one robust gain search (issue 4 target: under 10 s).

Run by hand:  python benchmarks/synthesis_speed.py
"""

from __future__ import annotations

import time

from workbench.model.design import load_design
from workbench.synthesis.search import optimize


def main():
    d = load_design()
    for label, kw in (("LMI bisection + exact verification", dict(direct=False, simulate_edges=False, pdl=False)),
                      ("full (edge simulations, piecewise certificate, direct search)", {})):
        t = time.perf_counter()
        r = optimize(d, **kw)
        el = time.perf_counter() - t
        print(f"{label}: {el:.2f} s, {r.bisection_steps} LMI solves, certified {r.certified}, "
              f"verified upper end {r.verified[1]:.4f} (pole placement {r.pole_placement['verified'][1]:.4f})")


if __name__ == "__main__":
    main()
