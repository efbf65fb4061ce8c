"""The plane servo's describing function and the harmonic-balance estimate of the
rate-limit cycle (issue 25, item 1).

The servo with lag T_a and rate limit R,

    delta' = clip((delta_c - delta) / T_a, -R, R),

driven by delta_c = A sin(omega t) settles to a periodic delta(t).  Its first harmonic
over the input's is the describing function N(A, omega) (complex, no units).  Scaled by
tau = t / T_a, nu = omega T_a and rho = R T_a / A, y = delta / A obeys
y' = clip(sin(nu tau) - y, -rho, rho): N depends on (nu, rho) alone.  Its limits:

- no rate limiting (rho large): N = 1 / (1 + i nu), the lag;
- the rate limit always holding (rho small): a triangle wave a quarter period behind the
  input, N = -i 4 rho / (pi nu) = -i 4 R / (pi A omega).

The rest of the loop is linear near the equilibrium: delta_c = -G(s) delta with
G(s) = K (sI - A(U))^-1 B(U), the rigid plant from the plane angle to the command.  A
cycle of the servo loop of command amplitude A and frequency omega balances the first
harmonic, 1 + N(A, omega) G(i omega) = 0 (the describing-function estimate).  It neglects
the higher harmonics, the plane saturation and every other nonlinearity of the boat: an
estimate to set beside the continued cycle, not a substitute for it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.model.design import Design
from workbench.model.loop import Loop, as_loop
from workbench.model.plant import system_matrices

__all__ = ["servo_describing_function", "RateLimitCycle", "rate_limit_cycles"]


def servo_describing_function(nu, rho, *, periods: int = 8, steps: int = 256) -> np.ndarray:
    """N(nu, rho) of the rate-limited servo (module docstring), on broadcast arrays.

    The scaled servo y' = clip(sin(nu tau) - y, -rho, rho) is stepped from y = 0 over
    ``periods`` periods of the input.  Each step takes the lag's exact solution over the
    step (the input integrated in closed form, e^-h y + Im(e^{i nu tau} (e^{i nu h} -
    e^-h) / (1 + i nu))), and where the rate that implies exceeds rho, moves by rho h
    instead: exact while the limit does not switch, first order in the step where it
    does, and stable for any step (a slow input takes as few steps as a fast one).  The
    first harmonic is taken over the last period.

    Parameters
    ----------
    nu : array_like
        omega T_a (dimensionless), > 0.
    rho : array_like
        R T_a / A (dimensionless), > 0; ``inf`` for no rate limit.
    periods, steps : int
        Periods stepped and steps per period.

    Returns
    -------
    numpy.ndarray of complex
        N, in the broadcast shape of ``nu`` and ``rho``.
    """
    nu, rho = np.broadcast_arrays(np.asarray(nu, dtype=float), np.asarray(rho, dtype=float))
    h = 2 * np.pi / nu / steps
    decay = np.exp(-h)
    gain = (np.exp(1j * nu * h) - decay) / (1.0 + 1j * nu)  # the input's share over a step
    rot = np.exp(1j * nu * h)
    phase = np.ones(nu.shape, dtype=complex)  # e^{i nu tau_k}
    y = np.zeros(nu.shape)
    acc = np.zeros(nu.shape, dtype=complex)
    for k in range(periods * steps):
        if k >= (periods - 1) * steps:  # the last period: y at its uniform samples
            acc += y * np.conj(phase)
        y_lin = decay * y + (phase * gain).imag
        y = y + np.clip(y_lin - y, -rho * h, rho * h)
        phase = phase * rot
    # y ~ Im(N e^{i nu tau}) = (N e^{i nu tau} - conj(N) e^{-i nu tau}) / 2i: the mean of
    # y e^{-i nu tau} over a period is N / 2i
    return 2j * acc / steps


@dataclass(frozen=True)
class RateLimitCycle:
    """One describing-function estimate of a rate-limit cycle at a speed.

    Attributes
    ----------
    u_ratio : float
        U/U0.
    omega : float
        Frequency (rad/s).
    period : float
        2 pi / omega (s).
    command_amplitude : float
        A, the plane command's amplitude (rad).
    plane_amplitude : float
        |N| A, the plane angle's first-harmonic amplitude (rad).
    residual : float
        |1 + N G| at the estimate (the harmonic balance's error).
    """

    u_ratio: float
    omega: float
    period: float
    command_amplitude: float
    plane_amplitude: float
    residual: float

    def to_dict(self) -> dict:
        return {"u_ratio": self.u_ratio, "omega": self.omega, "period": self.period,
                "command_amplitude_deg": float(np.degrees(self.command_amplitude)),
                "plane_amplitude_deg": float(np.degrees(self.plane_amplitude)), "residual": self.residual}


def _G(loop: Loop, u: float, omega: np.ndarray) -> np.ndarray:
    """G(i omega), the transfer from the plane angle to minus the command at U/U0 = u:
    K (i omega I - A)^-1 B of the rigid plant, or with an observer the compensator's
    C_K (i omega I - A_K)^-1 B_K v + D_K v on its inputs v (the measured states, [z_I],
    and the measured plane angle itself, 1)."""
    n = loop.n_gains
    A, B = system_matrices(loop.model, u * loop.design.U0, n)
    K = np.atleast_2d(loop.gains_at_u(u))[-1]
    M = 1j * omega[:, None, None] * np.eye(n) - A
    X = np.linalg.solve(M, np.broadcast_to(B[:, 0], (len(omega), n))[..., None])[..., 0]  # (w, n)
    obs = loop.model.observer
    if obs is None:
        return np.einsum("j,wj->w", K, X)
    from workbench.model.observer import controller_blocks

    A_K, B_K, C_K, D_K = controller_blocks(obs, K, servo=True)
    cols = [X[:, list(obs.measured)]] + ([X[:, 4:5]] if n == 5 else []) + [np.ones((len(omega), 1))]
    v = np.concatenate(cols, axis=1)  # (w, r)
    MK = 1j * omega[:, None, None] * np.eye(4) - A_K
    xi = np.linalg.solve(MK, (v @ B_K.T)[..., None])[..., 0]
    return xi @ C_K + v @ D_K


def _amplitude_for_gain(target: np.ndarray, nu: np.ndarray, R_T_a: float, A_max: float,
                        iterations: int = 40) -> np.ndarray:
    """The command amplitude A at which |N| = target, for each frequency (bisection in
    log rho, all frequencies at once: |N| falls as the rate limit bites, i.e. as rho =
    R T_a / A falls); NaN where no A up to A_max gives it."""
    lo = np.full(nu.shape, np.log(R_T_a / A_max))  # the largest amplitude: |N| smallest
    hi = np.full(nu.shape, np.log(1e4))  # rate limit inactive: |N| = 1 / |1 + i nu|
    n_lo = np.abs(servo_describing_function(nu, np.exp(lo)))
    n_hi = 1.0 / np.abs(1.0 + 1j * nu)
    ok = (target <= n_hi) & (target >= n_lo)
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        big = np.abs(servo_describing_function(nu, np.exp(mid))) > target
        hi = np.where(big, mid, hi)
        lo = np.where(big, lo, mid)
    return np.where(ok, R_T_a / np.exp(0.5 * (lo + hi)), np.nan)


def rate_limit_cycles(design: Design | Loop, u_ratio: float, *, omega_range=(1e-2, 10.0),
                      n_omega: int = 400) -> tuple[RateLimitCycle, ...]:
    """The describing-function estimates of the servo loop's cycles at one speed.

    For each frequency of a grid, the command amplitude A(omega) at which |N G| = 1
    (:func:`_amplitude_for_gain`); where N G then crosses the negative real axis between
    two neighbouring frequencies, the balance 1 + N G = 0 is solved by Newton's method
    (:func:`scipy.optimize.fsolve`, in log omega and log A) to a residual below 1e-8.

    Parameters
    ----------
    design : Design or Loop
        A design with a servo lag and a rate limit.
    u_ratio : float
        U/U0.
    omega_range : (float, float)
        Frequencies searched (rad/s).
    n_omega : int
        Frequencies of the grid (log-spaced).

    Returns
    -------
    tuple of RateLimitCycle
        By command amplitude; empty without a rate limit, or where no balance holds.
    """
    from scipy.optimize import fsolve

    lp = as_loop(design).frozen(u_ratio)
    d = lp.design
    if d.rate_limit is None or d.T_a <= 0:
        return ()
    R, T_a = d.rate_limit, d.T_a
    w = np.geomspace(*omega_range, n_omega)
    G = _G(lp, u_ratio, w)
    A = _amplitude_for_gain(1.0 / np.abs(G), w * T_a, R * T_a, d.delta_sat)
    NG = np.full(n_omega, np.nan + 0j)
    ok = np.isfinite(A)
    NG[ok] = servo_describing_function(w[ok] * T_a, R * T_a / A[ok]) * G[ok]

    def eqs(x):
        wi, Ai = np.exp(np.clip(x, -50.0, 50.0))
        if not (0.5 * omega_range[0] <= wi <= 2 * omega_range[1]) or not (0 < Ai <= 4 * d.delta_sat):
            return [1e3, 1e3]  # outside the box (G is singular at omega = 0: the depth integrator)
        v = 1.0 + servo_describing_function(wi * T_a, R * T_a / Ai)[()] * _G(lp, u_ratio, np.array([wi]))[0]
        return [v.real, v.imag]

    found: list[RateLimitCycle] = []
    for i in range(n_omega - 1):
        a, b = NG[i], NG[i + 1]
        if not (np.isfinite(a) and np.isfinite(b)) or np.sign(a.imag) == np.sign(b.imag) or a.real > 0:
            continue
        t = a.imag / (a.imag - b.imag)
        guess = [(1 - t) * np.log(w[i]) + t * np.log(w[i + 1]), (1 - t) * np.log(A[i]) + t * np.log(A[i + 1])]
        x, _, ier, _ = fsolve(eqs, guess, full_output=True, xtol=1e-12)
        res = float(np.hypot(*eqs(x)))
        wi, Ai = np.exp(x)
        if ier != 1 or res > 1e-8 or not (omega_range[0] <= wi <= omega_range[1]) or Ai > d.delta_sat:
            continue
        if any(abs(wi - c.omega) < 1e-6 * wi and abs(Ai - c.command_amplitude) < 1e-6 * Ai for c in found):
            continue
        Nv = servo_describing_function(wi * T_a, R * T_a / Ai)[()]
        found.append(RateLimitCycle(u_ratio=float(u_ratio), omega=float(wi), period=float(2 * np.pi / wi),
                                    command_amplitude=float(Ai), plane_amplitude=float(abs(Nv) * Ai),
                                    residual=res))
    return tuple(sorted(found, key=lambda c: c.command_amplitude))
