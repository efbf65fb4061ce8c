"""Branches of limit cycles of a design, from every Hopf point, through their folds.

The engine is :mod:`.collocation` (orthogonal collocation and pseudo-arclength
continuation in U/U0) on the full nonlinear model of :mod:`workbench.vectorfield`.
From each Hopf crossing at the design's T_C' (exact, :mod:`.crossings`) one branch is
followed until its pitch amplitude reaches ``max_amplitude_deg`` (60 deg by default),
it leaves the U/U0 window, it returns to the equilibrium at another Hopf point (a
bridge: that Hopf point then starts no branch of its own), its period grows without
bound, or the engine stops; ``end`` says which.  Each point carries its period, its
amplitudes (half peak-to-peak over one period), its Floquet multipliers (the trivial
one first) and whether it is stable: all non-trivial multipliers inside the unit
circle.  A stable cycle is what a simulation settles on; an unstable one bounds the
basin of the level flight (near a subcritical boundary, the disturbance a boat
survives).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench._checks import (
    T_C_PRIME,
    U_RATIO,
    checked,
    design_or_loop,
    flag,
    gains,
    is_design,
    optional,
    real,
    real_range,
)
from workbench.linear.crossings import find_crossings
from workbench.model.design import Design
from workbench.numerics.collocation import Orbit
from workbench.numerics.continuation import ContinuationSettings, continue_from_hopf, orbit_at

__all__ = ["CyclePoint", "CycleBranch", "CycleBranches", "cycle_branches", "cycle_branches_in_T_C",
           "hopf_points_in_T_C"]


def _amplitude(orbit: Orbit) -> dict:
    hs = orbit.half_swing(400)
    return {"theta_deg": float(np.degrees(hs[0])), "w": float(hs[1]), "z": float(hs[3])}


@dataclass(frozen=True)
class CyclePoint:
    """One periodic orbit: U/U0, period (s), amplitudes, multipliers, stability."""

    u_ratio: float
    period: float
    amplitude: dict
    stable: bool
    multipliers: tuple
    multipliers_accurate: bool = True
    x0: tuple = ()  # the state at the start of the period (theta, w, q, z)
    T_C: float | None = None  # T_C' of the cycle (branches continued in T_C')

    def to_dict(self) -> dict:
        def num(v):
            return float(v) if np.isfinite(v) else None  # strict JSON: no inf

        out = {"u_ratio": self.u_ratio, "period": self.period, "amplitude": self.amplitude,
               "stable": self.stable, "multipliers_accurate": self.multipliers_accurate,
               "x0": [float(v) for v in self.x0],
               "multipliers": [{"re": num(m.real), "im": num(m.imag)} for m in self.multipliers]}
        if self.T_C is not None:
            out["T_C"] = self.T_C
        return out

    def parameter(self, name: str) -> float:
        return self.T_C if name == "T_C" else self.u_ratio


@dataclass(frozen=True)
class CycleBranch:
    """The cycles born at one Hopf point, in continuation order."""

    hopf_u_ratio: float
    hopf_omega: float
    points: tuple
    special: tuple  # (kind, CyclePoint)
    end: str
    _orbits: tuple = ()  # the collocation orbits behind the points (for corrections)
    _field: object = None
    _scale: np.ndarray = None
    hopf_T_C: float | None = None  # branches continued in T_C': the Hopf point's T_C'
    parameter: str = "u_ratio"
    #: where the branch's cycle shrinks onto an equilibrium other than the one it left
    #: (its end "hopf: the cycle shrinks onto the equilibrium ..."): that equilibrium's
    #: Hopf point, {"x": states, parameter: value, "omega": rad/s}
    end_equilibrium: dict | None = None

    def at(self, value: float) -> list:
        """Every cycle of the branch at exactly ``value`` of its parameter (U/U0, or T_C'
        for a branch continued in T_C'; one per time the branch passes it, in
        continuation order), corrected by Newton's method.

        Where the collocation multipliers are not accurate (the trivial one further than
        1e-3 from 1: a Jacobian the mesh does not resolve, such as a rate limit's corners)
        they are recomputed by shooting (:func:`~workbench.numerics.shooting.shooting_multipliers`),
        and the stability comes from those."""
        return [self._wrap(o, mu, st, acc) for o, mu, st, acc in self._orbits_at(value)]

    def _orbits_at(self, value: float) -> list:
        """(orbit, multipliers, stable, accurate) of every cycle at ``value`` (:meth:`at`)."""
        from workbench.numerics.shooting import shooting_multipliers

        u = np.array([p.parameter(self.parameter) for p in self.points])
        out = []
        for k in np.nonzero(np.diff(np.sign(u - value)) != 0)[0]:
            near = k if abs(u[k] - value) <= abs(u[k + 1] - value) else k + 1
            r = orbit_at(self._field, self._orbits[near], value, scale=self._scale)
            if r is None:
                continue
            o, mu, st = r
            accurate = bool(abs(mu[0] - 1) < 1e-3)
            if not accurate and self.parameter == "u_ratio":
                mu_s, closure = shooting_multipliers(self._field, o.sample(1)[:, 0], o.T, o.p, rtol=1e-9)
                if abs(mu_s[0] - 1) < 1e-3 and closure < 1e-3:
                    mu, accurate = mu_s, True
                    st = bool(np.all(np.abs(mu_s[1:]) < 1.0))
            out.append((o, mu, st, accurate))
        return out

    def _wrap(self, o, mu, st, accurate):
        if self.parameter == "T_C":
            return _point(o, mu, st, accurate, u_ratio=self.hopf_u_ratio, T_C=float(o.p))
        return _point(o, mu, st, accurate)

    def to_dict(self) -> dict:
        hopf = {"u_ratio": self.hopf_u_ratio, "omega": self.hopf_omega}
        if self.hopf_T_C is not None:
            hopf["T_C"] = self.hopf_T_C

        def special(k, p):
            out = {"kind": k, "u_ratio": p.u_ratio, "period": p.period, "amplitude": p.amplitude,
                   "stable_after": p.stable}
            if p.T_C is not None:
                out["T_C"] = p.T_C
            return out

        out = {"hopf": hopf, "points": [p.to_dict() for p in self.points],
               "special": [special(k, p) for k, p in self.special], "end": self.end}
        if self.end_equilibrium is not None:
            out["end_equilibrium"] = self.end_equilibrium
        return out

    def arrays(self) -> dict:
        """u_ratio (or T_C for a branch in T_C': ``parameter``), theta_deg, period and
        stable as arrays (for plots and tests)."""
        return {"u_ratio": np.array([p.u_ratio for p in self.points]),
                "T_C": np.array([np.nan if p.T_C is None else p.T_C for p in self.points]),
                "parameter": np.array([p.parameter(self.parameter) for p in self.points]),
                "theta_deg": np.array([p.amplitude["theta_deg"] for p in self.points]),
                "period": np.array([p.period for p in self.points]),
                "stable": np.array([p.stable for p in self.points])}


@dataclass(frozen=True)
class CycleBranches:
    """All branches of a design at one T_C'."""

    design: Design
    T_C: float | None
    drag: bool
    branches: tuple
    max_amplitude_deg: float
    parameter: str = "u_ratio"  # or "T_C": continued in T_C' at the fixed U/U0 u_ratio
    u_ratio: float | None = None
    #: a design with a servo rate limit: the smoothing, the continued cycles at U0 and the
    #: describing-function estimates there (:func:`_rate_limit_summary`)
    rate_limit: dict | None = None

    def to_dict(self) -> dict:
        out = {"design": self.design.to_dict(), "T_C": self.T_C, "drag": self.drag,
               "max_amplitude_deg": self.max_amplitude_deg,
               "branches": [b.to_dict() for b in self.branches],
               "units": "u_ratio U/U0; period s; theta_deg deg; w m/s; z m; omega rad/s",
               "parameter": self.parameter}
        if self.parameter == "T_C":
            out["u_ratio"] = self.u_ratio
        if self.rate_limit is not None:
            out["rate_limit"] = self.rate_limit
        return out

    @property
    def where(self) -> str:
        """Where the branches are: "T_C' = 4.75" or "U/U0 = 0.9, along T_C'"."""
        return f"U/U0 = {self.u_ratio:g}, along T_C'" if self.parameter == "T_C" else f"T_C' = {self.T_C:g}"

    def text(self) -> str:
        name = "T_C'" if self.parameter == "T_C" else "U/U0"
        lines = [f"{self.design.name}: limit cycles at {self.where}"
                 f" ({'with' if self.drag else 'without'} cross-flow drag)"]
        for b in self.branches:
            a = b.arrays()
            at = b.hopf_T_C if self.parameter == "T_C" else b.hopf_u_ratio
            lines.append(f"  from the Hopf point at {name} = {at:.5f} (omega {b.hopf_omega:.4f} rad/s):"
                         f" {len(b.points)} cycles, {name} {a['parameter'].min():.4f}-{a['parameter'].max():.4f}, "
                         f"pitch up to {a['theta_deg'].max():.1f} deg; "
                         f"{'stable' if a['stable'][0] else 'unstable'} near the Hopf point")
            for k, p in b.special:
                lines.append(f"    {k} at {name} = {p.parameter(self.parameter):.6f}: pitch "
                             f"{p.amplitude['theta_deg']:.2f} deg, period {p.period:.2f} s")
            lines.append(f"    end: {b.end}")
        if not self.branches:
            lines.append("  no Hopf point in the window")
        if self.rate_limit is not None:
            lines += _rate_limit_lines(self.rate_limit)
        return "\n".join(lines)

    def plot(self, ax=None):
        """Pitch amplitude against U/U0, stable solid, unstable dashed (a ResultPlot)."""
        from workbench.presentation import plots

        return plots.ResultPlot.of(plots.plot_cycle_branches(self, ax=ax))


def _point(orbit: Orbit, mu, stable: bool, accurate: bool = True, *, u_ratio=None, T_C=None) -> CyclePoint:
    return CyclePoint(u_ratio=float(orbit.p if u_ratio is None else u_ratio), period=float(orbit.T),
                      amplitude=_amplitude(orbit), stable=bool(stable), multipliers=tuple(complex(m) for m in mu),
                      multipliers_accurate=bool(accurate),
                      x0=tuple(float(v) for v in orbit.sample(1)[:, 0]), T_C=T_C)


def _state_scale(design, omega: float, n: int) -> np.ndarray:
    """Typical swings of the states on a cycle of frequency omega (rad/s): theta
    (rad), w (m/s), q (rad/s), z (m), with integral action z_I (m s), and with a
    servo the plane angle (rad), and with an observer its estimates (each as its state)."""
    sc = [0.15, 0.1 * design.U0, 0.15 * omega, 10 * design.U0 / omega, 10 * design.U0 / omega**2]
    ng = design.n_gains if n > design.n_gains else n
    est = sc[:4] if design.observer is not None and n >= ng + 4 else []
    return np.array(sc[:ng] + [0.05] * (n - ng - len(est)) + est)


@checked(design=design_or_loop, T_C=optional(T_C_PRIME), drag=flag,
         max_amplitude_deg=real(0.0, 89.0, lo_open=True, unit='deg'), K=optional(gains()))
def cycle_branches(design: Design, T_C: float | None = None, *, drag: bool = True,
                   max_amplitude_deg: float = 60.0, settings: ContinuationSettings | None = None,
                   K=None, hopf_filter=None) -> CycleBranches:
    """Continue the limit cycles from every Hopf point of the design at T_C'.

    Parameters
    ----------
    design : Design
        The design.
    T_C : float, optional
        T_C' of the design's controller family (default: the design's own gains).
    drag : bool
        Keep the cross-flow drag (the full model).
    max_amplitude_deg : float
        A branch ends when its pitch amplitude (half peak-to-peak, deg) exceeds this.
    settings : ContinuationSettings, optional
        Mesh, tolerances and step control of the continuation.
    K : array_like, optional
        Explicit gains (SI).
    hopf_filter : callable(Crossing) -> bool, optional
        Start branches only from the Hopf crossings it accepts.

    Returns
    -------
    CycleBranches
        One branch per Hopf point, through its folds, with Floquet multipliers and stability.
    """
    from workbench.model.loop import as_loop
    from workbench.model.vectorfield import dive_plane_field

    lp = as_loop(design, T_C, K)  # a schedule's field flies the gains of each speed
    design = lp.design
    cs = find_crossings(lp)
    field = dive_plane_field(lp, drag=drag)
    if settings is None and field.rate_limit is not None:
        settings = ContinuationSettings(ntst=RATE_LIMIT_NTST)
    hopf = [c for c in cs.crossings if c.kind == "hopf" and c.omega > 0]
    starts = [c for c in hopf if hopf_filter is None or hopf_filter(c)]
    reached: list[float] = []
    limit = np.radians(max_amplitude_deg)
    out = []
    for c in starts:
        if any(abs(c.u_ratio - r) < 1e-6 for r in reached):
            continue  # the end of an earlier branch (a bridge)
        scale = _state_scale(design, c.omega, field.n)
        others = [h.u_ratio for h in hopf if h is not c]
        run = continue_from_hopf(field, c.u_ratio, c.omega, scale=scale, settings=settings,
                                 p_range=cs.u_ratio_range, other_hopf=others,
                                 stop_amplitude=lambda o: o.half_swing(200)[0] > limit)
        if run.bridge is not None:  # not where its cycle shrinks onto another equilibrium
            reached.append(run.bridge)
        pts = tuple(_point(o, mu, st, ac) for o, mu, st, ac in
                    zip(run.orbits, run.multipliers, run.stable, run.accurate, strict=True))
        special = tuple((sp_.kind, _point(sp_.orbit, sp_.multipliers, run.stable[min(sp_.index + 1, len(pts) - 1)]))
                        for sp_ in run.special)
        out.append(CycleBranch(hopf_u_ratio=c.u_ratio, hopf_omega=c.omega, points=pts, special=special,
                               end=_end(run, "U/U0"), _orbits=tuple(run.orbits), _field=field, _scale=scale,
                               end_equilibrium=_end_equilibrium(run, "u_ratio")))
    return CycleBranches(design=design, T_C=cs.T_C, drag=drag, branches=tuple(out),
                         max_amplitude_deg=max_amplitude_deg,
                         rate_limit=_rate_limit_summary(lp, field, out, cs) if field.rate_limit else None)


def _end(run, name: str) -> str:
    """The branch's end in the model's words where it returns to level flight at another
    Hopf point (``run.bridge``) or its cycle shrank onto another equilibrium
    (``run.onto``; the engine says x and p); otherwise the engine's."""
    if run.bridge is not None:
        return f"hopf: the branch returns to level flight at its Hopf point {name} = {run.bridge:.6f}"
    if run.onto is None:
        return run.end
    x, p, omega = run.onto
    where = ("level flight" if np.max(np.abs(x[:4])) < 1e-9 else
             f"the equilibrium at pitch {np.degrees(x[0]):.4g} deg, depth offset {x[3]:.4g} m")
    return f"hopf: the cycle shrinks onto {where} at its Hopf point {name} = {p:.6f} (omega {omega:.4f} rad/s)"


def _end_equilibrium(run, parameter: str) -> dict | None:
    """The equilibrium and Hopf point a branch's cycle shrank onto (``run.onto``), for
    :attr:`CycleBranch.end_equilibrium`; None where it ended otherwise."""
    if run.onto is None:
        return None
    x, p, omega = run.onto
    return {"x": [float(v) for v in x], parameter: float(p), "omega": float(omega)}


#: The collocation mesh of a branch with a servo rate limit: its corners need finer
#: intervals than the default NTST 24 (checked on the 0.1 deg/s example of the tests:
#: NTST 24 stops at pitch 10 deg, NTST 80 follows the branch to the 20 deg cycle that
#: simulations settle on).
RATE_LIMIT_NTST = 80


def _swings(field, orbit: Orbit) -> tuple[float, float]:
    """Half swings (rad) of the plane command and of the plane angle over an orbit."""
    X = orbit.sample(400)
    ng = field.n_gains
    dc = field.delta_sat * np.tanh((field.k0 - np.tensordot(field.K, X[:ng], axes=(0, 0))) / field.delta_sat)
    return float(0.5 * np.ptp(dc)), float(0.5 * np.ptp(X[ng]))


def _rate_limit_summary(lp, field, branches: list, cs) -> dict:
    """The rate limit's smoothing, the continued cycles at U0 (their stability by shooting
    where collocation's multipliers are not accurate) and the describing-function
    estimates at U0 (:mod:`.describing`), for ``cycles`` to print side by side."""
    from workbench.bifurcation.describing import rate_limit_cycles

    R, eps = field.rate_limit, field.rate_width
    stable_at_U0 = any(a < 1.0 < b for a, b in cs.stable_ranges)
    continued = []
    for k, b in enumerate(branches):
        for o, _mu, st, acc in b._orbits_at(1.0):
            dc, dp = _swings(field, o)
            continued.append({"branch": k, "period": float(o.T),
                              "theta_deg": float(np.degrees(o.half_swing(400)[0])),
                              "command_amplitude_deg": float(np.degrees(dc)),
                              "plane_amplitude_deg": float(np.degrees(dp)),
                              "stable": bool(st), "multipliers_accurate": bool(acc)})
    return {"rate_limit_deg_s": float(np.degrees(R)), "smoothing_width_deg_s": float(np.degrees(eps)),
            "smoothing_bound_deg_s": float(np.degrees(eps * np.log(2) / 2)),
            "equilibrium_stable_at_U0": stable_at_U0, "continued_at_U0": continued,
            "describing_function_at_U0": [c.to_dict() for c in rate_limit_cycles(lp, 1.0)]}


def _rate_limit_lines(r: dict) -> list[str]:
    """The text of :func:`_rate_limit_summary`."""
    lines = [f"  rate limit {r['rate_limit_deg_s']:.4g} deg/s: continued with a smooth clip of width "
             f"{r['smoothing_width_deg_s']:.3g} deg/s (its rate within {r['smoothing_bound_deg_s']:.3g} deg/s "
             "of the exact clip); simulations clip exactly"]
    for c in r["continued_at_U0"]:
        lines.append(f"    continued cycle at U0 (branch {c['branch'] + 1}): period {c['period']:.2f} s, plane command "
                     f"{c['command_amplitude_deg']:.3g} deg, plane {c['plane_amplitude_deg']:.3g} deg, pitch "
                     f"{c['theta_deg']:.3g} deg, {'stable' if c['stable'] else 'unstable'}")
    for c in r["describing_function_at_U0"]:
        lines.append(f"    describing function at U0 (servo's rate limit alone, the boat linear): period "
                     f"{c['period']:.2f} s, plane command {c['command_amplitude_deg']:.3g} deg, plane "
                     f"{c['plane_amplitude_deg']:.3g} deg")
    if not r["continued_at_U0"] and not r["describing_function_at_U0"]:
        lines.append("    no cycle at U0, continued or by the describing function")
    return lines


def hopf_points_in_T_C(design: Design, u_ratio: float, T_C_range: tuple[float, float] | None = None,
                       n_grid: int = 800) -> list[tuple[float, float]]:
    """Every Hopf crossing along T_C' at a fixed U/U0.

    H = Delta_(n-1) (the Hopf condition) is evaluated from the exact c_i on a geometric
    grid of T_C' (the family's gains are smooth in T_C'); each sign change with
    omega^2 > 0 (``hopf_omega2``) is solved by Brent's method to 1e-13 relative.

    Parameters
    ----------
    design : Design
        The design.
    u_ratio : float
        The fixed U/U0.
    T_C_range : (lo, hi), optional
        The T_C' window (default: the design's map range).
    n_grid : int
        Points of the geometric grid.

    Returns
    -------
    list of (float, float)
        (T_C', omega in rad/s) of each Hopf point.
    """
    from scipy.optimize import brentq

    from workbench.linear.charpoly import hopf_omega2, hurwitz_values, loop_coefficients, peval
    from workbench.model.control_law import family_gains
    from workbench.model.dynamics import reduced_model

    model = reduced_model(design)
    lo, hi = T_C_range or design.T_C_range

    def coeffs(T):  # c_0..c_(n-1) at u_ratio, one column per T_C' (n: the loop's states)
        c = loop_coefficients(model, family_gains(design, np.atleast_1d(T)))[0]
        return peval(c, u_ratio)[:, :-1].T
    n = design.n_states

    def H(T):  # Delta_(n-1), the Hopf condition, from the values c_i
        return hurwitz_values(coeffs(T), n - 1)

    T = np.geomspace(lo, hi, n_grid)
    h = np.sign(H(T))
    out = []
    for i in np.nonzero(h[:-1] * h[1:] < 0)[0]:
        t = brentq(lambda x: float(H(x)[0]), T[i], T[i + 1], xtol=1e-14, rtol=1e-13)
        w2 = float(hopf_omega2(coeffs(t))[0])
        if w2 > 0:
            out.append((float(t), float(np.sqrt(w2))))
    return out


@checked(design=is_design, u_ratio=U_RATIO, drag=flag, max_amplitude_deg=real(0.0, 89.0, lo_open=True, unit='deg'),
         T_C_range=optional(real_range(0.01, 1.0e4, "T_C'")))
def cycle_branches_in_T_C(design: Design, u_ratio: float, *, drag: bool = True, max_amplitude_deg: float = 60.0,
                          settings: ContinuationSettings | None = None,
                          T_C_range: tuple[float, float] | None = None) -> CycleBranches:
    """Continue the limit cycles in T_C' at a fixed U/U0, from every Hopf point along T_C'.

    The same engine and ends as :func:`cycle_branches`, on
    :class:`workbench.model.vectorfield.GainFamilyField` (the design's gain family, the
    rows of the map): where :func:`cycle_branches` answers "which cycles at this
    controller as the speed changes", this answers "which cycles at this speed as the
    controller is slowed down or sped up".

    Parameters
    ----------
    design : Design
        The design.
    u_ratio : float
        The fixed U/U0.
    drag : bool
        Keep the cross-flow drag.
    max_amplitude_deg : float
        A branch ends when its pitch amplitude (deg) exceeds this.
    settings : ContinuationSettings, optional
        Mesh, tolerances and step control of the continuation.
    T_C_range : (lo, hi), optional
        The T_C' window (default: the design's map range).

    Returns
    -------
    CycleBranches
        One branch per Hopf point along T_C'.
    """
    from workbench.model.vectorfield import gain_family_field

    lo, hi = T_C_range or design.T_C_range
    hopf = hopf_points_in_T_C(design, u_ratio, (lo, hi))
    field = gain_family_field(design, u_ratio, drag=drag)
    limit = np.radians(max_amplitude_deg)
    reached: list[float] = []
    out = []
    for T, w in hopf:
        if any(abs(T - r) < 1e-6 * T for r in reached):
            continue
        scale = _state_scale(design, w, field.n)
        others = [t for t, _ in hopf if t != T]
        run = continue_from_hopf(field, T, w, scale=scale, settings=settings, p_range=(lo, hi),
                                 other_hopf=others, stop_amplitude=lambda o: o.half_swing(200)[0] > limit)
        if run.bridge is not None:
            reached.append(run.bridge)
        b = CycleBranch(hopf_u_ratio=float(u_ratio), hopf_omega=w, points=(), special=(), end=_end(run, "T_C'"),
                        _field=field, _scale=scale, hopf_T_C=T, parameter="T_C",
                        end_equilibrium=_end_equilibrium(run, "T_C"))
        pts = tuple(b._wrap(o, mu, st, ac) for o, mu, st, ac in
                    zip(run.orbits, run.multipliers, run.stable, run.accurate, strict=True))
        special = tuple((sp_.kind, b._wrap(sp_.orbit, sp_.multipliers,
                                           run.stable[min(sp_.index + 1, len(pts) - 1)], True))
                        for sp_ in run.special)
        from dataclasses import replace

        out.append(replace(b, points=pts, special=special, _orbits=tuple(run.orbits)))
    return CycleBranches(design=design, T_C=None, drag=drag, branches=tuple(out), max_amplitude_deg=max_amplitude_deg,
                         parameter="T_C", u_ratio=float(u_ratio))
