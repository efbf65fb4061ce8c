"""Polynomial and Hurwitz algebra on stacked coefficient arrays (model-free).

Polynomials are arrays of coefficients, lowest power first along the last axis, so a
whole map's polynomials (one per T_C' level) are multiplied, evaluated and
differentiated at once.  The Hurwitz determinants Delta_k of a monic degree-n
polynomial are expanded once into monomials of its coefficients
(:func:`hurwitz_monomials`); with Lienard-Chipart (:func:`lienard_chipart`) they decide
stability, with first-order rounding bounds (:func:`hurwitz_values`).
"""

from __future__ import annotations

from functools import lru_cache
from itertools import permutations

import numpy as np

__all__ = ["pmul", "peval", "pder", "hurwitz_h", "hurwitz_monomials", "lienard_chipart", "hurwitz_values",
           "hurwitz_poly", "hopf_omega2", "permutation_sign", "delta3_quartic", "bernstein_coefficients"]


def permutation_sign(perm) -> int:
    """The sign of a permutation, by counting transpositions.

    Parameters
    ----------
    perm : sequence of int
        A permutation of ``range(len(perm))``.

    Returns
    -------
    int
        +1 for an even permutation, -1 for an odd one.
    """
    s, p = 1, list(perm)
    for i in range(len(p)):
        while p[i] != i:
            j = p[i]
            p[i], p[j] = p[j], p[i]
            s = -s
    return s


# -- batched univariate polynomial helpers (coefficients low to high, last axis) ------

def pmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Products of stacked polynomials.

    Parameters
    ----------
    a, b : numpy.ndarray
        Coefficients ascending along the last axis; the other axes broadcast.

    Returns
    -------
    numpy.ndarray
        The coefficients of a b, of length ``a.shape[-1] + b.shape[-1] - 1``.
    """
    n = a.shape[-1] + b.shape[-1] - 1
    out = np.zeros(np.broadcast_shapes(a.shape[:-1], b.shape[:-1]) + (n,))
    for i in range(a.shape[-1]):
        out[..., i:i + b.shape[-1]] += a[..., i:i + 1] * b
    return out


def peval(c: np.ndarray, x) -> np.ndarray:
    """Stacked polynomials evaluated by Horner's rule.

    Parameters
    ----------
    c : numpy.ndarray
        Coefficients c[..., k] of x^k, ascending along the last axis.
    x : float, complex or array_like
        Where to evaluate; broadcasts with ``c[..., 0]``.

    Returns
    -------
    numpy.ndarray
        sum_k c[..., k] x^k, real or complex as ``c`` and ``x`` are.
    """
    x = np.asarray(x)
    out = np.zeros(np.broadcast_shapes(c.shape[:-1], x.shape), dtype=np.result_type(c, x))
    for k in range(c.shape[-1] - 1, -1, -1):
        out = out * x + c[..., k]
    return out


def pder(c: np.ndarray) -> np.ndarray:
    """Derivatives of stacked polynomials.

    Parameters
    ----------
    c : numpy.ndarray
        Coefficients ascending along the last axis.

    Returns
    -------
    numpy.ndarray
        The coefficients of dc/dx, one fewer along the last axis.
    """
    return c[..., 1:] * np.arange(1, c.shape[-1])


def hurwitz_h(c: np.ndarray) -> np.ndarray:
    """The Hopf polynomial H(u) = c1 c2 c3 - c1^2 - c0 c3^2 of a quartic loop.

    Parameters
    ----------
    c : numpy.ndarray, shape (..., 4 or 5, deg)
        Stacked closed-loop coefficients: c[..., i, j] is the coefficient of s^i u^j
        (u = U/U0).

    Returns
    -------
    numpy.ndarray
        H's coefficients in u, ascending along the last axis.
    """
    c0, c1, c2, c3 = (c[..., i, :] for i in range(4))
    return pmul(pmul(c1, c2), c3) - np.pad(pmul(c1, c1), [(0, 0)] * (c.ndim - 2) + [(0, c.shape[-1] - 1)]) \
        - pmul(c0, pmul(c3, c3))


def delta3_quartic(c0, c1, c2, c3):
    """Delta_3 = c1 c2 c3 - c1^2 - c0 c3^2 of the monic quartic s^4 + c3 s^3 + ... + c0.

    The Hopf condition of a four-state loop, on floats, arrays or complex values.

    Parameters
    ----------
    c0, c1, c2, c3 : float, complex or numpy.ndarray
        The quartic's coefficients (their units are powers of 1/s).

    Returns
    -------
    float, complex or numpy.ndarray
        Delta_3, in the broadcast shape of the inputs.
    """
    return c1 * c2 * c3 - c1 * c1 - c0 * c3 * c3


# -- Hurwitz determinants for n states (4, or 5 with integral action) ------------------

@lru_cache(maxsize=16)
def hurwitz_monomials(n: int, k: int, monic: bool = True) -> tuple:
    """The Hurwitz determinant Delta_k of a polynomial, expanded in its coefficients.

    For s^n + c_(n-1) s^(n-1) + ... + c_0, entry (i, j) of the Hurwitz matrix is
    a_(2j - i) (1-based), with a_m = c_(n-m) and a_0 = 1.  With ``monic`` False the
    leading coefficient c_n is a variable too (a_0 = c_n): the minors of the robustness
    proof's det(s E - N), whose leading coefficient is the mass matrix's determinant.

    Parameters
    ----------
    n : int
        Degree of the polynomial (4, or 5 with integral action).
    k : int
        Order of the determinant, 1 to n.
    monic : bool
        c_n = 1 (the exponents cover c_0..c_(n-1)); else c_n is a variable (c_0..c_n).

    Returns
    -------
    tuple of (int, tuple of int)
        (coefficient, exponents of c_0..c_(n-1), or c_0..c_n) for each monomial of Delta_k.
    """
    width = n if monic else n + 1

    def a(m):
        if m < 0 or m > n:
            return None  # zero
        e = [0] * width
        if m > 0 or not monic:
            e[n - m] = 1
        return tuple(e)

    terms: dict = {}
    for perm in permutations(range(k)):
        exps = [0] * width
        ok = True
        for i, j in enumerate(perm):
            mono = a(2 * (j + 1) - (i + 1))
            if mono is None:
                ok = False
                break
            exps = [x + y for x, y in zip(exps, mono, strict=True)]
        if ok:
            key = tuple(exps)
            terms[key] = terms.get(key, 0) + permutation_sign(perm)
    return tuple((c, e) for e, c in sorted(terms.items()) if c != 0)


def lienard_chipart(n: int) -> tuple[int, ...]:
    """The Hurwitz determinants that decide stability with positive coefficients (Lienard-Chipart).

    Parameters
    ----------
    n : int
        Degree of the polynomial.

    Returns
    -------
    tuple of int
        The orders k of Delta_(n-1), Delta_(n-3), ... down to Delta_2: with
        c_0..c_(n-1) > 0, the polynomial is Hurwitz if and only if these are positive.
    """
    return tuple(k for k in range(n - 1, 1, -2))


def hurwitz_values(cv: np.ndarray, k: int, err: np.ndarray | None = None):
    """Delta_k from coefficient values, with an optional bound on its rounding error.

    Parameters
    ----------
    cv : numpy.ndarray, shape (n, ...) or (n,)
        The values c_0..c_(n-1) of a monic degree-n polynomial.
    k : int
        Order of the determinant.
    err : numpy.ndarray, optional
        Bounds on the rounding errors of ``cv`` (same shape).

    Returns
    -------
    numpy.ndarray or (numpy.ndarray, numpy.ndarray)
        Delta_k; with ``err``, also a first-order bound on its error plus the rounding
        of its own evaluation.
    """
    n = cv.shape[0]
    val = np.zeros(cv.shape[1:])
    bound = np.zeros(cv.shape[1:])
    size = np.zeros(cv.shape[1:])
    av = np.abs(cv)
    for coef, exps in hurwitz_monomials(n, k):
        t = np.full(cv.shape[1:], float(coef))
        ta = np.full(cv.shape[1:], abs(float(coef)))
        for i, p in enumerate(exps):
            if p:
                t = t * cv[i] ** p
                ta = ta * av[i] ** p
        val = val + t
        size = size + ta
        if err is not None:
            for i, p in enumerate(exps):
                if p:
                    d = abs(float(coef)) * p * av[i] ** (p - 1)
                    for j, q in enumerate(exps):
                        if q and j != i:
                            d = d * av[j] ** q
                    bound = bound + d * err[i]
    if err is None:
        return val
    return val, bound + 4 * k * float(np.finfo(float).eps) * size


def hurwitz_poly(c: np.ndarray, k: int) -> np.ndarray:
    """Delta_k(u) as a polynomial in u.

    Parameters
    ----------
    c : numpy.ndarray, shape (..., n + 1, deg)
        Stacked coefficients: c[..., i, j] multiplies s^i u^j (monic in s).
    k : int
        Order of the determinant.

    Returns
    -------
    numpy.ndarray
        Delta_k's coefficients in u, ascending along the last axis.
    """
    n = c.shape[-2] - 1
    if n >= 7:
        return _hurwitz_poly_shared(c, k)
    out = None
    for coef, exps in hurwitz_monomials(n, k):
        t = np.full(c.shape[:-2] + (1,), float(coef))
        for i, p in enumerate(exps):
            for _ in range(p):
                t = pmul(t, c[..., i, :])
        out = t if out is None else _padded_sum(out, t)
    return out


def _hurwitz_poly_shared(c: np.ndarray, k: int) -> np.ndarray:
    """:func:`hurwitz_poly` for the loops of degree 7 and more (hundreds of monomials):
    each power c_i^p formed once and each product of powers built on the longest
    product already formed (the monomials share most of their factors)."""
    n = c.shape[-2] - 1
    powers: dict = {}

    def power(i: int, p: int) -> np.ndarray:
        if (i, p) not in powers:
            powers[(i, p)] = c[..., i, :] if p == 1 else pmul(power(i, p - 1), c[..., i, :])
        return powers[(i, p)]

    products: dict = {(): None}
    total = None
    for coef, exps in hurwitz_monomials(n, k):
        key = tuple((i, p) for i, p in enumerate(exps) if p)
        for m in range(1, len(key) + 1):
            if key[:m] not in products:
                prev = products[key[:m - 1]]
                f = power(*key[m - 1])
                products[key[:m]] = f if prev is None else pmul(prev, f)
        t = products[key] * float(coef) if key else np.full(c.shape[:-2] + (1,), float(coef))
        total = t if total is None else _padded_sum(total, t)
    return total


def _padded_sum(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a + b for stacks of polynomials of different lengths (coefficients ascending, last axis)."""
    m = max(a.shape[-1], b.shape[-1])
    pad = [(0, 0)] * (a.ndim - 1)
    return np.pad(a, pad + [(0, m - a.shape[-1])]) + np.pad(b, pad + [(0, m - b.shape[-1])])


def hopf_omega2(cv: np.ndarray) -> np.ndarray:
    """omega^2 of the imaginary pair at a Hopf point (Delta_(n-1) = 0).

    c1/c3 for four states; for five, the root of x^2 - c3 x + c1 (computed without
    cancellation) at which c4 x^2 - c2 x + c0 vanishes, since the eliminated form
    (c4 c1 - c0)/(c4 c3 - c2) is a ratio of two cancellations for a slow integral.

    Parameters
    ----------
    cv : numpy.ndarray, shape (n, ...)
        The coefficient values c_0..c_(n-1) at the Hopf points.

    Returns
    -------
    numpy.ndarray
        omega^2 (rad^2/s^2); not positive or not finite where there is no crossing pair.
    """
    n = cv.shape[0]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        if n == 4:
            return cv[1] / cv[3]
        if n == 5:
            # x = omega^2 is the common root of Im p(i w) / w = x^2 - c3 x + c1 and
            # Re p(i w) = c4 x^2 - c2 x + c0.  Eliminating x^2 gives (c4 c1 - c0) / (c4 c3 - c2),
            # a ratio of two cancellations: with a slow integral (c0, c1 ~ 1e-21 beside
            # c2 ~ 0.03) both are below rounding and it came out 0/0 or 1/0 (omega = inf).
            # So: the two roots of the first quadratic, each computed without cancellation,
            # and the one the second quadratic vanishes at (relative to its terms).
            return _omega2_common_root(cv, np.ones_like(cv[0]))
        if n == 6:
            # Im p(i w) / w = c5 x^2 - c3 x + c1, Re p(i w) = -x^3 + c4 x^2 - c2 x + c0
            return _omega2_common_root(cv, cv[5])
        if n >= 7:  # the loops with an observer (8 to 10 states)
            return _omega2_any(cv)
    raise ValueError("degree 4 or more")


def _omega2_any(cv: np.ndarray) -> np.ndarray:
    """x = omega^2 for any degree n: of the real roots of Im p(i w) / w = sum_k (-1)^k
    c_(2k+1) x^k, the one at which Re p(i w) = sum_k (-1)^k c_(2k) x^k is smallest relative
    to its terms; NaN where it has none.  A negative x is a pair of real roots +-sqrt(-x)
    (H = 0 without a crossing), returned as it is: the caller's omega^2 > 0 test tells."""
    n = cv.shape[0]
    c = np.concatenate([cv, np.ones((1,) + cv.shape[1:])])  # c_0 .. c_n (monic)
    flat = c.reshape((n + 1, -1))
    odd = np.stack([(-1.0) ** k * flat[2 * k + 1] for k in range((n - 1) // 2 + 1)])  # ascending in x
    even = np.stack([(-1.0) ** k * flat[2 * k] for k in range(n // 2 + 1)])
    out = np.full(flat.shape[1], np.nan)
    for p in range(flat.shape[1]):
        a = np.trim_zeros(odd[:, p], "b")
        if len(a) < 2 or not np.all(np.isfinite(a)):
            continue
        roots = np.roots(a[::-1])
        x = roots[np.abs(roots.imag) <= 1e-6 * np.abs(roots)].real
        if len(x) == 0:
            continue
        terms = even[:, p][:, None] * x[None, :] ** np.arange(len(even))[:, None]
        rel = np.abs(terms.sum(axis=0)) / np.maximum(np.abs(terms).sum(axis=0), 1e-300)
        best = int(np.argmin(rel))
        # polish on the odd polynomial (Newton), the root it is known to be
        xb = x[best]
        for _ in range(3):
            f, df = np.polyval(a[::-1], xb), np.polyval(np.polyder(a[::-1]), xb)
            if df == 0 or not np.isfinite(f / df):
                break
            xb = xb - f / df
        out[p] = xb
    return out.reshape(cv.shape[1:])


def _omega2_common_root(cv: np.ndarray, a: np.ndarray) -> np.ndarray:
    """x = omega^2, the common root of the quadratic Im p(i w) / w = a x^2 - c3 x + c1
    (a = 1 for a quintic, c5 for a sextic) and of Re p(i w): each root of the quadratic
    computed without cancellation, and the one Re p vanishes at (relative to its terms)."""
    n = cv.shape[0]
    c1, c3 = cv[1], cv[3]
    disc = c3 * c3 - 4.0 * a * c1
    q = 0.5 * (c3 + np.copysign(np.sqrt(np.where(disc >= 0, disc, np.nan)), c3))
    x = np.stack([q / a, c1 / q])
    re = [(-1.0) ** k * (cv[2 * k] if 2 * k < n else np.ones_like(cv[0])) for k in range(n // 2 + 1)]

    def rel(x):
        terms = [r * x**k for k, r in enumerate(re)]
        return np.abs(sum(terms)) / sum(np.abs(t) for t in terms)

    r = np.nan_to_num(rel(x), nan=np.inf)
    return np.where(r[1] < r[0], x[1], x[0])


def bernstein_coefficients(a: list) -> list:
    """The Bernstein coefficients on [0, 1] of the polynomial sum_j a_j t^j.

    p(t) = sum_i b_i C(n, i) t^i (1 - t)^(n - i) with b_i = sum_(j <= i) C(i, j) / C(n, j) a_j:
    a convex combination of the b_i at every t in [0, 1], so a matrix polynomial whose
    every Bernstein coefficient is negative definite is negative definite on all of
    [0, 1] (the sufficient test the scheduled synthesis imposes as LMIs).  The a_j may
    be numbers, arrays or linear expressions (cvxpy's): only sums and products by
    numbers are taken.

    Parameters
    ----------
    a : list
        Monomial coefficients a_0..a_n (None for a zero one).

    Returns
    -------
    list
        b_0..b_n.
    """
    from math import comb

    n = len(a) - 1
    out = []
    for i in range(n + 1):
        b = None
        for j in range(i + 1):
            if a[j] is None:
                continue
            t = a[j] * (comb(i, j) / comb(n, j))
            b = t if b is None else b + t
        out.append(b)
    return out
