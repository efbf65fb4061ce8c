"""The branch and bound of the robustness proof: rigorous enclosures of the stability
conditions over cells of (U/U0, multipliers), and the search over cells from U0 outward."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.linear.robust.pencil import Pencil, charpoly, conditions
from workbench.numerics.intervals import Dual, Interval, mean_value_bounds

__all__ = ["cell_bounds", "Search", "branch_and_bound"]


def cell_bounds(pc: Pencil, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Lower and upper bounds of every stability condition over each cell.

    Parameters
    ----------
    pc : Pencil
        The loop.
    lo, hi : numpy.ndarray, shape (1 + len(pc.names), cells)
        The cells: row 0 is U/U0, the others the multipliers.

    Returns
    -------
    numpy.ndarray, shape (2, conditions, cells)
        [0]: lower bounds, [1]: upper bounds (rigorous enclosures).
    """
    return _bound(pc, lo, hi)[0]


def _bound(pc: Pencil, lo, hi):
    """(bounds (2, conditions, cells), upper bounds at the centres (conditions, cells),
    split scores (1 + d, cells)): the enclosures of :func:`cell_bounds`, the point test at
    each cell's centre, and for each coordinate its contribution to the width of the
    enclosures of the conditions not proven (relative to each condition's size)."""
    from workbench.numerics.intervals import active, variables

    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    c = 0.5 * (lo + hi)
    xs = variables(lo, hi)
    act = active(lo, hi)
    duals = conditions(charpoly(pc, xs[0], xs[1:]))
    pts = [Dual(Interval(c[k], c[k])) for k in range(len(c))]
    at_c = conditions(charpoly(pc, pts[0], pts[1:]))
    out = np.empty((2, len(duals), lo.shape[1]))
    centre_hi = np.empty((len(duals), lo.shape[1]))
    score = np.zeros(lo.shape)
    w = hi - lo
    for i, (dl, pc_) in enumerate(zip(duals, at_c, strict=True)):
        b = mean_value_bounds(pc_.value, dl, lo, hi, c)
        out[0, i], out[1, i] = b.lo, b.hi
        centre_hi[i] = pc_.value.hi
        if dl.grad is None:
            continue
        size = np.maximum(np.abs(b.lo) + np.abs(b.hi), 1e-300)
        open_ = b.lo <= 0
        G = np.maximum(np.abs(dl.grad.lo), np.abs(dl.grad.hi))
        score[act] += np.where(open_[None, :], G * w[act] / size[None, :], 0.0)
    return out, centre_hi, score


@dataclass(frozen=True)
class Search:
    """What a branch and bound over a region of (U/U0, multipliers) found.

    Attributes
    ----------
    proven_to : float
        The region is proven stable from its starting end (U/U0 ``lo[0]`` for
        ``side = +1``, ``hi[0]`` for ``side = -1``) to here; the whole region when no
        cell is left.
    complete : bool
        Every cell was proven (no counterexample, nothing left).
    counterexamples : numpy.ndarray, shape (1 + d, c)
        Points (U/U0, multipliers) where a condition is rigorously negative: unstable
        vehicles in the box.
    cells : int
        Cells bounded.
    """

    proven_to: float
    complete: bool
    counterexamples: np.ndarray
    cells: int


def branch_and_bound(pc: Pencil, lo, hi, *, side: int = 1, max_cells: int = 200_000, batch: int = 4096,
                     min_width: float = 1e-13) -> Search:
    """Prove every stability condition positive over the region [lo, hi], from one end in U.

    Cells are taken in the order of their distance in U/U0 from the starting end (the
    lowest first for ``side = +1``), so that when the budget runs out, or a cell cannot be
    decided, everything between the starting end and the nearest open cell is proven.

    Parameters
    ----------
    pc : Pencil
        The loop.
    lo, hi : array_like, shape (1 + d,)
        The region: U/U0 first, then the multipliers (in ``pc.names`` order).
    side : int
        +1: prove upward from ``lo[0]``; -1: downward from ``hi[0]``.
    max_cells : int
        The budget: cells bounded in all.
    batch : int
        Cells bounded at once.
    min_width : float
        A cell narrower than this (relative, in every coordinate) is not split further:
        the proof stops there.

    Returns
    -------
    Search
    """
    import heapq

    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    d = lo.shape[0]
    start = lo[0] if side > 0 else hi[0]
    heap = [(0.0, 0, lo, hi)]  # (distance from the start in U/U0, tie-break, cell)
    tick = 1
    bad = []
    cells = 0
    stop = None  # the nearest distance at which a cell could not be decided
    while heap:
        if cells >= max_cells:
            stop = heap[0][0] if stop is None else min(stop, heap[0][0])
            break
        take = [heapq.heappop(heap) for _ in range(min(batch, len(heap), max_cells - cells))]
        L = np.stack([t[2] for t in take], axis=1)
        H = np.stack([t[3] for t in take], axis=1)
        b, centre_hi, score = _bound(pc, L, H)
        cells += L.shape[1]
        open_ = ~np.all(b[0] > 0, axis=0)
        # a condition rigorously negative at an open cell's centre: an unstable vehicle
        neg = open_ & np.any(centre_hi < 0, axis=0)
        tiny = open_ & ~neg & np.all(H - L <= min_width * np.maximum(1.0, np.abs(L)), axis=0)
        for j in np.nonzero(neg | tiny)[0]:
            dist = (L[0, j] - start) if side > 0 else (start - H[0, j])
            stop = dist if stop is None else min(stop, dist)
        if np.any(neg):
            bad.append(0.5 * (L[:, neg] + H[:, neg]))
        split = open_ & ~neg & ~tiny
        for j in np.nonzero(split)[0]:
            dist = (L[0, j] - start) if side > 0 else (start - H[0, j])
            if stop is not None and dist >= stop:
                continue  # beyond a cell that failed: not needed
            k = int(np.argmax(score[:, j]))
            mid = 0.5 * (L[k, j] + H[k, j])
            a_hi, b_lo = H[:, j].copy(), L[:, j].copy()
            a_hi[k] = mid
            b_lo[k] = mid
            for cl, ch in ((L[:, j], a_hi), (b_lo, H[:, j])):
                dd = (cl[0] - start) if side > 0 else (start - ch[0])
                heapq.heappush(heap, (max(dd, 0.0), tick, cl, ch))
                tick += 1
        if stop is not None:  # drop what lies beyond the nearest failure
            heap = [t for t in heap if t[0] < stop]
            heapq.heapify(heap)
    extent = hi[0] - lo[0]
    reach = extent if stop is None else min(stop, extent)
    proven_to = start + reach if side > 0 else start - reach
    return Search(proven_to=float(proven_to), complete=stop is None and not bad,
                  counterexamples=np.concatenate(bad, axis=1) if bad else np.zeros((d, 0)), cells=cells)
