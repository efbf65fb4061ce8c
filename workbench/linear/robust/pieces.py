"""The robustness proof's loop piece by piece along U/U0: one pencil for fixed gains,
one per piece of a gain schedule (the gains affine in U/U0 there, so each pencil stays
polynomial in U/U0 and the multipliers)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.linear.robust.bound import Search, branch_and_bound
from workbench.linear.robust.pencil import Pencil, max_real_eigenvalue, pencil

__all__ = ["PencilPieces", "pencil_pieces"]


@dataclass(frozen=True)
class PencilPieces:
    """Pencils over adjoining pieces of U/U0.

    Attributes
    ----------
    edges : tuple of float
        The pieces' ends, increasing: -inf first and inf last.
    pencils : tuple of Pencil
        One per piece.
    """

    edges: tuple
    pencils: tuple

    @property
    def names(self) -> tuple:
        return self.pencils[0].names

    def at(self, u: float) -> Pencil:
        """The pencil of the piece holding U/U0 = u (the lower piece at a knot, where
        the two agree)."""
        k = int(np.searchsorted(np.asarray(self.edges[1:-1]), u, side="left"))
        return self.pencils[k]

    def max_real_eigenvalue(self, u, mu) -> np.ndarray:
        """:func:`~workbench.linear.robust.pencil.max_real_eigenvalue`, each point on its
        piece's pencil.

        Parameters
        ----------
        u : array_like, shape (m,)
            U/U0.
        mu : array_like, shape (d, m)
            The multipliers.

        Returns
        -------
        numpy.ndarray, shape (m,)
            The largest real part (1/s) at each point.
        """
        u = np.asarray(u, dtype=float)
        mu = np.asarray(mu, dtype=float)
        k = np.searchsorted(np.asarray(self.edges[1:-1]), u, side="left")
        out = np.empty(len(u))
        for j in np.unique(k):
            sel = k == j
            out[sel] = max_real_eigenvalue(self.pencils[j], u[sel], mu[:, sel])
        return out

    def prove(self, lo, hi, *, side: int = 1, max_cells: int = 200_000) -> Search:
        """:func:`~workbench.linear.robust.bound.branch_and_bound` over the region, piece
        after piece from its starting end; it stops at the first piece not proven whole.

        Parameters
        ----------
        lo, hi : array_like, shape (1 + d,)
            The region: U/U0 first, then the multipliers.
        side : int
            +1: from ``lo[0]`` upward; -1: from ``hi[0]`` downward.
        max_cells : int
            The budget over all pieces.

        Returns
        -------
        Search
        """
        lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        e = np.asarray(self.edges)
        order = range(len(self.pencils)) if side > 0 else range(len(self.pencils) - 1, -1, -1)
        cells, bad = 0, []
        reached = lo[0] if side > 0 else hi[0]
        for k in order:
            a, b = max(lo[0], e[k]), min(hi[0], e[k + 1])
            if not a < b and not (a == b == lo[0] == hi[0]):
                continue
            L, H = lo.copy(), hi.copy()
            L[0], H[0] = a, b
            s = branch_and_bound(self.pencils[k], L, H, side=side, max_cells=max(max_cells - cells, 1))
            cells += s.cells
            if s.counterexamples.shape[1]:
                bad.append(s.counterexamples)
            reached = s.proven_to
            if not s.complete:
                return Search(proven_to=reached, complete=False, counterexamples=_cat(bad, len(lo)), cells=cells)
            if a == b:
                break
        return Search(proven_to=float(hi[0] if side > 0 else lo[0]), complete=True,
                      counterexamples=_cat(bad, len(lo)), cells=cells)


def _cat(bad: list, d: int) -> np.ndarray:
    return np.concatenate(bad, axis=1) if bad else np.zeros((d, 0))


def pencil_pieces(loop, names, *, decay: float = 0.0, decay_per_u: bool = False) -> PencilPieces:
    """The pencils of a loop: one for fixed gains, one per piece of its schedule.

    Parameters
    ----------
    loop : Loop
        The closed loop (:class:`~workbench.model.loop.Loop`).
    names : sequence of str
        The band names whose multipliers are variables.
    decay, decay_per_u
        As :func:`~workbench.linear.robust.pencil.pencil`.

    Returns
    -------
    PencilPieces
    """
    d = loop.design
    if loop.schedule is None:
        return PencilPieces(edges=(-np.inf, np.inf),
                            pencils=(pencil(d, names, loop.gains, decay=decay, decay_per_u=decay_per_u),))
    ps = loop.schedule.pieces()
    return PencilPieces(edges=(ps[0].lo, *(p.hi for p in ps)),
                        pencils=tuple(pencil(d, names, p.K0, K1=p.K1, decay=decay, decay_per_u=decay_per_u)
                                      for p in ps))
