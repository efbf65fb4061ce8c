"""Where one continuation step's time goes: the pieces of a step on the AUTO benchmark's
branch (the SUBOFF baseline at T_C' = 10 without drag, H1's branch, NTST 24, NCOL 4),
each timed alone on a cycle of the middle of the branch.

    OPENBLAS_NUM_THREADS=1 python benchmarks/step_budget.py

A step makes one factorisation (at the predictor), about 2.6 residuals and 3.6 solves
(Newton's method with that factorisation kept), one set of interval maps at the
converged cycle and its Floquet multipliers.  If numba is importable, the batched
solve of the interval blocks is also timed as a plain compiled loop (LU with partial
pivoting), to see how much of that piece is numpy's overhead and how much arithmetic.
"""

from __future__ import annotations

import time

import numpy as np

from workbench.bifurcation.cycles import cycle_branches
from workbench.model.design import load_design
from workbench.model.vectorfield import dive_plane_field
from workbench.numerics import collocation as C
from workbench.numerics.continuation import continue_from_hopf


def best(f, n: int = 1000, rounds: int = 5) -> float:
    """The least mean time of ``rounds`` rounds of n calls, in microseconds."""
    f()
    out = np.inf
    for _ in range(rounds):
        t = time.perf_counter()
        for _ in range(n):
            f()
        out = min(out, (time.perf_counter() - t) / n)
    return 1e6 * out


def compiled_solve():
    """A compiled batched solve (numba), or None where numba is not installed."""
    try:
        from numba import njit
    except ImportError:
        return None

    @njit(cache=False)
    def solve(A, R):  # pragma: no cover - compiled
        N, m, _ = A.shape
        k = R.shape[2]
        X, L = R.copy(), A.copy()
        for j in range(N):
            a, x = L[j], X[j]
            for c in range(m):
                p, big = c, abs(a[c, c])
                for r in range(c + 1, m):
                    if abs(a[r, c]) > big:
                        p, big = r, abs(a[r, c])
                if p != c:
                    for q in range(m):
                        a[c, q], a[p, q] = a[p, q], a[c, q]
                    for q in range(k):
                        x[c, q], x[p, q] = x[p, q], x[c, q]
                for r in range(c + 1, m):
                    f = a[r, c] / a[c, c]
                    for q in range(c + 1, m):
                        a[r, q] -= f * a[c, q]
                    for q in range(k):
                        x[r, q] -= f * x[c, q]
            for c in range(m - 1, -1, -1):
                for q in range(k):
                    s = x[c, q]
                    for r in range(c + 1, m):
                        s -= a[c, r] * x[r, q]
                    x[c, q] = s / a[c, c]
        return X

    return solve


def main() -> None:
    d = load_design()
    b = cycle_branches(d, 10.0, drag=False).branches[0]
    F = dive_plane_field(d, T_C=10.0, drag=False)
    scale = np.array([0.15, 0.1 * d.U0, 0.15 * b.hopf_omega, 10 * d.U0 / b.hopf_omega])
    run = continue_from_hopf(F, b.hopf_u_ratio, b.hopf_omega, scale=scale, p_range=(0.05, 2.0),
                             stop_amplitude=lambda o: o.half_swing(200)[0] > np.radians(60))
    o = run.orbits[len(run.orbits) // 2]
    sysm = C._System(F, o.mesh, scale, o.T)
    Y = sysm.pack(o.X, o.T, o.p)
    tangent, ref = np.ones(sysm.size), sysm.at_gauss(o.X)[1]
    X, T, p = sysm.split(Y)
    _, _, _, J, _, _ = sysm._terms(Y)
    fac = sysm.condensed(Y, ref, tangent)
    R = sysm.residual(Y, ref, Y, tangent, 0.1)
    G = sysm.transfer(Y)
    f0 = F.f(X[:, :1], p)[:, 0]
    rows = [
        ("factorisation (condensed)", 1.0, best(lambda: sysm.condensed(Y, ref, tangent), 300)),
        ("  of which the field's f, J, f_p", None, best(lambda: sysm._terms(Y))),
        ("  of which the interval blocks", None, best(lambda: sysm.interval_blocks(X, T, J))),
        ("residual", 2.6, best(lambda: sysm.residual(Y, ref, Y, tangent, 0.1))),
        ("solve", 3.6, best(lambda: fac.solve(R))),
        ("interval maps at the cycle (transfer)", 1.0, best(lambda: sysm.transfer(Y), 300)),
        ("Floquet multipliers", 1.0, best(lambda: C.floquet(G, f0, scale), 300)),
        ("amplitude (half swing, 64 samples)", 1.0, best(lambda: o.half_swing(64), 300)),
    ]
    print(f"{'piece':42s} {'us':>8s} {'per step':>9s}")
    total = 0.0
    for name, per, us in rows:
        share = "" if per is None else f"{per * us:9.0f}"
        total += 0.0 if per is None else per * us
        print(f"{name:42s} {us:8.1f} {share}")
    print(f"{'sum of the pieces a step makes':42s} {'':8s} {total:9.0f}")
    n, Cn, N = F.n, 4 * F.n, o.mesh.ntst
    B = sysm.interval_blocks(X, T, J)
    Bi = np.ascontiguousarray(B[:, :, n:])
    solve = compiled_solve()
    for k in (n, n + 2, n + 2 + Cn):
        rhs = np.ascontiguousarray(np.random.default_rng(0).standard_normal((N, Cn, k)))
        t_numpy = best(lambda rhs=rhs: np.linalg.solve(Bi, rhs))
        line = f"batched solve, {N} blocks {Cn} x {Cn}, {k:2d} right-hand sides: numpy {t_numpy:6.1f} us"
        if solve is not None:
            assert np.allclose(solve(Bi, rhs), np.linalg.solve(Bi, rhs), rtol=1e-9, atol=1e-12)
            line += f", compiled loop {best(lambda rhs=rhs: solve(Bi, rhs)):6.1f} us"
        print(line)


if __name__ == "__main__":
    main()
