"""The linear plant of eqns (9)-(13) at any speed U, and the closed loop.

State x = [theta, w, q, z] (rad, m/s, rad/s, m), input delta (rad, stern planes;
bow planes alpha delta).  At speed U = u U0,

    A(U) = A0 + U A1,   B(U) = U^2 b,

with A0 holding the hydrostatic terms a_i3 z_GB and the kinematics z_dot = w,
A1 the hydrodynamic terms a_ij and z_dot = -U theta, and b = [0, b1, b2, 0].
This affine-in-U / quadratic-in-U structure is what makes the closed-loop
characteristic polynomial polynomial in U (used by :mod:`workbench.analysis`).

The closed-loop matrix A(U) - B(U) K is built here and only here.  With a plane servo
(the model's lag T_a > 0: delta' = (delta_c - delta) / T_a, delta_c = -K x) the plane
angle delta is a state of the loop, appended last:

    [x; delta]' = [[A(U), B(U)], [-K / T_a, -1 / T_a]] [x; delta].
"""

from __future__ import annotations

import numpy as np

from workbench._checks import SPEED, checked, design_or_model, finite_array, is_model, one_of, optional
from workbench.model.dynamics import ReducedModel

__all__ = ["STATE_NAMES", "with_servo", "plane_row", "loop_state_names", "feedback_indices", "observer_inputs",
           "plant_parts", "dimensionless_parts", "system_matrices", "closed_loop_matrix", "plant"]

STATE_NAMES = ("theta", "w", "q", "z")


def with_integral_state(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A four-state (A, b) with the integral of the depth error appended: z_I' = z."""
    A5, b5 = np.zeros((5, 5)), np.zeros(5)
    A5[:4, :4], b5[:4] = A, np.ravel(b)
    A5[4, 3] = 1.0
    return A5, b5


def with_servo(A: np.ndarray, B: np.ndarray, T_a: float) -> tuple[np.ndarray, np.ndarray]:
    """A plant behind a servo: the plane angle appended as a state, delta' = (delta_c -
    delta) / T_a, the input now the command delta_c.

    Parameters
    ----------
    A : numpy.ndarray, shape (..., n, n)
        The plant's state matrix (1/s).
    B : numpy.ndarray, shape (..., n, 1)
        Its input matrix, per rad of plane angle.
    T_a : float
        The servo's lag (s), > 0.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        The servo plant's A, shape (..., n + 1, n + 1), and B, shape (..., n + 1, 1), per
        rad of command.
    """
    n = A.shape[-1]
    As = np.zeros(A.shape[:-2] + (n + 1, n + 1))
    As[..., :n, :n], As[..., :n, n], As[..., n, n] = A, B[..., 0], -1.0 / T_a
    Bs = np.zeros(A.shape[:-2] + (n + 1, 1))
    Bs[..., n, 0] = 1.0 / T_a
    return As, Bs


def plant_parts(model: ReducedModel, n: int = 4) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A0, A1, b) with A(U) = A0 + U A1 and B(U) = U^2 b[:, None].

    Parameters
    ----------
    model : ReducedModel
        The plant's reduced coefficients.
    n : int
        States: 4, or 5, which appends the integral of the depth error, z_I' = z (m s):
        the plant of an autopilot with integral action on depth (its fifth gain acts on z_I).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray, numpy.ndarray)
        A0 (n, n) in 1/s, A1 (n, n) in 1/m, and b (n,): B's units divided by (m/s)^2.
    """
    if n == 5:
        A0_, A1_, b_ = plant_parts(model)
        A0, b = with_integral_state(A0_, b_)
        A1 = np.zeros((5, 5))
        A1[:4, :4] = A1_
        return A0, A1, b
    if n != 4:
        raise ValueError("the plant has 4 states (5 with the integral of the depth error)")
    A0 = np.zeros((4, 4))
    A0[0, 2] = 1.0
    A0[1, 0] = model.a13 * model.z_GB
    A0[2, 0] = model.a23 * model.z_GB
    A0[3, 1] = 1.0
    A1 = np.zeros((4, 4))
    A1[1, 1], A1[1, 2] = model.a11, model.a12
    A1[2, 1], A1[2, 2] = model.a21, model.a22
    A1[3, 0] = -1.0
    b = np.array([0.0, model.b1, model.b2, 0.0])
    return A0, A1, b


def dimensionless_parts(model: ReducedModel, U0: float | None = None):
    """The plant in dimensionless form about U0.

    States are scaled by t = (1, U0, U0/L, L) (x = diag(t) x_hat), time by L/U0, speed as
    u = U/U0.

    Parameters
    ----------
    model : ReducedModel
        The plant's reduced coefficients.
    U0 : float, optional
        Design speed (m/s); default the model's.

    Returns
    -------
    t : ndarray (4,)
        The state scales.
    A0h, A1h : ndarray (4, 4)
        A_hat(u) = A0h + u A1h.
    bh : ndarray (4, 1)
        B_hat(u) = u^2 bh.  Gains transform as K_hat = K * t.
    """
    U0 = model.U0 if U0 is None else U0
    A0, A1, b = plant_parts(model)
    t = np.array([1.0, U0, U0 / model.L, model.L])
    tau = model.L / U0
    A0h = tau * (A0 * t[None, :] / t[:, None])
    A1h = tau * U0 * (A1 * t[None, :] / t[:, None])
    bh = (tau * U0**2 * b / t)[:, None]
    return t, A0h, A1h, bh


@checked(model=is_model, U=finite_array(lo=0.0, lo_open=True, hi=250.0), n=one_of(4, 5))
def system_matrices(model: ReducedModel, U, n: int = 4):
    """A(U) and B(U) of eqns (9)-(12) of the plant at speed U.

    Parameters
    ----------
    model : ReducedModel
        The plant (:class:`~workbench.model.dynamics.ReducedModel`).
    U : float or array_like
        Speed(s) (m/s).
    n : int
        States: 4, or 5 with the integral of the depth error as a fifth state.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        A (n, n) in 1/s and B (n, 1) per rad of plane angle, stacked (m, n, n), (m, n, 1)
        for an array of speeds.
    """
    A0, A1, b = plant_parts(model, n)
    U = np.asarray(U, dtype=float)
    A = A0 + U[..., None, None] * A1
    B = (U[..., None] ** 2 * b)[..., None]
    return A, B


@checked(model=is_model, K=finite_array((4, 5)), U=finite_array(lo=0.0, lo_open=True, hi=250.0))
def closed_loop_matrix(model: ReducedModel, K, U):
    """A(U) - B(U) K (1/s) for gains ``K`` (delta = -K x) of the plant ``model``.

    Parameters
    ----------
    model : ReducedModel
        The plant (:class:`~workbench.model.dynamics.ReducedModel`).
    K : array_like, shape (..., n)
        Gains (SI), n = 4, or 5 with integral action on depth.
    U : float or array_like
        Speed(s) (m/s); broadcasts against ``K.shape[:-1]``.

    Returns
    -------
    numpy.ndarray, shape broadcast(U.shape, K.shape[:-1]) + (n, n)
        The closed-loop matrices (1/s); (n + 1, n + 1) with a servo (``model.T_a > 0``),
        the plane angle (rad) the last state.
    """
    K = np.asarray(K, dtype=float)
    A, B = system_matrices(model, U, K.shape[-1])
    if model.observer is not None:
        return _observer_loop(model, K, A, B)
    if model.T_a <= 0:
        return A - B * K[..., None, :]
    As, _ = with_servo(A, B, model.T_a)  # delta_c = -K x enters the servo's row only
    out = np.array(np.broadcast_to(As, np.broadcast_shapes(As.shape[:-2], K.shape[:-1]) + As.shape[-2:]))
    out[..., -1, :-1] = -K / model.T_a
    return out


def plane_row(model: ReducedModel, K) -> np.ndarray:
    """The row c with the plane angle delta = c x on the closed loop's state x (linear,
    before saturation): -K on the states, the servo's angle with a servo, -K on the
    estimates (and z_I) with an observer.

    Parameters
    ----------
    model : ReducedModel
        The plant (its servo and observer decide the loop's states).
    K : array_like, shape (n_gains,)
        Gains (SI).

    Returns
    -------
    numpy.ndarray, shape (n_states,)
    """
    K = np.asarray(K, dtype=float)
    ng = len(K)
    c = np.zeros(ng + (1 if model.T_a > 0 else 0) + (4 if model.observer is not None else 0))
    if model.T_a > 0:
        c[ng] = 1.0
    else:
        c[feedback_indices(model, ng)] = -K
    return c


def loop_state_names(model: ReducedModel, n_gains: int) -> list[str]:
    """The names of the loop's states, in order: theta, w, q, z[, z_I][, delta][, the
    observer's theta_hat, w_hat, q_hat, z_hat].

    Parameters
    ----------
    model : ReducedModel
        The plant (its servo and observer decide the loop's states).
    n_gains : int
        The gains: 4, or 5 with integral action.

    Returns
    -------
    list of str
    """
    from workbench.model.observer import ESTIMATE_NAMES

    return (list(STATE_NAMES) + ["z_I"][:n_gains - 4] + (["delta"] if model.T_a > 0 else [])
            + (list(ESTIMATE_NAMES) if model.observer is not None else []))


def feedback_indices(model: ReducedModel, n_gains: int) -> list[int]:
    """The places in the loop's state of the states the gains act on, in the gains' order:
    (theta, w, q, z[, z_I]) themselves, or with an observer its four estimates (after the
    plant's states and the servo's angle) and z_I.

    Parameters
    ----------
    model : ReducedModel
        The plant (its servo and observer decide the loop's states).
    n_gains : int
        The gains: 4, or 5 with integral action.

    Returns
    -------
    list of int
    """
    if model.observer is None:
        return list(range(n_gains))
    n_p = n_gains + (1 if model.T_a > 0 else 0)
    return list(range(n_p, n_p + 4)) + list(range(4, n_gains))


def observer_inputs(model: ReducedModel, n_gains: int) -> list[int]:
    """The places, among the plant's states (x, [z_I], [delta]), of the autopilot's
    inputs with an observer: the measured states, z_I (integral action), delta (a servo).

    Parameters
    ----------
    model : ReducedModel
        The plant, with an observer.
    n_gains : int
        The gains: 4, or 5 with integral action.

    Returns
    -------
    list of int
    """
    idx = list(model.observer.measured)
    if n_gains == 5:
        idx.append(4)
    if model.T_a > 0:
        idx.append(n_gains)
    return idx


def _observer_loop(model: ReducedModel, K: np.ndarray, A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """The loop with an observer (:mod:`workbench.model.observer`): states (x, [z_I],
    [delta], x_hat), [[Ap - Bp D_K S, -Bp C_K], [B_K S, A_K]] with S picking the
    autopilot's inputs from the plant's states."""
    from workbench.model.observer import controller_blocks

    servo = model.T_a > 0
    Ap, Bp = with_servo(A, B, model.T_a) if servo else (A, B)
    A_K, B_K, C_K, D_K = controller_blocks(model.observer, K, servo=servo)
    n_p = Ap.shape[-1]
    S = np.eye(n_p)[observer_inputs(model, K.shape[-1])]  # (r, n_p)
    lead = np.broadcast_shapes(Ap.shape[:-2], K.shape[:-1])
    out = np.zeros(lead + (n_p + 4, n_p + 4))
    out[..., :n_p, :n_p] = Ap - Bp @ (D_K[..., None, :] @ S)
    out[..., :n_p, n_p:] = -Bp @ C_K[..., None, :]
    out[..., n_p:, :n_p] = B_K @ S
    out[..., n_p:, n_p:] = A_K
    return out


@checked(model_or_design=design_or_model, U=optional(SPEED), n=optional(one_of(4, 5)))
def plant(model_or_design, U: float | None = None, *, n: int | None = None):
    """A python-control :class:`control.StateSpace` of eqns (9)-(12) at speed U.

    Parameters
    ----------
    model_or_design : ReducedModel or Design
        The plant, or a design (whose controller decides the states: a design with
        integral action on depth gives the five-state plant its gains act on).
    U : float, optional
        Speed (m/s); default the nominal speed U0.
    n : int, optional
        4 (theta, w, q, z) or 5 (and z_I, m s); default: the design's gains, or 4.

    Returns
    -------
    control.StateSpace
        States ``theta, w, q, z`` (and ``z_I``), input ``delta`` (rad), output those
        states.  With a servo (the model's T_a > 0) the plane angle ``delta`` (rad) is the
        last state and the input is the command ``delta_c`` (rad); the outputs are still
        the states the gains act on.
    """
    import control  # lazy: importing python-control costs ~1 s

    from workbench.model.design import Design
    from workbench.model.dynamics import reduced_model

    is_design = isinstance(model_or_design, Design)
    model = reduced_model(model_or_design) if is_design else model_or_design
    n = (model_or_design.n_gains if is_design else 4) if n is None else n
    A, B = system_matrices(model, model.U0 if U is None else U, n)
    names = list(STATE_NAMES) + (["z_I"] if n == 5 else [])
    if model.T_a > 0:  # the servo: delta' = (delta_c - delta) / T_a
        As, Bs = with_servo(A, B, model.T_a)
        return control.ss(As, Bs, np.eye(n, n + 1), np.zeros((n, 1)), states=names + ["delta"],
                          inputs=["delta_c"], outputs=names, name="dive_plane")
    return control.ss(A, B, np.eye(n), np.zeros((n, 1)), states=names, inputs=["delta"], outputs=names,
                      name="dive_plane")
