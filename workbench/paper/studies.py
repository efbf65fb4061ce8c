"""The seed paper's Section 5 parameter studies, as data and figures.

Each study varies one design parameter over the paper's values and records, per
member: the bifurcation map (boundaries with l1), the stern-plane reversal speed in
knots, the stable interval at the design T_C', the fraction of the map window in
region I, and how many Hopf boundary points are super- or subcritical.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench._checks import checked, integer, is_design, optional, text
from workbench.bifurcation.maps import bifurcation_map
from workbench.constants import REGION_GRID_STUDY
from workbench.errors import InputError
from workbench.linear.crossings import find_crossings
from workbench.linear.maps import MapFamily
from workbench.model.design import Design

__all__ = ["STUDIES", "Study", "run_study"]

KNOT = 1852.0 / 3600.0

#: name: (parameter, values, base overrides, the paper's figure)
STUDIES = {
    "speed": ("U0", (0.9, 2.7, 4.5), {}, "Fig. 7: nominal speed U0"),
    "metacentric": ("z_GB", (0.03, 0.06, 0.09, 0.12), {}, "Fig. 8: metacentric height z_GB"),
    "bowplanes": ("alpha", (0.0, 0.5, 1.0), {}, "Fig. 9: bow-to-stern plane ratio alpha"),
    "lowspeed": ("z_GB", (0.03, 0.06, 0.12), {"U0": 0.9}, "Figs 10-12: low nominal speed, rising z_GB"),
    "planes": ("plane_scale", (0.1, 1.0), {}, "Fig. 14: plane effectiveness 0.1x to 1x"),
}


@dataclass(frozen=True)
class Study:
    name: str
    title: str
    family: MapFamily
    rows: tuple

    def to_dict(self) -> dict:
        return {"study": self.name, "title": self.title, "parameter": self.family.parameter,
                "values": list(self.family.values), "members": list(self.rows),
                "maps": [m.to_dict() for m in self.family.maps]}

    def text(self) -> str:
        lines = [f"{self.title}"]
        for r in self.rows:
            lo, hi = r["stable_interval"] or (None, None)
            f = lambda v: "-" if v is None else f"{v:.4f}"  # noqa: E731
            kt = "-" if r["reversal_speed_kt"] is None else f"{r['reversal_speed_kt']:.2f} kt"
            where = ("no stable interval" if r["stable_interval"] is None else f"stable U/U0 [{f(lo)}, {f(hi)}]")
            lines.append(f"  {self.family.parameter} = {r['value']:g}: reversal {kt}, {where} at T_C' = {r['T_C']:g}, "
                         f"region I {100 * r['region_I_fraction']:.1f} %,"
                         f" Hopf points super/sub {r['hopf_supercritical']}/{r['hopf_subcritical']}")
        return "\n".join(lines)

    def plot(self, ax=None):
        from workbench.presentation import plots

        if self.name == "planes":
            return plots.ResultPlot.of(plots.plot_criticality_panels(self.family))
        return self.family.plot(ax=ax, title=self.title)


@dataclass(frozen=True)
class TrimStudy:
    """Section 5.3 / Fig. 15: crossings of trimmed designs (x_GB != 0) over T_C'."""

    name: str
    title: str
    trim_map: object

    def to_dict(self) -> dict:
        return {"study": self.name, "title": self.title, "parameter": "x_GB",
                **self.trim_map.to_dict()}

    def text(self) -> str:
        return self.title + "\n" + self.trim_map.text()

    def plot(self, ax=None):
        return self.trim_map.plot(ax=ax)


TRIM_VALUES = (0.0, 0.005, 0.01, 0.02)


@checked(design=is_design, name=text, levels=optional(integer(2, 20000)))
def run_study(design: Design, name: str, *, levels: int | None = None):
    """Run one of the paper's Section 5 parameter studies on (a copy of) the design.

    Parameters
    ----------
    design : Design
        The design the study starts from.
    name : str
        One of :data:`STUDIES` (speed, metacentric, bowplanes, lowspeed, planes) or
        ``"trim"``.
    levels : int, optional
        T_C' levels of each map (default: the design's).

    Returns
    -------
    Study or TrimStudy
        The members' maps and the rows of the study's table (reversal speed, stable
        interval, region I fraction, criticality), or the trim study's crossing points.

    Raises
    ------
    InputError
        For an unknown study name.
    """
    if name == "trim":
        from workbench.linear.trim import trim_map

        tm = trim_map(design, TRIM_VALUES, levels=min(levels or design.levels, 24))
        return TrimStudy(name="trim", title="Fig. 15: trim, x_GB != 0 (Section 5.3)", trim_map=tm)
    if name not in STUDIES:
        raise InputError(f"unknown study; allowed: {', '.join(STUDIES)}, trim", source="study", value=name)
    parameter, values, base, title = STUDIES[name]
    d0 = design.with_(**base) if base else design
    maps, rows = [], []
    for v in values:
        d = d0.with_(**{parameter: v})
        m = bifurcation_map(d, levels=levels, regions=REGION_GRID_STUDY)
        maps.append(m)
        cs = find_crossings(d)
        pf = [c for c in cs.crossings if c.kind == "pitchfork"]
        l1 = np.concatenate([b.l1 for b in m.boundaries if b.kind == "hopf" and b.l1 is not None] or [np.zeros(0)])
        rows.append({"value": v, "T_C": d.T_C, "U0": d.U0,
                     "reversal_speed_kt": pf[0].U / KNOT if pf else None,
                     "stable_interval": None if cs.stable_interval() is None else list(cs.stable_interval()),
                     "region_I_fraction": m.region_I_fraction(),
                     "hopf_supercritical": int(np.sum(l1 < 0)), "hopf_subcritical": int(np.sum(l1 > 0))})
    fam = MapFamily(parameter=parameter, values=tuple(values), maps=tuple(maps))
    return Study(name=name, title=title, family=fam, rows=tuple(rows))
