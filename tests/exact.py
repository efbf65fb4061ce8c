"""Exact rational arithmetic on float matrices, for tests that must not trust rounding.

A float is a rational number, so the characteristic polynomial of a float matrix can be
computed with no rounding at all (``fractions.Fraction``), and its Hurwitz stability
decided exactly.  Tests use these as the reference against which the floating-point
core is checked, and to size tolerances from the conditioning of a computation rather
than from the digits one machine happened to print.
"""

from __future__ import annotations

from fractions import Fraction
from itertools import combinations, permutations

import numpy as np

EPS = float(np.finfo(float).eps)


def _sign(perm) -> int:  # written again on purpose: the reference imports nothing it checks
    s, p = 1, list(perm)
    for i in range(len(p)):
        while p[i] != i:
            j = p[i]
            p[i], p[j] = p[j], p[i]
            s = -s
    return s


_PERMS: dict[int, list[tuple[int, tuple[int, ...]]]] = {}


def _perms(k: int):
    if k not in _PERMS:
        _PERMS[k] = [(_sign(p), p) for p in permutations(range(k))]
    return _PERMS[k]


def _principal_sums(M, k: int, signed: bool):
    """Sum over principal k x k submatrices of det (signed) or permanent (unsigned)."""
    total = Fraction(0) if signed else 0.0
    for S in combinations(range(len(M)), k):
        for sgn, p in _perms(k):
            t = Fraction(sgn) if signed else 1.0
            for i in range(k):
                t *= M[S[i]][S[p[i]]]
            total += t
    return total


def exact_charpoly(M) -> list[Fraction]:
    """Coefficients [1, c_{n-1}, ..., c_0] of det(s I - M), exactly, for a float matrix M."""
    F = [[Fraction(float(x)) for x in row] for row in np.asarray(M, dtype=float)]
    n = len(F)
    return [Fraction(1)] + [(-1) ** k * _principal_sums(F, k, True) for k in range(1, n + 1)]


def term_scale(M_abs) -> np.ndarray:
    """For each coefficient of det(s I - M), the sum of |terms| that form it.

    ``M_abs`` is an entrywise bound on |M|; the result [1, s_{n-1}, ..., s_0] is the sum
    over principal k x k submatrices of their permanents.  A coefficient computed from
    entries with relative errors e cannot be trusted beyond about e times this number.
    """
    A = np.asarray(M_abs, dtype=float).tolist()
    return np.array([1.0] + [_principal_sums(A, k, False) for k in range(1, len(A) + 1)])


def hurwitz_stable(coeffs) -> bool:
    """Exact Routh-Hurwitz test: are all roots of the monic polynomial in the open left half-plane?

    ``coeffs`` are exact rationals [1, a_{n-1}, ..., a_0] (highest power first).  Uses
    the Routh array in rational arithmetic, so the answer is never a rounding artefact;
    a zero in the first column (a root on the axis, or a degenerate array) is "not stable".
    """
    a = [Fraction(c) for c in coeffs]
    if any(c <= 0 for c in a):
        return False
    rows = [a[0::2], a[1::2]]
    n = len(a) - 1
    for _ in range(n - 1):
        r0, r1 = rows[-2], rows[-1]
        if r1[0] == 0:
            return False
        r1 = r1 + [Fraction(0)] * (len(r0) - len(r1))
        nxt = [(r1[0] * r0[j + 1] - r0[0] * r1[j + 1]) / r1[0] for j in range(len(r0) - 1)]
        if not nxt:
            break
        rows.append(nxt)
    return all(r[0] > 0 for r in rows[:n + 1])


def matrix_is_hurwitz(M) -> bool:
    """Exactly: are all eigenvalues of the float matrix M in the open left half-plane?"""
    return hurwitz_stable(exact_charpoly(M))
