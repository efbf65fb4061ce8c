"""A rate-of-speed-change certificate for a scheduled (or fixed-gain) loop.

A frozen-speed analysis proves nothing about a speed that changes.  A Lyapunov function
V = x' P(u) x with P continuous in u = U/U0 and affine on each cell between the
schedule's knots proves the loop stable for *every* speed history that stays in the
envelope and changes no faster than the certified rate: along a trajectory
dV/dt = x' (A_cl' P + P A_cl + (du/dt) dP/du) x, so the LMIs
A_cl(u)' P(u) + P(u) A_cl(u) +- rho dP/du + 2 eps P(u) < 0 at every u of every cell,
imposed by the Bernstein coefficients of the degree-4 matrix polynomial in the cell's
coordinate, give dV/dt <= -2 eps V whenever |du/dt| <= rho.
"""

from __future__ import annotations

import numpy as np

from workbench.model.dynamics import ReducedModel
from workbench.model.plant import dimensionless_parts
from workbench.numerics.polynomials import bernstein_coefficients
from workbench.synthesis.lmi import CANDIDATE_STATUSES, solve_quietly

__all__ = ["rate_certificate"]


def rate_certificate(model: ReducedModel, knots, K, envelope, *, rate_max: float = 2.0, tol: float = 1e-3,
                     eps: float = 1e-6) -> float:
    """The largest rate of speed change (m/s^2) for which a Lyapunov function proves the
    scheduled loop stable whatever the speed history within the envelope.

    V = x' P(u) x with P continuous and affine in u = U/U0 on each cell between knots,
    P >= I, and A_cl(u)' P + P A_cl(u) + s rho dP/du + 2 eps P < 0 for s = +-1 at every
    u of every cell (Bernstein coefficients of the degree-4 matrix polynomial), rho the
    rate in the dimensionless time L/U0.  Bisection on rho (a feasible rate proves every
    smaller one).

    Parameters
    ----------
    model : ReducedModel
        The nominal plant.
    knots : sequence of float
        The schedule's knots (U/U0).
    K : array_like, shape (len(knots), 4)
        The gains at the knots (SI).
    envelope : (float, float)
        The speeds (U/U0) the history stays in.
    rate_max : float
        The largest rate tried (m/s^2).
    tol : float
        Relative resolution of the bisection.
    eps : float
        Strictness (dimensionless decay of V).

    Returns
    -------
    float
        The certified rate (m/s^2); 0 when not even frozen speeds are certified, and
        ``rate_max`` when that is.
    """
    import cvxpy as cp

    t, A0h, A1h, bh = dimensionless_parts(model)
    knots = np.asarray(knots, dtype=float)
    Kh = np.asarray(K, dtype=float) * t[None, :]
    lo, hi = envelope
    pts = np.unique(np.concatenate([[lo, hi], knots[(knots > lo) & (knots < hi)]]))
    Kp = np.stack([np.interp(pts, knots, Kh[:, j]) for j in range(4)], axis=1)
    n = 4
    P = [cp.Variable((n, n), symmetric=True) for _ in pts]
    rho = cp.Parameter(nonneg=True)
    cons = [p >> np.eye(n) for p in P]
    for i in range(len(pts) - 1):
        a, h = pts[i], pts[i + 1] - pts[i]
        K0, dK = Kp[i][None, :], (Kp[i + 1] - Kp[i])[None, :]
        # A_cl(t) = A(u) - u^2 b (K0 + t dK): monomials C_0..C_3
        C = [A0h + a * A1h - a * a * bh @ K0, h * A1h - a * a * bh @ dK - 2 * a * h * bh @ K0,
             -2 * a * h * bh @ dK - h * h * bh @ K0, -h * h * bh @ dK]
        Pa, dP = P[i], P[i + 1] - P[i]
        for sgn in (1.0, -1.0):
            M = [None] * 5
            for j, Cj in enumerate(C):
                for k, Pk in enumerate((Pa, dP)):
                    term = Cj.T @ Pk + Pk @ Cj
                    M[j + k] = term if M[j + k] is None else M[j + k] + term
            M[0] = M[0] + 2 * eps * Pa + (sgn / h) * rho * dP
            M[1] = M[1] + 2 * eps * dP
            for B in bernstein_coefficients(M):
                cons.append(0.5 * (B + B.T) << -1e-9 * np.eye(n))
    prob = cp.Problem(cp.Minimize(0), cons)
    scale = model.L / model.U0**2  # du/dtau = (dU/dt) L / U0^2

    def ok(R: float) -> bool:
        rho.value = R * scale
        return solve_quietly(prob) in CANDIDATE_STATUSES and all(p.value is not None for p in P) and \
            _rate_verifies([p.value for p in P], pts, Kp, A0h, A1h, bh, R * scale, eps)

    if not ok(0.0):
        return 0.0
    if ok(rate_max):
        return float(rate_max)
    a_, b_ = 0.0, rate_max
    while b_ - a_ > tol * max(b_, 1e-6):
        m = 0.5 * (a_ + b_)
        a_, b_ = (m, b_) if ok(m) else (a_, m)
    return float(a_)


def _rate_verifies(P, pts, Kp, A0h, A1h, bh, rho, eps) -> bool:
    """The rate certificate checked with the numbers on a fine grid of every cell (the
    Bernstein coefficients imply it; this catches a solver's inaccurate answer)."""
    if min(np.linalg.eigvalsh(p).min() for p in P) <= 0:
        return False
    for i in range(len(pts) - 1):
        for t in np.linspace(0.0, 1.0, 9):
            u = pts[i] + t * (pts[i + 1] - pts[i])
            Kh = (1 - t) * Kp[i] + t * Kp[i + 1]
            A = A0h + u * A1h - u * u * bh @ Kh[None, :]
            Pu = (1 - t) * P[i] + t * P[i + 1]
            dP = (P[i + 1] - P[i]) / (pts[i + 1] - pts[i])
            for sgn in (1.0, -1.0):
                M = A.T @ Pu + Pu @ A + sgn * rho * dP + 2 * eps * Pu
                if np.linalg.eigvalsh(0.5 * (M + M.T)).max() >= 0:
                    return False
    return True
