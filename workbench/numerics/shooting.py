"""Floquet multipliers of a periodic orbit by shooting: the variational equations
integrated over one period with an adaptive implicit method.

The collocation continuation takes its multipliers from the products of its interval
maps (:func:`workbench.numerics.collocation.floquet`), which are only as good as the
mesh resolves the Jacobian along the orbit.  Where the Jacobian changes over a time much
shorter than a mesh interval (a rate limit's corner, a stiff servo), the collocation
multipliers lose their accuracy, which the trivial multiplier's distance from 1 reveals.
This module is the direct test for such orbits:

    x' = f(x, p),  Phi' = J(x, p) Phi,  Phi(0) = I,   over [0, T],

by LSODA (:func:`scipy.integrate.solve_ivp`: Adams while the orbit is not stiff, BDF
where it is, switching by itself) at rtol 1e-10; the multipliers are the eigenvalues
of Phi(T).  The trivial one is picked by its eigenvector,
f(x0) (M f(x0) = f(x0)), not by its nearness to 1: a slow mode can put a second
multiplier within 1e-3 of 1.
"""

from __future__ import annotations

import numpy as np

__all__ = ["shooting_multipliers"]


def shooting_multipliers(field, x0, T: float, p: float, *, rtol: float = 1e-10) -> tuple[np.ndarray, float]:
    """The Floquet multipliers of the periodic orbit through x0 of period T at parameter p.

    Parameters
    ----------
    field : VectorField
        ``n``, ``f(X, p)`` on states (n, N) and ``jac(X, p)`` (N, n, n).
    x0 : array_like, shape (n,)
        A point of the orbit (the field's units).
    T : float
        The period (the field's time unit).
    p : float
        The parameter.
    rtol : float
        Relative tolerance of the integration.

    Returns
    -------
    mu : numpy.ndarray of complex, shape (n,)
        The trivial multiplier first, then the others by decreasing modulus.
    closure : float
        |x(T) - x0| / max(|x0|, |f(x0)| T): how well x0 and T close the orbit for the
        integrator (a relative number; large means the orbit is not this field's).
    """
    from scipy.integrate import solve_ivp

    n = field.n
    x0 = np.asarray(x0, dtype=float)

    def rhs(t, y):
        x = y[:n, None]
        Phi = y[n:].reshape(n, n)
        return np.concatenate([field.f(x, p)[:, 0], (field.jac(x, p)[0] @ Phi).ravel()])

    y0 = np.concatenate([x0, np.eye(n).ravel()])
    sol = solve_ivp(rhs, (0.0, float(T)), y0, method="LSODA", rtol=rtol, atol=rtol * 1e-3)
    y = sol.y[:, -1]
    f0 = field.f(x0[:, None], p)[:, 0]
    closure = float(np.linalg.norm(y[:n] - x0) / max(np.linalg.norm(x0), np.linalg.norm(f0) * T, 1e-300))
    M = y[n:].reshape(n, n)
    mu, V = np.linalg.eig(M)
    fn = f0 / max(np.linalg.norm(f0), 1e-300)
    align = np.abs(np.conj(V).T @ fn) / np.maximum(np.linalg.norm(V, axis=0), 1e-300)
    k = int(np.argmax(align))
    rest = np.delete(mu, k)
    return np.concatenate([[mu[k]], rest[np.argsort(-np.abs(rest))]]), closure
