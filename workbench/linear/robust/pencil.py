"""The loop of the robustness proof in descriptor form, E x' = N(U) x, its entries
affine in the coefficients' multipliers and polynomial in U; the characteristic
polynomial det(s E - N) and its stability conditions, on intervals or on numbers."""

from __future__ import annotations

from dataclasses import dataclass
from itertools import permutations

import numpy as np

from workbench.model.design import Design
from workbench.model.dynamics import reduced_model
from workbench.model.plant import feedback_indices
from workbench.numerics.intervals import Dual, Interval
from workbench.numerics.polynomials import hurwitz_monomials, permutation_sign

__all__ = ["Pencil", "pencil", "charpoly", "conditions", "matrices", "max_real_eigenvalue"]


@dataclass(frozen=True)
class Pencil:
    """The entries of E and N(U) as polynomials in u = U/U0 and the multipliers.

    Each entry is a tuple of terms (power of u, index of the multiplier or -1 for none,
    coefficient in SI): entry = sum coefficient u^power mu_index.

    Attributes
    ----------
    n : int
        States (4, or 5 with integral action; one more, the plane angle, with a servo;
        four more, the estimates, with an observer).
    names : tuple of str
        The multipliers' band names, in the order of the variables after u.
    E, N : dict
        (row, column) -> terms; absent entries are zero.
    """

    n: int
    names: tuple
    E: dict
    N: dict


def pencil(design: Design, names, K, *, K1=None, decay: float = 0.0, decay_per_u: bool = False) -> Pencil:
    """The closed loop E x' = N(U) x of ``design`` with fixed gains ``K``, its entries
    affine in the multipliers of the coefficients ``names``.

    With a ``decay`` sigma the pencil is shifted, N + sigma E: its eigenvalues are the
    loop's plus sigma, so "stable" means every pole of the loop has a real part below
    -sigma (the Hurwitz test on p(s - sigma)).

    Parameters
    ----------
    design : Design
        The nominal design (level flight: x_GB = 0).
    names : sequence of str
        Band names (``vehicles.BAND_ATTRIBUTES``) whose multipliers are variables; every
        other coefficient keeps its nominal value.
    K : array_like
        Gains (SI, delta = -K x): 4, or 5 with integral action.
    K1 : array_like, optional
        Their slope per unit U/U0 (one piece of a gain schedule: K + u K1); default 0.
    decay : float
        sigma (1/s): the decay every pole must have (0: stability).
    decay_per_u : bool
        sigma grows with the speed: sigma U/U0 (every mode settles within the same
        distance travelled).

    Returns
    -------
    Pencil
    """
    v = design.vehicle
    names = tuple(names)
    idx = {k: i for i, k in enumerate(names)}
    h, L, U0 = v.half_rho, v.L, design.U0
    x_G, z_GB, s, alpha = v.x_B + design.x_GB, design.z_GB, design.plane_scale, design.alpha
    K = np.asarray(K, dtype=float)
    K1 = np.zeros_like(K) if K1 is None else np.asarray(K1, dtype=float)
    n = len(K)

    def c(name, value):  # a nominal coefficient, scaled by its multiplier if it is a variable
        return [(0, idx.get(name, -1), float(value))]

    def times(terms, f, power=0):
        return [(p + power, i, f * x) for p, i, x in terms]

    m = c("m_prime", v.m_prime * h * L**3)
    I_y = c("Iy_prime", v.Iy_prime * h * L**5)
    Z_wdot, Z_qdot = c("Z_wdot", v.Z_wdot * h * L**3), c("Z_qdot", v.Z_qdot * h * L**4)
    M_wdot, M_qdot = c("M_wdot", v.M_wdot * h * L**4), c("M_qdot", v.M_qdot * h * L**5)
    Z_w, Z_q = c("Z_w", v.Z_w * h * L**2), c("Z_q", v.Z_q * h * L**3)
    M_w, M_q = c("M_w", v.M_w * h * L**3), c("M_q", v.M_q * h * L**4)
    Z_d = c("Z_delta", s * v.Z_ds * h * L**2) + [(0, -1, s * alpha * v.Z_db * h * L**2)]
    M_d = c("M_delta", s * v.M_ds * h * L**3) + [(0, -1, s * alpha * v.M_db * h * L**3)]

    E = {(0, 0): [(0, -1, 1.0)], (3, 3): [(0, -1, 1.0)],
         (1, 1): m + times(Z_wdot, -1.0), (1, 2): times(m, -x_G) + times(Z_qdot, -1.0),
         (2, 1): times(m, -x_G) + times(M_wdot, -1.0), (2, 2): I_y + times(M_qdot, -1.0)}
    N = {(0, 2): [(0, -1, 1.0)], (3, 0): [(1, -1, -U0)], (3, 1): [(0, -1, 1.0)],
         (1, 1): times(Z_w, U0, 1), (1, 2): times(m, U0, 1) + times(Z_q, U0, 1),
         (2, 1): times(M_w, U0, 1), (2, 2): times(M_q, U0, 1) + times(m, -x_G * U0, 1),
         (2, 0): times(m, -v.g * z_GB)}
    if n == 5:
        E[(4, 4)] = [(0, -1, 1.0)]
        N[(4, 3)] = [(0, -1, 1.0)]
    T_a = design.T_a
    n_p = n + (1 if T_a > 0 else 0)
    model = reduced_model(design)
    obs = model.observer  # designed on the nominal plant at U0: constant rows
    if obs is not None and np.any(K1 != 0.0):
        raise ValueError("an observer loop takes fixed gains")
    fb = feedback_indices(model, n)  # the states the gains act on: x, or the estimates and z_I
    if T_a > 0:  # the servo: the planes stand at the state delta, T_a delta' = -delta - K x
        d = n
        N[(1, d)] = times(Z_d, U0**2, 2)
        N[(2, d)] = times(M_d, U0**2, 2)
        E[(d, d)] = [(0, -1, float(T_a))]
        N[(d, d)] = [(0, -1, -1.0)]
        for j in range(n):
            N[(d, fb[j])] = [(p, -1, -float(k)) for p, k in ((0, K[j]), (1, K1[j])) if k != 0.0]
    else:
        for j in range(n):  # the planes: - (Z_delta, M_delta) U^2 (K_j + u K1_j) in column j
            for power, k in ((2, K[j]), (3, K1[j])):
                if k != 0.0:
                    N[(1, fb[j])] = N.get((1, fb[j]), []) + times(Z_d, -k * U0**2, power)
                    N[(2, fb[j])] = N.get((2, fb[j]), []) + times(M_d, -k * U0**2, power)
    if obs is not None:  # x_hat' = (A0 - L C) x_hat + B0 delta + L y
        for i in range(4):
            r = n_p + i
            E[(r, r)] = [(0, -1, 1.0)]
            for j in range(4):
                if obs.F[i][j] != 0.0:
                    N[(r, n_p + j)] = [(0, -1, obs.F[i][j])]
            for j, k in enumerate(obs.measured):
                N[(r, k)] = N.get((r, k), []) + [(0, -1, obs.L[i][j])]
            if obs.B0[i] != 0.0:
                if T_a > 0:
                    N[(r, n)] = N.get((r, n), []) + [(0, -1, obs.B0[i])]
                else:
                    for j in range(n):
                        N[(r, fb[j])] = N.get((r, fb[j]), []) + [(0, -1, -obs.B0[i] * float(K[j]))]
    if decay:
        for key, terms in E.items():
            N[key] = N.get(key, []) + times(terms, float(decay), 1 if decay_per_u else 0)
    return Pencil(n=n_p + (4 if obs is not None else 0), names=names, E=E, N=N)


def _entry(terms, upow: list, mu: list):
    """An entry's value: sum coefficient u^p mu_i, with duals (or intervals) u^p, mu_i."""
    out = None
    for p, i, x in terms:
        t = upow[p] * x if i < 0 else (upow[p] * mu[i]) * x
        out = t if out is None else out + t
    return out


def _value(x) -> Interval:
    return x.value if isinstance(x, Dual) else x


def _polymul(a: list, b: list) -> list:
    out = [None] * (len(a) + len(b) - 1)
    for i, x in enumerate(a):
        if x is None:
            continue
        for j, y in enumerate(b):
            if y is None:
                continue
            t = x * y
            out[i + j] = t if out[i + j] is None else out[i + j] + t
    return out


def charpoly(pc: Pencil, u, mu) -> list:
    """The coefficients a_0..a_n of det(s E - N(u)), s^0 first.

    Parameters
    ----------
    pc : Pencil
        The loop.
    u : Dual or Interval
        U/U0 over the cells.
    mu : list of Dual or Interval
        The multipliers over the cells.

    Returns
    -------
    list of Dual or Interval
        n + 1 coefficients (a_n = D_v, the mass matrix's determinant).
    """
    n = pc.n
    top = max([p for t in pc.N.values() for p, _, _ in t] + [p for t in pc.E.values() for p, _, _ in t])
    one = Dual(Interval.of(np.ones(_value(u).shape)))  # a constant of the cells' shape
    upow = [one, u]
    for _ in range(2, top + 1):
        upow.append(upow[-1] * u)
    entry = {}
    for key in set(pc.E) | set(pc.N):
        e = _entry(pc.E[key], upow, mu) if key in pc.E else None
        nn = _entry(pc.N[key], upow, mu) if key in pc.N else None
        entry[key] = [None if nn is None else -nn, e]  # s E - N: [s^0, s^1]
    coeffs = [None] * (n + 1)
    for perm in permutations(range(n)):
        if not all((i, j) in entry for i, j in enumerate(perm)):
            continue
        prod = [upow[0]]
        for i, j in enumerate(perm):
            prod = _polymul(prod, entry[(i, j)])
        sign = permutation_sign(perm)
        for k, x in enumerate(prod):
            if x is None:
                continue
            t = x if sign > 0 else -x
            coeffs[k] = t if coeffs[k] is None else coeffs[k] + t
    return coeffs


def _hurwitz_minor(a: list, k: int):
    """Delta_k of a_n s^n + ... + a_0, the leading coefficient a variable
    (:func:`~workbench.numerics.polynomials.hurwitz_monomials` with ``monic=False``)."""
    out = None
    for coef, exps in hurwitz_monomials(len(a) - 1, k, monic=False):
        prod = None
        for x, e in zip(a, exps, strict=True):
            for _ in range(e):
                prod = x if prod is None else prod * x
        t = prod * float(coef)
        out = t if out is None else out + t
    return out


def conditions(a: list) -> list:
    """The stability conditions of a_n s^n + ... + a_0: every coefficient and the
    Lienard-Chipart minors Delta_(n-1), Delta_(n-3), ... (down to Delta_2), each > 0.

    Parameters
    ----------
    a : list
        a_0..a_n (duals, intervals or floats).

    Returns
    -------
    list
        The conditions' values, in that order.
    """
    n = len(a) - 1
    return list(a) + [_hurwitz_minor(a, k) for k in range(n - 1, 1, -2)]


def matrices(pc: Pencil, u, mu) -> tuple[np.ndarray, np.ndarray]:
    """E and N(U) of the loop at points, in floating point (for eigenvalues).

    Parameters
    ----------
    pc : Pencil
        The loop.
    u : array_like, shape (m,)
        U/U0.
    mu : array_like, shape (d, m)
        The multipliers.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        E and N, shape (m, n, n): the closed-loop matrix is E^-1 N.
    """
    u = np.atleast_1d(np.asarray(u, dtype=float))
    mu = np.asarray(mu, dtype=float).reshape(len(pc.names), -1)
    m = max(len(u), mu.shape[1])
    u = np.broadcast_to(u, (m,))
    mu = np.broadcast_to(mu, (len(pc.names), m))
    out = []
    for table in (pc.E, pc.N):
        X = np.zeros((m, pc.n, pc.n))
        for (i, j), terms in table.items():
            for p, k, x in terms:
                X[:, i, j] += x * u**p * (mu[k] if k >= 0 else 1.0)
        out.append(X)
    return out[0], out[1]


def max_real_eigenvalue(pc: Pencil, u, mu) -> np.ndarray:
    """The largest real part of the closed-loop eigenvalues (1/s) at each point.

    Parameters
    ----------
    pc : Pencil
        The loop.
    u : array_like, shape (m,)
        U/U0.
    mu : array_like, shape (d, m)
        The multipliers.

    Returns
    -------
    numpy.ndarray, shape (m,)
    """
    E, N = matrices(pc, u, mu)
    return np.max(np.linalg.eigvals(np.linalg.solve(E, N)).real, axis=-1)
