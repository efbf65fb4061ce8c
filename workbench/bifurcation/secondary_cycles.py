"""The cycles of the pitchfork's secondary equilibria, searched for the folds, period
doublings and Neimark-Sacker points that start the atlas's curves (issue 24, item 1).

The atlas's scan (:mod:`.atlas_scan`) follows the cycle branch of every Hopf point of
level flight.  The secondary equilibria have Hopf points of their own (the curves Hs of
:mod:`.secondary`, found level by level by :mod:`.secondary_scan`), and their cycles
have folds of their own: a fold curve is born at every generalized Hopf point (GH) of an
Hs curve, as at those of level flight's Hopf curves.  So that no such curve is missed,
the atlas also follows

- (b) the cycle branch of every Hopf point that the secondary equilibria's scan found
  (:func:`level_starts`), and
- (a) beside every GH point of an Hs curve, the branch of the Hopf point of the same
  secondary equilibrium at T_C' = T_GH -+ 0.1, 0.3 and 1 (the nearest level either side
  that has a fold within 0.1 in U/U0 of the point; :func:`gh_start`): the GH point's
  l2 is not computed for secondary equilibria, so both sides are tried.

Each branch starts at its Hopf point's equilibrium (``continue_from_hopf(...,
equilibrium=x)``) and is followed as the atlas's scan follows level flight's, on its
coarse mesh; it may return to the equilibrium at another Hopf point of its own branch of
secondary equilibria or of level flight (a bridge).  A fold is confirmed on twice the
mesh before it starts a curve.  The curves themselves are continued on the same defining
system as every other fold curve (it does not depend on which equilibrium a cycle
circles); their starts say ``"equilibrium": "secondary"``.

Where the depth gain is small (large T_C') the secondary equilibria lie kilometres from
the ordered depth and the slow depth mode beside the pair has an eigenvalue of order
1e-8 1/s: its Floquet multiplier is within 1e-6 of the trivial one, the collocation
system is nearly singular, and Newton's method fails at the branch's first step.  Such a
branch's record says so (``no_convergence``) and starts nothing.
"""

from __future__ import annotations

import numpy as np

from workbench.bifurcation.atlas_scan import _hopf_points, _scan_task, _theta_deg
from workbench.bifurcation.secondary_scan import scan_level
from workbench.model.design import Design

__all__ = ["level_starts", "gh_start", "GH_OFFSETS", "GH_REACH"]

#: The T_C' offsets from a GH point of an Hs curve at which its fold is looked for, nearest first
GH_OFFSETS = (0.1, 0.3, 1.0)
#: A fold beside a GH point starts its curve if it lies within this of the point (U/U0)
GH_REACH = 0.1


def _branch_task(design: Design, T: float, branch, hopf: dict, primary, drag: bool, max_amplitude_deg: float):
    """(starts, record) of the cycle branch from one Hopf point of a secondary branch at
    T_C' = T (:func:`.atlas_scan._scan_task`, the equilibrium at the point's ``x``), its
    bridges the branch's other Hopf points and level flight's (``primary``, U/U0)."""
    others = tuple(primary) + tuple(h["u_ratio"] for h in branch.hopf if h is not hopf)
    item = ("scan", design, (T, (hopf["u_ratio"], hopf["omega"], np.asarray(hopf["x"], dtype=float)), others),
            drag, max_amplitude_deg, None)
    starts, (record,) = _scan_task(item)
    tag = {"equilibrium": "secondary", "side": int(branch.side), "z": float(hopf["z"])}
    return [(Tl, o, sc, {**start, **tag}) for Tl, o, sc, start in starts], {**record, **tag}


def level_starts(design: Design, T: float, branches, *, drag: bool = False, max_amplitude_deg: float = 60.0):
    """The cycle branches of every Hopf point of the secondary equilibria at one level.

    Parameters
    ----------
    design : Design
        The design (the smooth model: fixed gains at each T_C').
    T : float
        The level, T_C' (dimensionless).
    branches : sequence of SecondaryBranch
        The level's branches of secondary equilibria (:func:`.secondary_scan.scan_level`).
    drag : bool
        Keep the cross-flow drag (the secondary equilibria are the smooth model's).
    max_amplitude_deg : float
        Pitch amplitude (half peak-to-peak, deg) at which a branch ends.

    Returns
    -------
    (list, list)
        The starts [(T_C', orbit, scale, start)] of the branches' confirmed folds, PD and
        NS points (``start`` as the atlas scan's, with ``"equilibrium": "secondary"``,
        ``side`` and the equilibrium's depth offset ``z`` in m), and one record per
        branch (the atlas scan's keys and the same three).
    """
    hopf = [(b, h) for b in branches for h in b.hopf]
    if not hopf:
        return [], []
    primary = [c[0] for c in _hopf_points(design, T)]
    starts, records = [], []
    for b, h in hopf:
        st, rec = _branch_task(design, T, b, h, primary, drag, max_amplitude_deg)
        starts += st
        records.append(rec)
    return starts, records


def gh_start(design: Design, label: str, side: int, gh: dict, window, *, max_amplitude_deg: float = 60.0) -> list:
    """The starting fold of the curve born at one GH point of an Hs curve.

    Parameters
    ----------
    design : Design
        The design.
    label : str
        The Hs curve's label.
    side : int
        The sign of the depth offset of its secondary equilibrium.
    gh : dict
        The GH point (a :class:`.secondary.SecondaryHopfCurve`'s ``special`` entry):
        u_ratio, T_C, z (m).
    window : ((u_lo, u_hi), (T_lo, T_hi))
        The map's window.
    max_amplitude_deg : float
        Pitch amplitude (deg) at which a branch ends (at most 30 deg is searched here).

    Returns
    -------
    list
        [(T_C', orbit, scale, start)] with the fold of smallest pitch amplitude at the
        nearest offset (:data:`GH_OFFSETS`, either side) that has one within
        :data:`GH_REACH` of the point, or [] if none has; ``start`` is {"kind": "GH",
        "u_ratio", "T_C", "fold_u_ratio", "fold_T_C", "curve": "LPC", "equilibrium":
        "secondary", "hopf_curve": label, "side", "z"}.
    """
    (ulo, uhi), (tlo, thi) = window
    for h in GH_OFFSETS:
        found = []
        for T in (gh["T_C"] - h, gh["T_C"] + h):
            if not tlo <= T <= thi:
                continue
            branches = [b for b in scan_level(design, T, window) if b.side == side and b.hopf]
            near = [(b, hp) for b in branches for hp in b.hopf if abs(hp["u_ratio"] - gh["u_ratio"]) < GH_REACH]
            if not near:
                continue
            b, hp = min(near, key=lambda bh: abs(bh[1]["u_ratio"] - gh["u_ratio"]))
            primary = [c[0] for c in _hopf_points(design, T)]
            st, _ = _branch_task(design, T, b, hp, primary, False, min(max_amplitude_deg, 30.0))
            found += [s for s in st if s[3]["curve"] == "LPC" and abs(s[1].p - gh["u_ratio"]) < GH_REACH]
        if found:
            T, o, sc, start = min(found, key=lambda s: _theta_deg(s[1]))
            return [(T, o, sc, {"kind": "GH", "u_ratio": float(gh["u_ratio"]), "T_C": float(gh["T_C"]),
                                "fold_u_ratio": float(o.p), "fold_T_C": float(T), "curve": "LPC",
                                "equilibrium": "secondary", "hopf_curve": label, "side": int(side),
                                "z": float(gh["z"])})]
    return []
