"""A design's gain family over T_C' at each speed: the rows of a map, for fixed gains
(:func:`~workbench.model.control_law.family_gains`, one row per T_C') and for a gain
schedule, whose gains depend on U/U0 as well (the knots' family,
:meth:`~workbench.model.controllers.Scheduled.knot_family`)."""

from __future__ import annotations

import numpy as np

from workbench.model.control_law import family_gains

__all__ = ["family_gains_at", "family_pieces"]


def family_gains_at(design, T_C_levels, u_ratio) -> np.ndarray:
    """The gains of the design's family at pairs (T_C', U/U0): what a map's point flies.

    Fixed gains do not depend on the speed (:func:`family_gains`); a schedule's family
    is linear in U/U0 between its knots
    (:meth:`~workbench.model.controllers.Scheduled.knot_family`).

    Parameters
    ----------
    design : Design
        The design.
    T_C_levels : array_like of float
        T_C' (dimensionless).
    u_ratio : array_like of float
        U/U0, broadcast against ``T_C_levels``.

    Returns
    -------
    numpy.ndarray, shape broadcast(T_C_levels, u_ratio).shape + (n_states,)
        Gains (SI, delta = -K x).
    """
    from workbench.model.dynamics import reduced_model

    T, u = np.broadcast_arrays(np.asarray(T_C_levels, dtype=float), np.asarray(u_ratio, dtype=float))
    levels, where = np.unique(T.ravel(), return_inverse=True)
    sched = design.gain_schedule
    if sched is None:
        return family_gains(design, levels)[where].reshape(T.shape + (design.n_gains,))
    knots = np.asarray(sched.u_ratio)
    Kk = sched.knot_family(reduced_model(design), design.U0, design.T_C, levels)  # (levels, knots, n)
    uu = np.clip(u.ravel(), knots[0], knots[-1])
    j = np.clip(np.searchsorted(knots, uu, side="right") - 1, 0, len(knots) - 2)
    w = ((uu - knots[j]) / (knots[j + 1] - knots[j]))[:, None]
    K = (1.0 - w) * Kk[where, j] + w * Kk[where, j + 1]
    return K.reshape(T.shape + (design.n_gains,))


def family_pieces(design, T_C_levels) -> list[tuple[float, float, np.ndarray, np.ndarray]]:
    """The design's family over T_C' as pieces in U/U0 on which the gains are affine:
    K(u) = K0 + u K1 for lo <= u <= hi.

    Parameters
    ----------
    design : Design
        The design.
    T_C_levels : array_like of float
        T_C' (dimensionless).

    Returns
    -------
    list of (lo, hi, K0, K1)
        lo, hi in U/U0 (-inf / inf at the outer ends); K0, K1 of shape (levels, n_states)
        in SI and SI per unit U/U0.  One piece, K1 = 0, for fixed gains.
    """
    from workbench.model.dynamics import reduced_model

    T = np.atleast_1d(np.asarray(T_C_levels, dtype=float))
    sched = design.gain_schedule
    if sched is None:
        K = family_gains(design, T)
        return [(-np.inf, np.inf, K, np.zeros_like(K))]
    from workbench.model.controllers.scheduled import affine_pieces

    return affine_pieces(sched.u_ratio, sched.knot_family(reduced_model(design), design.U0, design.T_C, T))
