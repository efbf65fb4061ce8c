"""Many simulations at once: a vectorised fixed-step integrator for disturbance studies.

``integrate_ensemble`` advances N initial states (each with its own speed ratio) with
the classical fourth-order Runge-Kutta method, all states in one numpy array, so that a
thousand runs cost about what a few hundred evaluations of the vector field on a
thousand states cost.  The step is chosen from the closed loop's fastest eigenvalue at
each speed (|lambda| dt <= 1.5, inside RK4's stability region, and at most 1/24 of
the shortest oscillation period), so it is accurate to about (|lambda| dt)^4 / 120
per step; :func:`workbench.analysis.simulate.simulate` (DOP853, adaptive) stays the
reference for single runs, and the tests compare the two.

Each run ends, cleanly and separately, when it departs (|theta| >= 90 deg, |z| beyond
the depth limit, or a non-finite state).  What is kept per run: whether and when it
departed, the final state, and the pitch amplitude in the last and the previous fifth
of the run (to tell a decaying motion from a persisting one).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["EnsembleResult", "integrate_ensemble", "stable_step", "step_for"]


@dataclass(frozen=True)
class EnsembleResult:
    """Outcome of N runs.

    Attributes
    ----------
    departed : ndarray (N,) of bool
    t_departed : ndarray (N,)
        Time of departure (s), inf for runs that did not depart.
    x_end : ndarray (4, N)
        Final states (the state at departure for departed runs).
    theta_last, theta_prev : ndarray (N,)
        Half peak-to-peak of theta (rad) over the last and the previous fifth of the run.
    duration, dt : float
        Length of the runs and the step (s).
    """

    departed: np.ndarray
    t_departed: np.ndarray
    x_end: np.ndarray
    theta_last: np.ndarray
    theta_prev: np.ndarray
    duration: float
    dt: float

    def returned(self, sigma, *, settled: float = 1e-7, largest: float = 0.02) -> np.ndarray:
        """Runs that came back to level flight.

        Not departed, the pitch motion in the last fifth below ``largest`` rad, and
        either below ``settled`` rad or shrinking against the fifth before at least
        half as fast (in the logarithm) as the slowest mode of the linearisation, whose
        decay rate is -``sigma`` (1/s, one per run; from a direct eigenvalue test).
        A run captured by a cycle keeps its amplitude and is not returned; one that
        creeps back more slowly than the linear theory allows is not returned either
        (the safe side)."""
        expected = np.exp(-np.abs(np.asarray(sigma, dtype=float)) * self.duration / 5)
        shrinking = self.theta_last <= np.sqrt(expected) * self.theta_prev
        return ~self.departed & (self.theta_last < largest) & ((self.theta_last < settled) | shrinking)


def step_for(ev, *, factor: float = 1.5, max_dt: float = 2.0, per_period: int = 24) -> np.ndarray:
    """RK4 steps for linearisations with eigenvalues ``ev``.

    Parameters
    ----------
    ev : numpy.ndarray, shape (..., n)
        Eigenvalues (1/s).
    factor : float
        The largest |lambda| dt (RK4's stability region reaches 2.78 on the real axis).
    max_dt : float
        The largest step (s).
    per_period : int
        Steps per shortest period at least.

    Returns
    -------
    numpy.ndarray, shape (...)
        The step (s) of each linearisation.
    """
    ev = np.asarray(ev)
    lam = np.max(np.abs(ev), axis=-1)
    wmax = np.max(np.abs(ev.imag), axis=-1)
    with np.errstate(divide="ignore"):
        dt = np.minimum(np.where(lam > 0, factor / lam, max_dt),
                        np.where(wmax > 0, 2 * np.pi / wmax / per_period, max_dt))
    return np.minimum(dt, max_dt)


def stable_step(field, u, **kwargs) -> float:
    """A step for RK4 from the linearisation at x = 0 at the speed ratios ``u``.

    Parameters
    ----------
    field : DivePlaneField
        The field (its Jacobian at x = 0 gives the eigenvalues).
    u : array_like
        Speed ratios U/U0 of the runs.
    **kwargs
        Passed to :func:`step_for` (``factor``, ``max_dt``, ``per_period``).

    Returns
    -------
    float
        The smallest of the runs' steps (s).
    """
    u = np.unique(np.atleast_1d(np.asarray(u, dtype=float)))
    ev = np.stack([np.linalg.eigvals(field.jac(np.zeros((field.n, 1)), float(ui))[0]) for ui in u])
    return float(np.min(step_for(ev, **kwargs)))


def integrate_ensemble(field, X0, u, duration: float, *, dt: float | None = None,
                       depth_limit: float = 100.0, K=None) -> EnsembleResult:
    """Integrate x' = f(x, u_i) from X0[:, i] for every i over ``duration`` (RK4, all runs at once).

    Parameters
    ----------
    field : DivePlaneField
        Its ``f`` takes one speed ratio per state (an array u of shape (N,)).
    X0 : array (4, N)
        Initial states: theta (rad), w (m/s), q (rad/s), z (m).
    u : array (N,)
        Speed ratio U/U0 of each run.
    duration : float
        Length of the runs (s).
    dt : float, optional
        Step (s); default :func:`stable_step`.
    depth_limit : float
        |z| (m) that counts as a departure.
    K : array (4, N), optional
        One gain vector per run (a map's rows); default the field's gains.  Give ``dt``
        with it (the default step is computed for the field's gains).

    Returns
    -------
    EnsembleResult
        Whether each run departed and when, its end state, its last swings of theta, the step.
    """
    X = np.array(X0, dtype=float)
    u = np.broadcast_to(np.asarray(u, dtype=float), X.shape[1:]).copy()
    dt = stable_step(field, u) if dt is None else float(dt)
    n_steps = int(np.ceil(duration / dt))
    dt = duration / n_steps
    N = X.shape[1]
    alive = np.ones(N, bool)
    t_dep = np.full(N, np.inf)
    x_end = X.copy()
    fifth = max(1, n_steps // 5)
    lo_last, hi_last = np.full(N, np.inf), np.full(N, -np.inf)
    lo_prev, hi_prev = np.full(N, np.inf), np.full(N, -np.inf)
    idx = np.arange(N)
    Kall = None if K is None else np.asarray(K, dtype=float)
    for k in range(n_steps):
        Xa, ua = X[:, idx], u[idx]
        Ka = None if Kall is None else Kall[:, idx]
        k1 = field.f(Xa, ua, Ka)
        k2 = field.f(Xa + 0.5 * dt * k1, ua, Ka)
        k3 = field.f(Xa + 0.5 * dt * k2, ua, Ka)
        k4 = field.f(Xa + dt * k3, ua, Ka)
        Xn = Xa + (dt / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
        bad = ~np.all(np.isfinite(Xn), axis=0) | (np.abs(Xn[0]) >= np.pi / 2) | (np.abs(Xn[3]) >= depth_limit)
        if bad.any():
            gone = idx[bad]
            alive[gone] = False
            t_dep[gone] = (k + 1) * dt
            x_end[:, gone] = np.where(np.isfinite(Xn[:, bad]), Xn[:, bad], Xa[:, bad])
        X[:, idx] = np.where(bad[None, :], X[:, idx], Xn)
        th = Xn[0]
        if k >= n_steps - fifth:
            lo_last[idx] = np.minimum(lo_last[idx], th)
            hi_last[idx] = np.maximum(hi_last[idx], th)
        elif k >= n_steps - 2 * fifth:
            lo_prev[idx] = np.minimum(lo_prev[idx], th)
            hi_prev[idx] = np.maximum(hi_prev[idx], th)
        if bad.any():
            idx = idx[~bad]
            if len(idx) == 0:
                break
    x_end[:, alive] = X[:, alive]
    last = np.where(alive, 0.5 * (hi_last - lo_last), np.inf)
    prev = np.where(alive, 0.5 * (hi_prev - lo_prev), np.inf)
    return EnsembleResult(departed=~alive, t_departed=t_dep, x_end=x_end, theta_last=last,
                          theta_prev=prev, duration=float(duration), dt=float(dt))
