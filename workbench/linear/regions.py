"""The regions of a map: which eigenvalues are unstable where (the paper's regions I-V).

A region is labelled by (number of unstable real eigenvalues, number of unstable
complex pairs): ``I`` stable; ``II`` real divergence only; ``III`` one pair; ``IV`` one
pair and a real divergence; ``V`` two pairs.  :func:`region_grid` classifies the cells
of a grid by the eigenvalues themselves; :func:`region_strips` gives each map level's
regions as strips with exact edges in U/U0 (the crossings, and between them the edges
found by bisection on the eigenvalue count), which is what the figures shade.

Only the crossings change stability, so region I's edges are exact.  The other edges
(two unstable reals meeting into a pair) are found between probes: uniform ones, ones
close to each strip's ends, and, where the unstable eigenvalues' order changes between
two probes of one region while two of them are near a double root, 16 sub-strips
(a bubble of another region narrower than the probes' spacing).  A bubble that leaves
no such trace (a pair that splits and joins again in the same place between two
probes) can still be missed: it changes which unstable region is drawn, never whether
a point is stable.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from workbench.linear.charpoly import loop_coefficients
from workbench.linear.crossings import crossings_batch, family_crossings
from workbench.linear.eigen import _frozen, classify_unstable
from workbench.model.design import Design
from workbench.model.dynamics import reduced_model
from workbench.model.family import family_gains_at
from workbench.model.plant import closed_loop_matrix
from workbench.numerics.roots import bisect_change

__all__ = ["region_label", "RegionGrid", "REGION_CODES", "region_codes", "RegionStrips", "region_strips",
           "region_grid"]


def region_label(n_real: int, n_pairs: int) -> str:
    """The region label of (unstable real eigenvalues, unstable complex pairs).

    Parameters
    ----------
    n_real : int
        Unstable real eigenvalues.
    n_pairs : int
        Unstable complex pairs.

    Returns
    -------
    str
        "I" (stable) to "V", as in the module docstring.
    """
    if n_pairs == 0:
        return "I" if n_real == 0 else "II"
    if n_pairs == 1:
        return "III" if n_real == 0 else "IV"
    return "V"



@dataclass(frozen=True)
class RegionGrid:
    """Region classification on a grid of (U/U0, T_C').

    Attributes
    ----------
    u_ratio : ndarray (nu,)
    T_C : ndarray (nt,)
    n_real, n_pairs : ndarray (nt, nu) of int
        Unstable real eigenvalues and unstable complex pairs in each cell.
    """

    u_ratio: np.ndarray
    T_C: np.ndarray
    n_real: np.ndarray
    n_pairs: np.ndarray

    @property
    def labels(self) -> np.ndarray:
        """Region labels (nt, nu) of str."""
        f = np.vectorize(region_label, otypes=[object])
        return f(self.n_real, self.n_pairs)

    def stable_fraction(self) -> float:
        """Fraction of the map window in region I."""
        return float(np.mean((self.n_real == 0) & (self.n_pairs == 0)))

    def to_dict(self) -> dict:
        return {"u_ratio": self.u_ratio.tolist(), "T_C": self.T_C.tolist(),
                "n_real": self.n_real.tolist(), "n_pairs": self.n_pairs.tolist()}


REGION_CODES = ("I", "II", "III", "IV", "V")


def region_codes(n_real, n_pairs) -> np.ndarray:
    """Index into REGION_CODES of (unstable reals, unstable pairs), vectorised.

    Parameters
    ----------
    n_real, n_pairs : array_like of int
        The counts, of one shape.

    Returns
    -------
    numpy.ndarray of int
        0 for region I up to 4 for V.
    """
    n_real, n_pairs = np.asarray(n_real), np.asarray(n_pairs)
    return np.where(n_pairs == 0, np.where(n_real == 0, 0, 1),
                    np.where(n_pairs == 1, np.where(n_real == 0, 2, 3), 4))


@dataclass(frozen=True)
class RegionStrips:
    """Regions as strips along U/U0, one row per T_C' level, with exact edges in U/U0.

    Along a row the region can only change where an eigenvalue crosses the imaginary
    axis (an exact crossing) or where two unstable real eigenvalues meet into a pair
    (found by bisection between samples of the direct eigenvalue test), so each strip
    runs exactly from crossing to crossing: the shading follows the exact curves, with
    the staircase only in T_C' (one level high).

    Attributes
    ----------
    T_C : ndarray (levels,)
    row : ndarray (n,) of int
        The level of each strip.
    u_lo, u_hi : ndarray (n,)
    code : ndarray (n,) of int
        Index into REGION_CODES.
    """

    T_C: np.ndarray
    row: np.ndarray
    u_lo: np.ndarray
    u_hi: np.ndarray
    code: np.ndarray
    #: The edges that are no crossing (two unstable real eigenvalues meeting into an
    #: unstable pair: the region changes, stability does not), as (U/U0, T_C') points.
    split_u: np.ndarray = field(default_factory=lambda: np.zeros(0))
    split_T: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def labels(self) -> np.ndarray:
        return np.array(REGION_CODES, dtype=object)[self.code]

    def sample(self, u_ratio, T_C=None) -> np.ndarray:
        """Region codes at the given U/U0, without a new eigenvalue test (for an image).

        Parameters
        ----------
        u_ratio : array_like (m,)
            U/U0 of the columns.
        T_C : array_like (k,), optional
            T_C' of the rows (default: the levels themselves).  Between two levels whose
            strips have the same regions in the same order, the edges are interpolated
            linearly in T_C', so that a shallow boundary is drawn as a slope, not as a
            staircase one level high; elsewhere (a region appears or ends between the
            levels) the nearer level is used.

        Returns
        -------
        ndarray (k, m) of int
            Indices into REGION_CODES.
        """
        u = np.asarray(u_ratio, dtype=float)
        L = len(self.T_C)
        rows = [np.nonzero(self.row == r)[0] for r in range(L)]

        def read(edges, codes):
            k = np.clip(np.searchsorted(edges, u, side="left"), 0, len(codes) - 1)
            return codes[k]

        if T_C is None:
            return np.stack([read(self.u_hi[s], self.code[s]) if len(s) else np.zeros(len(u), int)
                             for s in rows]) if L else np.zeros((0, len(u)), int)
        T = np.asarray(T_C, dtype=float)
        out = np.zeros((len(T), len(u)), dtype=int)
        j = np.clip(np.searchsorted(self.T_C, T, side="right") - 1, 0, max(L - 2, 0))
        for r in np.unique(j):  # one alignment per pair of levels, all its rows at once
            a, b = rows[r], rows[min(r + 1, L - 1)]
            span = self.T_C[min(r + 1, L - 1)] - self.T_C[r]
            sel = np.nonzero(j == r)[0]
            f = np.zeros(len(sel)) if span <= 0 else np.clip((T[sel] - self.T_C[r]) / span, 0.0, 1.0)
            pair = _aligned(self.u_hi[a], self.code[a], self.u_hi[b], self.code[b],
                            float(self.u_lo[a][0]) if len(a) else 0.0)
            if pair is not None:
                ea, eb, codes = pair
                edges = (1 - f)[:, None] * ea[None, :] + f[:, None] * eb[None, :]  # (rows, strips)
                k = np.minimum(np.sum(edges[:, :, None] < u[None, None, :], axis=1), len(codes) - 1)
                out[sel] = codes[k]
            else:
                for i, fi in zip(sel, f, strict=True):
                    s = a if fi < 0.5 else b
                    if len(s):
                        out[i] = read(self.u_hi[s], self.code[s])
        return out

    def area_fraction(self, code: int = 0) -> float:
        """Fraction of the window (by U/U0 length, rows equally weighted) in a region."""
        width = self.u_hi - self.u_lo
        tot = np.bincount(self.row, weights=width, minlength=len(self.T_C))
        part = np.bincount(self.row, weights=np.where(self.code == code, width, 0.0), minlength=len(self.T_C))
        return float(np.sum(part) / np.sum(tot))


def _aligned(ea, ca, eb, cb, ulo: float):
    """Two levels' strips (upper edges e, codes c) as one sequence of strips, or None.

    The same regions in the same order: as they are.  One level with one strip more
    (a region that ends between the levels): that strip given zero width in the other,
    where its neighbours meet there (or, if its two neighbours are one region there, at
    the middle of the strip).  Otherwise None (the caller uses the nearer level)."""
    ca, cb = list(ca), list(cb)
    if len(ca) == len(cb):
        return (ea, eb, np.asarray(ca)) if ca == cb and len(ca) else None
    flip = len(ca) < len(cb)
    if flip:
        ea, ca, eb, cb = eb, cb, ea, ca
    n = len(ca)
    lo_a = np.concatenate([[ulo], ea[:-1]])
    new = None
    if n == len(cb) + 1:
        for k in range(n):
            if ca[:k] + ca[k + 1:] == cb and (k in (0, n - 1) or ca[k - 1] != ca[k + 1]):
                p = eb[k - 1] if k > 0 else ulo
                new = np.concatenate([eb[:k], [p], eb[k:]])
                break
    elif n == len(cb) + 2:
        for k in range(1, n - 1):
            if ca[k - 1] == ca[k + 1] and ca[:k] + ca[k + 2:] == cb:
                p = 0.5 * (lo_a[k] + ea[k])
                new = np.concatenate([eb[:k - 1], [p, p], eb[k - 1:]])
                break
    if new is None:
        return None
    return (new, ea, np.asarray(ca)) if flip else (ea, new, np.asarray(ca))

    def area_fraction(self, code: int = 0) -> float:
        """Fraction of the window (by U/U0 length, rows equally weighted) in a region."""
        width = self.u_hi - self.u_lo
        tot = np.bincount(self.row, weights=width, minlength=len(self.T_C))
        part = np.bincount(self.row, weights=np.where(self.code == code, width, 0.0), minlength=len(self.T_C))
        return float(np.sum(part) / np.sum(tot))


#: Unstable eigenvalues this close (relative to the largest |lambda|) may meet between
#: two probes: a change of their pattern there is probed more finely.
NEAR_DOUBLE = 0.3

#: Probes of each strip's region close to its ends, as fractions of its width.
END_PROBES = np.array([1e-4, 1e-3, 1e-2])


def _pattern(ev: np.ndarray) -> np.ndarray:
    """Each probe's unstable eigenvalues in order of real part, as a number: bit k set
    when the k-th (one per complex pair) is real, plus 64 per unstable eigenvalue; -1
    where no two of them are near a double root (closer than NEAR_DOUBLE of the
    largest |lambda|).

    Between two probes of the same region a different pattern (the unstable real passed
    from the largest real part to the smallest, say) means the eigenvalues met on the
    way: a pair split into two reals and one of them joined another (a region change
    that is no crossing, in a bubble the probes stepped over).

    Parameters
    ----------
    ev : numpy.ndarray, shape (m, n)
        Eigenvalues (1/s).

    Returns
    -------
    numpy.ndarray of int, shape (m,)
    """
    one = (ev.real > 0) & (ev.imag >= 0)  # one eigenvalue of each unstable pair
    key = np.where(one, ev.real, np.inf)
    order = np.argsort(key, axis=1)
    real = np.take_along_axis(one & (ev.imag == 0), order, axis=1)
    code = (real * (2 ** np.arange(ev.shape[1]))).sum(axis=1) + 64 * one.sum(axis=1)
    # and how near a double root: the smallest 2|Im| of an unstable pair, or gap between
    # unstable reals, over the largest |lambda| (far from one, a real passes a pair's
    # real part without meeting it)
    unstable = ev.real > 0
    pair = np.where(unstable & (ev.imag > 0), 2.0 * ev.imag, np.inf).min(axis=1)
    re = np.sort(np.where(unstable & (ev.imag == 0), ev.real, np.inf), axis=1)
    with np.errstate(invalid="ignore"):  # inf - inf where fewer than two are unstable
        gap = np.diff(re, axis=1)
    gap = np.where(np.isfinite(gap), gap, np.inf).min(axis=1)
    near = np.minimum(pair, gap) / (np.abs(ev).max(axis=1) + 1e-300)
    return np.where(near < NEAR_DOUBLE, code, -1)


def _bubble_cuts(rows: np.ndarray, us: np.ndarray, cs: np.ndarray, pattern: np.ndarray) -> dict:
    """Extra cuts between neighbouring probes of the same region whose unstable
    eigenvalues' pattern differs (:func:`_pattern`): 16 sub-strips there, each then
    probed as a strip is.  {level: [U/U0, ...]}."""
    out: dict = {}
    odd = ((cs[:, 1:] == cs[:, :-1]) & (pattern[:, 1:] != pattern[:, :-1])
           & (pattern[:, 1:] >= 0) & (pattern[:, :-1] >= 0))
    for i, j in zip(*np.nonzero(odd), strict=True):
        out.setdefault(int(rows[i]), []).extend(np.linspace(us[i, j], us[i, j + 1], 18)[1:-1].tolist())
    return out


def _strips(b, levels, window: tuple[float, float], extra: dict):
    """(level, lo, hi) of each strip of the given levels: the window cut at the level's
    crossings (``b``) and at its ``extra`` cuts."""
    ulo, uhi = window
    rows, lo, hi = [], [], []
    for r in levels:
        cuts = np.sort(np.r_[b.u[b.rows == r], extra.get(r, [])])
        edges = np.concatenate([[ulo], cuts[(cuts > ulo) & (cuts < uhi)], [uhi]])
        rows.append(np.full(len(edges) - 1, r))
        lo.append(edges[:-1])
        hi.append(edges[1:])
    return np.concatenate(rows), np.concatenate(lo), np.concatenate(hi)


def region_strips(design: Design, T_C_levels, u_ratio_range, *, samples: int = 5,
                  halvings: int = 24, batch=None, gains=None) -> RegionStrips:
    """The regions of the map as strips with exact edges in U/U0 on the given T_C' levels.

    An edge not at a crossing is located to (strip width / samples) / 2^halvings.

    Parameters
    ----------
    design : Design
        The design.
    T_C_levels : array_like of float
        The levels (T_C', dimensionless).
    u_ratio_range : (float, float)
        The U/U0 window.
    samples : int
        Probes of the eigenvalue count per piece between crossings.
    halvings : int
        Bisections of an edge that is not a crossing.
    batch : _Batch, optional
        The crossings of exactly these levels, if already computed (:func:`crossings_batch`).
    gains : array_like, shape (levels, n), optional
        The gains of each level instead of the design's own family (a sweep's perturbed
        vehicle flown with the gains designed for the nominal one).

    Returns
    -------
    RegionStrips
        One strip per region piece: its level, U/U0 ends and region code.
    """
    model = reduced_model(design)
    ulo, uhi = u_ratio_range
    T = np.asarray(T_C_levels, dtype=float)
    if gains is None:
        b = batch if batch is not None else family_crossings(design, T, ulo, uhi)

        def gains_of(rr, uu):  # a schedule's gains depend on the speed as well
            return family_gains_at(design, T[rr], uu)
    else:
        K = np.asarray(gains, dtype=float)
        b = batch if batch is not None else crossings_batch(loop_coefficients(model, K)[0], ulo, uhi)

        def gains_of(rr, uu):
            return K[rr]
    def probe(rr, uu):
        ev = np.linalg.eigvals(closed_loop_matrix(model, gains_of(rr, uu), uu * design.U0))
        return region_codes(*classify_unstable(ev)), _pattern(ev)

    def codes(rr, uu):
        return probe(rr, uu)[0]

    # uniform probes, and probes close to each end: a region change that is no crossing
    # (two unstable reals meeting into a pair) happens soon after a crossing where the
    # pair is born slow (small omega), in a sub-piece that uniform probes step over
    frac = np.unique(np.r_[(np.arange(samples) + 0.5) / samples, END_PROBES, 1.0 - END_PROBES])
    rows, lo, hi = _strips(b, range(len(T)), (ulo, uhi), {})
    us = lo[:, None] + (hi - lo)[:, None] * frac[None, :]
    cs, pat = (a.reshape(len(rows), len(frac)) for a in probe(np.repeat(rows, len(frac)), us.ravel()))
    extra = _bubble_cuts(rows, us, cs, pat)
    if extra:  # unstable eigenvalues that met between two probes of the same region:
        # those levels cut there and probed again, the others kept
        keep = ~np.isin(rows, list(extra))
        r2, lo2, hi2 = _strips(b, sorted(extra), (ulo, uhi), extra)
        us2 = lo2[:, None] + (hi2 - lo2)[:, None] * frac[None, :]
        cs2 = codes(np.repeat(r2, len(frac)), us2.ravel()).reshape(len(r2), len(frac))
        order = np.argsort(np.r_[rows[keep], r2], kind="stable")
        rows, lo, hi = (np.r_[a[keep], b2][order] for a, b2 in ((rows, r2), (lo, lo2), (hi, hi2)))
        us, cs = np.r_[us[keep], us2][order], np.r_[cs[keep], cs2][order]
    out_r, out_lo, out_hi, out_c = [], [], [], []
    change = np.nonzero(cs[:, 1:] != cs[:, :-1])
    # bisect every change between neighbouring samples at once
    a, c = us[change[0], change[1]], us[change[0], change[1] + 1]
    ca = cs[change[0], change[1]]
    rr = rows[change[0]]
    if len(a):
        a, c = bisect_change(lambda m: codes(rr, m) == ca, a, c, steps=halvings, rtol=0.0)
    split = {}
    for k, (i, j) in enumerate(zip(*change, strict=True)):
        split.setdefault(int(i), []).append((int(j), 0.5 * (a[k] + c[k])))
    for i in range(len(rows)):
        e = [lo[i]]
        cc = [cs[i, 0]]
        for j, x in sorted(split.get(i, [])):
            e.append(x)
            cc.append(cs[i, j + 1])
        e.append(hi[i])
        for k in range(len(cc)):
            if out_r and out_r[-1] == rows[i] and out_c[-1] == cc[k] and out_hi[-1] == e[k]:
                out_hi[-1] = e[k + 1]  # merge neighbours of one region
                continue
            out_r.append(int(rows[i]))
            out_lo.append(float(e[k]))
            out_hi.append(float(e[k + 1]))
            out_c.append(int(cc[k]))
    su, sT = [], []
    for i, pts in split.items():
        for _j, x in pts:
            su.append(float(x))
            sT.append(float(T[rows[i]]))
    return RegionStrips(T_C=_frozen(T), row=_frozen(np.array(out_r, dtype=int)), u_lo=_frozen(np.array(out_lo)),
                        u_hi=_frozen(np.array(out_hi)), code=_frozen(np.array(out_c, dtype=int)),
                        split_u=_frozen(np.array(su)), split_T=_frozen(np.array(sT)))


def region_grid(design: Design, u_ratio, T_C) -> RegionGrid:
    """Classify each cell of the grid u_ratio x T_C by its unstable eigenvalues.

    Parameters
    ----------
    design : Design
        The design (its gain family gives the rows).
    u_ratio : array_like of float
        The grid's U/U0 values.
    T_C : array_like of float
        The grid's T_C' values.

    Returns
    -------
    RegionGrid
        The counts of unstable real eigenvalues and complex pairs in each cell.
    """
    model = reduced_model(design)
    u = np.asarray(u_ratio, dtype=float)
    T = np.asarray(T_C, dtype=float)
    K = family_gains_at(design, T[:, None], u[None, :])  # (nt, nu, n)
    Acl = closed_loop_matrix(model, K, u[None, :] * design.U0)
    ev = np.linalg.eigvals(Acl)  # (nt, nu, 4)
    nr, npairs = classify_unstable(ev)
    return RegionGrid(u_ratio=_frozen(u), T_C=_frozen(T), n_real=_frozen(nr), n_pairs=_frozen(npairs))
