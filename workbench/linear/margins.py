"""How far a design is from losing stability: margins in speed, in T_C' and to
coefficient uncertainty (issue 10: the numbers a reviewer signs).

- **Speed.**  The verified stable interval around U0 (:mod:`.stability`), its ends in
  U/U0, m/s and knots, and how far each is from U0 (per cent).
- **T_C'.**  Along T_C' at the design speed interval: the nearest T_C' below and above
  the design's where the stable interval around U0 vanishes (U0 itself unstable) or
  jumps (another boundary enters the speed range, as the bottom of a Hopf curve does).
  Found on a geometric grid of T_C' and bisected to 1e-5 relative on the direct
  answer of :func:`.crossings.find_crossings`, not read off a map.
- **Coefficients.**  The stable interval with each hydrodynamic derivative changed by
  +-``rel`` (Roddy 1990 gives 4-10 % for SUBOFF), one at a time: which coefficient moves
  the limits most.  This is a local sensitivity, not a worst case.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from workbench._checks import checked, instance, integer, is_design, optional, real, strings
from workbench.linear.crossings import find_crossings
from workbench.model.design import Design
from workbench.model.vehicles.vehicle import BAND_ATTRIBUTES

__all__ = ["KNOT", "SpeedMargins", "TCMargins", "Sensitivity", "speed_margins", "tc_margins",
           "coefficient_sensitivity", "COEFFICIENTS"]

from workbench.constants import KNOT  # m/s per knot (re-exported)

#: The hydrodynamic derivatives the one-at-a-time sensitivity varies (Vehicle attributes;
#: the report's table): a choice among the vehicle's perturbable coefficients
#: (``vehicles.BAND_ATTRIBUTES``), which a test checks.
COEFFICIENTS = ("Z_w", "M_w", "Z_q", "M_q", "Z_wdot", "M_qdot", "Z_ds", "M_ds")


@dataclass(frozen=True)
class SpeedMargins:
    """The stable speed interval around U0 and its distance from U0.

    ``lo``/``hi`` in U/U0 (None: stable to the map's edge, or no interval), with the
    closing crossing's kind and criticality; ``status`` from :mod:`.stability`."""

    U0: float
    status: str
    lo: float | None
    hi: float | None
    lo_kind: str | None = None
    hi_kind: str | None = None
    reason: str | None = None

    def to_dict(self) -> dict:
        def end(u, kind):
            if u is None:
                return None
            return {"u_ratio": u, "U": u * self.U0, "knots": u * self.U0 / KNOT,
                    "percent_from_U0": 100 * (u - 1.0), "closed_by": kind}

        return {"status": self.status, "lo": end(self.lo, self.lo_kind), "hi": end(self.hi, self.hi_kind),
                "reason": self.reason}

    def text(self) -> str:
        if self.status != "stable":
            return f"no verified stable speed range: {self.reason}"
        parts = []
        for name, u, kind in (("lower", self.lo, self.lo_kind), ("upper", self.hi, self.hi_kind)):
            if u is None:
                parts.append(f"no {name} limit within the map")
                continue
            U = u * self.U0
            parts.append(f"{name} limit U/U0 = {u:.4f} ({U:.2f} m/s, {U / KNOT:.2f} kn; "
                         f"{abs(100 * (u - 1)):.1f} % {'below' if u < 1 else 'above'} U0; {kind})")
        return "; ".join(parts)


@checked(design=is_design, cs=optional(instance('.linear.crossings:CrossingSet')))
def speed_margins(design: Design, cs=None) -> SpeedMargins:
    """The speed margins of the design at its own gains.

    Parameters
    ----------
    design : Design
        The design (its plant and its controller's gains).
    cs : CrossingSet, optional
        Its crossings, if already found.

    Returns
    -------
    SpeedMargins
        The stable interval around U0 (U/U0 and m/s) and its distances from U0.
    """
    cs = cs or find_crossings(design)
    st = cs.stability
    if not st.ok:
        return SpeedMargins(design.U0, st.status, None, None, reason=st.reason)
    by = {c.u_ratio: c for c in cs.crossings}

    def kind(u):
        if u is None:
            return None
        c = by.get(u)
        if c is None:
            return None
        name = "pitchfork" if c.kind == "pitchfork" else "Hopf"
        return f"{c.criticality} {name}" if c.criticality else name

    return SpeedMargins(design.U0, st.status, st.lo, st.hi, kind(st.lo), kind(st.hi))


@dataclass(frozen=True)
class TCEvent:
    """Where, moving T_C' from the design's, the stable interval around U0 changes
    abruptly: ``kind`` "lost" (U0 itself turns unstable) or "jump" (an end moves by
    more than 0.02 U/U0 across the located T_C': another boundary enters the range)."""

    T_C: float
    kind: str
    before: tuple | None  # the interval on the design's side
    after: tuple | None

    def to_dict(self) -> dict:
        return {"T_C": self.T_C, "kind": self.kind,
                "interval_before": None if self.before is None else list(self.before),
                "interval_after": None if self.after is None else list(self.after)}


@dataclass(frozen=True)
class TCMargins:
    design_T_C: float
    below: TCEvent | None
    above: TCEvent | None
    search: tuple  # the T_C' range searched

    def to_dict(self) -> dict:
        def ev(e):
            if e is None:
                return None
            d = e.to_dict()
            d["percent_from_design"] = 100 * (e.T_C / self.design_T_C - 1)
            return d

        return {"design_T_C": self.design_T_C, "below": ev(self.below), "above": ev(self.above),
                "search": list(self.search)}

    def text(self) -> str:
        out = []
        for name, e in (("below", self.below), ("above", self.above)):
            if e is None:
                out.append(f"no abrupt change {name} the design within T_C' {self.search[0]:g}-{self.search[1]:g}")
                continue
            pct = 100 * (e.T_C / self.design_T_C - 1)
            what = ("U0 itself turns unstable" if e.kind == "lost" else
                    "another boundary enters the stable speed range")
            after = "none" if e.after is None else f"{_iv(e.after)}"
            out.append(f"at T_C' = {e.T_C:.4f} ({pct:+.1f} %) {what}: U/U0 interval {_iv(e.before)} -> {after}")
        return "; ".join(out)


def _iv(iv) -> str:
    lo, hi = iv
    return f"[{'edge' if lo is None else f'{lo:.4f}'}, {'edge' if hi is None else f'{hi:.4f}'}]"


def _interval(design: Design, T: float):
    from workbench.model.loop import family_member

    return find_crossings(family_member(design, T)).stable_interval()


def _same(a, b, tol=0.02) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return all((x is None and y is None) or (x is not None and y is not None and abs(x - y) < tol)
               for x, y in zip(a, b, strict=True))


@checked(design=is_design, factor=real(1.0, 100.0, lo_open=True), n=integer(2, 1000),
         rtol=real(1e-12, 0.1, lo_open=True), sides=strings)
def tc_margins(design: Design, *, factor: float = 3.0, n: int = 16, rtol: float = 1e-5,
               sides: tuple[str, ...] = ("below", "above")) -> TCMargins:
    """The nearest T_C' below and above the design's where the stable interval around U0 is lost or jumps.

    Parameters
    ----------
    design : Design
        The design (its plant and its controller's gains).
    factor : float
        Search T_C' / factor .. T_C' x factor.
    n : int
        Levels of the geometric grid each way.
    rtol : float
        Relative tolerance of each event's T_C'.
    sides : tuple of "below", "above"
        The sides to search (the other is reported as None; the report searches the
        two on two processes and joins them).

    Returns
    -------
    TCMargins
        The design's T_C' and the event (:class:`TCEvent`) found on each side searched.
    """
    bad = [x for x in sides if x not in ("below", "above")]
    if bad or not sides:
        from workbench.errors import InputError

        raise InputError("must be 'below' and/or 'above'", source="workbench.tc_margins", key="sides",
                         value=list(sides))
    T0 = design.T_C
    lo_lim = max(design.T_C_range[0], T0 / factor) if design.T_C_range[0] < T0 else T0 / factor
    hi_lim = T0 * factor
    base = _interval(design, T0)
    out = {}
    for side, grid in (("below", np.geomspace(T0, lo_lim, n)), ("above", np.geomspace(T0, hi_lim, n))):
        if side not in sides:
            continue
        prev_T, prev = T0, base
        found = None
        for T in grid[1:]:
            cur = _interval(design, float(T))
            if not _same(prev, cur):
                a, b, ia = prev_T, float(T), prev  # a: design side
                ib, halvings = cur, 0
                while abs(b - a) > rtol * T0:
                    m = 0.5 * (a + b)
                    im = _interval(design, m)
                    if _same(ia, im):
                        a, ia = m, im
                    else:
                        b, ib = m, im
                    halvings += 1
                    if halvings == 4 and _same(ia, ib):
                        break  # a steep but continuous motion, not a jump
                if not _same(ia, ib):
                    found = TCEvent(T_C=float(b), kind="lost" if ib is None else "jump", before=ia, after=ib)
                    break
            prev_T, prev = float(T), cur
        out[side] = found
        if base is None:
            break
    return TCMargins(design_T_C=T0, below=out.get("below"), above=out.get("above"), search=(float(lo_lim), hi_lim))


#: Vehicle attribute -> the name of its band in the vehicle file's [uncertainty] table.
_BAND_NAME = {a: k for k, a in BAND_ATTRIBUTES.items()}


@dataclass(frozen=True)
class Sensitivity:
    """The stable interval with each coefficient scaled by 1 -+ its band (one at a
    time): the band of the vehicle file's ``[uncertainty]`` table where it has one
    (SUBOFF: Roddy 1990, App. C), else ``rel``.

    ``bands`` holds (coefficient, relative half-width used, where it came from)."""

    rel: float
    nominal: tuple | None
    rows: tuple  # (coefficient, interval at 1 - band, interval at 1 + band)
    bands: tuple = ()

    def band(self, c: str) -> float:
        """The relative half-width used for coefficient ``c``."""
        return next((b for name, b, _ in self.bands if name == c), self.rel)

    def to_dict(self) -> dict:
        def iv(x):
            return None if x is None else list(x)

        return {"rel": self.rel, "nominal": iv(self.nominal),
                "rows": [{"coefficient": c, "minus": iv(a), "plus": iv(b), "band": self.band(c)}
                         for c, a, b in self.rows],
                "bands": [{"coefficient": c, "band": b, "from": f} for c, b, f in self.bands]}

    def upper_spread(self) -> list[tuple[str, float]]:
        """(coefficient, largest change of the upper limit, U/U0), largest first."""
        out = []
        hi0 = None if self.nominal is None else self.nominal[1]
        for c, a, b in self.rows:
            ch = [abs(x[1] - hi0) for x in (a, b) if x is not None and x[1] is not None and hi0 is not None]
            out.append((c, max(ch) if ch else float("inf")))
        return sorted(out, key=lambda t: -t[1])

    def lost(self) -> list[str]:
        """The changes ("M_w +5 %") that leave no stable interval around U0."""
        out = []
        for c, a, b in self.rows:
            for iv, sign in ((a, "-"), (b, "+")):
                if iv is None:
                    out.append(f"{c} {sign}{100 * self.band(c):g} %")
        return out

    def bands_text(self) -> str:
        """Which band each coefficient was moved by, grouped ("M_w, Z_w 5 %; M_q 10 %")."""
        by: dict = {}
        for c, _a, _b in self.rows:
            by.setdefault(self.band(c), []).append(c)
        return "; ".join(f"{', '.join(cs)} {100 * b:g} %" for b, cs in sorted(by.items()))

    def sources(self) -> str:
        """Where the bands came from, e.g. "roddy1990" or "assumed"."""
        return ", ".join(sorted({f for _, _, f in self.bands})) or f"+-{100 * self.rel:g} % assumed"

    def text(self) -> str:
        top = ", ".join(f"{c} ({d:.3f} U/U0)" for c, d in self.upper_spread()[:3] if np.isfinite(d))
        lost = self.lost()
        out = (f"each coefficient moved by its band ({self.bands_text()}; {self.sources()}), one at a time, "
               f"moves the upper limit most through: {top}")
        if lost:
            out += f"; U0 itself is unstable with {', '.join(lost)}"
        return out


@checked(design=is_design, rel=real(0.0, 0.9, lo_open=True), coefficients=strings)
def coefficient_sensitivity(design: Design, rel: float = 0.10, coefficients=COEFFICIENTS) -> Sensitivity:
    """The stable interval with each hydrodynamic coefficient moved to the ends of its band.

    Each of ``coefficients`` (Vehicle attributes) is scaled by (1 - band) and (1 + band),
    one at a time, with the design's nominal gains.

    Parameters
    ----------
    design : Design
        The design (its plant and its controller's gains).
    rel : float
        The relative half-width for a coefficient the vehicle file gives no band.
    coefficients : sequence of str
        Vehicle attributes to move.

    Returns
    -------
    Sensitivity
        Each coefficient's band and the stable interval at either end of it.
    """
    from workbench.model.control_law import design_gains

    # the gains stay those designed on the nominal coefficients (a schedule is the
    # design's own controller, kept by every scaled design)
    K = None if design.gain_schedule is not None else design_gains(design)

    def iv(d):
        return find_crossings(d, K=K).stable_interval()

    v = design.vehicle
    file_bands = dict(v.bands)
    bands = []
    for c in coefficients:
        name = _BAND_NAME.get(c, c)
        if name in file_bands:
            pv = v.provenance.get(f"uncertainty.{name}")
            where = "assumed" if pv is None or pv.assumed else (pv.source or "the vehicle file")
            bands.append((c, float(file_bands[name]), where))
        else:
            bands.append((c, float(rel), "assumed"))
    rows = []
    for c, b, _ in bands:
        pair = []
        for s in (1 - b, 1 + b):
            d = replace(design, vehicle=v.scaled({c: s}))
            pair.append(iv(d))
        rows.append((c, pair[0], pair[1]))
    return Sensitivity(rel=rel, nominal=iv(design), rows=tuple(rows), bands=tuple(bands))
