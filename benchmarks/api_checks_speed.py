"""The cost of the public API's argument checks (issue 20 item 17), best of five.

A call from outside the package pays the checks once; the package's own calls pass
through.  Run from a tree (or give another tree's path to compare commits side by side):

    python benchmarks/api_checks_speed.py [TREE]
"""

from __future__ import annotations

import sys
import timeit


def main() -> None:
    if len(sys.argv) > 1:
        sys.path.insert(0, sys.argv[1])
    import workbench as wb
    from workbench.model import plant as linear

    d = wb.load_design()
    m, K = wb.reduced_model(d), wb.design_gains(d)

    def best(f, n):
        return min(timeit.repeat(f, number=n, repeat=5)) / n

    print(f"{wb.__file__}: closed_loop_matrix {best(lambda: linear.closed_loop_matrix(m, K, 2.7), 5000) * 1e6:.1f} us, "
          f"find_crossings {best(lambda: wb.find_crossings(d), 20) * 1e3:.2f} ms, "
          f"map (64 levels) {best(lambda: wb.bifurcation_map(d, levels=64), 3) * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
