"""Which Floquet multiplier of a fold-of-cycles curve crossed what, between two folds:
the test functions of the codimension-2 points of cycles that
:mod:`workbench.numerics.fold_continuation` records along a fold curve (issue 24).

On a fold curve two multipliers sit at 1 (the trivial one and the fold's own), and for
slow controllers the depth mode's joins them: multipliers within :data:`CLUSTER_AT_ONE`
of 1 are ill-conditioned (errors about eps^(1/3)) and are left out of the fold-flip
(LPPD, a multiplier through -1) and fold-Neimark-Sacker (LPNS, a complex pair through the
unit circle) tests.  The 1:1 resonance (R1) is where the real multiplier third nearest 1
passes through 1, clear of the cluster's rounding (:data:`R1_NOISE`) on both sides.
Model-free: multipliers in, a kind or a signed distance out.
"""

from __future__ import annotations

import numpy as np

#: Multipliers this close to 1 form the cluster of the trivial one, the fold's second one
#: and (slow controllers) the depth mode's: ill-conditioned (errors ~ eps^(1/3)), they
#: can come out as a complex pair at angle 1e-4, which is no torus.
CLUSTER_AT_ONE = 1e-2
#: A Neimark-Sacker pair turns at least this far from the real axis (rad).
MIN_NS_ANGLE = 0.05
#: A crossing of the unit circle is told (PD or NS) where, after the step, the multiplier
#: nearest the circle is within this of it (in modulus): farther, the step has gone too
#: far past the crossing to say which multiplier crossed.
RESOLVED = 0.3


def _off_cluster(mu) -> np.ndarray:
    """The multipliers away from the cluster at 1 (CLUSTER_AT_ONE)."""
    mu = np.asarray(mu)
    return mu[np.abs(mu - 1.0) >= CLUSTER_AT_ONE]


def _circle_crossing(before: np.ndarray, after: np.ndarray) -> str | None:
    """"PD" or "NS" if a multiplier away from the cluster at 1 crossed the unit circle
    between two cycles: only the number outside the circle is compared (huge multipliers
    of strongly unstable modes flicker between real and complex in floating point, which
    is no bifurcation), and the one that crossed is the one nearest the circle on the side
    it crossed to (:func:`_crossed`), within :data:`RESOLVED` of it: real and
    negative a period doubling, a pair at least MIN_NS_ANGLE off the real axis a
    Neimark-Sacker point.  Cycle branches and fold curves both use it: at a fold the
    trivial multiplier and the fold's own come out as a pair 1 +- 4e-6 i, whose member
    not taken for the trivial one flickers across the circle (on ``suboff-slow``'s branch
    from U/U0 0.982 it made an "NS" point between the two folds before the cluster was
    left out of the branches' test too)."""
    m = _crossed(before, after)
    if m is None or abs(abs(m) - 1.0) > RESOLVED:
        return None
    if abs(m.imag) > 1e-6 * abs(m):
        return "NS" if MIN_NS_ANGLE < abs(np.angle(m)) < np.pi - MIN_NS_ANGLE else None
    return "PD" if m.real < 0 else None


def unresolved_crossing(before: np.ndarray, after: np.ndarray) -> bool:
    """Whether a multiplier away from the cluster at 1 crossed the unit circle between
    two cycles but the step went too far past it to tell how: the number outside the
    circle changed while the multiplier that crossed (:func:`_crossed`) is more than
    :data:`RESOLVED` from it (:func:`_circle_crossing` then says nothing).  A branch
    shortens such a step.  On ``designs/codim2-hh-suboff.toml`` at T_C' 2.5498 a step of
    0.3 took the slow cycle's fast pair from modulus 1.371 to 0.698: the torus point
    between them was not reported."""
    m = _crossed(before, after)
    return m is not None and abs(abs(m) - 1.0) > RESOLVED


def _crossed(before: np.ndarray, after: np.ndarray):
    """The multiplier that crossed the unit circle between two cycles (away from the
    cluster at 1), or None where the number outside it is the same: of those on the side
    the crossing went to, the one nearest the circle.  (Nearest of all would be wrong:
    on ``designs/codim2-hh-suboff.toml`` at T_C' 2.5498 the slow cycle's real multiplier
    1.283, which stayed outside, is nearer the circle than the pair 0.698 that crossed
    into it.)"""
    a, b = _off_cluster(before), _off_cluster(after)
    out_a, out_b = int(np.sum(np.abs(a) > 1.0)), int(np.sum(np.abs(b) > 1.0))
    side = b[np.abs(b) > 1.0] if out_b > out_a else b[np.abs(b) <= 1.0]
    if out_a == out_b or len(side) == 0:
        return None
    return side[np.argmin(np.abs(np.abs(side) - 1.0))]


def _fold_kind(before: np.ndarray, after: np.ndarray) -> str | None:
    """LPPD or LPNS if a multiplier away from the cluster at 1 crossed the unit circle
    between two folds (:func:`_circle_crossing`)."""
    return {"PD": "LPPD", "NS": "LPNS"}.get(_circle_crossing(before, after))


#: A third multiplier this close to 1 (|m - 1|) on both sides of a step is not taken for
#: a crossing of 1: there the three at 1 are computed to about eps^(1/3) only.
R1_NOISE = 1e-4


def _third_at_one(mu) -> float | None:
    """m - 1 of the multiplier third nearest 1 on a fold curve (the trivial one and the
    fold's own are the two nearest), where it is real; None where it is complex or there
    is none (a planar system).  It passes through 0 at a 1:1 resonance (R1: 1 a triple
    multiplier, the end of a torus curve on the fold curve)."""
    mu = np.asarray(mu)
    if len(mu) < 3:
        return None
    m = mu[np.argsort(np.abs(mu - 1.0))[2]]
    if abs(m.imag) > 1e-6 * max(abs(m), 1e-300):
        return None
    return float(m.real - 1.0)


def _r1_crossed(before, after) -> bool:
    """Whether the third multiplier at 1 (:func:`_third_at_one`) crossed 1 between two
    folds, clear of the cluster's rounding (:data:`R1_NOISE`) on both sides."""
    fa, fb = _third_at_one(before), _third_at_one(after)
    return (fa is not None and fb is not None and np.sign(fa) != np.sign(fb)
            and min(abs(fa), abs(fb)) > R1_NOISE)


def _circle_distance(mu, kind: str) -> float | None:
    """|m| - 1 of the multiplier that makes a fold-flip (``kind`` "LPPD": the real
    negative one nearest the unit circle) or a fold-Neimark-Sacker point ("LPNS": the
    complex one at least MIN_NS_ANGLE off the real axis nearest the circle), the cluster
    at 1 left out; for a 1:1 resonance ("R1") m - 1 of the third multiplier at 1
    (:func:`_third_at_one`); None if there is none."""
    if kind == "R1":
        return _third_at_one(mu)
    mu = _off_cluster(mu)
    ang = np.abs(np.angle(mu))
    if kind == "LPNS":
        cand = mu[(ang > MIN_NS_ANGLE) & (ang < np.pi - MIN_NS_ANGLE) & (np.abs(mu.imag) > 1e-6 * np.abs(mu))]
    else:
        cand = mu[ang >= np.pi - MIN_NS_ANGLE]
    if len(cand) == 0:
        return None
    m = cand[np.argmin(np.abs(np.abs(cand) - 1.0))]
    return float(abs(m) - 1.0)
