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
[controller]    --     type = "pole_placement" (default; all poles at -1/T_C),
  type                 "explicit" (the gains K), "lqr" (linear-quadratic regulator) or
                       "integral" (integral action on depth: a fifth state z_I' = z,
                       five poles at -1/T_C; every analysis takes the fifth state)
[controller] K SI      explicit gains (delta = -K x) instead of pole placement, e.g.
                       from ``workbench optimize``; T_C then only names the nominal
                       decay floor, and maps show the gains' pole pattern scaled in time.
                       [controller.provenance] says where they came from (method,
                       from, from_sha256, workbench, date, certified, verified,
                       objective; written by ``workbench optimize --save``)
[controller]    SI     LQR weights J = int x^T Q x + R delta^2 dt: Q = [4 diagonal
  Q, R                 entries >= 0] (theta, w, q, z) and R > 0; or Bryson's rule
[controller]    deg,   from the largest acceptable excursions: theta_max_deg (default
  theta_max_deg m/s,   5), w_max (m/s, default: not weighted), q_max_deg (deg/s,
  w_max, ...    m      default: not weighted), z_max (m, default 1), delta_max_deg
                       (default: delta_sat): Q_ii = 1/max_i^2, R = 1/delta_max^2.
                       Maps of an LQR design show R scaled by (T_C'/T_C)^4 per level
[actuator]      s      the plane servo's first-order lag T_a, delta' = (delta_c -
  time_constant        delta) / T_a (default 0: the planes follow the command at
                       once); 0, or 1e-6..10.  A lag adds the plane angle as a state
[actuator]      deg/s  the servo's rate limit |delta'| <= R (default: none); needs a
  rate_limit_deg_s     lag; > 0 and <= 1000.  Inactive at the equilibrium: it moves no
                       linear boundary, only the cycles and the simulations
[observer]      --     a full-order observer on the ``measured`` states (theta, q, z), fed
  type, ...            back instead of the states: "luenberger" (``poles``, 1/s) or
                       "kalman" (noise intensities); :mod:`workbench.model.observer`
=============  ======  ==========================================================

Every value is validated: unknown keys, wrong types and out-of-range values raise
:class:`~workbench.errors.InputError` naming the file (or ``--set``), key and value.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from workbench._checks import checked, optional, path_like, strings
from workbench.errors import InputError
from workbench.model import controllers
from workbench.model.actuator import KEYS as _ACTUATOR_KEYS
from workbench.model.actuator import RATE_LIMIT_MAX_DEG_S, T_A_MAX, T_A_MIN, Actuator
from workbench.model.controllers import PROVENANCE_KEYS, LQRWeights  # noqa: F401  (re-exported: their old home)
from workbench.model.observer import KEY_ROWS as OBSERVER_KEY_ROWS
from workbench.model.observer import KEYS as _OBSERVER_KEYS
from workbench.model.observer import Observer, checked_with_design
from workbench.model.vehicles import Vehicle, load_vehicle
from workbench.model.vehicles._toml import as_float, as_str, check_keys, read_toml

__all__ = ["Design", "LQRWeights", "load_design", "default_design", "parse_override", "DESIGN_KEYS", "key_table",
           "keys_text",
           "CONTROLLER_TYPES"]

DEFAULT_NAME = "suboff-baseline"
_TOP_KEYS = {"name", "description", "vehicle", "U0", "z_GB", "alpha", "T_C", "x_GB", "delta_sat", "C_D", "plane_scale",
             "map", "controller", "report", "actuator", "observer"}
_REQUIRED = ("vehicle", "U0", "z_GB", "T_C")
_MAP_KEYS = {"u_ratio", "T_C", "levels"}
_CONTROLLER_KEYS = controllers.KEYS
CONTROLLER_TYPES = tuple(controllers.TYPES)
DESIGN_KEYS = tuple(sorted(_TOP_KEYS - {"map", "controller", "report", "actuator", "observer"})) + (
    "map.u_ratio", "map.T_C", "map.levels", "report.studies") + tuple(
    f"controller.{k}" for k in sorted(_CONTROLLER_KEYS)) + tuple(f"actuator.{k}" for k in _ACTUATOR_KEYS) + tuple(
    f"observer.{k}" for k in _OBSERVER_KEYS)


#: Physically sensible bounds of the design parameters (see the table above).  Outside
#: them the gains overflow or the closed loop is degenerate in double precision.
U0_RANGE = (0.1, 25.0)          # m/s
T_C_RANGE = (0.01, 1.0e4)       # dimensionless T_C'
PLANE_SCALE_RANGE = (0.01, 100.0)
U_RATIO_MAX = 10.0
#: The smallest plane saturation angle (rad): below it tanh(delta / delta_sat) and the
#: normal forms' 1/delta_sat^2 terms overflow.
from workbench.constants import (  # noqa: E402  (DELTA_SAT_MIN re-exported: its old home)
    DELTA_SAT_MIN,
    MAP_LEVELS,
    MAP_T_C,
    MAP_U_RATIO,
    PAPER_T_C,
    REPORT_STUDIES,
)

#: The built-in baseline (the seed paper's Fig. 2 design); ``designs/suboff-baseline.toml``
#: states the same values.
BASELINE: dict[str, Any] = {
    "name": DEFAULT_NAME,
    "description": "DARPA SUBOFF at 2.7 m/s, stern planes only, T_C' = 4.75 (the seed paper's Fig. 2)",
    "vehicle": "suboff", "U0": 2.7, "z_GB": 0.03, "alpha": 0.0, "T_C": PAPER_T_C,
}


def key_table() -> tuple[tuple[str, str, str, str, str], ...]:
    """Every design key with its unit, default, allowed values and meaning, for
    ``workbench keys`` and the CLI's help (the bounds come from the same constants the
    validation uses, so the table cannot disagree with it).

    Returns
    -------
    tuple of (key, unit, default, allowed, meaning)
        One row per key of :data:`DESIGN_KEYS`, in that order.
    """
    rows = {
        "name": ("--", "the file's stem", "any text", "the design's name (report file names are made safe)"),
        "description": ("--", '""', "any text", "one line shown in reports"),
        "vehicle": ("--", "required", "suboff, npsauv or a vehicle TOML path (relative to the design file)",
                    "the vehicle and its coefficients"),
        "U0": ("m/s", "required", f"{U0_RANGE[0]:g} to {U0_RANGE[1]:g}", "speed at which the gains are designed"),
        "z_GB": ("m", "required", "> 0 and <= L/2", "metacentric height z_G - z_B"),
        "alpha": ("--", "0", "0 to 1 (0 without bow planes)", "bow-to-stern plane ratio, delta_b = alpha delta"),
        "T_C": ("--", "required", f"{T_C_RANGE[0]:g} to {T_C_RANGE[1]:g}",
                "control time constant T_C' = T_C[s] U0 / L (poles at -1/T_C at U0)"),
        "x_GB": ("m", "the vehicle's x_G - x_B", "|x_GB| <= L/2", "trim offset x_G - x_B"),
        "delta_sat": ("rad", "the vehicle's", "> 0 and <= pi/2", "plane saturation angle (eqn 21)"),
        "C_D": ("--", "the vehicle's", "0 to 10", "cross-flow drag coefficient"),
        "plane_scale": ("--", "1", f"{PLANE_SCALE_RANGE[0]:g} to {PLANE_SCALE_RANGE[1]:g}",
                        "multiplier on every control-surface coefficient (Section 5.2)"),
        "map.u_ratio": ("--", str(list(MAP_U_RATIO)), f"[lo, hi], 0 < lo < hi <= {U_RATIO_MAX:g}",
                        "U/U0 window of every analysis along the speed"),
        "map.T_C": ("--", str(list(MAP_T_C)), f"[lo, hi] within {T_C_RANGE[0]:g} to {T_C_RANGE[1]:g}",
                    "T_C' window of maps"),
        "map.levels": ("--", str(MAP_LEVELS), "2 to 20000", "T_C' levels of a map"),
        "report.studies": ("--", "[]", "list from " + ", ".join(REPORT_STUDIES), "extra report pages"),
        "controller.type": ("--", "pole_placement (explicit if K is given)", ", ".join(CONTROLLER_TYPES),
                            "the kind of autopilot"),
        **_controller_key_rows(),
        "actuator.time_constant": ("s", "0 (no servo)", f"0, or {T_A_MIN:g} to {T_A_MAX:g}",
                                   "plane servo lag T_a: delta' = (delta_c - delta) / T_a (adds a state)"),
        "actuator.rate_limit_deg_s": ("deg/s", "none", f"> 0 and <= {RATE_LIMIT_MAX_DEG_S:g}, with a lag",
                                      "plane servo rate limit |delta'| <= R (simulation and cycles only)"),
        **OBSERVER_KEY_ROWS,
    }
    return tuple((k, *rows[k]) for k in DESIGN_KEYS)


def _controller_key_rows() -> dict:
    """The rows of every controller type's own keys; a key two types share (K, provenance)
    gets one row whose allowed values and meaning say both."""
    rows: dict = {}
    for cls in controllers.TYPES.values():
        for k, row in cls.KEYS.items():
            key = f"controller.{k}"
            if key in rows:
                old = rows[key]
                row = (old[0], old[1], f"{old[2]}; {row[2]}", f"{old[3]}; {row[3]}")
            rows[key] = row
    return rows


def keys_text() -> str:
    """:func:`key_table` as aligned text (``workbench keys``).

    Returns
    -------
    str
        One line per key: key, unit, default, allowed values, meaning.
    """
    rows = key_table()
    w = [max(len(r[i]) for r in rows) for i in range(2)]
    lines = ["Design keys (a design file's keys; --set KEY=VALUE overrides one; dotted keys are tables):"]
    for key, unit, default, allowed, meaning in rows:
        lines.append(f"  {key:<{w[0]}}  {unit:<{w[1]}}  {meaning}; default {default}; allowed {allowed}")
    return "\n".join(lines)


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
    u_ratio_range: tuple[float, float] = MAP_U_RATIO
    T_C_range: tuple[float, float] = MAP_T_C
    levels: int = MAP_LEVELS
    description: str = ""
    source: str = "built-in"
    #: the depth autopilot, one of :data:`workbench.model.controllers.TYPES` (its values)
    controller: controllers.Controller = field(default_factory=controllers.PolePlacement)
    report_studies: tuple[str, ...] = ()
    #: the plane servo (``[actuator]``): its lag and rate limit
    actuator: Actuator = field(default_factory=Actuator)
    #: the state observer (``[observer]``), or None: all four states fed back
    observer: Observer | None = None
    #: The keys given by ``--set`` (errors found later name ``--set`` for them, not the file).
    overridden: frozenset = field(default=frozenset(), compare=False)

    def source_of(self, key: str) -> str:
        """Where the value of ``key`` came from: ``"--set"`` or the design file."""
        return "--set" if key in self.overridden else self.source

    @property
    def controller_type(self) -> str:
        """The ``[controller] type``: "pole_placement", "explicit", "lqr", "integral" or "scheduled"."""
        return self.controller.TYPE

    @property
    def gain_schedule(self):
        """The controller when it is scheduled on speed (more than one knot), else None:
        its map's family over T_C' scales each knot's poles in time (:meth:`Scheduled.knot_family`)."""
        c = self.controller
        return c if isinstance(c, controllers.Scheduled) and not c.fixed else None

    @property
    def n_gains(self) -> int:
        """Gains of the autopilot (the states it feeds back): 4 (theta, w, q, z), 5 with
        integral action (z_I)."""
        return self.controller.n_states

    @property
    def n_states(self) -> int:
        """States of the closed loop: the autopilot's :attr:`n_gains`, and the plane angle
        when a servo lags (T_a > 0), and the observer's four estimates with an observer."""
        return self.controller.n_states + (1 if self.T_a > 0 else 0) + (4 if self.observer is not None else 0)

    @property
    def T_a(self) -> float:
        """The plane servo's lag (s); 0: the planes follow the command at once."""
        return self.actuator.T_a

    @property
    def rate_limit(self) -> float | None:
        """The plane servo's rate limit (rad/s), or None."""
        return self.actuator.rate_limit

    @property
    def servo(self) -> bool:
        """A plane servo with a lag (``[actuator] time_constant > 0``): the plane angle is a state."""
        return self.T_a > 0

    @property
    def K(self) -> tuple | None:
        """Explicit gains (SI, delta = -K x), or None for a controller that computes its own."""
        return self.controller.K if isinstance(self.controller, controllers.Explicit) else None

    @property
    def lqr(self) -> controllers.LQRWeights | None:
        """An LQR controller's weights, or None."""
        return self.controller.weights if isinstance(self.controller, controllers.LQR) else None

    @property
    def integral(self) -> bool:
        """Integral action on depth (a fifth state z_I)."""
        return self.controller.n_states == 5

    @property
    def provenance(self) -> tuple:
        """Explicit gains' ``[controller.provenance]`` as (key, value) pairs; () otherwise."""
        return getattr(self.controller, "provenance", ())

    @property
    def T_C_seconds(self) -> float:
        """The control time constant in seconds, T_C = T_C' L / U0."""
        return self.T_C * self.vehicle.L / self.U0

    def with_(self, **changes: Any) -> "Design":
        """A copy with some top-level parameters changed, validated as a file would be.

        ``design.with_(z_GB=0.12, alpha=0.5)``; keys are those of a design file.
        """
        raw = self.to_dict()
        for k in ("source", "K", "controller", "actuator", "observer"):
            raw.pop(k)
        raw.update(self._tables())
        if not raw["report"]["studies"]:
            raw.pop("report")
        raw["vehicle"] = self.vehicle_spec
        raw.update(changes)
        keep = None if "vehicle" in changes else self.vehicle
        return _build(raw, source=self.source, overridden=set(changes), base=Path.cwd(), overrides_by="Design.with_",
                      vehicle=keep)

    def _tables(self) -> dict:
        """The design file's [controller], [actuator] and [observer] tables that are not empty."""
        t = {"controller": self.controller.table(), "actuator": self.actuator.table(),
             "observer": None if self.observer is None else self.observer.table()}
        return {k: v for k, v in t.items() if v}

    def to_toml(self, header: str = "", *, path: str | Path | None = None) -> str:
        """The design as a design file that :func:`load_design` reads back to an equal
        design.

        Parameters
        ----------
        header : str, optional
            Text written as ``#`` comment lines at the top.
        path : str or Path, optional
            Where the file will be written.  A vehicle given by a relative path is
            rebased onto that file's folder (a design written elsewhere keeps its
            vehicle); presets are written by name.  Without ``path`` the vehicle is
            written as an absolute path unless it is a preset.

        Returns
        -------
        str
            TOML text, written by ``tomli_w`` so that every string (quotes,
            backslashes, newlines) round-trips.
        """
        import tomli_w

        raw: dict[str, Any] = {
            "name": self.name, "description": self.description,
            "vehicle": self._vehicle_for(path), "U0": self.U0, "z_GB": self.z_GB, "alpha": self.alpha,
            "T_C": self.T_C, "x_GB": self.x_GB, "delta_sat": self.delta_sat, "C_D": self.C_D,
            "plane_scale": self.plane_scale,
        }
        tables = self._tables()
        raw.update({k: v for k, v in tables.items() if k == "controller"})
        if self.report_studies:
            raw["report"] = {"studies": list(self.report_studies)}
        raw.update({k: v for k, v in tables.items() if k != "controller"})
        raw["map"] = {"u_ratio": list(self.u_ratio_range), "T_C": list(self.T_C_range), "levels": self.levels}
        lines = [f"# {h}" if h else "#" for h in header.splitlines()] if header else []
        if self.K is not None:
            lines.append("# controller.K: delta = -K x with x = (theta, w, q, z), SI units")
        body = tomli_w.dumps(raw)
        return ("\n".join(lines) + "\n" if lines else "") + body

    def _vehicle_for(self, path: str | Path | None) -> str:
        """The ``vehicle`` value of a design file written to ``path``."""
        import os

        from workbench.model.vehicles.vehicle import preset_names

        if self.vehicle_spec in preset_names() and self.vehicle.path.startswith("preset:"):
            return self.vehicle_spec
        resolved = Path(self.vehicle.path).resolve()
        if path is None:
            return str(resolved)
        folder = Path(path).resolve().parent
        try:
            return Path(os.path.relpath(resolved, folder)).as_posix()
        except ValueError:  # another drive (Windows)
            return str(resolved)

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
            "controller": self.controller.to_dict(),
            "actuator": self.actuator.to_dict(),
            "observer": None if self.observer is None else self.observer.to_dict(),
        }


@checked(overrides=optional(strings))
def default_design(overrides: list[str] | None = None) -> Design:
    """The built-in baseline design (the seed paper's Fig. 2), with overrides applied.

    Parameters
    ----------
    overrides : list of str, optional
        ``"KEY=VALUE"`` strings, as for :func:`load_design`.

    Returns
    -------
    Design
        The baseline design.
    """
    raw = dict(BASELINE)
    over = _apply_overrides(raw, overrides or [])
    return _build(raw, source="built-in", overridden=over, base=Path.cwd())


@checked(path=optional(path_like), overrides=optional(strings))
def load_design(path: str | Path | None = None, overrides: list[str] | None = None) -> Design:
    """Load a design file; ``None`` gives the built-in baseline.

    Parameters
    ----------
    path : str or Path, optional
        A design TOML file.
    overrides : list of str, optional
        ``"KEY=VALUE"`` strings (the CLI's ``--set``); VALUE is read as a TOML value
        (``0.12``, ``[0.1, 2.0]``) or else as a string (``vehicle=npsauv``).

    Returns
    -------
    Design
        The validated design, its vehicle loaded.

    Raises
    ------
    InputError
        On the first key or value that is not allowed (file, key, value, what is allowed).
    """
    if path is None:
        return default_design(overrides)
    path = Path(path)
    raw = read_toml(path)
    over = _apply_overrides(raw, overrides or [])
    raw.setdefault("name", path.stem)
    return _build(raw, source=str(path), overridden=over, base=path.parent)


def parse_override(text: str) -> tuple[str, Any]:
    """Split ``"KEY=VALUE"`` into a known key and a typed value.

    Parameters
    ----------
    text : str
        One ``--set`` argument.

    Returns
    -------
    (str, object)
        The key and its value, read as TOML (a number, list or table) or else as a string.

    Raises
    ------
    InputError
        If there is no ``=`` or the key is not a design key.
    """
    if "=" not in text:
        raise InputError("expected KEY=VALUE", source="--set", value=text)
    key, _, val = text.partition("=")
    key, val = key.strip(), val.strip()
    if key not in DESIGN_KEYS:
        raise InputError(f"unknown design key; allowed: {', '.join(DESIGN_KEYS)}",
                         source="--set", key=key)
    from workbench.model.vehicles._toml import MAX_DEPTH, _depth

    try:
        value = tomllib.loads(f"v = {val}")["v"]
    except tomllib.TOMLDecodeError:
        value = val
    except RecursionError:
        raise InputError(f"nested more deeply than {MAX_DEPTH} levels", source="--set", key=key) from None
    if _depth(value) > MAX_DEPTH:
        raise InputError(f"nested more deeply than {MAX_DEPTH} levels", source="--set", key=key)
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
           vehicle: Vehicle | None = None, overrides_by: str = "--set") -> Design:
    src = lambda k: overrides_by if k in overridden or k.partition(".")[0] in overridden else source  # noqa: E731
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
            if exc.key is None:  # the file itself (missing, a folder, unreadable): name the design's key
                raise InputError(f"{exc.source}: {exc.reason}", source=src("vehicle"), key="vehicle",
                                 value=spec) from None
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
    delta_sat = num("delta_sat", vehicle.delta_sat, lo=DELTA_SAT_MIN, lo_open=False, hi=math.pi / 2,
                    what=f"> 0 and <= pi/2 (rad), at least {DELTA_SAT_MIN:g}")
    C_D = num("C_D", vehicle.C_D, lo=0.0, lo_open=False, hi=10.0, what=">= 0 and <= 10")
    plane_scale = num("plane_scale", 1.0, lo=PLANE_SCALE_RANGE[0], lo_open=False, hi=PLANE_SCALE_RANGE[1],
                      what=f"from {PLANE_SCALE_RANGE[0]:g} to {PLANE_SCALE_RANGE[1]:g}")

    m = raw.get("map", {})
    if not isinstance(m, dict):
        raise InputError("must be a table", source=source, key="map")
    check_keys(m, _MAP_KEYS, (), source=source, prefix="map.")
    msrc = lambda k: src("map." + k)  # noqa: E731
    u_rng = _range(m.get("u_ratio", list(MAP_U_RATIO)), source=msrc("u_ratio"), key="map.u_ratio", hi=U_RATIO_MAX)
    tc_rng = _range(m.get("T_C", list(MAP_T_C)), source=msrc("T_C"), key="map.T_C", hi=T_C_RANGE[1],
                    lo=T_C_RANGE[0])
    levels = m.get("levels", MAP_LEVELS)
    if isinstance(levels, bool) or not isinstance(levels, int) or not 2 <= levels <= 20000:
        raise InputError("must be a whole number from 2 to 20000", source=msrc("levels"),
                         key="map.levels", value=levels)
    controller = controllers.from_table(raw.get("controller", {}), source=source, src=src, delta_sat=delta_sat)
    rep = raw.get("report", {})
    if not isinstance(rep, dict):
        raise InputError("must be a table", source=source, key="report")
    check_keys(rep, {"studies"}, (), source=source, prefix="report.")
    studies = rep.get("studies", [])
    rsrc = src("report.studies")
    if not isinstance(studies, list) or any(s_ not in REPORT_STUDIES for s_ in studies):
        raise InputError(f"must be a list of study names from {', '.join(REPORT_STUDIES)}",
                         source=rsrc, key="report.studies", value=studies)
    actuator = Actuator.from_table(raw.get("actuator", {}), source=source, src=src)
    observer = Observer.from_table(raw["observer"], source=source, src=src) if "observer" in raw else None
    design = Design(name=name, vehicle=vehicle, vehicle_spec=spec, U0=U0, z_GB=z_GB, T_C=T_C, controller=controller,
                  report_studies=tuple(studies), actuator=actuator, observer=observer,
                  alpha=alpha, x_GB=x_GB, delta_sat=delta_sat, C_D=C_D, plane_scale=plane_scale,
                  u_ratio_range=u_rng, T_C_range=tc_rng, levels=levels, description=desc,
                  source=source, overridden=frozenset(overridden))
    return design if observer is None else checked_with_design(design, src)


def _toml_value(v) -> str:
    """A provenance value as TOML: a string or a list of numbers."""
    if isinstance(v, str):
        import json

        return json.dumps(v)  # JSON's escapes are TOML's basic-string escapes
    return "[" + ", ".join(repr(float(x)) for x in v) + "]"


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
