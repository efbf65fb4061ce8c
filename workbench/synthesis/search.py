"""Gain search: LMI bisection, exact verification, direct search, saved designs.

:func:`optimize` runs the LMI bisection of :mod:`.lmi` on u_hi (u_lo fixed), then
verifies the result exactly: the crossings of the optimised closed loop give the
*verified* stable interval (never the certificate alone), a nonlinear simulation just
inside each end checks it, and a parameter-dependent certificate (one Lyapunov matrix
per sub-interval) is tried on the verified interval.  A direct search (scipy
Nelder-Mead on the gains, started from pole placement and from the LMI gain) maximises
the exactly computed u_hi under the same constraints, checked exactly (nominal poles
from the eigenvalues, plane deflection from the linear response to the disturbance):
the upper reference for how much the LMI leaves on the table.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from workbench._checks import checked, flag, instance, is_design, optional, real
from workbench.constants import SIMULATION_DURATION
from workbench.errors import InputError
from workbench.linear.crossings import find_crossings, gains_for_levels
from workbench.linear.responses import (  # noqa: F401  (re-exported: their old home)
    linear_response,
    peak_deflection,
    peak_response,
    steady_depth_offset,
)
from workbench.model.design import Design
from workbench.model.dynamics import reduced_model
from workbench.model.plant import closed_loop_matrix
from workbench.synthesis.lmi import Constraints, LMIProblem, certified_deflection, certify_fixed_gain

__all__ = ["linear_response", "OptimizationResult", "optimize", "default_constraints", "peak_deflection",
           "nominal_ok", "write_design"]


def nominal_ok(design: Design, K, cons: Constraints, tol: float = 1e-9) -> bool:
    """Nominal poles at U0 inside the required region (exact eigenvalues).

    Parameters
    ----------
    design : Design
        The design (its plant at U0).
    K : array_like
        Gains (SI).
    cons : Constraints
        The pole region.
    tol : float
        Slack (1/s) on the decay limits.

    Returns
    -------
    bool
        True if every pole lies in the region.
    """
    ev = np.linalg.eigvals(closed_loop_matrix(reduced_model(design), K, design.U0))
    ok = np.all(ev.real <= -cons.decay_min * (1 - 1e-6) + tol)
    if cons.decay_max is not None:
        ok &= np.all(ev.real >= -cons.decay_max * (1 + 1e-6) - tol)
    if cons.damping_deg is not None:
        ang = np.degrees(np.arctan2(np.abs(ev.imag), -ev.real))
        ok &= np.all(ang <= cons.damping_deg + 1e-6)
    return bool(ok)


def default_constraints(design: Design, *, lower: float = 0.8, decay_max_factor: float = 2.0,
                        damping_deg: float | None = None, delta_max: float | None = None,
                        disturbance=(0.0, 0.03, 0.0, 0.0)) -> Constraints:
    """The constraints of a gain search, from the pole-placement design.

    The design's nominal decay rate 1/T_C is the floor, poles are no faster than
    ``decay_max_factor`` times that, and the plane-deflection bound is (by default) the
    saturation angle delta_sat: for the disturbance the planes stay in their linear range,
    a bound that the pole-placement design meets too (its certified and simulated peaks
    are reported beside the optimised design's).

    Parameters
    ----------
    design : Design
        The design.
    lower : float
        The lower end of the interval to certify (U/U0).
    decay_max_factor : float
        The fastest allowed decay, in multiples of 1/T_C.
    damping_deg : float, optional
        A cone of poles (deg from the negative real axis); default none.
    delta_max : float, optional
        The plane-deflection bound (rad); default the design's delta_sat.
    disturbance : sequence of float
        The initial state (theta rad, w m/s, q rad/s, z m) the bound applies to.

    Returns
    -------
    Constraints
        The constraints in SI units.
    """
    sigma = design.U0 / (design.vehicle.L * design.T_C)
    if delta_max is None:
        delta_max = design.delta_sat
    return Constraints(decay_min=sigma, decay_max=decay_max_factor * sigma if decay_max_factor else None,
                       damping_deg=damping_deg, delta_max=float(delta_max),
                       disturbance=tuple(float(v) for v in disturbance), lower=float(lower))


@dataclass(frozen=True)
class OptimizationResult:
    """Certified and exactly verified stable intervals of the optimised gains."""

    design: Design
    constraints: Constraints
    K: tuple
    certified: tuple
    verified: tuple
    pole_placement: dict
    direct_search: dict | None
    pdl_certified: tuple | None
    edge_simulations: list = field(default_factory=list)
    solver_failures: int = 0
    peak_deflection: float = float("nan")
    bisection_steps: int = 0
    solver_status: str = "optimal"  # of the certificate kept; "optimal_inaccurate" only if it verified

    def text(self) -> str:
        """The search in a few lines: constraints, the three gain sets and their intervals,
        the margin above U0, the plane deflection and the nonlinear checks at the edges."""
        import math

        def fmt(K):
            return "[" + ", ".join(f"{k:.5g}" for k in K) + "]"

        cons, pp = self.constraints, self.pole_placement
        lines = [f"{self.design.name}: nominal decay {cons.decay_min:.4g}-{cons.decay_max or float('inf'):.4g} 1/s, "
                 f"plane deflection <= {math.degrees(cons.delta_max):.3g} deg for x0 = {list(cons.disturbance)}"]
        ppv = pp["verified"]
        lines.append(f"pole placement   K = {fmt(pp['K'])}  " + ("no verified stable interval" if ppv is None else
                                                                 f"verified U/U0 [{ppv[0]:.4f}, {ppv[1]:.4f}]"))
        lines.append(f"LMI search       K = {fmt(self.K)}  certified [{self.certified[0]:.4f}, "
                     f"{self.certified[1]:.4f}], verified [{self.verified[0]:.4f}, {self.verified[1]:.4f}]")
        if self.solver_status != "optimal":
            lines.append(f"  (solver status {self.solver_status!r}: the certificate was kept because every "
                         "LMI holds with the numbers)")
        if self.solver_failures:
            lines.append(f"  ({self.solver_failures} of {self.bisection_steps} solves ended without an answer "
                         "and counted as not certified)")
        if self.direct_search:
            ds = self.direct_search
            lines.append(f"direct search    K = {fmt(ds['K'])}  verified [{ds['verified'][0]:.4f}, "
                         f"{ds['verified'][1]:.4f}]")
        m_opt = self.verified[1] - 1
        if ppv is None or ppv[1] <= 1:
            lines.append(f"margin above U0: {m_opt:.4f} (LMI, verified); pole placement has none")
        else:
            m_pp = ppv[1] - 1
            lines.append(f"margin above U0: {m_opt:.4f} (LMI, verified) vs {m_pp:.4f} (pole placement): "
                         f"{m_opt / m_pp:.1f}x")
        lines.append(f"peak plane deflection for the disturbance: {math.degrees(self.peak_deflection):.3g} deg "
                     f"(pole placement {pp['peak_deflection_deg']:.3g} deg)")
        lines += [f"  nonlinear check at U/U0 = {e['u_ratio']:.4f}: {e['outcome']}" for e in self.edge_simulations]
        return "\n".join(lines)

    def plot(self, ax=None):
        """The stable U/U0 intervals of pole placement, LMI and direct search (a ResultPlot)."""
        from workbench.presentation import plots

        return plots.ResultPlot.of(plots.plot_optimization(self, ax=ax))

    def margin_above(self, which: str = "verified") -> float:
        iv = {"verified": self.verified, "certified": self.certified}[which]
        return float(iv[1] - 1.0)

    def to_dict(self) -> dict:
        return {"design": self.design.to_dict(), "K": list(self.K),
                "certified": list(self.certified), "verified": list(self.verified),
                "pole_placement": self.pole_placement, "constraints": self.constraints.to_dict(),
                "direct_search": self.direct_search,
                "pdl_certified": list(self.pdl_certified) if self.pdl_certified else None,
                "edge_simulations": self.edge_simulations, "solver": "CLARABEL",
                "solver_failures": self.solver_failures, "solver_status": self.solver_status,
                "peak_deflection_deg": float(np.degrees(self.peak_deflection)),
                "bisection_steps": self.bisection_steps,
                "margin_above_U0": {"lmi_verified": self.margin_above(),
                                    "pole_placement": None if self.pole_placement["verified"] is None
                                    else self.pole_placement["verified"][1] - 1.0}}


def _verified(design: Design, K) -> tuple | None:
    """The exactly verified stable interval (range edges for None ends), or None."""
    iv = find_crossings(design, K=K).stable_interval()
    if iv is None:
        return None
    lo, hi = iv
    return (lo if lo is not None else design.u_ratio_range[0],
            hi if hi is not None else design.u_ratio_range[1])


def _direct_search(design: Design, cons: Constraints, starts, hi_cap: float, max_evals: int = 600):
    from scipy.optimize import minimize

    t = np.array([1.0, design.U0, design.U0 / design.vehicle.L, design.vehicle.L])
    x0 = np.asarray(cons.disturbance, dtype=float)

    def score(Kh):
        K = Kh / t
        if not nominal_ok(design, K, cons):
            return 10.0
        iv = find_crossings(design, K=K).stable_interval()
        if iv is None:
            return 10.0
        lo, hi = iv
        if lo is not None and lo > cons.lower:
            return 5.0 + lo
        hi = hi_cap if hi is None else min(hi, hi_cap)
        if peak_deflection(design, K, x0, n=1500) > cons.delta_max * (1 + 1e-9):
            return 2.0
        return -hi

    best = None
    for K in starts:
        if K is None:
            continue
        Kh = np.asarray(K, dtype=float) * t
        if score(Kh) >= 2.0:
            continue
        res = minimize(score, Kh, method="Nelder-Mead",
                       options={"maxfev": max_evals, "xatol": 1e-6, "fatol": 1e-5})
        if best is None or res.fun < best.fun:
            best = res
    if best is None or best.fun >= 2.0:
        return None
    K = best.x / t
    return {"K": K.tolist(), "verified": list(_verified(design, K)),
            "certified_deflection_deg": _degrees(certified_deflection(reduced_model(design), K, cons.disturbance)),
            "peak_deflection_deg": float(np.degrees(peak_deflection(design, K, x0))),
            "evaluations": int(best.nfev)}


def _degrees(rad: float | None) -> float | None:
    """rad -> deg, None (no verified certificate) kept as None (null in JSON)."""
    return None if rad is None else float(np.degrees(rad))


@checked(design=is_design, constraints=optional(instance('.synthesis.lmi:Constraints')),
         tol=real(1e-6, 0.5, unit='U/U0'), hi_max=optional(real(1.0, 10.0, lo_open=True, unit='U/U0')), direct=flag,
         simulate_edges=flag, pdl=flag)
def optimize(design: Design, constraints: Constraints | None = None, *, tol: float = 1e-3,
             hi_max: float | None = None, direct: bool = True, simulate_edges: bool = True,
             pdl: bool = True) -> OptimizationResult:
    """Maximise u_hi of the certified interval [lower, u_hi] by bisection, then verify.

    Four-state gains; a design with integral action is refused.

    Parameters
    ----------
    design : Design
        The design whose pole placement is the starting point.
    constraints : Constraints, optional
        Lower speed, pole region, plane deflection (default: :func:`default_constraints`).
    tol : float
        Bisection tolerance in U/U0.
    hi_max : float, optional
        The largest u_hi tried (default: the design's map range).
    direct : bool
        Also search the gains directly (exact analysis) beyond the LMI certificate.
    simulate_edges : bool
        Simulate the nonlinear loop at the ends of the interval.
    pdl : bool
        Try a parameter-dependent (piecewise) Lyapunov certificate as well.

    Returns
    -------
    OptimizationResult
        The certified and the verified intervals (U/U0), the gains, the solver status and
        the checks behind them.

    Raises
    ------
    InputError
        The constraints are infeasible even for the smallest interval around U0, or
        the solver fails there.
    """
    if design.observer is not None:
        raise InputError("workbench optimize searches state-feedback gains; its "
                         "certificates do not cover an observer: remove [observer]",
                         source=design.source_of("observer"), key="observer",
                         value=design.observer.type)
    if design.servo:
        raise InputError("workbench optimize searches gains for planes that follow the command at once; its "
                         "certificates do not cover a plane servo: set actuator.time_constant = 0",
                         source=design.source_of("actuator.time_constant"), key="actuator.time_constant",
                         value=design.T_a)
    if design.n_states != 4:
        raise InputError("workbench optimize searches four-state gains (theta, w, q, z); it does not apply "
                         "to integral action", key="controller.type", value=design.controller_type)
    cons = constraints or default_constraints(design)
    if not 0 < cons.lower < 1:
        raise InputError("must be between 0 and 1 (U_lo / U0)", source="--lower", value=cons.lower)
    m = reduced_model(design)
    hi_max = hi_max or design.u_ratio_range[1]
    prob = LMIProblem(m, cons)
    failures = 0

    def attempt(hi):
        nonlocal failures
        try:
            return prob.solve(cons.lower, hi)
        except RuntimeError:
            failures += 1
            return None

    a = 1.0 + tol
    cert = attempt(a)
    if cert is None:
        raise InputError(
            f"the LMIs are infeasible for [{cons.lower:g}, {a:g}] U0 "
            f"({'solver failure' if failures else 'no certificate'}): relax the constraints "
            f"(decay {cons.decay_min:.4g}-{cons.decay_max or float('inf'):.4g} 1/s, "
            f"delta_max {np.degrees(cons.delta_max):.3g} deg) or raise --lower", key="constraints")
    steps = 1
    best = cert
    top = attempt(hi_max)
    steps += 1
    if top is not None:
        best = top
    else:
        b = hi_max
        while b - a > tol:
            mid = 0.5 * (a + b)
            c = attempt(mid)
            steps += 1
            if c is None:
                b = mid
            else:
                a, best = mid, c
    K = best.K
    verified = _verified(design, K)
    if verified is None:  # the exact analysis must confirm every certificate
        raise InputError("the LMI certificate is not confirmed by the exact crossings analysis "
                         "(the closed loop is not verifiably stable at U0): tighten the constraints",
                         key="constraints")
    K0 = gains_for_levels(m, [design.T_C])[0]
    v0 = _verified(design, K0)
    pp = {"K": K0.tolist(), "verified": None if v0 is None else list(v0), "T_C": design.T_C,
          "peak_deflection_deg": float(np.degrees(peak_deflection(design, K0, cons.disturbance))),
          "certified_deflection_deg": _degrees(certified_deflection(m, K0, cons.disturbance))}
    edges = _edge_simulations(design, K, verified) if simulate_edges else []
    pdl_iv = _pdl_interval(m, K, cons.lower, best.interval[1], verified[1], tol) if pdl else None
    ds = _direct_search(design, cons, [K0, K], hi_max) if direct else None
    return OptimizationResult(design=design, constraints=cons, K=tuple(float(k) for k in K),
                              certified=best.interval, verified=verified, pole_placement=pp,
                              direct_search=ds, pdl_certified=pdl_iv, edge_simulations=edges,
                              solver_failures=failures,
                              peak_deflection=peak_deflection(design, K, cons.disturbance),
                              bisection_steps=steps, solver_status=best.status)


def _edge_simulations(design: Design, K, verified) -> list[dict]:
    """The nonlinear loop simulated just inside each end of the verified interval (1 %
    of the way from the end to U0)."""
    from workbench.timedomain.simulate import simulate

    edges = []
    for u in (verified[0] + 0.01 * (1 - verified[0]), verified[1] - 0.01 * (verified[1] - 1)):
        r = simulate(design, u, K=K, duration=SIMULATION_DURATION, shorten=True)
        edges.append({"u_ratio": float(u), "outcome": r.outcome, "theta_deg": r.amplitude["theta_deg"]})
    return edges


def _pdl_interval(m, K, lower: float, a: float, b: float, tol: float) -> tuple[float, float] | None:
    """The largest [lower, hi] with hi in [a, b] that the piecewise (parameter-dependent)
    Lyapunov certificate proves for the gains K, by bisection to 10 ``tol``; None when it
    does not prove [lower, a]."""
    if not certify_fixed_gain(m, K, lower, a, n_pieces=16):
        return None
    iv = (lower, a)
    while b - a > 10 * tol:
        mid = 0.5 * (a + b)
        if certify_fixed_gain(m, K, lower, mid, n_pieces=16):
            a, iv = mid, (lower, mid)
        else:
            b = mid
    return iv


def provenance(result: OptimizationResult, which: str = "lmi") -> tuple:
    """Where the gains of ``result`` came from, as ``[controller.provenance]`` pairs:
    the method, the design searched from (path and sha256 of its file), the LMI-certified
    and the verified U/U0 intervals, the workbench version and the date (UTC)."""
    import datetime
    import hashlib
    from pathlib import Path

    from workbench import __version__

    d = result.design
    iv = result.verified if which == "lmi" else result.direct_search["verified"]
    out = {"method": "lmi" if which == "lmi" else "direct_search",
           "objective": "largest certified U/U0 interval [lower, u_hi] with the decay, damping and plane constraints",
           "from": str(Path(str(d.source)).resolve()) if Path(str(d.source)).is_file() else str(d.source),
           "workbench": __version__,
           "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d"),
           "certified": (float(result.certified[0]), float(result.certified[1]))}
    if iv is not None:
        out["verified"] = (float(iv[0]), float(iv[1]))
    p = Path(str(d.source))
    if p.is_file():
        out["from_sha256"] = hashlib.sha256(p.read_bytes()).hexdigest()
    return tuple(sorted(out.items()))


def write_design(result: OptimizationResult, path, *, which: str = "lmi") -> str:
    """Write the optimised gains as a design file that every command accepts.

    Parameters
    ----------
    result : OptimizationResult
        The search's result.
    path : str or Path
        The design file to write (atomically).
    which : {"lmi", "direct"}
        The LMI gains or the direct search's.

    Returns
    -------
    str
        The path written.
    """
    from dataclasses import replace
    from pathlib import Path

    d = result.design
    K = result.K if which == "lmi" else result.direct_search["K"]
    iv = result.verified if which == "lmi" else result.direct_search["verified"]
    header = (f"Optimised by `workbench optimize` ({'LMI search' if which == 'lmi' else 'direct search'})\n"
              f"from {d.source}.  Verified stable for U/U0 in [{iv[0]:.6g}, {iv[1]:.6g}] (exact crossings);\n"
              f"LMI-certified for [{result.certified[0]:.6g}, {result.certified[1]:.6g}].  T_C is the nominal\n"
              f"decay floor the search used (poles at U0 decay at least as fast as 1/T_C).")
    from workbench.model.controllers import Explicit

    out = replace(d, name=f"{d.name}-optimized",
                  controller=Explicit(K=tuple(float(k) for k in K), provenance=provenance(result, which)),
                  description=f"{d.description or d.name}, gains from the robust gain search")
    text = out.to_toml(header, path=path)
    from workbench._atomic import atomic_write

    atomic_write(Path(path), lambda tmp: Path(tmp).write_text(text))
    return text
