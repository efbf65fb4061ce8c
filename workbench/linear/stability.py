"""Stability along U/U0 decided by a direct test, never assumed.

The closed loop is stable at u = U/U0 exactly when every Hurwitz condition of its
quartic p(s) = s^4 + c3 s^3 + c2 s^2 + c1 s + c0 holds:

    c0 > 0,  c1 > 0,  c2 > 0,  c3 > 0,  H = c1 c2 c3 - c1^2 - c0 c3^2 > 0

(H is the Hurwitz determinant Delta_3; Delta_2 = c2 c3 - c1 > 0 follows).  Each of the
five is a polynomial in u (:mod:`.charpoly`), so its sign can change only at its real
roots.  All of those (every real or nearly real root of every one of the five, from
:func:`.roots.root_candidates`, and every sign change located by bisection) cut the
range into pieces on which no condition changes sign; one interior point then decides
each piece.  A value is trusted only when it exceeds its rounding bound, GAMMA * eps *
(sum of |terms| forming it) (:func:`.charpoly.charpoly_magnitudes`); otherwise the
piece is "unresolved", never "stable".

This is what stable intervals rest on: the crossings say where the boundaries are and
what crosses there; this module says which side is stable.  It does not assume the
loop is stable at U0 (explicit gains need not be), and it does not trust a crossing
whose label is degenerate (omega -> 0, two roots merged at the resolution limit):
such a boundary makes the interval "not resolved".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.linear.charpoly import hurwitz_h, hurwitz_poly, hurwitz_values, lienard_chipart, pder, peval
from workbench.numerics.polynomials import delta3_quartic
from workbench.numerics.roots import bisect_change, root_candidates, sign_change_roots

__all__ = ["STABLE", "UNSTABLE", "UNRESOLVED", "StabilityPieces", "StableInterval",
           "hurwitz_status", "stability_pieces", "stable_interval"]

STABLE, UNSTABLE, UNRESOLVED = 1, -1, 0

#: Safety factor on eps * (sum of |terms|): a coefficient is a sum of up to 24 products
#: of five factors, assembled from five determinants; 64 covers that rounding.
GAMMA = 64.0
_EPS = float(np.finfo(float).eps)


def _values_and_bounds(c: np.ndarray, mag: np.ndarray, u: np.ndarray):
    """c_0..c_3 and H at u, each with its rounding bound; arrays (5, len(u)).  For a
    quintic (integral action): c_0..c_4 and the Lienard-Chipart determinants Delta_4,
    Delta_2, with first-order bounds from their monomial expansions."""
    u = np.asarray(u, dtype=float)
    n = c.shape[0] - 1
    if n != 4:
        v = peval(c[:n, None, :], u[None, :])  # all conditions' coefficients at once
        e = GAMMA * _EPS * peval(mag[:n, None, :], np.abs(u)[None, :])
        dv, de = zip(*(hurwitz_values(v, k, e) for k in lienard_chipart(n)), strict=True)
        return np.vstack([v, np.stack(dv)]), np.vstack([e, np.stack(de)])
    v = peval(c[:4, None, :], u[None, :])
    e = GAMMA * _EPS * peval(mag[:4, None, :], np.abs(u)[None, :])
    c0, c1, c2, c3 = v
    e0, e1, e2, e3 = e
    a0, a1, a2, a3 = np.abs(v)
    H = delta3_quartic(c0, c1, c2, c3)
    eH = ((a2 * a3 + 2 * a1) * e1 + a1 * a3 * e2 + (a1 * a2 + 2 * a0 * a3) * e3 + a3 * a3 * e0
          + 4 * _EPS * (a1 * a2 * a3 + a1 * a1 + a0 * a3 * a3))
    return np.vstack([v, H[None]]), np.vstack([e, eH[None]])


def hurwitz_status(c: np.ndarray, mag: np.ndarray, u) -> np.ndarray:
    """STABLE, UNSTABLE or UNRESOLVED at each u, from the Hurwitz conditions.

    Parameters
    ----------
    c : ndarray, shape (5, m)
        Closed-loop coefficients c[i, j] of s^i u^j (:func:`.charpoly.closed_loop_coefficients`).
    mag : ndarray, shape (5, m)
        Their term magnitudes (:func:`.charpoly.charpoly_magnitudes`).
    u : array_like
        Speed ratios U/U0.

    Returns
    -------
    numpy.ndarray of int
        1 (stable), -1 (unstable) or 0 (a condition's sign is within its rounding bound).
    """
    v, e = _values_and_bounds(c, mag, np.atleast_1d(u))
    stable = np.all(v > e, axis=0)
    unstable = np.any(v < -e, axis=0)
    return np.where(stable, STABLE, np.where(unstable, UNSTABLE, UNRESOLVED)).astype(np.int8)


@dataclass(frozen=True)
class StabilityPieces:
    """The range of U/U0 cut where a Hurwitz condition may change sign.

    Attributes
    ----------
    edges : ndarray (k + 1,)
        Piece boundaries, lo first and hi last (U/U0).
    status : ndarray (k,) of int8
        STABLE, UNSTABLE or UNRESOLVED on each piece (tested at its midpoint).
    """

    edges: np.ndarray
    status: np.ndarray

    def stable_ranges(self) -> list[tuple[float, float]]:
        """Maximal runs of stable pieces, as (lo, hi) in U/U0."""
        out: list[tuple[float, float]] = []
        for k, s in enumerate(self.status):
            if s != STABLE:
                continue
            if out and out[-1][1] == self.edges[k]:
                out[-1] = (out[-1][0], float(self.edges[k + 1]))
            else:
                out.append((float(self.edges[k]), float(self.edges[k + 1])))
        return out


#: Probe points inside each piece, as fractions of its width: uniform, and geometric
#: towards both ends (slivers beside a cut, at every scale down to the resolution).
_GEOM = 10.0 ** -np.arange(1, 13)
_PROBES = np.unique(np.concatenate([np.linspace(0, 1, 9)[1:-1], _GEOM, 1 - _GEOM]))


def _merge(cuts: np.ndarray, preferred: np.ndarray, tol: float) -> np.ndarray:
    """Cuts closer than ``tol`` as one; a preferred cut stands for its cluster."""
    order = np.argsort(cuts, kind="stable")
    cuts, preferred = cuts[order], preferred[order]
    out, start = [], 0
    for i in range(1, len(cuts) + 1):
        if i == len(cuts) or cuts[i] - cuts[i - 1] > tol:
            g, pf = cuts[start:i], preferred[start:i]
            out.append(float(g[pf][0] if pf.any() else np.mean(g)))
            start = i
    return np.array(out)


def _locate_status_changes(c, mag, a: np.ndarray, b: np.ndarray, sa: np.ndarray, sb: np.ndarray,
                           cuts: np.ndarray, tol: float) -> np.ndarray:
    """Where the status changes between a (status sa) and b (status sb).

    Most changes happen at a cut already found (a root of a condition), in or within
    tol of the bracket: where the direct test at x - tol and x + tol (clipped to the
    bracket) already gives sa and sb, the change is proven within that narrower bracket,
    so the bisection on the direct test that locates every change to rounding starts
    from it (about half the steps)."""
    if len(cuts):
        # the cut nearest each bracket (inside it, or within tol outside)
        j = np.searchsorted(cuts, a, side="left")
        x_in = cuts[np.minimum(j, len(cuts) - 1)]
        x_out = cuts[np.maximum(j - 1, 0)]
        d_in = np.where(j < len(cuts), np.maximum(x_in - b, 0.0), np.inf)
        d_out = np.where(j > 0, a - x_out, np.inf)
        x = np.where(d_in <= d_out, x_in, x_out)
        inside = np.minimum(d_in, d_out) <= tol
        if inside.any():
            L = np.clip(x - tol, a, b)
            R = np.clip(x + tol, a, b)
            sv = hurwitz_status(c, mag, np.concatenate([L[inside], R[inside]]))
            k = int(inside.sum())
            ok = (sv[:k] == sa[inside]) & (sv[k:] == sb[inside])
            idx = np.nonzero(inside)[0][ok]
            a, b = a.copy(), b.copy()
            a[idx], b[idx] = L[inside][ok], R[inside][ok]  # the change is proven in [L, R]
    return _bisect_status(c, mag, a, b, sa)


def _bisect_status(c, mag, a: np.ndarray, b: np.ndarray, sa: np.ndarray) -> np.ndarray:
    """Where the status changes between a (status sa) and b, by bisection on the direct test."""
    # 16 parts a call: the direct test on 15 points costs about what it costs on one
    a, b = bisect_change(lambda m: hurwitz_status(c, mag, m), a, b, ways=16, steps=16, at_a=sa)
    return 0.5 * (a + b)


def stability_pieces(c: np.ndarray, mag: np.ndarray, lo: float, hi: float, *,
                     resolution: float = 1e-9) -> StabilityPieces:
    """Cut [lo, hi] where any Hurwitz condition may change sign; test every piece.

    1. Cuts: every real or nearly real root of each condition (companion-matrix
       eigenvalues) and every sign change of its expanded coefficients (bisection).
       Cuts closer than ``resolution * (hi - lo)`` are one place.
    2. Each piece is probed at interior points (uniform, and geometric towards both
       ends down to 1e-12 of its width): a cluster of roots (all poles meet at U0 for
       a slow controller) can hide sign changes from the eigenvalues of a companion
       matrix.  Wherever the direct test (conditions evaluated from c_i(u), with their
       rounding bounds) changes between probes, the change is located by bisection
       and becomes a cut.
    3. Each piece is tested at its midpoint; a stable piece whose ends are not known
       to 1e-3 of its width is unresolved.

    Parameters
    ----------
    c : ndarray, shape (n + 1, m)
        Closed-loop coefficients c[i, j] of s^i u^j.
    mag : ndarray, shape (n + 1, m)
        Their term magnitudes (rounding bounds over eps).
    lo, hi : float
        The U/U0 range.
    resolution : float
        Cuts closer than this fraction of the range are one.

    Returns
    -------
    StabilityPieces
        The cuts and the status of every piece between them.
    """
    polys = _condition_polys(c)
    tol = resolution * (hi - lo)
    # all conditions at once: one companion-matrix solve and one bisection for the stack
    rows = np.zeros((len(polys), max(7, max(len(p) for p in polys))))
    for i, p in enumerate(polys):
        rows[i, :len(p)] = p
    r = root_candidates(rows, lo, hi).ravel()
    r = r[np.isfinite(r)]
    x = sign_change_roots(rows, lo, hi, merge=0.0)[1]
    cuts = np.concatenate([x, r])
    preferred = np.concatenate([np.ones(len(x), bool), np.zeros(len(r), bool)])
    keep = np.isfinite(cuts) & (cuts > lo) & (cuts < hi)
    cuts = _merge(cuts[keep], preferred[keep], tol)
    edges = np.concatenate([[lo], cuts, [hi]])
    # 2. probe every piece; locate any change of the direct test between probes
    w = np.diff(edges)
    probes = np.concatenate([edges[:-1, None] + w[:, None] * _PROBES[None, :], edges[1:, None]], axis=1).ravel()
    probes = np.concatenate([[lo], probes])
    st = hurwitz_status(c, mag, probes)
    change = np.nonzero(st[1:] != st[:-1])[0]
    if len(change):
        extra = _locate_status_changes(c, mag, probes[change], probes[change + 1], st[change], st[change + 1],
                                       cuts, tol)
        cuts = _merge(np.concatenate([cuts, extra]),
                      np.concatenate([np.zeros(len(cuts), bool), np.ones(len(extra), bool)]), tol)
        cuts = cuts[(cuts > lo) & (cuts < hi)]
        edges = np.concatenate([[lo], cuts, [hi]])
    mids = 0.5 * (edges[:-1] + edges[1:])
    status = hurwitz_status(c, mag, mids)
    # a cut with the same status on both sides is a candidate root no condition changes
    # sign at (for a loop of high degree, the expanded determinants' roots sit within
    # 1e-8 of the bisected change of the direct test): one piece, not a sliver
    same = np.nonzero(status[1:] == status[:-1])[0]
    if len(same):
        keep = np.ones(len(edges), bool)
        keep[same + 1] = False
        edges, status = edges[keep], np.delete(status, same + 1)
        cuts = edges[1:-1]
    # 3. a stable piece is resolved only if its ends are known to 1e-3 of its width: an
    # end at a root of condition k is uncertain by (rounding bound of k) / |dk/du|.
    delta = np.zeros(len(edges))
    if len(cuts):
        delta[1:-1] = _location_uncertainty(c, polys, mag, cuts)
    narrow = (edges[1:] - edges[:-1]) < 1e3 * (delta[:-1] + delta[1:])
    status = np.where((status == STABLE) & narrow, UNRESOLVED, status).astype(np.int8)
    return StabilityPieces(edges=edges, status=status)


def _condition_polys(c: np.ndarray) -> list:
    """The Hurwitz conditions as polynomials in u, in the order of _values_and_bounds."""
    n = c.shape[0] - 1
    if n == 4:
        return [c[i] for i in range(4)] + [hurwitz_h(c[None])[0]]
    return [c[i] for i in range(n)] + [hurwitz_poly(c[None], k)[0] for k in lienard_chipart(n)]


def _location_uncertainty(c: np.ndarray, polys: list, mag: np.ndarray, u: np.ndarray) -> np.ndarray:
    """How far (in U/U0) each cut u may be from the true root of the conditions that
    vanish there: max over them of (rounding bound) / |derivative|."""
    v, e = _values_and_bounds(c, mag, u)
    slope = np.stack([np.abs(peval(pder(p), u)) for p in polys])
    vanishing = np.abs(v) <= 1e3 * e + 1e-300
    with np.errstate(divide="ignore", invalid="ignore"):
        d = np.where(vanishing, e / slope, 0.0)
    d = np.where(np.isnan(d), np.inf, d)
    return d.max(axis=0)


@dataclass(frozen=True)
class StableInterval:
    """The verified stable interval of U/U0 around U0, or why there is none.

    Attributes
    ----------
    status : {"stable", "unstable_at_U0", "not_resolved", "U0_outside_range"}
    lo, hi : float or None
        Its ends (U/U0) when ``status == "stable"``; None at an end where the loop stays
        stable to the edge of the range (and both None for any other status).
    reason : str or None
        One line saying why there is no interval.
    """

    status: str
    lo: float | None = None
    hi: float | None = None
    reason: str | None = None

    @property
    def ok(self) -> bool:
        return self.status == "stable"


def stable_interval(pieces: StabilityPieces, crossings_u, *, at_U0: int,
                    rtol: float = 1e-9) -> StableInterval:
    """The stable run of pieces containing u = 1, bounded by labelled crossings.

    Parameters
    ----------
    pieces : StabilityPieces
        The range cut and tested (:func:`stability_pieces`).
    crossings_u : array_like
        U/U0 of the labelled crossings (pitchfork and Hopf).
    at_U0 : int
        The direct test at u = 1 (STABLE, UNSTABLE or UNRESOLVED).
    rtol : float
        How close (relative to the range) a piece edge must be to a labelled crossing.

    Returns
    -------
    StableInterval
        The interval's ends in U/U0 (None: open to the range's edge), or why there is none.
    """
    e, st = pieces.edges, pieces.status
    lo_r, hi_r = float(e[0]), float(e[-1])
    if not lo_r < 1.0 < hi_r:
        return StableInterval("U0_outside_range", reason=f"U0 (U/U0 = 1) is outside the range "
                                                        f"[{lo_r:g}, {hi_r:g}] of U/U0")
    if at_U0 == UNSTABLE:
        return StableInterval("unstable_at_U0", reason="the closed loop is unstable at U0 itself "
                                                      "(an eigenvalue with Re >= 0 there)")
    if at_U0 == UNRESOLVED:
        return StableInterval("not_resolved", reason="stability at U0 cannot be decided in double "
                                                    "precision (an eigenvalue within rounding of the axis)")
    k = int(np.searchsorted(e, 1.0, side="right")) - 1  # the piece [e[k], e[k+1]) holding 1
    touching = [j for j in ((k - 1, k) if e[k] == 1.0 else (k,)) if j >= 0 and st[j] == STABLE]
    if not touching:
        return StableInterval("not_resolved", reason="stable at U0, but only on a range of U/U0 "
                                                    "narrower than double precision resolves")
    k_lo, k_hi = touching[0], touching[-1]
    while k_lo > 0 and st[k_lo - 1] == STABLE:
        k_lo -= 1
    while k_hi < len(st) - 1 and st[k_hi + 1] == STABLE:
        k_hi += 1
    cu = np.asarray(crossings_u, dtype=float)
    tol = rtol * (hi_r - lo_r)
    a, b = float(e[k_lo]), float(e[k_hi + 1])
    sliver = StableInterval("not_resolved", reason=(
        f"stable at U0, but only for {a:.9f} < U/U0 < {b:.9f}, a range too narrow to "
        f"resolve the crossings that bound it (a controller this slow keeps no speed range)"))
    ends = []
    for k, outside in ((k_lo, k_lo - 1), (k_hi + 1, k_hi + 1)):
        if outside < 0 or outside >= len(st):
            ends.append(None)  # stable to the edge of the range
            continue
        edge = float(e[k])
        if st[outside] == UNRESOLVED:
            # a sliver no wider than 1e-7 of the range around a labelled crossing, with
            # the loop unstable beyond it: the boundary is that crossing, located to the
            # sliver's width (a loop of high degree, whose direct test cannot decide within
            # ~1e-8 of its crossing)
            beyond = outside - 1 if outside < k_lo else outside + 1
            pa, pb = float(e[outside]), float(e[outside + 1])
            inside = (cu >= pa - tol) & (cu <= pb + tol)
            if (pb - pa <= 1e-7 * (hi_r - lo_r) and 0 <= beyond < len(st) and st[beyond] == UNSTABLE
                    and inside.any()):
                ends.append(float(cu[inside][0]))
                continue
            return StableInterval("not_resolved", reason=f"stability beyond U/U0 = {edge:.6g} cannot "
                                                        f"be decided in double precision")
        if not np.any(np.abs(cu - edge) <= tol):
            if b - a < 1e-5 * (hi_r - lo_r):
                return sliver
            return StableInterval("not_resolved", reason=(
                f"the stability boundary at U/U0 = {edge:.8g} is a degenerate crossing (a pair "
                f"with omega -> 0 or two crossings closer than double precision resolves), so "
                f"the interval is not reported"))
        ends.append(float(cu[np.argmin(np.abs(cu - edge))]))
    return StableInterval("stable", lo=ends[0], hi=ends[1])
