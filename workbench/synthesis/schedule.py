"""Gain-scheduled autopilots over the speed envelope, certified by LMIs and then verified.

The schedule's gains are linear in u = U/U0 between knots.  On a cell [a, b] between
two knots, with u = a + h t (h = b - a, t in [0, 1]) and the plant in dimensionless form
(:func:`~workbench.model.plant.dimensionless_parts`: A(u) = A0 + u A1, B(u) = u^2 b),
one Lyapunov matrix Q of the cell and Y_a = K_a Q, Y_b = K_b Q at its knots make

    G(t) = A(u) Q - B(u) (Y_a (1 - t) + Y_b t)

a cubic in t whose coefficients are linear in (Q, Y_a, Y_b).  Every frozen-speed
requirement is an LMI in G(t): the decay He(G) + 2 sigma(u) Q < 0 (sigma(u) =
``decay_per_length`` u / T_C, affine in t) and the damping cone (Chilali & Gahinet
1996).  A matrix polynomial whose Bernstein coefficients on [0, 1] are all negative
definite is negative definite on the whole cell (a convex combination of them), so the
cell's Bernstein coefficients are imposed: a sufficient condition at *every* speed of
the cell, not at sample points.  The ellipsoid {x' Q^-1 x <= 1} holds the standard
disturbance and bounds |K(u) x| by the deflection limit there (affine in t: the two
knots suffice).  With ``robust``, the decay LMIs hold for a set of vehicles of the
coefficient box (the nominal, the one-coefficient vertices and the vertices the
robustness proof reports), each with its own plant.

Cells are designed from U0 outward: the first cell's two knot gains are free, every
next cell starts from the gains already fixed at its inner knot (Y_inner = K_inner Q,
still linear in Q), so the schedule is continuous.  A cell whose LMIs are infeasible is
split in two (knots where they are needed) down to ``min_width``.

The certificate is then **verified** independently: the exact crossings of the
scheduled loop on every piece (nominal vehicle: stable over the envelope), the
robustness proof of the decay (``robust_interval`` with ``decay_per_u``: every pole left
of -sigma(u) over the envelope, for the nominal vehicle or for the whole box), a
rate-of-speed-change certificate (a Lyapunov matrix P(u) continuous and affine per cell
with A_cl' P + P A_cl +- rho P'(u) < 0, again by Bernstein coefficients, bisected for the
largest rate), the plane deflection of simulated disturbances at several speeds, and a
simulated speed ramp through the envelope and back.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from workbench.model.design import Design
from workbench.model.dynamics import reduced_model
from workbench.model.plant import dimensionless_parts
from workbench.numerics.polynomials import bernstein_coefficients
from workbench.synthesis.lmi import CANDIDATE_STATUSES, INFEASIBLE_STATUSES, solve_quietly
from workbench.synthesis.rate import rate_certificate

__all__ = ["ScheduleRequirements", "ScheduleResult", "design_schedule", "rate_certificate", "cell_lmi",
           "write_schedule"]


@dataclass(frozen=True)
class ScheduleRequirements:
    """What the scheduled autopilot must do over the envelope.

    Attributes
    ----------
    envelope : (float, float)
        The speeds (U/U0) it must cover.
    decay_per_length : float
        Every pole's real part below -decay_per_length (U/U0) / T_C (1/s; T_C = T_C' L / U0):
        each mode settles within 1 / decay_per_length T_C' boat lengths travelled.
    damping_deg : float or None
        Poles within this half-angle (deg) of the negative real axis.
    delta_max : float
        Plane deflection bound (rad) for the disturbance.
    disturbance : tuple of 4
        The disturbance state (theta rad, w m/s, q rad/s, z m).
    rate : float
        The rate of speed change (m/s^2) the verification asks the certificate for.
    robust : bool
        Impose the LMIs for vehicles of the coefficient box too, and prove the decay
        for the whole box.
    min_width : float
        The narrowest cell (U/U0) a failing cell is split down to.
    fixed_gains : bool
        One gain row for the whole envelope (robust fixed gains: one cell, one Lyapunov
        matrix for every speed) instead of a schedule.
    """

    envelope: tuple = (0.35, 2.0)
    decay_per_length: float = 0.8
    damping_deg: float | None = 75.0
    delta_max: float = 0.4
    disturbance: tuple = (0.0, 0.03, 0.0, 0.0)
    rate: float = 0.05
    robust: bool = False
    min_width: float = 0.02
    fixed_gains: bool = False

    def to_dict(self) -> dict:
        return {"envelope": list(self.envelope), "decay_per_length": self.decay_per_length,
                "damping_deg": self.damping_deg, "delta_max_deg": float(np.degrees(self.delta_max)),
                "disturbance": list(self.disturbance), "rate_m_s2": self.rate, "robust": self.robust,
                "min_width": self.min_width, "fixed_gains": self.fixed_gains}


def _he(M):
    return M + M.T


def _monomials_G(A0h, A1h, bh, a: float, h: float, Q, Ya, Yb):
    """The monomial coefficients (t^0..t^3) of G(t) = A(u) Q - B(u) Y(t) on the cell."""
    dY = Yb - Ya
    return [(A0h + a * A1h) @ Q - (a * a) * (bh @ Ya),
            h * (A1h @ Q) - (a * a) * (bh @ dY) - (2 * a * h) * (bh @ Ya),
            -(2 * a * h) * (bh @ dY) - (h * h) * (bh @ Ya),
            -(h * h) * (bh @ dY)]


def _region_coefficients(G: list, Q, a: float, h: float, sigma1: float, cone):
    """Bernstein coefficients of the decay LMI (and of the damping cone's) on the cell."""
    import cvxpy as cp

    decay = [_he(G[0]) + (2 * sigma1 * a) * Q, _he(G[1]) + (2 * sigma1 * h) * Q, _he(G[2]), _he(G[3])]
    out = list(bernstein_coefficients(decay))
    if cone is not None:
        s, c = cone
        blocks = [cp.bmat([[s * _he(g), c * (g - g.T)], [c * (g.T - g), s * _he(g)]]) for g in G]
        out += bernstein_coefficients(blocks)
    return out


def cell_lmi(plants: list, a: float, b: float, req: ScheduleRequirements, T_C: float, t_scale: np.ndarray,
             fixed: dict | None = None, margin: float = 1e-7, same_gains: bool = False):
    """Solve the LMIs of one cell [a, b] (U/U0); the knot gains (SI) or None.

    Parameters
    ----------
    plants : list of (A0h, A1h, bh)
        The dimensionless plants the decay LMIs must hold for, the nominal first (the
        damping cone is imposed on it alone).
    a, b : float
        The cell (U/U0).
    req : ScheduleRequirements
        The requirements.
    T_C : float
        T_C' (dimensionless) of the decay requirement.
    t_scale : numpy.ndarray
        The state scales (SI = t * dimensionless).
    fixed : dict, optional
        {"a" or "b": gains (SI)} already fixed at that knot.
    margin : float
        How strictly each LMI must hold.
    same_gains : bool
        One gain row for the whole cell (fixed gains, with one Lyapunov matrix Q for
        every speed of it: quadratic stability).

    Returns
    -------
    dict or None
        {"a": K_a, "b": K_b (SI), "Q": Q, "s": the deflection bound squared, "worst":
        the largest eigenvalue of any "< 0" LMI checked with the numbers}; None when
        infeasible or when the solver's answer does not verify.
    """
    import cvxpy as cp

    fixed = fixed or {}
    n = 4
    eye = np.eye(n)
    Q = cp.Variable((n, n), symmetric=True)
    Y = {k: (np.asarray(fixed[k], dtype=float) * t_scale)[None, :] @ Q if k in fixed else cp.Variable((1, n))
         for k in ("a", "b")}
    if same_gains:
        Y["b"] = Y["a"]
    s = cp.Variable()
    h = b - a
    sigma1 = req.decay_per_length / T_C
    cone = None if req.damping_deg is None else (np.sin(np.radians(req.damping_deg)),
                                                 np.cos(np.radians(req.damping_deg)))
    cons = [Q >> margin * eye, s <= req.delta_max ** 2]
    for i, (A0h, A1h, bh) in enumerate(plants):  # the damping cone for the nominal plant (the first)
        G = _monomials_G(A0h, A1h, bh, a, h, Q, Y["a"], Y["b"])
        for M in _region_coefficients(G, Q, a, h, sigma1, cone if i == 0 else None):
            cons.append(M << -margin * np.eye(M.shape[0]))
    x0 = (np.asarray(req.disturbance, dtype=float) / t_scale)[:, None]
    cons.append(cp.bmat([[np.eye(1), x0.T], [x0, Q]]) >> 0)
    for k in ("a", "b"):
        cons.append(cp.bmat([[cp.reshape(s, (1, 1), order="C"), Y[k]], [Y[k].T, Q]]) >> 0)
    prob = cp.Problem(cp.Minimize(s), cons)
    status = solve_quietly(prob)
    if status in INFEASIBLE_STATUSES or status not in CANDIDATE_STATUSES or Q.value is None:
        return None
    Qv = Q.value
    Yv = {k: (Y[k].value if not isinstance(Y[k], np.ndarray) and k not in fixed else
              (np.asarray(fixed[k]) * t_scale)[None, :] @ Qv) for k in ("a", "b")}
    if same_gains:
        Yv["b"] = Yv["a"]
    # verify with the numbers: every Bernstein coefficient negative definite, Q > 0
    worst = -np.linalg.eigvalsh(Qv).min()
    for i, (A0h, A1h, bh) in enumerate(plants):
        G = _monomials_G(A0h, A1h, bh, a, h, Qv, Yv["a"], Yv["b"])
        for M in _numeric_region(G, Qv, a, h, sigma1, cone if i == 0 else None):
            worst = max(worst, float(np.linalg.eigvalsh(0.5 * (M + M.T)).max()))
    if not worst < 0:
        return None
    K = {k: (np.linalg.solve(Qv.T, Yv[k].T).T / t_scale)[0] for k in ("a", "b")}
    return {"a": K["a"], "b": K["b"], "Q": Qv, "s": float(s.value), "worst": worst}


def _numeric_region(G, Q, a, h, sigma1, cone):
    decay = [_he(G[0]) + (2 * sigma1 * a) * Q, _he(G[1]) + (2 * sigma1 * h) * Q, _he(G[2]), _he(G[3])]
    out = list(bernstein_coefficients(decay))
    if cone is not None:
        s, c = cone
        out += bernstein_coefficients([np.block([[s * _he(g), c * (g - g.T)], [c * (g.T - g), s * _he(g)]])
                                       for g in G])
    return out


@dataclass(frozen=True)
class ScheduleResult:
    """A scheduled autopilot and what was certified and verified about it
    (:func:`design_schedule`).

    Attributes
    ----------
    design : Design
        The design with the scheduled controller.
    requirements : ScheduleRequirements
    knots : tuple of float
    K : tuple of tuple of float
        The gains at the knots (SI).
    certified : bool
        Every cell's LMIs solved and verified with the numbers.
    verification : dict
        ``crossings`` (the nominal exact stable interval over the envelope),
        ``decay_proof`` (the robustness proof of the decay: status and interval),
        ``rate_m_s2`` (the rate certificate), ``deflection`` (simulated largest plane
        angle per speed, deg), ``ramp`` (the simulated ramp's outcome), ``passed``.
    u_ratio, decay, decay_required : numpy.ndarray
        The nominal loop's slowest decay (1/s) along U/U0 over the envelope, and the
        requirement's.
    cells : tuple of dict
        The synthesis log: each cell tried, feasible or split.
    elapsed_s : float
    """

    design: Design
    requirements: ScheduleRequirements
    knots: tuple
    K: tuple
    certified: bool
    verification: dict
    u_ratio: np.ndarray
    decay: np.ndarray
    decay_required: np.ndarray
    cells: tuple = field(default=())
    elapsed_s: float = 0.0

    def to_dict(self) -> dict:
        from workbench._format import strict_json

        return strict_json({"design": self.design.name, "requirements": self.requirements.to_dict(),
                            "knots": list(self.knots), "K": [list(k) for k in self.K], "certified": self.certified,
                            "verification": self.verification, "cells": list(self.cells),
                            "elapsed_s": self.elapsed_s,
                            "units": "knots U/U0; K SI (delta = -K x); decay 1/s; rates m/s^2; angles deg"})

    def text(self) -> str:
        v = self.verification
        lo, hi = self.requirements.envelope
        fixed = self.requirements.fixed_gains
        what = "robust fixed gains" if fixed and self.requirements.robust else (
            "fixed gains" if fixed else f"a schedule of {len(self.knots)} knots")
        lines = [f"{self.design.name}: {what} over U/U0 {lo:g}-{hi:g} "
                 f"({'certified' if self.certified else 'NOT certified'} by LMIs on every "
                 f"{'speed' if fixed else 'cell'}; {self.elapsed_s:.1f} s)"]
        if not self.certified:
            lines.append("  no gains met every LMI: relax --decay-per-length, --damping or --delta-max, or narrow "
                         "--envelope" + ("" if fixed else " (the cells were split down to "
                                         f"{self.requirements.min_width:g} U/U0)"))
        elif fixed:
            lines.append("  K = [" + ", ".join(f"{k:.5g}" for k in self.K[0]) + "] (SI, delta = -K x)")
        else:
            lines.append("  knots U/U0: " + ", ".join(f"{u:.4g}" for u in self.knots))
        if v:
            lines += [f"  exact crossings (nominal): {v['crossings']}",
                      f"  decay >= {self.requirements.decay_per_length:g} (U/U0)/T_C proven: {v['decay_proof']}",
                      f"  rate certificate: {'at least ' if v['rate_m_s2'] >= v['rate_tried_m_s2'] else ''}"
                      f"{v['rate_m_s2']:.3g} m/s^2 (asked {self.requirements.rate:g})",
                      "  plane deflection (simulated, deg): " + ", ".join(f"{u}: {d:.3g}"
                                                                         for u, d in v["deflection"].items()),
                      f"  ramp {lo:g} -> {hi:g} -> {lo:g} U0: {v['ramp']}",
                      f"  verified: {'yes' if v['passed'] else 'NO'}"]
        return "\n".join(lines)

    def plot(self, **kwargs):
        """The gains along U/U0 and the decay against the requirement
        (:func:`workbench.presentation.plots.plot_schedule`).

        Parameters
        ----------
        **kwargs
            Passed on.

        Returns
        -------
        ResultPlot
        """
        from workbench.presentation import plots

        return plots.ResultPlot.of(plots.plot_schedule(self, **kwargs))


def _vertex_plants(design: Design, mus) -> list:
    """The dimensionless plants of the vehicles with multipliers ``mus`` (each a dict)."""
    out = []
    for mu in mus:
        d = replace(design, vehicle=design.vehicle.scaled(mu)) if mu else design
        _, A0h, A1h, bh = dimensionless_parts(reduced_model(d))
        out.append((A0h, A1h, bh))
    return out


def _one_coefficient_vertices(design: Design) -> list:
    """Each banded coefficient at either end of its band, the others nominal."""
    out = []
    for k, b in design.vehicle.bands:
        if b > 0:
            out += [{k: 1.0 - b}, {k: 1.0 + b}]
    return out


def _synthesize(design: Design, req: ScheduleRequirements, plants: list, log: list) -> dict | None:
    """Knots and their gains, cell by cell from U0 outward; None if a cell cannot be
    certified even at ``min_width``."""
    t_scale = dimensionless_parts(reduced_model(design))[0]
    lo, hi = req.envelope
    if req.fixed_gains:  # one row for every speed: no knot to split at
        r = cell_lmi(plants, lo, hi, req, design.T_C, t_scale, same_gains=True)
        log.append({"cell": [lo, hi], "feasible": r is not None})
        return None if r is None else {1.0: r["a"]}
    gains: dict[float, np.ndarray] = {}
    for side in (1, -1):
        todo = [(1.0, hi)] if side > 0 else [(lo, 1.0)]
        while todo:
            a, b = todo.pop(0)
            inner, outer = ("a", "b") if side > 0 else ("b", "a")
            inner_u = a if side > 0 else b
            fixed = {inner: gains[inner_u]} if inner_u in gains else {}
            r = cell_lmi(plants, a, b, req, design.T_C, t_scale, fixed=fixed)
            log.append({"cell": [a, b], "feasible": r is not None})
            if r is None:
                if b - a < 2 * req.min_width:
                    return None
                m = round(0.5 * (a + b), 6)
                todo = ([(a, m), (m, b)] if side > 0 else [(m, b), (a, m)]) + todo
                continue
            gains[a], gains[b] = r["a"], r["b"]
    return gains


def design_schedule(design: Design, req: ScheduleRequirements | None = None, *, verify: bool = True,
                    max_rounds: int = 3) -> ScheduleResult:
    """A scheduled autopilot over the envelope: synthesised cell by cell by LMIs, then
    verified (exact crossings, the decay proof, the rate certificate, simulations).

    Parameters
    ----------
    design : Design
        The design: its vehicle, z_GB, alpha and T_C' (the decay requirement's time scale).
    req : ScheduleRequirements, optional
        Default: the envelope 0.35-2.0 U0, decay 0.8 (U/U0)/T_C, the design's saturation
        angle for the standard 0.03 m/s disturbance, 0.05 m/s^2.
    verify : bool
        Run the verification (off: the LMI certificate only).
    max_rounds : int
        With ``req.robust``: how many times a vehicle the robustness proof finds too slow
        is added to the LMIs' vehicles and the schedule designed again.

    Returns
    -------
    ScheduleResult
    """
    from workbench.errors import InputError

    t0 = time.perf_counter()
    req = req or ScheduleRequirements(delta_max=design.delta_sat)
    lo, hi = req.envelope
    if not 0 < lo < 1.0 < hi:
        raise InputError("must hold U0: 0 < lo < 1 < hi (U/U0)", key="envelope", value=list(req.envelope))
    if design.observer is not None:
        raise InputError("a schedule is designed for state feedback; its proof does "
                         "not cover an observer: remove [observer]",
                         source=design.source_of("observer"), key="observer",
                         value=design.observer.type)
    if design.servo:
        raise InputError("a schedule is designed for planes that follow the command at once; its proof does "
                         "not cover a plane servo: set actuator.time_constant = 0",
                         source=design.source_of("actuator.time_constant"), key="actuator.time_constant",
                         value=design.T_a)
    if design.n_states != 4:
        raise InputError("a schedule is designed for the four states (theta, w, q, z); integral action is not "
                         "scheduled", key="controller.type", value=design.controller_type)
    mus = [{}] + (_one_coefficient_vertices(design) if req.robust else [])
    log: list = []
    proof = None
    for _ in range(max_rounds if req.robust else 1):
        gains = _synthesize(design, req, _vertex_plants(design, mus), log)
        if gains is None:
            return _result(design, req, None, False, {}, log, t0)
        ds = _scheduled_design(design, gains)
        if not (verify and req.robust):
            break
        proof = _decay_proof(ds, req)
        if proof["status"] == "proven" and proof["proven_interval"] == list(req.envelope):
            break
        extra = [w for w in proof.get("worst_vehicles", {}).values()] + (
            [proof["counterexample"]["multipliers"]] if proof.get("counterexample") else [])
        new = [m for m in extra if m not in mus]
        if not new:
            break
        mus += new
        proof = None  # the next round's schedule is proven afresh
    ver = _verify(ds, req, proof) if verify else {}
    return _result(design, req, gains, True, ver, log, t0)


def _scheduled_design(design: Design, gains: dict) -> Design:
    from workbench.model.controllers import Explicit, Scheduled

    if len(gains) == 1:  # robust fixed gains
        return replace(design, controller=Explicit(K=tuple(float(k) for k in next(iter(gains.values())))))
    knots = tuple(sorted(gains))
    return replace(design, controller=Scheduled(u_ratio=knots, K=tuple(tuple(float(k) for k in gains[u])
                                                                       for u in knots)))


def _knots(ds: Design) -> tuple[tuple, tuple]:
    """(knots, gains at the knots) of a designed loop: fixed gains are one knot at U0."""
    c = ds.controller
    if hasattr(c, "u_ratio"):
        return tuple(c.u_ratio), tuple(c.K)
    return (1.0,), (tuple(c.K),)


def _decay_proof(ds: Design, req: ScheduleRequirements) -> dict:
    from workbench.linear.robust import robust_interval

    sigma0 = req.decay_per_length * ds.U0 / (ds.T_C * ds.vehicle.L)
    r = robust_interval(ds, scale=1.0 if req.robust else 0.0, u_ratio_range=req.envelope, decay=sigma0,
                        decay_per_u=True, gap=1e-4)
    return r.to_dict()


def ramp_profile(req: ScheduleRequirements) -> str:
    """The verification's speed ramp: the envelope's lower end to its upper and back at
    the requirement's rate (``--speed-profile`` text).

    Parameters
    ----------
    req : ScheduleRequirements
        The requirements (envelope U/U0, rate m/s^2).

    Returns
    -------
    str
    """
    lo, hi = req.envelope
    return f"{lo}:{hi}:{req.rate},{lo}:{req.rate}"


def _verify(ds: Design, req: ScheduleRequirements, proof: dict | None = None) -> dict:
    from workbench.errors import InputError
    from workbench.linear.crossings import find_crossings
    from workbench.timedomain.profile import fly_profile
    from workbench.timedomain.simulate import simulate

    lo, hi = req.envelope
    cs = find_crossings(ds, u_ratio_range=req.envelope)
    iv = cs.stable_interval()
    crossings_ok = iv is not None and iv[0] is None and iv[1] is None
    proof = proof or _decay_proof(ds, req)
    decay_ok = proof["status"] == "proven" and proof["proven_interval"] == [lo, hi]
    knots, K = _knots(ds)
    rate_max = max(1.0, 4 * req.rate)
    rate = rate_certificate(reduced_model(ds), knots, np.array(K), req.envelope, rate_max=rate_max)
    speeds = sorted({u for u in (lo, 0.5, 1.0, 1.5, hi) if lo <= u <= hi})
    defl = {}
    for u in speeds:
        s = simulate(ds, float(u), x0=np.array(req.disturbance, dtype=float), duration=600.0, shorten=True)
        defl[f"{u:g}"] = float(np.degrees(np.max(np.abs(s.delta))))
    try:
        ramp_outcome = fly_profile(ds, ramp_profile(req), hold=600.0, sample_dt=1.0).outcome
    except InputError as exc:  # a flight too long for the step budget: said, not a lost result
        ramp_outcome = f"not flown ({exc.reason})"
    deflection_ok = max(defl.values()) <= np.degrees(ds.delta_sat)
    return {"crossings": "stable over the envelope" if crossings_ok else f"NOT stable over the envelope ({iv})",
            "crossings_ok": crossings_ok,
            "decay_proof": (f"proven for {'the coefficient box' if req.robust else 'the nominal vehicle'} over "
                            f"U/U0 {lo:g}-{hi:g}") if decay_ok else f"NOT proven ({proof['status']}, "
                                                                    f"{proof['proven_interval']})",
            "decay_ok": decay_ok, "decay_proof_cells": proof["cells"],
            "rate_m_s2": rate, "rate_ok": rate >= req.rate, "rate_tried_m_s2": rate_max,
            "deflection": defl, "deflection_ok": bool(deflection_ok),
            "ramp": ramp_outcome, "ramp_ok": ramp_outcome == "returned",
            "passed": bool(crossings_ok and decay_ok and rate >= req.rate and deflection_ok
                           and ramp_outcome == "returned")}


def _result(design, req, gains, certified, ver, log, t0) -> ScheduleResult:
    from workbench.linear.eigen import closed_loop_eigenvalues

    lo, hi = req.envelope
    u = np.linspace(lo, hi, 400)
    need = req.decay_per_length * u * design.U0 / (design.T_C * design.vehicle.L)
    if gains is None:
        return ScheduleResult(design=design, requirements=req, knots=(), K=(), certified=False, verification=ver,
                              u_ratio=u, decay=np.full_like(u, np.nan), decay_required=need, cells=tuple(log),
                              elapsed_s=round(time.perf_counter() - t0, 3))
    ds = _scheduled_design(design, gains)
    decay = -np.max(closed_loop_eigenvalues(ds, u).real, axis=1)
    knots, K = _knots(ds)
    return ScheduleResult(design=ds, requirements=req, knots=knots, K=K,
                          certified=certified, verification=ver, u_ratio=u, decay=decay, decay_required=need,
                          cells=tuple(log), elapsed_s=round(time.perf_counter() - t0, 3))


def write_schedule(result: ScheduleResult, path) -> str:
    """Write the scheduled design as a design file that every command accepts, with
    ``[controller.provenance]`` saying what was certified and what was verified.

    Parameters
    ----------
    result : ScheduleResult
        A schedule whose LMIs were certified.
    path : str or Path
        The design file to write (atomically).

    Returns
    -------
    str
        The text written.
    """
    import datetime
    import hashlib
    from pathlib import Path

    from workbench import __version__
    from workbench._atomic import atomic_write
    from workbench.errors import InputError
    from workbench.model.controllers import Scheduled

    if not result.certified:
        raise InputError("no gains were certified, so none are written", key="--save", value=str(path))
    d, req, v = result.design, result.requirements, result.verification
    lo, hi = req.envelope
    src = Path(str(d.source))
    prov = {"method": "lmi_fixed_gains" if req.fixed_gains else "lmi_schedule", "workbench": __version__,
            "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d"),
            "objective": "smallest plane deflection bound with the decay and damping LMIs on every cell",
            "from": _relative(src, Path(path)) if src.is_file() else str(d.source),
            "certified": (float(lo), float(hi)),
            "decay_per_length": float(req.decay_per_length),
            "box": "the vehicle file's bands" if req.robust else "nominal vehicle"}
    if src.is_file():
        prov["from_sha256"] = hashlib.sha256(src.read_bytes()).hexdigest()
    if v:
        prov["rate_m_s2"] = float(v["rate_m_s2"])
        if v["passed"]:
            prov["verified"] = (float(lo), float(hi))
    what = (f"Fixed gains by LMIs over the envelope{' (`workbench optimize --robust`)' if req.robust else ''} from "
            f"{d.source}:\none gain row for every speed" if req.fixed_gains else
            f"Scheduled by `workbench optimize --schedule` from {d.source}: gains at {len(result.knots)} knots of\n"
            "U/U0, linear between")
    header = (f"{what}.  LMI-certified at every frozen speed of U/U0 {lo:g}-{hi:g} (decay >= "
              f"{req.decay_per_length:g} (U/U0)/T_C{', for vehicles of the box' if req.robust else ''});\n"
              + ("verified: exact crossings, the decay proof, a rate certificate of "
                 f"{v['rate_m_s2']:.3g} m/s^2, simulations." if v.get("passed") else "not verified."))
    ctl, prov_t = d.controller, tuple(sorted(prov.items()))
    if req.fixed_gains:
        out = replace(d, name=Path(path).stem, controller=replace(ctl, provenance=prov_t),
                      description=f"{d.description or d.name}, {'robust ' if req.robust else ''}fixed gains by LMIs "
                                  f"over U/U0 {lo:g}-{hi:g}")
    else:
        out = replace(d, name=Path(path).stem, controller=Scheduled(u_ratio=ctl.u_ratio, K=ctl.K, provenance=prov_t),
                      description=f"{d.description or d.name}, gains scheduled on speed")
    text = out.to_toml(header, path=path)
    atomic_write(Path(path), lambda tmp: Path(tmp).write_text(text))
    return text


def _relative(src, out) -> str:
    """``src`` relative to the folder of ``out`` when they share a root, else absolute."""
    import os

    try:
        return os.path.relpath(src.resolve(), out.resolve().parent)
    except ValueError:  # another drive
        return str(src.resolve())
