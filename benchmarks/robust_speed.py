"""The robustness proof's speed (issue 22): all 11 banded coefficients on the LQR design
(target <= 60 s on 2 cores), one to three coefficients (target <= 2 s each), and the
paper's baseline (not robust at U0); in-process, best of ``--repeat`` runs, and the
``workbench robust`` command as a whole process.

    python benchmarks/robust_speed.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def best(f, repeat: int) -> tuple[float, object]:
    out, times = None, []
    for _ in range(repeat):
        t = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t)
    return min(times), out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    from workbench.linear.robust import robust_interval
    from workbench.model.design import load_design

    lqr = load_design(ROOT / "designs" / "suboff-lqr.toml")
    base = load_design(ROOT / "designs" / "suboff-baseline.toml")
    robust_interval(lqr, coefficients=["M_w"])  # imports and caches warmed
    cases = [("LQR, all 11 coefficients", lqr, None), ("LQR, M_w", lqr, ["M_w"]),
             ("LQR, M_w M_q", lqr, ["M_w", "M_q"]), ("LQR, M_w M_q Z_delta", lqr, ["M_w", "M_q", "Z_delta"]),
             ("baseline, all 11 coefficients", base, None)]
    for label, d, names in cases:
        t, r = best(lambda d=d, names=names: robust_interval(d, coefficients=names), args.repeat)
        iv = r.proven_interval
        what = (f"proven [{iv[0]:.4f}, {iv[1]:.4f}], gap {r.gap:.4f}" if iv is not None else r.status)
        print(f"{label:34s} {t:7.2f} s  {r.cells:6d} cells  {what}")
    t = time.perf_counter()
    subprocess.run([sys.executable, "-m", "workbench", "robust", str(ROOT / "designs" / "suboff-lqr.toml"),
                    "--json", "-"], check=True, capture_output=True)
    print(f"{'workbench robust (LQR) as a process':34s} {time.perf_counter() - t:7.2f} s")


if __name__ == "__main__":
    main()
