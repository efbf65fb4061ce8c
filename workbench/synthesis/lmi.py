"""Robust state feedback by LMIs (cvxpy + Clarabel): enlarge the stable speed interval.

Find P > 0 and Y = K P (u = -K x) such that, in dimensionless coordinates (states by
(1, U0, U0/L, L), time by L/U0, so that the LMIs are well conditioned):

1. Robust stability over [u_lo, u_hi]: A(u) = A0 + u A1 and B(u) = u^2 b, so
   He(A(u) P - B(u) Y) is affine in (u, v = u^2).  The arc v = u^2 lies in the triangle
   with vertices (u_lo, u_lo^2), (u_hi, u_hi^2), ((u_lo + u_hi)/2, u_lo u_hi): the LMI
   at these three vertices (with a decay margin eps) holds on the whole interval.
2. Nominal poles at U0 in an LMI region (Chilali & Gahinet 1996): decay rate at least
   sigma (He(M) + 2 sigma P <= 0), optionally at most sigma_max
   (-He(M) - 2 sigma_max P <= 0) and a damping sector.
3. Plane deflection: the disturbance state x0 lies in the invariant ellipsoid
   {x' P^-1 x <= 1} ([1, x0'; x0, P] >= 0), on which |K x| <= delta_max
   ([delta_max^2, Y; Y', P] >= 0).

The interval is enlarged by bisection on u_hi with u_lo fixed (feasibility is monotone
in u_hi: the triangle of a sub-interval lies inside the triangle of the interval).
Every solution is checked a posteriori: solver status optimal, and each LMI evaluated
with the returned numbers must hold with the margin imposed (a certificate violated by
more than its margin is rejected).  Clarabel is used, never the SCS default, which may
report "optimal" for a violated LMI.

The parameter-dependent variant: for a fixed gain, a separate Lyapunov matrix on each
of ``n_pieces`` sub-intervals certifies stability at every frozen speed (speed changes
are quasi-static, Section 2.1), which is less conservative than one P for all speeds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.model.dynamics import ReducedModel
from workbench.model.plant import dimensionless_parts

__all__ = ["Constraints", "Certificate", "LMIProblem", "certify_fixed_gain", "certified_deflection",
           "SOLVER"]

SOLVER = "CLARABEL"

# statuses whose answer is worth checking: every answer is then verified with the numbers
# (eigenvalues of each LMI), so "optimal_inaccurate" is kept only when it verifies
CANDIDATE_STATUSES = ("optimal", "optimal_inaccurate")
INFEASIBLE_STATUSES = ("infeasible", "infeasible_inaccurate")
RETRY_OPTIONS = {"static_regularization_constant": 1e-6}  # Clarabel's default is 1e-8


def solve_quietly(problem) -> str:
    """Solve a cvxpy problem with :data:`SOLVER`; return its status.

    The solver's own warnings (cvxpy's "Solution may be inaccurate") are not shown: the
    caller checks the status and verifies the answer.  Clarabel's NumericalError (its
    KKT factorisation breaks down on nearly infeasible LMIs) is retried once with a
    hundred times its default static regularisation, which on the NPS AUV at z_GB 0.198
    turns all five such failures of a search into answers; a solver that fails again
    gives the status ``"solver_error"``."""
    import warnings

    import cvxpy as cp

    for opts in ({}, RETRY_OPTIONS):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)
                problem.solve(solver=SOLVER, **opts)
        except cp.error.SolverError:
            continue
        return str(problem.status)
    return "solver_error"


@dataclass(frozen=True)
class Constraints:
    """Nominal performance required at U0 and the speed interval's fixed lower end.

    Attributes
    ----------
    decay_min : float
        Minimum decay rate sigma of every nominal pole (1/s): Re(lambda) <= -sigma.
    decay_max : float or None
        Maximum decay rate (1/s): Re(lambda) >= -decay_max.
    damping_deg : float or None
        Half-angle (deg) of the damping sector around the negative real axis.
    delta_max : float
        Bound on the plane deflection (rad) for disturbances in the ellipsoid.
    disturbance : tuple of 4
        The disturbance state x0 (theta rad, w m/s, q rad/s, z m): the set is the
        smallest invariant ellipsoid containing it.
    lower : float
        Lower end u_lo = U_lo/U0 of the interval (kept fixed while u_hi is maximised).
    """

    decay_min: float
    decay_max: float | None
    damping_deg: float | None
    delta_max: float
    disturbance: tuple
    lower: float

    def to_dict(self) -> dict:
        return {"decay_min": self.decay_min, "decay_max": self.decay_max,
                "damping_deg": self.damping_deg, "delta_max": self.delta_max,
                "delta_max_deg": float(np.degrees(self.delta_max)),
                "disturbance": list(self.disturbance), "lower": self.lower, "units":
                "decay rates 1/s, delta_max rad, disturbance [rad, m/s, rad/s, m], lower U/U0"}


@dataclass(frozen=True)
class Certificate:
    """A verified LMI solution."""

    K: np.ndarray
    P: np.ndarray
    interval: tuple[float, float]
    worst_margin: float
    status: str


def _he(M):
    return M + M.T


class LMIProblem:
    """The LMI feasibility problem for one model and constraints, compiled once.

    cvxpy parameters stand for the interval's vertices, so the bisection re-solves the
    same problem.

    Parameters
    ----------
    model : ReducedModel
        The plant.
    cons : Constraints
        Pole region, deflection bound and disturbance.
    eps : float
        The decay margin of the Lyapunov inequality (in the plant's dimensionless time).
    margin : float
        Strictness of every LMI (the smallest eigenvalue it must clear).
    """

    def __init__(self, model: ReducedModel, cons: Constraints, *, eps: float = 1e-4,
                 margin: float = 1e-6):
        import cvxpy as cp

        self.model, self.cons, self.eps, self.margin = model, cons, eps, margin
        t, self.A0h, self.A1h, self.bh = dimensionless_parts(model)
        tau = model.L / model.U0
        self.t, self.tau = t, tau
        n = 4
        P = cp.Variable((n, n), symmetric=True)
        Y = cp.Variable((1, n))
        self.P, self.Y = P, Y
        self.u = [cp.Parameter() for _ in range(3)]
        self.v = [cp.Parameter() for _ in range(3)]
        eye = np.eye(n)
        lmis = []
        for k in range(3):
            M = self.A0h @ P + self.u[k] * (self.A1h @ P) - self.v[k] * (self.bh @ Y)
            L = M + M.T + 2 * eps * P
            lmis.append(L << -margin * eye)
        Mn = (self.A0h + self.A1h) @ P - self.bh @ Y
        sig = cons.decay_min * tau
        lmis.append(Mn + Mn.T + 2 * sig * P << -margin * eye)
        if cons.decay_max is not None:
            smax = cons.decay_max * tau
            lmis.append(-(Mn + Mn.T) - 2 * smax * P << -margin * eye)
        if cons.damping_deg is not None:
            ph = np.radians(cons.damping_deg)
            s, c = np.sin(ph), np.cos(ph)
            lmis.append(cp.bmat([[s * (Mn + Mn.T), c * (Mn - Mn.T)],
                                 [c * (Mn.T - Mn), s * (Mn + Mn.T)]]) << -margin * np.eye(2 * n))
        x0 = (np.asarray(cons.disturbance, dtype=float) / t)[:, None]
        lmis.append(cp.bmat([[np.eye(1), x0.T], [x0, P]]) >> margin * np.eye(n + 1))
        lmis.append(cp.bmat([[np.array([[cons.delta_max**2]]), Y], [Y.T, P]]) >> margin * np.eye(n + 1))
        lmis.append(P >> margin * eye)
        self.problem = cp.Problem(cp.Minimize(0), lmis)

    def _set(self, lo: float, hi: float):
        verts = [(lo, lo * lo), (hi, hi * hi), (0.5 * (lo + hi), lo * hi)]
        for k, (u, v) in enumerate(verts):
            self.u[k].value, self.v[k].value = u, v

    def check(self, P: np.ndarray, Yv: np.ndarray, lo: float, hi: float) -> float:
        """The worst of: the largest eigenvalue of each "<< 0" LMI and minus the smallest
        of each ">> 0" one, evaluated with the returned numbers.  Every LMI was imposed
        with a margin; the certificate holds only if this is < 0."""
        cons, tau = self.cons, self.tau
        worst = -np.inf
        for u, v in [(lo, lo * lo), (hi, hi * hi), (0.5 * (lo + hi), lo * hi)]:
            M = (self.A0h + u * self.A1h) @ P - v * (self.bh @ Yv)
            worst = max(worst, np.linalg.eigvalsh(_he(M) + 2 * self.eps * P).max())
        Mn = (self.A0h + self.A1h) @ P - self.bh @ Yv
        worst = max(worst, np.linalg.eigvalsh(_he(Mn) + 2 * cons.decay_min * tau * P).max())
        if cons.decay_max is not None:
            worst = max(worst, np.linalg.eigvalsh(-_he(Mn) - 2 * cons.decay_max * tau * P).max())
        if cons.damping_deg is not None:
            ph = np.radians(cons.damping_deg)
            s, c = np.sin(ph), np.cos(ph)
            D = np.block([[s * _he(Mn), c * (Mn - Mn.T)], [c * (Mn.T - Mn), s * _he(Mn)]])
            worst = max(worst, np.linalg.eigvalsh(D).max())
        x0 = (np.asarray(cons.disturbance, dtype=float) / self.t)[:, None]
        worst = max(worst, -np.linalg.eigvalsh(np.block([[np.eye(1), x0.T], [x0, P]])).min())
        worst = max(worst, -np.linalg.eigvalsh(
            np.block([[np.array([[cons.delta_max**2]]), Yv], [Yv.T, P]])).min())
        worst = max(worst, -np.linalg.eigvalsh(P).min())
        return float(worst)

    def solve(self, lo: float, hi: float) -> Certificate | None:
        """A verified certificate for [lo, hi] (U/U0), or None if infeasible.

        Raises
        ------
        RuntimeError
            If the solver fails (neither a solution nor a proof of infeasibility).
        """
        self._set(lo, hi)
        status = solve_quietly(self.problem)
        if status in INFEASIBLE_STATUSES:
            return None
        if status not in CANDIDATE_STATUSES or self.P.value is None or self.Y.value is None:
            raise RuntimeError(f"LMI solver {SOLVER} ended with status {status!r}")
        P, Yv = self.P.value, self.Y.value
        worst = self.check(P, Yv, lo, hi)
        if not worst < 0:  # the solver's answer violates an LMI by more than its margin
            return None
        Kh = np.linalg.solve(P.T, Yv.T).T  # K_hat = Y P^-1
        K = (Kh / self.t)[0]  # back to SI: K = K_hat T^-1
        return Certificate(K=K, P=P, interval=(lo, hi), worst_margin=worst, status=status)


def certify_fixed_gain(model: ReducedModel, K, lo: float, hi: float, *, n_pieces: int = 8,
                       eps: float = 1e-6) -> bool:
    """Parameter-dependent certificate for a fixed gain.

    On each of ``n_pieces`` sub-intervals of [lo, hi] a Lyapunov matrix P_i > 0 with
    He(A_cl(u) P_i) + 2 eps P_i < 0 at the sub-interval's three vertices.

    Parameters
    ----------
    model : ReducedModel
        The plant.
    K : array_like
        The gains (SI).
    lo, hi : float
        The interval of U/U0.
    n_pieces : int
        Sub-intervals, one Lyapunov matrix each.
    eps : float
        The decay margin.

    Returns
    -------
    bool
        True if every piece is feasible and its certificate verified with the numbers.
    """
    import cvxpy as cp

    t, A0h, A1h, bh = dimensionless_parts(model)
    Kh = (np.asarray(K, dtype=float) * t)[None, :]
    edges = np.linspace(lo, hi, n_pieces + 1)
    for a, c in zip(edges[:-1], edges[1:], strict=True):
        P = cp.Variable((4, 4), symmetric=True)
        verts = [(a, a * a), (c, c * c), (0.5 * (a + c), a * c)]
        cons = [P >> np.eye(4)]
        mats = []
        for u, v in verts:
            Acl = A0h + u * A1h - v * bh @ Kh
            mats.append(Acl)
            cons.append(Acl @ P + P @ Acl.T + 2 * eps * P << -1e-6 * np.eye(4))
        prob = cp.Problem(cp.Minimize(cp.trace(P)), cons)
        if solve_quietly(prob) not in CANDIDATE_STATUSES or P.value is None:
            return False
        Pv = P.value
        if np.linalg.eigvalsh(Pv).min() <= 0:
            return False
        for Acl in mats:
            if np.linalg.eigvalsh(Acl @ Pv + Pv @ Acl.T + 2 * eps * Pv).max() > 0:
                return False
    return True


def certified_deflection(model: ReducedModel, K, disturbance) -> float | None:
    """Smallest plane-deflection bound that the invariant-ellipsoid certificate proves for a fixed gain at U0.

    min delta_max such that P > 0 with He(A_cl P) <= 0, x0 in {x' P^-1 x <= 1} and
    |K x| <= delta_max on that ellipsoid: the same kind of certificate as the search's, so
    that a bound can be compared between the pole-placement and the optimised gains.

    Parameters
    ----------
    model : ReducedModel
        The plant.
    K : array_like
        The gains (SI).
    disturbance : array_like
        The initial state x0 (theta rad, w m/s, q rad/s, z m).

    Returns
    -------
    float or None
        The bound (rad), or None where no certificate verifies: the solver found none
        (any status but optimal / optimal_inaccurate) or its answer fails the check
        with the numbers.
    """
    import cvxpy as cp

    t, A0h, A1h, bh = dimensionless_parts(model)
    Kh = (np.asarray(K, dtype=float) * t)[None, :]
    Acl = A0h + A1h - bh @ Kh  # at U0 (u = 1)
    x0 = (np.asarray(disturbance, dtype=float) / t)[:, None]
    P = cp.Variable((4, 4), symmetric=True)
    s = cp.Variable()
    cons = [Acl @ P + P @ Acl.T << 0, cp.bmat([[np.eye(1), x0.T], [x0, P]]) >> 0,
            cp.bmat([[cp.reshape(s, (1, 1), order="C"), Kh @ P], [(Kh @ P).T, P]]) >> 0]
    prob = cp.Problem(cp.Minimize(s), cons)
    if solve_quietly(prob) not in CANDIDATE_STATUSES or P.value is None or s.value is None:
        return None
    Pv = P.value
    # verify with the numbers: P > 0, He(A_cl P) <= 0, x0 inside, and a slightly larger
    # bound holds on the ellipsoid
    bound = float(np.sqrt(max(s.value, 0.0)))
    M = np.block([[np.array([[bound**2 * (1 + 1e-6)]]), Kh @ Pv], [(Kh @ Pv).T, Pv]])
    X = np.block([[np.eye(1), x0.T], [x0, Pv]])
    scale = max(np.abs(Pv).max(), 1.0)
    tol = 1e-8 * max(np.abs(M).max(), scale)
    if (np.linalg.eigvalsh(M).min() < -tol or np.linalg.eigvalsh(X).min() < -tol
            or np.linalg.eigvalsh(Pv).min() <= 0
            or np.linalg.eigvalsh(Acl @ Pv + Pv @ Acl.T).max() > 1e-8 * scale * max(np.abs(Acl).max(), 1.0)):
        return None
    return bound
