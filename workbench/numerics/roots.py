"""All real roots of stacked polynomials in an interval where they change sign.

Why nothing is missed: the companion-matrix eigenvalues give *every* root of each
polynomial.  Their real parts (also of nearly real complex roots, which a perturbed
double root turns into) split [lo, hi] into pieces that each hold at most one
candidate; the polynomial keeps its sign between candidates, so evaluating it at the
midpoints between neighbouring candidates finds every sign change.  Each sign change
is then located by bisection to machine precision (the bracket always holds a root,
so no iteration can step over it).  Roots of even multiplicity (tangencies, where an
eigenvalue touches the axis without crossing) have no sign change and are not roots
of interest.  A double root is only determined to about sqrt(eps) ~ 1e-8 relative,
so rounding can split it into two sign changes about 1e-7 apart: pairs of roots
closer than ``merge`` (2e-7 of hi - lo) are therefore dropped as one tangency.  Pairs
further apart (the close crossings near U0 are about 1e-3 apart) are separated and
each located to about 1e-11.
"""

from __future__ import annotations

import numpy as np

from workbench.numerics.polynomials import peval

__all__ = ["sign_change_roots", "root_candidates", "bisect_change", "refine_sign_change"]


def bisect_change(same_as_a, a, b, *, steps: int = 60, rtol: float = 4e-16, ways: int = 2, at_a=None):
    """Shrink brackets [a, b] around the point where a test changes its answer.

    The one bisection of the package: every bracket is cut at once (numpy arrays, or
    scalars), keeping the part where the answer first changes, until ``steps`` cuts or
    every bracket is at ``rtol`` relative (rounding level by default; 0 for exactly
    ``steps`` cuts).  The bracket always holds the change, so none is stepped over.

    Parameters
    ----------
    same_as_a : callable
        m -> bool (array, m's shape): True where m is on the side of a (the test gives
        there what it gives at a).  With ``at_a``: m -> the test's value at m instead,
        compared here with ``at_a``.
    a, b : float or array
        Ends of the brackets (any order; same shape).
    steps : int
        Most cuts.
    rtol : float
        Stop when every b - a <= rtol max(1, |a|).
    ways : int
        Parts each cut makes: 2 is bisection; with a test that costs little more for
        more points (one vectorised call), 16 parts gain 4 bits a call instead of 1.
    at_a : array, optional
        The test's value at each a (the shape of a).

    Returns
    -------
    a, b : arrays
        The final brackets, a still on a's side; the change is at about (a + b) / 2.
    """
    a = np.array(a, dtype=float)
    b = np.array(b, dtype=float)
    if at_a is not None:  # a value test: compare each point with its bracket's value at a
        test, ref = same_as_a, np.broadcast_to(np.asarray(at_a), a.shape).reshape(-1)

        def same_as_a(m):  # m holds each bracket's points in turn (one, or ways - 1)
            return np.asarray(test(m)).reshape(m.shape) == np.repeat(ref, m.size // max(ref.size, 1)).reshape(m.shape)
    if ways == 2:
        for _ in range(steps):
            m = 0.5 * (a + b)
            left = np.asarray(same_as_a(m), dtype=bool)
            a, b = np.where(left, m, a), np.where(left, b, m)
            if np.all(np.abs(b - a) <= rtol * np.maximum(1.0, np.abs(a))):
                break
        return a, b
    frac = np.arange(1, ways) / ways
    shape = a.shape
    a, b = a.reshape(-1), b.reshape(-1)
    for _ in range(steps):
        pts = a[:, None] + (b - a)[:, None] * frac[None, :]  # (n, ways - 1)
        same = np.asarray(same_as_a(pts.ravel()), dtype=bool).reshape(pts.shape)
        # the first point not on a's side ends the new bracket (ways - 1: none, b itself)
        first = np.where(~same.all(axis=1), np.argmax(~same, axis=1), ways - 1)
        grid = np.concatenate([a[:, None], pts, b[:, None]], axis=1)
        idx = np.arange(len(a))
        a, b = grid[idx, first], grid[idx, first + 1]
        if np.all(np.abs(b - a) <= rtol * np.maximum(1.0, np.abs(a))):
            break
    return a.reshape(shape), b.reshape(shape)


def refine_sign_change(f, a, b, fa, fb, *, steps: int = 80, rtol: float = 4e-16, scalar=None):
    """Shrink brackets [a, b] of sign changes of f to the rounding level.

    With few brackets (at most 16: one design's crossings) and a plain-float version of
    f, each bracket is solved on Python floats by the Illinois method (regula falsi
    with the end kept twice running halved; a bisection wherever two steps have not
    halved the bracket), about 10 evaluations of a microsecond each.  Many brackets (a
    map's) are bisected together on numpy arrays: there the cost of an iteration is its
    numpy overhead, and bisection's is the smallest.  Either way the bracket is kept,
    so no root is stepped over.

    Parameters
    ----------
    f : callable
        m -> f(m), array of m's shape.
    a, b : arrays
        Brackets with sign(f(a)) != sign(f(b)).
    fa, fb : arrays
        f at a and at b.
    steps : int
        Most bisection steps.
    rtol : float
        Stop when every b - a <= rtol max(1, |a|).
    scalar : callable, optional
        (i, x) -> f of bracket i at the float x, in plain Python (see above).

    Returns
    -------
    a, b : arrays
        The final brackets; the sign change is at about (a + b) / 2.
    """
    a, b = np.array(a, dtype=float), np.array(b, dtype=float)
    fa, fb = np.array(fa, dtype=float), np.array(fb, dtype=float)
    if scalar is not None and a.size <= 16:
        return _illinois_each(scalar, a, b, fa, fb, rtol)
    sa = np.sign(fa)
    return bisect_change(lambda m: np.sign(f(m)) == sa, a, b, steps=steps, rtol=rtol)


def _illinois_scalar(g, a: float, b: float, fa: float, fb: float, rtol: float) -> float:
    """One sign change of g in [a, b] by the Illinois method on plain floats, with a
    bisection wherever two steps have not halved the bracket (so it is never much slower
    than bisection, and usually needs 6-10 evaluations)."""
    side, w1, w2 = 0, float("inf"), float("inf")  # the widths one and two steps ago
    for _ in range(200):
        w = abs(b - a)
        if w <= rtol * max(1.0, abs(a)):
            break
        m = (a * fb - b * fa) / (fb - fa) if fb != fa else 0.5 * (a + b)
        bisect = not (min(a, b) < m < max(a, b)) or w > 0.5 * w2
        if bisect:
            m = 0.5 * (a + b)
        fm = g(m)
        if fm == 0.0:
            return m
        if (fm > 0) == (fa > 0):
            if side == 1 and not bisect:
                fb *= 0.5
            a, fa, side = m, fm, 1
        else:
            if side == -1 and not bisect:
                fa *= 0.5
            b, fb, side = m, fm, -1
        w1, w2 = w, w1
    return 0.5 * (a + b)


def _illinois_each(scalar, a, b, fa, fb, rtol):
    """:func:`_illinois_scalar` on each bracket (see :func:`refine_sign_change`); a
    bracket with a zero at an end closes on it, one without a sign change is left."""
    a, b = a.ravel().copy(), b.ravel().copy()
    fa, fb = fa.ravel(), fb.ravel()
    for i in range(a.size):
        if fa[i] == 0:
            b[i] = a[i]
            continue
        if fb[i] == 0:
            a[i] = b[i]
            continue
        if np.sign(fa[i]) == np.sign(fb[i]):
            continue
        x = _illinois_scalar(lambda t, i=i: scalar(i, t), float(a[i]), float(b[i]), float(fa[i]), float(fb[i]),
                             rtol)
        a[i] = b[i] = x
    return a, b


def row_lists(c: np.ndarray):
    """i -> c[i] as nested Python lists, converted once and only when asked for (the
    plain-float path needs a few rows of a large stack)."""
    cache: dict = {}

    def get(i: int):
        r = cache.get(i)
        if r is None:
            r = cache[i] = c[i].tolist()
        return r

    return get


def horner(coeffs, x: float) -> float:
    """Ascending coefficients evaluated at a float by Horner's rule, in plain Python."""
    v = 0.0
    for ck in reversed(coeffs):
        v = v * x + ck
    return v


def _shift(c: np.ndarray, centre: float, half: float) -> np.ndarray:
    """Coefficients in t of p(centre + half t) (ascending)."""
    n = c.shape[-1]
    out = np.zeros_like(c)
    basis = np.zeros(n)  # coefficients of (centre + half t)^k
    basis[0] = 1.0
    for k in range(n):
        out += c[..., k:k + 1] * basis
        basis = centre * basis + np.concatenate([[0.0], half * basis[:-1]])
    return out


#: Complex roots about u = 0 that make a ring of rounding (see :func:`_candidates`).
RING_ROOTS = 5


def _pieces(lo: float, hi: float) -> list[tuple[float, float]]:
    """[lo, hi] cut geometrically (each piece from a to at most 2a), so that u = 0 lies
    at least one half-width outside every piece: for rows with a cluster at u = 0."""
    if lo <= 0:
        return [(lo, hi)]
    out, a = [], lo
    while a < hi:
        b = min(hi, 2.0 * a)
        out.append((a, b))
        a = b
    return out


def _candidates(ct: np.ndarray, im_tol: float, t0: float | None = None):
    """Real parts of the roots of each row (in t) near [-1, 1]; NaN-padded, sorted.

    With ``t0`` (the image of u = 0) also, per row, the radius (in t) of the ring its
    roots make around t0, 0 where there is none (a ring: RING_ROOTS or more complex
    roots within 0.5 of it).  A root of
    high multiplicity at u = 0 (B(U) ~ U^2, more so with integral action) comes out of
    the companion matrix as a ring of radius ~ eps^(1/m), which can swallow the real
    roots beside it: such rows are solved again on geometric pieces."""
    n, m = ct.shape
    scale = np.max(np.abs(ct), axis=1, keepdims=True)
    scale[scale == 0] = 1.0
    c = ct / scale
    out = np.full((n, max(m - 1, 1)), np.nan)
    cluster = np.zeros(n)  # the ring's radius about t0 (t units; 0: no ring)
    nz = np.abs(c) > 1e-14
    deg = np.where(nz.any(axis=1), m - 1 - np.argmax(nz[:, ::-1], axis=1), 0)
    for d in np.unique(deg):
        if d < 1:
            continue
        rows = np.nonzero(deg == d)[0]
        cc = c[rows, :d + 1]
        comp = np.zeros((len(rows), d, d))
        comp[:, 1:, :-1] = np.eye(d - 1)
        comp[:, :, -1] = -cc[:, :d] / cc[:, d:d + 1]
        r = np.linalg.eigvals(comp)
        keep = (np.abs(r.imag) <= im_tol) & (np.abs(r.real) <= 1.0 + 1e-9)
        out[rows, :d] = np.where(keep, r.real, np.nan)
        if t0 is not None and d >= 2:
            near = (np.abs(r - t0) < 0.5) & (np.abs(r.imag) > im_tol)
            far = np.max(np.where(near, np.abs(r - t0), 0.0), axis=1)
            # a ring of rounding: five or more complex roots (genuine complex roots near
            # u = 0 come as a pair or two; a root of multiplicity m at u = 0 gives m)
            ring = near.sum(axis=1) >= RING_ROOTS
            cluster[rows] = np.where(ring, far, 0.0)
    if t0 is None:
        return np.sort(out, axis=1)
    return np.sort(out, axis=1), cluster


def root_candidates(coeffs: np.ndarray, lo: float, hi: float, *, im_tol: float = 1e-3,
                    _split: bool = True) -> np.ndarray:
    """Every place in [lo, hi] where a polynomial may change sign, for each row.

    Between two neighbouring candidates a polynomial keeps its sign, so testing one
    interior point decides the sign on the whole piece.

    Parameters
    ----------
    coeffs : numpy.ndarray, shape (n, m)
        n polynomials in u, coefficients ascending.
    lo, hi : float
        The interval (U/U0 for the closed-loop polynomials).
    im_tol : float
        A root whose imaginary part is at most this (relative to the interval) counts
        as real.

    Returns
    -------
    numpy.ndarray, shape (n, m - 1)
        The real parts of all (nearly) real roots in [lo, hi], sorted per row and padded
        with NaN.
    """
    coeffs = np.atleast_2d(np.asarray(coeffs, dtype=float))
    centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    ct = _shift(coeffs, centre, half)
    split = _split and lo > 0 and len(_pieces(lo, hi)) > 1
    cand, ring = _candidates(ct, im_tol, -centre / half)
    out = centre + half * cand
    bad = np.nonzero(ring > 0)[0] if split else []
    if len(bad):  # those rows again near u = 0 on geometric pieces; the rest as found
        u_s = _safe_end(lo, hi, half * float(np.max(ring[bad])))
        extra = []
        for i in bad:
            parts = [out[i][np.isfinite(out[i]) & (out[i] > u_s)], [u_s, lo + 1e-12 * (hi - lo)]]
            parts += [root_candidates(coeffs[[i]], a, b, im_tol=im_tol, _split=False)[0] for a, b in _pieces(lo, u_s)]
            e = np.concatenate(parts)
            extra.append(np.sort(e[np.isfinite(e)]))
        width = max(out.shape[1], max(len(e) for e in extra))
        full = np.full((out.shape[0], width), np.nan)
        full[:, :out.shape[1]] = out
        for k, i in enumerate(bad):
            full[i] = np.nan
            full[i, :len(extra[k])] = extra[k]
        out = full
    return out


def _safe_end(lo: float, hi: float, radius_u: float) -> float:
    """Where a ring of roots of radius ``radius_u`` about u = 0 no longer disturbs the
    roots of the whole window: four radii out (at least 2 lo, at most hi)."""
    return float(min(hi, max(2.0 * lo, 4.0 * radius_u)))


def sign_change_roots(coeffs: np.ndarray, lo: float, hi: float, *, merge: float = 2e-7,
                      im_tol: float = 1e-3, _split: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Every root of each polynomial in (lo, hi) at which it changes sign.

    Parameters
    ----------
    coeffs : ndarray, shape (n, m)
        n polynomials in u, coefficients ascending.
    lo, hi : float
        The interval of u.
    merge : float
        Two sign changes closer than ``merge * (hi - lo)`` are taken as rounding noise at
        a double root and dropped (the resolution limit of double precision for a
        double root is about sqrt(eps) relative).
    im_tol : float
        Complex candidates with ``|Im t| <= im_tol`` (t scaled to [-1, 1]) also split the
        interval; extra split points never create false roots.

    Returns
    -------
    rows : ndarray of int
        Index of the polynomial each root belongs to (ascending; roots ascending in u
        within a row).
    roots : ndarray of float
        The roots u.
    """
    coeffs = np.atleast_2d(np.asarray(coeffs, dtype=float))
    centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    ct = _shift(coeffs, centre, half)
    split = _split and lo > 0 and len(_pieces(lo, hi)) > 1
    cand, ring = _candidates(ct, im_tol, -centre / half)  # a complex pair gives its real part twice
    bad = np.nonzero(ring > 0)[0] if split else []
    if len(bad):
        # rows with a ring of roots about u = 0: near it solved piece by piece (u = 0 well
        # outside each piece), beyond it as found on the whole window
        u_s = _safe_end(lo, hi, half * float(np.max(ring[bad])))
        r0, u0 = sign_change_roots(coeffs, lo, hi, merge=merge, im_tol=im_tol, _split=False)
        keep0 = ~np.isin(r0, bad) | (u0 > u_s)
        rr, uu = [r0[keep0]], [u0[keep0]]
        pieces = _pieces(lo, u_s)
        for a, b in pieces:
            r1, u1 = sign_change_roots(coeffs[bad], a, b, merge=merge, im_tol=im_tol, _split=False)
            rr.append(bad[r1])
            uu.append(u1)
        for i in bad:  # a sign change exactly at a piece's edge: look across it
            for a in [p[0] for p in pieces[1:]] + ([u_s] if u_s < hi else []):
                va, vb = peval(coeffs[i], a * (1 - 1e-13)), peval(coeffs[i], a * (1 + 1e-13))
                if va * vb < 0 or va == 0.0:
                    rr.append(np.array([i]))
                    uu.append(np.array([a]))
        r_all, u_all = np.concatenate(rr), np.concatenate(uu)
        order = np.lexsort((u_all, r_all))
        r_all, u_all = r_all[order], u_all[order]
        keep = np.ones(len(u_all), dtype=bool)
        keep[1:] = ~((np.diff(r_all) == 0) & (np.diff(u_all) <= 1e-12 * (hi - lo)))
        return r_all[keep], u_all[keep]
    n, k = cand.shape
    count = np.sum(~np.isnan(cand), axis=1)
    # sample points: -1, midpoints between successive candidates, +1.  The midpoint of
    # a pair's two equal real parts is the pair's centre, so a close pair of real roots
    # that the eigenvalue solver returned as complex is still bracketed.
    pts = np.full((n, k + 1), np.nan)
    pts[:, 0] = -1.0
    pts[:, 1:k] = 0.5 * (cand[:, :-1] + cand[:, 1:])
    pts[np.arange(n), count] = 1.0
    pts = centre + half * pts  # back to u: evaluate the original coefficients
    pts[:, 0], pts[np.arange(n), count] = lo, hi
    vals = peval(coeffs[:, None, :], pts)
    sgn = np.sign(vals)
    change = (sgn[:, :-1] * sgn[:, 1:] < 0)
    r_idx, j_idx = np.nonzero(change)
    if len(r_idx) == 0:
        return np.zeros(0, dtype=int), np.zeros(0)
    c = coeffs[r_idx]
    # bracketed refinement in u until the bracket is at the rounding level
    rows = row_lists(c)
    a, b = refine_sign_change(lambda m: peval(c, m), pts[r_idx, j_idx], pts[r_idx, j_idx + 1],
                              vals[r_idx, j_idx], vals[r_idx, j_idx + 1], scalar=lambda i, x: horner(rows(i), x))
    u = 0.5 * (a + b)
    # two sign changes closer than the resolution are rounding noise at a double root
    # (an eigenvalue touching the axis): drop both.
    gap = np.diff(u) < merge * (hi - lo)
    same = np.diff(r_idx) == 0
    pair = np.zeros(len(u) + 1, dtype=bool)
    pair[1:-1] = gap & same
    drop = pair[:-1] | pair[1:]
    return r_idx[~drop], u[~drop]
