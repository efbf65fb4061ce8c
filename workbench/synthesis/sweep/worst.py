"""The worst case found over the coefficient box: optimisation from the worst draws,
each point checked by the exact analysis (the worst case *found*, not a guarantee)."""

from __future__ import annotations

import hashlib
import json

import numpy as np

from workbench._format import strict_json
from workbench.synthesis.sweep.cases import _margins, _point, evaluate_case
from workbench.synthesis.sweep.spec import SweepCase, SweepSpec

# -- the worst case found ------------------------------------------------------------------

def _worst_job(payload) -> dict:
    """One optimisation start: minimise the margin on one side over the coefficient box."""
    from scipy.optimize import minimize

    base, params, names, bands, side, x0, maxfev, outputs = payload
    lo_b = np.array([1.0 - b for b in bands])
    hi_b = np.array([1.0 + b for b in bands])
    window = base.u_ratio_range
    seen = {}
    mode = {"gains": outputs.get("gains", "nominal")}
    ptuple = tuple(sorted(params.items()))
    point = _point(base, ptuple, mode)  # the design point and its gains, once per start

    def margin(x):
        x = np.clip(x, lo_b, hi_b)
        key = tuple(np.round(x, 15))
        if key not in seen:
            case = SweepCase(0, 0, ptuple, tuple(zip(names, x.tolist(), strict=True)))
            _, _, res, _, _ = evaluate_case(base, mode, case, point)
            seen[key] = (_margins(res, window)[0 if side == "hi" else 1], res)
        return seen[key][0]

    r = minimize(margin, np.asarray(x0, float), method="Powell", bounds=list(zip(lo_b, hi_b, strict=True)),
                 options={"maxfev": maxfev, "xtol": 1e-3, "ftol": 1e-9})
    x = np.clip(r.x, lo_b, hi_b)
    m = margin(x)
    return {"side": side, "margin": float(m), "multipliers": dict(zip(names, x.tolist(), strict=True)),
            "result": seen[tuple(np.round(x, 15))][1], "evaluations": len(seen)}


def worst_case(spec: SweepSpec, store, point: int, params: dict, draws, *, executor=None,
               maxfev: int = 300) -> dict:
    """The worst case found over the coefficient box at one design point, for the upper
    and the lower end of the stable interval: Powell's method (bounded) from the
    ``spec.worst_case_starts`` draws with the smallest margin on that side, every point
    it tries analysed exactly.  The smallest margin found (by the search or among the
    draws) is reported with its multipliers and its exact interval: the worst case
    *found*, not a guarantee.  Cached in the store's extras."""
    from workbench.synthesis.executors import SerialExecutor

    window = spec.base.u_ratio_range
    names = list(spec.coefficients)
    bands = [b for _, b in spec.bands]
    fp = dict(spec.fingerprint(), params=dict(params), bands=dict(spec.bands), starts=spec.worst_case_starts,
              draws=spec.draws, seed=spec.seed, method=spec.method, maxfev=maxfev, what="worst_case")
    key = hashlib.sha256(json.dumps(fp, sort_keys=True, allow_nan=False).encode()).hexdigest()
    cached = store.get_extra(key)
    if cached is not None:
        return cached
    jobs = []
    for side, col in (("hi", 0), ("lo", 1)):
        order = sorted(draws, key=lambda cr: _margins(cr[1], window)[col])
        for c, _ in order[:spec.worst_case_starts]:
            jobs.append((spec.base, params, names, bands, side, [f for _, f in c.multipliers], maxfev,
                         spec.outputs))
    ex = executor or SerialExecutor()
    found = [r for _, r in ex.map_unordered(_worst_job, jobs)]
    out = {}
    for side, col in (("hi", 0), ("lo", 1)):
        best_draw = min(draws, key=lambda cr: _margins(cr[1], window)[col])
        cand = [r for r in found if r["side"] == side]
        best = min(cand, key=lambda r: r["margin"]) if cand else None
        dm = _margins(best_draw[1], window)[col]
        if best is None or dm < best["margin"]:
            best = {"side": side, "margin": dm, "multipliers": dict(best_draw[0].multipliers),
                    "result": best_draw[1], "evaluations": 0}
        res = best["result"]
        out[side] = {"margin": best["margin"], "multipliers": best["multipliers"], "status": res.get("status"),
                     "lo": res.get("lo"), "hi": res.get("hi"), "evaluations": sum(r["evaluations"] for r in cand),
                     "starts": len(cand)}
    out = strict_json(out)
    store.put_extra(key, out)
    return out
