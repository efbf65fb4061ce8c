"""The closed-loop characteristic polynomial as a polynomial in s *and* in u = U/U0.

With A(U) = A0 + U A1 and B(U) = U^2 b (see :mod:`workbench.linear`),

    p(s, u; K) = det(s I - A(u U0) + B(u U0) K) = sum_i c_i(u) s^i

has coefficients c_i(u) that are polynomials in u: deg c_3 <= 2, c_2 <= 3, c_1 <= 4,
c_0 <= 5 (since B K has rank one, p = det(sI - A) + K adj(sI - A) B).  It is linear
in K, so p(K) = p_0 + sum_j K_j (p(e_j) - p_0) is computed for a whole stack of gains
(a map's T_C levels) from five exact determinants.  Every crossing of the imaginary
axis is then a real root of a univariate polynomial in u:

- a real eigenvalue through 0 (pitchfork):  c_0(u) = 0;
- a complex pair through +-i omega (Hopf):  H(u) = c_1 c_2 c_3 - c_1^2 - c_0 c_3^2 = 0
  with omega^2 = c_1 / c_3 > 0  (the Hurwitz determinant Delta_3 of the quartic;
  H = 0 with c_1/c_3 < 0 is a pair of real roots +-a, not a crossing).
"""

from __future__ import annotations

from functools import lru_cache
from itertools import permutations

import numpy as np

from workbench.model.dynamics import ReducedModel
from workbench.model.plant import plant_parts

__all__ = ["charpoly_basis", "charpoly_magnitudes", "closed_loop_coefficients", "hurwitz_h", "pmul", "peval", "pder"]

_DEG_U = 6  # u-degree of the stored coefficient arrays (c_0 has degree <= 5)


def _sign(perm) -> int:
    s, p = 1, list(perm)
    for i in range(len(p)):
        while p[i] != i:
            j = p[i]
            p[i], p[j] = p[j], p[i]
            s = -s
    return s


def _deg_u(n: int) -> int:
    """u-degree of the stored coefficient arrays for n states (6 for 4, 8 for 5)."""
    return 2 * n - 2


def _readonly(*arrays):
    for a in arrays:
        a.setflags(write=False)
    return arrays


@lru_cache(maxsize=8)
def _perm_table(n: int):
    """All permutations of range(n) as an index array (P, n) and their signs (P,)."""
    perms = list(permutations(range(n)))
    return np.array(perms, dtype=np.intp), np.array([_sign(p) for p in perms], dtype=float)


def _det_bivariate_batch(E: np.ndarray, *, permanent: bool = False) -> np.ndarray:
    """Determinants (or permanents) of a stack of n x n matrices of polynomials in (s, u).

    ``E`` has shape (B, n, n, 2, 3): entry [b, i, j] is the array [i_s, j_u] of a
    polynomial of degree 1 in s and 2 in u (the entries of s I - A + B K).  All n!
    permutation products of all B matrices are formed at once (each factor multiplied
    in by its 6 coefficients), then summed with their signs; the same terms as the
    Leibniz expansion, so the rounding bounds of :func:`charpoly_magnitudes` hold.

    Returns
    -------
    ndarray (B, n + 1, 2 n - 1): coefficient [b, i, j] of s^i u^j.
    """
    n = E.shape[1]
    idx, signs = _perm_table(n)
    F = E[:, np.arange(n)[None, :], idx]  # (B, P, n, 2, 3): the factors of every term
    term = F[:, :, 0]
    for k in range(1, n):
        ts, tu = term.shape[-2:]
        out = np.zeros(term.shape[:-2] + (ts + 1, tu + 2))
        fk = F[:, :, k]
        for i in range(2):
            for j in range(3):
                out[..., i:i + ts, j:j + tu] += fk[..., i, j][..., None, None] * term
        term = out
    w = np.ones(len(signs)) if permanent else signs
    deg = _deg_u(n)
    return np.einsum("p,bpij->bij", w, term)[:, :, :deg + 1]


def _entries_array(model: ReducedModel, Ks: np.ndarray) -> np.ndarray:
    """Entries of s I - A(u U0) + B(u U0) K for a stack of gains Ks (B, n): shape (B, n, n, 2, 3)."""
    Ks = np.atleast_2d(np.asarray(Ks, dtype=float))
    n = Ks.shape[1]
    A0, A1, b = plant_parts(model, n)
    U0 = model.U0
    E = np.zeros((Ks.shape[0], n, n, 2, 3))
    E[:, :, :, 1, 0] = np.eye(n)
    E[:, :, :, 0, 0] = -A0
    E[:, :, :, 0, 1] = -A1 * U0
    E[:, :, :, 0, 2] = b[None, :, None] * Ks[:, None, :] * U0**2
    return E


@lru_cache(maxsize=64)
def _basis(model: ReducedModel, n: int = 4):
    D = _det_bivariate_batch(_entries_array(model, np.vstack([np.zeros(n), np.eye(n)])))
    P0, PK = D[0].copy(), D[1:] - D[0]
    return _readonly(P0, PK)


@lru_cache(maxsize=64)
def _permanents(model: ReducedModel, n: int = 4):
    D = _det_bivariate_batch(np.abs(_entries_array(model, np.vstack([np.zeros(n), np.eye(n)]))), permanent=True)
    return _readonly(D[0].copy(), D[1:].copy())


def charpoly_basis(model: ReducedModel, n: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """p_0 and the four gain directions p_j - p_0 of p(s, u; K) (cached per model,
    read-only: a tuner move or a map recomputes them only when the model changes).

    Returns
    -------
    P0 : ndarray, shape (5, 7)
        P0[i, j] is the coefficient of s^i u^j of det(s I - A(u U0)).
    PK : ndarray, shape (4, 5, 7)
        PK[k] is the change in those coefficients per unit gain K_k.
    n : int
        States: 4, or 5 with integral action on depth (then shapes (6, 9) and (5, 6, 9)).
    """
    return _basis(model, n)


def charpoly_magnitudes(model: ReducedModel, K) -> np.ndarray:
    """A bound on the rounding error of each coefficient of p(s, u; K), over eps.

    Shape (5, 7) (or (n, 5, 7) for stacked gains), like the coefficients: M[i, j] is
    the sum of |terms| (products of plant entries and gains, a permanent of absolute
    values) that :func:`closed_loop_coefficients` adds up to the coefficient of s^i u^j,
    counting the gain directions p(e_k) - p_0 it is assembled from.  A coefficient
    evaluated at u >= 0 is then known to about eps * sum_j M[i, j] u^j, which is what
    :mod:`.stability` uses to say when a sign cannot be trusted.
    """
    Ka = np.abs(np.asarray(K, dtype=float))
    perm0, permK = _permanents(model, Ka.shape[-1])
    return perm0 + np.tensordot(Ka, permK + perm0, axes=(-1, 0))


def closed_loop_coefficients(model: ReducedModel, K) -> np.ndarray:
    """c[..., i, j]: coefficient of s^i u^j of the closed-loop polynomial for gains K.

    ``K`` has shape (4,) or (n, 4); the result (5, 7) or (n, 5, 7).
    """
    K = np.asarray(K, dtype=float)
    P0, PK = charpoly_basis(model, K.shape[-1])
    return P0 + np.tensordot(K, PK, axes=(-1, 0))


# -- batched univariate polynomial helpers (coefficients low to high, last axis) ------

def pmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Products of stacked polynomials (coefficients ascending along the last axis)."""
    n = a.shape[-1] + b.shape[-1] - 1
    out = np.zeros(np.broadcast_shapes(a.shape[:-1], b.shape[:-1]) + (n,))
    for i in range(a.shape[-1]):
        out[..., i:i + b.shape[-1]] += a[..., i:i + 1] * b
    return out


def peval(c: np.ndarray, x) -> np.ndarray:
    """Evaluate stacked polynomials c[..., k] x^k by Horner (x broadcasts with c[..., 0])."""
    x = np.asarray(x)
    out = np.zeros(np.broadcast_shapes(c.shape[:-1], x.shape), dtype=np.result_type(c, x))
    for k in range(c.shape[-1] - 1, -1, -1):
        out = out * x + c[..., k]
    return out


def pder(c: np.ndarray) -> np.ndarray:
    """Derivative of stacked polynomials."""
    return c[..., 1:] * np.arange(1, c.shape[-1])


def hurwitz_h(c: np.ndarray) -> np.ndarray:
    """H(u) = c1 c2 c3 - c1^2 - c0 c3^2 for stacked closed-loop coefficients c[..., i, j]."""
    c0, c1, c2, c3 = (c[..., i, :] for i in range(4))
    return pmul(pmul(c1, c2), c3) - np.pad(pmul(c1, c1), [(0, 0)] * (c.ndim - 2) + [(0, 6)]) \
        - pmul(c0, pmul(c3, c3))


# -- Hurwitz determinants for n states (4, or 5 with integral action) ------------------

@lru_cache(maxsize=8)
def hurwitz_monomials(n: int, k: int) -> tuple:
    """The Hurwitz determinant Delta_k of the monic degree-n polynomial
    s^n + c_(n-1) s^(n-1) + ... + c_0, expanded in the c_i: a tuple of (coefficient,
    exponents of c_0..c_(n-1)).  Entry (i, j) of the Hurwitz matrix is a_(2j - i)
    (1-based), a_m = c_(n-m), a_0 = 1."""
    def a(m):
        if m < 0 or m > n:
            return None  # zero
        e = [0] * n
        if m > 0:
            e[n - m] = 1
        return tuple(e)

    terms: dict = {}
    for perm in permutations(range(k)):
        exps = [0] * n
        ok = True
        for i, j in enumerate(perm):
            mono = a(2 * (j + 1) - (i + 1))
            if mono is None:
                ok = False
                break
            exps = [x + y for x, y in zip(exps, mono)]
        if ok:
            key = tuple(exps)
            terms[key] = terms.get(key, 0) + _sign(perm)
    return tuple((c, e) for e, c in sorted(terms.items()) if c != 0)


def lienard_chipart(n: int) -> tuple[int, ...]:
    """The Hurwitz determinants that, with c_0..c_(n-1) > 0, decide stability
    (Lienard-Chipart): Delta_(n-1), Delta_(n-3), ... down to Delta_2."""
    return tuple(k for k in range(n - 1, 1, -2))


def hurwitz_values(cv: np.ndarray, k: int, err: np.ndarray | None = None):
    """Delta_k from the values c_i (array (n, m) or (n,)) and, with ``err`` (the
    c_i's rounding bounds, same shape), a first-order bound on its error plus the
    rounding of its own evaluation."""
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
    """Delta_k(u) as a polynomial in u, for stacked coefficients c[..., i, j] (i the power
    of s, monic, j the power of u)."""
    n = c.shape[-2] - 1
    out = None
    for coef, exps in hurwitz_monomials(n, k):
        t = np.full(c.shape[:-2] + (1,), float(coef))
        for i, p in enumerate(exps):
            for _ in range(p):
                t = pmul(t, c[..., i, :])
        if out is None:
            out = t
        else:
            m = max(out.shape[-1], t.shape[-1])
            pad = [(0, 0)] * (out.ndim - 1)
            out = np.pad(out, pad + [(0, m - out.shape[-1])]) + np.pad(t, pad + [(0, m - t.shape[-1])])
    return out


def hopf_omega2(cv: np.ndarray) -> np.ndarray:
    """omega^2 of the imaginary pair at a Hopf point (Delta_(n-1) = 0), from c values
    (n, ...): c1/c3 for n = 4, (c4 c1 - c0)/(c4 c3 - c2) for n = 5."""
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
            c0, c1, c2, c3, c4 = cv[0], cv[1], cv[2], cv[3], cv[4]
            disc = c3 * c3 - 4.0 * c1
            q = 0.5 * (c3 + np.copysign(np.sqrt(np.where(disc >= 0, disc, np.nan)), c3))
            x = np.stack([q, c1 / q])

            def rel(x):
                return np.abs(c4 * x * x - c2 * x + c0) / (np.abs(c4) * x * x + np.abs(c2 * x) + np.abs(c0))

            r = np.nan_to_num(rel(x), nan=np.inf)
            return np.where(r[1] < r[0], x[1], x[0])
    raise ValueError("4 or 5 states")
