"""Trim (Section 5.3): x_GB != 0, linearisation about the pitched equilibrium.

With the centre of gravity ahead of or behind the centre of buoyancy (x_GB = x_G - x_B
!= 0) the static moment -x_GB W cos(theta) pitches the vehicle.  At the design speed
the trim equilibrium (eqns 56-60) has theta0 != 0, w0 = U0 tan(theta0) (level flight
path), q0 = 0, z0 = 0, and a steady plane angle delta0 balancing heave force and
pitch moment, cross-flow drag included.  The gains are placed on the linearisation
about that equilibrium (its A and B carry the tan(theta0) and drag terms of the
paper's Section 5.3), and the feedforward k0 of eqn (61) holds the equilibrium:
delta = -K x + k0 with k0 = delta_sat artanh(delta0 / delta_sat) + K x0.

At another speed U the same gains and k0 give another equilibrium x_e(U) (found by
Newton's method, continued along U); the closed loop is linearised there (the full
model's exact Jacobian, drag included) and its eigenvalues decide stability.  The
polynomial structure of the level case is lost (tan(theta_e(U)) terms), so crossings
are found as in the brute-force check: where the number of unstable eigenvalues
changes along a dense grid in U/U0 (by 1: a real eigenvalue, pitchfork; by 2: a pair,
Hopf), located by bisection.  Where the equilibrium branch connected to the trim
at U0 ends, the stern-plane-reversal pitchfork of the level case has become a fold
(the trim breaks its symmetry: an imperfect pitchfork), reported as kind "fold".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.errors import InputError
from workbench.model.control_law import ackermann_gains, desired_coefficients
from workbench.model.design import Design
from workbench.model.dynamics import reduced_model
from workbench.model.nonlinear import ClosedLoop
from workbench.model.plant import with_integral_state
from workbench.numerics.roots import bisect_change

__all__ = ["Trim", "trim", "trim_crossings", "trim_map", "TrimMap"]


@dataclass(frozen=True)
class Trim:
    """The trim equilibrium at U0 and the gains designed about it."""

    theta0: float
    w0: float
    delta0: float
    k0: float
    K: tuple
    A: np.ndarray
    B: np.ndarray
    z_I0: float | None = None  # integral action: the integral state holding the trim (m s)

    def text(self) -> str:
        """The trim equilibrium and its feedforward (or integral state) in one line."""
        held = f"z_I0 = {self.z_I0:.4g} m s" if self.z_I0 is not None else f"k0 = {self.k0:.4f} rad"
        return (f"theta0 = {np.degrees(self.theta0):.3f} deg, w0 = {self.w0:.4g} m/s, "
                f"delta0 = {np.degrees(self.delta0):.3f} deg, {held}")

    def to_dict(self) -> dict:
        out = {"theta0_deg": float(np.degrees(self.theta0)), "w0": self.w0,
               "delta0_deg": float(np.degrees(self.delta0)), "k0": self.k0, "K": list(self.K)}
        if self.z_I0 is not None:
            out["z_I0"] = self.z_I0
        return out


def _cl(design: Design, U: float, K, k0: float) -> ClosedLoop:
    return ClosedLoop(design=design, model=reduced_model(design, allow_trim=True), U=U,
                      K=tuple(float(k) for k in K), drag=design.C_D > 0, k0=k0)


def _open_loop(design, U, x, delta):
    """f(x) of the plant (no feedback), drag included, with the plane angle fixed at
    ``delta`` (rad): the closed loop with K = 0 and k0 = delta_sat artanh(delta/delta_sat)."""
    s = design.delta_sat
    k0 = s * np.arctanh(np.clip(delta / s, -1 + 1e-15, 1 - 1e-15))
    return _cl(design, U, np.zeros(4), k0).rhs(0.0, x)


def trim(design: Design, T_C: float | None = None) -> Trim:
    """Trim equilibrium at U0 (eqns 56-60), gains about it and the feedforward (eqn 61).

    With integral action on depth (five states) the integral state holds the trim plane
    angle instead of a feedforward: k0 = 0 and the equilibrium has z = 0 and z_I = z_I0,
    the five poles placed about it at -1/T_C.

    Parameters
    ----------
    design : Design
        A design with x_GB != 0 (the trim offset, m).
    T_C : float, optional
        T_C' of the placement about the equilibrium (default the design's).

    Returns
    -------
    Trim
        theta0 (rad), w0 (m/s) and the plane angle delta0 (rad) at trim, the gains about it
        with their A, B, and the feedforward k0 (rad) or the integral state z_I0 (m s).
    """
    from scipy.optimize import fsolve

    if design.observer is not None:
        raise InputError("the trimmed analysis (Section 5.3) feeds back the states "
                         "themselves, not an observer's estimates: remove [observer]",
                         source=design.source_of("observer"), key="observer",
                         value=design.observer.type)
    if design.servo:
        raise InputError("the trimmed analysis (Section 5.3) does not take a plane servo: set "
                         "actuator.time_constant = 0", source=design.source_of("actuator.time_constant"),
                         key="actuator.time_constant", value=design.T_a)
    U0 = design.U0
    s = design.delta_sat
    n = design.n_gains

    def eqs(y):
        th, d = y
        x = np.array([th, U0 * np.tan(th), 0.0, 0.0])
        f = _open_loop(design, U0, x, d)
        return [f[1], f[2]]

    sol, info, ier, msg = fsolve(eqs, [0.0, 0.0], full_output=True, xtol=1e-10)
    th0, d0 = sol
    resid = np.max(np.abs(eqs(sol)))
    if resid > 1e-10 or abs(th0) > np.radians(45) or abs(d0) >= s:
        raise InputError(f"no trim equilibrium within +-45 deg pitch and the plane limits "
                         f"({msg.strip()})", key="x_GB", value=design.x_GB)
    x0 = np.array([th0, U0 * np.tan(th0), 0.0, 0.0])
    # linearisation about the trim: A = df/dx, B = df/d(delta) (plane angle, unsaturated)
    model = reduced_model(design, allow_trim=True)
    k_ff = s * np.arctanh(d0 / s)
    cl0 = _cl(design, U0, np.zeros(4), k_ff)
    A = cl0.jacobian(x0)
    h = 1e-7
    B = (_open_loop(design, U0, x0, d0 + h) - _open_loop(design, U0, x0, d0 - h)) / (2 * h)
    # B is per unit of the (saturated) plane angle; the gains act on the commanded
    # angle, whose effect is smaller by d delta'/d delta = 1 - tanh^2 at the trim
    B = B * (1 - np.tanh(k_ff / s) ** 2)
    if n == 5:  # the integral of the depth error, z_I' = z
        A, B = with_integral_state(A, B)
    T = design.T_C if T_C is None else T_C
    lqr = getattr(design, "lqr", None)
    if lqr is not None:  # the design's own LQR, about the trimmed equilibrium
        from workbench.model.control_law import riccati_gains

        K = riccati_gains(A, B, lqr.Q, lqr.R * (T / design.T_C) ** 4, U0=U0)
    else:
        K = ackermann_gains(A, B, desired_coefficients(T, U0, model.L, n))
    if n == 5:  # delta = -K x with z_I = z_I0 gives the trim angle: no feedforward
        zI0 = -(k_ff + K[:4] @ x0) / K[4]
        x0 = np.append(x0, zI0)
        k0 = 0.0
    else:
        k0 = k_ff + K @ x0
    return Trim(theta0=float(th0), w0=float(x0[1]), delta0=float(d0), k0=float(k0),
                K=tuple(float(k) for k in K), A=A, B=B[:, None],
                z_I0=float(x0[4]) if n == 5 else None)


def _free(n: int) -> int:
    """The state the equilibrium leaves free: z (four states) or z_I (five; z = 0)."""
    return 3 if n == 4 else 4


def _equilibrium(design, U, K, k0, guess):
    """Closed-loop equilibrium at speed U: q = 0, w = U tan(theta), w_dot = q_dot = 0,
    and z (four states) or z_I (with integral action, z = 0) where it holds."""
    from scipy.optimize import fsolve

    cl = _cl(design, U, K, k0)
    n = cl.n
    j = _free(n)

    def state(y):
        x = np.zeros(n)
        x[0], x[1], x[j] = y[0], U * np.tan(y[0]), y[1]
        return x

    def eqs(y):
        f = cl.rhs(0.0, state(y))
        return [f[1], f[2]]

    sol, info, ier, _ = fsolve(eqs, guess, full_output=True, xtol=1e-10)
    x = state(sol)
    ok = np.max(np.abs(eqs(sol))) < 1e-10 and abs(sol[0]) < np.radians(80)
    return x, cl, ok


def _n_unstable(design, U, K, k0, guess):
    x, cl, ok = _equilibrium(design, U, K, k0, guess)
    if not ok:
        return None, guess
    ev = np.linalg.eigvals(cl.jacobian(x))
    return int(np.sum(ev.real > 0)), np.array([x[0], x[_free(cl.n)]])


def trim_crossings(design: Design, tr: Trim, u_grid=None):
    """Crossings along U/U0 of the trimmed closed loop.

    Parameters
    ----------
    design : Design
        The trimmed design.
    tr : Trim
        Its trim (:func:`trim`).
    u_grid : array_like, optional
        The U/U0 grid the eigenvalues are sampled on (default 160 points over the design's range).

    Returns
    -------
    list of (float, str)
        (U/U0, "pitchfork" or "hopf") of each crossing, located by bisection.
    """
    lo, hi = design.u_ratio_range
    u = np.linspace(lo, hi, 160) if u_grid is None else np.asarray(u_grid)
    # continue the equilibrium from U0 outwards
    i0 = int(np.argmin(np.abs(u - 1.0)))
    N = [None] * len(u)
    guesses = [None] * len(u)
    start = np.array([tr.theta0, 0.0 if tr.z_I0 is None else tr.z_I0])
    for order in (range(i0, len(u)), range(i0, -1, -1)):
        g = start
        for i in order:
            n, g2 = _n_unstable(design, u[i] * design.U0, tr.K, tr.k0, g)
            N[i], guesses[i] = n, g2
            if n is not None:
                g = g2

    def bisect_on(a, b, g, same):
        """Bisect in u between a (count known, guess g) and b, continuing the
        equilibrium's guess along the side of a; ``same(count)`` is True on a's side."""
        state = {"g": g}

        def on_a_side(m):
            nm, gm = _n_unstable(design, float(m) * design.U0, tr.K, tr.k0, state["g"])
            if same(nm):
                state["g"] = gm
                return True
            return False

        a, b = bisect_change(on_a_side, a, b, steps=40, rtol=0.0)
        return 0.5 * float(a + b)

    out = []
    for i in range(len(u) - 1):
        if (N[i] is None) != (N[i + 1] is None):
            # the equilibrium branch from U0 ends: a fold (with trim, the stern-plane
            # reversal pitchfork is imperfect and becomes a limit point)
            k = i if N[i] is not None else i + 1
            out.append((bisect_on(u[k], u[i + 1 if k == i else i], guesses[k], lambda nm: nm is not None), "fold"))
            continue
        if N[i] is None or N[i + 1] is None or N[i] == N[i + 1]:
            continue
        na = N[i]
        # a lost equilibrium (None) midway counts as the far side
        where = bisect_on(u[i], u[i + 1], guesses[i], lambda nm, na=na: nm == na)
        kind = {1: "pitchfork", 2: "hopf"}.get(abs(N[i + 1] - N[i]), "multiple")
        out.append((where, kind))
    return out, list(zip(u.tolist(), N, strict=True))


@dataclass(frozen=True)
class TrimMap:
    """Crossing points of trimmed designs over T_C' (the paper's Fig. 15)."""

    design: Design
    x_GB: tuple
    points: dict
    trims: dict

    def to_dict(self) -> dict:
        return {"design": self.design.to_dict(), "x_GB": list(self.x_GB),
                "trim": {str(k): v for k, v in self.trims.items()},
                "points": {str(k): [{"T_C": T, "u_ratio": u, "kind": kd} for T, u, kd in v]
                           for k, v in self.points.items()}}

    def text(self) -> str:
        """Per x_GB: the trim at U0 and how many crossing points of each kind."""
        lines = []
        for xg in self.x_GB:
            t = self.trims[xg]
            pts = self.points[xg]
            kinds = {k: sum(1 for _, _, kk in pts if kk == k) for k in ("fold", "pitchfork", "hopf")}
            held = f"z_I0 = {t['z_I0']:.4g} m s" if "z_I0" in t else f"k0 = {t.get('k0', 0.0):.4f} rad"
            trim_s = (f"theta0 = {t['theta0_deg']:.3f} deg, delta0 = {t['delta0_deg']:.3f} deg, {held}"
                      if "theta0_deg" in t else t.get("error", ""))
            lines.append(f"  x_GB = {xg:g} m: {trim_s}; crossing points: " +
                         ", ".join(f"{n} {k}" for k, n in kinds.items()))
        return "\n".join(lines)

    def plot(self, ax=None):
        from workbench.presentation import plots

        return plots.ResultPlot.of(plots.plot_trim_map(self, ax=ax))


def trim_map(design: Design, x_GB_values, *, levels: int = 24, n_u: int = 120) -> TrimMap:
    """Crossings of the trimmed closed loop for several trim offsets over T_C' (the paper's Fig. 15).

    Parameters
    ----------
    design : Design
        The design.
    x_GB_values : sequence of float
        Trim offsets x_G - x_B (m).
    levels : int
        T_C' levels over the design's map range.
    n_u : int
        Speeds per level.

    Returns
    -------
    TrimMap
        The crossing points of each offset.
    """
    T = np.linspace(*design.T_C_range, levels)
    points, trims = {}, {}
    for xg in x_GB_values:
        d = design.with_(x_GB=xg)
        pts = []
        for t in T:
            try:
                tr = trim(d, t)
            except (InputError, np.linalg.LinAlgError):
                continue
            cr, _ = trim_crossings(d, tr, np.linspace(*design.u_ratio_range, n_u))
            pts += [(float(t), float(u), k) for u, k in cr]
        points[xg] = pts
        try:
            trims[xg] = trim(d).to_dict()
        except InputError as exc:
            trims[xg] = {"error": str(exc)}
    return TrimMap(design=design, x_GB=tuple(x_GB_values), points=points, trims=trims)
