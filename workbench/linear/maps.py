"""Bifurcation maps: crossing boundaries in the (U/U0, T_C') plane (the paper's Figs 2-3).

For each of ``levels`` values of T_C' the gains are placed at U0 and every crossing
along U/U0 is found exactly (:mod:`.crossings`), all levels at once.  The points are
then joined into curves through their folds (:mod:`.curves`) and the regions between
them classified (:mod:`.regions`).  The pitchfork is labelled ``P``; Hopf curves
``H1, H2, ...`` in order of their median U/U0.  The Hopf curves' l1 and the
codimension-2 points are added in :mod:`workbench.bifurcation.maps`.

The rows of the map are the design's gain family (:func:`~workbench.model.control_law.family_gains`):
pole placement at -1/T_C, or, for a design with explicit gains, its own nominal pole
pattern scaled in time, which passes through its gains at its own T_C'.

Regions are classified on a grid by (number of unstable real eigenvalues, number of
unstable complex pairs): ``I`` stable; ``II`` real divergence only (the paper's region
II, one real eigenvalue); and, for the oscillatory regions that the paper numbers
III-V without defining each, ``III`` one pair, ``IV`` one pair and a real divergence,
``V`` two pairs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.constants import REGION_GRID
from workbench.linear.crossings import crossings_batch, family_coefficient_pieces, family_crossings
from workbench.linear.curves import (
    Boundary,
    _boundaries,
    _extend_ends,
    _follow_ends,
    _insert_turning_points,
    _join_followed,
)
from workbench.linear.eigen import _frozen
from workbench.linear.regions import (  # noqa: F401  (re-exported: their old home)
    REGION_CODES,
    RegionGrid,
    RegionStrips,
    region_codes,
    region_grid,
    region_label,
    region_strips,
)
from workbench.model.design import Design

__all__ = ["Boundary", "RegionGrid", "BifurcationMap", "MapFamily", "linear_map",
           "region_grid", "region_label", "FAMILY_PARAMETERS"]

FAMILY_PARAMETERS = ("U0", "z_GB", "alpha", "plane_scale", "C_D", "delta_sat", "actuator.time_constant",
                     "actuator.rate_limit_deg_s")


@dataclass(frozen=True)
class BifurcationMap:
    """Boundaries (and optionally regions) of one design's map."""

    design: Design
    T_C_levels: np.ndarray
    u_ratio_range: tuple[float, float]
    boundaries: tuple[Boundary, ...]
    regions: RegionGrid | None = None
    codim2: tuple = ()  # codimension-2 points (bifurcation/codim2.py): GH, BT, ZH, HH
    strips: RegionStrips | None = None  # regions with exact edges in U/U0 (for drawing)
    #: with an observer: region I's share of the window, and the same design's with all
    #: states fed back (the same gains, servo and window): what the observer costs
    observer_cost: dict | None = None

    def region_I_fraction(self) -> float:
        """The fraction of the map window in region I (every eigenvalue stable): the
        exact width in U/U0 of region I on each T_C' level (edges at the crossings),
        averaged over the map's levels.  The one computation behind every "region I"
        figure (compare, the report, the parameter studies).

        Returns
        -------
        float
            A fraction from 0 to 1.
        """
        strips = self.strips
        if strips is None:
            strips = region_strips(self.design, self.T_C_levels, self.u_ratio_range)
        return strips.area_fraction(0)

    def boundary(self, label: str) -> Boundary:
        for b in self.boundaries:
            if b.label == label:
                return b
        raise KeyError(label)

    def to_dict(self, *, regions: bool = False) -> dict:
        d = {"design": self.design.to_dict(),
             "T_C_levels": {"lo": float(self.T_C_levels[0]), "hi": float(self.T_C_levels[-1]),
                            "n": int(len(self.T_C_levels))},
             "u_ratio_range": list(self.u_ratio_range),
             "boundaries": [b.to_dict() for b in self.boundaries],
             "codim2": [p.to_dict() for p in self.codim2]}
        if regions and self.regions is not None:
            d["regions"] = self.regions.to_dict()
        if self.observer_cost is not None:
            d["observer_cost"] = dict(self.observer_cost)
        return d

    def text(self) -> str:
        """The boundaries (label, kind, U/U0 and T_C' extents) and codim-2 points."""
        lines = [f"{self.design.name}: map over U/U0 {self.u_ratio_range[0]:g}-{self.u_ratio_range[1]:g}, "
                 f"T_C' {self.T_C_levels[0]:g}-{self.T_C_levels[-1]:g} ({len(self.T_C_levels)} levels)"]
        for b in self.boundaries:
            lines.append(f"  {b.label:<4} {b.kind:<9} U/U0 {np.min(b.u_ratio):.4f}-{np.max(b.u_ratio):.4f}, "
                         f"T_C' {np.min(b.T_C):.4g}-{np.max(b.T_C):.4g}, {len(b.T_C)} points")
        for p in self.codim2:
            lines.append("  " + p.details())
        if self.observer_cost is not None:
            c = self.observer_cost
            lines.append(f"  observer: region I is {100 * c['region_I_fraction']:.1f} % of the window; with all states "
                         f"fed back (the same gains) {100 * c['state_feedback_region_I_fraction']:.1f} %")
        return "\n".join(lines)

    def plot(self, ax=None, **kwargs):
        """Map figure: shaded regions, labelled boundaries, the design point (a ResultPlot).
        The regions are classified here (strips with exact edges) if the map has none."""
        from dataclasses import replace

        from workbench.presentation import plots

        m = self
        if kwargs.get("regions", True) and self.strips is None and self.regions is None:
            m = replace(self, strips=region_strips(self.design, self.T_C_levels, self.u_ratio_range))
        return plots.ResultPlot.of(plots.plot_map(m, ax=ax, **kwargs))


def linear_map(design: Design, *, levels: int | None = None,
               T_C_range: tuple[float, float] | None = None,
               u_ratio_range: tuple[float, float] | None = None,
               regions: bool | tuple[int, int] = False, strips: bool = False,
               strip_halvings: int = 24) -> BifurcationMap:
    """The linear part of a design's bifurcation map (T_C' against U/U0).

    Every crossing on every level joined into curves, without the nonlinear decorations
    (the Hopf points' l1 and the codimension-2 points are added by
    :func:`workbench.bifurcation.maps.bifurcation_map`).

    Parameters
    ----------
    design : Design
        The design; its gain family gives the rows (:func:`~workbench.model.control_law.family_gains`).
    levels : int, optional
        Number of T_C' levels (default: the design's, 400).
    T_C_range, u_ratio_range : (float, float), optional
        Map window in T_C' (dimensionless) and U/U0 (default: the design's).
    regions : bool or (n_T, n_u)
        Also classify regions on a grid (default shape ``constants.REGION_GRID``, (200, 320)).
    strips : bool
        Also classify the regions as strips with exact edges in U/U0 on the map's levels
        (:func:`~workbench.linear.regions.region_strips`; what the figures shade).
    strip_halvings : int
        Bisections of each strip edge that is not a crossing.

    Returns
    -------
    BifurcationMap
        The boundaries (``l1`` None on every Hopf curve), regions and strips as asked.
    """
    levels = design.levels if levels is None else int(levels)
    tlo, thi = T_C_range or design.T_C_range
    ulo, uhi = u_ratio_range or design.u_ratio_range
    T = np.linspace(tlo, thi, levels)
    b = family_crossings(design, T, ulo, uhi)
    pieces = [(a, bb) for a, bb, _ in family_coefficient_pieces(design, T[:1], ulo, uhi, only=-1)]
    parts = []
    for i, (a, bb) in enumerate(pieces):
        def coeffs_at(Ts, i=i):
            return family_coefficient_pieces(design, Ts, ulo, uhi, only=i)[i][2]

        def crossings_at(Ts, a=a, bb=bb, coeffs_at=coeffs_at):
            return crossings_batch(coeffs_at(Ts), a, bb)

        parts.append(_curves(T, crossings_at(T) if len(pieces) > 1 else b, crossings_at, coeffs_at, (a, bb)))
    bounds = parts[0] if len(parts) == 1 else _join_at_knots(parts, [a for a, _ in pieces[1:]], uhi - ulo)
    grid = None
    if regions:
        nt, nu = REGION_GRID if regions is True else regions
        grid = region_grid(design, np.linspace(ulo, uhi, nu), np.linspace(tlo, thi, nt))
    strip = region_strips(design, T, (ulo, uhi), batch=b, halvings=strip_halvings) if strips else None
    cost = None
    if design.observer is not None:  # what the observer costs: region I with and without it
        from dataclasses import replace

        own = strip if strip is not None else region_strips(design, T, (ulo, uhi), batch=b)
        sf = replace(design, observer=None)
        cost = {"region_I_fraction": float(own.area_fraction(0)),
                "state_feedback_region_I_fraction": float(region_strips(sf, T, (ulo, uhi)).area_fraction(0))}
    return BifurcationMap(design=design, T_C_levels=_frozen(T), u_ratio_range=(ulo, uhi),
                          boundaries=bounds, regions=grid, strips=strip, observer_cost=cost)


def _curves(T: np.ndarray, b, crossings_at, coeffs_at, window: tuple[float, float]) -> tuple[Boundary, ...]:
    """The crossings of every level joined into curves on one window in U/U0 on which
    each level's closed-loop polynomial is one polynomial in u."""
    def refined(Ts):
        r = crossings_at(Ts)
        return Ts[r.rows], r.u, r.omega, r.dlam, r.hopf

    tracks = _boundaries(T, b, window[1] - window[0], refined)
    for _ in range(2):  # a joined track's new end is followed once more
        before = len(tracks)
        tracks = _join_followed(_follow_ends(tracks, T, refined, window), T, window)
        if len(tracks) == before:
            break
    return _insert_turning_points(_extend_ends(tracks, T, coeffs_at, window), T, coeffs_at)


def _join_at_knots(parts, knots, span: float) -> tuple[Boundary, ...]:
    """The curves of a schedule's pieces joined where they meet at a knot (the gains,
    and so the closed-loop polynomial, are continuous there: a curve's end on one side
    and the next piece's end at the same T_C' are one point), then labelled by their
    median speed as :func:`~workbench.linear.curves._boundaries` does."""
    keys = ("T_C", "u_ratio", "omega", "transversality")
    items = [{k: list(getattr(b, k)) for k in keys} | {"kind": b.kind, "piece": i}
             for i, part in enumerate(parts) for b in part]

    def end_at(it, end, knot):
        return abs(it["u_ratio"][end] - knot) <= 1e-9 * max(1.0, span)

    for i, knot in enumerate(knots):
        for a in [it for it in items if it["piece"] == i]:
            for end in (0, -1):
                if a not in items or not end_at(a, end, knot):
                    continue
                Ta, wa = a["T_C"][end], a["omega"][end]
                for c in [it for it in items if it["piece"] == i + 1 and it["kind"] == a["kind"]]:
                    cend = next((e for e in (0, -1) if end_at(c, e, knot)
                                 and abs(c["T_C"][e] - Ta) <= 1e-7 * max(1.0, abs(Ta))
                                 and abs(c["omega"][e] - wa) <= 1e-3 * max(wa, 1e-9)), None)
                    if cend is None:
                        continue
                    head = {k: (a[k] if end == -1 else a[k][::-1]) for k in keys}
                    tail = {k: (c[k] if cend == 0 else c[k][::-1]) for k in keys}
                    a.update({k: head[k] + tail[k][1:] for k in keys})
                    a["piece"] = i + 1  # the joined curve continues on the next piece
                    items.remove(c)
                    break
    out = []
    for kind in ("pitchfork", "hopf"):
        mine = sorted((it for it in items if it["kind"] == kind), key=lambda it: float(np.median(it["u_ratio"])))
        for n, it in enumerate(mine, start=1):
            label = ("P" if n == 1 else f"P{n}") if kind == "pitchfork" else f"H{n}"
            out.append(Boundary(label=label, kind=kind, **{k: _frozen(np.array(it[k])) for k in keys}))
    return tuple(out)


@dataclass(frozen=True)
class MapFamily:
    """Maps of one design with one parameter varied (the paper's Figs 7-9)."""

    parameter: str
    values: tuple
    maps: tuple[BifurcationMap, ...]

    def to_dict(self) -> dict:
        return {"parameter": self.parameter, "values": list(self.values),
                "maps": [m.to_dict() for m in self.maps]}

    def text(self) -> str:
        """Each member's heading (U0, z_GB, alpha) and its map's text."""
        out = []
        for m in self.maps:
            d = m.design
            out.append(f"{d.name}: U0 = {d.U0:g} m/s, z_GB = {d.z_GB:g} m, alpha = {d.alpha:g}\n" + m.text())
        return "\n".join(out)

    def plot(self, ax=None, **kwargs):
        """Overlaid boundaries, one line style per member, with a legend (a ResultPlot)."""
        from workbench.presentation import plots

        return plots.ResultPlot.of(plots.plot_family(self, ax=ax, **kwargs))
