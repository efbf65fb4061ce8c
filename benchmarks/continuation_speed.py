"""Issue 9's speed targets, measured as the user sees them (whole processes).

    python benchmarks/continuation_speed.py

- `workbench report` (full, baseline) against `python -c "import matplotlib.pyplot,
  scipy.integrate, control, cvxpy"` on the same machine (target: at most 4x);
- `workbench verify` (full, baseline; target: under 20 s);
- 1000 simulations of 2000 s each through the ensemble integrator (target: 10 s);
- `workbench cycles --tc 10` (every branch of the baseline at T_C' = 10).

Each process is run three times; the best time is printed.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def best(cmd, n=3, **kw) -> float:
    out = []
    for _ in range(n):
        t = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, **kw)
        out.append(time.perf_counter() - t)
    return min(out)


def main():
    exe = [sys.executable, "-m", "workbench"]
    with tempfile.TemporaryDirectory() as d:
        imp = best([sys.executable, "-c", "import matplotlib.pyplot, scipy.integrate, control, cvxpy"])
        rep = best(exe + ["report", "--quiet", "-o", str(Path(d) / "r.pdf")])
        ver = best(exe + ["verify", "-o", d], n=2)
        cyc = best(exe + ["cycles", "--tc", "10", "--json", str(Path(d) / "c.json")])
    print(f"imports {imp:.2f} s; report {rep:.2f} s = {rep / imp:.1f}x; verify {ver:.2f} s; cycles {cyc:.2f} s")

    from workbench.model.design import load_design
    from workbench.model.vectorfield import dive_plane_field
    from workbench.numerics.ensemble import integrate_ensemble

    F = dive_plane_field(load_design())
    N = 1000
    u = np.linspace(0.3, 1.04, N)
    X0 = np.zeros((4, N))
    X0[1] = 0.03
    ts = []
    for _ in range(3):
        t = time.perf_counter()
        r = integrate_ensemble(F, X0, u, 2000.0)
        ts.append(time.perf_counter() - t)
    print(f"1000 runs of 2000 s: {min(ts):.2f} s (RK4 step {r.dt:.3f} s)")


if __name__ == "__main__":
    main()
