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

from ..design import Design
from .collocation import ContinuationSettings, Orbit, continue_from_hopf, orbit_at
from .crossings import find_crossings

__all__ = ["CyclePoint", "CycleBranch", "CycleBranches", "cycle_branches"]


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

    def to_dict(self) -> dict:
        def num(v):
            return float(v) if np.isfinite(v) else None  # strict JSON: no inf

        return {"u_ratio": self.u_ratio, "period": self.period, "amplitude": self.amplitude,
                "stable": self.stable, "multipliers_accurate": self.multipliers_accurate,
                "x0": [float(v) for v in self.x0],
                "multipliers": [{"re": num(m.real), "im": num(m.imag)} for m in self.multipliers]}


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

    def at(self, u_ratio: float) -> list:
        """Every cycle of the branch at exactly U/U0 = ``u_ratio`` (one per time the
        branch passes it, in continuation order), corrected by Newton's method."""
        u = np.array([p.u_ratio for p in self.points])
        out = []
        for k in np.nonzero(np.diff(np.sign(u - u_ratio)) != 0)[0]:
            near = k if abs(u[k] - u_ratio) <= abs(u[k + 1] - u_ratio) else k + 1
            r = orbit_at(self._field, self._orbits[near], u_ratio, scale=self._scale)
            if r is not None:
                o, mu, st = r
                out.append(_point(o, mu, st, bool(abs(mu[0] - 1) < 1e-3)))
        return out

    def to_dict(self) -> dict:
        return {"hopf": {"u_ratio": self.hopf_u_ratio, "omega": self.hopf_omega},
                "points": [p.to_dict() for p in self.points],
                "special": [{"kind": k, "u_ratio": p.u_ratio, "period": p.period, "amplitude": p.amplitude,
                             "stable_after": p.stable} for k, p in self.special],
                "end": self.end}

    def arrays(self) -> dict:
        """u_ratio, theta_deg, period and stable as arrays (for plots and tests)."""
        return {"u_ratio": np.array([p.u_ratio for p in self.points]),
                "theta_deg": np.array([p.amplitude["theta_deg"] for p in self.points]),
                "period": np.array([p.period for p in self.points]),
                "stable": np.array([p.stable for p in self.points])}


@dataclass(frozen=True)
class CycleBranches:
    """All branches of a design at one T_C'."""

    design: Design
    T_C: float
    drag: bool
    branches: tuple
    max_amplitude_deg: float

    def to_dict(self) -> dict:
        return {"design": self.design.to_dict(), "T_C": self.T_C, "drag": self.drag,
                "max_amplitude_deg": self.max_amplitude_deg,
                "branches": [b.to_dict() for b in self.branches],
                "units": "u_ratio U/U0; period s; theta_deg deg; w m/s; z m; omega rad/s"}

    def text(self) -> str:
        lines = [f"{self.design.name}: limit cycles at T_C' = {self.T_C:g}"
                 f" ({'with' if self.drag else 'without'} cross-flow drag)"]
        for b in self.branches:
            a = b.arrays()
            lines.append(f"  from the Hopf point at U/U0 = {b.hopf_u_ratio:.5f} (omega {b.hopf_omega:.4f} rad/s):"
                         f" {len(b.points)} cycles, U/U0 {a['u_ratio'].min():.4f}-{a['u_ratio'].max():.4f}, "
                         f"pitch up to {a['theta_deg'].max():.1f} deg; "
                         f"{'stable' if a['stable'][0] else 'unstable'} near the Hopf point")
            for k, p in b.special:
                lines.append(f"    {k} at U/U0 = {p.u_ratio:.6f}: pitch {p.amplitude['theta_deg']:.2f} deg, "
                             f"period {p.period:.2f} s")
            lines.append(f"    end: {b.end}")
        if not self.branches:
            lines.append("  no Hopf point in the window")
        return "\n".join(lines)

    def plot(self, ax=None):
        """Pitch amplitude against U/U0, stable solid, unstable dashed; the Axes."""
        from .. import plots

        return plots.plot_cycle_branches(self, ax=ax)


def _point(orbit: Orbit, mu, stable: bool, accurate: bool = True) -> CyclePoint:
    return CyclePoint(u_ratio=float(orbit.p), period=float(orbit.T), amplitude=_amplitude(orbit),
                      stable=bool(stable), multipliers=tuple(complex(m) for m in mu),
                      multipliers_accurate=bool(accurate),
                      x0=tuple(float(v) for v in orbit.sample(1)[:, 0]))


def cycle_branches(design: Design, T_C: float | None = None, *, drag: bool = True,
                   max_amplitude_deg: float = 60.0, settings: ContinuationSettings | None = None,
                   K=None, hopf_filter=None) -> CycleBranches:
    """Continue the limit cycles from every Hopf point of the design at T_C'.

    Parameters
    ----------
    design : Design
    T_C : float, optional
        T_C' of the pole placement (default: the design's gains).
    drag : bool
        Keep the cross-flow drag (the full model).
    max_amplitude_deg : float
        A branch ends when its pitch amplitude (half peak-to-peak, deg) exceeds this.
    settings : ContinuationSettings, optional
    K : array_like, optional
        Explicit gains.
    hopf_filter : callable(Crossing) -> bool, optional
        Start branches only from the Hopf crossings it accepts.
    """
    from ..vectorfield import dive_plane_field

    cs = find_crossings(design, T_C, K=K)
    field = dive_plane_field(design, K=np.array(cs.K), drag=drag)
    hopf = [c for c in cs.crossings if c.kind == "hopf" and c.omega > 0]
    starts = [c for c in hopf if hopf_filter is None or hopf_filter(c)]
    reached: list[float] = []
    limit = np.radians(max_amplitude_deg)
    out = []
    for c in starts:
        if any(abs(c.u_ratio - r) < 1e-6 for r in reached):
            continue  # the end of an earlier branch (a bridge)
        scale = np.array([0.15, 0.1 * design.U0, 0.15 * c.omega, 10 * design.U0 / c.omega])
        others = [h.u_ratio for h in hopf if h is not c]
        run = continue_from_hopf(field, c.u_ratio, c.omega, scale=scale, settings=settings,
                                 p_range=cs.u_ratio_range, other_hopf=others,
                                 stop_amplitude=lambda o: o.half_swing(200)[0] > limit)
        if run.end.startswith("hopf"):
            reached.append(min(others, key=lambda h: abs(h - run.orbits[-1].p)))
        pts = tuple(_point(o, mu, st, ac) for o, mu, st, ac in
                    zip(run.orbits, run.multipliers, run.stable, run.accurate))
        special = tuple((sp_.kind, _point(sp_.orbit, sp_.multipliers, run.stable[min(sp_.index + 1, len(pts) - 1)]))
                        for sp_ in run.special)
        out.append(CycleBranch(hopf_u_ratio=c.u_ratio, hopf_omega=c.omega, points=pts, special=special,
                               end=run.end, _orbits=tuple(run.orbits), _field=field, _scale=scale))
    return CycleBranches(design=design, T_C=cs.T_C, drag=drag, branches=tuple(out),
                         max_amplitude_deg=max_amplitude_deg)
