"""The earlier shooting solver for periodic orbits, kept in the tests as an independent
cross-check of the collocation continuation (it was `workbench/analysis/orbits.py`).

Periodic orbits of the full nonlinear model by shooting, continued in U.

Unknowns: the initial theta, w, z and the period T, with the phase fixed by q(0) = 0
(the orbit starts at an extremum of pitch); equations: phi_T(x0) = x0, scaled by each
state's swing.  Solved by Newton's method with a forward-difference Jacobian and a
backtracking line search, each evaluation one DOP853 integration over a period (rtol
1e-11).  Floquet multipliers are the eigenvalues of the monodromy matrix, from
the variational equations with the exact Jacobian; the trivial multiplier is the one whose eigenvector is the flow
direction f(x0) (the slow depth mode gives a second multiplier near 1).  An orbit is
stable when all other multipliers lie inside the unit circle.

Orbits are continued from a Hopf point by natural-parameter continuation in U/U0,
started from the normal-form prediction (the drag-extended amplitude equation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.bifurcation.normal_form import HopfNormalForm
from workbench.model.design import Design
from workbench.model.nonlinear import closed_loop

__all__ = ["PeriodicOrbit", "periodic_orbit", "orbit_branch"]


@dataclass(frozen=True)
class PeriodicOrbit:
    """A periodic orbit of the closed loop at one speed.

    Attributes
    ----------
    u_ratio : float
    period : float (s)
    x0 : tuple
        State at q = 0 (theta, w, q, z).
    amplitude : dict
        Half peak-to-peak of theta (deg), w (m/s), z (m) over one period.
    multipliers : tuple of complex
        Floquet multipliers, the trivial one first.
    stable : bool
    converged : bool
    residual : float
        max |phi_T(x0) - x0| scaled by the amplitude.
    """

    u_ratio: float
    period: float
    x0: tuple
    amplitude: dict
    multipliers: tuple
    stable: bool
    converged: bool
    residual: float

    def to_dict(self) -> dict:
        return {"u_ratio": self.u_ratio, "period": self.period, "x0": list(self.x0),
                "amplitude": self.amplitude, "stable": self.stable, "converged": self.converged,
                "multipliers": [{"re": float(m.real), "im": float(m.imag)} for m in self.multipliers],
                "residual": self.residual}


def _flow(cl, x0, T, rtol=1e-11, dense=False):
    from scipy.integrate import solve_ivp

    return solve_ivp(cl.rhs, (0.0, T), x0, method="DOP853", rtol=rtol,
                     atol=[1e-13, 1e-13, 1e-14, 1e-12, 1e-11][:cl.n], dense_output=dense, max_step=T / 40)


def _monodromy(cl, x0, T):
    """Monodromy matrix from the variational equations Phi' = J(x) Phi (exact Jacobian;
    finite differences cannot separate the trivial multiplier 1 from the slow depth
    mode's, about 1e-3 away)."""
    from scipy.integrate import solve_ivp

    n = cl.n

    def rhs(t, y):
        x = y[:n]
        Phi = y[n:].reshape(n, n)
        return np.concatenate([cl.rhs(t, x), (cl.jacobian(x) @ Phi).ravel()])

    y0 = np.concatenate([x0, np.eye(n).ravel()])
    sol = solve_ivp(rhs, (0.0, T), y0, method="DOP853", rtol=1e-11, atol=1e-13, max_step=T / 40)
    return sol.y[n:, -1].reshape(n, n)


def periodic_orbit(design: Design, u_ratio: float, x0, T: float, *, K=None, T_C=None,
                   drag: bool = True, tol: float = 1e-10, max_iter: int = 12) -> PeriodicOrbit:
    """Solve for the periodic orbit near the guess (x0 (n,), period T s): shooting with
    the phase condition q = 0 at the start (n = 4 states, or 5 with integral action)."""
    cl = closed_loop(design, u_ratio, K=K, T_C=T_C, drag=drag)
    x0 = np.asarray(x0, dtype=float)
    n = cl.n
    free = np.array([i for i in range(n) if i != 2])  # q = 0 is the phase condition
    # scale every component by its swing along the guessed trajectory
    guess = _flow(cl, x0, T, dense=True).sol(np.linspace(0, T, 400))
    scale = np.maximum(np.ptp(guess, axis=1) / 2, 1e-12)

    def start_of(y):
        start = np.zeros(n)
        start[free] = y[:-1] * scale[free]
        return start

    def residual(y):
        Tp = y[-1] * T
        if Tp <= 0:
            return np.full(n, 1e3)
        start = start_of(y)
        return (_flow(cl, start, Tp).y[:, -1] - start) / scale

    y = np.concatenate([x0[free] / scale[free], [1.0]])
    # Newton with a forward-difference Jacobian: the slow depth mode puts a Floquet
    # multiplier near 1, which quasi-Newton updates (scipy's hybr) do not resolve.
    F = residual(y)
    for _ in range(max_iter):
        if np.max(np.abs(F)) < tol:
            break
        Jn = np.empty((n, n))
        for j in range(n):
            h = 1e-5 * max(1.0, abs(y[j]))
            e = np.zeros(n)
            e[j] = h
            Jn[:, j] = (residual(y + e) - F) / h
        step = np.linalg.lstsq(Jn, -F, rcond=None)[0]
        lam = 1.0
        while lam > 1e-3:  # backtracking line search
            Fn = residual(y + lam * step)
            if np.max(np.abs(Fn)) < np.max(np.abs(F)):
                break
            lam /= 2
        y, F = y + lam * step, Fn
    xs = start_of(y)
    Tp = float(y[-1] * T)
    res = float(np.max(np.abs(F)))
    # the equilibrium is a trivial 'orbit' of any period: a collapse is no solution
    collapsed = np.max(np.abs(xs)) < 1e-3 * np.max(np.abs(x0))
    ok = bool(res < 1e-7 and not collapsed and Tp > 0)
    # amplitude over one period and monodromy by central differences
    one = _flow(cl, xs, Tp, dense=True)
    tt = np.linspace(0, Tp, 2001)
    xx = one.sol(tt)
    amp = {"theta_deg": float(np.degrees(np.ptp(xx[0])) / 2), "w": float(np.ptp(xx[1]) / 2),
           "z": float(np.ptp(xx[3]) / 2)}
    M = _monodromy(cl, xs, Tp)
    mult, vec = np.linalg.eig(M)
    f0 = cl.rhs(0.0, xs)
    align = np.abs(np.conj(vec).T @ (f0 / np.linalg.norm(f0)))
    k = int(np.argmax(align))
    order = [k] + [i for i in range(n) if i != k]
    mult = mult[order]
    stable = bool(np.all(np.abs(mult[1:]) < 1.0))
    return PeriodicOrbit(u_ratio=float(u_ratio), period=Tp, x0=tuple(xs.tolist()), amplitude=amp,
                         multipliers=tuple(complex(m) for m in mult), stable=stable,
                         converged=ok, residual=res)


def _guess(nf: HopfNormalForm, R: float):
    """A point of the predicted cycle x = 2 R Re(q e^{i phi}) with q-component 0."""
    phi = np.pi / 2 - np.angle(nf.q[2])
    return 2 * R * np.real(nf.q * np.exp(1j * phi))


def orbit_branch(design: Design, nf: HopfNormalForm, u_values, *, K, drag: bool = True,
                 branch: str = "stable") -> list[PeriodicOrbit]:
    """Continue the cycle born at the Hopf point ``nf`` through ``u_values`` (in order
    away from the Hopf point).  ``branch``: "stable" or "unstable" root of the amplitude
    equation for the first guess.  Stops at the first point that does not converge."""
    out: list[PeriodicOrbit] = []
    idx = 0 if branch == "stable" else 1
    for u in u_values:
        R = float(nf.radius(u, drag=drag)[idx])
        if out:  # previous orbit, scaled by the predicted growth of the amplitude
            prev = out[-1]
            R_prev = float(nf.radius(prev.u_ratio, drag=drag)[idx])
            ratio = R / R_prev if np.isfinite(R) and np.isfinite(R_prev) and R_prev > 0 else 1.0
            x0, T = np.array(prev.x0) * ratio, prev.period
        else:
            if not np.isfinite(R):
                break
            x0, T = _guess(nf, R), nf.period
        orb = periodic_orbit(design, u, x0, T, K=K, drag=drag)
        if not orb.converged:
            break
        out.append(orb)
    return out
