"""Speed of the default map against a plain implementation of the paper's method.

Run by hand:  python benchmarks/map_speed.py
Records: the default map (400 T_C' levels, all crossings), the plain method with
python-control (200 speeds, ``ss(...).poles()`` at each, bisection on sign changes of
the number of unstable poles), how many crossings the plain method misses, and the
start-up time of ``workbench crossings --json -`` against ``import numpy, scipy.linalg``.
"""

from __future__ import annotations

import platform
import statistics
import subprocess
import sys
import time

import numpy as np

from workbench.bifurcation.maps import bifurcation_map
from workbench.model.control_law import desired_coefficients
from workbench.model.design import load_design
from workbench.model.dynamics import reduced_model
from workbench.model.plant import system_matrices


def best_of(fn, n=7):
    fn()
    times = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def plain_method(design, levels, n_speeds=200, n_bisect=40):
    """The paper's pseudo-root-locus with python-control, done plainly."""
    import control

    m = reduced_model(design)
    A0, B0 = system_matrices(m, design.U0)
    found = []
    lo, hi = design.u_ratio_range
    u = np.linspace(lo, hi, n_speeds)

    def n_unstable(K, ui):
        A, B = system_matrices(m, ui * design.U0)
        return int(np.sum(control.ss(A - B @ K[None, :], B, np.eye(4), 0).poles().real > 0))

    for T in levels:
        a = desired_coefficients(T, design.U0, m.L)[1] / 4
        K = np.ravel(control.acker(A0, B0, [-a] * 4))
        N = [n_unstable(K, ui) for ui in u]
        for i in range(n_speeds - 1):
            if N[i] != N[i + 1]:
                x0, x1, n0 = u[i], u[i + 1], N[i]
                for _ in range(n_bisect):
                    xm = 0.5 * (x0 + x1)
                    if n_unstable(K, xm) == n0:
                        x0 = xm
                    else:
                        x1 = xm
                found.append((T, 0.5 * (x0 + x1)))
    return found


def startup(cmd, n=7):
    times = []
    for _ in range(n):
        t = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main():
    d = load_design()
    t_map = best_of(lambda: bifurcation_map(d, l1=False))
    t_map_l1 = best_of(lambda: bifurcation_map(d))
    bmap = bifurcation_map(d, l1=False)
    ours = [(T, u) for b in bmap.boundaries for T, u in zip(b.T_C, b.u_ratio, strict=True)
            if np.any(np.isclose(bmap.T_C_levels, T, rtol=0, atol=1e-12))]
    print(f"default map: {len(bmap.T_C_levels)} levels, {len(ours)} crossings, best {1e3 * t_map:.1f} ms "
          f"(with l1 at every Hopf point: {1e3 * t_map_l1:.1f} ms)")

    t = time.perf_counter()
    plain = plain_method(d, bmap.T_C_levels)
    t_plain = time.perf_counter() - t
    plain_by_T: dict[float, list[float]] = {}
    for T, u in plain:
        plain_by_T.setdefault(T, []).append(u)
    missed = sum(1 for T, u in ours if not any(abs(u - v) < 1e-6 for v in plain_by_T.get(T, [])))
    print(f"plain python-control method: {len(plain)} crossings, {t_plain:.2f} s, "
          f"{t_plain / t_map:.0f}x slower; misses {missed} of our {len(ours)} crossings")

    t_cli = startup([sys.executable, "-m", "workbench", "crossings", "--json", "-"])
    t_np = startup([sys.executable, "-c", "import numpy, scipy.linalg"])
    print(f"start-up: 'workbench crossings --json -' {1e3 * t_cli:.0f} ms, "
          f"'import numpy, scipy.linalg' {1e3 * t_np:.0f} ms, ratio {t_cli / t_np:.2f} (target <= 2)")
    print(f"machine: {platform.processor() or platform.machine()}, {platform.python_version()}, numpy {np.__version__}")


if __name__ == "__main__":
    main()
