"""The sweep specification: its TOML keys, every one checked before any work (see
:mod:`workbench.synthesis.sweep` for the keys), and the cases it expands to."""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from workbench.errors import InputError
from workbench.model.design import Design, load_design
from workbench.model.vehicles.vehicle import BAND_ATTRIBUTES

#: Design parameters a sweep may vary (design-file keys).  T_C' is also the parameter of
#: every controller's family (pole placement's time constant, an LQR's plane weight
#: scaled by (T_C'/T_C)^4, integral action's five poles).  x_GB is not among them: a
#: trimmed vehicle needs the trim analysis of Section 5.3, not the level one.
SWEEP_PARAMETERS = ("U0", "z_GB", "alpha", "T_C", "delta_sat", "C_D", "plane_scale")
#: Coefficients that may carry a band, with the Vehicle attribute each scales (the
#: vehicle's own list).
COEFFICIENTS = BAND_ATTRIBUTES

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


def _vehicle_hash(design: Design) -> str:
    p = Path(design.vehicle.path)
    if p.is_file():
        return hashlib.sha256(p.read_bytes()).hexdigest()
    return design.vehicle.path  # a preset: the version identifies it


def _case_key(fingerprint: dict, case: SweepCase) -> str:
    payload = {"fp": fingerprint, "params": dict(case.params), "multipliers": dict(case.multipliers)}
    text = json.dumps(payload, sort_keys=True, allow_nan=False, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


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
    return replace(design, vehicle=design.vehicle.scaled(multipliers))


def nominal_gains(base: Design, params: dict | None = None) -> np.ndarray:
    """The gains of a design point, designed on the nominal vehicle (the design's own
    controller: pole placement at -1/T_C, LQR, integral action or explicit gains)."""
    from workbench.model.control_law import design_gains

    return design_gains(design_point(base, params))
