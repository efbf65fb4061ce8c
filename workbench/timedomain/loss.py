"""The paper's Fig. 14 shading: dynamic loss of stability on the map (issue 9).

On a grid of (U/U0, T_C'), every cell where the closed loop is linearly stable (all
four eigenvalues in the left half-plane: a direct test) gets a simulation of the
standard disturbance, a heave velocity of 0.03 m/s; a cell whose run is not rejected
(it departs, or is captured by a cycle, instead of returning to level flight) is
"dynamically lost": linearly stable, yet not safe.  All runs are one ensemble per step
size (:mod:`.ensemble`); rejection is judged as in :mod:`.tolerance` (against the
slowest linear mode of each cell).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.model.design import Design
from workbench.model.dynamics import reduced_model
from workbench.model.family import family_gains_at
from workbench.model.plant import closed_loop_matrix
from workbench.numerics.ensemble import integrate_ensemble, step_for

__all__ = ["DynamicLoss", "dynamic_loss", "STANDARD_HEAVE_DISTURBANCE"]

from workbench.constants import SIMULATION_DURATION, STANDARD_HEAVE_DISTURBANCE  # m/s, the seed paper's


@dataclass(frozen=True)
class DynamicLoss:
    """status (nT, nu): 0 linearly unstable, 1 stable and the disturbance rejected,
    2 stable but the disturbance not rejected (dynamic loss)."""

    design: Design
    u_ratio: np.ndarray
    T_C: np.ndarray
    status: np.ndarray
    disturbance_w: float
    duration: float

    @property
    def lost(self) -> np.ndarray:
        return self.status == 2

    def to_dict(self) -> dict:
        return {"u_ratio": self.u_ratio.tolist(), "T_C": self.T_C.tolist(),
                "not_rejected": self.lost.tolist(), "linearly_stable": (self.status > 0).tolist(),
                "disturbance_w": self.disturbance_w, "duration": self.duration,
                "units": "u_ratio U/U0; T_C dimensionless T_C'; disturbance_w m/s; duration s"}

    def text(self) -> str:
        """How much of the linearly stable map does not reject the disturbance."""
        stable = int(np.sum(self.status > 0))
        lost = int(np.sum(self.lost))
        share = f"{100 * lost / stable:.1f} %" if stable else "-"
        return (f"{self.design.name}: the {self.disturbance_w:g} m/s heave disturbance over {len(self.T_C)} x "
                f"{len(self.u_ratio)} cells ({self.duration:g} s runs): {stable} linearly stable, {lost} of them "
                f"({share}) do not reject it")

    def plot(self, ax=None):
        """Unstable, rejected and not rejected cells over (U/U0, T_C') (a ResultPlot)."""
        from workbench.presentation import plots

        return plots.ResultPlot.of(plots.plot_dynamic_loss(self, ax=ax))


def dynamic_loss(design: Design, *, n_u: int = 48, n_T: int = 30, duration: float = SIMULATION_DURATION,
                 disturbance_w: float = STANDARD_HEAVE_DISTURBANCE, u_ratio_range=None,
                 T_C_range=None, progress=None) -> DynamicLoss:
    """Where the standard heave disturbance is not rejected although the loop is linearly stable.

    On an n_T x n_u grid of the design's map window, every linearly stable cell is
    simulated (all at once, :func:`workbench.numerics.ensemble.integrate_ensemble`).

    Parameters
    ----------
    design : Design
        The design (its gain family gives the rows).
    n_u : int
        Speeds U/U0 of the grid.
    n_T : int
        T_C' levels of the grid.
    duration : float
        Length of each run (s).
    disturbance_w : float
        The initial heave velocity (m/s).
    u_ratio_range, T_C_range : (float, float), optional
        The window (default the design's map window).
    progress : workbench.progress.Progress, optional
        Told of each ensemble.

    Returns
    -------
    DynamicLoss
        The status of every cell: 0 linearly unstable, 1 stable and the disturbance
        rejected, 2 stable but not rejected (the dynamic loss of stability).
    """
    from workbench.model.vectorfield import dive_plane_field

    model = reduced_model(design)
    ulo, uhi = u_ratio_range or design.u_ratio_range
    tlo, thi = T_C_range or design.T_C_range
    u = np.linspace(ulo, uhi, n_u)
    T = np.linspace(tlo, thi, n_T)
    K = family_gains_at(design, T[:, None], u[None, :])  # (nT, nu, n): a schedule's at each cell's speed
    ev = np.linalg.eigvals(closed_loop_matrix(model, K, u[None, :] * design.U0))
    stable = np.max(ev.real, axis=-1) < 0
    status = np.zeros((n_T, n_u), dtype=np.int8)
    it, iu = np.nonzero(stable)
    if len(it):
        e = ev[it, iu]
        sigma = -np.max(e.real, axis=-1)
        dt = step_for(e)
        bins = np.floor(np.log2(dt))  # one ensemble per power-of-two step
        field = dive_plane_field(design, K=K[0, 0], rate="exact")
        if progress is not None:
            progress.begin(len(np.unique(bins)), "disturbance runs")
        for b in np.unique(bins):
            sel = np.nonzero(bins == b)[0]
            X0 = np.zeros((field.n, len(sel)))
            X0[1] = disturbance_w
            r = integrate_ensemble(field, X0, u[iu[sel]], duration, dt=float(2.0 ** b), K=K[it[sel], iu[sel]].T)
            back = r.returned(sigma[sel])
            status[it[sel], iu[sel]] = np.where(back, 1, 2)
            if progress is not None:
                progress.step(f"{len(sel)} runs at step {2.0 ** b:g} s")
    return DynamicLoss(design=design, u_ratio=u, T_C=T, status=status, disturbance_w=disturbance_w,
                       duration=duration)
