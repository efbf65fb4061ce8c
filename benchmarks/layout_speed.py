"""Issue 21's layout step against the tree before it, side by side: the map, the
crossings, the tuner's map, and two whole processes (``workbench crossings --json -``
and the full ``workbench report``).  Best of several runs each, trees alternated:

    python benchmarks/layout_speed.py OLD_TREE NEW_TREE

Each tree is imported from its own path (``sys.path[0]``), so two checkouts of the
same venv can be compared.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time

INNER = r"""
import sys, timeit, json
sys.path.insert(0, sys.argv[1])
import workbench as wb
d = wb.load_design()
def best(f, n, r=5):
    return min(timeit.repeat(f, number=n, repeat=r)) / n
out = {
    "map_400_l1_ms": 1e3 * best(lambda: wb.bifurcation_map(d), 3),
    "map_400_no_l1_ms": 1e3 * best(lambda: wb.bifurcation_map(d, l1=False), 3),
    "tuner_map_64_strips_ms": 1e3 * best(lambda: wb.bifurcation_map(d, levels=64, strips=True, strip_halvings=12), 3),
    "find_crossings_ms": 1e3 * best(lambda: wb.find_crossings(d), 20),
    "file": wb.__file__,
}
print(json.dumps(out))
"""

PROCESS = ("import sys; sys.path.insert(0, sys.argv[1]); from workbench.cli import main; "
           "sys.exit(main(sys.argv[2:]))")


def _process_seconds(tree: str, args: list[str], repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-c", PROCESS, tree, *args], check=True, capture_output=True)
        best = min(best, time.perf_counter() - t)
    return best


def main() -> None:
    trees = sys.argv[1:3]
    results = {t: {} for t in trees}
    for _round in range(2):
        for tree in trees:
            r = json.loads(subprocess.run([sys.executable, "-c", INNER, tree], check=True, capture_output=True,
                                          text=True).stdout)
            for k, v in r.items():
                results[tree][k] = v if k == "file" else min(v, results[tree].get(k, float("inf")))
            results[tree]["crossings_process_s"] = min(
                _process_seconds(tree, ["crossings", "--json", "-"], 3), results[tree].get("crossings_process_s", 9e9))
            with tempfile.TemporaryDirectory() as tmp:
                results[tree]["report_process_s"] = min(
                    _process_seconds(tree, ["report", "-o", f"{tmp}/r.pdf", "--quiet"], 2),
                    results[tree].get("report_process_s", 9e9))
    print(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
