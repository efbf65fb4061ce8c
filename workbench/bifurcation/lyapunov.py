"""The coefficients of the Hopf normal form: first and second Lyapunov coefficients,
the cross-flow drag term d2 and the paper's averaged K (eqns 29-51).

The formulas and their normalization are those of :mod:`workbench.bifurcation.normal_form`
(Kuznetsov's invariant formula for l1; docs/conventions.md).  :func:`hopf_l1_batch`
evaluates l1 at a whole map's Hopf points at once, by polarization of directional jets.
"""

from __future__ import annotations

import numpy as np

from workbench.model.design import Design
from workbench.model.dynamics import reduced_model
from workbench.model.nonlinear import ClosedLoop, directional_derivatives
from workbench.model.plant import closed_loop_matrix

__all__ = ["first_lyapunov", "l1_from_forms", "hopf_l1_batch", "lyapunov_coefficients",
           "model_lyapunov_coefficients", "drag_d2", "paper_K"]


def _critical_vectors(J: np.ndarray, omega: np.ndarray):
    """q, p (batched): A q = i w q, ||q|| = 1, A^T p = -i w p, <p, q> = 1."""
    lam, V = np.linalg.eig(J)
    k = np.argmin(np.abs(lam - 1j * omega[:, None]), axis=1)
    q = np.take_along_axis(V, k[:, None, None], axis=2)[..., 0]
    big = np.argmax(np.abs(q), axis=1)
    ph = np.take_along_axis(q, big[:, None], axis=1)
    q = q * (np.abs(ph) / ph) / np.linalg.norm(q, axis=1, keepdims=True)  # largest entry real
    lamT, W = np.linalg.eig(np.transpose(J, (0, 2, 1)))
    kT = np.argmin(np.abs(lamT + 1j * omega[:, None]), axis=1)
    p = np.take_along_axis(W, kT[:, None, None], axis=2)[..., 0]
    s = np.sum(np.conj(p) * q, axis=1)
    p = p / np.conj(s)[:, None]
    return q, p


def _B(B, x, y):
    return np.einsum("nijk,nj,nk->ni", B, x, y)


def _C(C, x, y, z):
    return np.einsum("nijkl,nj,nk,nl->ni", C, x, y, z)


def first_lyapunov(J, B, C, omega, q=None, p=None):
    """The first Lyapunov coefficient l1 for batched Taylor tensors.

    Parameters
    ----------
    J : numpy.ndarray, shape (N, n, n)
        Jacobians at the equilibrium (1/s).
    B : numpy.ndarray, shape (N, n, n, n)
        Second-order tensors of the right-hand side.
    C : numpy.ndarray, shape (N, n, n, n, n)
        Third-order tensors.
    omega : numpy.ndarray, shape (N,)
        The frequencies of the critical pairs (rad/s).
    q, p : numpy.ndarray, optional
        The critical eigenvectors (A q = i w q, A^T p = -i w p, <p, q> = 1); computed if
        not given.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray, numpy.ndarray)
        l1 (docs/conventions.md normalization), q and p.
    """
    J, B, C = np.asarray(J), np.asarray(B), np.asarray(C)
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    if q is None:
        q, p = _critical_vectors(J, omega)
    l1 = l1_from_forms(J, lambda x, y: _B(B, x, y), lambda x, y, z: _C(C, x, y, z), omega, q, p)
    return l1, q, p


def l1_from_forms(J, B, C, omega, q, p) -> np.ndarray:
    """l1 from the second and third derivatives given as forms (batched): Kuznetsov's
    c1 = <p, C(q, q, conj q) + B(conj q, h20) - 2 B(q, A^-1 B(q, conj q))> / 2,
    (2 i omega - A) h20 = B(q, q), l1 = Re c1 / omega.

    Parameters
    ----------
    J : numpy.ndarray, shape (N, n, n)
        Jacobians at the equilibria (1/s).
    B, C : callable
        B(x, y) and C(x, y, z) on batches of vectors (N, n): the right-hand side's second
        and third derivatives at each equilibrium (tensors contracted, or jets' forms).
    omega : numpy.ndarray, shape (N,)
        The frequencies (rad/s).
    q, p : numpy.ndarray, shape (N, n)
        The critical eigenvectors (:func:`_critical_vectors`' normalization).

    Returns
    -------
    numpy.ndarray, shape (N,)
        l1 (docs/conventions.md normalization).
    """
    qb = np.conj(q)
    h11 = np.linalg.solve(J.astype(complex), B(q, qb)[..., None])[..., 0]
    M = 2j * omega[:, None, None] * np.eye(J.shape[-1]) - J
    h20 = np.linalg.solve(M, B(q, q)[..., None])[..., 0]
    v = C(q, q, qb) - 2 * B(q, h11) + B(qb, h20)
    return np.real(np.sum(np.conj(p) * v, axis=1)) / (2 * omega)


def hopf_l1_batch(design: Design, U, K, omega) -> np.ndarray:
    """l1 at many Hopf points at once.

    The same formula as :func:`first_lyapunov`, but B and C are only evaluated on the
    vectors the formula needs, by polarization of directional jets (10 complex directions
    per point instead of the 292 real ones of the full tensors).

    Parameters
    ----------
    design : Design
        The design.
    U : array_like, shape (N,)
        Speeds (m/s).
    K : array_like, shape (N, n)
        Gains (SI); n = 4, or 5 with integral action on depth.
    omega : array_like, shape (N,)
        Frequencies omega0 (rad/s) of the Hopf points.

    Returns
    -------
    numpy.ndarray, shape (N,)
        l1 at each point (NaN where the critical pair cannot be resolved).
    """
    U = np.atleast_1d(np.asarray(U, dtype=float))
    if len(U) == 0:
        return np.zeros(0)
    model = reduced_model(design)
    K = np.asarray(K, dtype=float)
    omega = np.asarray(omega, dtype=float)
    J = closed_loop_matrix(model, K, U)  # the Jacobian at the equilibrium
    q, p = _critical_vectors(J, omega)
    qb = np.conj(q)
    V1 = np.stack([q + qb, q - qb, q, 2 * q + qb, 2 * q - qb, qb], axis=1)
    D2, D3 = directional_derivatives(model, U, K, design.delta_sat, V1)
    Bqqb = (D2[:, 0] - D2[:, 1]) / 4
    Bqq = D2[:, 2]
    Cqqqb = (D3[:, 3] - D3[:, 4] - 2 * D3[:, 5]) / 24
    h11 = np.linalg.solve(J.astype(complex), Bqqb[..., None])[..., 0]
    h20 = np.linalg.solve(2j * omega[:, None, None] * np.eye(J.shape[-1]) - J, Bqq[..., None])[..., 0]
    V2 = np.stack([q + h11, q - h11, qb + h20, qb - h20], axis=1)
    E2, _ = directional_derivatives(model, U, K, design.delta_sat, V2)
    v = Cqqqb - 2 * (E2[:, 0] - E2[:, 1]) / 4 + (E2[:, 2] - E2[:, 3]) / 4
    return np.real(np.sum(np.conj(p) * v, axis=1)) / (2 * omega)


def lyapunov_coefficients(f, J, omega: float) -> tuple[float, float]:
    """l1 and l2 at a Hopf point of x' = f(x) (Kuznetsov 1999, the ODE case of the
    generalized-Hopf normal form; the same normalization as :func:`first_lyapunov`).

    With x = w q + conj(w q) + ..., the normal form is
    w' = i omega w + c1 w |w|^2 + c2 w |w|^4 + ..., and l1 = Re c1 / omega,
    l2 = Re c2 / omega: the small cycles satisfy mu / omega + l1 R^2 + l2 R^4 = 0, so at
    a generalized Hopf point (l1 = 0) the fold of cycles lies on the side of the Hopf
    curve where l1 has the sign opposite to l2.  The formula for c2 is the one at a GH
    point (it drops terms in Re c1).

    Parameters
    ----------
    f : callable
        The smooth right-hand side on a list of n jets, with f(0) = 0 (see
        :func:`workbench.jets.multilinear`); derivatives up to order 5 are taken.
    J : array (n, n)
        Its Jacobian at 0, with the simple pair +-i omega.
    omega : float
        The Hopf frequency (rad/s).

    Returns
    -------
    (l1, l2) : floats (1/s scaled as :func:`first_lyapunov`)
    """
    from workbench.numerics.jets import multilinear

    J = np.asarray(J, dtype=float)
    n = J.shape[0]
    q, p = _critical_vectors(J[None], np.array([float(omega)]))
    q, p = q[0], p[0]
    qb = np.conj(q)
    eye = np.eye(n)
    iw = 1j * omega

    def M(*v):
        return multilinear(f, v)

    def dot(a):
        return np.sum(np.conj(p) * a)

    h20 = np.linalg.solve(2 * iw * eye - J, M(q, q))
    h11 = -np.linalg.solve(J.astype(complex), M(q, qb))
    c1 = 0.5 * dot(M(qb, h20) + 2 * M(q, h11) + M(q, q, qb))
    h30 = np.linalg.solve(3 * iw * eye - J, 3 * M(q, h20) + M(q, q, q))
    # (i omega - A) h21 = r - 2 c1 q with <p, h21> = 0: a bordered system
    r21 = M(q, q, qb) + M(qb, h20) + 2 * M(q, h11) - 2 * c1 * q
    bord = np.zeros((n + 1, n + 1), dtype=complex)
    bord[:n, :n], bord[:n, n], bord[n, :n] = iw * eye - J, q, np.conj(p)
    h21 = np.linalg.solve(bord, np.concatenate([r21, [0.0]]))[:n]
    h20b, h21b = np.conj(h20), np.conj(h21)
    h31 = np.linalg.solve(2 * iw * eye - J, M(qb, h30) + 3 * M(q, h21) + 3 * M(h20, h11) + 3 * M(q, qb, h20)
                          + 3 * M(q, q, h11) + M(q, q, q, qb) - 6 * c1 * h20)
    h22 = -np.linalg.solve(J.astype(complex), 2 * M(qb, h21) + 2 * M(h11, h11) + 2 * M(q, h21b) + M(h20, h20b)
                           + M(qb, qb, h20) + M(q, q, h20b) + 4 * M(q, qb, h11) + M(q, q, qb, qb)
                           - 8 * c1.real * h11)
    c2 = dot(6 * M(h11, h21) + 3 * M(h21b, h20) + M(h20b, h30) + 3 * M(q, h22) + 2 * M(qb, h31)
             + 6 * M(qb, h20, h11) + 6 * M(q, h11, h11) + 3 * M(q, h20, h20b) + 6 * M(q, qb, h21)
             + 3 * M(q, q, h21b) + M(qb, qb, h30) + 6 * M(q, q, qb, h11) + 3 * M(q, qb, qb, h20)
             + M(q, q, q, h20b) + M(q, q, q, qb, qb)) / 12
    return float(c1.real / omega), float(c2.real / omega)


def model_lyapunov_coefficients(design: Design, U: float, K, omega: float) -> tuple[float, float]:
    """l1 and l2 of the model without cross-flow drag at a Hopf point (see :func:`lyapunov_coefficients`).

    Parameters
    ----------
    design : Design
        The design.
    U : float
        Speed (m/s).
    K : array_like
        Gains (SI; 4, or 5 with integral action).
    omega : float
        Frequency omega0 (rad/s).

    Returns
    -------
    (float, float)
        l1 and l2 (the second Lyapunov coefficient, which decides a generalized Hopf point).
    """
    from workbench.model.nonlinear import smooth_rhs
    from workbench.numerics.jets import JetOps

    model = reduced_model(design)
    K = np.asarray(K, dtype=float)
    J = closed_loop_matrix(model, K[None], np.array([float(U)]))[0]

    def f(x):
        return smooth_rhs(x, float(U), list(K), model, design.delta_sat, JetOps)

    return lyapunov_coefficients(f, J, omega)


def drag_d2(cl: ClosedLoop, q: np.ndarray, p: np.ndarray, n_phi: int = 720) -> float:
    """The drag term d2: cycle average of Re(<p, D(2 Re(q e^{i phi}))> e^{-i phi}), scaled as l1.

    Parameters
    ----------
    cl : ClosedLoop
        The closed loop at the Hopf point (its cross-flow drag D).
    q, p : numpy.ndarray, shape (n,)
        The critical eigenvectors (as for :func:`first_lyapunov`).
    n_phi : int
        Points of the average over the cycle's phase.

    Returns
    -------
    float
        d2 (the amplitude equation's quadratic drag coefficient).
    """
    phi = (np.arange(n_phi) + 0.5) * 2 * np.pi / n_phi
    x = 2 * np.real(q[:, None] * np.exp(1j * phi)[None, :])
    wd, qd = cl.drag_accelerations(x[1], x[2])
    D = np.zeros((len(q), n_phi))
    D[1], D[2] = wd, qd
    proj = np.conj(p) @ D
    return float(np.mean(np.real(proj * np.exp(-1j * phi))))


def paper_K(J, B, C, omega: float, q: np.ndarray):
    """The paper's averaged coefficient K (eqn 51) and the quadratic term Q it drops.

    Parameters
    ----------
    J : numpy.ndarray, shape (n, n)
        Jacobian at the Hopf point (1/s).
    B : numpy.ndarray, shape (n, n, n)
        Second-order tensor of the right-hand side.
    C : numpy.ndarray, shape (n, n, n, n)
        Third-order tensor.
    omega : float
        The frequency omega0 (rad/s).
    q : numpy.ndarray, shape (n,)
        The critical eigenvector, ||q|| = 1.

    Returns
    -------
    K : float
        (3 r11 + r13 + r22 + 3 r24) / 8 with T = [Im q, Re q, stable basis], ||q|| = 1.
    Q : float
        The Guckenheimer-Holmes quadratic term of the reduced equations; K + Q is the
        full averaged cubic coefficient, equal to omega0 l1 / 4 in these coordinates.
    """
    lam, V = np.linalg.eig(J)
    k = int(np.argmin(np.abs(lam - 1j * omega)))
    kc = int(np.argmin(np.abs(lam + 1j * omega)))  # the critical pair's conjugate
    others = [i for i in range(len(lam)) if i not in (k, kc)]  # the stable eigenvalues
    cols = []
    for i in others:  # real Jordan basis: a real vector, or [Im v, Re v] of a complex pair
        if abs(np.imag(lam[i])) <= 1e-12:
            cols.append(np.real(V[:, i]))
        elif np.imag(lam[i]) > 0:
            cols += [np.imag(V[:, i]), np.real(V[:, i])]
    Ts = np.column_stack(cols)
    T = np.column_stack([np.imag(q), np.real(q), Ts])
    Ti = np.linalg.inv(T)
    S = (Ti @ J @ T)[2:, 2:]
    Bz = np.einsum("ia,abc,bj,ck->ijk", Ti, B, T, T)
    Cz = np.einsum("ia,abcd,bj,ck,dl->ijkl", Ti, C, T, T, T)
    # quadratic part of the stable equations on z_c, monomials (z1^2, z1 z2, z2^2)
    Qs = 0.5 * np.stack([Bz[2:, 0, 0], Bz[2:, 0, 1] + Bz[2:, 1, 0], Bz[2:, 1, 1]])  # (3, 2)
    L = np.array([[0.0, omega, 0.0], [-2 * omega, 0.0, 2 * omega], [0.0, -omega, 0.0]])
    ns = S.shape[0]
    H = np.linalg.solve(np.kron(np.eye(ns), L) - np.kron(S, np.eye(3)), Qs.T.ravel()).reshape(ns, 3).T
    # reduced centre equations evaluated on the unit circle, fitted by monomials
    phis = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    zc = np.stack([np.cos(phis), np.sin(phis)])  # (2, m)
    mono2 = np.stack([zc[0] ** 2, zc[0] * zc[1], zc[1] ** 2])
    h = H.T @ mono2  # (2 stable, m)
    quad = 0.5 * np.einsum("ijk,jm,km->im", Bz[:2, :2, :2], zc, zc)
    zc_full = np.vstack([zc, np.zeros_like(h)])
    hz = np.vstack([np.zeros_like(zc), h])
    cubic = (0.5 * (np.einsum("ijk,jm,km->im", Bz[:2], zc_full, hz)
                    + np.einsum("ijk,jm,km->im", Bz[:2], hz, zc_full))
             + np.einsum("ijkl,jm,km,lm->im", Cz[:2], zc_full, zc_full, zc_full) / 6.0)
    mono3 = np.stack([zc[0] ** 3, zc[0] ** 2 * zc[1], zc[0] * zc[1] ** 2, zc[1] ** 3])
    r = np.linalg.lstsq(mono3.T, cubic.T, rcond=None)[0].T  # (2, 4): r1j, r2j
    pq = np.linalg.lstsq(mono2.T, quad.T, rcond=None)[0].T  # (2, 3): p1j, p2j
    K = (3 * r[0, 0] + r[0, 2] + r[1, 1] + 3 * r[1, 3]) / 8
    fxx, fxy, fyy = 2 * pq[0, 0], pq[0, 1], 2 * pq[0, 2]
    gxx, gxy, gyy = 2 * pq[1, 0], pq[1, 1], 2 * pq[1, 2]
    Qgh = (fxy * (fxx + fyy) - gxy * (gxx + gyy) - fxx * gxx + fyy * gyy) / (16 * omega)
    return float(K), float(Qgh)
