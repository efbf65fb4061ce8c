"""The :class:`Design`: a vehicle at an operating point with its depth autopilot.

A design file (``designs/*.toml``) names the vehicle (a preset or a path relative to
the design file) and the parameters of the seed paper:

=============  ======  ==========================================================
key            unit    meaning
=============  ======  ==========================================================
vehicle        --      preset name (``suboff``, ``npsauv``) or vehicle TOML path
U0             m/s     nominal speed at which the gains are computed, 0.1..25
                       (0.2 to 49 kt: from hovering trim to the fastest submarines)
z_GB           m       metacentric height z_G - z_B, > 0 (statically stable) and <= L/2
alpha          --      bow-to-stern plane ratio, delta_b = alpha delta (eqn 13), 0..1
T_C            --      control time constant T_C' = T_C[s] U0 / L (all four poles
                       at -1/T_C at U0), 0.01..10000 (the paper's maps: 0.5..30)
x_GB           m       trim x_G - x_B (default: the vehicle's), |x_GB| <= L/2
delta_sat      rad     plane saturation angle of eqn (21) (default: the vehicle's), 0..pi/2
C_D            --      cross-flow drag coefficient (default: the vehicle's), 0..10
plane_scale    --      multiplier on every control-surface coefficient (Section 5.2),
                       0.01..100
[map] u_ratio  --      [lo, hi] range of U/U0 (default [0.05, 2.0]), within (0, 10]
[map] T_C      --      [lo, hi] range of T_C' (default [0.5, 30]), within [0.01, 10000]
[map] levels   --      number of T_C' levels of a map (default 400)
[report]       --      studies = [...]: parameter studies for the report, from
  studies              speed, metacentric, bowplanes, lowspeed, planes, trim
[controller] K SI      explicit gains (delta = -K x) instead of pole placement, e.g.
                       from ``workbench optimize``; T_C then only names the nominal
                       decay floor, and maps still show the pole-placement family
=============  ======  ==========================================================

Every value is validated: unknown keys, wrong types and out-of-range values raise
:class:`~workbench.errors.InputError` naming the file (or ``--set``), key and value.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .errors import InputError
from .vehicles import Vehicle, load_vehicle
from .vehicles._toml import as_float, as_str, check_keys, read_toml

__all__ = ["Design", "load_design", "default_design", "parse_override", "DESIGN_KEYS"]

DEFAULT_NAME = "suboff-baseline"
_TOP_KEYS = {"name", "description", "vehicle", "U0", "z_GB", "alpha", "T_C", "x_GB",
             "delta_sat", "C_D", "plane_scale", "map", "controller", "report"}
_REQUIRED = ("vehicle", "U0", "z_GB", "T_C")
_MAP_KEYS = {"u_ratio", "T_C", "levels"}
DESIGN_KEYS = tuple(sorted(_TOP_KEYS - {"map", "controller", "report"})) + (
    "map.u_ratio", "map.T_C", "map.levels", "controller.K", "report.studies")
#: Physically sensible bounds of the design parameters (see the table above).  Outside
#: them the gains overflow or the closed loop is degenerate in double precision.
U0_RANGE = (0.1, 25.0)          # m/s
T_C_RANGE = (0.01, 1.0e4)       # dimensionless T_C'
PLANE_SCALE_RANGE = (0.01, 100.0)
U_RATIO_MAX = 10.0

#: Parameter studies a design can ask its report for (workbench.synthesis.studies).
REPORT_STUDIES = ("speed", "metacentric", "bowplanes", "lowspeed", "planes", "trim")

#: The built-in baseline (the seed paper's Fig. 2 design); ``designs/suboff-baseline.toml``
#: states the same values.
BASELINE: dict[str, Any] = {
    "name": DEFAULT_NAME,
    "description": "DARPA SUBOFF at 2.7 m/s, stern planes only, T_C' = 4.75 (the seed paper's Fig. 2)",
    "vehicle": "suboff", "U0": 2.7, "z_GB": 0.03, "alpha": 0.0, "T_C": 4.75,
}


@dataclass(frozen=True)
class Design:
    """A vehicle, an operating point, a depth autopilot and the map window.

    Attributes are those of the table in the module docstring; ``T_C`` is the
    dimensionless T_C' and ``u_ratio_range``/``T_C_range``/``levels`` the map window.
    """

    name: str
    vehicle: Vehicle
    vehicle_spec: str
    U0: float
    z_GB: float
    T_C: float
    alpha: float = 0.0
    x_GB: float = 0.0
    delta_sat: float = 0.4
    C_D: float = 0.6
    plane_scale: float = 1.0
    u_ratio_range: tuple[float, float] = (0.05, 2.0)
    T_C_range: tuple[float, float] = (0.5, 30.0)
    levels: int = 400
    description: str = ""
    source: str = "built-in"
    K: tuple[float, float, float, float] | None = None
    report_studies: tuple[str, ...] = ()

    @property
    def T_C_seconds(self) -> float:
        """The control time constant in seconds, T_C = T_C' L / U0."""
        return self.T_C * self.vehicle.L / self.U0

    def with_(self, **changes: Any) -> "Design":
        """A copy with some top-level parameters changed, validated as a file would be.

        ``design.with_(z_GB=0.12, alpha=0.5)``; keys are those of a design file.
        """
        raw = self.to_dict()
        raw.pop("source")
        K = raw.pop("K")
        if K is not None:
            raw["controller"] = {"K": K}
        if not raw["report"]["studies"]:
            raw.pop("report")
        raw["vehicle"] = self.vehicle_spec
        raw.update(changes)
        keep = None if "vehicle" in changes else self.vehicle
        return _build(raw, source=self.source, overridden=set(changes), base=Path.cwd(),
                      vehicle=keep)

    def to_toml(self, header: str = "") -> str:
        """The design as a design file that :func:`load_design` reads back to an equal
        design (the vehicle is referred to as it was given: preset name or path)."""
        lines = [f"# {h}" if h else "#" for h in header.splitlines()] if header else []
        desc = (self.description or self.name).replace('"', "'")
        lines += [f'name = "{self.name}"', f'description = "{desc}"',
                  f'vehicle = "{self.vehicle_spec}"', f"U0 = {self.U0!r}", f"z_GB = {self.z_GB!r}",
                  f"alpha = {self.alpha!r}", f"T_C = {self.T_C!r}", f"x_GB = {self.x_GB!r}",
                  f"delta_sat = {self.delta_sat!r}", f"C_D = {self.C_D!r}",
                  f"plane_scale = {self.plane_scale!r}", ""]
        if self.K is not None:
            lines += ["[controller]", "K = [" + ", ".join(repr(float(k)) for k in self.K)
                      + "]   # delta = -K x; theta, w, q, z (SI)", ""]
        if self.report_studies:
            lines += ["[report]", "studies = [" + ", ".join(f'"{s_}"' for s_ in self.report_studies) + "]", ""]
        lines += ["[map]", f"u_ratio = [{self.u_ratio_range[0]!r}, {self.u_ratio_range[1]!r}]",
                  f"T_C = [{self.T_C_range[0]!r}, {self.T_C_range[1]!r}]", f"levels = {self.levels}", ""]
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """The resolved design, as written in every JSON output (``"design"``)."""
        return {
            "name": self.name, "description": self.description, "source": self.source,
            "vehicle": self.vehicle_spec,
            "U0": self.U0, "z_GB": self.z_GB, "alpha": self.alpha, "T_C": self.T_C,
            "x_GB": self.x_GB, "delta_sat": self.delta_sat, "C_D": self.C_D,
            "plane_scale": self.plane_scale,
            "map": {"u_ratio": list(self.u_ratio_range), "T_C": list(self.T_C_range),
                    "levels": self.levels},
            "K": None if self.K is None else list(self.K),
            "report": {"studies": list(self.report_studies)},
        }


def default_design(overrides: list[str] | None = None) -> Design:
    """The built-in baseline design, with ``KEY=VALUE`` overrides applied."""
    raw = dict(BASELINE)
    over = _apply_overrides(raw, overrides or [])
    return _build(raw, source="built-in", overridden=over, base=Path.cwd())


def load_design(path: str | Path | None = None, overrides: list[str] | None = None) -> Design:
    """Load a design file; ``None`` gives the built-in baseline.

    Parameters
    ----------
    path : str or Path, optional
        A design TOML file.
    overrides : list of str, optional
        ``"KEY=VALUE"`` strings (the CLI's ``--set``); VALUE is read as a TOML value
        (``0.12``, ``[0.1, 2.0]``) or else as a string (``vehicle=npsauv``).
    """
    if path is None:
        return default_design(overrides)
    path = Path(path)
    raw = read_toml(path)
    over = _apply_overrides(raw, overrides or [])
    raw.setdefault("name", path.stem)
    return _build(raw, source=str(path), overridden=over, base=path.parent)


def parse_override(text: str) -> tuple[str, Any]:
    """Split ``"KEY=VALUE"`` into a known key and a typed value."""
    if "=" not in text:
        raise InputError("expected KEY=VALUE", source="--set", value=text)
    key, _, val = text.partition("=")
    key, val = key.strip(), val.strip()
    if key not in DESIGN_KEYS:
        raise InputError(f"unknown design key; allowed: {', '.join(DESIGN_KEYS)}",
                         source="--set", key=key)
    try:
        value = tomllib.loads(f"v = {val}")["v"]
    except tomllib.TOMLDecodeError:
        value = val
    return key, value


def _apply_overrides(raw: dict, overrides: list[str]) -> set[str]:
    done = set()
    for text in overrides:
        key, value = parse_override(text)
        if "." in key:
            table, sub = key.split(".", 1)
            m = raw.setdefault(table, {})
            if not isinstance(m, dict):
                raise InputError("must be a table", key=table)
            m[sub] = value
        else:
            raw[key] = value
        done.add(key)
    return done


def _build(raw: dict, *, source: str, overridden: set[str], base: Path | None,
           vehicle: Vehicle | None = None) -> Design:
    src = lambda k: "--set" if k in overridden else source  # noqa: E731
    check_keys(raw, _TOP_KEYS, _REQUIRED, source=source)
    name = as_str(raw.get("name", DEFAULT_NAME), source=src("name"), key="name")
    desc = as_str(raw.get("description", ""), source=src("description"), key="description")
    spec = as_str(raw["vehicle"], source=src("vehicle"), key="vehicle")
    if vehicle is None:
        try:
            vehicle = load_vehicle(spec, base=Path.cwd() if "vehicle" in overridden else base)
        except InputError as exc:
            if exc.source is None:
                raise InputError(exc.reason, source=src("vehicle"), key="vehicle", value=spec) from None
            raise

    def num(key, default=None, *, lo=None, lo_open=True, hi=None, what=""):
        if key not in raw:
            return default
        v = as_float(raw[key], source=src(key), key=key)
        bad_lo = lo is not None and (v <= lo if lo_open else v < lo)
        bad_hi = hi is not None and v > hi
        if bad_lo or bad_hi:
            raise InputError(f"must be {what}", source=src(key), key=key, value=raw[key])
        return v

    U0 = num("U0", lo=U0_RANGE[0], lo_open=False, hi=U0_RANGE[1],
             what=f"from {U0_RANGE[0]:g} to {U0_RANGE[1]:g} (m/s)")
    z_GB = num("z_GB", lo=0.0, hi=0.5 * vehicle.L,
               what=f"> 0 (statically stable, z_G > z_B) and <= L/2 = {0.5 * vehicle.L:g} (m)")
    T_C = num("T_C", lo=T_C_RANGE[0], lo_open=False, hi=T_C_RANGE[1],
              what=f"from {T_C_RANGE[0]:g} to {T_C_RANGE[1]:g} (dimensionless T_C' = T_C[s] U0 / L)")
    alpha = num("alpha", 0.0, lo=0.0, lo_open=False, hi=1.0,
                what="between 0 (stern planes only) and 1 (maximum bow-plane activity)")
    if alpha != 0.0 and not vehicle.has_bow_planes:
        raise InputError(f"vehicle '{vehicle.name}' has no bow planes: alpha must be 0",
                         source=src("alpha"), key="alpha", value=raw["alpha"])
    x_GB = num("x_GB", vehicle.x_G - vehicle.x_B)
    if abs(x_GB) > 0.5 * vehicle.L:
        if "x_GB" in raw:
            raise InputError(f"must be within +-L/2 = {0.5 * vehicle.L:g} (m)", source=src("x_GB"),
                             key="x_GB", value=raw["x_GB"])
        raise InputError(f"x_G - x_B = {x_GB:g} m from the vehicle data must be within +-L/2 = "
                         f"{0.5 * vehicle.L:g} m", source=vehicle.path, key="mass.x_G")
    delta_sat = num("delta_sat", vehicle.delta_sat, lo=0.0, hi=math.pi / 2,
                    what="> 0 and <= pi/2 (rad)")
    C_D = num("C_D", vehicle.C_D, lo=0.0, lo_open=False, hi=10.0, what=">= 0 and <= 10")
    plane_scale = num("plane_scale", 1.0, lo=PLANE_SCALE_RANGE[0], lo_open=False, hi=PLANE_SCALE_RANGE[1],
                      what=f"from {PLANE_SCALE_RANGE[0]:g} to {PLANE_SCALE_RANGE[1]:g}")

    m = raw.get("map", {})
    if not isinstance(m, dict):
        raise InputError("must be a table", source=source, key="map")
    check_keys(m, _MAP_KEYS, (), source=source, prefix="map.")
    msrc = lambda k: src("map." + k)  # noqa: E731
    u_rng = _range(m.get("u_ratio", [0.05, 2.0]), source=msrc("u_ratio"), key="map.u_ratio", hi=U_RATIO_MAX)
    tc_rng = _range(m.get("T_C", [0.5, 30.0]), source=msrc("T_C"), key="map.T_C", hi=T_C_RANGE[1],
                    lo=T_C_RANGE[0])
    levels = m.get("levels", 400)
    if isinstance(levels, bool) or not isinstance(levels, int) or not 2 <= levels <= 20000:
        raise InputError("must be a whole number from 2 to 20000", source=msrc("levels"),
                         key="map.levels", value=levels)
    ctl = raw.get("controller", {})
    if not isinstance(ctl, dict):
        raise InputError("must be a table", source=source, key="controller")
    check_keys(ctl, {"K"}, (), source=source, prefix="controller.")
    K = None
    if "K" in ctl:
        ksrc = src("controller.K")
        Kraw = ctl["K"]
        if not isinstance(Kraw, list) or len(Kraw) != 4:
            raise InputError("must be a list of 4 gains [theta, w, q, z] (delta = -K x, SI)",
                             source=ksrc, key="controller.K", value=Kraw)
        K = tuple(as_float(v, source=ksrc, key="controller.K") for v in Kraw)
        if K[3] == 0.0:
            raise InputError("the depth gain K[3] must not be 0: without depth feedback the closed "
                             "loop keeps an eigenvalue at 0 at every speed (z enters no other "
                             "equation)", source=ksrc, key="controller.K", value=Kraw)
        if max(abs(k) for k in K) > 1e12:
            raise InputError("gains must be at most 1e12 in magnitude (SI)", source=ksrc,
                             key="controller.K", value=Kraw)
    rep = raw.get("report", {})
    if not isinstance(rep, dict):
        raise InputError("must be a table", source=source, key="report")
    check_keys(rep, {"studies"}, (), source=source, prefix="report.")
    studies = rep.get("studies", [])
    rsrc = src("report.studies")
    if not isinstance(studies, list) or any(s_ not in REPORT_STUDIES for s_ in studies):
        raise InputError(f"must be a list of study names from {', '.join(REPORT_STUDIES)}",
                         source=rsrc, key="report.studies", value=studies)
    return Design(name=name, vehicle=vehicle, vehicle_spec=spec, U0=U0, z_GB=z_GB, T_C=T_C, K=K,
                  report_studies=tuple(studies),
                  alpha=alpha, x_GB=x_GB, delta_sat=delta_sat, C_D=C_D, plane_scale=plane_scale,
                  u_ratio_range=u_rng, T_C_range=tc_rng, levels=levels, description=desc,
                  source=source)


def _range(value: Any, *, source: str, key: str, hi: float, lo: float = 0.0) -> tuple[float, float]:
    ok = isinstance(value, list) and len(value) == 2
    if ok:
        a, b = (as_float(v, source=source, key=key) for v in value)
        ok = (lo <= a if lo > 0 else 0 < a) and a < b <= hi
    if not ok:
        low = f"{lo:g} <= lo" if lo > 0 else "0 < lo"
        raise InputError(f"must be [lo, hi] with {low} < hi <= {hi:g}", source=source,
                         key=key, value=value)
    return (a, b)
