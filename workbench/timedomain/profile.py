"""Flying through speed changes: the full nonlinear model with a prescribed U(t).

A frozen-speed analysis (crossings, eigenvalues at each U) is no proof for a speed that
changes: the loop's matrices then vary in time, and a loop stable at every frozen speed
can still be driven unstable by a fast enough change.  :func:`fly_profile` integrates
the nonlinear model of :mod:`workbench.model.nonlinear` (eqns 1-4 with the control law,
the saturation of eqn 21 and the cross-flow drag) with the surge speed prescribed as a
piecewise-linear U(t) and the gains those of the instantaneous speed (a schedule's, or
the fixed gains).

The surge acceleration enters the pitch equation as well as the speed: the rigid-body
pitch equation about the body origin carries m z_G dU/dt on its left-hand side (as it
carries the m z_G w q term the model already has), so the moment -m z_G dU/dt is added
to M: accelerating pitches the bow down, by about m z_G a / (W z_GB) rad before the
autopilot answers (0.3 deg at 0.05 m/s^2 for SUBOFF with z_GB 3 cm).  Surge itself is
not integrated: U(t) is what the profile says (the propeller is assumed to make it so).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench._checks import checked, design_or_loop, flag, real
from workbench.errors import InputError
from workbench.model.design import Design
from workbench.model.loop import Loop, as_loop
from workbench.model.nonlinear import MathOps, closed_loop, smooth_rhs
from workbench.model.plant import feedback_indices
from workbench.timedomain.simulate import MAX_STEPS

__all__ = ["SpeedProfile", "ProfileRun", "parse_speed_profile", "fly_profile"]

#: Largest number of segments of a profile.
MAX_SEGMENTS = 32


@dataclass(frozen=True)
class SpeedProfile:
    """A piecewise-linear speed history: segments (from, to) in U/U0 at a rate in m/s^2.

    Attributes
    ----------
    segments : tuple of (float, float, float)
        (U/U0 at the start, U/U0 at the end, |dU/dt| in m/s^2); each segment starts where
        the previous ended.
    U0 : float
        The design speed (m/s).
    """

    segments: tuple
    U0: float

    @property
    def times(self) -> np.ndarray:
        """The segments' ends in time (s), 0 first."""
        d = [abs(b - a) * self.U0 / r for a, b, r in self.segments]
        return np.concatenate([[0.0], np.cumsum(d)])

    @property
    def duration(self) -> float:
        """How long the profile lasts (s)."""
        return float(self.times[-1])

    @property
    def max_rate(self) -> float:
        """The largest |dU/dt| (m/s^2)."""
        return max(r for _, _, r in self.segments)

    def u_ratio(self, t) -> np.ndarray:
        """U/U0 at times t (s); the last speed after the profile ends."""
        knots_u = [self.segments[0][0]] + [b for _, b, _ in self.segments]
        return np.interp(np.asarray(t, dtype=float), self.times, knots_u)

    def rate(self, t) -> np.ndarray:
        """dU/dt (m/s^2) at times t (s): the segment's signed rate, 0 after the profile."""
        t = np.asarray(t, dtype=float)
        T = self.times
        k = np.clip(np.searchsorted(T, t, side="right") - 1, 0, len(self.segments) - 1)
        signed = np.array([np.sign(b - a) * r for a, b, r in self.segments])
        return np.where(t < T[-1], signed[k], 0.0)

    def to_dict(self) -> dict:
        return {"segments": [{"from_u_ratio": a, "to_u_ratio": b, "rate_m_s2": r} for a, b, r in self.segments],
                "duration_s": self.duration}


def parse_speed_profile(text: str, U0: float, *, source: str = "--speed-profile") -> SpeedProfile:
    """A profile from ``"FROM:TO:RATE[,TO2:RATE2 | ,FROM2:TO2:RATE2 ...]"``.

    Each segment is FROM:TO:RATE (U/U0, U/U0, m/s^2) or TO:RATE (from where the last
    ended); a FROM must equal the previous TO.

    Parameters
    ----------
    text : str
        The profile, e.g. ``"0.35:2.0:0.05,0.35:0.05"`` (up to 2 U0 and back).
    U0 : float
        The design speed (m/s).
    source : str
        Where the text came from (for errors).

    Returns
    -------
    SpeedProfile

    Raises
    ------
    InputError
        One line naming the segment and what is allowed.
    """
    parts = [p.strip() for p in str(text).split(",")]
    if not parts or not all(parts) or len(parts) > MAX_SEGMENTS:
        raise InputError(f"expected 1 to {MAX_SEGMENTS} segments FROM:TO:RATE (U/U0, U/U0, m/s^2) separated by "
                         "commas", source=source, value=text)
    segs, last = [], None
    for i, p in enumerate(parts):
        f = p.split(":")
        try:
            vals = [float(x) for x in f]
        except ValueError:
            vals = None
        if vals is None or len(vals) not in (2, 3) or (len(vals) == 2 and last is None):
            raise InputError(f"segment {i + 1} must be FROM:TO:RATE (U/U0, U/U0, m/s^2; TO:RATE after the first)",
                             source=source, value=p)
        a, b, r = (last, *vals) if len(vals) == 2 else vals
        if not all(np.isfinite([a, b, r])) or not (0.0 < a <= 10.0 and 0.0 < b <= 10.0):
            raise InputError(f"segment {i + 1}: speeds must be in (0, 10] (U/U0)", source=source, value=p)
        if not 1e-6 <= r <= 100.0:
            raise InputError(f"segment {i + 1}: the rate must be from 1e-6 to 100 m/s^2", source=source, value=p)
        if last is not None and abs(a - last) > 1e-12:
            raise InputError(f"segment {i + 1} starts at U/U0 {a:g}, not where segment {i} ended ({last:g})",
                             source=source, value=p)
        if a == b:
            raise InputError(f"segment {i + 1} does not change the speed (FROM = TO)", source=source, value=p)
        segs.append((float(a), float(b), float(r)))
        last = b
    return SpeedProfile(segments=tuple(segs), U0=float(U0))


@dataclass(frozen=True)
class ProfileRun:
    """A flight through a speed profile (:func:`fly_profile`).

    Attributes
    ----------
    design : Design
    profile : SpeedProfile
    t : numpy.ndarray
        Times (s).
    u_ratio : numpy.ndarray
        U/U0 at each time.
    x : numpy.ndarray, shape (n, len(t))
        theta (rad), w (m/s), q (rad/s), z (m) (and z_I, m s).
    delta : numpy.ndarray
        The plane angle after saturation (rad).
    outcome : str
        ``"returned"`` (back within ``return_tol`` of the ordered depth and settling),
        ``"not_returned"`` or ``"departed"``.
    hold : float
        Seconds flown at the last speed after the profile.
    return_tol : float
        The depth error (m) that counts as returned.
    departure : str or None
        Why and when the run departed.
    scheduled : bool
        The gains followed a schedule (else fixed gains).
    """

    design: Design
    profile: SpeedProfile
    t: np.ndarray
    u_ratio: np.ndarray
    x: np.ndarray
    delta: np.ndarray
    outcome: str
    hold: float
    return_tol: float
    departure: str | None
    scheduled: bool

    def extremes(self) -> dict:
        """The largest excursions over the run: pitch (deg), depth (m), plane (deg)."""
        return {"theta_deg": float(np.degrees(np.max(np.abs(self.x[0])))),
                "z_m": float(np.max(np.abs(self.x[3]))),
                "delta_deg": float(np.degrees(np.max(np.abs(self.delta))))}

    def to_dict(self, series: bool = False) -> dict:
        """Strict JSON: angles in deg where the key says so, depth in m, time in s."""
        d = {"design": self.design.name, "profile": self.profile.to_dict(), "hold_s": self.hold,
             "outcome": self.outcome, "return_tol_m": self.return_tol, "departure": self.departure,
             "scheduled": self.scheduled, "t_end": float(self.t[-1]), "extremes": self.extremes(),
             "final": {"z_m": float(self.x[3, -1]), "theta_deg": float(np.degrees(self.x[0, -1]))},
             "delta_sat_deg": float(np.degrees(self.design.delta_sat))}
        if series:
            d["series"] = {"t": self.t.tolist(), "u_ratio": self.u_ratio.tolist(),
                           "theta_deg": np.degrees(self.x[0]).tolist(), "z_m": self.x[3].tolist(),
                           "delta_deg": np.degrees(self.delta).tolist()}
        return d

    def text(self) -> str:
        e = self.extremes()
        segs = ", ".join(f"{a:g}->{b:g} U0 at {r:g} m/s^2" for a, b, r in self.profile.segments)
        gains = "scheduled gains" if self.scheduled else "fixed gains"
        head = f"{self.design.name}: {segs} ({self.profile.duration:.0f} s), then {self.hold:g} s held; {gains}"
        if self.outcome == "departed":
            return f"{head}\n  departed: {self.departure}"
        return (f"{head}\n  {self.outcome.replace('_', ' ')}: final depth error {self.x[3, -1]:+.3g} m "
                f"(tolerance {self.return_tol:g} m)\n  largest pitch {e['theta_deg']:.3g} deg, depth error "
                f"{e['z_m']:.3g} m, plane {e['delta_deg']:.3g} deg (saturation "
                f"{np.degrees(self.design.delta_sat):.3g} deg)")

    def plot(self, **kwargs):
        """U(t), pitch, depth and plane angle (:func:`workbench.presentation.plots.plot_profile`).

        Parameters
        ----------
        **kwargs
            Passed on.

        Returns
        -------
        ResultPlot
        """
        from workbench.presentation import plots

        return plots.ResultPlot.of(plots.plot_profile(self, **kwargs))


def _profile_rhs(lp: Loop, profile: SpeedProfile, drag: bool):
    """f(t, x) of the nonlinear model at U(t), with the gains of U(t)/U0 and the surge
    acceleration's pitching moment -m z_G dU/dt."""
    d, p = lp.design, lp.model
    cl = closed_loop(lp, 1.0, drag=drag)  # its drag sums (independent of U)
    U0, sat = d.U0, d.delta_sat
    knots = np.asarray(profile.times)
    seg_u = np.array([profile.segments[0][0]] + [b for _, b, _ in profile.segments])
    rates = [np.sign(b - a) * r for a, b, r in profile.segments]

    def f(t, x):
        u = float(np.interp(t, knots, seg_u))
        k = min(int(np.searchsorted(knots, t, side="right")) - 1, len(rates) - 1)
        Udot = rates[max(k, 0)] if t < knots[-1] else 0.0
        K = lp.gains_at_u(u)
        xs = [float(v) for v in x]
        out = cl.clip_rate(smooth_rhs(xs, u * U0, K, p, sat, MathOps, 0.0))
        Zd, Md = cl._drag_scalar(xs[1], xs[2]) if drag else (0.0, 0.0)
        wd, qd = p.solve_accelerations(Zd, Md - p.m * p.z_G * Udot)
        out[1] += wd
        out[2] += qd
        return np.array(out)

    return f


@checked(design=design_or_loop, disturbance_w=real(), hold=real(0.0, lo_open=True, unit='s'), drag=flag,
         depth_limit=real(0.0, lo_open=True, unit='m'), return_tol=real(0.0, lo_open=True, unit='m'),
         rtol=real(1e-13, 1e-3), sample_dt=real(1e-3, 100.0, unit='s'))
def fly_profile(design: Design | Loop, profile: SpeedProfile | str, *, x0=None, disturbance_w: float = 0.03,
                hold: float = 600.0, drag: bool = True, depth_limit: float = 100.0, return_tol: float = 0.05,
                rtol: float = 1e-8, sample_dt: float = 0.5) -> ProfileRun:
    """Fly the nonlinear model through a speed profile, then hold the last speed.

    Parameters
    ----------
    design : Design or Loop
        The design (its gains, fixed or scheduled), or its loop.
    profile : SpeedProfile or str
        The speed history (a string is parsed by :func:`parse_speed_profile`).
    x0 : array_like, optional
        The initial state (theta rad, w m/s, q rad/s, z m[, z_I m s]); default the
        heave disturbance ``disturbance_w`` (m/s).
    disturbance_w : float
        The initial heave velocity (m/s) without ``x0``.
    hold : float
        Seconds flown at the last speed after the profile.
    drag : bool
        Include the cross-flow drag.
    depth_limit : float
        |z| (m) beyond which the run has departed.
    return_tol : float
        The final depth error (m) that counts as back at depth.
    rtol : float
        The integrator's relative tolerance.
    sample_dt : float
        Spacing of the returned series (s).

    Returns
    -------
    ProfileRun
        ``"returned"`` needs the final |z| within ``return_tol`` and the last fifth of
        the hold quieter than the fifth before it (a direct test on the run, not a
        frozen-speed argument).
    """
    from scipy.integrate import solve_ivp

    lp = as_loop(design)
    d = lp.design
    if isinstance(profile, str):
        profile = parse_speed_profile(profile, d.U0)
    if not isinstance(profile, SpeedProfile):
        raise InputError("must be a SpeedProfile or its text FROM:TO:RATE[,...]", key="profile", value=profile)
    n = lp.n_states
    if x0 is None:
        x0 = np.zeros(n)
        x0[1] = disturbance_w
    x0 = np.asarray(x0, dtype=float).copy()
    if x0.shape != (n,) or not np.all(np.isfinite(x0)):
        raise InputError(f"needs {n} finite values", key="x0", value=list(np.ravel(x0)))
    f = _profile_rhs(lp, profile, drag)
    T = profile.duration + hold
    # the step: a fraction of the fastest mode's time scale along the profile
    us = np.unique(np.concatenate([[s[0] for s in profile.segments], [s[1] for s in profile.segments],
                                   np.linspace(min(min(s[:2]) for s in profile.segments),
                                               max(max(s[:2]) for s in profile.segments), 25)]))
    from workbench.linear.eigen import closed_loop_eigenvalues

    fastest = float(np.max(np.abs(closed_loop_eigenvalues(lp, us))))
    max_step = min(2.0 / max(fastest, 1e-6), 10.0, sample_dt * 4)  # within DOP853 stability, not over a kink
    if T / max_step > MAX_STEPS:  # the work is bounded, as a simulation's is
        raise InputError(f"the flight ({profile.duration:.4g} s of profile and {hold:g} s held, at steps of at most "
                         f"{max_step:.3g} s set by the fastest closed-loop eigenvalue) needs {T / max_step:.3g} "
                         f"steps, at most {MAX_STEPS:,}: shorten the profile (raise its rates) or the hold",
                         key="profile", value=profile.to_dict()["segments"])

    def depart(t, x):
        return depth_limit - abs(x[3])

    def tumble(t, x):
        return np.pi / 2 - abs(x[0])

    for ev in (depart, tumble):
        ev.terminal = True
    t_eval = np.arange(0.0, T + 0.5 * sample_dt, sample_dt)
    t_eval = t_eval[t_eval <= T]
    sol = solve_ivp(f, (0.0, T), x0, method="DOP853", rtol=rtol, atol=1e-12, max_step=max_step,
                    t_eval=t_eval, events=(depart, tumble))
    t, x = sol.t, sol.y
    departure = None
    if sol.status == 1:
        which = "|z| reached the depth limit" if len(sol.t_events[0]) else "|theta| reached 90 deg"
        departure = f"{which} at t = {min(e[0] for e in sol.t_events if len(e)):.1f} s"
    elif sol.status < 0:
        departure = f"the integrator failed: {sol.message}"
    u = profile.u_ratio(t)
    K = lp.gains_at_u(u)
    xf = x[feedback_indices(lp.model, lp.n_gains)]  # the states, or an observer's estimates
    dlt = -np.sum((K.T if K.ndim == 2 else K[:, None]) * xf, axis=0)
    # the planes: the servo's angle, or the saturated command
    delta = x[lp.n_gains] if lp.model.T_a > 0 else d.delta_sat * np.tanh(dlt / d.delta_sat)
    if departure is not None:
        outcome = "departed"
    else:
        held = t >= profile.duration
        zh = x[3, held]
        k = len(zh) // 5
        quieter = k > 1 and np.ptp(zh[-k:]) <= np.ptp(zh[-2 * k:-k]) + 1e-9
        outcome = "returned" if abs(x[3, -1]) <= return_tol and quieter else "not_returned"
    arrays = [np.array(a) for a in (t, u, x, delta)]
    for a in arrays:
        a.setflags(write=False)
    return ProfileRun(design=d, profile=profile, t=arrays[0], u_ratio=arrays[1], x=arrays[2], delta=arrays[3],
                      outcome=outcome, hold=float(hold), return_tol=float(return_tol), departure=departure,
                      scheduled=lp.schedule is not None)
