"""Sweep throughput (issue 12): crossings-only cases per second per core, the process
pool's speed-up on this machine's cores, and a Dask LocalCluster against the pool.

Each measurement runs the whole sweep as a user does (``run_sweep``: case keys, the
exact analysis, the SQLite store, one transaction per chunk) into a fresh store, best
of three.  The Dask cluster (loopback only, as many single-threaded worker processes
as the pool) is started once and warmed up with a small sweep first (its workers import
workbench on their first task).  The pool and the cluster run in turn, three times, the
cluster alive only for its own run (idle Dask workers still take CPU time from a
pool), and the best of each is compared.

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
        if args.no_dask:
            tp = timed(spec, lambda: ProcessExecutor(cores), folder, "pool")
            print(f"pool of {cores}: {tp:.2f} s = {n / tp:.0f} cases/s ({n / tp / cores:.0f} per core), "
                  f"speed-up {t1 / tp:.2f}x")
            return
        from distributed import LocalCluster

        # pool and cluster in turn (a drift of the machine's speed hits both), the
        # cluster only alive while it runs: idle Dask workers still take CPU time
        (folder / "w.toml").write_text(SPEC.format(draws=3 * cores))
        warm = load_spec(folder / "w.toml")
        tps, tds = [], []
        for k in range(3):
            tps.append(timed(spec, lambda: ProcessExecutor(cores), folder, f"pool{k}", repeats=1))
            with LocalCluster(n_workers=cores, threads_per_worker=1, processes=True, host="127.0.0.1",
                              dashboard_address=None) as cluster:
                ex = DaskExecutor(cluster.scheduler_address)
                with SweepStore(folder / f"warm{k}.sqlite") as st:
                    run_sweep(warm, st, ex)
                ex.close()
                tds.append(timed(spec, lambda: DaskExecutor(cluster.scheduler_address), folder, f"dask{k}",
                                 repeats=1))
        tp, td = min(tps), min(tds)
        print(f"pool of {cores}: {tp:.2f} s = {n / tp:.0f} cases/s ({n / tp / cores:.0f} per core), "
              f"speed-up {t1 / tp:.2f}x (runs {', '.join(f'{t:.2f}' for t in tps)} s)")
        print(f"Dask LocalCluster ({cores} workers): {td:.2f} s = {n / td:.0f} cases/s, {td / tp:.2f}x the pool's "
              f"time (runs {', '.join(f'{t:.2f}' for t in tds)} s)")


if __name__ == "__main__":
    main()
