"""Bifurcation maps: crossing boundaries in the (U/U0, T_C') plane (the paper's Figs 2-3).

For each of ``levels`` values of T_C' the gains are placed at U0 and every crossing
along U/U0 is found exactly (:mod:`.crossings`), all levels at once.  The points are
then joined into curves: a point continues the track whose predicted position (linear
extrapolation in u and log omega) is nearest; two tracks that start (or end) at the
same level side by side with the same omega are the two halves of one curve turning
back in T_C' (a fold), and are joined there.  The pitchfork is labelled ``P``; Hopf
curves ``H1, H2, ...`` in order of their median U/U0.

The rows of the map are the design's gain family (:func:`~workbench.control_law.family_gains`):
pole placement at -1/T_C, or, for a design with explicit gains, its own nominal pole
pattern scaled in time, which passes through its gains at its own T_C'.

Regions are classified on a grid by (number of unstable real eigenvalues, number of
unstable complex pairs): ``I`` stable; ``II`` real divergence only (the paper's region
II, one real eigenvalue); and, for the oscillatory regions that the paper numbers
III-V without defining each, ``III`` one pair, ``IV`` one pair and a real divergence,
``V`` two pairs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import pairwise

import numpy as np

from workbench.constants import REGION_GRID
from workbench.linear.charpoly import charpoly_basis, hopf_omega2, hurwitz_values
from workbench.linear.crossings import crossings_batch
from workbench.linear.eigen import _frozen, classify_unstable
from workbench.model.control_law import family_gains
from workbench.model.design import Design
from workbench.model.dynamics import reduced_model
from workbench.model.plant import closed_loop_matrix
from workbench.numerics.roots import bisect_change

__all__ = ["Boundary", "RegionGrid", "BifurcationMap", "MapFamily", "linear_map",
           "region_grid", "region_label", "FAMILY_PARAMETERS"]

FAMILY_PARAMETERS = ("U0", "z_GB", "alpha", "plane_scale", "C_D", "delta_sat")


def region_label(n_real: int, n_pairs: int) -> str:
    """The region label of (unstable real eigenvalues, unstable complex pairs)."""
    if n_pairs == 0:
        return "I" if n_real == 0 else "II"
    if n_pairs == 1:
        return "III" if n_real == 0 else "IV"
    return "V"


@dataclass(frozen=True)
class Boundary:
    """One labelled curve of a bifurcation map.

    Attributes
    ----------
    label : str
        ``"P"`` or ``"H1"``, ``"H2"``, ...
    kind : {"pitchfork", "hopf"}
    T_C, u_ratio, omega, transversality : ndarray
        Points along the curve in order: T_C', U_C/U0, omega_0 (rad/s) and
        d Re(lambda)/d(U/U0) (1/s).
    l1 : ndarray or None
        First Lyapunov coefficient at each point (nonlinear analysis).
    """

    label: str
    kind: str
    T_C: np.ndarray
    u_ratio: np.ndarray
    omega: np.ndarray
    transversality: np.ndarray
    l1: np.ndarray | None = None

    def to_dict(self) -> dict:
        l1 = [None] * len(self.T_C) if self.l1 is None else [float(v) for v in self.l1]
        return {"label": self.label, "kind": self.kind,
                "points": [{"T_C": float(t), "u_ratio": float(u), "omega": float(w), "l1": lyap,
                            "transversality": float(d)}
                           for t, u, w, d, lyap in zip(self.T_C, self.u_ratio, self.omega,
                                                    self.transversality, l1, strict=True)]}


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
    """Index into REGION_CODES of (unstable reals, unstable pairs), vectorised."""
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


def region_strips(design: Design, T_C_levels, u_ratio_range, *, samples: int = 5,
                  halvings: int = 24, batch=None, gains=None) -> RegionStrips:
    """The regions of the map as :class:`RegionStrips` on the given T_C' levels; an edge
    not at a crossing is located to (strip width / samples) / 2^halvings.  ``batch``:
    the crossings of exactly these levels, if already computed (:func:`crossings_batch`).
    ``gains`` (levels, n): the gains of each level instead of the design's own family
    (a sweep's perturbed vehicle flown with the gains designed for the nominal one)."""
    model = reduced_model(design)
    ulo, uhi = u_ratio_range
    T = np.asarray(T_C_levels, dtype=float)
    P0, PK = charpoly_basis(model, design.n_states)
    K = family_gains(design, T) if gains is None else np.asarray(gains, dtype=float)
    b = batch if batch is not None else crossings_batch(P0 + np.tensordot(K, PK, axes=(1, 0)), ulo, uhi)
    rows, lo, hi = [], [], []
    for r in range(len(T)):
        cuts = np.sort(b.u[b.rows == r])
        edges = np.concatenate([[ulo], cuts[(cuts > ulo) & (cuts < uhi)], [uhi]])
        rows.append(np.full(len(edges) - 1, r))
        lo.append(edges[:-1])
        hi.append(edges[1:])
    rows, lo, hi = np.concatenate(rows), np.concatenate(lo), np.concatenate(hi)

    def codes(rr, uu):
        ev = np.linalg.eigvals(closed_loop_matrix(model, K[rr], uu * design.U0))
        return region_codes(*classify_unstable(ev))

    frac = (np.arange(samples) + 0.5) / samples
    us = lo[:, None] + (hi - lo)[:, None] * frac[None, :]
    cs = codes(np.repeat(rows, samples), us.ravel()).reshape(len(rows), samples)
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
        return d

    def text(self) -> str:
        """The boundaries (label, kind, U/U0 and T_C' extents) and codim-2 points."""
        lines = [f"{self.design.name}: map over U/U0 {self.u_ratio_range[0]:g}-{self.u_ratio_range[1]:g}, "
                 f"T_C' {self.T_C_levels[0]:g}-{self.T_C_levels[-1]:g} ({len(self.T_C_levels)} levels)"]
        for b in self.boundaries:
            lines.append(f"  {b.label:<4} {b.kind:<9} U/U0 {np.min(b.u_ratio):.4f}-{np.max(b.u_ratio):.4f}, "
                         f"T_C' {np.min(b.T_C):.4g}-{np.max(b.T_C):.4g}, {len(b.T_C)} points")
        for p in self.codim2:
            lines.append("  " + p.text())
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


# -- joining points into curves ------------------------------------------------------

@dataclass
class _Points:
    """All crossing points of a map: the coarse levels, then refined ones appended."""

    T: np.ndarray
    level: np.ndarray  # coarse level index; -1 for refined points
    u: np.ndarray
    omega: np.ndarray
    dlam: np.ndarray
    hopf: np.ndarray

    def append(self, T, u, omega, dlam, hopf) -> np.ndarray:
        start = len(self.T)
        self.T = np.concatenate([self.T, T])
        self.level = np.concatenate([self.level, np.full(len(T), -1)])
        self.u = np.concatenate([self.u, u])
        self.omega = np.concatenate([self.omega, omega])
        self.dlam = np.concatenate([self.dlam, dlam])
        self.hopf = np.concatenate([self.hopf, hopf])
        return np.arange(start, len(self.T))


def _logw(omega: np.ndarray) -> np.ndarray:
    return np.log(np.maximum(omega, 1e-300))


def _track(level: np.ndarray, u: np.ndarray, logw: np.ndarray, n_levels: int, span: float,
           gate: float = 0.3) -> list[list[int]]:
    """Link points of successive levels (``level`` sorted) into tracks of positions.

    A point continues the track whose predicted position (linear extrapolation of u and
    log omega) is nearest, by the cost |du|/span + |d log omega|, within ``gate``.
    """
    starts = np.searchsorted(level, np.arange(n_levels + 1))
    tracks: list[list[int]] = []
    active: list[int] = []
    for i in range(n_levels):
        pts = range(starts[i], starts[i + 1])
        pairs = []
        for a, t in enumerate(active):
            tr = tracks[t]
            up, wp = u[tr[-1]], logw[tr[-1]]
            if len(tr) >= 2:
                up, wp = 2 * up - u[tr[-2]], 2 * wp - logw[tr[-2]]
            for p in pts:
                cost = abs(u[p] - up) / span + abs(logw[p] - wp)
                if cost < gate:
                    pairs.append((cost, a, p))
        pairs.sort()
        used_t, used_p, new_active = set(), set(), []
        for _, a, p in pairs:
            if a not in used_t and p not in used_p:
                used_t.add(a)
                used_p.add(p)
                tracks[active[a]].append(p)
                new_active.append(active[a])
        for p in pts:
            if p not in used_p:
                tracks.append([p])
                new_active.append(len(tracks) - 1)
        active = new_active
    return tracks


def _track_points(P: _Points, pts: np.ndarray, levels: np.ndarray, n_levels: int,
                  span: float) -> list[list[int]]:
    """Tracks (lists of indices into P) through the points ``pts`` at ``levels``."""
    order = np.argsort(levels, kind="stable")
    pts, levels = pts[order], levels[order]
    local = _track(levels, P.u[pts], _logw(P.omega[pts]), n_levels, span)
    return [[int(pts[i]) for i in tr] for tr in local]


def _bridge(tracks: list[list[int]], P: _Points, kind_hopf: bool, crossings_at, span: float,
            n_sub: int = 24) -> list[list[int]]:
    """Join a track ending at level i - 1 to one starting at level i when crossings at
    ``n_sub`` intermediate T_C' show them to be one curve.  (A stretch of curve nearly
    parallel to the U axis moves too far between levels to be matched directly.)  The
    intermediate points become part of the curve."""
    tried: set[int] = set()
    while True:
        ends: dict[int, list[int]] = {}
        for k, tr in enumerate(tracks):
            ends.setdefault(int(P.level[tr[-1]]), []).append(k)
        join = None
        for k_b, tr_b in enumerate(tracks):
            j = int(P.level[tr_b[0]])
            if j < 1 or j in tried or (j - 1) not in ends:
                continue
            tried.add(j)
            T_lo, T_hi = P.T[tracks[ends[j - 1][0]][-1]], P.T[tr_b[0]]
            Ts = np.linspace(T_lo, T_hi, n_sub + 2)[1:-1]
            T, u, w, d, h = crossings_at(Ts)
            keep = h == kind_hopf
            new = P.append(T[keep], u[keep], w[keep], d[keep], h[keep])
            same = (P.hopf == kind_hopf)
            coarse_a = np.nonzero(same & (P.level == j - 1))[0]
            coarse_b = np.nonzero(same & (P.level == j))[0]
            pts = np.concatenate([coarse_a, new, coarse_b])
            levels = np.concatenate([np.zeros(len(coarse_a), int),
                                     np.searchsorted(Ts, P.T[new]) + 1,
                                     np.full(len(coarse_b), n_sub + 1)])
            heads = {tracks[k][-1]: k for k in ends[j - 1] if k != k_b}
            for st in _track_points(P, pts, levels, n_sub + 2, span):
                if st[-1] == tr_b[0] and st[0] in heads:
                    join = (heads[st[0]], k_b, st[1:-1])
                    break
            if join:
                break
        if join is None:
            return tracks
        k_a, k_b, middle = join
        tracks[k_a] = tracks[k_a] + middle + tracks[k_b]
        del tracks[k_b]


def _join_folds(tracks: list[list[int]], P: _Points, n_levels: int) -> list[list[int]]:
    """Join two tracks that start (or end) at the same level side by side with similar
    omega: the two halves of one curve turning back in T_C' (a fold)."""
    while True:
        join = None
        for end in (0, -1):  # 0: tracks starting together; -1: ending together
            groups: dict[int, list[int]] = {}
            for k, tr in enumerate(tracks):
                lv = int(P.level[tr[end]])
                if 0 < lv < n_levels - 1:
                    groups.setdefault(lv, []).append(k)
            for lv, ks in groups.items():
                ks = sorted(ks, key=lambda k: P.u[tracks[k][end]])
                for k1, k2 in pairwise(ks):
                    p1, p2 = tracks[k1][end], tracks[k2][end]
                    between = np.sum((P.level == lv) & (P.hopf == P.hopf[p1])
                                     & (P.u > P.u[p1]) & (P.u < P.u[p2]))
                    if between == 0 and abs(_logw(P.omega[[p1]]) - _logw(P.omega[[p2]]))[0] < 1.0:
                        join = (k1, k2, end)
                        break
                if join:
                    break
            if join:
                break
        if join is None:
            return tracks
        k1, k2, end = join
        a, b = tracks[k1], tracks[k2]
        tracks = [t for k, t in enumerate(tracks) if k not in (k1, k2)]
        tracks.append(a[::-1] + b if end == 0 else a + b[::-1])


def _boundaries(T: np.ndarray, b, span: float, crossings_at) -> tuple[Boundary, ...]:
    P = _Points(T=T[b.rows], level=b.rows.copy(), u=b.u, omega=b.omega, dlam=b.dlam, hopf=b.hopf)
    out = []
    for kind, hopf in (("pitchfork", False), ("hopf", True)):
        pts = np.nonzero(P.hopf == hopf)[0]
        tracks = _track_points(P, pts, P.level[pts], len(T), span)
        if hopf:
            tracks = _bridge(tracks, P, True, crossings_at, span)
            tracks = _join_folds(tracks, P, len(T))
        tracks.sort(key=lambda tr: float(np.median(P.u[tr])))
        for n, tr in enumerate(tracks, start=1):
            label = ("P" if n == 1 else f"P{n}") if kind == "pitchfork" else f"H{n}"
            out.append(Boundary(label=label, kind=kind, T_C=_frozen(P.T[tr]),
                                u_ratio=_frozen(P.u[tr]), omega=_frozen(P.omega[tr]),
                                transversality=_frozen(P.dlam[tr].real)))
    return tuple(out)


def _follow_ends(bounds, T: np.ndarray, refined, window: tuple[float, float], sub: int = 16) -> tuple[Boundary, ...]:
    """Follow each curve's ends that stop between the window's edges and its first and
    last levels (in mid-air) on ``sub`` sub-levels towards the next level, where the
    curve is not found: it leaves through the window's side between the two levels,
    or turns.  Each sub-level's crossing is the one of the same kind nearest the
    linear prediction (frequency within 30 %); the walk stops where there is none.
    Without it a curve that leaves through a side of the window in the same cell as
    another curve (the two cancel in the sign test at the edge) ends in mid-air."""
    from dataclasses import replace

    ulo, uhi = window
    span = uhi - ulo
    if len(T) < 2:
        return tuple(bounds)
    dT = float(T[1] - T[0])
    out = []
    for b in bounds:
        if len(b.T_C) < 2:
            out.append(b)
            continue
        arrays = {k: list(getattr(b, k)) for k in ("T_C", "u_ratio", "omega", "transversality")}
        for end in (0, -1):
            Te, ue, we = arrays["T_C"][end], arrays["u_ratio"][end], arrays["omega"][end]
            nxt = 1 if end == 0 else -2
            Tn, un = arrays["T_C"][nxt], arrays["u_ratio"][nxt]
            at_edge = min(abs(ue - ulo), abs(ue - uhi)) < 1e-9 * max(1.0, span)
            if at_edge or Te == Tn or Te in (T[0], T[-1]):
                continue
            Tb = Te + (dT if Te > Tn else -dT)
            if not T[0] <= Tb <= T[-1]:
                continue
            if not ulo < ue + (ue - un) * (Tb - Te) / (Te - Tn) < uhi:
                continue  # heading out through the side: _extend_ends solves that exactly
            Ts = np.linspace(Te, Tb, sub + 2)[1:-1]
            rT, ru, rw, rd, rh = refined(Ts)
            want = b.kind == "hopf"
            pts, (tp, up), (tq, uq), wq = [], (Tn, un), (Te, ue), we
            for t in Ts:
                sel = np.nonzero((rT == t) & (rh == want))[0]
                if not len(sel):
                    break
                slope = (uq - up) / (tq - tp) if tq != tp else 0.0
                pred = uq + slope * (t - tq)
                cost = np.abs(ru[sel] - pred)
                if want:
                    ok = (rw[sel] > 0.7 * wq) & (rw[sel] < 1.3 * wq)
                    cost = np.where(ok, cost, np.inf)
                k = sel[int(np.argmin(cost))]
                if not np.isfinite(np.min(cost)) or abs(ru[k] - pred) > 0.1 * span:
                    break
                pts.append((float(t), float(ru[k]), float(rw[k]), float(rd[k].real)))
                (tp, up), (tq, uq), wq = (tq, uq), (float(t), float(ru[k])), float(rw[k])
            _add_at_end(arrays, end, pts)
        out.append(replace(b, **{k: _frozen(np.array(v)) for k, v in arrays.items()}))
    return tuple(out)


def _add_at_end(arrays: dict, end: int, pts) -> None:
    """Append (end -1) or prepend (end 0) points (T_C, u_ratio, omega, transversality),
    each further from the curve than the last, to a curve's columns."""
    for p in pts:
        for key, v in zip(("T_C", "u_ratio", "omega", "transversality"), p, strict=True):
            if end == 0:
                arrays[key].insert(0, v)
            else:
                arrays[key].append(v)


def _join_followed(bounds, T: np.ndarray, window: tuple[float, float]) -> tuple[Boundary, ...]:
    """Join a curve followed on sub-levels (:func:`_follow_ends`) to the track that
    starts where it leads, on the next level (a steep stretch the level-by-level
    tracker cut in two), and relabel the Hopf curves by their median speed as
    :func:`_boundaries` does."""
    from dataclasses import replace

    span = window[1] - window[0]
    keys = ("T_C", "u_ratio", "omega", "transversality")
    items = [{k: list(getattr(b, k)) for k in keys} | {"b": b} for b in bounds]
    levels = set(np.asarray(T).tolist())
    merged = True
    while merged:
        merged = False
        for a in items:
            if a["b"].kind != "hopf" or len(a["T_C"]) < 2:
                continue
            for end in (0, -1):
                Te = a["T_C"][end]
                if Te in levels:
                    continue  # not an end followed on sub-levels
                nxt = 1 if end == 0 else -2
                slope = (a["u_ratio"][end] - a["u_ratio"][nxt]) / (Te - a["T_C"][nxt])
                for c in items:
                    if c is a or c["b"].kind != "hopf":
                        continue
                    for cend in (0, -1):
                        Tc, uc, wc = c["T_C"][cend], c["u_ratio"][cend], c["omega"][cend]
                        if Tc not in levels or abs(Tc - Te) > float(T[1] - T[0]):
                            continue
                        pred = a["u_ratio"][end] + slope * (Tc - Te)
                        we = a["omega"][end]
                        if abs(uc - pred) < 0.02 * span and 0.7 * we < wc < 1.3 * we:
                            tail = {k: (c[k] if cend == 0 else c[k][::-1]) for k in keys}
                            for k in keys:
                                a[k] = (tail[k][::-1] + a[k]) if end == 0 else (a[k] + tail[k])
                            items.remove(c)
                            merged = True
                            break
                    if merged:
                        break
                if merged:
                    break
            if merged:
                break
    out = [replace(it["b"], **{k: _frozen(np.array(it[k])) for k in keys}) for it in items]
    hopf = sorted((b for b in out if b.kind == "hopf"), key=lambda b: float(np.median(b.u_ratio)))
    names = {id(b): f"H{n}" for n, b in enumerate(hopf, start=1)}
    return tuple(replace(b, label=names[id(b)]) if b.kind == "hopf" else b for b in out)


def _extend_ends(bounds, T: np.ndarray, coeffs_at, window: tuple[float, float]) -> tuple[Boundary, ...]:
    """Carry each curve's ends that leave through the side of the window between two
    map levels (a near-horizontal curve) to the window's edge.

    If the last two points extrapolate past the edge before the next level, the end is
    solved exactly: H(u_edge, T_C') = 0 (Hopf) or c0(u_edge, T_C') = 0 (pitchfork) for
    T_C' between the end's level and the next, by the Illinois method on the exact
    coefficients (plain floats: no scipy import on the CLI's path), and kept if it is a
    crossing of the same kind (omega^2 = c1/c3 > 0)."""
    from dataclasses import replace

    from workbench.linear.charpoly import peval
    from workbench.numerics.roots import _illinois_scalar

    ulo, uhi = window
    dT = float(T[1] - T[0]) if len(T) > 1 else 0.0

    def f_at(C, k, kind, u):
        return _defining_from(C[k], kind, u)

    def f(kind, u, t):
        return _defining_value(coeffs_at, kind, u, t)

    out = []
    for b in bounds:
        if len(b.T_C) < 2 or dT == 0.0:
            out.append(b)
            continue
        arrays = {k: list(getattr(b, k)) for k in ("T_C", "u_ratio", "omega", "transversality")}
        for end in (0, -1):
            nxt = 1 if end == 0 else -2
            Te, ue = arrays["T_C"][end], arrays["u_ratio"][end]
            Tn, un = arrays["T_C"][nxt], arrays["u_ratio"][nxt]
            if Te == Tn:
                continue
            on_level = bool(np.any(np.abs(T - Te) <= 1e-12 * max(1.0, abs(Te))))
            step = dT if on_level else min(dT, abs(Te - Tn))  # an end followed on sub-levels steps as finely
            Tb = Te + (step if Te > Tn else -step)
            if not T[0] <= Tb <= T[-1]:
                continue
            u_pred = ue + (ue - un) * (Tb - Te) / (Te - Tn)
            edge = uhi if u_pred > uhi else (ulo if u_pred < ulo else None)
            columns = 0
            if edge is None and ue != un:
                # a curve that flattens: it may still leave through the side it moves
                # towards before the next level.  Accepted only if every column between
                # its end and that edge crosses it once between the two levels (a curve
                # that turns back between the levels does not)
                edge, columns = (uhi if ue > un else ulo), 8
            if edge is None:
                continue
            pts = []
            we = arrays["omega"][end]
            ts = np.linspace(Te, Tb, 17)
            C17 = coeffs_at(ts)  # the 17 sub-levels' coefficients at once, for every column
            for uc in list(np.linspace(ue, edge, columns + 2)[1:-1]) + [edge]:
                # the first sign change from the end's level (sub-levels: another curve may
                # cross the same column between the two levels, and two changes cancel)
                fs = [f_at(C17, k, b.kind, uc) for k in range(17)]
                ch = [i for i in range(16) if np.sign(fs[i]) * np.sign(fs[i + 1]) < 0]
                found = None
                for i in ch:  # from the end's level on: the first change that is this curve's
                    (ta, fa), (tb, fb) = sorted(((ts[i], fs[i]), (ts[i + 1], fs[i + 1])))
                    t = _illinois_scalar(lambda x, uc=uc, b=b: float(f(b.kind, uc, x)), float(ta), float(tb),
                                         float(fa), float(fb), 1e-13)
                    # a hair toward the end's level, past the solve's 1e-13: the crossing then
                    # lies just inside the window (not on its edge), where find_crossings sees it
                    t += np.sign(Te - t) * 1e-12 * max(1.0, abs(t))
                    c = peval(coeffs_at(np.array([t]))[0], uc)
                    w = 0.0
                    if b.kind == "hopf":
                        w2 = float(hopf_omega2(c[:-1, None])[0])
                        if not w2 > 0 or not 0.7 * we < np.sqrt(w2) < 1.3 * we:
                            continue  # no crossing, or another curve's (another frequency)
                        w = float(np.sqrt(w2))
                    found = (float(t), float(uc), w)
                    break
                if found is None:
                    break
                pts.append(found)
            if len(pts) != columns + 1 or (columns and np.any(np.diff([p[0] for p in pts]) * (Tb - Te) < 0)):
                continue  # not one curve running on to the edge between the levels
            tr = arrays["transversality"][end]  # the nearest known value (drawing only)
            _add_at_end(arrays, end, [(t, uc, w, tr) for t, uc, w in pts])
        out.append(replace(b, **{k: _frozen(np.array(v)) for k, v in arrays.items()}))
    return tuple(out)


def _defining_value(coeffs_at, kind: str, u: float, t: float) -> float:
    """The defining function of a boundary at (U/U0 = u, T_C' = t): c0 (pitchfork) or
    the Hurwitz determinant whose zero is a Hopf crossing."""
    return _defining_from(coeffs_at(np.array([t]))[0], kind, u)


def _defining_from(coeffs: np.ndarray, kind: str, u):
    """:func:`_defining_value` from one level's coefficients c_i(u) (array (n + 1, deg));
    a complex ``u`` (a complex step) gives a complex value."""
    from workbench.linear.charpoly import peval

    c = peval(coeffs, u)  # c_i(u), i = 0..n
    if kind == "pitchfork":
        val = c[0]
    elif len(c) == 5:
        val = c[1] * c[2] * c[3] - c[1] ** 2 - c[0] * c[3] ** 2
    elif np.iscomplexobj(c):  # a complex step in u: the same monomials, complex arithmetic
        from workbench.linear.charpoly import hurwitz_monomials

        val = 0j
        for coef, exps in hurwitz_monomials(len(c) - 1, len(c) - 2):
            term = complex(coef)
            for i, p in enumerate(exps):
                term *= c[i] ** p if p else 1.0
            val += term
    else:
        val = hurwitz_values(c[:-1, None], len(c) - 2)[0]
    return complex(val) if np.iscomplexobj(c) else float(val)


def _tip_newton(coeffs_at, u1: float, u2: float, t_in: float, t_out: float):
    """The turning point (u, T_C') of a Hopf curve between its two points (u1, u2) on
    level t_in, by Newton's method on H = 0, dH/du = 0 (H the Hurwitz polynomial in u at
    T_C'; its u-derivatives exact, its T_C'-derivatives by central differences, which
    slow the convergence a little but do not move the solution); None when Newton
    leaves the cell or does not converge (the caller then bisects)."""
    from workbench.linear.charpoly import hurwitz_h, hurwitz_poly, pder, peval

    def polys(Ts):
        c = coeffs_at(np.asarray(Ts, dtype=float))
        n = c.shape[-2] - 1
        return hurwitz_h(c) if n == 4 else hurwitz_poly(c, n - 1)

    u, t = 0.5 * (u1 + u2), t_in
    lo_t, hi_t = min(t_in, t_out), max(t_in, t_out)
    last = np.inf
    for _ in range(30):
        h = 1e-6 * max(1.0, abs(t))
        Hm, H0, Hp = polys([t - h, t, t + h])
        d0, dm, dp = pder(H0), pder(Hm), pder(Hp)
        F = np.array([peval(H0, u), peval(d0, u)])
        J = np.array([[peval(d0, u), (peval(Hp, u) - peval(Hm, u)) / (2 * h)],
                      [peval(pder(d0), u), (peval(dp, u) - peval(dm, u)) / (2 * h)]])
        try:
            du, dt = np.linalg.solve(J, -F)
        except np.linalg.LinAlgError:
            return None
        u, t = u + du, t + dt
        if not (min(u1, u2) <= u <= max(u1, u2) and lo_t - 1e-12 <= t <= hi_t + 1e-12):
            return None
        step = max(abs(du) / max(1.0, abs(u)), abs(dt) / max(1.0, abs(t)))
        # converged: the step is at the rounding level, or has stopped shrinking below 1e-12
        if step <= 4e-16 or (step < 1e-12 and step >= 0.5 * last):
            return float(u), float(t)
        last = step
    return (float(u), float(t)) if last < 1e-12 else None


def _insert_turning_points(bounds, T: np.ndarray, coeffs_at) -> tuple[Boundary, ...]:
    """Insert each Hopf curve's exact turning points in T_C' (its bottom or top between
    two map levels) into its points, as :func:`_extend_ends` does for the window's edges.

    A turning point shows in a track as two neighbouring points on one level with both
    further neighbours on the same side.  Between that level and the next one beyond,
    T_C'(u) on the curve is solved at each u by the Illinois method (one crossing of
    the defining function along T_C' for u between the two points), and its extremum
    over u where dH/du = 0 on the curve (H the defining function; dH/du by a complex
    step, so exact to rounding), by the same method: both to rounding.
    Without it a curve's tip is drawn flat at the nearest level (H1 of the baseline:
    4.862 instead of 4.8276)."""
    from dataclasses import replace

    from workbench.linear.charpoly import peval
    from workbench.numerics.roots import _illinois_scalar

    out = []
    for b in bounds:
        Tb, ub = np.asarray(b.T_C), np.asarray(b.u_ratio)
        if b.kind != "hopf" or len(Tb) < 4:
            out.append(b)
            continue
        inserts = []
        for i in range(1, len(Tb) - 2):
            if Tb[i] != Tb[i + 1]:
                continue
            lower = Tb[i - 1] > Tb[i] and Tb[i + 2] > Tb[i]
            upper = Tb[i - 1] < Tb[i] and Tb[i + 2] < Tb[i]
            if not (lower or upper):
                continue
            k = int(np.argmin(np.abs(T - Tb[i])))
            j = k - 1 if lower else k + 1
            if not 0 <= j < len(T):
                continue  # the turning point lies outside the window
            t_in, t_out = float(Tb[i]), float(T[j])
            u1, u2 = sorted((float(ub[i]), float(ub[i + 1])))

            def t_of(u, t_in=t_in, t_out=t_out):
                f_in, f_out = _defining_value(coeffs_at, "hopf", u, t_in), _defining_value(coeffs_at, "hopf", u,
                                                                                            t_out)
                if not f_in * f_out < 0:
                    return None
                a, bb = min(t_in, t_out), max(t_in, t_out)
                fa, fb = (f_in, f_out) if t_in < t_out else (f_out, f_in)
                return _illinois_scalar(lambda t, u=u: _defining_value(coeffs_at, "hopf", u, t), a, bb, fa, fb,
                                        1e-15)

            def slope(u, t=None):  # dH/du on the curve (complex step: exact to rounding); 0 at the tip
                t = t_of(u) if t is None else t
                return None if t is None else _defining_value(coeffs_at, "hopf", complex(u, 1e-30), t).imag

            tip = _tip_newton(coeffs_at, u1, u2, t_in, t_out)
            if tip is not None:
                u_star, t_star = tip
                w2 = float(hopf_omega2(peval(coeffs_at(np.array([t_star]))[0], u_star)[:-1, None])[0])
                if w2 > 0:
                    inserts.append((i + 1, t_star, u_star, float(np.sqrt(w2))))
                    continue
            s1, s2 = slope(u1, t_in), slope(u2, t_in)  # the two level points lie on the curve
            if s1 is None or s2 is None or not s1 * s2 < 0:
                continue
            u_star = _illinois_scalar(lambda u: slope(u) or 0.0, u1, u2, s1, s2, 1e-15)
            t_star = t_of(u_star)
            if t_star is None:
                continue
            w2 = float(hopf_omega2(peval(coeffs_at(np.array([t_star]))[0], u_star)[:-1, None])[0])
            if not w2 > 0:
                continue
            inserts.append((i + 1, t_star, u_star, float(np.sqrt(w2))))
        if not inserts:
            out.append(b)
            continue
        arrays = {k: list(getattr(b, k)) for k in ("T_C", "u_ratio", "omega", "transversality")}
        for pos, t_star, u_star, w in reversed(inserts):
            tr = 0.5 * (arrays["transversality"][pos - 1] + arrays["transversality"][pos])  # drawing only
            for k, v in zip(("T_C", "u_ratio", "omega", "transversality"), (t_star, u_star, w, tr), strict=True):
                arrays[k].insert(pos, v)
        out.append(replace(b, **{k: _frozen(np.array(v)) for k, v in arrays.items()}))
    return tuple(out)


def region_grid(design: Design, u_ratio, T_C) -> RegionGrid:
    """Classify each cell of the grid u_ratio x T_C by its unstable eigenvalues."""
    model = reduced_model(design)
    u = np.asarray(u_ratio, dtype=float)
    T = np.asarray(T_C, dtype=float)
    K = family_gains(design, T)  # (nt, 4)
    Acl = closed_loop_matrix(model, K[:, None, :], u[None, :] * design.U0)
    ev = np.linalg.eigvals(Acl)  # (nt, nu, 4)
    nr, npairs = classify_unstable(ev)
    return RegionGrid(u_ratio=_frozen(u), T_C=_frozen(T), n_real=_frozen(nr), n_pairs=_frozen(npairs))


def linear_map(design: Design, *, levels: int | None = None,
               T_C_range: tuple[float, float] | None = None,
               u_ratio_range: tuple[float, float] | None = None,
               regions: bool | tuple[int, int] = False, strips: bool = False,
               strip_halvings: int = 24) -> BifurcationMap:
    """The linear part of a design's bifurcation map (T_C' against U/U0): every crossing
    on every level joined into curves, without the nonlinear decorations (the Hopf
    points' l1 and the codimension-2 points are added by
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
        Also classify the regions as strips with exact edges in U/U0 on the map's
        levels (:func:`region_strips`; what the figures shade), the edges that are not
        crossings located with ``strip_halvings`` bisections.
    """
    model = reduced_model(design)
    levels = design.levels if levels is None else int(levels)
    tlo, thi = T_C_range or design.T_C_range
    ulo, uhi = u_ratio_range or design.u_ratio_range
    P0, PK = charpoly_basis(model, design.n_states)

    def crossings_at(T):
        c = P0 + np.tensordot(family_gains(design, T), PK, axes=(1, 0))
        return crossings_batch(c, ulo, uhi)

    T = np.linspace(tlo, thi, levels)
    b = crossings_at(T)

    def refined(Ts):
        r = crossings_at(Ts)
        return Ts[r.rows], r.u, r.omega, r.dlam, r.hopf

    def coeffs_at(Ts):
        return P0 + np.tensordot(family_gains(design, Ts), PK, axes=(1, 0))

    tracks = _boundaries(T, b, uhi - ulo, refined)
    for _ in range(2):  # a joined track's new end is followed once more
        before = len(tracks)
        tracks = _join_followed(_follow_ends(tracks, T, refined, (ulo, uhi)), T, (ulo, uhi))
        if len(tracks) == before:
            break
    bounds = _insert_turning_points(_extend_ends(tracks, T, coeffs_at, (ulo, uhi)), T, coeffs_at)
    grid = None
    if regions:
        nt, nu = REGION_GRID if regions is True else regions
        grid = region_grid(design, np.linspace(ulo, uhi, nu), np.linspace(tlo, thi, nt))
    return BifurcationMap(design=design, T_C_levels=_frozen(T), u_ratio_range=(ulo, uhi),
                          boundaries=bounds, regions=grid,
                          strips=region_strips(design, T, (ulo, uhi), batch=b, halvings=strip_halvings)
                          if strips else None)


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
