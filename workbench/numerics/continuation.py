"""Pseudo-arclength continuation of periodic orbits from a Hopf point, with their
Floquet multipliers and special points (LPC, PD, NS), on the collocation system of
:mod:`workbench.numerics.collocation` (see there for the method)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse.linalg as spla

from workbench.numerics.collapse import APPROACH_AGREEMENT, approach_end
from workbench.numerics.collocation import Mesh, Orbit, _adapted, _System, floquet
from workbench.numerics.fold_multipliers import _circle_crossing, unresolved_crossing

__all__ = ["ContinuationSettings", "SpecialPoint", "BranchRun", "continue_from_hopf", "continue_cycle", "orbit_at"]


@dataclass(frozen=True)
class ContinuationSettings:
    """Settings of a branch (AUTO's NTST, NCOL, DS, DSMIN, DSMAX, NMX, EPSL)."""

    ntst: int = 24
    ncol: int = 4
    ds: float = 0.004
    ds_min: float = 1e-7
    ds_max: float = 0.1
    max_steps: int = 400
    newton_tol: float = 1e-9
    max_newton: int = 10
    adapt_every: int = 4
    start_amplitude: float = 0.004  # of the scaled state, in the arclength norm
    period_growth: float = 25.0     # end: T above this times the Hopf period


@dataclass(frozen=True)
class SpecialPoint:
    kind: str  # "LPC", "PD", "NS"
    index: int  # the point after which it lies
    orbit: Orbit
    multipliers: np.ndarray


@dataclass
class BranchRun:
    """What continue_from_hopf returns: the orbits, their multipliers and stability,
    the special points and how the branch ended."""

    orbits: list = field(default_factory=list)
    multipliers: list = field(default_factory=list)
    stable: list = field(default_factory=list)
    accurate: list = field(default_factory=list)  # multipliers to be trusted (trivial one = 1)
    special: list = field(default_factory=list)
    end: str = ""
    newton_steps: int = 0
    last_dp: float = 0.0  # the tangent's dp at the last orbit (sign change: a fold)
    bridge: float | None = None  # the other Hopf point (of ``other_hopf``) where it ended
    onto: tuple | None = None  # (x, p, omega): the equilibrium and Hopf point its cycle shrank onto


def continue_from_hopf(field, p_hopf: float, omega: float, *, scale, settings: ContinuationSettings | None = None,
                       p_range: tuple[float, float] = (-np.inf, np.inf), stop_amplitude=None,
                       other_hopf=(), equilibrium=None) -> BranchRun:
    """Follow the branch of periodic orbits born at a Hopf point.

    The branch leaves the Hopf point along the critical eigenvector's cycle (the tangent
    of the branch there is pure amplitude), so it has one direction.  The equilibrium is
    x = 0 unless ``equilibrium`` says where it is (a Hopf point of an equilibrium off the
    origin, such as a secondary equilibrium of a pitchfork); the branch's first point is
    that equilibrium as a cycle of zero amplitude.

    Parameters
    ----------
    field : VectorField
        The vector field f(x, p) and its derivatives.
    p_hopf : float
        Parameter value of the Hopf point.
    omega : float
        Its frequency (rad per time unit of the field).
    scale : array (n,)
        Typical size of each state (the norm of the arclength condition uses x / scale).
    settings : ContinuationSettings, optional
        Mesh, tolerances and step control (default ``ContinuationSettings()``).
    p_range : (lo, hi)
        The window; the branch ends at its edge.
    stop_amplitude : callable(Orbit) -> bool, optional
        True where the branch has reached its largest wanted amplitude.
    other_hopf : sequence of float
        Parameter values of other Hopf points, where a branch may end (a bridge).
    equilibrium : array (n,), optional
        The equilibrium at the Hopf point, in the field's states and units (default 0).

    Returns
    -------
    BranchRun
        The orbits, their Floquet multipliers and stability, the special points (LPC, PD,
        NS) and why the branch ended.
    """
    s = settings or ContinuationSettings()
    scale = np.asarray(scale, dtype=float)
    sysm, Y_prev, tangent, ref_dX = _leaving_hopf(field, p_hopf, omega, scale, s, equilibrium)
    return _follow(field, sysm, Y_prev, tangent, ref_dX, s, scale, T0=2 * np.pi / omega, p_hopf=p_hopf,
                   ds=s.start_amplitude, p_range=p_range, stop_amplitude=stop_amplitude, other_hopf=other_hopf)


def continue_cycle(field, orbit: Orbit, *, scale, direction: float = 1.0, settings: ContinuationSettings | None = None,
                   p_range: tuple[float, float] = (-np.inf, np.inf), stop_amplitude=None,
                   other_hopf=()) -> BranchRun | None:
    """Follow the branch of periodic orbits through a given orbit (AUTO's start from
    data, IRS=0): the orbit is corrected at its parameter, then followed.

    Parameters
    ----------
    field : VectorField
        The vector field f(x, p) and its derivatives.
    orbit : Orbit
        An approximate periodic orbit (for example one period of a simulation resampled
        on a mesh), at parameter ``orbit.p``.
    scale : array (n,)
        Typical size of each state.
    direction : {1.0, -1.0}
        The sign of dp at the start.
    settings : ContinuationSettings, optional
        Tolerances and step control (the orbit's own mesh is used).
    p_range : (lo, hi)
        The window; the branch ends at its edge.
    stop_amplitude : callable(Orbit) -> bool, optional
        True where the branch has reached its largest wanted amplitude.
    other_hopf : sequence of float
        Parameter values of Hopf points where the branch may end (its cycle shrinking
        back onto the equilibrium).

    Returns
    -------
    BranchRun or None
        The orbits after the start (the corrected start is not among them), their
        multipliers, special points and end; None if the start does not correct.
    """
    s = settings or ContinuationSettings()
    scale = np.asarray(scale, dtype=float)
    start = orbit_at(field, orbit, orbit.p, scale=scale, settings=s)
    if start is None:
        return None
    o = start[0]
    sysm = _System(field, o.mesh, scale, o.T)
    Y = sysm.pack(o.X, o.T, o.p)
    ref_dX = sysm.at_gauss(o.X)[1]
    guess = np.zeros(sysm.size)
    guess[-1] = direction
    e = np.zeros(sysm.size)
    e[-1] = 1.0
    z = _factor(sysm, Y, ref_dX, guess).solve(e)
    z /= np.sqrt(sysm.dot(z, z))
    tangent = z if z[-1] * direction >= 0 else -z
    return _follow(field, sysm, Y, tangent, ref_dX, s, scale, T0=o.T, p_hopf=None, ds=s.ds,
                   p_range=p_range, stop_amplitude=stop_amplitude, other_hopf=tuple(other_hopf))


def _follow(field, sysm: _System, Y_prev, tangent, ref_dX, s: ContinuationSettings, scale, *, T0: float,
            p_hopf: float | None, ds: float, p_range, stop_amplitude, other_hopf, run: BranchRun | None = None
            ) -> BranchRun:
    """Pseudo-arclength continuation of a cycle branch from Y_prev along ``tangent``
    (from a Hopf point p_hopf, or from an orbit where ``p_hopf`` is None)."""
    run = run if run is not None else BranchRun()
    amp0 = amp_prev = None
    shortened = 0  # halvings of the present step (MAX_SHORTENED)
    amp_max = 0.0
    while len(run.orbits) < s.max_steps:
        Y = Y_prev + ds * tangent
        ok, Y, J, its = _newton(sysm, Y, ref_dX, Y_prev, tangent, ds, s, exact=False)
        run.newton_steps += its
        if not ok:
            if ds / 2 < s.ds_min:
                run.end = SMALLEST_STEP_FAILED
                break
            ds /= 2
            continue
        # new tangent: solve J z = e_last (J's last row is the old tangent)
        e = np.zeros(sysm.size)
        e[-1] = 1.0
        z = J.solve(e)
        z /= np.sqrt(sysm.dot(z, z))
        X, T, p = sysm.split(Y)
        orbit = Orbit(X=X, T=float(T), p=float(p), mesh=sysm.mesh)
        mu = floquet(sysm.transfer(Y), field.f(X[:, :1], p)[:, 0], scale)
        nontriv = mu[1:]
        # the trivial multiplier is 1 exactly; far from it, the others are not to be trusted
        # (a strongly unstable cycle: multipliers beyond 1e15 swamp the rest)
        accurate = bool(np.isfinite(mu[0]) and abs(mu[0] - 1.0) < 1e-3)
        stable = accurate and bool(np.all(np.abs(nontriv) < 1.0))
        if (run.orbits and accurate and run.accurate[-1] and shortened < MAX_SHORTENED and ds / 2 >= s.ds_min
                and unresolved_crossing(run.multipliers[-1][1:], nontriv)):
            ds, shortened = ds / 2, shortened + 1  # a multiplier crossed the circle too far back to tell
            continue
        shortened = 0
        amp = float(np.max(orbit.half_swing(64) / scale))
        if amp0 is None:
            amp0 = amp
        # special points between the previous orbit and this one
        if run.orbits:
            prev_t = run.last_dp
            # near a Hopf point dp ~ 0: no fold there
            tiny = p_hopf is not None and min(amp_prev, amp) < 5 * amp0
            if np.sign(prev_t) != np.sign(z[-1]) and prev_t != 0 and not tiny:
                lpc = _locate_fold(sysm, Y_prev, tangent, ds, ref_dX, s)
                if lpc is not None:
                    Xf, Tf, pf = sysm.split(lpc[0])
                    of = Orbit(X=Xf, T=float(Tf), p=float(pf), mesh=sysm.mesh)
                    amp_f = float(np.max(of.half_swing(64) / scale))
                    at_start = p_hopf is not None and amp_f <= 5 * amp0  # a Hopf end is no fold
                    if not at_start and _returning(of.p, amp_f, amp0, p_hopf, other_hopf, amp_max) is None:
                        run.special.append(SpecialPoint("LPC", len(run.orbits) - 1, of, lpc[1]))
            kind = _crossing_kind(run.multipliers[-1][1:], nontriv) if accurate and run.accurate[-1] else None
            if kind is not None:
                run.special.append(SpecialPoint(kind, len(run.orbits) - 1, orbit, mu))
        run.orbits.append(orbit)
        run.multipliers.append(mu)
        run.stable.append(stable)
        run.accurate.append(accurate)
        run.last_dp = z[-1]
        amp_before, amp_prev = amp_prev, amp
        amp_max = max(amp_max, amp)
        end = _branch_end(run, orbit, amp, amp0, T0, p_hopf, s, p_range=p_range, stop_amplitude=stop_amplitude,
                          other_hopf=other_hopf, amp_max=amp_max)
        if amp_before is not None and (end is None or run.bridge is not None):
            onto = _shrinks_onto_equilibrium(field, run, (amp_before, amp), amp_max, p_hopf, scale, s,
                                             bridged=end is not None)
            if onto is not None:  # a "bridge" whose cycle circles another equilibrium is none
                end, run.bridge = onto, None
        if end is not None:
            run.end = end
            break
        ds = _next_ds(ds, its, amp, s)
        # adapt mesh, carry on
        Y_prev, tangent = Y, z
        if s.adapt_every and len(run.orbits) % s.adapt_every == 0:
            new = _adapted(sysm.mesh, X)
            Y_prev, tangent = sysm.remesh(Y_prev, tangent, new)
            tangent /= np.sqrt(sysm.dot(tangent, tangent))
        ref_dX = sysm.at_gauss(sysm.split(Y_prev)[0])[1]
    else:
        run.end = "max_steps"
    return run


#: A branch's cycle shrinking onto an equilibrium is looked at where its scaled amplitude
#: is below this many start amplitudes, after it has grown to 4 times that.
SHRUNK = 5.0


def _shrinks_onto_equilibrium(field, run: BranchRun, amps, amp_max: float, p_hopf: float | None, scale,
                              s: ContinuationSettings, bridged: bool = False) -> str | None:
    """The end of a branch whose newest cycle shrinks onto an equilibrium at its Hopf
    point (:func:`~workbench.numerics.collapse.approach_end`), or None.  Followed on, the
    branch would pass through zero amplitude there and come back along itself (its
    folds listed twice, its end "returned to the starting Hopf point"): on the
    dive-plane model this is how the branches of level flight's Hopf points reach the
    secondary equilibria's.  With ``bridged`` the branch has just been ended beside
    another Hopf point of its own equilibrium (:func:`_returning`); then the end is
    returned only where the cycle circles another equilibrium (beside a ZH point the
    secondary equilibria's Hopf points lie within the bridge's reach of level flight's)."""
    small = SHRUNK * s.start_amplitude
    if not bridged and not (amps[1] < small and amp_max > 4 * small and len(run.orbits) >= 2):
        return None
    # beside a bridge's Hopf point the cycle may still be some size: only which
    # equilibrium it circles is asked, and the approach need point there only roughly
    found = approach_end(field, run.orbits[-2:], amps, scale, agreement=1.0 if bridged else APPROACH_AGREEMENT)
    if found is None:
        return None
    x, p_star, omega = found
    start = np.mean(run.orbits[0].sample(64), axis=1)
    own = np.max(np.abs(x - start) / scale) < 1e-3
    if bridged and own:
        return None
    if p_hopf is not None and abs(p_star - p_hopf) < 1e-6 * max(1.0, abs(p_hopf)) and own:
        return "returned to the starting Hopf point"
    run.onto = (x, p_star, omega)
    at = ", ".join(f"{v:.6g}" if abs(v) > 1e-12 * sc else "0" for v, sc in zip(x, scale, strict=True))
    return (f"hopf: the cycle shrinks onto the equilibrium x = ({at}) at its Hopf point p = {p_star:.6g} "
            f"(omega {omega:.6g})")


#: The end of a branch or curve whose Newton's method failed at the smallest step.
SMALLEST_STEP_FAILED = "no_convergence: Newton's method failed at the smallest step"


#: Halvings of one step at most where a multiplier crossed the unit circle too far back
#: to tell which (:func:`~workbench.numerics.fold_multipliers.unresolved_crossing`): from
#: ds_max 0.3, four bring the step to 0.02.
MAX_SHORTENED = 4


def _next_ds(ds: float, its: int, amp: float, s: ContinuationSettings) -> float:
    """The next step from this one: longer after a quick Newton convergence (``its`` <=
    3), shorter after a slow one (>= 6); for small cycles no longer than the scaled
    amplitude ``amp``, so that no step jumps across a Hopf point onto the equilibrium."""
    if its <= 3:
        ds = min(ds * 1.4, s.ds_max)
    elif its >= 6:
        ds = max(ds * 0.6, s.ds_min)
    return min(ds, max(amp, s.start_amplitude))


def _leaving_hopf(field, p_hopf: float, omega: float, scale: np.ndarray, s: ContinuationSettings,
                  equilibrium=None):
    """The collocation system at the Hopf point, the equilibrium (0, or ``equilibrium``)
    as the first point and the critical eigenvector's cycle as the tangent: (system, Y,
    tangent, reference derivative of the phase condition)."""
    n = field.n
    x0 = np.zeros(n) if equilibrium is None else np.asarray(equilibrium, dtype=float)
    if x0.shape != (n,) or not np.all(np.isfinite(x0)):
        raise ValueError(f"equilibrium must be {n} finite numbers (the field's states), not {equilibrium!r}")
    ev, V = np.linalg.eig(field.jac(x0[:, None], p_hopf)[0])
    q = V[:, int(np.argmin(np.abs(ev - 1j * omega)))]
    mesh = Mesh.uniform(s.ntst, s.ncol)
    T0 = 2 * np.pi / omega
    sysm = _System(field, mesh, scale, T0)
    Xt = np.real(q[:, None] * np.exp(2j * np.pi * mesh.node_times())[None, :])
    tangent = sysm.pack(Xt, 0.0, 0.0)
    tangent /= np.sqrt(sysm.dot(tangent, tangent))
    return sysm, sysm.pack(np.broadcast_to(x0[:, None], Xt.shape), T0, p_hopf), tangent, sysm.at_gauss(Xt)[1]


def _branch_end(run: BranchRun, orbit: Orbit, amp: float, amp0: float, T0: float, p_hopf: float | None,
                s: ContinuationSettings, *, p_range, stop_amplitude, other_hopf, amp_max: float = 0.0) -> str | None:
    """Why the branch ends at its newest orbit (of scaled amplitude ``amp``; the
    largest so far ``amp_max``), or None.  A branch returns to the equilibrium at another
    Hopf point where its cycle has shrunk (below 10 amp0, 0.03, or 5 % of the largest)
    beside it: the branch would otherwise pass through the point and come back along
    itself, its turn there looking like a fold."""
    p, T = orbit.p, orbit.T
    if stop_amplitude is not None and stop_amplitude(orbit):
        return "amplitude_limit"
    if not p_range[0] <= p <= p_range[1]:
        return "window_edge"
    if T > s.period_growth * T0:
        return period_growth_end(np.array([[o.p] for o in run.orbits]), np.array([o.T for o in run.orbits]),
                                 s.period_growth)
    if len(run.orbits) > 3:
        near = _returning(p, amp, amp0, p_hopf, other_hopf, amp_max)
        if near is not None:
            run.bridge = near
            return f"hopf: the branch returns to the equilibrium at the Hopf point p = {near:.6g}"
    if (p_hopf is not None and len(run.orbits) > 3 and amp < 2 * amp0 and amp_max > 5 * amp0
            and abs(p - p_hopf) < 1e-3 * max(1.0, abs(p_hopf))):
        return "returned to the starting Hopf point"
    lpcs = [sp_ for sp_ in run.special if sp_.kind == "LPC"]
    if len(lpcs) >= 2 and any(abs(a.orbit.p - lpcs[-1].orbit.p) < 1e-7 * max(1.0, abs(a.orbit.p))
                              and abs(a.orbit.T - lpcs[-1].orbit.T) < 1e-6 * a.orbit.T for a in lpcs[:-1]):
        return "closed: the branch comes back onto itself"
    return None


#: A branch whose period grew past its limit approaches a homoclinic orbit where its
#: parameters moved less than this (relative, at least 1) since the period was half as
#: long: they approach the homoclinic ones exponentially in the period (as 1/T^2 at a
#: saddle-node on the cycle), so over a doubling of a long period they stand still.
SETTLED = 1e-4


def period_growth_end(P: np.ndarray, T: np.ndarray, factor: float) -> str:
    """The end message of a branch or curve whose period has grown past ``factor`` times
    its first one: a homoclinic approach only where its parameters have settled
    (:data:`SETTLED`) since the period was half as long.  Where they still move, the
    period grows for another reason (on this model, the slow depth mode's cycles, whose
    period grows steadily as U/U0 moves) and the message says it is no homoclinic
    approach.

    Parameters
    ----------
    P : numpy.ndarray, shape (k, m)
        The parameters (one or two) of the branch's points so far, the newest last.
    T : numpy.ndarray, shape (k,)
        Their periods (time units of the field: s for the model).
    factor : float
        The period limit, in multiples of the first period.

    Returns
    -------
    str
        Starting "period_growth: ", for the branch's ``end``.
    """
    P, T = np.atleast_2d(np.asarray(P, dtype=float)), np.asarray(T, dtype=float)
    sel = T >= T[-1] / 2
    if sel.sum() < 3:  # too few points since then: the last three
        sel[-3:] = True
    moved = float(np.max(np.ptp(P[sel], axis=0)))
    one = P.shape[1] == 1
    who = "the parameter" if one else "the parameters"
    if np.all(np.ptp(P[sel], axis=0) <= SETTLED * np.maximum(1.0, np.abs(P[-1]))):
        at = f"{P[-1, 0]:.6g}" if one else "(" + ", ".join(f"{v:.6g}" for v in P[-1]) + ")"
        return (f"period_growth: the period grows without bound while {who} stand{'s' if one else ''} still at "
                f"{at} (moved {moved:.1e} since the period was half as long): a homoclinic approach")
    return (f"period_growth: the period grew past {factor:g} times its first while {who} still "
            f"move{'s' if one else ''} ({moved:.2g} since the period was half as long): no homoclinic approach")


def _returning(p: float, amp: float, amp0: float, p_hopf: float | None, other_hopf, amp_max: float) -> float | None:
    """The other Hopf point (of ``other_hopf``) that a cycle of scaled amplitude ``amp``
    at p is returning to, or None: its cycle has shrunk (below 0.03, 5 % of the branch's
    largest ``amp_max`` or, on a branch from the Hopf point p_hopf, 10 times its first
    amplitude amp0) and p is beside the point, nearer it than p_hopf (of two Hopf points
    close together, the branch leaving one is not yet returning at the other).  A branch
    started from an orbit (p_hopf None) has no first amplitude to compare with."""
    small = max(0.03, 0.05 * amp_max) if p_hopf is None else max(10 * amp0, 0.03, 0.05 * amp_max)
    if amp >= small:
        return None
    for h in other_hopf:
        reach = 0.01 * max(1.0, abs(h))
        if p_hopf is not None:
            reach = min(reach, 0.25 * abs(h - p_hopf))
        if abs(h - p) < reach:
            return h
    return None


#: PD or NS between two orbits of a branch: the fold curves' test (the cluster at 1 left out).
_crossing_kind = _circle_crossing


def _lu(J):
    """SuperLU with the minimum-degree ordering of J^T + J: the collocation matrix is
    nearly symmetric in structure, and this ordering keeps the fill-in (and the time)
    about five times below the default."""
    return spla.splu(J, permc_spec="MMD_AT_PLUS_A")


class _Sparse:
    """The fallback of :func:`_factor`: the sparse LU of the whole collocation matrix."""

    def __init__(self, sysm: _System, Y, ref_dX, tangent):
        A, J = sysm.jacobian(Y, ref_dX, tangent)
        self.lu = _lu(A)
        self.transfer = sysm.transfer(Y, J)

    def solve(self, rhs):
        return self.lu.solve(rhs)


def _factor(sysm: _System, Y, ref_dX, tangent):
    """The collocation system's Jacobian at Y, factorised: by condensation of parameters
    (:class:`~workbench.numerics.collocation._Condensed`), or, where an interval's block
    is singular, by SuperLU on the whole matrix.  Either has ``solve(rhs)`` and the
    interval maps ``transfer``.  Raises RuntimeError where the matrix is singular."""
    try:
        return sysm.condensed(Y, ref_dX, tangent)
    except RuntimeError:
        return _Sparse(sysm, Y, ref_dX, tangent)


def _newton(sysm: _System, Y, ref_dX, Y0, tangent, ds, s: ContinuationSettings, exact: bool = True):
    """Newton's method; the factorisation is kept while the corrections shrink fast
    (the chord method), and refreshed when they do not.  Returns (ok, Y, J, iterations)
    with J the factorised Jacobian (:func:`_factor`) at the solution, or with ``exact``
    False the last one Newton's method used (a tangent from it is good to the size of
    the last corrections, enough for a predictor; a fold is located with exact ones)."""
    lu, last = None, np.inf
    for it in range(1, s.max_newton + 1):
        R = sysm.residual(Y, ref_dX, Y0, tangent, ds)
        if lu is None:
            try:
                lu = _factor(sysm, Y, ref_dX, tangent)
            except RuntimeError:  # singular
                return False, Y, None, it
        dY = lu.solve(-R)
        if not np.all(np.isfinite(dY)):
            return False, Y, None, it
        Y = Y + dY
        size = np.sqrt(sysm.dot(dY, dY))
        if size < s.newton_tol * (1.0 + np.sqrt(sysm.dot(Y, Y))):
            if not exact:
                return True, Y, lu, it
            try:
                return True, Y, _factor(sysm, Y, ref_dX, tangent), it
            except RuntimeError:
                return False, Y, None, it
        if size > 0.3 * last:
            lu = None  # slow convergence: a fresh Jacobian next time
        last = size
    return False, Y, None, s.max_newton


def _locate_fold(sysm: _System, Y_prev, tangent, ds, ref_dX, s: ContinuationSettings):
    """The fold between Y_prev and the step ds: where the tangent's dp vanishes (secant on ds)."""
    e = np.zeros(sysm.size)
    e[-1] = 1.0

    def at(step):
        ok, Y, J, _ = _newton(sysm, Y_prev + step * tangent, ref_dX, Y_prev, tangent, step, s)
        if not ok:
            return None
        z = J.solve(e)
        z /= np.sqrt(sysm.dot(z, z))
        return Y, z

    a, b = 0.0, ds
    fa = tangent[-1]
    rb = at(b)
    if rb is None:
        return None
    fb = rb[1][-1]
    best = rb
    r0 = at(0.0)  # the exact tangent at the last point: the one the step came from used a stale Jacobian
    if r0 is not None and np.sign(r0[1][-1]) == np.sign(fb) != np.sign(fa):
        rm = at(-ds)  # so the fold lies behind the last point: search there
        if rm is not None and np.sign(rm[1][-1]) != np.sign(fb):
            a, fa, b, fb, best = -ds, rm[1][-1], 0.0, r0[1][-1], r0
    side = 0  # which end the last two steps kept (Illinois: halve the other's value)
    for _ in range(40):
        if fb == fa:
            break
        c = b - fb * (b - a) / (fb - fa)
        if not (min(a, b) < c < max(a, b)):
            c = 0.5 * (a + b)
        rc = at(c)
        if rc is None:
            break
        fc = rc[1][-1]
        best = rc
        if abs(fc) < 1e-10:
            break
        # regula falsi with the Illinois rule: plain regula falsi keeps one end for ever where
        # the tangent's dp is curved (on a Bautin form whose equilibrium moves 3 states per
        # unit p it stopped after 40 trials 1.2e-5 from the fold)
        if np.sign(fc) == np.sign(fa):
            a, fa = c, fc
            fb = fb / 2 if side == -1 else fb
            side = -1
        else:
            b, fb = c, fc
            fa = fa / 2 if side == 1 else fa
            side = 1
        if abs(b - a) < 1e-12:
            break
    Y, _ = best
    X, T, p = sysm.split(Y)
    mu = floquet(sysm.transfer(Y), sysm.F.f(X[:, :1], p)[:, 0], sysm.scale)
    return Y, mu


def orbit_at(field, orbit: Orbit, p: float, *, scale, settings: ContinuationSettings | None = None):
    """The orbit at parameter value exactly ``p``, corrected from a nearby ``orbit``.

    Natural-parameter Newton: the arclength condition is replaced by p fixed.

    Parameters
    ----------
    field : VectorField
        The vector field.
    orbit : Orbit
        A nearby orbit (the initial guess).
    p : float
        The parameter value wanted.
    scale : array (n,)
        Typical size of each state.
    settings : ContinuationSettings, optional
        Mesh and tolerances (default ``ContinuationSettings()``).

    Returns
    -------
    (Orbit, numpy.ndarray, bool) or None
        The orbit, its Floquet multipliers and whether it is stable; None if Newton's
        method fails.
    """
    s = settings or ContinuationSettings()
    sysm = _System(field, orbit.mesh, np.asarray(scale, dtype=float), orbit.T)
    Y0 = sysm.pack(orbit.X, orbit.T, orbit.p)
    e = np.zeros(sysm.size)
    e[-1] = 1.0  # W[-1] = 1: <Y - Y0, e>_W = p - p0
    ref_dX = sysm.at_gauss(orbit.X)[1]
    Y = Y0.copy()
    Y[-1] = p
    ok, Y, J, _ = _newton(sysm, Y, ref_dX, Y0, e, p - orbit.p, s)
    if not ok:
        return None
    X, T, pp = sysm.split(Y)
    mu = floquet(J.transfer, field.f(X[:, :1], pp)[:, 0], sysm.scale)
    accurate = bool(np.isfinite(mu[0]) and abs(mu[0] - 1.0) < 1e-3)
    return Orbit(X=X, T=float(T), p=float(pp), mesh=orbit.mesh), mu, accurate and bool(np.all(np.abs(mu[1:]) < 1.0))
