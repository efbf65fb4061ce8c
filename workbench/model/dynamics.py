"""Equations of motion in the vertical plane: reduced coefficients of eqns (6)-(8).

Newton's equations (1)-(2) in body axes, with the vehicle neutrally buoyant (W = B)
and forward speed U held constant, are solved for (w_dot, q_dot) through the
constant mass matrix

    [ m - Z_wdot          -(m x_G + Z_qdot) ] [w_dot]   [Z]
    [ -(m x_G + M_wdot)    I_y - M_qdot     ] [q_dot] = [M]

whose determinant is D_v.  This gives the reduced coefficients a_ij, b_ij and c_i of
eqns (6)-(8), dimensional SI: a_11, a_21 [1/m] multiply U w; a_12, a_22 [1, 1/m]
multiply U q; a_13, a_23 [1/s^2 per m] multiply z_GB sin(theta); b_ij [1/m per rad]
multiply U^2 delta.  rho cancels; g does not.

The moment of a force Z acting at body station x is M = -x Z (x forward, z down).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

from workbench._checks import checked, flag, is_design
from workbench.errors import InputError
from workbench.model.design import Design
from workbench.model.observer import ObserverGain

__all__ = ["ReducedModel", "reduced_model"]


@dataclass(frozen=True)
class ReducedModel:
    """Dimensional reduced coefficients of eqns (6)-(8) and (13) for one design.

    Attributes
    ----------
    a11, a12, a13, a21, a22, a23 : float
        Eqns (6)-(7); see the module docstring for units.
    b11, b12, b21, b22 : float
        Stern (b_i1) and bow (b_i2) plane coefficients, including ``plane_scale``.
    b1, b2 : float
        Combined plane coefficients b_i = b_i1 + alpha b_i2 (eqn 13).
    c11, c12, c21, c22 : float
        Coefficients of the z_G terms: c_1 = c11 q^2 + c12 w q, c_2 = c21 w q + c22 q^2.
    z_GB, U0, L : float
        Metacentric height (m), nominal speed (m/s), vehicle length (m).
    m, I_y, x_G, z_G, D_v : float
        Mass (kg), inertia (kg m^2), centre of gravity (m), mass-matrix determinant.
    mZ, IM, mxZ, mxM : float
        Mass-matrix entries m - Z_wdot, I_y - M_qdot, m x_G + Z_qdot, m x_G + M_wdot.
    Z_w, Z_q, M_w, M_q : float
        Dimensional derivatives multiplying U w and U q (N s/m, N s, N s, N m s).
    Z_delta, M_delta : float
        Combined plane derivatives Z_ds + alpha Z_db, M_ds + alpha M_db, including
        ``plane_scale`` (N s^2/m^2 and N s^2/m per rad; they multiply U^2 delta).
    W, x_GB : float
        Weight = buoyancy (N) and trim offset x_G - x_B (m).
    T_a : float
        The plane servo's lag (s): delta' = (delta_c - delta) / T_a; 0 when the planes
        follow the command at once.  With T_a > 0 the plane angle is a state of the loop
        (:func:`workbench.model.plant.closed_loop_matrix`,
        :func:`workbench.linear.charpoly.charpoly_basis`).
    observer : ObserverGain or None
        The state observer the autopilot feeds back (``[observer]``), designed on this
        plant at U0; None when all four states are fed back.  With one the loop's last
        four states are the estimates (:mod:`workbench.model.observer`).
    """

    a11: float
    a12: float
    a13: float
    a21: float
    a22: float
    a23: float
    b11: float
    b12: float
    b21: float
    b22: float
    b1: float
    b2: float
    c11: float
    c12: float
    c21: float
    c22: float
    z_GB: float
    U0: float
    L: float
    m: float
    I_y: float
    x_G: float
    z_G: float
    D_v: float
    mZ: float
    IM: float
    mxZ: float
    mxM: float
    Z_w: float = 0.0
    Z_q: float = 0.0
    M_w: float = 0.0
    M_q: float = 0.0
    Z_delta: float = 0.0
    M_delta: float = 0.0
    W: float = 0.0
    x_GB: float = 0.0
    T_a: float = 0.0
    observer: ObserverGain | None = None

    def solve_accelerations(self, Z, M):
        """(w_dot, q_dot) from heave force Z and pitch moment M (N, N m), any shapes."""
        return ((self.IM * Z + self.mxZ * M) / self.D_v,
                (self.mxM * Z + self.mZ * M) / self.D_v)

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


@checked(design=is_design, allow_trim=flag)
def reduced_model(design: Design, *, allow_trim: bool = False) -> ReducedModel:
    """Reduced coefficients of ``design`` (eqns 6-8 and 13).

    Parameters
    ----------
    design : Design
        The design: its vehicle's coefficients, z_GB, alpha, plane_scale and delta_sat.
    allow_trim : bool
        Accept x_GB != 0.  The linear analysis about x = 0 (maps, exact crossings) is
        only valid for the level case; the trimmed case (Section 5.3) goes through
        :mod:`workbench.linear.trim`, which linearises about the pitched equilibrium.

    Returns
    -------
    ReducedModel
        The coefficients a_ij, b_ij, c_i of the plant and the vehicle's length L (m).

    Raises
    ------
    InputError
        If ``x_GB != 0`` and ``allow_trim`` is False.
    """
    v = design.vehicle
    if design.x_GB != 0.0 and not allow_trim:
        raise InputError("x_GB != 0 trims the vehicle at a pitch angle: the level-flight analysis "
                         "does not apply; use 'workbench study trim' (Section 5.3)",
                         source=design.source_of("x_GB"),
                         key="x_GB", value=design.x_GB)
    h, L = v.half_rho, v.L
    m, I_y = v.m, v.I_y
    x_G = v.x_B + design.x_GB
    z_G = v.z_B + design.z_GB
    W = m * v.g
    s = design.plane_scale
    Z_wdot, Z_qdot = v.Z_wdot * h * L**3, v.Z_qdot * h * L**4
    M_wdot, M_qdot = v.M_wdot * h * L**4, v.M_qdot * h * L**5
    Z_w, Z_q = v.Z_w * h * L**2, v.Z_q * h * L**3
    M_w, M_q = v.M_w * h * L**3, v.M_q * h * L**4
    Z_ds, M_ds = s * v.Z_ds * h * L**2, s * v.M_ds * h * L**3
    Z_db, M_db = s * v.Z_db * h * L**2, s * v.M_db * h * L**3

    mZ, IM = m - Z_wdot, I_y - M_qdot
    mxZ, mxM = m * x_G + Z_qdot, m * x_G + M_wdot
    D_v = mZ * IM - mxZ * mxM
    a11 = (IM * Z_w + mxZ * M_w) / D_v
    a12 = (IM * (m + Z_q) + mxZ * (M_q - m * x_G)) / D_v
    a13 = -mxZ * W / D_v
    a21 = (mZ * M_w + mxM * Z_w) / D_v
    a22 = (mZ * (M_q - m * x_G) + mxM * (m + Z_q)) / D_v
    a23 = -mZ * W / D_v
    b11 = (IM * Z_ds + mxZ * M_ds) / D_v
    b12 = (IM * Z_db + mxZ * M_db) / D_v
    b21 = (mZ * M_ds + mxM * Z_ds) / D_v
    b22 = (mZ * M_db + mxM * Z_db) / D_v
    c11 = IM * m * z_G / D_v
    c12 = -mxZ * m * z_G / D_v
    c21 = -mZ * m * z_G / D_v
    c22 = mxM * m * z_G / D_v
    a = design.alpha
    model = ReducedModel(a11=a11, a12=a12, a13=a13, a21=a21, a22=a22, a23=a23,
                        b11=b11, b12=b12, b21=b21, b22=b22, b1=b11 + a * b12, b2=b21 + a * b22,
                        c11=c11, c12=c12, c21=c21, c22=c22, z_GB=design.z_GB, U0=design.U0,
                        L=L, m=m, I_y=I_y, x_G=x_G, z_G=z_G, D_v=D_v, mZ=mZ, IM=IM,
                        mxZ=mxZ, mxM=mxM, Z_w=Z_w, Z_q=Z_q, M_w=M_w, M_q=M_q,
                        Z_delta=Z_ds + a * Z_db, M_delta=M_ds + a * M_db, W=W, x_GB=design.x_GB,
                        T_a=design.T_a)
    if design.observer is None:
        return model
    from workbench.model.observer import design_observer
    from workbench.model.plant import plant_parts

    A0, A1, b = plant_parts(model)
    U0 = design.U0
    gain = design_observer(design.observer, A0 + U0 * A1, (U0**2 * b)[:, None], source=design.source_of("observer"))
    return replace(model, observer=gain)
