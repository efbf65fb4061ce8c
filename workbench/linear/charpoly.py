"""The closed-loop characteristic polynomial as a polynomial in s *and* in u = U/U0.

With A(U) = A0 + U A1 and B(U) = U^2 b (see :mod:`workbench.model.plant`),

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

A plane servo with lag T_a (delta' = (delta_c - delta) / T_a, the model's ``T_a > 0``)
adds the plane angle as a state.  Expanding det [[s I - A, -B], [K / T_a, s + 1 / T_a]]
along its last row gives the servo loop's monic polynomial

    p_servo(s, u; K) = s det(s I - A) + p(s, u; K) / T_a,

one degree higher in s, the same degree in u, and still linear in K: :func:`charpoly_basis`
returns that basis for such a model, so every analysis built on it (crossings, maps,
verified intervals, margins) takes the servo without knowing of it.
"""

from __future__ import annotations

from functools import lru_cache
from itertools import permutations

import numpy as np

from workbench.model.dynamics import ReducedModel
from workbench.model.plant import plant_parts
from workbench.numerics.polynomials import (  # noqa: F401  (re-exported: their old home)
    hopf_omega2,
    hurwitz_h,
    hurwitz_monomials,
    hurwitz_poly,
    hurwitz_values,
    lienard_chipart,
    pder,
    peval,
    pmul,
)
from workbench.numerics.polynomials import permutation_sign as _sign

__all__ = ["charpoly_basis", "charpoly_magnitudes", "closed_loop_coefficients", "loop_coefficients", "loop_fraction",
           "hurwitz_h", "pmul", "peval", "pder"]

_DEG_U = 6  # u-degree of the stored coefficient arrays (c_0 has degree <= 5)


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


def _with_servo(P0: np.ndarray, PK: np.ndarray, T_a: float) -> tuple[np.ndarray, np.ndarray]:
    """The basis of s P0 + (P0 + sum_k K_k PK_k) / T_a (the servo loop; module docstring),
    one s-degree higher.  On term magnitudes it gives a bound of the servo loop's."""
    P0s = np.zeros((P0.shape[0] + 1, P0.shape[1]))
    P0s[1:] += P0
    P0s[:-1] += P0 / T_a
    PKs = np.zeros((PK.shape[0], PK.shape[1] + 1, PK.shape[2]))
    PKs[:, :-1] = PK / T_a
    return P0s, PKs


@lru_cache(maxsize=64)
def _plant_basis(model: ReducedModel, n: int = 4):
    """P0 = det(sI - A) and PK_k = e_k adj(sI - A) B of the plant alone (no servo)."""
    D = _det_bivariate_batch(_entries_array(model, np.vstack([np.zeros(n), np.eye(n)])))
    return _readonly(D[0].copy(), D[1:] - D[0])


@lru_cache(maxsize=64)
def _plant_permanents(model: ReducedModel, n: int = 4):
    D = _det_bivariate_batch(np.abs(_entries_array(model, np.vstack([np.zeros(n), np.eye(n)]))), permanent=True)
    return _readonly(D[0].copy(), D[1:].copy())


@lru_cache(maxsize=64)
def _basis(model: ReducedModel, n: int = 4):
    P0, PK = _plant_basis(model, n)
    if model.T_a > 0:
        P0, PK = _with_servo(P0, PK, model.T_a)
    return _readonly(P0.copy(), PK.copy())


@lru_cache(maxsize=64)
def _permanents(model: ReducedModel, n: int = 4):
    P0, PK = _plant_permanents(model, n)
    if model.T_a > 0:
        P0, PK = _with_servo(P0, PK, model.T_a)
    return _readonly(P0.copy(), PK.copy())


def charpoly_basis(model: ReducedModel, n: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """p_0 and the gain directions p_j - p_0 of p(s, u; K), cached per model and read-only.

    A loop with an observer is not linear in K (use :func:`loop_coefficients`): it is
    refused here.

    A tuner move or a map recomputes them only when the model changes.

    Parameters
    ----------
    model : ReducedModel
        The plant.
    n : int
        Gains: 4, or 5 with integral action on depth.

    Returns
    -------
    P0 : ndarray, shape (5, 7)
        P0[i, j] is the coefficient of s^i u^j of det(s I - A(u U0)) (shape (6, 9) for n = 5).
        With a servo (``model.T_a > 0``) the servo loop's basis (module docstring): one
        more row in s, shape (6, 7) or (7, 9).
    PK : ndarray, shape (4, 5, 7)
        PK[k] is the change in those coefficients per unit gain K_k (shape (5, 6, 9) for n = 5;
        one more row in s with a servo).

    Raises
    ------
    InputError
        The model has an observer.
    """
    if model.observer is not None:
        from workbench.errors import InputError

        raise InputError("is not linear in the gains with an observer: this analysis does not take [observer] "
                         "(remove the table to analyse the loop with all states fed back)", key="observer")
    return _basis(model, n)


def charpoly_magnitudes(model: ReducedModel, K) -> np.ndarray:
    """A bound on the rounding error of each coefficient of p(s, u; K), over eps.

    M[i, j] is the sum of |terms| (products of plant entries and gains, a permanent of
    absolute values) that :func:`closed_loop_coefficients` adds up to the coefficient of
    s^i u^j, counting the gain directions p(e_k) - p_0 it is assembled from.  A coefficient
    evaluated at u >= 0 is then known to about eps * sum_j M[i, j] u^j, which is what
    :mod:`.stability` uses to say when a sign cannot be trusted.

    Parameters
    ----------
    model : ReducedModel
        The plant.
    K : array_like, shape (n,) or (m, n)
        Gains (SI).

    Returns
    -------
    numpy.ndarray
        Shape (n + 1, deg) or (m, n + 1, deg), like the coefficients.
    """
    Ka = np.abs(np.asarray(K, dtype=float))
    perm0, permK = _permanents(model, Ka.shape[-1])
    return perm0 + np.tensordot(Ka, permK + perm0, axes=(-1, 0))


def affine_gain_coefficients(model: ReducedModel, K0, K1) -> tuple[np.ndarray, np.ndarray]:
    """The closed-loop polynomial and its rounding bounds for gains affine in u,
    K(u) = K0 + u K1 (one piece of a schedule): still polynomial in u, one degree higher.

    Parameters
    ----------
    model : ReducedModel
        The plant.
    K0, K1 : array_like, shape (..., n)
        Gains (SI) and their slope per unit U/U0 (one row per level of a map, or one).

    Returns
    -------
    c : numpy.ndarray, shape (..., n + 1, deg + 1)
        c[..., i, j]: the coefficient of s^i u^j.
    mag : numpy.ndarray, like c
        Term magnitudes (rounding bounds over eps), as :func:`charpoly_magnitudes`.
    """
    K0, K1 = np.broadcast_arrays(np.asarray(K0, dtype=float), np.asarray(K1, dtype=float))
    n = K0.shape[-1]
    P0, PK = charpoly_basis(model, n)
    perm0, permK = _permanents(model, n)
    c = np.zeros(K0.shape[:-1] + (P0.shape[0], P0.shape[1] + 1))
    mag = np.zeros_like(c)
    c[..., :-1] = P0 + np.tensordot(K0, PK, axes=(-1, 0))
    c[..., 1:] += np.tensordot(K1, PK, axes=(-1, 0))
    mag[..., :-1] = perm0 + np.tensordot(np.abs(K0), permK + perm0, axes=(-1, 0))
    mag[..., 1:] += np.tensordot(np.abs(K1), permK + perm0, axes=(-1, 0))
    return c, mag


def closed_loop_coefficients(model: ReducedModel, K) -> np.ndarray:
    """c[..., i, j]: the coefficient of s^i u^j of the closed-loop polynomial for gains K.

    Parameters
    ----------
    model : ReducedModel
        The plant.
    K : array_like, shape (n,) or (m, n)
        Gains (SI, delta = -K x).

    Returns
    -------
    numpy.ndarray
        Shape (5, 7) or (m, 5, 7) for four states ((6, 9), (m, 6, 9) for five); u = U/U0.
    """
    K = np.asarray(K, dtype=float)
    P0, PK = charpoly_basis(model, K.shape[-1])
    return P0 + np.tensordot(K, PK, axes=(-1, 0))


# -- the loop with an observer --------------------------------------------------------
def _conv_s(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Products a(s) b(s, u) of stacks: a (..., ka) in s only, b (..., kb, ku)."""
    ka, kb = a.shape[-1], b.shape[-2]
    lead = np.broadcast_shapes(a.shape[:-1], b.shape[:-2])
    out = np.zeros(lead + (ka + kb - 1, b.shape[-1]))
    for i in range(ka):
        out[..., i:i + kb, :] += a[..., i, None, None] * b
    return out


def _const_charpolys(M: np.ndarray, *, permanent: bool = False) -> np.ndarray:
    """det(s I - M) (or the permanent of its absolute entries) of a stack (B, k, k) of
    constant matrices, by the same expansion as the plant's: (B, k + 1) coefficients of s^i."""
    B, k = M.shape[0], M.shape[-1]
    E = np.zeros((B, k, k, 2, 3))
    E[:, :, :, 1, 0] = np.eye(k)
    E[:, :, :, 0, 0] = -M
    if permanent:
        E = np.abs(E)
    return _det_bivariate_batch(E, permanent=permanent)[:, :, 0]


def _observer_parts(model: ReducedModel, K: np.ndarray, *, magnitudes: bool):
    """(d_K, n_K, d_P, n_P): the autopilot's polynomials in s, (..., 5) and (..., r, 5), and
    the plant's in (s, u), (ks, ku) and (r, ks, ku), whose products give the loop
    (:func:`loop_fraction`); with ``magnitudes`` their term magnitudes instead."""
    from workbench.model.observer import controller_blocks
    from workbench.model.plant import observer_inputs

    ng = K.shape[-1]
    servo = model.T_a > 0
    A_K, B_K, C_K, D_K = controller_blocks(model.observer, K, servo=servo)
    lead, r = K.shape[:-1], B_K.shape[-1]
    flat = A_K.reshape((-1, 4, 4))
    cols = B_K.reshape((-1, 4, r))
    rows = C_K.reshape((-1, 4))
    Ms = np.concatenate([flat[:, None], flat[:, None] - cols.transpose(0, 2, 1)[..., None] * rows[:, None, None, :]],
                        axis=1)  # (B, 1 + r, 4, 4): A_K and A_K - B_K e_j C_K
    dets = _const_charpolys(Ms.reshape((-1, 4, 4)), permanent=magnitudes).reshape(Ms.shape[:2] + (5,))
    Dk = D_K.reshape((-1, r))
    if magnitudes:
        d_K = dets[:, 0]
        n_K = dets[:, 1:] + dets[:, :1] + np.abs(Dk)[..., None] * dets[:, :1]
        P0, PK = _plant_permanents(model, ng)
        PK = PK + P0
    else:
        d_K = dets[:, 0]
        n_K = dets[:, 1:] - dets[:, :1] + Dk[..., None] * dets[:, :1]
        P0, PK = _plant_basis(model, ng)
    idx = observer_inputs(model, ng)
    n_P = np.stack([PK[i] if i < ng else P0 for i in idx])  # delta (index ng): delta / delta_c's numerator
    d_P = P0
    if servo:  # the plant behind the servo: d_P = (s + 1/T_a) P0, n_P = (.) / T_a
        d_P = np.zeros((P0.shape[0] + 1, P0.shape[1]))
        d_P[1:] += P0
        d_P[:-1] += P0 / model.T_a
        n_P = np.concatenate([n_P, np.zeros((len(idx), 1, P0.shape[1]))], axis=1) / model.T_a
    return d_K.reshape(lead + (5,)), n_K.reshape(lead + (r, 5)), d_P, n_P


def loop_fraction(model: ReducedModel, K) -> tuple[np.ndarray, np.ndarray]:
    """D(s, u) and N(s, u) of the loop broken at the plane command, L = N / D, whose sum
    is the closed-loop polynomial p = D + N.

    Without an observer D is det(s I - A(u U0)) (times the servo's s + 1/T_a) and N =
    K adj(s I - A) B; with one (:mod:`workbench.model.observer`) D = d_K(s) d_P(s, u) and
    N = sum_j n_K,j(s) n_P,j(s, u), where the autopilot's transfer from its inputs (the
    measured states, [z_I], [delta]) to -delta_c is n_K / d_K and the plant's from
    delta_c to them is n_P / d_P.  That is det(s I - A_cl) = d_K d_P (1 + C G), exact for
    a loop with one plane command; so the loop's polynomial is polynomial in u, of the
    plant's u-degree, though no longer linear in K.

    Parameters
    ----------
    model : ReducedModel
        The plant (and its servo and observer).
    K : array_like, shape (n,) or (m, n)
        Gains (SI), 4, or 5 with integral action.

    Returns
    -------
    D, N : numpy.ndarray, shape (..., deg_s + 1, deg_u + 1)
        Coefficients of s^i u^j; D is monic in s and N one degree lower.
    """
    K = np.asarray(K, dtype=float)
    if model.observer is None:
        P0, PK = _basis(model, K.shape[-1])
        return np.broadcast_to(P0, K.shape[:-1] + P0.shape).copy(), np.tensordot(K, PK, axes=(-1, 0))
    d_K, n_K, d_P, n_P = _observer_parts(model, K, magnitudes=False)
    D = _conv_s(d_K, d_P)
    N = _conv_s(n_K, n_P).sum(axis=-3)
    return D, N


def loop_coefficients(model: ReducedModel, K) -> tuple[np.ndarray, np.ndarray]:
    """The closed-loop polynomial and its rounding bounds, for any loop: with or without
    a servo and an observer (fixed gains).

    Parameters
    ----------
    model : ReducedModel
        The plant.
    K : array_like, shape (n,) or (m, n)
        Gains (SI).

    Returns
    -------
    c : numpy.ndarray, shape (..., deg_s + 1, deg_u + 1)
        c[..., i, j]: the coefficient of s^i u^j of det(s I - A_cl(u U0)).
    mag : numpy.ndarray, like c
        Term magnitudes (rounding bounds over eps), as :func:`charpoly_magnitudes`.
    """
    K = np.asarray(K, dtype=float)
    if model.observer is None:
        return closed_loop_coefficients(model, K), charpoly_magnitudes(model, K)
    D, N = loop_fraction(model, K)
    d_K, n_K, d_P, n_P = _observer_parts(model, K, magnitudes=True)
    return D + N, _conv_s(d_K, d_P) + _conv_s(n_K, n_P).sum(axis=-3)
