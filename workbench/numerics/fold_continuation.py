"""Curves of folds of cycles (LPC) continued in two parameters (issue 24).

A fold of cycles is a periodic orbit where the one-parameter branch turns back: the
matrix of the periodic problem in the orbit's own unknowns,

    A(Y) = [ d(coll)/dX  d(coll)/dT ]        (collocation equations, :mod:`.collocation`)
           [ d(phase)/dX     0      ]        (the integral phase condition)

is singular there (the Floquet multiplier 1 is double).  Following MatCont's minimally
augmented system (Govaerts, Kuznetsov & Dhooge 2005, "Numerical continuation of
bifurcations of limit cycles in MATLAB", SIAM J. Sci. Comput. 27), singularity is the
scalar equation g(Y) = 0, with g from the bordered system

    [ A    b ] [ v ]   [ 0 ]             [ A^T  c ] [ w ]   [ 0 ]
    [ c^T  0 ] [ g ] = [ 1 ],            [ b^T  0 ] [ g ] = [ 1 ],

whose borders b, c approximate A's left and right null vectors (refreshed after every
step: b = w, c = v).  The fold curve is then the solution set of

    collocation(X, T, p1, p2) = 0,  phase(X) = 0,  g(X, T, p1, p2) = 0

in the unknowns (X, T, p1, p2): one more unknown than equations, a curve, followed by
pseudo-arclength continuation exactly as a cycle branch is (:mod:`.continuation`).
Because the curve is followed in arclength and not level by level in one parameter,
it passes its turning points in p1 and in p2 alike.

The gradient of g is  g_Y = -w^T A_Y v  (the bordering lemma).  Its components are
second derivatives of the collocation residual in the direction v, which the code
takes as one difference of the exact sparse Jacobian along v:

    g_Y ~ -[(J(Y + eps v) - J(Y)) / eps]^T w,

one more Jacobian assembly per Newton step instead of one per unknown.  The fold's
location is exact to the corrector's tolerance (g itself has no difference in it);
only Newton's rate depends on eps.

Along the curve the code records where it turns in either parameter, the cusp of cycles
(CPC: where the curve's projection on the parameter plane reverses, both parameter
components of the tangent passing through zero together; located by a secant search on
the step length for the zero of the parameter tangent's component along its direction
before the cusp), and where a non-trivial
Floquet multiplier other than the fold's double 1 crosses the unit circle: at -1 a
fold-flip point (LPPD), as a complex pair a fold-Neimark-Sacker point (LPNS), and
where the real multiplier third nearest 1 passes through it, a 1:1 resonance (R1: 1 a
triple multiplier, where a torus curve ends on the fold curve), each located on the
curve by a secant on the step for the zero of that multiplier's |m| - 1 (m - 1 for R1;
:func:`_locate_on_circle`).  It ends
at the window's edge, where the cycle shrinks to nothing (the curve reaches a
generalized Hopf point), where it comes back to its start (a closed curve), at an
amplitude limit, where the period grows without bound,
after a number of steps, or where Newton's method fails at the smallest step; ``end``
says which.

The same driver continues curves of period doublings (``condition="flip"``) and of
Neimark-Sacker points (``condition="torus"``, :mod:`.torus_system`: unknowns (X, T,
kappa, p1, p2)).  Every point of a torus curve is confirmed by its multipliers (a
complex pair on the unit circle at cos(theta) = kappa, to ``NS_CHECK``).  Its steps
change kappa by ``kappa_step`` at most, so that none goes past a turn of the pair.  A
curve whose pair leaves the circle at the real axis ends at a strong resonance, R1 (1:1,
kappa -> 1) or R2 (1:2, kappa -> -1), its step halved down to ``resonance_ds`` first; one
whose pair touches +1 or -1 and turns on round the circle passes through it, located
where kappa turns (:func:`_resonance_touch`).  Either is recorded as a special point.
A curve whose bordered matrix is singular with no such pair (a monodromy matrix far from
normal) ends ``not_ns``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse.linalg as spla

from workbench.numerics.collocation import Orbit, _adapted
from workbench.numerics.continuation import SMALLEST_STEP_FAILED, period_growth_end
from workbench.numerics.fold_multipliers import _circle_distance, _fold_kind, _r1_crossed
from workbench.numerics.fold_system import _FoldSystem
from workbench.numerics.torus_system import _not_ns, _ns_kappa, _torus_end, _TorusSystem

__all__ = ["FoldSettings", "FoldPoint", "FoldRun", "continue_fold", "fold_at"]


@dataclass(frozen=True)
class FoldSettings:
    """Step control of a fold curve (arclength in the weighted norm of the orbit, p1 and
    p2 / ``p2_scale``)."""

    ds: float = 0.01
    ds_min: float = 1e-6
    ds_max: float = 1.0
    max_steps: int = 400
    newton_tol: float = 1e-9
    max_newton: int = 12
    adapt_every: int = 5
    p2_scale: float = 10.0
    period_growth: float = 25.0  # end: T above this times the first fold's period
    min_amplitude: float = 0.05  # end: the cycle's scaled amplitude below this (a GH point)
    max_parameter_step: float = 0.02  # the most a step moves in (p1, p2 / p2_scale)
    stall_ds: float = 1e-4  # end: ``stall_steps`` steps in a row shorter than this
    stall_steps: int = 20
    kappa_step: float = 0.1  # torus curves: the most a step changes kappa = cos(theta)
    resonance_ds: float = 1e-4  # torus curves: the step at which a strong resonance ahead ends the curve


@dataclass(frozen=True)
class FoldPoint:
    """One fold of cycles: the orbit (at p1 = orbit.p), p2, the Floquet multipliers."""

    orbit: Orbit
    p2: float
    multipliers: np.ndarray


@dataclass
class FoldRun:
    """What :func:`continue_fold` returns: the folds along the curve, in order, its
    special points (kind, index of the fold after which, FoldPoint) and its end."""

    points: list = field(default_factory=list)
    special: list = field(default_factory=list)
    end: str = ""
    newton_steps: int = 0
    tails: int = 0  # times its end was followed again on a finer mesh (the atlas's tails)


def _newton(fs: _FoldSystem, Y, ref_dX, Y0, tangent, ds, s: FoldSettings):
    """Newton's method on the fold system, a fresh Jacobian every iteration (g's gradient
    moves with the borders; the chord method took more time, not less).  Returns (ok, Y,
    J, iterations), J the last Jacobian assembled."""
    for it in range(1, s.max_newton + 1):
        R, J = fs.linearize(Y, ref_dX, Y0, tangent, ds)
        try:
            dY = spla.splu(J, permc_spec="MMD_AT_PLUS_A").solve(-R)
        except RuntimeError:
            return False, Y, None, it
        if not np.all(np.isfinite(dY)):
            return False, Y, None, it
        Y = Y + dY
        if np.sqrt(fs.dot(dY, dY)) < s.newton_tol * (1.0 + np.sqrt(fs.dot(Y, Y))):
            return True, Y, J, it
    return False, Y, None, s.max_newton


def _amplitude(fs: _FoldSystem, Y) -> float:
    """The cycle's largest scaled half swing (64 samples), kept for the last Y asked."""
    last = getattr(fs, "_amplitude_last", None)
    if last is not None and last[0] is Y:
        return last[1]
    a = float(np.max(fs.orbit(Y).half_swing(64) / fs.base.scale))
    fs._amplitude_last = (Y, a)
    return a


def _swing_rate(fs: _FoldSystem, tangent) -> float:
    """How fast a unit step along ``tangent`` changes the cycle's swing: the largest scaled
    half swing (over the mesh nodes) of the tangent's orbit part, at least 1e-3."""
    X = fs.split(tangent)[0]
    return max(float(np.max(0.5 * (X.max(axis=1) - X.min(axis=1)) / fs.base.scale)), 1e-3)


def _next_step(fs: _FoldSystem, s: FoldSettings, ds: float, its: int, Y, Yn, tangent) -> float:
    """The next step's length after a step ds from Y to Yn that took ``its`` Newton
    iterations (``tangent``: the unit tangent at Yn)."""
    if its <= 3:
        ds = min(ds * 1.4, s.ds_max)
    elif its >= 6:
        ds = max(ds * 0.6, s.ds_min)
    # small cycles: small steps, so that no step changes the cycle's swing by more than half
    # of it (a step that moves the cycle bodily, as along the secondary equilibria's
    # curves whose depth offset grows by kilometres, may be longer)
    ds = min(ds, max(0.5 * _amplitude(fs, Yn) / min(1.0, _swing_rate(fs, tangent)), s.ds_min))
    moved = float(np.hypot(Yn[-2] - Y[-2], (Yn[-1] - Y[-1]) / s.p2_scale))
    if moved > s.max_parameter_step:  # a curve drawn by its points: no long chords
        ds = max(ds * s.max_parameter_step / moved, s.ds_min)
    if fs.condition == "torus":  # the pair's angle may turn fast: no step past a resonance unseen
        turned = abs(fs.kappa(Yn) - fs.kappa(Y))
        if turned > s.kappa_step:
            ds = max(ds * s.kappa_step / turned, s.ds_min)
    return ds


def _start(field2, orbit: Orbit, p2: float, scale, s: FoldSettings, period: float | None = None,
           condition: str = "fold"):
    """The fold system (the flip system, the fixed-period system) at an orbit of a
    one-parameter branch, corrected at fixed p2."""
    fs = _make_system(field2, orbit, p2, scale, s, condition, period)
    if fs is None:
        return None
    Y = fs.pack(orbit.X, orbit.T, orbit.p, p2)
    ref_dX = fs.base.at_gauss(orbit.X)[1]
    fs.refresh_borders(Y, ref_dX)
    e = np.zeros(fs.size)
    e[-1] = 1.0 / fs.W[-1]  # <Y - Y0, e>_W = p2 - p2_0
    ok, Y, _, _ = _newton(fs, Y, ref_dX, Y.copy(), e, 0.0, s)
    if not ok:
        return None
    ref_dX = fs.base.at_gauss(fs.split(Y)[0])[1]
    fs.refresh_borders(Y, ref_dX)
    return fs, Y, ref_dX


def _make_system(field2, orbit: Orbit, p2: float, scale, s: FoldSettings, condition: str, period=None):
    """The defining system of ``condition`` on the orbit's mesh (a torus system starts at
    kappa = cos(theta) of the orbit's complex pair; None if it has none)."""
    if condition == "torus":
        fs = _TorusSystem(field2, orbit.mesh, np.asarray(scale, dtype=float), orbit.T, p2, s.p2_scale)
        fs.kappa0 = _ns_kappa(fs.multipliers(fs.pack(orbit.X, orbit.T, orbit.p, p2)))
        return None if fs.kappa0 is None else fs
    return _FoldSystem(field2, orbit.mesh, np.asarray(scale, dtype=float), orbit.T, p2, s.p2_scale, period,
                       condition=condition)


def fold_at(field2, orbit: Orbit, p2: float, p2_target: float, *, scale, settings: FoldSettings | None = None,
            fix: str = "p2", condition: str = "fold") -> FoldPoint | None:
    """The fold of cycles at exactly p2 = ``p2_target`` (or p1, ``fix="p1"``), corrected
    from a nearby fold (``orbit`` at parameters (orbit.p, p2)).

    Parameters
    ----------
    field2 : two-parameter vector field
        ``f(X, (p1, p2))``, ``jac``, and ``dfdp`` returning both parameter derivatives.
    orbit : Orbit
        A nearby fold's orbit (p1 = orbit.p).
    p2 : float
        Its second parameter.
    p2_target : float
        The value of the fixed parameter wanted.
    scale : array (n,)
        Typical size of each state.
    settings : FoldSettings, optional
        Tolerances.
    fix : {"p2", "p1"}
        Which parameter is held at ``p2_target``.
    condition : {"fold", "flip", "torus"}
        A fold of cycles (LPC), a period doubling (PD) or a Neimark-Sacker point (NS).

    Returns
    -------
    FoldPoint or None
        The fold (or period doubling) there, or None if Newton's method fails.
    """
    s = settings or FoldSettings()
    fs = _make_system(field2, orbit, p2, scale, s, condition)
    if fs is None:
        return None
    Y0 = fs.pack(orbit.X, orbit.T, orbit.p, p2)
    ref_dX = fs.base.at_gauss(orbit.X)[1]
    fs.refresh_borders(Y0, ref_dX)
    k = -1 if fix == "p2" else -2
    e = np.zeros(fs.size)
    e[k] = 1.0 / fs.W[k]
    for parts in (1, 2, 4, 8):  # where one Newton solve from the start fails, walk there in parts
        Y, ok = Y0.copy(), True
        for target in np.linspace(Y0[k], p2_target, parts + 1)[1:]:
            Yp = Y.copy()
            Y[k] = target
            ok, Y, _, _ = _newton(fs, Y, ref_dX, Yp, e, target - Yp[k], s)
            if not ok:
                break
            ref_dX = fs.base.at_gauss(fs.split(Y)[0])[1]
            fs.update_borders(Y, ref_dX)
        if ok:
            return FoldPoint(orbit=fs.orbit(Y), p2=float(Y[-1]), multipliers=fs.multipliers(Y))
        ref_dX = fs.base.at_gauss(orbit.X)[1]
        fs.refresh_borders(Y0, ref_dX)
    return None


def _locate_cusp(fs: _FoldSystem, Y, tangent, ds, ref_dX, d, s: FoldSettings):
    """The cusp of cycles between Y and the step ds: where the parameter part of the
    tangent, projected on its direction ``d`` before the cusp, vanishes (secant, or
    bisection where the secant leaves the bracket, on the step length)."""
    w = np.array([1.0, 1.0 / fs.p2_scale])

    def at(step):
        ok, Yn, J, _ = _newton(fs, Y + step * tangent, ref_dX, Y, tangent, step, s)
        if not ok:
            return None
        z = _unit_tangent(fs, J, tangent)
        return Yn, float((z[-2:] * w) @ d)

    a, fa = 0.0, float((tangent[-2:] * w) @ d)
    b, best = ds, at(ds)
    if best is None:
        return Y + ds * tangent
    fb = best[1]
    for _ in range(30):
        if fb == fa or abs(b - a) < 1e-9 * ds:
            break
        c = b - fb * (b - a) / (fb - fa)
        if not (min(a, b) < c < max(a, b)):
            c = 0.5 * (a + b)
        rc = at(c)
        if rc is None:
            break
        best = rc
        if abs(rc[1]) < 1e-9:
            break
        if np.sign(rc[1]) == np.sign(fa):
            a, fa = c, rc[1]
        else:
            b, fb = c, rc[1]
    return best[0]


def _locate_on_circle(fs: _FoldSystem, Y, tangent, ds, ref_dX, kind: str, before, after, s: FoldSettings):
    """The LPPD or LPNS point between the fold Y and the step ds (multipliers ``before``
    and ``after``): the zero of :func:`_circle_distance` along the step
    (:func:`_zero_on_step`).  Returns (Y, multipliers), or None where the bracket does
    not hold (the multiplier that crossed is not the one tracked)."""
    def value(Yc, J):
        mu = fs.multipliers(Yc)
        return _circle_distance(mu, kind), mu

    return _zero_on_step(fs, Y, tangent, ds, ref_dX, s, _circle_distance(before, kind),
                         _circle_distance(after, kind), value, ftol=1e-11)


def _zero_on_step(fs: _FoldSystem, Y, tangent, ds, ref_dX, s: FoldSettings, fa, fb, value, ftol: float):
    """The zero along the step from Y (tangent ``tangent``, length ds) of a function
    whose values at its ends are ``fa`` and ``fb``: the secant (bisection where it
    leaves the bracket) on the step length, each trial point corrected onto the curve
    and ``value(Yc, J)`` -> (f, payload) there (f None: no value).  Returns (Yc,
    payload) of the last point corrected, or None where the bracket does not hold or
    no point corrects."""
    if fa is None or fb is None or np.sign(fa) == np.sign(fb):
        return None
    a, b = 0.0, ds
    best = None
    for _ in range(40):
        c = b - fb * (b - a) / (fb - fa)
        if not (min(a, b) < c < max(a, b)) or abs(c - a) < 1e-3 * abs(b - a) or abs(b - c) < 1e-3 * abs(b - a):
            c = 0.5 * (a + b)
        ok, Yc, J, _ = _newton(fs, Y + c * tangent, ref_dX, Y, tangent, c, s)
        if not ok:
            return best
        fc, payload = value(Yc, J)
        if fc is None:
            return best
        best = (Yc, payload)
        if abs(fc) < ftol or abs(b - a) < 1e-10 * abs(ds):
            break
        if np.sign(fc) == np.sign(fa):
            a, fa = c, fc
        else:
            b, fb = c, fc
    return best


def _unit_tangent(fs: _FoldSystem, J, tangent) -> np.ndarray:
    """The curve's unit tangent from the Jacobian J (whose last row is the old tangent),
    oriented along the old one."""
    e = np.zeros(fs.size)
    e[-1] = 1.0
    z = spla.splu(J, permc_spec="MMD_AT_PLUS_A").solve(e)
    z /= np.sqrt(fs.dot(z, z))
    return z if fs.dot(z, tangent) >= 0 else -z


def _record_special(fs: _FoldSystem, run: FoldRun, Y, tangent, ds, z, Yn, pt: FoldPoint, ref_dX, s: FoldSettings):
    """Turning points, a cusp of cycles (inserted into the curve) and LPPD/LPNS between
    the fold Y (tangent ``tangent``) and the next one Yn (tangent z)."""
    idx = len(run.points) - 1
    for k, name in ((-2, "turn_p1"), (-1, "turn_p2")):
        if np.sign(z[k]) != np.sign(tangent[k]) and tangent[k] != 0:
            run.special.append((name, idx, pt))
    if fs.condition != "fold":
        return
    # the cusp of cycles: the projected tangent reverses in the parameter plane
    pa, pb = tangent[-2:] * [1.0, 1.0 / s.p2_scale], z[-2:] * [1.0, 1.0 / s.p2_scale]
    big = _amplitude(fs, Yn) > 5 * s.min_amplitude  # next to a GH point the curve is ill-posed
    if big and float(pa @ pb) < -0.5 * np.linalg.norm(pa) * np.linalg.norm(pb):
        Yc = _locate_cusp(fs, Y, tangent, ds, ref_dX, pa / np.linalg.norm(pa), s)
        cusp = FoldPoint(orbit=fs.orbit(Yc), p2=float(Yc[-1]), multipliers=fs.multipliers(Yc))
        run.points.append(cusp)  # the curve's tip belongs to the curve
        idx += 1
        run.special.append(("CPC", idx, cusp))
    mu = pt.multipliers
    before = run.points[-1].multipliers
    kind = _fold_kind(before, mu)
    if kind is None and _r1_crossed(before, mu):
        kind = "R1"
    if kind is not None and abs(mu[0] - 1) < 1e-3:
        # located on the step: the point where the multiplier is on the circle belongs to the curve
        got = _locate_on_circle(fs, Y, tangent, ds, ref_dX, kind, before, mu, s)
        if got is None:  # the step's end, as detected
            run.special.append((kind, idx, pt))
            return
        at = FoldPoint(orbit=fs.orbit(got[0]), p2=float(got[0][-1]), multipliers=got[1])
        run.points.append(at)
        run.special.append((kind, idx + 1, at))


#: A torus curve's cos(theta) that turns back within this of +-1 is located where it turns.
RESONANCE_NEAR = 0.05
#: There, |cos(theta)| this close to 1 or beyond is a strong resonance on the curve.
RESONANCE_TOUCH = 1e-4


def _resonance_touch(fs, run: FoldRun, Y, tangent, ds, z, kappa_end: float, ref_dX, s: FoldSettings) -> None:
    """A strong resonance that a torus curve passes through between Y (tangent
    ``tangent``) and the step's end (tangent z): where kappa = cos(theta) turns back near
    +-1 (its derivative along the curve, the tangent's kappa component, changes sign;
    ``kappa_end`` its value at the step's end), the turn is located by the secant on
    that derivative, each point corrected at its arclength from Y; where there |kappa|
    is within RESONANCE_TOUCH of 1 (the pair of multipliers touches +1 or -1 and turns
    on round the circle, as where the cycle's monodromy is a rotation on the pair's
    plane), it is an R1 or R2 point of the curve.
    (Where the pair leaves the circle instead, the step lands on a neutral saddle and the
    curve ends there.)"""
    i = fs.nX + 1
    if max(abs(fs.kappa(Y)), abs(kappa_end)) < 1 - RESONANCE_NEAR:
        return
    # the last point corrected is the turn's (next to the touch the torus system is singular)
    got = _zero_on_step(fs, Y, tangent, ds, ref_dX, s, float(tangent[i]), float(z[i]),
                        lambda Yc, J: (float(_unit_tangent(fs, J, tangent)[i]), None), ftol=1e-5)
    Yt = None if got is None else got[0]
    if Yt is not None and abs(fs.kappa(Yt)) >= 1.0 - RESONANCE_TOUCH:
        at = FoldPoint(orbit=fs.orbit(Yt), p2=float(Yt[-1]), multipliers=fs.multipliers(Yt))
        run.special.append(("R1" if fs.kappa(Yt) > 0 else "R2", len(run.points) - 1, at))


def _closed(run: FoldRun, s: FoldSettings) -> bool:
    """The newest point is back at the start (a closed curve): within one longest
    parameter step of it, with the same period, after leaving it by more than that."""
    pts = run.points
    if len(pts) < 6:
        return False
    a, b = pts[0], pts[-1]
    away = max(float(np.hypot(p.orbit.p - a.orbit.p, (p.p2 - a.p2) / s.p2_scale)) for p in pts[1:-1])
    near = float(np.hypot(b.orbit.p - a.orbit.p, (b.p2 - a.p2) / s.p2_scale))
    same_period = abs(b.orbit.T - a.orbit.T) < 0.01 * a.orbit.T
    return away > 3 * s.max_parameter_step and near < s.max_parameter_step and same_period


def _end(fs: _FoldSystem, pt: FoldPoint, Yn, T0: float, s: FoldSettings, p1_range, p2_range,
         stop_amplitude, closed: bool = False, points=(), short: int = 0) -> str | None:
    """Why the curve ends at its newest fold, or None (``points``: the curve's points so
    far, the newest last; ``short``: how many steps in a row were shorter than
    ``s.stall_ds``)."""
    o = pt.orbit
    if short >= s.stall_steps:
        return (f"stalled: {short} steps in a row shorter than {s.stall_ds:g} (Newton's method converging "
                f"slowly) at ({o.p:.6g}, {pt.p2:.6g})")
    if stop_amplitude is not None and stop_amplitude(o):
        return "amplitude_limit"
    if not (p1_range[0] <= o.p <= p1_range[1] and p2_range[0] <= pt.p2 <= p2_range[1]):
        return "window_edge"
    if o.T > s.period_growth * T0:
        pts = list(points) or [pt]
        return period_growth_end(np.array([[q.orbit.p, q.p2] for q in pts]), np.array([q.orbit.T for q in pts]),
                                 s.period_growth)
    if closed:
        return "closed: the curve comes back to its start"
    if fs.condition == "torus" and _amplitude(fs, Yn) < s.min_amplitude:
        return "equilibrium: the cycle shrinks onto the equilibrium (a double-Hopf or zero-Hopf point)"
    if fs.condition == "fold" and _amplitude(fs, Yn) < s.min_amplitude:
        return "GH: the cycle shrinks to the equilibrium (a generalized Hopf point)"
    return None


def continue_fold(field2, orbit: Orbit, p2: float, *, scale, direction: float = 1.0,
                  settings: FoldSettings | None = None, p1_range=(-np.inf, np.inf), p2_range=(-np.inf, np.inf),
                  stop_amplitude=None, condition: str = "fold") -> FoldRun:
    """Continue a fold of cycles in two parameters (see the module's docstring).

    With ``condition="flip"`` the curve is one of period doublings (PD: a Floquet
    multiplier -1, the flip system of :mod:`.fold_system`), started at a PD point of a
    one-parameter branch.  With ``condition="period"`` the fold condition is replaced by T = the starting
    orbit's period: a cycle of fixed large period continued in two parameters is the
    collocation approximation of a homoclinic curve (AUTO's and MatCont's classical
    method; the error in the parameters shrinks exponentially with the period).

    Parameters
    ----------
    field2 : two-parameter vector field
        ``n``; ``f(X, (p1, p2))`` (n, N); ``jac`` (N, n, n); ``dfdp`` (2, n, N).
    orbit : Orbit
        A fold (or period doubling) found on a one-parameter branch (p1 = orbit.p), the
        start; corrected onto the curve at its p2 first.
    p2 : float
        The second parameter there.
    scale : array (n,)
        Typical size of each state (the arclength norm uses x / scale).
    direction : {1.0, -1.0}
        Which way along the curve: the sign of the start tangent's p2 component (its p1
        component where p2's is nil).
    settings : FoldSettings, optional
        Step control.
    p1_range, p2_range : (lo, hi)
        The window; the curve ends at its edge.
    stop_amplitude : callable(Orbit) -> bool, optional
        True where the cycle has grown beyond the largest amplitude wanted.
    condition : {"fold", "flip", "period"}
        The curve's defining condition: a fold of cycles, a period doubling, or a fixed
        period.

    Returns
    -------
    FoldRun
        The folds (or fixed-period cycles) along the curve, the start first, its special
        points (turns in p1 and p2, CPC, LPPD, LPNS, R1) and why it ended.
    """
    s = settings or FoldSettings()
    run = FoldRun()
    if condition not in ("fold", "flip", "period", "torus"):
        raise ValueError(f"condition must be 'fold', 'flip', 'torus' or 'period', not {condition!r}")
    start = _start(field2, orbit, p2, scale, s, period=float(orbit.T) if condition == "period" else None,
                   condition=condition if condition in ("flip", "torus") else "fold")
    if start is None:
        run.end = "no_convergence: the starting fold did not correct"
        return run
    fs, Y, ref_dX = start
    if fs.condition == "torus":
        why = _not_ns(fs, Y, fs.multipliers(Y))
        if why is not None:
            run.end = why
            return run
    guess = np.zeros(fs.size)
    guess[-1] = direction
    guess[-2] = 1e-3 * direction
    tangent = fs.tangent(Y, ref_dX, guess)
    if abs(tangent[-1]) < 1e-8:
        guess[-2] = direction
        tangent = fs.tangent(Y, ref_dX, guess)
    T0 = fs.split(Y)[1]
    mu = fs.multipliers(Y)
    run.points.append(FoldPoint(orbit=fs.orbit(Y), p2=float(Y[-1]), multipliers=mu))
    ds = s.ds
    steps = short = 0
    while steps < s.max_steps:
        Yn = Y + ds * tangent
        ok, Yn, J, its = _newton(fs, Yn, ref_dX, Y, tangent, ds, s)
        run.newton_steps += its
        if not ok:
            if ds / 2 < s.ds_min:
                run.end = SMALLEST_STEP_FAILED
                break
            ds /= 2
            continue
        if fs.condition == "torus" and abs(fs.kappa(Yn)) >= 1.0 and ds / 2 >= s.resonance_ds:
            ds /= 2  # the pair meets the real axis ahead (a strong resonance): close in on it
            continue
        steps += 1
        short = short + 1 if ds < s.stall_ds else 0
        z = _unit_tangent(fs, J, tangent)
        mu = fs.multipliers(Yn)
        pt = FoldPoint(orbit=fs.orbit(Yn), p2=float(Yn[-1]), multipliers=mu)
        _record_special(fs, run, Y, tangent, ds, z, Yn, pt, ref_dX, s)
        if fs.condition == "torus":
            _resonance_touch(fs, run, Y, tangent, ds, z, fs.kappa(Yn), ref_dX, s)
        run.points.append(pt)
        # a torus curve keeps no point that is no NS point, whatever else ends it there
        end = _torus_end(fs, run, Yn, mu) if fs.condition == "torus" else None
        if end is None:
            end = _end(fs, pt, Yn, T0, s, p1_range, p2_range, stop_amplitude, closed=_closed(run, s),
                       points=run.points, short=short)
        if end is not None:
            run.end = end
            break
        ds = _next_step(fs, s, ds, its, Y, Yn, z)
        Y, tangent = Yn, z
        ref_dX = fs.base.at_gauss(fs.split(Y)[0])[1]
        if s.adapt_every and steps % s.adapt_every == 0:
            new = _adapted(fs.base.mesh, fs.split(Y)[0])
            Y, tangent = fs.remesh(Y, tangent, new)
            tangent /= np.sqrt(fs.dot(tangent, tangent))
            ref_dX = fs.base.at_gauss(fs.split(Y)[0])[1]
            fs.refresh_borders(Y, ref_dX)
        elif fs.last_null is not None:  # the null vectors of the corrector's last iterate: b = w, c = v
            fs.adopt_null()
    else:
        run.end = "max_steps"
    return run
