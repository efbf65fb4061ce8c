"""The closed loop a linear analysis works on, built once: a design, its reduced model
(eqns 6-8 and 13) and the gains the planes are driven with (delta = -K x).

Every linear analysis (crossings, eigenvalues, normal forms, the closed loop's state
space, the vector field, a simulation) takes either a design with the optional ``T_C``
(a member of the design's controller family) and ``K`` (explicit gains), or a
:class:`Loop`.  A caller that runs several analyses on the same gains builds the loop
once and passes it on::

    lp = Loop.of(design)             # the design's own gains
    cs = find_crossings(lp)
    sweep = eigen_sweep(lp)
    lp.at(6.0)                       # the gains at T_C' = 6 (same model)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.model.design import Design
from workbench.model.dynamics import ReducedModel, reduced_model

__all__ = ["Loop", "as_loop", "family_member"]


@dataclass(frozen=True, eq=False)
class Loop:
    """A design, its reduced model and the gains of its closed loop.

    Attributes
    ----------
    design : Design
        The design: its vehicle, parameters and controller.
    model : ReducedModel
        The design's reduced coefficients (built once, shared by every analysis).
    K : tuple of float
        The gains (SI, delta = -K x; theta rad, w m/s, q rad/s, z m[, z_I m s]).
    T_C : float
        The T_C' (dimensionless) the gains belong to: the design's own, or the family
        member's that :meth:`at` or ``T_C`` asked for (a label only when explicit gains
        ``K`` were given).
    schedule : Scheduled or None
        The design's gain schedule when its controller is scheduled on speed (more than
        one knot; at another ``T_C`` the member of its knots' family,
        :meth:`~workbench.model.controllers.Scheduled.knot_family`); ``K`` is then the
        gains at U0, for display, and every analysis that
        takes a schedule flies :meth:`gains_at_u`.  An analysis that takes fixed gains
        refuses such a loop (:attr:`gains`).
    """

    design: Design
    model: ReducedModel
    K: tuple
    T_C: float
    schedule: object = None

    @classmethod
    def of(cls, design: "Design | Loop", T_C: float | None = None, K=None) -> "Loop":
        """The loop of a design (or of a loop's design) with its own gains, the family
        member at ``T_C``, or the explicit gains ``K``.

        Parameters
        ----------
        design : Design or Loop
            The design; a loop is returned as it is when ``T_C`` and ``K`` are None
            (otherwise its model is reused).
        T_C : float, optional
            T_C' (dimensionless) of the design's controller family instead of its own gains.
        K : array_like, optional
            Explicit gains (SI, delta = -K x; one per state of the design).

        Returns
        -------
        Loop

        Raises
        ------
        InputError
            ``K`` does not have one gain per state, or the design is trimmed (x_GB != 0:
            the level-flight loop does not apply).
        """
        from workbench.model.control_law import checked_gains, gains_with_model
        from workbench.model.controllers import Scheduled

        if isinstance(design, Loop):
            if T_C is None and K is None:
                return design
            model, design = design.model, design.design
        else:
            model = reduced_model(design)
        c = design.controller
        if isinstance(c, Scheduled) and not c.fixed and K is None:  # explicit K: those gains, fixed
            if T_C is not None:  # the member of the knots' family (the map's row at T_C')
                from dataclasses import replace

                Kk = c.knot_family(model, design.U0, design.T_C, [T_C])[0]
                c = replace(c, K=tuple(tuple(float(k) for k in row) for row in Kk), provenance=())
            return cls(design=design, model=model, K=tuple(float(k) for k in c.gains_at_u(1.0)),
                       T_C=design.T_C if T_C is None else float(T_C), schedule=c)
        Kv = gains_with_model(design, model, T_C) if K is None else checked_gains(design, K)
        return cls(design=design, model=model, K=tuple(float(k) for k in Kv),
                   T_C=design.T_C if T_C is None else float(T_C))

    @property
    def gains(self) -> np.ndarray:
        """K as an array (SI), shape (n_states,): fixed gains.

        Raises
        ------
        InputError
            For a loop scheduled on speed (use :meth:`gains_at_u`): an analysis that asks
            for fixed gains does not take a schedule.
        """
        if self.schedule is not None:
            self.schedule._refuse("this analysis")
        return np.array(self.K)

    def gains_at_u(self, u) -> np.ndarray:
        """The gains at each speed ratio: the schedule's, or the fixed gains.

        Parameters
        ----------
        u : float or array_like
            U/U0.

        Returns
        -------
        numpy.ndarray
            Shape u.shape + (n_states,) for a schedule; the fixed gains, shape
            (n_states,), otherwise (they broadcast against u).
        """
        if self.schedule is not None:
            return self.schedule.gains_at_u(u)
        return np.array(self.K)

    def frozen(self, u: float) -> "Loop":
        """The loop with the gains fixed at their value at U/U0 = u (a frozen-speed
        analysis: normal forms, a fixed-speed simulation).

        Parameters
        ----------
        u : float
            U/U0.

        Returns
        -------
        Loop
        """
        if self.schedule is None:
            return self
        return Loop(design=self.design, model=self.model, K=tuple(float(k) for k in self.gains_at_u(float(u))),
                    T_C=self.T_C)

    @property
    def n_gains(self) -> int:
        """Gains: 4 (theta, w, q, z), or 5 with integral action (z_I)."""
        return len(self.K)

    @property
    def n_states(self) -> int:
        """States of the loop: :attr:`n_gains`, the plane angle with a servo lag, and the
        four estimates with an observer."""
        return len(self.K) + (1 if self.model.T_a > 0 else 0) + (4 if self.model.observer is not None else 0)

    def at(self, T_C: float) -> "Loop":
        """The loop at another T_C' (dimensionless), same model: the gains
        ``design_gains(design, T_C)`` (``--tc``).  For pole placement, LQR and integral
        action that is the member of the controller's family (a map's row at T_C');
        explicit gains belong to no other T_C', so pole placement there is used (see
        :class:`~workbench.model.controllers.Explicit`).

        Parameters
        ----------
        T_C : float
            T_C' of the member.

        Returns
        -------
        Loop
        """
        return Loop.of(self, T_C=T_C)

    def nominal_poles(self) -> np.ndarray:
        """The design's closed-loop poles at U0 (1/s), as
        :func:`~workbench.model.control_law.nominal_poles` (the design's own gains).

        Returns
        -------
        numpy.ndarray of complex
        """
        d = self.design
        return d.controller.nominal_poles(self.model, d.U0, d.T_C)


def as_loop(design: "Design | Loop", T_C: float | None = None, K=None) -> Loop:
    """:meth:`Loop.of`: what every analysis calls first on its (design, T_C, K).

    Parameters
    ----------
    design : Design or Loop
        The design, or a loop (returned as it is when ``T_C`` and ``K`` are None).
    T_C : float, optional
        T_C' (dimensionless) of the design's controller family.
    K : array_like, optional
        Explicit gains (SI).

    Returns
    -------
    Loop
    """
    return Loop.of(design, T_C, K)


def family_member(design: "Design", T_C: float) -> Loop:
    """The loop of a map's row: the design's gain family at T_C' (dimensionless).

    :func:`~workbench.model.control_law.family_gains` for fixed gains (explicit gains:
    their poles scaled in time, as the map draws them), the member of the knots' family
    for a schedule (:meth:`~workbench.model.controllers.Scheduled.knot_family`).

    Parameters
    ----------
    design : Design
        The design.
    T_C : float
        T_C' of the row.

    Returns
    -------
    Loop
        Its gains labelled with ``T_C``.
    """
    from dataclasses import replace

    from workbench.model.control_law import family_gains

    if design.gain_schedule is not None:
        return Loop.of(design, T_C=T_C)
    return replace(Loop.of(design, K=family_gains(design, [T_C])[0]), T_C=float(T_C))
