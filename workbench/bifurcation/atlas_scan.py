"""The atlas's scan (issue 24): the cycle branches of every Hopf point at a set of T_C'
levels, on a coarse mesh, and the folds, period doublings and Neimark-Sacker points on
them that start the atlas's curves (:mod:`workbench.bifurcation.atlas`).

A branch runs on 16 mesh intervals (:data:`SCAN_NTST`; a rate-limited servo's on the 80
of its cycle branches); where Newton's method fails, its tail is followed again on
:data:`TAIL_NTST`.  A fold found there starts a curve only if it is still a
fold on a finer mesh, and then on the first mesh that resolves it (:func:`_fold_start_mesh`):
on ``suboff-slow`` the cycles of the slow depth mode (periods 2600 s) show folds on 16
intervals that are gone on 32, 64 and 128 (the same branches followed on those meshes
from their Hopf points have none), and each had started a curve of spurious folds with a
spurious cusp; on ``suboff-servo`` a fold found on 64 intervals lies more than 1e-4 from
the fold on twice the mesh, and starts on 128.
"""

from __future__ import annotations

import numpy as np

#: Two folds closer than this (U/U0, and T_C'/10) and ``SAME_THETA_DEG`` in pitch
#: amplitude lie on one curve.
SAME_FOLD = 2e-3
SAME_THETA_DEG = 2.0


def _hopf_points(design, T: float) -> list:
    """(U/U0, omega) of every Hopf crossing of the map's row at T_C' = T
    (:func:`~workbench.model.loop.family_member`: for explicit gains their poles scaled
    in time, as the map and the fold curves have them, not ``--tc``'s pole placement)."""
    from workbench.linear.crossings import find_crossings
    from workbench.model.loop import family_member

    return [(c.u_ratio, c.omega) for c in find_crossings(family_member(design, T)).crossings
            if c.kind == "hopf" and c.omega > 0]


#: Mesh intervals of a scanned branch's tail where Newton's method failed on the coarse
#: mesh: the long-period cycles of the slow depth mode need them (on ``suboff-slow`` at
#: T_C' 3.9 the branch from U/U0 1.005 stops at 31 deg on 16 intervals and reaches the
#: amplitude limit on 64).
TAIL_NTST = 64


#: The scan's mesh (intervals); a design whose servo has a rate limit is scanned on the
#: mesh of its cycle branches, :data:`~workbench.bifurcation.cycles.RATE_LIMIT_NTST`: the
#: clip's corners are short beside a period, and on 16 intervals ``suboff-servo``'s
#: branches showed folds by the dozen that are none on twice the mesh.
SCAN_NTST = 16


def _scan_branch(design, T: float, hopf: tuple, drag: bool, max_amplitude_deg: float, max_steps: int = 150,
                 ntst: int | None = None, others=()) -> tuple:
    """The special points (LPC, PD, NS) of the cycle branch from the Hopf point ``hopf``
    = (U/U0, omega) of level flight, or (U/U0, omega, x) of the equilibrium x, at T_C' =
    T, its state scale and a record of how it ended.

    The branch runs on a coarse mesh (each point is corrected on its defining system
    later).  It ends where it returns to the equilibrium at one of the level's
    ``others`` Hopf points (U/U0): a bridge, whose shrinking cycles are no folds.  Where
    Newton's method failed, its tail is followed again from six orbits before the
    failure on :data:`TAIL_NTST` intervals (up to twice).  A branch that runs out of
    steps is not followed further (the record says so: on the baseline the two at
    T_C' 30 creep, and 300 more steps found nothing in 2 s)."""
    from workbench.bifurcation.cycles import RATE_LIMIT_NTST, _state_scale
    from workbench.model.loop import family_member
    from workbench.model.vectorfield import dive_plane_field
    from workbench.numerics.continuation import ContinuationSettings, continue_cycle, continue_from_hopf

    field_ = dive_plane_field(family_member(design, T), drag=drag)  # the map's row, as the fold curves
    if ntst is None:
        ntst = SCAN_NTST if field_.rate_limit is None else RATE_LIMIT_NTST
    limit = np.radians(max_amplitude_deg)
    scale = _state_scale(design, hopf[1], field_.n)
    if len(hopf) > 2:  # about a secondary equilibrium: its depth offset (m) is depth's scale if larger
        scale[3] = max(scale[3], abs(float(hopf[2][3])))
    others = tuple(float(h) for h in others if abs(h - hopf[0]) > 1e-9)
    run = continue_from_hopf(field_, hopf[0], hopf[1], scale=scale, p_range=design.u_ratio_range,
                             settings=ContinuationSettings(max_steps=max_steps, ntst=ntst, ds_max=0.3),
                             stop_amplitude=lambda o: o.half_swing(200)[0] > limit, other_hopf=others,
                             equilibrium=hopf[2] if len(hopf) > 2 else None)
    special, orbits, end, tails = list(run.special), run.orbits, run.end, 0
    while tails < 2 and len(orbits) >= 2 and end.startswith("no_convergence"):
        k = max(0, len(orbits) - 6)
        o, nxt = orbits[k], orbits[k + 1]
        fine = max(TAIL_NTST, 2 * o.mesh.ntst)
        tail = continue_cycle(field_, _on_mesh(o, fine), scale=scale, direction=1.0 if nxt.p >= o.p else -1.0,
                              settings=ContinuationSettings(max_steps=max_steps, ntst=fine, ds_max=0.3),
                              p_range=design.u_ratio_range, stop_amplitude=lambda o: o.half_swing(200)[0] > limit,
                              other_hopf=others + (float(hopf[0]),))  # a tail may return to the branch's own start
        tails += 1
        if tail is None or not tail.orbits:
            break
        special += [sp for sp in tail.special if not any(_same_point(sp.orbit, q.orbit) for q in special)]
        orbits, end = tail.orbits, tail.end
    last = orbits[-1] if orbits else None
    record = {"T_C": float(T), "hopf_u_ratio": float(hopf[0]), "end": end, "tails": tails,
              "last_u_ratio": None if last is None else float(last.p),
              "last_period": None if last is None else float(last.T),
              "last_theta_deg": None if last is None else _theta_deg(last),
              "special": len(special)}
    return special, scale, record


def _same_point(a, b) -> bool:
    """Two orbits that are one special point found twice (the coarse branch and its tail)."""
    return (abs(a.p - b.p) < SAME_FOLD and abs(a.T - b.T) < 1e-3 * a.T
            and abs(_theta_deg(a) - _theta_deg(b)) < SAME_THETA_DEG)


def _onto(orbit, mesh):
    """The orbit interpolated onto another mesh."""
    from workbench.numerics.collocation import Orbit, evaluate

    return Orbit(X=evaluate(orbit.X, orbit.mesh, mesh.node_times()), T=orbit.T, p=orbit.p, mesh=mesh)


def _on_mesh(orbit, ntst: int):
    """The orbit on a uniform mesh of ``ntst`` intervals (adapted again as it goes)."""
    from workbench.numerics.collocation import Mesh

    return orbit if ntst == orbit.mesh.ntst else _onto(orbit, Mesh.uniform(ntst, orbit.mesh.ncol))


def _split(orbit, k: int):
    """The orbit on its own mesh with each interval cut into ``k`` equal ones: k times the
    intervals, placed where the orbit's adapted mesh put its own (a uniform mesh of as
    many can resolve a rate-limited servo's corners worse than the adapted one)."""
    from workbench.numerics.collocation import Mesh

    if k == 1:
        return orbit
    t, h = orbit.mesh.t, orbit.mesh.h
    return _onto(orbit, Mesh(t=np.append((t[:-1, None] + h[:, None] * (np.arange(k) / k)[None, :]).ravel(), 1.0),
                             ncol=orbit.mesh.ncol))


def _branch_folds(design, T: float, hopf: tuple, drag: bool, max_amplitude_deg: float, max_steps: int = 150,
                  ntst: int | None = None, kinds=("LPC",), others=()) -> list:
    """(orbit, scale) of every fold (and PD point, with ``kinds``: (orbit, scale, kind))
    on the cycle branch from the Hopf point ``hopf`` at T_C' = T (:func:`_scan_branch`)."""
    special, scale, _ = _scan_branch(design, T, hopf, drag, max_amplitude_deg, max_steps, ntst, others)
    if kinds == ("LPC",):
        return [(s.orbit, scale) for s in special if s.kind == "LPC"]
    return [(s.orbit, scale, s.kind) for s in special if s.kind in kinds]


def _theta_deg(orbit) -> float:
    return float(np.degrees(orbit.half_swing(200)[0]))


#: Mesh intervals of a period-doubling curve: its cycles are strongly unstable along much
#: of it (multipliers to 1e5), where 16 intervals lose Newton's convergence.
PD_NTST = 32


def _refined(orbit):
    """The orbit on a uniform mesh of PD_NTST intervals, or of its own where that is finer
    (a rate-limited servo's scan), adapted again as the curve goes."""
    return _on_mesh(orbit, max(PD_NTST, orbit.mesh.ntst))


#: A scanned fold starts its curve on the first mesh, from the scan's own doubling while
#: below :data:`FOLD_MESH_MAX` intervals, whose fold lies within this (U/U0) of the fold on
#: twice that mesh (:func:`_fold_start_mesh`).  On the shipped smooth designs the scan's
#: own mesh does (genuine folds agree to 1e-6); the slow design's mesh artefacts have no
#: fold on twice the mesh at all; on ``suboff-servo`` the rate limit's corners put the
#: fold at T_C' 15.19 (24 deg) more than this from its place on twice the 64 intervals
#: it was found on, so that the old test (a fold within this of the fold on twice the
#: mesh, or none) passed or refused it by rounding.
FINER_MESH_AGREEMENT = 1e-4
FOLD_MESH_MAX = 128


def _fold_start_mesh(design, T: float, orbit, scale, drag: bool):
    """(the fold ``orbit`` of the scan, at T_C' = T, on the first mesh that resolves it,
    None) or (None, why not): a fold resolves on a mesh whose fold lies within
    :data:`FINER_MESH_AGREEMENT` in U/U0 of the fold on twice the mesh (each corrected
    on the fold system from the orbit on its own mesh with every interval cut in 2, 4,
    ... (:func:`_split`), or where Newton's method fails from there, on a uniform mesh
    of as many intervals; on its own mesh the orbit itself).  The meshes double from the
    orbit's while they are below :data:`FOLD_MESH_MAX` intervals.  None where some mesh has no fold there (the scan's
    mesh artefacts) or none of them resolves it."""
    from workbench.model.vectorfield import two_parameter_field
    from workbench.numerics.fold_continuation import fold_at

    field2 = two_parameter_field(design, drag=drag)
    folds = {orbit.mesh.ntst: orbit}

    def on(ntst):
        if ntst not in folds:  # Newton's method may fail from one of the two meshes and not the other
            got = fold_at(field2, _split(orbit, ntst // orbit.mesh.ntst), T, T, scale=scale)
            if got is None:
                got = fold_at(field2, _on_mesh(orbit, ntst), T, T, scale=scale)
            folds[ntst] = None if got is None else got.orbit
        return folds[ntst]

    ntst = orbit.mesh.ntst
    while True:
        a, b = on(ntst), on(2 * ntst)
        if a is None or b is None:
            return None, f"no fold on {2 * ntst if a is not None else ntst} intervals"
        if abs(a.p - b.p) < FINER_MESH_AGREEMENT:
            return a, None
        if ntst >= FOLD_MESH_MAX:
            return None, f"not resolved: {abs(a.p - b.p):.1e} in U/U0 from the fold on {2 * ntst} intervals"
        ntst *= 2


#: An NS start's mesh: the first of these (intervals) on which the orbit's pair of
#: multipliers nearest the unit circle agrees with the pair on twice the mesh to
#: :data:`NS_MESH_AGREEMENT` (modulus and cos(theta)).  The torus of a slow cycle is the
#: fast pair's: on ``designs/codim2-hh-suboff.toml`` beside its HH point the fast pair
#: turns 22 times in one slow period, and on 32 intervals its multipliers came out
#: 0.71 +- 0.41i against 0.00 +- 0.81i on 64 or more.
NS_MESHES = (PD_NTST, 64, 128)
NS_MESH_AGREEMENT = 1e-3


def _ns_start_mesh(design, T: float, orbit, scale, drag: bool):
    """(the NS point ``orbit`` (of the scan, at T_C' = T) on the first mesh of
    :data:`NS_MESHES` that resolves its pair of multipliers (the pair agrees with the one
    on twice the mesh), the pair's cos(theta) there), or None where none does."""
    from workbench.model.loop import family_member
    from workbench.model.vectorfield import dive_plane_field
    from workbench.numerics.continuation import orbit_at
    from workbench.numerics.torus_system import _ns_pair

    field_ = dive_plane_field(family_member(design, T), drag=drag)
    got = {}

    def pair_on(ntst):
        if ntst not in got:
            r = orbit_at(field_, _on_mesh(orbit, ntst), orbit.p, scale=scale)
            got[ntst] = None if r is None else (r[0], _ns_pair(r[1]))
        return got[ntst]

    for ntst in [m for m in NS_MESHES if m >= orbit.mesh.ntst] or [orbit.mesh.ntst]:  # none coarser than the scan's
        a, b = pair_on(ntst), pair_on(2 * ntst)
        if a is None or b is None or a[1] is None or b[1] is None:
            continue
        if (abs(abs(a[1]) - abs(b[1])) < NS_MESH_AGREEMENT
                and abs(a[1].real / abs(a[1]) - b[1].real / abs(b[1])) < NS_MESH_AGREEMENT):
            o, m = _on_circle(field_, *a, scale) or a
            return o, float(m.real / abs(m))
    return None


def _on_circle(field_, orbit, pair, scale):
    """(orbit, pair) where the pair of multipliers is on the unit circle: the secant on
    |pair| - 1 in U/U0 from ``orbit`` (whose pair is ``pair``), each orbit corrected at
    fixed U/U0; None where it does not converge within 0.05 of the start.  The scan's NS
    point is the first orbit past the crossing, whose pair may be 0.3 off the circle, and
    there the torus system's Newton method can go to kappa = 1 (the trivial multiplier
    makes (M - I)^2 singular on a plane at every cycle): on ``codim2-hh-suboff`` at T_C'
    2.5592 it did, from a pair at modulus 0.66."""
    from workbench.numerics.continuation import orbit_at
    from workbench.numerics.torus_system import _ns_pair

    def g(o, p):
        r = orbit_at(field_, o, p, scale=scale)
        m = None if r is None else _ns_pair(r[1])
        return None if m is None else (r[0], m, abs(m) - 1.0)

    a = (orbit, pair, abs(pair) - 1.0)
    b = g(orbit, orbit.p + 1e-4 * max(1.0, abs(orbit.p)))
    for _ in range(12):
        if b is None or b[2] == a[2]:
            return None
        if abs(b[2]) < 1e-10:
            return b[0], b[1]
        p = b[0].p - b[2] * (b[0].p - a[0].p) / (b[2] - a[2])
        if abs(p - orbit.p) > 0.05:
            return None
        a, b = b, g(b[0], p)
    return None


def _scan_task(item) -> tuple:
    """One scanned Hopf point: ([(T_C', orbit, scale, start)] of its branch's folds, PD
    and NS points, [the branch's record]).  A fold starts on the first mesh that resolves
    it (:func:`_fold_start_mesh`); one that is none on a finer mesh, or that no mesh
    resolves, starts nothing, and the record lists it under ``refused_folds`` with
    ``why``.  An NS point starts on the first mesh that resolves its pair
    (:func:`_ns_start_mesh`), or, where none does, nothing (``unresolved_ns``)."""
    _, design, (T, hopf, others), drag, max_amplitude_deg, _ = item
    special, sc, record = _scan_branch(design, T, hopf, drag, max_amplitude_deg, others=others)
    starts, refused, unresolved = [], [], []
    for s in special:
        if s.kind not in ("LPC", "PD", "NS"):
            continue
        orbit, extra = (None if s.kind == "NS" else _refined(s.orbit) if s.kind == "PD" else s.orbit), {}
        if s.kind == "LPC":
            orbit, why = _fold_start_mesh(design, T, s.orbit, sc, drag)
            if orbit is None:
                refused.append({"u_ratio": float(s.orbit.p), "period": float(s.orbit.T),
                                "theta_deg": _theta_deg(s.orbit), "mesh_ntst": int(s.orbit.mesh.ntst), "why": why})
                continue
            if orbit.mesh.ntst != s.orbit.mesh.ntst:
                extra = {"fold_u_ratio": float(orbit.p), "mesh_ntst": int(orbit.mesh.ntst)}
        if s.kind == "NS":
            got = _ns_start_mesh(design, T, s.orbit, sc, drag)
            if got is None:
                unresolved.append({"u_ratio": float(s.orbit.p), "period": float(s.orbit.T),
                                   "theta_deg": _theta_deg(s.orbit), "largest_ntst": 2 * NS_MESHES[-1]})
                continue
            orbit, extra = got[0], {"kappa": got[1]}
        starts.append((T, orbit, sc,
                       {"kind": "scan", "u_ratio": float(s.orbit.p), "T_C": float(T),
                        "fold_u_ratio": float(s.orbit.p), "fold_T_C": float(T), "curve": s.kind, **extra}))
    record["refused_folds"] = refused
    record["unresolved_ns"] = unresolved
    return starts, [record]
