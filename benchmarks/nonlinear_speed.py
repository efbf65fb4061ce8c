"""Speed of the nonlinear analysis.

Run by hand:  python benchmarks/nonlinear_speed.py
Targets (issue 3): l1 at every Hopf point of the default 400-level map in under
0.5 s; a 2000 s simulation of the full model in under 2 s.
"""

from __future__ import annotations

import time

import numpy as np

from workbench.bifurcation.maps import bifurcation_map
from workbench.bifurcation.normal_form import hopf_l1_batch
from workbench.linear.crossings import gains_for_levels
from workbench.model.design import load_design
from workbench.model.dynamics import reduced_model
from workbench.timedomain.simulate import simulate


def best_of(fn, n=5):
    fn()
    best = np.inf
    for _ in range(n):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def main():
    d = load_design()
    bmap = bifurcation_map(d, l1=False)
    hopf = [b for b in bmap.boundaries if b.kind == "hopf"]
    U = np.concatenate([b.u_ratio for b in hopf]) * d.U0
    T = np.concatenate([b.T_C for b in hopf])
    w = np.concatenate([b.omega for b in hopf])
    model = reduced_model(d)

    def l1_all():
        return hopf_l1_batch(d, U, gains_for_levels(model, T), w)

    t_l1 = best_of(l1_all)
    t_map_l1 = best_of(lambda: bifurcation_map(d))
    print(f"l1 at {len(U)} Hopf points of the default map: {1e3 * t_l1:.0f} ms "
          f"(map with l1: {1e3 * t_map_l1:.0f} ms)")
    for u, T_C, what in ((1.0, None, "converging"), (0.52, 10.0, "limit cycle"),
                         (1.03, None, "slowly converging near U0")):
        t = best_of(lambda u=u, T_C=T_C: simulate(d, u, T_C=T_C, duration=2000.0, max_extend=1.0), n=3)
        r = simulate(d, u, T_C=T_C, duration=2000.0, max_extend=1.0)
        print(f"2000 s simulation, U/U0 = {u:g} ({what}, {r.outcome}): {t:.2f} s")


if __name__ == "__main__":
    main()
