"""Where a branch of cycles shrinks onto an equilibrium that is not the one it started from.

A branch from a Hopf point can end at a Hopf point of another equilibrium: its cycles
grow, then shrink onto that equilibrium (on the dive-plane model, a secondary
equilibrium of the pitchfork, with a depth offset and a trim angle).  There the branch
passes through zero amplitude and, followed on, comes back along itself.  This module
tells such an approach from a dip of the amplitude: the newest orbit must be a small
cycle about an equilibrium whose Jacobian has a pair near i 2 pi / T, and the Hopf point
of that equilibrium, located exactly (f(x, p) = 0 with the pair's real part 0), must be
where the amplitude's approach points (amplitude^2 linear in p beside a Hopf point,
Hopf 1942).  Beside a fold of small cycles (near a generalized Hopf point) the amplitude
dips too, but p stands still there, so the two places disagree and the branch goes on.
"""

from __future__ import annotations

import numpy as np

__all__ = ["equilibrium_hopf", "approach_end"]

#: Newton's method for the equilibrium: iterations, and its tolerance on the scaled step.
EQ_ITERATIONS, EQ_TOL = 30, 1e-12
#: The secant on the pair's real part: iterations, and its tolerance on p (relative, at least 1).
HOPF_ITERATIONS, HOPF_TOL = 40, 1e-12
#: The pair at the orbit's centre: its frequency within this share of 2 pi / T, and its
#: real part below this share of it.
PAIR_MATCH = 0.05
#: The Hopf point and the amplitude's approach agree where they lie within this share of
#: the newest orbit's distance from the point (amplitude^2 = k (p - p*) (1 + O(p - p*))).
APPROACH_AGREEMENT = 0.25


def _equilibrium(field, x, p: float, scale: np.ndarray) -> np.ndarray | None:
    """The equilibrium f(x, p) = 0 by Newton's method from x, or None."""
    x = np.array(x, dtype=float)
    for _ in range(EQ_ITERATIONS):
        try:
            dx = np.linalg.solve(field.jac(x[:, None], p)[0], -field.f(x[:, None], p)[:, 0])
        except np.linalg.LinAlgError:
            return None
        if not np.all(np.isfinite(dx)):
            return None
        x = x + dx
        if np.max(np.abs(dx / scale)) < EQ_TOL:
            return x
    return None


def _pair(field, x, p: float, omega: float):
    """The eigenvalue of the Jacobian at (x, p) nearest i omega."""
    ev = np.linalg.eigvals(field.jac(x[:, None], p)[0])
    return ev[int(np.argmin(np.abs(ev - 1j * omega)))]


def equilibrium_hopf(field, x, p0: float, p1: float, omega: float, scale) -> tuple[np.ndarray, float, float] | None:
    """The Hopf point of the equilibrium near x: the secant on the real part of its pair
    (the eigenvalue nearest i omega) from p0 and p1, the equilibrium corrected by Newton's
    method at each step.

    Parameters
    ----------
    field : VectorField
        The vector field f(x, p) and its Jacobian.
    x : numpy.ndarray, shape (n,)
        A state near the equilibrium (the field's units).
    p0, p1 : float
        Two parameter values to start the secant from (the parameter's units).
    omega : float
        The pair's frequency there, roughly (rad per time unit of the field).
    scale : numpy.ndarray, shape (n,)
        Typical size of each state (Newton's tolerance is on x / scale).

    Returns
    -------
    (numpy.ndarray, float, float) or None
        The equilibrium at the Hopf point, its parameter value and the pair's frequency
        there (rad per time unit), or None where Newton's method or the secant fails.
    """
    scale = np.asarray(scale, dtype=float)
    pts = []
    for p in (p0, p1):
        x = _equilibrium(field, x, p, scale)
        if x is None:
            return None
        lam = _pair(field, x, p, omega)
        pts.append((p, lam.real, x))
    for _ in range(HOPF_ITERATIONS):
        (pa, ga, _), (pb, gb, xb) = pts[-2], pts[-1]
        if gb == 0.0:
            break
        if ga == gb:
            return None
        p = pb - gb * (pb - pa) / (gb - ga)
        if not np.isfinite(p):
            return None
        x = _equilibrium(field, xb, p, scale)
        if x is None:
            return None
        lam = _pair(field, x, p, omega)
        pts.append((p, lam.real, x))
        if abs(p - pb) < HOPF_TOL * max(1.0, abs(p)):
            break
    else:
        return None
    p, _, x = pts[-1]
    return x, float(p), float(abs(_pair(field, x, p, omega).imag))


def approach_end(field, orbits, amps, scale, agreement: float = APPROACH_AGREEMENT
                 ) -> tuple[np.ndarray, float, float] | None:
    """Whether the newest of a branch's orbits is a small cycle approaching a Hopf point
    of the equilibrium it circles: that point (:func:`equilibrium_hopf`), or None.

    Parameters
    ----------
    field : VectorField
        The vector field f(x, p) and its Jacobian.
    orbits : sequence of Orbit
        The branch's last two orbits, the newest last.
    amps : sequence of float
        Their scaled amplitudes (largest half swing of x / scale), shrinking.
    scale : numpy.ndarray, shape (n,)
        Typical size of each state.
    agreement : float
        How far the Hopf point may lie from where the amplitude's approach points, as a
        share of the newest orbit's distance from it (default
        :data:`APPROACH_AGREEMENT`; looser for a cycle that is not small, where
        amplitude^2 is linear in p only roughly).

    Returns
    -------
    (numpy.ndarray, float, float) or None
        The equilibrium, the parameter value of its Hopf point and the pair's frequency
        there; None where the orbit circles no equilibrium with a pair near i 2 pi / T,
        or where the point is not where the amplitude's approach points.
    """
    (o0, o1), (a0, a1) = orbits, amps
    if not a1 < a0:
        return None
    omega = 2 * np.pi / o1.T
    scale = np.asarray(scale, dtype=float)
    centre = np.mean(o1.sample(64), axis=1)
    x = _equilibrium(field, centre, o1.p, scale)
    if x is None or np.max(np.abs(x - centre) / scale) > 10 * a1 + 1e-9:
        return None
    lam = _pair(field, x, o1.p, omega)
    if abs(lam.imag - omega) > PAIR_MATCH * omega or abs(lam.real) > PAIR_MATCH * omega:
        return None
    # amplitude^2 linear in p beside the point: where it points
    p_aim = o1.p - a1**2 * (o1.p - o0.p) / (a1**2 - a0**2)
    found = equilibrium_hopf(field, x, o1.p, p_aim if p_aim != o1.p else o1.p + 1e-7, omega, scale)
    if found is None:
        return None
    _, p_star, _ = found
    if abs(p_star - p_aim) > agreement * abs(o1.p - p_star) + 1e-12 * max(1.0, abs(p_star)):
        return None
    return found
