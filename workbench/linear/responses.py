"""Linear responses of the closed loop at U0: the exact response to an initial state,
its peak plane angle and depth, and the standing depth error under a constant force.

The linear closed loop x' = (A(U0) - B(U0) K) x is sampled exactly by its matrix
exponential; these are the checks behind the gain search's deflection constraint and
the comparison's columns.
"""

from __future__ import annotations

import numpy as np

from workbench.model.design import Design
from workbench.model.dynamics import reduced_model
from workbench.model.plant import closed_loop_matrix, plane_row

__all__ = ["linear_response", "peak_response", "peak_deflection", "steady_depth_offset"]


def linear_response(design: Design, K, x0, *, duration: float | None = None, n: int = 4000):
    """The linear closed loop at U0 from x0, sampled exactly (matrix exponential).

    Parameters
    ----------
    design : Design
        The design (its plant at U0).
    K : array_like
        Gains (delta = -K x, SI; 4, or 5 with integral action).
    x0 : array_like
        Initial state (theta rad, w m/s, q rad/s, z m); an integral state starts at 0.
    duration : float, optional
        Length (s); default ten times the slowest time constant, at most 5000 s.
    n : int
        Steps.

    Returns
    -------
    (t, x, delta) or None
        Times (s), states (n_states, n + 1) and plane angle delta = -K x (rad); None
        when the loop is not stable at U0.
    """
    from scipy.linalg import expm

    m = reduced_model(design)
    A = closed_loop_matrix(m, K, design.U0)
    slow = -np.max(np.linalg.eigvals(A).real)
    if slow <= 0:
        return None
    T = duration or min(10.0 / slow, 5000.0)
    E = expm(A * (T / n))
    X = np.zeros((A.shape[0], n + 1))  # a servo's plane angle and an observer's estimates start at 0
    X[:len(x0), 0] = x0
    for k in range(n):
        X[:, k + 1] = E @ X[:, k]
    return np.linspace(0.0, T, n + 1), X, plane_row(m, K) @ X


def peak_response(design: Design, K, x0, *, duration: float | None = None, n: int = 4000) -> tuple[float, float]:
    """Peak |delta| and peak |z| of the linear closed loop at U0 from x0 (:func:`linear_response`).

    Parameters
    ----------
    design : Design
        The design.
    K : array_like
        Gains (SI).
    x0 : array_like
        Initial state (theta rad, w m/s, q rad/s, z m).
    duration : float, optional
        Length (s); default as :func:`linear_response`.
    n : int
        Steps.

    Returns
    -------
    (float, float)
        The peak plane angle (rad) and depth excursion (m); inf, inf when the loop is not
        stable at U0.
    """
    r = linear_response(design, K, x0, duration=duration, n=n)
    if r is None:
        return np.inf, np.inf
    _, X, delta = r
    return float(np.max(np.abs(delta))), float(np.max(np.abs(X[3])))


def steady_depth_offset(design: Design, K, force: float) -> float:
    """Standing depth error of the linear closed loop at U0 under a constant heave force.

    x_ss = -(A - B K)^-1 e F, with e the force's input direction through the mass matrix.
    Nonzero for any four-state feedback (only integral action on depth removes it).

    Parameters
    ----------
    design : Design
        The design.
    K : array_like
        Gains (SI).
    force : float
        Constant heave force (N, + down).

    Returns
    -------
    float
        The depth error (m, + down); inf if the loop is unstable at U0.
    """
    m = reduced_model(design)
    A = closed_loop_matrix(m, K, design.U0)
    if np.max(np.linalg.eigvals(A).real) >= 0:
        return float("inf")
    w_dot, q_dot = m.solve_accelerations(force, 0.0)
    e = np.zeros(A.shape[0])
    e[1], e[2] = w_dot, q_dot
    return float(-np.linalg.solve(A, e)[3])


def peak_deflection(design: Design, K, x0, *, duration: float | None = None, n: int = 4000) -> float:
    """Peak |delta| of the linear closed loop at U0 from the state x0.

    Parameters
    ----------
    design : Design
        The design.
    K : array_like
        Gains (SI).
    x0 : array_like
        Initial state (theta rad, w m/s, q rad/s, z m).
    duration : float, optional
        Length (s); default ten times the slowest time constant, at most 5000 s.
    n : int
        Steps.

    Returns
    -------
    float
        The peak plane angle (rad); inf when the loop is not stable at U0.
    """
    from scipy.linalg import expm

    m = reduced_model(design)
    A = closed_loop_matrix(m, K, design.U0)
    ev = np.linalg.eigvals(A)
    slow = -np.max(ev.real)
    if slow <= 0:
        return np.inf
    T = duration or min(10.0 / slow, 5000.0)
    dt = T / n
    E = expm(A * dt)
    x = np.zeros(A.shape[0])  # a servo's plane angle and an observer's estimates start at 0
    x[:len(x0)] = x0
    c = plane_row(m, K)
    peak = abs(c @ x)
    for _ in range(n):
        x = E @ x
        peak = max(peak, abs(c @ x))
    return float(peak)
