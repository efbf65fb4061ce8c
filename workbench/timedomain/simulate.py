"""Nonlinear simulation of the closed loop (eqns 1-4, 14, 21) and its outcome.

Integration: scipy ``solve_ivp`` with the explicit Runge-Kutta method DOP853 (order 8,
dense output), rtol 1e-9 and atol scaled per state, and ``max_step`` of a twentieth of
the shortest closed-loop oscillation period at the run's speed (at most 5 s) so that
no oscillation or event is stepped over.  Stiff gains (|lambda|max max_step > 30, as
near T_C' = 0.01) are integrated by LSODA with the exact Jacobian instead.  A run is
at most 100,000 steps of max_step (``MAX_STEPS``), and its initial state one the model
describes (incidence w / U and q L / U at most 1, |theta| < 90 deg, |z| inside the
depth limit): other requests are refused.  (The seed paper used an Adams-Bashforth
scheme.)  Terminal events end a departing run cleanly: |theta| reaching 90 deg, or the
depth error |z| reaching ``depth_limit`` (default 100 m).

Outcome, judged on the last 40 % of the run: the envelope of the pitch oscillation
(half the distance between successive extrema of theta) is fitted by an exponential;
a decay faster than 0.5 % per cycle is ``converged``; an envelope constant to 0.01 %
per cycle is a ``limit_cycle`` (period: mean spacing of the maxima; amplitudes: half
peak-to-peak of theta, w and z over that window); an envelope still moving by between
0.01 % and 0.5 % per cycle is ``not_settled`` (near a Hopf point the attraction rate
can be 1e-6 1/s, and such a run's amplitude is not the cycle's), and the run goes on,
up to 4x the requested duration, as does one that grows faster; growth beyond that is
``departed``.  A run can only be ``converged`` where the equilibrium is linearly
stable (its eigenvalues, a direct test): one that decays where it is unstable is
approaching a small cycle and goes on.  The depth mode may decay with a time constant of hours
(a near-zero real eigenvalue): a run whose oscillation has decayed is converged
even while z is still drifting back.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from workbench._checks import T_C_PRIME, U_RATIO, checked, design_or_loop, finite_array, flag, gains, optional, real
from workbench.constants import IMAG_ZERO, SIMULATION_DURATION, STANDARD_HEAVE_DISTURBANCE
from workbench.errors import InputError
from workbench.model.design import Design
from workbench.model.loop import Loop, as_loop
from workbench.model.nonlinear import ClosedLoop, closed_loop

__all__ = ["SimulationResult", "simulate", "classify"]

THETA_LIMIT = np.pi / 2


@dataclass(frozen=True)
class SimulationResult:
    """A nonlinear run and its classification.

    Attributes
    ----------
    t : ndarray (n,)
        Sample times (s), uniform.
    x : ndarray (4, n) or (5, n)
        theta (rad), w (m/s), q (rad/s), z (m) (and z_I (m s) with integral action).
    delta : ndarray (n,)
        Stern-plane angle after saturation (rad).
    outcome : {"converged", "limit_cycle", "not_settled", "departed"}
    period : float or None
        Measured period of the settled oscillation (s).
    amplitude : dict
        Half peak-to-peak of theta (deg), w (m/s), z (m) over the settled window.
    growth_per_cycle : float or None
        Relative change of the oscillation envelope per cycle in the settled window.
    departure : str or None
        Why a departed run ended.
    """

    design: Design
    u_ratio: float
    K: tuple
    x0: tuple
    t: np.ndarray
    x: np.ndarray
    delta: np.ndarray
    outcome: str
    period: float | None
    amplitude: dict
    t_end: float
    growth_per_cycle: float | None = None
    departure: str | None = None
    settled_from: float = 0.0
    method: dict = field(default_factory=dict)
    T_C: float | None = None  # T_C' of the gains (None: the design's own)

    def to_dict(self, *, series: bool = False) -> dict:
        d = {"design": self.design.to_dict(), "u_ratio": self.u_ratio, "K": list(self.K),
             "initial_state": list(self.x0), "outcome": self.outcome, "period": self.period,
             "amplitude": self.amplitude, "t_end": self.t_end,
             "growth_per_cycle": self.growth_per_cycle, "departure": self.departure,
             "settled_from": self.settled_from, "method": self.method}
        if series:
            d["series"] = {"t": self.t.tolist(), "theta_deg": np.degrees(self.x[0]).tolist(),
                           "w": self.x[1].tolist(), "q": self.x[2].tolist(), "z": self.x[3].tolist(),
                           "delta_deg": np.degrees(self.delta).tolist()}
            if self.x.shape[0] == 5:
                d["series"]["z_I"] = self.x[4].tolist()
        return d

    def text(self) -> str:
        """The run and its outcome in three lines (what ``workbench simulate`` prints)."""
        a = self.amplitude
        T_C = self.design.T_C if self.T_C is None else self.T_C
        x0 = "[" + ", ".join(f"{v:g}" for v in self.x0) + "]"
        extra = f", period {self.period:.2f} s" if self.period else ""
        return "\n".join([
            f"{self.design.name}: U/U0 = {self.u_ratio:g}, T_C' = {T_C:g}, x0 = {x0}, {self.t_end:.0f} s simulated",
            f"outcome: {self.outcome}{extra}" + (f" ({self.departure})" if self.departure else "")
            + (f" (stopped {self.method['stopped']})" if "stopped" in self.method else ""),
            f"amplitude (half peak-to-peak, settled part): theta {a['theta_deg']:.4g} deg, "
            f"w {a['w']:.4g} m/s, z {a['z']:.4g} m"])

    def plot(self, axes=None):
        """Time histories of theta, w, z and the plane angle (a ResultPlot, one row per panel)."""
        from workbench.presentation import plots

        return plots.ResultPlot.of([[a] for a in plots.plot_time_history(self, axes=axes)])


def _extrema(y: np.ndarray):
    d = np.diff(y)
    s = np.sign(d)
    s[s == 0] = 1
    idx = np.nonzero(s[1:] != s[:-1])[0] + 1
    return idx


#: Relative change of the envelope per cycle below which an oscillation is settled
#: (a true limit cycle integrated at rtol 1e-9 shows about 1e-8).
SETTLED_PER_CYCLE = 1e-4


def classify(t: np.ndarray, x: np.ndarray, *, tol: float = 0.005, settled: float = SETTLED_PER_CYCLE):
    """The outcome of a finished run, judged on its last 40 % (see the module docstring).

    Parameters
    ----------
    t : numpy.ndarray, shape (m,)
        Times (s).
    x : numpy.ndarray, shape (n, m)
        States theta (rad), w (m/s), q (rad/s), z (m) (and z_I).
    tol : float
        Decay per cycle of the pitch envelope beyond which the run has converged.
    settled : float
        Change per cycle of the envelope below which an oscillation is a limit cycle.

    Returns
    -------
    (str, float or None, dict, float or None, float)
        The outcome (``"converged"``, ``"limit_cycle"``, ``"not_settled"`` or
        ``"growing"``: the caller decides whether a growing or unsettled run goes on, and
        whether a growing one counts as departed), the period (s), the amplitudes (theta
        deg, w m/s, z m), the growth per cycle and the time (s) the judged window starts.
    """
    n = len(t)
    if n < 8:  # a run this short (an immediate departure) has no trend to judge
        amp = {"theta_deg": float(np.degrees(np.ptp(x[0])) / 2), "w": float(np.ptp(x[1]) / 2),
               "z": float(np.ptp(x[3]) / 2)}
        return "growing", None, amp, None, float(t[0])
    start = int(0.6 * n)
    tw, xw = t[start:], x[:, start:]
    amp = {"theta_deg": float(np.degrees(np.ptp(xw[0])) / 2), "w": float(np.ptp(xw[1]) / 2),
           "z": float(np.ptp(xw[3]) / 2)}
    th = xw[0]
    ext = _extrema(th)
    if len(ext) >= 6:
        vals = th[ext]
        env = 0.5 * np.abs(np.diff(vals))  # half the swing between successive extrema
        te = 0.5 * (tw[ext][1:] + tw[ext][:-1])
        maxima = ext[np.diff(np.sign(np.diff(th)))[ext - 1] < 0]
        period = float(np.mean(np.diff(tw[maxima]))) if len(maxima) >= 2 else None
        if np.max(env) < 1e-9:
            return "converged", None, amp, None, float(tw[0])
        good = env > 0
        slope = np.polyfit(te[good], np.log(env[good]), 1)[0]
        growth = float(np.expm1(slope * period)) if period else None
        if growth is None:
            return "converged", None, amp, None, float(tw[0])
        if growth < -tol:
            return "converged", None, amp, growth, float(tw[0])
        if abs(growth) <= settled:
            return "limit_cycle", period, amp, growth, float(tw[0])
        if growth <= tol:
            return "not_settled", period, amp, growth, float(tw[0])
        return "growing", period, amp, growth, float(tw[0])
    # not oscillating: judge by the size of the motion in the two halves of the window
    h = len(tw) // 2
    a = float(np.max(np.abs(xw[:3, :h])))
    b = float(np.max(np.abs(xw[:3, h:])))
    if b <= a * (1 + 1e-3) or b < 1e-9:
        return "converged", None, amp, None, float(tw[0])
    return "growing", None, amp, None, float(tw[0])


#: The fewest sample steps a run must span to be classified at all.
MIN_SAMPLES = 10
# the work of one run: at least duration / max_step steps; 100,000 is about a minute
# on a 2-core VM (the baseline's 2000 s is 400 steps)
MAX_STEPS = 100_000
MAX_SAMPLES = 1_000_000  # points of the returned time series (before any extension)
# and at most this many evaluations of the vector field (DOP853 makes 12 a step; LSODA
# on a saturating stiff loop several per second of simulated time): about a minute
MAX_EVALUATIONS = 600_000
# |lambda|max * max_step above which the run is integrated by LSODA instead of DOP853
# (whose stability region ends near |lambda| h = 3.3): the baseline's is 0.7
STIFFNESS = 30.0
# the disturbance must be one the model describes: an incidence w / U or q L / U of
# at most 1 (45 deg), |theta| < 90 deg, |z| inside the depth limit
MAX_INCIDENCE = 1.0


@checked(design=design_or_loop, u_ratio=U_RATIO, T_C=optional(T_C_PRIME), K=optional(gains()),
         x0=optional(finite_array(tuple(range(4, 11)))), disturbance_w=real(),
         duration=real(0.0, lo_open=True, unit='s'), drag=flag,
         depth_limit=real(0.0, lo_open=True, unit='m'), rtol=real(1e-13, 1e-3), max_extend=real(1.0, 100.0),
         sample_dt=optional(real(1e-3, 100.0, unit='s')), shorten=flag)
def simulate(design: Design | Loop, u_ratio: float, *, T_C: float | None = None, K=None,
             x0=None, disturbance_w: float = STANDARD_HEAVE_DISTURBANCE, duration: float = SIMULATION_DURATION,
             drag: bool = True, depth_limit: float = 100.0, rtol: float = 1e-9,
             max_extend: float = 4.0, sample_dt: float | None = None,
             shorten: bool = False) -> SimulationResult:
    """Simulate the nonlinear closed loop at U = u_ratio U0 and classify the outcome.

    Parameters
    ----------
    design : Design or Loop
        The design (its model, saturation and drag), or its loop built once
        (:class:`~workbench.model.loop.Loop`).
    u_ratio : float
        U / U0.
    T_C : float, optional
        T_C' of the design's controller family instead of its own gains.
    K : array_like, optional
        Explicit gains (SI, delta = -K x).
    x0 : array_like (4,) to (10,), optional
        Initial state theta (rad), w (m/s), q (rad/s), z (m) (and z_I (m s), the
        integral of the depth error, with integral action); default a heave-velocity
        disturbance ``disturbance_w``.  With a servo the plane angle (rad) follows (0
        if omitted); with an observer its four estimates last (0 if omitted: the
        observer has not seen the upset).
    disturbance_w : float
        The initial heave velocity (m/s) when ``x0`` is not given: the paper's 0.03 m/s.
    duration : float
        Length of the run (s); extended up to ``max_extend`` times while the
        oscillation is still growing.
    drag : bool
        Include the cross-flow drag (the full model).
    depth_limit : float
        |z| (m) beyond which the run counts as departed.
    rtol : float
        Relative tolerance of the integrator.
    max_extend : float
        The longest run, in multiples of ``duration``.
    sample_dt : float, optional
        Spacing of the returned time series (s; default from the shortest period).
    shorten : bool
        A ``duration`` beyond the step budget (``MAX_STEPS`` steps of ``max_step``) is
        shortened to it, and the result's ``method["shortened_from"]`` says so, instead
        of being refused.  For callers with a fixed run length in seconds (verify, the
        report, the tuner), whose gains may oscillate a hundred times faster than the
        baseline's.

    Returns
    -------
    SimulationResult
        The outcome, period (s), amplitudes, growth per cycle, the time series and the
        integrator used.
    """
    for name, val in (("u_ratio", u_ratio), ("duration", duration), ("depth_limit", depth_limit)):
        if not np.isfinite(val) or val <= 0:
            raise InputError("must be a finite number > 0", key=name, value=val)
    lp = as_loop(design, T_C, K)
    design = lp.design
    cl: ClosedLoop = closed_loop(lp, u_ratio, drag=drag)
    n = cl.n
    x0 = _start(cl, x0, disturbance_w, float(u_ratio) * design.U0, depth_limit)
    ev = np.linalg.eigvals(cl.jacobian(np.zeros(n)))
    # "converged" needs an equilibrium to converge to: a direct test, not a trend alone
    eq_stable = bool(cl.k0 == 0.0 and np.max(ev.real) < 0)
    asked = duration
    max_step, dt, duration = _steps(ev, duration, sample_dt, shorten)
    method, solve = _integrator(cl, ev, max_step, dt, depth_limit, rtol, drag)
    if duration < asked:
        method["shortened_from"] = asked
    # extended while growing or not settled, but never past the step budget
    t_max = min(max_extend * duration, max(duration, MAX_STEPS * max_step))
    t_all, x_all, outcome, period, amp, growth, settled, departure = _run(solve, x0, duration, t_max, dt, depth_limit,
                                                                         eq_stable, method)
    delta = cl.plane_angle(x_all)
    frozen = [np.array(a) for a in (t_all, x_all, delta)]
    for a in frozen:
        a.setflags(write=False)
    return SimulationResult(design=design, u_ratio=float(u_ratio), K=cl.K, x0=tuple(x0.tolist()),
                            t=frozen[0], x=frozen[1], delta=frozen[2], outcome=outcome,
                            period=period, amplitude=amp, t_end=float(t_all[-1]),
                            growth_per_cycle=growth, departure=departure, settled_from=settled,
                            method=method, T_C=float(T_C) if T_C is not None else
                            (lp.T_C if lp.T_C != design.T_C else None))


def _integrator(cl: ClosedLoop, ev: np.ndarray, max_step: float, dt: float, depth_limit: float, rtol: float,
                drag: bool):
    """The integrator for a run: its description (the result's ``method``) and a
    function ``solve(t0, t_end, y0)`` with the events |theta| = 90 deg, |z| =
    ``depth_limit`` m and the work budget (past ``MAX_EVALUATIONS`` evaluations of the
    vector field the run stops, cleanly, where it is)."""
    from scipy.integrate import solve_ivp

    # stiff gains (T_C' near its minimum 0.01 puts eigenvalues at -1400 1/s): an explicit
    # method's step would be set by stability, not accuracy; LSODA switches to BDF there
    stiff = float(np.max(np.abs(ev))) * max_step > STIFFNESS

    def theta_event(t, x):
        return THETA_LIMIT - abs(x[0])

    def depth_event(t, x):
        return depth_limit - abs(x[3])

    spent = {"n": 0, "t_stop": np.inf}

    def rhs(t, x):
        spent["n"] += 1
        if spent["n"] > MAX_EVALUATIONS and not np.isfinite(spent["t_stop"]):
            spent["t_stop"] = t
        return cl.rhs(t, x)

    def budget_event(t, x):
        return min(spent["t_stop"], 1e300) - t

    theta_event.terminal = depth_event.terminal = budget_event.terminal = True
    tol = {"theta": 1e-12, "w": 1e-12, "q": 1e-13, "z": 1e-10, "z_I": 1e-9, "delta": 1e-9}
    atol = np.array([tol[s.removesuffix("_hat")] for s in cl.state_names])  # an estimate: as its state
    solver = "LSODA" if stiff else "DOP853"
    extra = {"jac": lambda t, x: cl.jacobian(x)} if stiff else {}
    method = {"integrator": f"scipy solve_ivp {solver}", "rtol": rtol, "atol": atol.tolist(),
              "max_step": max_step, "sample_dt": dt, "drag": drag,
              "events": f"|theta| = 90 deg, |z| = {depth_limit:g} m"}

    def solve(t0, t_end, y0):
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            # a run that blows up makes the integrator's error norm non-finite: that is
            # reported as a departure, not printed as a warning
            warnings.simplefilter("ignore", RuntimeWarning)
            return solve_ivp(rhs, (t0, t_end), y0, method=solver, rtol=rtol, atol=atol, max_step=max_step,
                             events=[theta_event, depth_event, budget_event], dense_output=True, **extra)

    return method, solve


def _run(solve, x0: np.ndarray, duration: float, t_max: float, dt: float, depth_limit: float, eq_stable: bool,
         method: dict):
    """Integrate from ``x0`` for ``duration`` s, doubling the run up to ``t_max`` s while
    the motion is growing or has not settled, and classify it.

    Returns (t, x, outcome, period, amplitude, growth, settled_from, departure); writes
    ``method["stopped"]`` where the work budget stopped the run."""
    t_end, y0, t0 = duration, x0, 0.0
    ts, xs = [], []
    departure = None
    while True:
        sol = solve(t0, t_end, y0)
        t_stop, departure, stopped = _ending(sol, t0, t_end, depth_limit)
        if stopped:
            method["stopped"] = stopped
        tt = np.arange(t0, t_stop, dt) if t_stop > t0 else np.array([t0])
        if departure and t_stop > tt[-1]:
            tt = np.append(tt, t_stop)  # the series ends at the departure
        ts.append(tt)
        xs.append(sol.sol(tt))
        if departure:
            break
        t_all, x_all = np.concatenate(ts), np.concatenate(xs, axis=1)
        outcome, period, amp, growth, settled = classify(t_all, x_all)
        if outcome == "converged" and not eq_stable:
            outcome = "not_settled"  # decaying, but not to the equilibrium: it is unstable here
        if "stopped" in method:  # judged on what was integrated, as a shorter run would be
            if outcome == "growing":
                outcome = "not_settled"
            break
        if outcome not in ("growing", "not_settled"):
            break
        if t_end >= t_max:
            if outcome == "not_settled":  # reported as such: its amplitude is no cycle's
                break
            departure = (f"oscillation still growing by {100 * growth:.2g} % per cycle at t = {t_end:.0f} s"
                         if growth is not None else f"motion still growing at t = {t_end:.0f} s")
            break
        t0, y0, t_end = t_end, sol.y[:, -1], min(2 * t_end, t_max)
    t_all, x_all = np.concatenate(ts), np.concatenate(xs, axis=1)
    if departure:
        outcome = "departed"
        _, period, amp, growth, settled = classify(t_all, x_all)
        period = None
    return t_all, x_all, outcome, period, amp, growth, settled, departure


def _start(cl: ClosedLoop, x0, disturbance_w: float, U: float, depth_limit: float) -> np.ndarray:
    """The initial state, checked: n finite numbers, each below the model's limits at U (m/s)."""
    n = cl.n
    x0 = np.array([0.0, disturbance_w] + [0.0] * (n - 2) if x0 is None else x0, dtype=float)
    n_p = cl.n_gains + (1 if cl.servo else 0)
    if cl.servo and x0.shape == (cl.n_gains,):  # the body states given: the planes start at rest (0)
        x0 = np.append(x0, 0.0)
    if cl.observer and x0.shape == (n_p,):  # the observer starts at the equilibrium: it has not seen the upset
        x0 = np.append(x0, np.zeros(4))
    if x0.shape != (n,) or not np.all(np.isfinite(x0)):
        raise InputError(f"must be {n} finite numbers ({', '.join(cl.state_names)})",
                         key="x0", value=x0.tolist())
    if cl.servo and not abs(x0[cl.n_gains]) <= cl.design.delta_sat:
        raise InputError(f"the plane angle must be within +-delta_sat = {cl.design.delta_sat:.4g} rad", key="x0",
                         value=x0.tolist())
    L = cl.model.L
    limits = [(0, "theta", np.pi / 2, "rad (90 deg)"), (1, "w", MAX_INCIDENCE * U, "m/s (w / U = 1)"),
              (2, "q", MAX_INCIDENCE * U / L, "rad/s (q L / U = 1)"), (3, "z", depth_limit, "m (the depth limit)")]
    for i, name, top, unit in limits:
        if not abs(x0[i]) < top:
            raise InputError(f"|{name}| must be below {top:.4g} {unit} at U = {U:.4g} m/s", key="x0",
                             value=x0.tolist())
    return x0


def _steps(ev: np.ndarray, duration: float, sample_dt: float | None, shorten: bool) -> tuple[float, float, float]:
    """(largest step, sample spacing, run length) in s for the linearisation's eigenvalues
    ``ev``: a twentieth of the shortest period, within the step and sample budgets."""
    wmax = float(np.max(np.abs(ev.imag))) if np.any(np.abs(ev.imag) > IMAG_ZERO) else 0.0
    max_step = min(5.0, 2 * np.pi / wmax / 20) if wmax > 0 else 5.0
    dt = sample_dt or min(1.0, max_step / 2)
    if duration < MIN_SAMPLES * dt:  # nothing could be classified from fewer samples
        raise InputError(f"must be at least {MIN_SAMPLES * dt:.3g} s ({MIN_SAMPLES} sample steps of {dt:.3g} s)",
                         key="duration", value=duration)
    if duration > MAX_STEPS * max_step and shorten:
        duration = MAX_STEPS * max_step
    if sample_dt is not None and duration / sample_dt > MAX_SAMPLES:
        raise InputError(f"gives {duration / sample_dt:.3g} samples of the run, at most {MAX_SAMPLES:,}",
                         key="sample_dt", value=sample_dt)
    if duration > MAX_STEPS * max_step * (1 + 1e-12):
        raise InputError(f"asks for {duration / max_step:.3g} integration steps of at most {max_step:.3g} s "
                         f"(a twentieth of the shortest period), at most {MAX_STEPS:,}: at most "
                         f"{MAX_STEPS * max_step:.4g} s", key="duration", value=duration)
    return max_step, dt, duration


def _ending(sol, t0: float, t_end: float, depth_limit: float) -> tuple[float, str | None, str | None]:
    """(where the piece of the run stops (s), why the boat departed or None, why the run
    was stopped or None) from ``solve_ivp``'s result and its three events."""
    if sol.status == 0 and not np.all(np.isfinite(sol.y[:, -1])):
        good = np.nonzero(np.all(np.isfinite(sol.y), axis=0))[0]
        return (float(sol.t[good[-1]]) if len(good) else t0,
                f"the state became non-finite (diverged) by t = {sol.t[-1]:.1f} s", None)
    if sol.status < 0:
        return sol.t[-1], f"integration failed: {sol.message}", None
    if sol.status == 1 and len(sol.t_events[2]) and not (len(sol.t_events[0]) or len(sol.t_events[1])):
        t_stop = float(sol.t_events[2][0])
        return t_stop, None, (f"at t = {t_stop:.0f} s of {t_end:.0f} s: the work budget of {MAX_EVALUATIONS:,} "
                              "evaluations of the vector field ran out")
    if sol.status == 1:
        which = "theta" if len(sol.t_events[0]) else "depth"
        t_stop = float(sol.t_events[0][0] if which == "theta" else sol.t_events[1][0])
        return t_stop, ("|theta| reached 90 deg" if which == "theta"
                        else f"|z| reached {depth_limit:g} m") + f" at t = {t_stop:.1f} s", None
    return t_end, None, None
