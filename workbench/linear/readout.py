"""What the tuner says about a point of the map (issue 10: a readout like sisotool's).

At (U/U0, T_C') for a design's gain family: the closed-loop eigenvalues, the damping
ratio and natural frequency of each oscillatory pair, the region (from the direct
eigenvalue test), and the nearest boundary along U/U0 at that T_C' (an exact
crossing: its kind, criticality and distance in U/U0 and in m/s).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench._checks import T_C_PRIME, U_RATIO, checked, is_design
from workbench._format import eigenvalue_text
from workbench.linear.crossings import find_crossings
from workbench.linear.eigen import classify_unstable, closed_loop_eigenvalues
from workbench.linear.regions import region_label
from workbench.model.design import Design
from workbench.model.loop import family_member

__all__ = ["PointReadout", "point_readout"]

from workbench.constants import IMAG_ZERO, KNOT


@dataclass(frozen=True)
class PointReadout:
    u_ratio: float
    T_C: float
    U0: float
    eigenvalues: tuple
    region: str
    nearest_kind: str | None
    nearest_u_ratio: float | None
    nearest_criticality: str | None

    def pairs(self) -> list[tuple[complex, float, float]]:
        """(eigenvalue, damping ratio zeta, natural frequency omega_n rad/s) per pair."""
        out = []
        for e in self.eigenvalues:
            if e.imag > IMAG_ZERO:
                wn = abs(e)
                out.append((e, -e.real / wn, wn))
        return out

    def to_dict(self) -> dict:
        return {"u_ratio": self.u_ratio, "T_C": self.T_C, "U": self.u_ratio * self.U0,
                "eigenvalues": [{"re": e.real, "im": e.imag} for e in self.eigenvalues],
                "damping": [{"zeta": z, "omega_n": w} for _, z, w in self.pairs()],
                "region": self.region,
                "nearest_boundary": None if self.nearest_u_ratio is None else {
                    "kind": self.nearest_kind, "u_ratio": self.nearest_u_ratio,
                    "criticality": self.nearest_criticality}}

    def text(self) -> str:
        U = self.u_ratio * self.U0
        lines = [f"U/U0 = {self.u_ratio:.4f} ({U:.2f} m/s, {U / KNOT:.2f} kn), T_C' = {self.T_C:.3f}: "
                 f"region {self.region}",
                 "eigenvalues: " + ", ".join(eigenvalue_text(e) for e in self.eigenvalues if e.imag >= 0)]
        if self.pairs():
            lines.append("pairs: " + "; ".join(f"zeta {z:.3f}, omega_n {w:.3f} rad/s" for _, z, w in self.pairs()))
        if self.nearest_u_ratio is not None:
            du = self.nearest_u_ratio - self.u_ratio
            lines.append(f"nearest boundary: {self.nearest_criticality or ''} {self.nearest_kind} at U/U0 = "
                         f"{self.nearest_u_ratio:.4f} ({du:+.4f}, {du * self.U0:+.2f} m/s)".replace("  ", " "))
        return "\n".join(lines)


@checked(design=is_design, u_ratio=U_RATIO, T_C=T_C_PRIME)
def point_readout(design: Design, u_ratio: float, T_C: float) -> PointReadout:
    """The tuner's readout at one point of the map, for the design's gain family.

    Parameters
    ----------
    design : Design
        The design.
    u_ratio : float
        U/U0.
    T_C : float
        T_C' (dimensionless).

    Returns
    -------
    PointReadout
        The point's region, its eigenvalues (1/s; damping and natural frequency per pair)
        and the nearest crossing along U/U0 with its kind and criticality.
    """
    lp = family_member(design, T_C)  # the map's row (a schedule's member: a schedule)
    ev = closed_loop_eigenvalues(lp, u_ratio)
    ev = ev[np.lexsort((ev.imag, ev.real))]
    nr, npair = classify_unstable(ev)
    cs = find_crossings(lp)
    near = min(cs.crossings, key=lambda c: abs(c.u_ratio - u_ratio), default=None)
    return PointReadout(u_ratio=float(u_ratio), T_C=float(T_C), U0=design.U0,
                        eigenvalues=tuple(complex(e) for e in ev), region=region_label(int(nr), int(npair)),
                        nearest_kind=None if near is None else near.kind,
                        nearest_u_ratio=None if near is None else near.u_ratio,
                        nearest_criticality=None if near is None else near.criticality)
