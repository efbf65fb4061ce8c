"""The :class:`Vehicle`: prime hydrodynamic coefficients, mass properties and hull.

A vehicle is data, loaded from TOML (``presets/*.toml`` or a user's file).  Every
numeric entry is an inline table ``{ value = ..., unit = "...", source = "..." }`` or
``{ value = ..., assumed = true, note = "..." }``: a value without a source must say
that it is an assumption, so that reports can list every assumption made.

Coefficients use the standard prime system with the vehicle length L (see
``docs/vehicles.md``): forces by 1/2 rho U^2 L^2, moments by
1/2 rho U^2 L^3, Z_w by 1/2 rho U L^2, Z_q and M_w by 1/2 rho U L^3, M_q by
1/2 rho U L^4, Z_wdot by 1/2 rho L^3, Z_qdot and M_wdot by 1/2 rho L^4, M_qdot by
1/2 rho L^5, m by 1/2 rho L^3 and I_y by 1/2 rho L^5.

Sign conventions: body axes x forward, z down; a positive stern-plane angle gives
Z < 0 at the stern and M < 0 (bow down).  Bow-plane coefficients are stored in the
project's convention: ``delta_b = alpha * delta``, with the bow-plane angle signed so
that alpha > 0 adds to the stern planes' pitching moment (Z_db > 0, M_db < 0).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from itertools import pairwise
from pathlib import Path
from typing import Any

from workbench._checks import checked, optional, path_like
from workbench.constants import DELTA_SAT_MIN
from workbench.errors import InputError
from workbench.model.vehicles._toml import as_float, as_str, check_keys, read_toml
from workbench.model.vehicles.hull import Hull

__all__ = ["Vehicle", "Provenance", "load_vehicle", "preset_names", "HYDRO_KEYS", "BAND_KEYS", "BAND_ATTRIBUTES"]

HYDRO_KEYS = ("Z_w", "M_w", "Z_q", "M_q", "Z_wdot", "M_wdot", "Z_qdot", "M_qdot")
_PLANE_KEYS = ("Z_delta", "M_delta")
_QTY_KEYS = {"value", "unit", "source", "assumed", "note"}
#: Coefficients that may carry an uncertainty band ([uncertainty] table).
BAND_KEYS = HYDRO_KEYS + ("Z_delta", "M_delta", "m_prime", "Iy_prime")
#: The one list of perturbable coefficients: each band's name (as in the file's
#: [uncertainty] table and a sweep's) -> the Vehicle attribute it scales.
BAND_ATTRIBUTES = {**{k: k for k in HYDRO_KEYS}, "Z_delta": "Z_ds", "M_delta": "M_ds", "m_prime": "m_prime",
                   "Iy_prime": "Iy_prime"}
_BAND_ENTRY_KEYS = {"band", "source", "assumed", "note"}


@dataclass(frozen=True)
class Provenance:
    """Where a vehicle value comes from."""

    source: str | None = None
    assumed: bool = False
    unit: str | None = None
    note: str | None = None


@dataclass(frozen=True)
class Vehicle:
    """A vehicle's data for vertical-plane analysis.

    Attributes
    ----------
    name, title : str
        Short identifier and descriptive title.
    L : float
        Reference length of the prime system (m).
    rho : float
        Water density (kg/m^3); cancels out of every reduced coefficient.
    g : float
        Gravitational acceleration (m/s^2).
    m_prime, Iy_prime : float
        Mass and pitch inertia, prime (by 1/2 rho L^3 and 1/2 rho L^5).
    x_G, x_B, z_B : float
        Centre of gravity (longitudinal) and of buoyancy, body axes (m).  z_G is the
        design parameter z_GB (z_G = z_B + z_GB).
    Z_w, M_w, Z_q, M_q, Z_wdot, M_wdot, Z_qdot, M_qdot : float
        Prime hydrodynamic derivatives.
    Z_ds, M_ds : float
        Prime stern-plane derivatives (per rad).
    Z_db, M_db : float
        Prime bow-plane derivatives (per rad), project sign convention.
    has_bow_planes : bool
        False when the vehicle file has no ``[bow_planes]`` table (alpha must be 0).
    hull : Hull
        Local beam b(x) for the cross-flow drag integrals.
    C_D, delta_sat : float
        Default cross-flow drag coefficient and plane saturation angle (rad).
    provenance : dict
        ``{key: Provenance}`` for every numeric value.
    references : dict
        ``{key: full citation}``.
    path : str
        Where the data were read from (``"preset:suboff"`` for presets).
    bands : tuple of (str, float)
        Relative half-widths of the coefficients' uncertainty (``[uncertainty]``; e.g.
        0.05 for +-5 %), each with its provenance under ``uncertainty.<name>``.
    """

    name: str
    title: str
    L: float
    rho: float
    g: float
    m_prime: float
    Iy_prime: float
    x_G: float
    x_B: float
    z_B: float
    Z_w: float
    M_w: float
    Z_q: float
    M_q: float
    Z_wdot: float
    M_wdot: float
    Z_qdot: float
    M_qdot: float
    Z_ds: float
    M_ds: float
    Z_db: float
    M_db: float
    has_bow_planes: bool
    hull: Hull
    C_D: float
    delta_sat: float
    provenance: dict = field(default_factory=dict, compare=False, repr=False)
    references: dict = field(default_factory=dict, compare=False, repr=False)
    path: str = ""
    bands: tuple = field(default=(), compare=False)

    # -- derived -----------------------------------------------------------
    @property
    def half_rho(self) -> float:
        return 0.5 * self.rho

    @property
    def m(self) -> float:
        """Mass (kg)."""
        return self.m_prime * self.half_rho * self.L**3

    @property
    def I_y(self) -> float:
        """Pitch moment of inertia (kg m^2)."""
        return self.Iy_prime * self.half_rho * self.L**5

    @property
    def W(self) -> float:
        """Weight (N); the vehicle is taken neutrally buoyant, W = B."""
        return self.m * self.g

    def D_v_prime(self, x_G: float | None = None) -> float:
        """The mass-matrix determinant D_v of eqns (6)-(8), prime."""
        xg = (self.x_G if x_G is None else x_G) / self.L
        return ((self.m_prime - self.Z_wdot) * (self.Iy_prime - self.M_qdot)
                - (self.m_prime * xg + self.Z_qdot) * (self.m_prime * xg + self.M_wdot))

    @property
    def stability_index(self) -> float:
        """Roddy's (1990) vertical-plane stability index G_v (dimensionless).

        G_v = 1 - M'_w (Z'_q + m') / [Z'_w (M'_q - x'_G m')]; 0 < G_v < 1 means the
        vehicle is straight-line stable in the dive plane.
        """
        xg = self.x_G / self.L
        return 1.0 - self.M_w * (self.Z_q + self.m_prime) / (
            self.Z_w * (self.M_q - xg * self.m_prime))

    @property
    def mass_matrix_ok(self) -> bool:
        """The rigid-body plus added mass matrix is positive definite (m' - Z'_wdot > 0,
        I_y' - M'_qdot > 0 and its determinant D_v' > 0)."""
        return self.m_prime - self.Z_wdot > 0 and self.Iy_prime - self.M_qdot > 0 and self.D_v_prime() > 0

    def scaled(self, multipliers: dict) -> "Vehicle":
        """This vehicle with coefficients multiplied: the one perturbation code of the
        sweep, the coefficient sensitivity and the robustness analyses.

        Parameters
        ----------
        multipliers : dict
            Band name (:data:`BAND_ATTRIBUTES`' keys, e.g. ``"Z_delta"``) or Vehicle
            attribute (e.g. ``"Z_ds"``) -> factor (dimensionless).

        Returns
        -------
        Vehicle
            The scaled vehicle (this one when every factor is 1).

        Raises
        ------
        InputError
            An unknown name, or a mass matrix that is no longer positive definite.
        """
        from dataclasses import replace

        if all(f == 1.0 for f in multipliers.values()):
            return self
        attrs = set(BAND_ATTRIBUTES.values())
        changes = {}
        for k, f in multipliers.items():
            a = BAND_ATTRIBUTES.get(k, k)
            if a not in attrs:
                raise InputError(f"unknown coefficient; allowed: {', '.join(BAND_ATTRIBUTES)}", key=k)
            changes[a] = getattr(self, a) * f
        v = replace(self, **changes)
        if not v.mass_matrix_ok:
            raise InputError("the mass matrix is not positive definite", key="uncertainty",
                             value={k: float(f) for k, f in multipliers.items()})
        return v

    def assumptions(self) -> dict[str, Provenance]:
        """The values that no source gives (``assumed = true``)."""
        return {k: p for k, p in self.provenance.items() if p.assumed}

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "title": self.title, "path": self.path, "L": self.L,
                "m": self.m, "I_y": self.I_y}


# -- loading --------------------------------------------------------------------------

_SECTIONS = {
    "vehicle": ({"name", "title", "notes", "coefficients"}, {"name"}),
    "references": (None, ()),
    "constants": ({"L", "rho", "g"}, {"L", "rho", "g"}),
    "mass": ({"m", "m_prime", "I_y", "Iy_prime", "x_G", "x_B", "z_B"}, {"x_G", "x_B", "z_B"}),
    "hydrodynamics": (set(HYDRO_KEYS), set(HYDRO_KEYS)),
    "stern_planes": (set(_PLANE_KEYS), set(_PLANE_KEYS)),
    "bow_planes": (set(_PLANE_KEYS), set(_PLANE_KEYS)),
    "hull": ({"profile", "x_nose", "x", "b", "source", "assumed", "note"}, {"profile"}),
    "uncertainty": (set(BAND_KEYS), ()),
    "defaults": ({"C_D", "delta_sat"}, {"C_D", "delta_sat"}),
}
_REQUIRED_SECTIONS = ("vehicle", "constants", "mass", "hydrodynamics", "stern_planes",
                      "hull", "defaults")


def preset_names() -> list[str]:
    """Names of the vehicles shipped with the package.

    Returns
    -------
    list of str
        The preset names, sorted (``npsauv``, ``suboff``).
    """
    d = resources.files("workbench.model.vehicles") / "presets"
    return sorted(p.name[:-5] for p in d.iterdir() if p.name.endswith(".toml"))


def _resolve(spec: str | Path, base: Path | None) -> tuple[Path, str]:
    s = str(spec)
    if s in preset_names():
        p = Path(str(resources.files("workbench.model.vehicles") / "presets" / f"{s}.toml"))
        return p, f"preset:{s}"
    p = Path(s).expanduser()
    if not p.is_absolute() and base is not None:
        p = base / p
    if not p.suffix == ".toml" and not p.exists():
        raise InputError(f"not a preset ({', '.join(preset_names())}) nor an existing file",
                         key="vehicle", value=s)
    return p, str(p)


@checked(spec=path_like, base=optional(path_like))
def load_vehicle(spec: str | Path = "suboff", *, base: Path | None = None) -> Vehicle:
    """Load a vehicle by preset name (``"suboff"``, ``"npsauv"``) or TOML path.

    Parameters
    ----------
    spec : str or Path
        Preset name or path to a vehicle TOML file.
    base : Path, optional
        Directory that a relative path is taken from (the design file's folder).

    Returns
    -------
    Vehicle
        The vehicle's data with the provenance of every value.

    Raises
    ------
    InputError
        Missing file, invalid TOML, unknown or missing keys, wrong types, values
        without provenance, or non-physical values (L, m', I_y' <= 0, D_v <= 0).
    """
    path, label = _resolve(spec, base)
    return _parse_vehicle(read_toml(path), source=str(path), label=label)


def _quantity(entry: Any, *, source: str, key: str, prov: dict) -> float:
    if not isinstance(entry, dict):
        raise InputError("must be a table { value = ..., source = \"...\" } or "
                         "{ value = ..., assumed = true }", source=source, key=key, value=entry)
    check_keys(entry, _QTY_KEYS, ("value",), source=source, prefix=key + ".")
    value = as_float(entry["value"], source=source, key=key + ".value")
    unit = entry.get("unit")
    if unit is not None:
        as_str(unit, source=source, key=key + ".unit")
    prov[key] = _entry_provenance(entry, source=source, key=key, unit=unit)
    return value


def _entry_provenance(entry: dict, *, source: str, key: str, unit=None) -> Provenance:
    """The provenance of one entry: ``source = "..."`` or ``assumed = true``, and a note."""
    assumed = entry.get("assumed", False)
    if not isinstance(assumed, bool):
        raise InputError("must be true or false", source=source, key=key + ".assumed", value=assumed)
    src = entry.get("source")
    if src is not None:
        src = as_str(src, source=source, key=key + ".source").strip() or None
    if src is None and not assumed:
        raise InputError("has no provenance: give source = \"...\" or assumed = true",
                         source=source, key=key)
    note = entry.get("note")
    if note is not None:
        as_str(note, source=source, key=key + ".note")
    return Provenance(src, assumed, unit, note)


def _check_tables(data: dict, *, source: str) -> None:
    """Every table of a vehicle file is known, the required ones are there, and each
    has only its allowed keys (and its required ones)."""
    for sec in data:
        if sec not in _SECTIONS:
            raise InputError(f"unknown table; allowed: {', '.join(_SECTIONS)}", source=source, key=sec)
    for sec in _REQUIRED_SECTIONS:
        if sec not in data:
            raise InputError("missing required table", source=source, key=f"[{sec}]")
    for sec, (allowed, required) in _SECTIONS.items():
        if sec in data:
            if not isinstance(data[sec], dict):
                raise InputError("must be a table", source=source, key=sec)
            if allowed is not None:
                check_keys(data[sec], allowed, required, source=source, prefix=sec + ".")


def _check_sizes(values: dict, hull, L: float, *, source: str) -> None:
    """Prime values at most 10 in magnitude (a dimensional value typed as prime is
    caught here) and a hull within +-2 L of the origin."""
    for k, v_ in values.items():
        if abs(v_) > 10.0:
            raise InputError("a prime value must be at most 10 in magnitude (is it dimensional, or "
                             "m and I_y far from neutral buoyancy?)", source=source, key=k, value=v_)
    if (abs(hull.x_front) > 2 * L or abs(hull.x_tail) > 2 * L or hull.length > 2 * L
            or hull.planform_area() > L * L):
        raise InputError(f"the hull must lie within +-2 L = {2 * L:g} m of the origin, with a "
                         f"planform area below L^2", source=source,
                         key="hull")


def _parse_vehicle(data: dict, *, source: str, label: str) -> Vehicle:
    _check_tables(data, source=source)
    prov: dict[str, Provenance] = {}
    q = lambda sec, k: _quantity(data[sec][k], source=source, key=f"{sec}.{k}", prov=prov)  # noqa: E731

    meta = data["vehicle"]
    name = as_str(meta["name"], source=source, key="vehicle.name")
    title = as_str(meta.get("title", name), source=source, key="vehicle.title")
    coeffs = meta.get("coefficients", "prime")
    if coeffs != "prime":
        raise InputError("only prime coefficients are supported", source=source,
                         key="vehicle.coefficients", value=coeffs)
    refs = data.get("references", {})
    for k, v in refs.items():
        as_str(v, source=source, key=f"references.{k}")

    L, rho, g = (q("constants", k) for k in ("L", "rho", "g"))
    # bounds that keep every derived quantity computable (a density of 5e-324 kg/m^3
    # gave a division by zero): from a gas to the densest liquids, a model to a ship
    for k, v, lo, hi, unit in (("L", L, 0.01, 1000.0, "m"), ("rho", rho, 0.01, 1.0e4, "kg/m^3"),
                               ("g", g, 0.01, 100.0, "m/s^2")):
        if not lo <= v <= hi:
            raise InputError(f"must be > 0 and <= {hi:g} ({unit}), at least {lo:g}", source=source,
                             key=f"constants.{k}", value=v)

    mass = data["mass"]
    half = 0.5 * rho
    m_prime = _one_of(mass, "m", "m_prime", lambda v: v / (half * L**3), q, source)
    Iy_prime = _one_of(mass, "I_y", "Iy_prime", lambda v: v / (half * L**5), q, source)
    x_G, x_B, z_B = (q("mass", k) for k in ("x_G", "x_B", "z_B"))

    hyd = {k: q("hydrodynamics", k) for k in HYDRO_KEYS}
    for k, v in hyd.items():
        if abs(v) > 10.0:  # prime derivatives are O(1e-3..1e-1)
            raise InputError("a prime coefficient must be at most 10 in magnitude (is it dimensional?)",
                             source=source, key=f"hydrodynamics.{k}", value=v)
    for k in ("x_G", "x_B", "z_B"):
        v_ = {"x_G": x_G, "x_B": x_B, "z_B": z_B}[k]
        if abs(v_) > L:
            raise InputError(f"must be within +-L = {L:g} m of the origin", source=source,
                             key=f"mass.{k}", value=v_)
    Z_ds, M_ds = q("stern_planes", "Z_delta"), q("stern_planes", "M_delta")
    has_bow = "bow_planes" in data
    Z_db, M_db = ((q("bow_planes", "Z_delta"), q("bow_planes", "M_delta")) if has_bow else (0.0, 0.0))
    hull = _parse_hull(data["hull"], source=source, prov=prov)
    C_D, delta_sat = q("defaults", "C_D"), q("defaults", "delta_sat")
    if not 0 <= C_D <= 10:
        raise InputError("must be >= 0 and <= 10", source=source, key="defaults.C_D", value=C_D)
    if not DELTA_SAT_MIN <= delta_sat <= 1.5707963267948966:
        raise InputError(f"must be > 0 and <= pi/2 (rad), at least {DELTA_SAT_MIN:g}", source=source,
                         key="defaults.delta_sat", value=delta_sat)
    _check_sizes({"stern_planes.Z_delta": Z_ds, "stern_planes.M_delta": M_ds, "bow_planes.Z_delta": Z_db,
                  "bow_planes.M_delta": M_db, "mass.m_prime": m_prime, "mass.Iy_prime": Iy_prime}, hull, L,
                 source=source)

    bands = _parse_bands(data.get("uncertainty", {}), source=source, prov=prov)
    v = Vehicle(name=name, title=title, L=L, rho=rho, g=g, m_prime=m_prime, Iy_prime=Iy_prime,
                x_G=x_G, x_B=x_B, z_B=z_B, Z_ds=Z_ds, M_ds=M_ds, Z_db=Z_db, M_db=M_db,
                has_bow_planes=has_bow, hull=hull, C_D=C_D, delta_sat=delta_sat,
                provenance=prov, references=dict(refs), path=label, bands=bands, **hyd)
    if not v.mass_matrix_ok:
        raise InputError(f"mass matrix is not positive definite (D_v' = {v.D_v_prime():.6g} <= 0, "
                         f"or m' - Z'_wdot or I_y' - M'_qdot <= 0)", source=source, key="mass")
    return v


def _parse_bands(table: dict, *, source: str, prov: dict) -> tuple:
    """[uncertainty]: { band = relative half-width, source = "..." | assumed = true }."""
    out = []
    for k in BAND_KEYS:
        if k not in table:
            continue
        entry, key = table[k], f"uncertainty.{k}"
        if not isinstance(entry, dict):
            raise InputError("must be a table { band = 0.05, source = \"...\" } or { band = ..., assumed = true }",
                             source=source, key=key, value=entry)
        check_keys(entry, _BAND_ENTRY_KEYS, ("band",), source=source, prefix=key + ".")
        b = as_float(entry["band"], source=source, key=key + ".band")
        if not 0 <= b < 1:
            raise InputError("must be >= 0 and < 1 (a relative half-width: 0.05 is +-5 %)", source=source,
                             key=key + ".band", value=entry["band"])
        prov[key] = _entry_provenance(entry, source=source, key=key)
        out.append((k, b))
    return tuple(out)


def _one_of(mass: dict, dim: str, prime: str, to_prime, q, source: str) -> float:
    if (dim in mass) == (prime in mass):
        raise InputError(f"give exactly one of '{dim}' (dimensional) and '{prime}'",
                         source=source, key="mass")
    key = dim if dim in mass else prime
    value = q("mass", key)
    if value <= 0:
        raise InputError("must be > 0", source=source, key=f"mass.{key}", value=value)
    return to_prime(value) if key == dim else value


HULL_SIZE_MAX = 1000.0  # m: no hull station or beam farther from the origin


def _parse_hull(h: dict, *, source: str, prov: dict) -> Hull:
    profile = h["profile"]
    if profile == "groves1989":
        check_keys(h, {"profile", "x_nose"}, {"x_nose"}, source=source, prefix="hull.")
        x_nose = _quantity(h["x_nose"], source=source, key="hull.x_nose", prov=prov)
        from workbench.model.vehicles.hull import _GROVES_BREAKS_FT, FT

        length = _GROVES_BREAKS_FT[-1] * FT
        if not 0.0 < x_nose < length:  # the origin (the centre of buoyancy) is on the hull
            raise InputError(f"must be between 0 and the profile's length {length:.4g} m (the nose ahead of "
                             "the origin, the tail behind it)", source=source, key="hull.x_nose", value=x_nose)
        return Hull("groves1989", x_nose=x_nose, n_per_piece=32)
    if profile == "table":
        check_keys(h, {"profile", "x", "b", "source", "assumed", "note"}, {"x", "b"},
                   source=source, prefix="hull.")
        xs, bs = h["x"], h["b"]
        for k, arr in (("x", xs), ("b", bs)):
            if not isinstance(arr, list) or len(arr) < 2:
                raise InputError("must be a list of at least 2 numbers (m)", source=source,
                                 key=f"hull.{k}", value=arr)
        x = [as_float(v, source=source, key="hull.x") for v in xs]
        b = [as_float(v, source=source, key="hull.b") for v in bs]
        if len(x) != len(b):
            raise InputError(f"hull.x has {len(x)} stations but hull.b has {len(b)} beams",
                             source=source, key="hull")
        if any(x2 <= x1 for x1, x2 in pairwise(x)):
            raise InputError("stations must increase strictly (tail first, m)", source=source,
                             key="hull.x", value=xs)
        if any(v < 0 for v in b):
            raise InputError("beams must be >= 0 (m)", source=source, key="hull.b", value=bs)
        if any(abs(v) > HULL_SIZE_MAX for v in x + b):
            raise InputError(f"stations and beams must be within {HULL_SIZE_MAX:g} m of the origin",
                             source=source, key="hull", value=[xs, bs])
        src = h.get("source")
        if not src and h.get("assumed") is not True:
            raise InputError("has no provenance: give source = \"...\" or assumed = true",
                             source=source, key="hull")
        prov["hull"] = Provenance(src, bool(h.get("assumed", False)), "m", h.get("note"))
        return Hull("table", x=tuple(x), b=tuple(b), n_per_piece=16)
    raise InputError("unknown hull profile; allowed: groves1989, table", source=source,
                     key="hull.profile", value=profile)
