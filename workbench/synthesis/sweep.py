"""Design-space sweeps and coefficient uncertainty (issue 12).

A sweep specification (TOML) names a base design, the design parameters to vary (a
grid, or a Latin hypercube over ranges) and how many random draws of the hydrodynamic
coefficients to take at each design point, within the relative bands the vehicle file
gives with their sources (Roddy 1990, Appendix C for SUBOFF).  Every case (one design
point, one draw) is analysed exactly: the crossings of the imaginary axis and the
verified stable interval at the design T_C' (:func:`..analysis.crossings.find_crossings`),
and on request the criticality of the two bounding crossings, the area of region I of
the map (stable, over U/U0 and T_C'), the disturbance tolerance and simulations.

Cases are stored as they finish (:mod:`.store`), keyed by the SHA-256 of their inputs,
so a killed sweep resumes where it stopped and a changed specification recomputes only
the cases that changed.  They run here, on local processes or on a Dask cluster
(:mod:`.executors`), with the same results.

:func:`summarize` turns the stored cases into the robust answers: the probability that
a design point is stable at each U/U0 (and over U/U0 and T_C' with region data),
quantiles of the stable interval's ends, the worst case found over the coefficient box
(by optimisation from the worst draws, each point checked by the exact analysis; it is
the worst case *found*, not a guarantee), and which coefficients matter most (Spearman
rank correlation; Sobol indices with SALib when the spec asks for them).

Specification keys (every one checked before any work starts)::

    name = "suboff-uncertainty"        # default: the file's stem
    design = "../designs/suboff-baseline.toml"   # default: the built-in baseline
    seed = 1                           # of every random draw
    [parameters]                       # optional design sweep
    z_GB = [0.03, 0.06, 0.12]          # values, or
    T_C = { range = [3.0, 8.0], levels = 6 }     # levels of a grid (ranges for "lhs")
    [sampling]
    method = "grid"                    # or "lhs" (Latin hypercube over the ranges)
    points = 20                        # lhs: number of design points
    [uncertainty]
    draws = 200                        # coefficient draws per design point (0: nominal)
    method = "lhs"                     # "lhs", "random" (uniform) or "sobol" (SALib)
    scale = 1.0                        # multiplies every band
    coefficients = ["M_w", "Z_w"]      # default: every coefficient with a band
    bands = { M_w = 0.08 }             # relative half-widths replacing the vehicle's
    gains = "nominal"                  # or "retuned": each draw's own pole placement
    [outputs]
    criticality = true                 # l1 / a3 of the bounding crossings
    region = 16                        # T_C' levels for region I (0: off)
    tolerance = 0                      # speeds of the disturbance tolerance (0: off)
    simulate = []                      # U/U0 of nonlinear simulations per case
    [worst_case]
    starts = 2                         # optimisation starts per end and point (0: off)
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from workbench._format import strict_json
from workbench.errors import InputError
from workbench.model.design import Design, load_design

__all__ = ["SweepSpec", "SweepCase", "SweepSummary", "load_spec", "run_sweep", "summarize", "evaluate_case",
           "SWEEP_PARAMETERS", "COEFFICIENTS"]

#: Design parameters a sweep may vary (design-file keys).  T_C' is also the parameter of
#: every controller's family (pole placement's time constant, an LQR's plane weight
#: scaled by (T_C'/T_C)^4, integral action's five poles).  x_GB is not among them: a
#: trimmed vehicle needs the trim analysis of Section 5.3, not the level one.
SWEEP_PARAMETERS = ("U0", "z_GB", "alpha", "T_C", "delta_sat", "C_D", "plane_scale")
#: Coefficients that may carry a band, with the Vehicle attribute each scales.
COEFFICIENTS = {"Z_w": "Z_w", "M_w": "M_w", "Z_q": "Z_q", "M_q": "M_q", "Z_wdot": "Z_wdot",
                "M_wdot": "M_wdot", "Z_qdot": "Z_qdot", "M_qdot": "M_qdot", "Z_delta": "Z_ds",
                "M_delta": "M_ds", "m_prime": "m_prime", "Iy_prime": "Iy_prime"}

_TOP = {"name", "design", "seed", "parameters", "sampling", "uncertainty", "outputs", "worst_case"}
_SAMPLING = {"method", "points"}
_UNCERTAINTY = {"draws", "method", "scale", "coefficients", "bands", "gains"}
_OUTPUTS = {"criticality", "region", "tolerance", "simulate"}
_WORST = {"starts"}
MAX_CASES = 2_000_000


@dataclass(frozen=True)
class SweepCase:
    """One case: a design point (its parameter values) and a coefficient draw (the
    multipliers of the banded coefficients, 1 for the nominal vehicle)."""

    point: int
    draw: int
    params: tuple   # ((name, value), ...)
    multipliers: tuple  # ((coefficient, factor), ...)
    key: str = ""

    def inputs(self) -> dict:
        return {"point": self.point, "draw": self.draw, "params": dict(self.params),
                "multipliers": dict(self.multipliers)}


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep specification (see the module docstring for the keys)."""

    name: str
    source: str
    base: Design
    seed: int
    parameters: tuple        # ((name, values or (lo, hi)), ...)
    sampling: str
    points: int
    draws: int
    method: str
    bands: tuple             # ((coefficient, relative half-width), ...), scale applied
    outputs: dict
    worst_case_starts: int
    text: str = field(default="", repr=False, compare=False)

    @property
    def coefficients(self) -> tuple:
        return tuple(k for k, _ in self.bands)

    def fingerprint(self) -> dict:
        """What every case's key depends on besides its own inputs: the resolved base
        design (with the vehicle file's hash), the outputs asked for and the version."""
        from workbench import __version__

        base = self.base.to_dict()
        base.pop("source", None)
        base.pop("name", None)
        base.pop("description", None)
        return {"workbench": __version__, "base": base, "vehicle_sha256": _vehicle_hash(self.base),
                "outputs": self.outputs}

    def design_points(self) -> list[dict]:
        """The design points: every grid combination, or ``points`` Latin-hypercube samples."""
        if not self.parameters:
            return [{}]
        names = [n for n, _ in self.parameters]
        if self.sampling == "grid":
            from itertools import product

            axes = [list(v) for _, v in self.parameters]
            return [dict(zip(names, combo, strict=True)) for combo in product(*axes)]
        lo = np.array([v[0] for _, v in self.parameters], dtype=float)
        hi = np.array([v[1] for _, v in self.parameters], dtype=float)
        x = latin_hypercube(self.points, len(names), np.random.default_rng([self.seed, 1]))
        return [dict(zip(names, (lo + row * (hi - lo)).tolist(), strict=True)) for row in x]

    def draw_multipliers(self) -> np.ndarray:
        """(draws + 1, n_coefficients) multipliers: row 0 the nominal vehicle, then the
        draws (the same draws at every design point, so points compare like for like)."""
        k = len(self.bands)
        nominal = np.ones((1, k))
        if self.draws == 0 or k == 0:
            return nominal
        b = np.array([v for _, v in self.bands])
        if self.method == "sobol":
            from SALib.sample import sobol as sobol_sample

            u = sobol_sample.sample(self._salib_problem(), self.draws, calc_second_order=False,
                                    seed=int(self.seed))
            return np.vstack([nominal, u])
        if self.method == "lhs":
            u = latin_hypercube(self.draws, k, np.random.default_rng([self.seed, 2]))
        else:
            u = np.random.default_rng([self.seed, 3]).random((self.draws, k))
        return np.vstack([nominal, 1.0 + (2.0 * u - 1.0) * b])

    def _salib_problem(self) -> dict:
        return {"num_vars": len(self.bands), "names": list(self.coefficients),
                "bounds": [[1.0 - b, 1.0 + b] for _, b in self.bands]}

    def cases(self) -> list[SweepCase]:
        """Every case, in order (point-major), each with its key (built once: the run,
        the summary and the exports all ask for them)."""
        got = self.__dict__.get("_cases")
        if got is None:
            got = tuple(self._build_cases())
            object.__setattr__(self, "_cases", got)
        return list(got)

    def _build_cases(self) -> list[SweepCase]:
        fp = self.fingerprint()
        out = []
        mult = self.draw_multipliers()
        for p, params in enumerate(self.design_points()):
            for j, row in enumerate(mult):
                c = SweepCase(point=p, draw=j, params=tuple(sorted(params.items())),
                              multipliers=tuple(zip(self.coefficients, (float(x) for x in row), strict=True)))
                out.append(replace(c, key=_case_key(fp, c)))
        return out

    def to_dict(self) -> dict:
        return {"name": self.name, "source": self.source, "design": self.base.to_dict(), "seed": self.seed,
                "parameters": {n: list(v) for n, v in self.parameters}, "sampling": self.sampling,
                "points": self.points, "draws": self.draws, "method": self.method,
                "bands": dict(self.bands), "outputs": self.outputs, "worst_case_starts": self.worst_case_starts}


def latin_hypercube(n: int, d: int, rng: np.random.Generator) -> np.ndarray:
    """n points in [0, 1)^d, one in each of the n strata of every axis (McKay, Beckman
    and Conover 1979): an independent random permutation of the strata per axis, a
    uniform point inside each stratum."""
    perm = np.argsort(rng.random((d, n)), axis=1).T  # (n, d): stratum of each point on each axis
    return (perm + rng.random((n, d))) / n


def _ranks(x: np.ndarray) -> np.ndarray:
    """Ranks 1..n, ties given their average rank (as scipy.stats.rankdata)."""
    order = np.argsort(x, kind="mergesort")
    r = np.empty(len(x))
    r[order] = np.arange(1, len(x) + 1)
    xs = x[order]
    start = np.r_[0, np.nonzero(np.diff(xs))[0] + 1]
    end = np.r_[start[1:], len(x)]
    for a, b in zip(start, end, strict=True):
        if b - a > 1:
            r[order[a:b]] = 0.5 * (a + 1 + b)
    return r


def spearman(x, y) -> float:
    """Spearman's rank correlation: Pearson's on the ranks (ties averaged)."""
    rx, ry = _ranks(np.asarray(x, float)), _ranks(np.asarray(y, float))
    rx, ry = rx - rx.mean(), ry - ry.mean()
    den = math.sqrt(float(rx @ rx) * float(ry @ ry))
    return float(rx @ ry / den) if den > 0 else 0.0


def _vehicle_hash(design: Design) -> str:
    p = Path(design.vehicle.path)
    if p.is_file():
        return hashlib.sha256(p.read_bytes()).hexdigest()
    return design.vehicle.path  # a preset: the version identifies it


def _case_key(fingerprint: dict, case: SweepCase) -> str:
    payload = {"fp": fingerprint, "params": dict(case.params), "multipliers": dict(case.multipliers)}
    text = json.dumps(payload, sort_keys=True, allow_nan=False, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


# -- the specification ---------------------------------------------------------------------

def load_spec(path) -> SweepSpec:
    """Read and check a sweep specification; every problem is one :class:`InputError`
    (file, key, value, what is allowed) raised before any case runs."""
    from workbench.model.vehicles._toml import check_keys, read_toml

    path = Path(path)
    raw = read_toml(path)
    src = str(path)
    check_keys(raw, _TOP, (), source=src)
    name = raw.get("name", path.stem)
    if not isinstance(name, str) or not name.strip():
        raise InputError("must be a non-empty string", source=src, key="name", value=name)
    dspec = raw.get("design")
    if dspec is not None and not isinstance(dspec, str):
        raise InputError("must be the path of a design file", source=src, key="design", value=dspec)
    base = load_design(None if dspec is None else (path.parent / dspec))
    seed = raw.get("seed", 1)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63:
        raise InputError("must be a whole number >= 0", source=src, key="seed", value=seed)

    samp = _table(raw, "sampling", _SAMPLING, src)
    sampling = samp.get("method", "grid")
    if sampling not in ("grid", "lhs"):
        raise InputError("must be \"grid\" or \"lhs\"", source=src, key="sampling.method", value=sampling)
    params = _parameters(raw.get("parameters", {}), sampling, base, src)
    points = samp.get("points", 10 if sampling == "lhs" else 0)
    if sampling == "lhs":
        if isinstance(points, bool) or not isinstance(points, int) or not 1 <= points <= 100_000:
            raise InputError("must be a whole number from 1 to 100000", source=src, key="sampling.points",
                             value=points)
    elif "points" in samp:
        raise InputError("goes with method = \"lhs\" (a grid has as many points as its levels make)",
                         source=src, key="sampling.points", value=points)

    unc = _table(raw, "uncertainty", _UNCERTAINTY, src)
    draws = unc.get("draws", 0)
    if isinstance(draws, bool) or not isinstance(draws, int) or not 0 <= draws <= 1_000_000:
        raise InputError("must be a whole number from 0 to 1000000", source=src, key="uncertainty.draws",
                         value=draws)
    method = unc.get("method", "lhs")
    if method not in ("lhs", "random", "sobol"):
        raise InputError("must be \"lhs\", \"random\" or \"sobol\"", source=src, key="uncertainty.method",
                         value=method)
    if method == "sobol":
        try:
            import SALib  # noqa: F401
        except ImportError:
            raise InputError("Sobol indices need SALib: pip install SALib", source=src,
                             key="uncertainty.method", value=method) from None
    scale = unc.get("scale", 1.0)
    if isinstance(scale, bool) or not isinstance(scale, (int, float)) or not 0 <= scale <= 100 \
            or not math.isfinite(scale):
        raise InputError("must be a number from 0 to 100 (a factor on every band)", source=src,
                         key="uncertainty.scale", value=scale)
    bands = _bands(unc, base, float(scale), src, needed=draws > 0)

    out = _table(raw, "outputs", _OUTPUTS, src)
    outputs = _outputs(out, src)
    gains = unc.get("gains", "nominal")
    if gains not in ("nominal", "retuned"):
        raise InputError("must be \"nominal\" (the autopilot designed for the nominal vehicle flies every draw) "
                         "or \"retuned\" (each draw gets the gains its own coefficients give)", source=src,
                         key="uncertainty.gains", value=gains)
    outputs["gains"] = gains
    wc = _table(raw, "worst_case", _WORST, src)
    starts = wc.get("starts", 2 if draws > 0 else 0)
    if isinstance(starts, bool) or not isinstance(starts, int) or not 0 <= starts <= 64:
        raise InputError("must be a whole number from 0 to 64", source=src, key="worst_case.starts", value=starts)

    spec = SweepSpec(name=name, source=src, base=base, seed=int(seed), parameters=params, sampling=sampling,
                     points=int(points), draws=int(draws), method=method, bands=bands, outputs=outputs,
                     worst_case_starts=int(starts), text=path.read_text(encoding="utf-8", errors="replace"))
    # counted before anything is built (a product of three 10,000-level axes is 10^12 points)
    n_points = (math.prod(len(v) for _, v in params) if sampling == "grid" else int(points)) if params else 1
    n = n_points * (1 + spec.draws if method != "sobol" else 1 + spec.draws * (len(bands) + 2))
    if n > MAX_CASES:
        raise InputError(f"asks for {n} cases; at most {MAX_CASES} per sweep", source=src, key="parameters")
    _check_band_corners(spec)
    return spec


def _table(raw, key, allowed, src) -> dict:
    from workbench.model.vehicles._toml import check_keys

    t = raw.get(key, {})
    if not isinstance(t, dict):
        raise InputError("must be a table", source=src, key=key, value=t)
    check_keys(t, allowed, (), source=src, prefix=key + ".")
    return t


def _number(v, src, key) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise InputError("must be a finite number", source=src, key=key, value=v)
    return float(v)


def _parameters(table, sampling, base: Design, src) -> tuple:
    if not isinstance(table, dict):
        raise InputError("must be a table", source=src, key="parameters", value=table)
    out = []
    for name in sorted(table):
        key = f"parameters.{name}"
        if name not in SWEEP_PARAMETERS:
            raise InputError(f"unknown parameter; allowed: {', '.join(SWEEP_PARAMETERS)}", source=src, key=key)
        if name in ("U0",) and base.controller_type == "explicit":
            raise InputError("explicit gains are designed at one U0: sweep U0 with a pole placement, LQR or "
                             "integral controller", source=src, key=key)
        v = table[name]
        if isinstance(v, list):
            if sampling == "lhs":
                raise InputError("a Latin hypercube needs { range = [lo, hi] }, not a list of values",
                                 source=src, key=key, value=v)
            if not v:
                raise InputError("is empty: give at least one value", source=src, key=key, value=v)
            vals = tuple(_number(x, src, key) for x in v)
            if len(set(vals)) != len(vals):
                raise InputError("has a value twice", source=src, key=key, value=v)
            ends = (min(vals), max(vals))
        elif isinstance(v, dict):
            from workbench.model.vehicles._toml import check_keys

            check_keys(v, {"range", "levels"}, ("range",), source=src, prefix=key + ".")
            r = v["range"]
            if not isinstance(r, list) or len(r) != 2:
                raise InputError("must be [lo, hi]", source=src, key=key + ".range", value=r)
            lo, hi = (_number(x, src, key + ".range") for x in r)
            if not lo < hi:
                raise InputError("is empty: need lo < hi", source=src, key=key + ".range", value=r)
            if sampling == "lhs":
                if "levels" in v:
                    raise InputError("goes with a grid, not a Latin hypercube", source=src, key=key + ".levels",
                                     value=v["levels"])
                vals = (lo, hi)
            else:
                lv = v.get("levels", 5)
                if isinstance(lv, bool) or not isinstance(lv, int) or not 2 <= lv <= 10_000:
                    raise InputError("must be a whole number from 2 to 10000", source=src, key=key + ".levels",
                                     value=lv)
                vals = tuple(np.linspace(lo, hi, lv).tolist())
            ends = (lo, hi)
        else:
            raise InputError("must be a list of values or { range = [lo, hi], levels = n }", source=src,
                             key=key, value=v)
        for e in ends:  # the extremes must make valid designs (a design file's checks)
            try:
                base.with_(**{name: e})
            except InputError as exc:
                raise InputError(f"value {e:g} gives no valid design: {exc.reason}", source=src, key=key,
                                 value=v) from None
        out.append((name, vals))
    return tuple(out)


def _bands(unc: dict, base: Design, scale: float, src: str, *, needed: bool) -> tuple:
    given = unc.get("bands", {})
    if not isinstance(given, dict):
        raise InputError("must be a table { coefficient = relative half-width }", source=src,
                         key="uncertainty.bands", value=given)
    vb = dict(base.vehicle.bands)
    for k, v in given.items():
        key = f"uncertainty.bands.{k}"
        if k not in COEFFICIENTS:
            raise InputError(f"unknown coefficient; allowed: {', '.join(COEFFICIENTS)}", source=src, key=key)
        b = _number(v, src, key)
        if b < 0:
            raise InputError("must be >= 0 (a relative half-width, e.g. 0.05 for +-5 %)", source=src, key=key,
                             value=v)
        vb[k] = b
    names = unc.get("coefficients")
    if names is None:
        names = [k for k in COEFFICIENTS if k in vb]
    elif not isinstance(names, list) or not names:
        raise InputError("must be a non-empty list of coefficient names", source=src,
                         key="uncertainty.coefficients", value=names)
    out = []
    for k in names:
        key = "uncertainty.coefficients"
        if k not in COEFFICIENTS:
            raise InputError(f"unknown coefficient {k!r}; allowed: {', '.join(COEFFICIENTS)}", source=src, key=key,
                             value=names)
        if k not in vb:
            raise InputError(f"{k} has no band in the vehicle file ({base.vehicle.path}) or in "
                             f"[uncertainty.bands]", source=src, key=key, value=names)
        b = vb[k] * scale
        if b >= 1.0:
            raise InputError(f"the band of {k} is +-{100 * b:.3g} % after scale = {scale:g}: a band must be "
                             f"below 100 % (the coefficient would change sign)", source=src,
                             key=f"uncertainty.bands.{k}", value=vb[k])
        out.append((k, float(b)))
    if needed and not out:
        raise InputError("draws > 0 but no coefficient has a band", source=src, key="uncertainty.draws")
    return tuple(out)


def _outputs(out: dict, src: str) -> dict:
    crit = out.get("criticality", True)
    if not isinstance(crit, bool):
        raise InputError("must be true or false", source=src, key="outputs.criticality", value=crit)
    region = out.get("region", 0)
    if isinstance(region, bool) or not isinstance(region, int) or not (region == 0 or 4 <= region <= 400):
        raise InputError("must be 0 (off) or a number of T_C' levels from 4 to 400", source=src,
                         key="outputs.region", value=region)
    tol = out.get("tolerance", 0)
    if isinstance(tol, bool) or not isinstance(tol, int) or not 0 <= tol <= 60:
        raise InputError("must be 0 (off) or a number of speeds from 1 to 60", source=src,
                         key="outputs.tolerance", value=tol)
    sim = out.get("simulate", [])
    if not isinstance(sim, list) or any(isinstance(x, bool) or not isinstance(x, (int, float))
                                        or not 0 < x <= 10 for x in sim) or len(sim) > 20:
        raise InputError("must be a list of at most 20 speed ratios U/U0 in (0, 10]", source=src,
                         key="outputs.simulate", value=sim)
    return {"criticality": crit, "region": int(region), "tolerance": int(tol),
            "simulate": [float(x) for x in sim]}


def _check_band_corners(spec: SweepSpec) -> None:
    """Refuse a band that breaks the vehicle: at each end of each band (one coefficient
    at a time, the others nominal) the mass matrix must stay positive definite, the
    planes must control the vehicle at U0, and the closed loop (with the nominal gains)
    must be stable at some speed of the window.  One line, before any case runs."""
    from workbench.model.control_law import CONTROLLABILITY_LIMIT, controllability_condition
    from workbench.model.dynamics import reduced_model

    base = spec.base
    try:
        K = nominal_gains(base)
    except InputError as exc:
        raise InputError(f"the base design has no gains: {exc.reason}", source=spec.source, key="design") from None
    for k, b in spec.bands:
        if b == 0:
            continue
        for sign in (-1.0, 1.0):
            f = 1.0 + sign * b
            where = f"the {'lower' if sign < 0 else 'upper'} end of the band of {k} (x {f:g})"
            try:
                d = perturbed(base, {k: f})
            except InputError as exc:
                raise InputError(f"{where} gives no valid vehicle: {exc.reason}", source=spec.source,
                                 key=f"uncertainty.bands.{k}", value=b) from None
            cond = controllability_condition(reduced_model(d), d.U0)
            if not np.isfinite(cond) or cond > CONTROLLABILITY_LIMIT:
                raise InputError(f"{where} makes the vehicle uncontrollable at U0 (condition number of the "
                                 f"controllability matrix {cond:.3g})", source=spec.source,
                                 key=f"uncertainty.bands.{k}", value=b)
            from workbench.linear.crossings import find_crossings

            cs = find_crossings(d, K=K)
            if not cs.stable_ranges:
                raise InputError(f"{where} makes the closed loop unstable at every speed of the window",
                                 source=spec.source, key=f"uncertainty.bands.{k}", value=b)


# -- one case -------------------------------------------------------------------------------

def design_point(base: Design, params: dict | None = None) -> Design:
    """The nominal design of a point: ``params`` set as a design file would set them."""
    return base.with_(**params) if params else base


def perturbed(design: Design, multipliers: dict) -> Design:
    """The vehicle of one case: each coefficient of ``multipliers`` scaled by its
    factor (the mass matrix checked).  Its autopilot keeps the gains designed for the
    nominal vehicle (:func:`nominal_gains`): the designer does not know the true
    coefficients."""
    if not multipliers or all(f == 1.0 for f in multipliers.values()):
        return design
    v = design.vehicle
    v = replace(v, **{COEFFICIENTS[k]: getattr(v, COEFFICIENTS[k]) * f for k, f in multipliers.items()})
    if not v.mass_matrix_ok:
        raise InputError("the mass matrix is not positive definite", key="uncertainty")
    return replace(design, vehicle=v)


def nominal_gains(base: Design, params: dict | None = None) -> np.ndarray:
    """The gains of a design point, designed on the nominal vehicle (the design's own
    controller: pole placement at -1/T_C, LQR, integral action or explicit gains)."""
    from workbench.model.control_law import design_gains

    return design_gains(design_point(base, params))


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

        s = disturbance_tolerance(d, n_speeds=outputs["tolerance"], duration=1000.0, K=K, cycles=False).smallest()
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


# -- the run ------------------------------------------------------------------------------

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


# -- the robust answers ---------------------------------------------------------------------

QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)


@dataclass(frozen=True)
class PointSummary:
    """The answers for one design point over its coefficient draws.

    Attributes
    ----------
    point : int
    params : dict
        The design parameters of the point.
    cases : int
        Cases stored for it (the nominal vehicle and the draws).
    statuses : dict
        How many cases of each status.
    p_stable_U0 : float
        Share of the draws (nominal excluded when there are draws) stable at U0 with a
        verified interval.
    nominal : dict
        The nominal vehicle's status and interval (lo, hi; None: to the window's edge).
    lo_quantiles, hi_quantiles : dict
        Quantiles (keys "5", "25", "50", "75", "95" %) of the interval's ends over the
        draws with an interval (an end stable to the window's edge counts as the edge).
    p_stable : ndarray
        Share of the draws stable at each U/U0 of the summary's grid.
    sensitivity : dict
        {coefficient: {"hi": rho, "lo": rho}}: Spearman rank correlation of each
        coefficient's multiplier with the margin above U0 (hi - 1) and below (1 - lo);
        an unstable draw counts as margin 0.  None with fewer than 10 draws.
    sobol : dict or None
        First-order and total Sobol indices of the margin above U0 (method "sobol").
    worst : dict or None
        The worst case found over the coefficient box for each end (see
        :func:`worst_case`), checked by the exact analysis.
    region_I : dict or None
        Quantiles of the stable share of the map window (with region data).
    """

    point: int
    params: dict
    cases: int
    statuses: dict
    p_stable_U0: float
    nominal: dict
    lo_quantiles: dict
    hi_quantiles: dict
    p_stable: np.ndarray
    sensitivity: dict | None
    sobol: dict | None = None
    worst: dict | None = None
    region_I: dict | None = None
    p_map: np.ndarray | None = None  # (levels, n_u) share stable over (T_C', U/U0), region data

    def to_dict(self) -> dict:
        return strict_json({"point": self.point, "params": self.params, "cases": self.cases, "statuses": self.statuses,
                       "p_stable_U0": self.p_stable_U0, "nominal": self.nominal,
                       "lo_quantiles": self.lo_quantiles, "hi_quantiles": self.hi_quantiles,
                       "p_stable": self.p_stable.tolist(), "sensitivity": self.sensitivity, "sobol": self.sobol,
                       "worst_case": self.worst, "region_I_fraction": self.region_I,
                       "p_map": None if self.p_map is None else self.p_map.tolist()})


@dataclass(frozen=True)
class SweepSummary:
    """The robust answers of a sweep (:func:`summarize`): one :class:`PointSummary` per
    design point, on a common U/U0 grid."""

    spec: SweepSpec
    u_ratio: np.ndarray
    points: tuple
    run: SweepRun | None = None
    missing: int = 0
    T_C_levels: np.ndarray | None = None

    def to_dict(self) -> dict:
        return strict_json({"spec": self.spec.to_dict(), "run": None if self.run is None else self.run.to_dict(),
                       "missing": self.missing, "u_ratio": self.u_ratio.tolist(),
                       "T_C_levels": None if self.T_C_levels is None else self.T_C_levels.tolist(),
                       "points": [p.to_dict() for p in self.points],
                       "units": "u_ratio, lo, hi U/U0; T_C dimensionless T_C'; p_* shares 0-1; "
                                "sensitivity Spearman rho"})

    def text(self) -> str:
        s = self.spec
        n = sum(p.cases for p in self.points)
        lines = [f"sweep {s.name}: {len(self.points)} design point(s) x {1 + s.draws} vehicle(s) "
                 f"({s.draws} coefficient draws, {s.method}, seed {s.seed}): {n} cases"
                 + (f", {self.missing} not stored yet" if self.missing else "")]
        if self.run is not None:
            r = self.run
            rate = r.computed / r.seconds if r.seconds > 0 and r.computed else 0.0
            where = {"serial": "here", "processes": f"{r.workers} local processes",
                     "dask": f"a Dask cluster of {r.workers} threads"}.get(r.executor, r.executor)
            lines.append(f"  this run: {r.computed} computed ({rate:.0f}/s, {where}), "
                         f"{r.reused} reused from the store" + (f", {r.errors} failed" if r.errors else ""))
        for p in self.points[:20]:
            head = ", ".join(f"{k} = {v:g}" for k, v in p.params.items()) or "the base design"
            nom = p.nominal
            nom_t = (f"nominal stable {_end(nom.get('lo'), 'lo')}-{_end(nom.get('hi'), 'hi')}"
                     if nom.get("status") == "stable" else f"nominal {nom.get('status')}")
            lines.append(f"  {head}: {nom_t}; P(stable at U0) = {p.p_stable_U0:.3f}")
            if p.hi_quantiles:
                q = p.hi_quantiles
                lines.append(f"    upper end U/U0: 5 % {_q(q, '5')}, median {_q(q, '50')}, 95 % {_q(q, '95')}; "
                             f"lower end: median {_q(p.lo_quantiles, '50')}, 95 % {_q(p.lo_quantiles, '95')}")
            if p.worst:
                for side, w in p.worst.items():
                    if w:
                        lines.append(f"    worst case found ({'upper' if side == 'hi' else 'lower'} end): "
                                     f"{_worst_text(side, w, p.sensitivity, 1.0 - p.p_stable_U0)}")
            if p.sensitivity:
                top = sorted(p.sensitivity.items(), key=lambda kv: -abs(kv[1]["hi"]))[:4]
                lines.append("    what moves the upper end most (Spearman rho): "
                             + ", ".join(f"{k} {v['hi']:+.2f}" for k, v in top))
            if p.sobol:
                top = sorted(p.sobol.items(), key=lambda kv: -kv[1]["ST"])[:4]
                lines.append("    Sobol total indices of the upper margin: "
                             + ", ".join(f"{k} {v['ST']:.2f}" for k, v in top))
            if p.region_I:
                lines.append(f"    region I share of the map: median {p.region_I['50']:.3f} "
                             f"(5-95 %: {p.region_I['5']:.3f}-{p.region_I['95']:.3f})")
        if len(self.points) > 20:
            lines.append(f"  ... and {len(self.points) - 20} more design points (in the JSON)")
        return "\n".join(lines)

    def plot(self, ax=None):
        """Probability of stability over U/U0 (or over U/U0 and T_C' with region data)
        and the tornado chart of the coefficients (a ResultPlot)."""
        from workbench.presentation import plots

        return plots.ResultPlot.of(plots.plot_sweep(self, axes=ax))


def _worst_text(side: str, w: dict, sens: dict | None = None, p_unstable: float = 0.0) -> str:
    """The worst case in a line: the end it reaches, and the three coefficients that
    matter most for that end (by rank correlation; else those moved furthest)."""
    if sens:
        order = sorted(w["multipliers"], key=lambda k: -abs(sens.get(k, {}).get(side, 0.0)))
    else:
        order = sorted(w["multipliers"], key=lambda k: -abs(w["multipliers"][k] - 1.0))
    moved = [(k, w["multipliers"][k]) for k in order[:3]]
    where = ", ".join(f"{k} x {v:.3f}" for k, v in moved)
    if w.get("status") == "stable":
        end = w["hi"] if side == "hi" else w["lo"]
        return f"U/U0 {'edge' if end is None else f'{end:.4f}'} (margin {w['margin']:.4f}) at {where}"
    what = str(w.get("status")).replace("_", " ")
    share = f", as {100 * p_unstable:.3g} % of the draws are" if p_unstable > 0 else ""
    return f"{what}{share}; one such vehicle: {where}"


def _end(v, side):
    return ("edge" if v is None else f"{v:.4f}")


def _q(q, k):
    v = q.get(k)
    return "-" if v is None else f"{v:.4f}"


def _margins(res: dict, window) -> tuple[float, float]:
    """(margin above U0, margin below U0) of one case; 0 where not stable at U0."""
    if res.get("status") != "stable":
        return 0.0, 0.0
    hi = window[1] if res["hi"] is None else res["hi"]
    lo = window[0] if res["lo"] is None else res["lo"]
    return hi - 1.0, 1.0 - lo


def summarize(spec: SweepSpec, store, *, run: SweepRun | None = None, executor=None,
              n_u: int = 400) -> SweepSummary:
    """The robust answers from the stored cases of ``spec`` (see :class:`PointSummary`);
    the worst-case searches run on ``executor`` (default: here) and are stored too."""
    cases = spec.cases()
    got = store.get(c.key for c in cases)
    window = spec.base.u_ratio_range
    u = np.linspace(window[0], window[1], n_u)
    by_point: dict[int, list] = {}
    for c in cases:
        if c.key in got:
            by_point.setdefault(c.point, []).append((c, got[c.key][1]))
    points = spec.design_points()
    out = []
    T_levels = None
    for p, params in enumerate(points):
        rows = sorted(by_point.get(p, []), key=lambda cr: cr[0].draw)
        if not rows:
            continue
        draws = [r for r in rows if r[0].draw > 0] or rows
        statuses: dict[str, int] = {}
        for _, r in rows:
            statuses[r["status"]] = statuses.get(r["status"], 0) + 1
        ok = [r for _, r in draws if r["status"] == "stable"]
        p_u0 = len(ok) / len(draws)
        nominal = next((r for c, r in rows if c.draw == 0), None) or {}
        los = np.array([window[0] if r["lo"] is None else r["lo"] for r in ok])
        his = np.array([window[1] if r["hi"] is None else r["hi"] for r in ok])
        qd = lambda a: {f"{100 * q:g}": float(np.quantile(a, q)) for q in QUANTILES} if len(a) else {}  # noqa: E731
        inside = np.zeros((len(draws), n_u), bool)
        for i, (_, r) in enumerate(draws):
            for a, b in r.get("stable_ranges", []):
                inside[i] |= (u > a) & (u < b)
        sens = _sensitivity(spec, draws, window)
        sob = _sobol(spec, draws, window) if spec.method == "sobol" else None
        reg, pmap = None, None
        if spec.outputs.get("region"):
            fr = [r["region"]["region_I_fraction"] for _, r in draws if "region" in r]
            reg = qd(np.array(fr)) if fr else None
            T_levels = np.array(next(r["region"]["T_C"] for _, r in draws if "region" in r)) if fr else None
            if fr:
                pm = np.zeros((len(T_levels), n_u))
                for _, r in draws:
                    for i, row in enumerate(r.get("region", {}).get("stable", [])):
                        for a, b in row:
                            pm[i] += (u > a) & (u < b)
                pmap = pm / len(draws)
        worst = None
        if spec.worst_case_starts and spec.draws > 0 and spec.bands:
            worst = worst_case(spec, store, p, params, draws, executor=executor)
        out.append(PointSummary(point=p, params=dict(params), cases=len(rows), statuses=statuses, p_stable_U0=p_u0,
                                nominal={k: nominal.get(k) for k in ("status", "lo", "hi")},
                                lo_quantiles=qd(los), hi_quantiles=qd(his), p_stable=inside.mean(axis=0),
                                sensitivity=sens, sobol=sob, worst=worst, region_I=reg, p_map=pmap))
    return SweepSummary(spec=spec, u_ratio=u, points=tuple(out), run=run,
                        missing=len(cases) - len(got), T_C_levels=T_levels)


def _sensitivity(spec: SweepSpec, draws, window) -> dict | None:
    if len(draws) < 10 or not spec.bands:
        return None
    X = np.array([[f for _, f in c.multipliers] for c, _ in draws])
    M = np.array([_margins(r, window) for _, r in draws])
    out = {}
    for j, k in enumerate(spec.coefficients):
        row = {}
        for side, col in (("hi", 0), ("lo", 1)):
            if np.ptp(X[:, j]) == 0 or np.ptp(M[:, col]) == 0:
                row[side] = 0.0
            else:
                row[side] = spearman(X[:, j], M[:, col])
        out[k] = row
    return out


def _sobol(spec: SweepSpec, draws, window) -> dict | None:
    from SALib.analyze import sobol as sobol_analyze

    Y = np.array([_margins(r, window)[0] for c, r in draws if c.draw > 0])
    k = len(spec.bands)
    if len(Y) != spec.draws * (k + 2) or len(Y) == 0:
        return None
    res = sobol_analyze.analyze(spec._salib_problem(), Y, calc_second_order=False, print_to_console=False,
                                seed=int(spec.seed))
    return {name: {"S1": float(res["S1"][j]), "ST": float(res["ST"][j]), "ST_conf": float(res["ST_conf"][j])}
            for j, name in enumerate(spec.coefficients)}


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


# -- exports --------------------------------------------------------------------------------

def case_rows(spec: SweepSpec, store) -> list[dict]:
    """One flat row per stored case of ``spec`` (for CSV and pandas): key, point, draw,
    the parameters, the multipliers (``x_<coefficient>``), status, lo, hi (U/U0; empty
    where stable to the window's edge), the number of crossings, the bounding crossings'
    kinds and criticality, the region I share and the message of a failed case."""
    cases = spec.cases()
    got = store.get(c.key for c in cases)
    rows = []
    for c in cases:
        if c.key not in got:
            continue
        res = got[c.key][1]
        row = {"key": c.key, "point": c.point, "draw": c.draw}
        row.update({k: v for k, v in c.params})
        row.update({f"x_{k}": v for k, v in c.multipliers})
        row.update({"status": res.get("status"), "lo": res.get("lo"), "hi": res.get("hi"),
                    "n_crossings": len(res.get("crossings", []))})
        b = res.get("bounding") or {}
        for side in ("lo", "hi"):
            e = b.get(side) or {}
            row[f"{side}_kind"] = e.get("kind")
            row[f"{side}_criticality"] = e.get("criticality")
        row["region_I_fraction"] = (res.get("region") or {}).get("region_I_fraction")
        row["message"] = res.get("message")
        rows.append(row)
    return rows


def to_pandas(spec: SweepSpec, store):
    """The stored cases of ``spec`` as a pandas DataFrame (see :func:`case_rows`)."""
    try:
        import pandas as pd
    except ImportError:
        raise InputError("needs pandas: pip install pandas", key="pandas") from None
    return pd.DataFrame(case_rows(spec, store))


def write_csv(rows: list[dict], path) -> None:
    """The rows of :func:`case_rows` as CSV (written atomically: a whole file or none)."""
    import csv
    import io

    from workbench._atomic import atomic_write

    cols: list[str] = []
    for r in rows:
        cols += [k for k in r if k not in cols]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in cols})
    atomic_write(Path(path), lambda tmp: Path(tmp).write_text(buf.getvalue(), encoding="utf-8"))
