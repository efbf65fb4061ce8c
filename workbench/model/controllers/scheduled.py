"""Gains scheduled on speed: K given at knots of U/U0, linear in U/U0 between them.

A scheduled autopilot flies K(u) with u = U/U0: the gains given at each knot u_k,
linear between neighbouring knots and constant outside the first and last.  On each
piece K(u) = K0 + u K1 is affine in u, so the closed-loop characteristic polynomial
stays polynomial in u there (one degree higher than with fixed gains) and the exact
core (crossings, verified intervals, the robustness proof) covers it piece by piece.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Any, ClassVar

import numpy as np

from workbench.errors import InputError
from workbench.model.controllers.base import sorted_eigenvalues
from workbench.model.controllers.explicit import _provenance, gain_row
from workbench.model.vehicles._toml import as_float

__all__ = ["Scheduled", "GainPiece", "affine_pieces"]

#: The most knots a schedule may have.
MAX_KNOTS = 64


def affine_pieces(knots, K: np.ndarray) -> list[tuple[float, float, np.ndarray, np.ndarray]]:
    """The pieces K0 + u K1 of gains given at knots, linear between them and constant
    outside (for one schedule, or for each level of a family at once).

    Parameters
    ----------
    knots : sequence of float
        U/U0, increasing.
    K : numpy.ndarray, shape (..., len(knots), n)
        The gains at the knots (SI).

    Returns
    -------
    list of (lo, hi, K0, K1)
        In increasing u, the first from -inf, the last to inf; K0, K1 of shape (..., n).
    """
    knots = np.asarray(knots, dtype=float)
    K = np.asarray(K, dtype=float)
    first, last = K[..., 0, :], K[..., -1, :]
    out = [(-np.inf, float(knots[0]), first, np.zeros_like(first))]
    for i in range(len(knots) - 1):
        slope = (K[..., i + 1, :] - K[..., i, :]) / (knots[i + 1] - knots[i])
        out.append((float(knots[i]), float(knots[i + 1]), K[..., i, :] - knots[i] * slope, slope))
    out.append((float(knots[-1]), np.inf, last, np.zeros_like(last)))
    return [p for p in out if p[1] > p[0]]


@lru_cache(maxsize=64)
def _knot_polynomials(u_ratio: tuple, K: tuple, model, U0: float) -> tuple:
    """The closed loop's characteristic polynomial at each knot's speed with that knot's
    gains (one per knot, highest power first): what a map's every level rescales, so
    computed once per schedule and plant."""
    from workbench.model.plant import closed_loop_matrix

    out = []
    for u, k in zip(u_ratio, K, strict=True):
        c = np.real(np.poly(np.linalg.eigvals(closed_loop_matrix(model, np.asarray(k, dtype=float), u * U0))))
        c.setflags(write=False)
        out.append(c)
    return tuple(out)


@dataclass(frozen=True)
class GainPiece:
    """One piece of a schedule: K(u) = K0 + u K1 for lo <= u <= hi (u = U/U0).

    Attributes
    ----------
    lo, hi : float
        The piece's ends (U/U0; -inf / inf outside the first / last knot).
    K0, K1 : numpy.ndarray
        Gains (SI) and their slope per unit U/U0.
    """

    lo: float
    hi: float
    K0: np.ndarray
    K1: np.ndarray


@dataclass(frozen=True)
class Scheduled:
    """Gains scheduled on the speed ratio, delta = -K(U/U0) x (SI).

    Attributes
    ----------
    u_ratio : tuple of float
        The knots (U/U0), increasing.
    K : tuple of tuple of float
        The gains at each knot (4 per knot, or 5 with integral action on depth).
    provenance : tuple of (str, value)
        ``[controller.provenance]``: where the schedule came from (written by
        ``workbench optimize --schedule --save``).

    A schedule of one knot is fixed gains.  The map's rows are the knots' family over
    T_C' (:meth:`knot_family`); an analysis that needs one row of gains for every speed
    (a sweep's nominal gains) refuses a schedule of several knots in one line rather
    than fly its gains at U0.
    """

    u_ratio: tuple
    K: tuple
    provenance: tuple = ()

    TYPE: ClassVar[str] = "scheduled"
    KEYS: ClassVar[dict] = {
        "u_ratio": ("U/U0", "--", f"1 to {MAX_KNOTS} increasing knots in (0, 10]",
                    "scheduled: the speeds at which the gains K are given"),
        "K": ("SI", "--", "scheduled: one row of 4 (or 5) gains per knot",
              "scheduled: the gains at each knot, linear in U/U0 between knots"),
        "provenance": ("--", "--", "the same keys", "where a schedule came from (optimize --schedule --save)"),
    }

    @property
    def n_states(self) -> int:
        return len(self.K[0])

    @property
    def fixed(self) -> bool:
        """True for a schedule of one knot: fixed gains."""
        return len(self.u_ratio) == 1

    @classmethod
    def from_table(cls, ctl: dict, *, source: str, src, delta_sat: float) -> Scheduled:
        """The schedule of a ``[controller]`` table whose keys were checked."""
        for key in ("u_ratio", "K"):
            if key not in ctl:
                raise InputError("a scheduled controller needs u_ratio = [knots] and K = [[gains at each knot]]",
                                 source=source, key=f"controller.{key}")
        usrc, ksrc = src("controller.u_ratio"), src("controller.K")
        raw_u, raw_K = ctl["u_ratio"], ctl["K"]
        if not isinstance(raw_u, list) or not 1 <= len(raw_u) <= MAX_KNOTS:
            raise InputError(f"must be a list of 1 to {MAX_KNOTS} speeds (U/U0)", source=usrc,
                             key="controller.u_ratio", value=raw_u)
        u = tuple(as_float(v, source=usrc, key="controller.u_ratio") for v in raw_u)
        if any(not 0.0 < x <= 10.0 for x in u) or any(b <= a for a, b in zip(u, u[1:], strict=False)):
            raise InputError("knots must be increasing and in (0, 10] (U/U0)", source=usrc,
                             key="controller.u_ratio", value=raw_u)
        if not isinstance(raw_K, list) or len(raw_K) != len(u):
            raise InputError(f"must be a list of {len(u)} gain rows, one per knot of u_ratio", source=ksrc,
                             key="controller.K", value=raw_K)
        first = len(raw_K[0]) if isinstance(raw_K[0], list) and len(raw_K[0]) in (4, 5) else 4
        rows = [gain_row(row, sizes=(first,), source=ksrc,
                         shape=f"a row of {first} gains [theta, w, q, z{', z_I' if first == 5 else ''}] (4, or 5 "
                               "with z_I, the same number in every row)") for row in raw_K]
        return cls(u_ratio=u, K=tuple(rows), provenance=_provenance(ctl.get("provenance"),
                                                                     src=src("controller.provenance")))

    # ------------------------------------------------------------------------------
    # the schedule itself

    def gains_at_u(self, u) -> np.ndarray:
        """K(u) (SI) at each speed ratio.

        Parameters
        ----------
        u : float or array_like
            U/U0.

        Returns
        -------
        numpy.ndarray
            Shape u.shape + (n_states,).
        """
        knots = np.asarray(self.u_ratio)
        K = np.asarray(self.K, dtype=float)
        uu = np.asarray(u, dtype=float)
        return np.stack([np.interp(uu, knots, K[:, j]) for j in range(K.shape[1])], axis=-1)

    def pieces(self) -> tuple[GainPiece, ...]:
        """The affine pieces K0 + u K1 between the knots (constant ones outside).

        Returns
        -------
        tuple of GainPiece
            In increasing u; the first starts at -inf, the last ends at inf.
        """
        return tuple(GainPiece(*p) for p in affine_pieces(self.u_ratio, np.asarray(self.K, dtype=float)))

    # ------------------------------------------------------------------------------
    # the controller protocol

    def _refuse(self, what: str):
        raise InputError(f"the controller is scheduled on speed ({len(self.u_ratio)} knots) and {what} needs "
                         "fixed gains (one row K for every speed)", key="controller.type", value=self.TYPE)

    def gains(self, model, U0: float, T_C: float) -> np.ndarray:
        if not self.fixed:
            self._refuse("this analysis")
        return np.array(self.K[0], dtype=float)

    def gains_at(self, model, U0: float, T_C: float, T_C_other: float) -> np.ndarray:
        self._refuse("design_gains at another T_C' (a schedule's member there is a schedule: Loop.of(design, T_C))")

    def family(self, model, U0: float, T_C: float, T_C_levels) -> np.ndarray:
        if not self.fixed:
            self._refuse("one row of gains per T_C' (the map takes the knots' family, knot_family)")
        from workbench.model.controllers.explicit import Explicit

        return Explicit(K=tuple(self.K[0])).family(model, U0, T_C, T_C_levels)

    def knot_family(self, model, U0: float, T_C: float, T_C_levels) -> np.ndarray:
        """The schedule's family over T_C': the gains at each knot for each level.

        At knot u_k the closed loop's poles p_i (at U = u_k U0, with the knot's gains) are
        scaled in time, p_i T_C / T_C', and placed there again (Ackermann at u_k U0); the
        gains stay linear in U/U0 between the knots.  The family passes through the
        schedule itself at the design's own T_C'.  A schedule of one knot is fixed gains:
        its family is theirs (:meth:`Explicit.family`).

        Parameters
        ----------
        model : ReducedModel
            The plant.
        U0 : float
            Design speed (m/s).
        T_C : float
            The design's own T_C' (dimensionless).
        T_C_levels : array_like of float
            The levels (T_C', dimensionless).

        Returns
        -------
        numpy.ndarray, shape (levels, knots, n_states)
            Gains (SI) at each knot of each level's schedule.
        """
        from workbench.model.control_law import ackermann_rows

        T = np.atleast_1d(np.asarray(T_C_levels, dtype=float))
        if self.fixed:
            return self.family(model, U0, T_C, T)[:, None, :]
        n = self.n_states
        powers = (T_C / T)[:, None] ** np.arange(n + 1)  # the coefficient of s^(n-k) scales by r^k
        out = np.empty((len(T), len(self.u_ratio), n))
        for k, (u, c) in enumerate(zip(self.u_ratio, _knot_polynomials(self.u_ratio, self.K, model, float(U0)),
                                       strict=True)):
            out[:, k, :] = (c[None, :] * powers) @ ackermann_rows(model, u * U0, n)[::-1]
        return out

    def nominal_poles(self, model, U0: float, T_C: float) -> np.ndarray:
        from workbench.model.plant import closed_loop_matrix

        return sorted_eigenvalues(np.linalg.eigvals(closed_loop_matrix(model, self.gains_at_u(1.0), U0)))

    def table(self) -> dict[str, Any]:
        ctl: dict[str, Any] = {"type": self.TYPE, "u_ratio": [float(x) for x in self.u_ratio],
                               "K": [[float(k) for k in row] for row in self.K]}
        if self.provenance:
            ctl["provenance"] = {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.provenance}
        return ctl

    def to_dict(self) -> dict[str, Any]:
        d = self.table()
        return {"type": self.TYPE, "u_ratio": d["u_ratio"], "K": d["K"],
                **({"provenance": d["provenance"]} if "provenance" in d else {})}

    def text(self) -> str:
        u = self.u_ratio
        return f"scheduled on speed, {len(u)} knots at U/U0 {u[0]:g}-{u[-1]:g}"
