"""Sweep throughput (issue 12): crossings-only cases per second per core, the process
pool's speed-up on this machine's cores, and a Dask LocalCluster against the pool.

Each measurement runs the whole sweep as a user does (``run_sweep``: case keys, the
exact analysis, the SQLite store, one transaction per chunk) into a fresh store, best
of three.  The Dask cluster (loopback only, as many single-threaded worker processes
as the pool) is started once and warmed up with a small sweep first (its workers import
workbench on their first task), then timed like the pool.

    python benchmarks/sweep_speed.py [--cases 2000]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from workbench.synthesis.executors import DaskExecutor, ProcessExecutor, SerialExecutor
from workbench.synthesis.store import SweepStore
from workbench.synthesis.sweep import load_spec, run_sweep

SPEC = """
name = "bench"
seed = 11
[uncertainty]
draws = {draws}
[outputs]
criticality = false
[worst_case]
starts = 0
"""


def timed(spec, make_executor, folder: Path, tag: str, repeats: int = 3) -> float:
    best = float("inf")
    for k in range(repeats):
        ex = make_executor()
        try:
            with SweepStore(folder / f"{tag}-{k}.sqlite") as st:
                t0 = time.perf_counter()
                r = run_sweep(spec, st, ex)
                dt = time.perf_counter() - t0
                assert r.computed == len(spec.cases()) and r.errors == 0
        finally:
            ex.close()
        best = min(best, dt)
    return best


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", type=int, default=2000)
    ap.add_argument("--no-dask", action="store_true")
    args = ap.parse_args()
    cores = len(os.sched_getaffinity(0))
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "s.toml").write_text(SPEC.format(draws=args.cases - 1))
        spec = load_spec(folder / "s.toml")
        n = len(spec.cases())
        t1 = timed(spec, SerialExecutor, folder, "serial")
        print(f"serial: {n} cases in {t1:.2f} s = {n / t1:.0f} cases/s on one core")
        tp = timed(spec, lambda: ProcessExecutor(cores), folder, "pool")
        print(f"pool of {cores}: {tp:.2f} s = {n / tp:.0f} cases/s ({n / tp / cores:.0f} per core), "
              f"speed-up {t1 / tp:.2f}x")
        if not args.no_dask:
            from distributed import LocalCluster

            with LocalCluster(n_workers=cores, threads_per_worker=1, processes=True, host="127.0.0.1",
                              dashboard_address=None) as cluster:
                (folder / "w.toml").write_text(SPEC.format(draws=3 * cores))
                warm = load_spec(folder / "w.toml")
                ex = DaskExecutor(cluster.scheduler_address)
                with SweepStore(folder / "warm.sqlite") as st:
                    run_sweep(warm, st, ex)
                ex.close()
                td = timed(spec, lambda: DaskExecutor(cluster.scheduler_address), folder, "dask")
            print(f"Dask LocalCluster ({cores} workers): {td:.2f} s = {n / td:.0f} cases/s, "
                  f"{td / tp:.2f}x the pool's time")


if __name__ == "__main__":
    main()
