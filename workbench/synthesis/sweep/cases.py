"""One case of a sweep (a design point and a coefficient draw) analysed exactly, and the
run that evaluates the missing cases in chunks on an executor and stores them."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from workbench.constants import RUN_DURATION
from workbench.errors import InputError
from workbench.model.design import Design
from workbench.synthesis.sweep.spec import SweepCase, SweepSpec, design_point, perturbed


def evaluate_case(base: Design, outputs: dict, case: SweepCase, point=None) -> tuple:
    """Analyse one case; returns (key, inputs, result, ok, seconds) for the store.

    ``result`` is strict JSON: ``status`` ("stable", "unstable_at_U0", "not_resolved",
    "U0_outside_range", "uncontrollable" or "error"), ``lo`` and ``hi`` (U/U0; None at an
    end stable to the window's edge), ``stable_ranges``, ``crossings`` (u_ratio, kind,
    omega rad/s, transversality 1/s per unit U/U0) and the outputs asked for.  The
    vehicle is perturbed; ``point`` is the case's (nominal design, nominal gains), if
    already known (computed here otherwise)."""
    t0 = time.perf_counter()
    res: dict = {}
    ok = True
    try:
        nominal, K = point if point is not None else _point(base, case.params, outputs)
        d = perturbed(nominal, dict(case.multipliers))
        if K is None:  # gains = "retuned": those this vehicle's own coefficients give
            from workbench.model.control_law import design_gains

            K, nominal = design_gains(d), d
        res = _analyse(d, outputs, K, nominal)
    except InputError as exc:  # e.g. uncontrollable at U0 in this corner: an outcome
        res = {"status": "uncontrollable" if "uncontrollable" in exc.reason else "invalid", "message": exc.reason,
               "lo": None, "hi": None, "stable_ranges": [], "crossings": []}
    except Exception as exc:  # a bug: stored and reported, the sweep goes on
        ok = False
        res = {"status": "error", "message": f"{type(exc).__name__}: {exc}"[:500], "lo": None, "hi": None,
               "stable_ranges": [], "crossings": []}
    return case.key, case.inputs(), res, ok, time.perf_counter() - t0


def _analyse(d: Design, outputs: dict, K, nominal: Design) -> dict:
    from workbench.linear.crossings import find_crossings

    cs = find_crossings(d, K=K)
    iv = cs.stability
    res = {"status": iv.status, "lo": iv.lo, "hi": iv.hi,
           "stable_ranges": [[float(a), float(b)] for a, b in cs.stable_ranges],
           "crossings": [{"u_ratio": c.u_ratio, "kind": c.kind, "omega": c.omega,
                          "transversality": c.transversality} for c in cs.crossings]}
    if outputs.get("criticality") and iv.ok:
        res["bounding"] = _bounding(d, cs)
    if outputs.get("region"):
        res["region"] = _region(d, nominal, outputs["region"])
    if outputs.get("tolerance") and iv.ok:
        from workbench.timedomain.tolerance import disturbance_tolerance

        s = disturbance_tolerance(d, n_speeds=outputs["tolerance"], duration=RUN_DURATION, K=K, cycles=False).smallest()
        res["tolerance"] = {k: s[k] for k in ("min_theta_deg", "min_w", "limits")}
    if outputs.get("simulate"):
        from workbench.timedomain.simulate import simulate

        res["simulations"] = [
            {"u_ratio": u, "outcome": simulate(d, u, K=K, duration=600.0, max_extend=1.0, shorten=True).outcome}
            for u in outputs["simulate"]]
    return res


def _bounding(d: Design, cs) -> dict:
    """Kind and criticality of the two crossings that bound the stable interval."""
    from workbench.bifurcation.normal_form import criticality_label, hopf_l1_batch, pitchfork_normal_form

    out = {}
    for side, u in (("lo", cs.stability.lo), ("hi", cs.stability.hi)):
        if u is None:
            out[side] = None
            continue
        c = min(cs.crossings, key=lambda c: abs(c.u_ratio - u))
        if c.kind == "hopf":
            l1 = float(hopf_l1_batch(d, [c.u_ratio * d.U0], np.array(cs.K)[None], [c.omega])[0])
            out[side] = {"kind": "hopf", "u_ratio": c.u_ratio, "l1": l1, "criticality": criticality_label(l1)}
        else:
            nf = pitchfork_normal_form(d, c, cs.K)
            out[side] = {"kind": "pitchfork", "u_ratio": c.u_ratio, "a3": nf.a3, "criticality": nf.criticality}
    return out


def _region(d: Design, nominal: Design, levels: int) -> dict:
    """The stable part of the map window at ``levels`` T_C' levels (geometric spacing),
    each level flown with the gains its T_C' gives on the nominal vehicle."""
    from workbench.linear.regions import region_strips
    from workbench.model.control_law import family_gains

    lo, hi = d.T_C_range
    T = np.geomspace(lo, hi, levels)
    strips = region_strips(d, T, d.u_ratio_range, gains=family_gains(nominal, T))
    edges = list(zip(strips.u_lo, strips.u_hi, strips.row, strips.code, strict=True))
    stable = [[(a, b) for a, b, r, c in edges if r == i and c == 0] for i in range(levels)]
    width = d.u_ratio_range[1] - d.u_ratio_range[0]
    frac = [sum(b - a for a, b in row) / width for row in stable]
    return {"T_C": T.tolist(), "stable": [[[float(a), float(b)] for a, b in row] for row in stable],
            "region_I_fraction": float(np.mean(frac))}


def _point(base: Design, params: tuple, outputs: dict) -> tuple:
    """(nominal design, nominal gains) of a design point; gains None when each draw is
    retuned."""
    from workbench.model.control_law import design_gains

    nominal = design_point(base, dict(params))
    return nominal, (None if outputs.get("gains") == "retuned" else design_gains(nominal))


def _run_chunk(payload) -> list:
    """What a worker runs: a chunk of cases of one sweep (each design point's nominal
    design and gains built once)."""
    base, outputs, cases = payload
    points: dict = {}
    out = []
    for c in cases:
        if c.params not in points:
            try:
                points[c.params] = _point(base, c.params, outputs)
            except InputError:
                points[c.params] = None  # evaluate_case builds it again and reports why
        out.append(evaluate_case(base, outputs, c, points[c.params]))
    return out


def _margins(res: dict, window) -> tuple[float, float]:
    """(margin above U0, margin below U0) of one case; 0 where not stable at U0."""
    if res.get("status") != "stable":
        return 0.0, 0.0
    hi = window[1] if res["hi"] is None else res["hi"]
    lo = window[0] if res["lo"] is None else res["lo"]
    return hi - 1.0, 1.0 - lo


@dataclass(frozen=True)
class SweepRun:
    """What one run of a sweep did: cases in the spec, already stored, computed now."""

    total: int
    reused: int
    computed: int
    errors: int
    seconds: float
    executor: str
    workers: int

    def to_dict(self) -> dict:
        return {"cases": self.total, "reused": self.reused, "computed": self.computed, "errors": self.errors,
                "seconds": self.seconds, "executor": self.executor, "workers": self.workers}


def chunk_size(n_todo: int, workers: int, outputs: dict) -> int:
    """Cases per work item: a few items per worker (so all finish together and a kill
    loses little), at most 64 (about 0.3 s of crossings-only cases), 1 for the slow
    outputs (tolerance, simulations)."""
    if outputs.get("tolerance") or outputs.get("simulate"):
        return 1
    return int(max(1, min(64, math.ceil(n_todo / (8 * max(1, workers))))))


def run_sweep(spec: SweepSpec, store, executor, *, progress: bool = False) -> SweepRun:
    """Compute every case of ``spec`` not yet in ``store``, storing each chunk as it
    finishes (one transaction per chunk: a kill loses at most the chunks in flight)."""
    t0 = time.perf_counter()
    cases = spec.cases()
    have = store.present(c.key for c in cases)
    todo = [c for c in cases if c.key not in have]
    size = chunk_size(len(todo), executor.workers, spec.outputs)
    items = [(spec.base, spec.outputs, todo[i:i + size]) for i in range(0, len(todo), size)]
    from workbench.progress import Progress

    bar = Progress(len(todo), progress, unit="cases")
    errors = 0
    try:
        for _, rows in executor.map_unordered(_run_chunk, items):
            store.put(rows)
            errors += sum(1 for r in rows if not r[3])
            bar.add(len(rows))
    finally:
        bar.close()
    return SweepRun(total=len(cases), reused=len(have), computed=len(todo), errors=errors,
                    seconds=time.perf_counter() - t0, executor=executor.name, workers=executor.workers)
