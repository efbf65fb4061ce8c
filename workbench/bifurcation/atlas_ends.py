"""How the atlas's fold and torus curves say where they end (issue 24): the codim-2 point
of the map, or of a secondary equilibrium's Hopf curve, that a shrinking cycle reaches,
and with drag what a small-amplitude end beside a Hopf curve is."""

from __future__ import annotations

import numpy as np

from workbench.bifurcation.atlas_scan import _theta_deg

#: What each kind of codimension-2 point of the equilibrium is called in a curve's end.
_POINT_NAMES = {"GH": "generalized Hopf", "HH": "double-Hopf", "ZH": "zero-Hopf"}


def _name_gh_end(run, points, secondary=()) -> None:
    """An end where the cycle shrinks onto the equilibrium names the codim-2 point it
    reached: the map's (a fold curve's GH point; a torus curve's HH or ZH point) or, for
    a fold curve, a GH point of a secondary equilibrium's Hopf curve (``secondary``:
    :mod:`.secondary`; on ``suboff-slow`` LPC1 ends on Hs1's, beside the pitchfork line),
    or says that there is none within 0.01 of the end."""
    if not (run.points and (run.end.startswith("GH") or run.end.startswith("equilibrium"))):
        return
    kinds = ("GH",) if run.end.startswith("GH") else ("HH", "ZH")
    last = run.points[-1]
    near = sorted((float(np.hypot(p.u_ratio - last.orbit.p, (p.T_C - last.p2) / 10)), i)
                  for i, p in enumerate(points) if p.kind in kinds)
    off = sorted((float(np.hypot(sp["u_ratio"] - last.orbit.p, (sp["T_C"] - last.p2) / 10)), c.label, sp)
                 for c in secondary for sp in c.special if sp["kind"] in kinds)
    if near and near[0][0] < 0.01 and not (off and off[0][0] < near[0][0]):
        p = points[near[0][1]]
        run.end = (f"{p.kind}: the cycle shrinks to the equilibrium at the {_POINT_NAMES[p.kind]} point "
                   f"U/U0 {p.u_ratio:.6f}, T_C' {p.T_C:.6f}")
    elif off and off[0][0] < 0.01:
        _, label, sp = off[0]
        run.end = (f"{sp['kind']}: the cycle shrinks to the secondary equilibrium (depth offset {sp['z']:.3g} m, "
                   f"pitch {sp['theta_deg']:.3g} deg) at the {_POINT_NAMES[sp['kind']]} point of its Hopf curve "
                   f"{label}, U/U0 {sp['u_ratio']:.6f}, T_C' {sp['T_C']:.6f}")
    else:  # the kind is the continuation's guess: say that there is no such point there
        run.end += (f"; the map, whose points are those of level flight's equilibrium, has no "
                    f"{' or '.join(kinds)} point within 0.01 of the end (U/U0 {last.orbit.p:.6f}, "
                    f"T_C' {last.p2:.6f})" + (", nor has a secondary equilibrium's Hopf curve" if secondary else ""))


def _drag_small_end(run, design) -> None:
    """With drag, a fold curve's small-amplitude end beside a Hopf curve (``GH: ...``
    from the continuation) has not found a generalized Hopf point, which belongs to the
    smooth model.  The amplitude equation R' = mu R + d2 R^2 + omega0 l1 R^3 keeps a fold
    of small cycles wherever d2 l1 < 0, at R = -d2 / (2 omega0 l1): where that holds at
    the Hopf point beside the end, the end says so, with the fold's amplitude there and
    the predicted one (on the bow-plane design they agree to 2 %); where it does not, the
    end says the normal form predicts no such fold there and leaves it unresolved."""
    from workbench.bifurcation.normal_form import hopf_normal_form
    from workbench.linear.crossings import find_crossings
    from workbench.model.loop import family_member
    from workbench.numerics.fold_continuation import FoldSettings

    if not (run.points and run.end.startswith("GH")):
        return
    last = run.points[-1]
    T, u = float(last.p2), float(last.orbit.p)
    d = family_member(design, T)  # the map's row (replace(design, T_C=T) kept explicit gains, an LQR's weight)
    hopf = [c for c in find_crossings(d).crossings if c.kind == "hopf"]
    head = (f"small_amplitude: followed no further (its cycle below the scaled amplitude "
            f"{FoldSettings().min_amplitude:g}, {_theta_deg(last.orbit):.2f} deg of pitch)")
    nf = hopf_normal_form(d, min(hopf, key=lambda c: abs(c.u_ratio - u))) if hopf else None
    if nf is None or not (nf.resolved and nf.l1 and nf.d2):
        run.end = f"{head}; with drag this is no generalized Hopf point"
        return
    where = f"beside the Hopf point U/U0 {nf.crossing.u_ratio:.6f} at T_C' {T:.6f}"
    coef = f"d2 = {nf.d2:.3g}, l1 = {nf.l1:.3g}"
    if nf.d2 * nf.l1 < 0:
        predicted = float(np.ravel(nf.amplitudes(np.array([-nf.d2 / (2 * nf.omega0 * nf.l1)]))["theta_deg"])[0])
        run.end = (f"{head} {where}, where drag keeps a fold of small cycles ({coef}: {predicted:.2f} deg "
                   "predicted): no generalized Hopf point")
    else:
        run.end = (f"{head} {where}, where the normal form puts no fold of small cycles ({coef}): not resolved, "
                   "and no generalized Hopf point")
