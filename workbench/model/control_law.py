"""Full state feedback for depth keeping (eqns 14-19): delta = -K x.

The gains place the closed-loop characteristic polynomial at U = U0 on a desired
polynomial (eqn 15); the paper's choice is all four poles at -1/T_C,

    (s + 1/T_C)^4,  T_C = T_C' L / U0  (s).

The gains are computed by Ackermann's formula, K = e_4^T C^-1 phi(A), which, unlike
``control.place``, accepts a pole repeated more times than rank(B) = 1.  Since phi is
linear in the polynomial's coefficients, the rows R_k = e_4^T C^-1 A^k are computed
once and K = R_4 + alpha_3 R_3 + alpha_2 R_2 + alpha_1 R_1 + alpha_0 R_0 for any
number of polynomials at once (a whole map's worth of T_C levels).

Sign convention: python-control's delta = -K x; the paper's k_1..k_4 (eqn 14,
delta = +k x) are -K.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from workbench._checks import (
    SPEED,
    T_C_PRIME,
    checked,
    design_or_loop,
    finite_array,
    gains,
    is_design,
    is_model,
    one_of,
    optional,
    real,
    weights,
)
from workbench.errors import UncontrollableError
from workbench.model.dynamics import ReducedModel
from workbench.model.plant import dimensionless_parts, system_matrices
from workbench.numerics.linalg import SINGULAR_CONDITION, controllability_matrix

__all__ = ["closed_loop_ss",
           "checked_gains", "design_gains", "gains_with_model", "family_gains", "lqr_gains", "riccati_gains",
           "nominal_poles", "ControlLaw",
           "desired_coefficients", "ackermann_rows", "ackermann_gains", "gains_for_polynomials",
           "pole_placement", "controllability_condition", "CONTROLLABILITY_LIMIT"]

#: Condition number of the dimensionless controllability matrix above which the plant
#: is treated as uncontrollable (its gains would be meaningless).
CONTROLLABILITY_LIMIT = 1e10


@dataclass(frozen=True)
class ControlLaw:
    """A state-feedback gain delta = -K x designed at U0.

    Attributes
    ----------
    K : tuple of float
        Gains on (theta, w, q, z): (rad/rad, rad/(m/s), rad/(rad/s), rad/m).
    U0 : float
        Design speed (m/s).
    coefficients : tuple of float
        Desired characteristic polynomial [1, alpha_3, alpha_2, alpha_1, alpha_0] (eqn 15).
    T_C : float or None
        Dimensionless time constant T_C' when the poles are all at -1/T_C.
    """

    K: tuple[float, float, float, float]
    U0: float
    coefficients: tuple[float, ...]
    T_C: float | None = None

    @property
    def poles(self) -> np.ndarray:
        """The requested closed-loop poles at U0 (1/s)."""
        return np.roots(self.coefficients)

    def to_dict(self) -> dict:
        return {"K": list(self.K), "U0": self.U0, "T_C": self.T_C,
                "coefficients": list(self.coefficients)}


@checked(T_C_prime=finite_array(lo=0.01, hi=1.0e4), U0=SPEED, L=real(0.01, 1000.0, unit='m'), n=one_of(4, 5))
def desired_coefficients(T_C_prime, U0: float, L: float, n: int = 4) -> np.ndarray:
    """Coefficients of (s + a)^n with a = U0 / (L T_C') (1/s): all n poles at -1/T_C.

    [1, 4a, 6a^2, 4a^3, a^4] for four states; (s + a)^5 with integral action.

    Parameters
    ----------
    T_C_prime : float or array_like
        Dimensionless time constant(s) T_C'.
    U0 : float
        Design speed (m/s).
    L : float
        Vehicle length (m).
    n : int
        Number of poles (4, or 5 with integral action).

    Returns
    -------
    numpy.ndarray, shape (n + 1,) or (m, n + 1)
        Monic coefficients, highest power first (eqn 15); one row per T_C' of an array.
    """
    from math import comb

    a = U0 / (L * np.asarray(T_C_prime, dtype=float))
    return np.stack([comb(n, k) * a**k for k in range(n + 1)], axis=-1)


def controllability_condition(model: ReducedModel, U0: float | None = None) -> float:
    """Condition number of the dimensionless controllability matrix at U0.

    The states are scaled by (1, U0, U0/L, L) and time by L/U0 so that the number does
    not depend on the units; it is infinite at the stern-plane reversal speed, where the
    plant loses controllability.

    Parameters
    ----------
    model : ReducedModel
        The plant.
    U0 : float, optional
        Speed (m/s); default the model's.

    Returns
    -------
    float
        cond(C) in the 2-norm (dimensionless); compare with ``CONTROLLABILITY_LIMIT``.
    """
    U0 = model.U0 if U0 is None else U0
    _, A0h, A1h, bh = dimensionless_parts(model, U0)
    Ah, Bh = A0h + A1h, bh[:, 0]
    C = controllability_matrix(Ah, Bh)
    return float(np.linalg.cond(C))


def ackermann_rows(model: ReducedModel, U0: float | None = None, n: int = 4) -> np.ndarray:
    """Rows R_k = e_n^T C^-1 A^k, k = 0..n, of Ackermann's formula at U0.

    Parameters
    ----------
    model : ReducedModel
        The plant.
    U0 : float, optional
        Design speed (m/s); default the model's.
    n : int
        States (4, or 5 with integral action).

    Returns
    -------
    numpy.ndarray, shape (n + 1, n)
        The rows (read-only: cached and shared); K = sum_k alpha_k R_k for the desired
        polynomial's coefficients alpha_k.

    Raises
    ------
    UncontrollableError
        If the plant is uncontrollable at U0 (for example U0 at the stern-plane
        reversal speed), so that no gain can place the poles.
    """
    return _ackermann_rows(model, model.U0 if U0 is None else float(U0), n)


@lru_cache(maxsize=128)
def _ackermann_rows(model: ReducedModel, U0: float, n: int = 4) -> np.ndarray:
    cond = controllability_condition(model, U0)
    if not np.isfinite(cond) or cond > CONTROLLABILITY_LIMIT:
        raise UncontrollableError(
            f"the plant is uncontrollable at U0 = {U0:g} m/s (condition number of the "
            f"controllability matrix {cond:.3g} > {CONTROLLABILITY_LIMIT:.0e}); U0 is at or near "
            f"the stern-plane reversal speed: choose another U0, z_GB or alpha", key="U0", value=U0)
    A, B = system_matrices(model, U0, n)
    C = controllability_matrix(A, B[:, 0])
    if n == 5 and np.linalg.cond(C) > SINGULAR_CONDITION:
        raise UncontrollableError(f"the plant with integral action is uncontrollable at U0 = {U0:g} m/s "
                                  "(the planes cannot hold a depth there)", key="U0", value=U0)
    en = np.zeros(n)
    en[-1] = 1.0
    enC = np.linalg.solve(C.T, en)
    R = np.stack([enC @ np.linalg.matrix_power(A, k) for k in range(n + 1)])
    R.setflags(write=False)  # cached: shared by every caller
    return R


def ackermann_gains(A, B, coefficients) -> np.ndarray:
    """Ackermann's formula for one input: K = e_n^T C^-1 phi(A), so that eig(A - B K) are phi's roots.

    C is the controllability matrix of (A, B) and phi the monic desired polynomial (eqn 15).
    Used where the plant is not the level one (the trimmed equilibrium of Section 5.3); it
    places a repeated pole, which ``control.place`` refuses.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix (1/s).
    B : array_like, shape (n,) or (n, 1)
        Input column (per rad of plane angle).
    coefficients : array_like, shape (n + 1,)
        The desired polynomial [1, a_(n-1), ..., a_0], highest power first.

    Returns
    -------
    numpy.ndarray, shape (n,)
        The gains (SI, delta = -K x).

    Raises
    ------
    UncontrollableError
        If (A, B) is uncontrollable (condition number of C above ``SINGULAR_CONDITION``, 1e16).
    """
    A = np.asarray(A, dtype=float)
    n = A.shape[0]
    b = np.asarray(B, dtype=float).reshape(n)
    C = controllability_matrix(A, b)
    if np.linalg.cond(C) > SINGULAR_CONDITION:
        raise UncontrollableError("the plant is uncontrollable about this equilibrium (the planes cannot "
                                  "place its poles)", key="controller")
    c = np.asarray(coefficients, dtype=float)
    phi = sum(ci * np.linalg.matrix_power(A, n - i) for i, ci in enumerate(c))
    en = np.zeros(n)
    en[-1] = 1.0
    return np.linalg.solve(C.T, en) @ phi


def gains_for_polynomials(model: ReducedModel, coefficients, U0: float | None = None) -> np.ndarray:
    """Gains K placing the closed-loop polynomial on ``coefficients`` at U0.

    Parameters
    ----------
    model : ReducedModel
        The plant.
    coefficients : array_like, shape (n + 1,) or (m, n + 1)
        Monic desired polynomials [1, alpha_(n-1), ..., alpha_0] (eqn 15), n = 4 or 5.
    U0 : float, optional
        Design speed (m/s); default the model's.

    Returns
    -------
    numpy.ndarray, shape (n,) or (m, n)
        The gains (SI), one row per polynomial.
    """
    c = np.asarray(coefficients, dtype=float)
    R = ackermann_rows(model, U0, c.shape[-1] - 1)
    if not np.allclose(c[..., 0], 1.0):
        raise ValueError("desired characteristic polynomials must be monic")
    # K = R4 + a3 R3 + a2 R2 + a1 R1 + a0 R0; c[..., j] multiplies A^(4-j).
    return c @ R[::-1]


@checked(model=is_model, T_C_prime=optional(T_C_PRIME), coefficients=optional(finite_array((4, 5))), U0=optional(SPEED))
def pole_placement(model: ReducedModel, T_C_prime: float | None = None, *,
                   coefficients=None, U0: float | None = None) -> ControlLaw:
    """The paper's controller: all four poles at -1/T_C at U0 (or a given polynomial).

    Parameters
    ----------
    model : ReducedModel
        The plant.
    T_C_prime : float, optional
        Dimensionless time constant T_C' = T_C U0 / L.
    coefficients : array_like, optional
        A general monic desired polynomial (eqn 15) instead of (s + 1/T_C)^4.
    U0 : float, optional
        Design speed (m/s); default ``model.U0``.

    Returns
    -------
    ControlLaw
        The gains with the speed and T_C' they were placed for.
    """
    U0 = model.U0 if U0 is None else U0
    if coefficients is None:
        if T_C_prime is None:
            from workbench.errors import InputError

            raise InputError("give T_C_prime or coefficients", source="workbench.pole_placement",
                             key="T_C_prime", value=None)
        coefficients = desired_coefficients(T_C_prime, U0, model.L)
    else:
        coefficients = np.asarray(coefficients, dtype=float)
        T_C_prime = None
    K = gains_for_polynomials(model, coefficients, U0)
    return ControlLaw(K=tuple(float(k) for k in K), U0=U0,
                      coefficients=tuple(float(c) for c in coefficients), T_C=T_C_prime)


@checked(model=is_model, Q=weights, R=real(0.0, lo_open=True), U0=optional(SPEED),
         scale=finite_array(lo=0.0, lo_open=True))
def lqr_gains(model: ReducedModel, Q, R: float, U0: float | None = None, *, scale=1.0) -> np.ndarray:
    """LQR gains at U0: K = R^-1 B^T P, P the stabilising solution of the Riccati equation.

    A^T P + P A - P B R^-1 B^T P + Q = 0, as python-control's ``lqr``.

    Parameters
    ----------
    model : ReducedModel
        The plant.
    Q : array_like (4,) or (4, 4)
        State weight (diagonal, or a matrix), SI units of (theta, w, q, z).
    R : float
        Plane-angle weight (1/rad^2).
    U0 : float, optional
        Design speed (m/s; default the model's).
    scale : float or array (n,)
        Multiplies R (a family of designs, one gain row per value).

    Returns
    -------
    numpy.ndarray, shape (4,) or (n, 4)
        The gains (SI), one row per value of ``scale`` when it is an array.

    Raises
    ------
    UncontrollableError
        If the plant is uncontrollable at U0, or the weights leave a mode on the
        imaginary axis unobservable (no stabilising solution).
    """
    U0 = model.U0 if U0 is None else U0
    ackermann_rows(model, U0)  # the controllability check, with its message
    A, B = system_matrices(model, U0)
    scales = np.atleast_1d(np.asarray(scale, dtype=float))
    out = np.stack([riccati_gains(A, B, Q, R * sc, U0=U0) for sc in scales])
    return out[0] if np.ndim(scale) == 0 else out


def riccati_gains(A, B, Q, R: float, *, U0: float | None = None) -> np.ndarray:
    """K = R^-1 B^T P for the stabilising solution P of A^T P + P A - P B R^-1 B^T P + Q = 0.

    The one Riccati solve behind every LQR gain (design speed, map rows, trim), single input.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix (1/s).
    B : array_like, shape (n, 1)
        Input matrix (per rad of plane angle).
    Q : array_like, shape (n,) or (n, n)
        State weight, a diagonal or a matrix (SI).
    R : float
        Input weight (1/rad^2).
    U0 : float, optional
        Only names the speed (m/s) in the error.

    Returns
    -------
    numpy.ndarray, shape (n,)
        The gains (SI, delta = -K x).

    Raises
    ------
    UncontrollableError
        Where no stabilising solution exists.
    """
    from scipy.linalg import solve_continuous_are

    Q = np.asarray(Q, dtype=float)
    Q = np.diag(Q) if Q.ndim == 1 else Q
    B = np.asarray(B, dtype=float).reshape(len(A), 1)
    Rm = np.array([[float(R)]])
    try:
        P = solve_continuous_are(A, B, Q, Rm)
    except (np.linalg.LinAlgError, ValueError) as exc:
        where = "" if U0 is None else f" at U0 = {U0:g} m/s"
        raise UncontrollableError(f"the LQR weights have no stabilising solution{where} ({exc}); "
                                  "weight the depth (Q[3] > 0) and the pitch", key="controller.Q") from None
    return np.linalg.solve(Rm, B.T @ P)[0]


def checked_gains(design, K) -> np.ndarray:
    """``K`` as an array, refused in one line unless it has one gain per state of the design.

    Parameters
    ----------
    design : Design
        The design (4 states, or 5 with integral action).
    K : array_like
        Gains (SI, delta = -K x).

    Returns
    -------
    numpy.ndarray, shape (n_states,)
        The gains as floats.

    Raises
    ------
    InputError
        If the number of gains is not the design's number of states.
    """
    from workbench.errors import InputError

    K = np.asarray(K, dtype=float).ravel()
    if len(K) != design.n_gains:
        raise InputError(f"needs {design.n_gains} gains for this design's states, got {len(K)}",
                         key="controller.K", value=[float(k) for k in K])
    return K


@checked(design=is_design, T_C_prime=optional(T_C_PRIME))
def design_gains(design, T_C_prime: float | None = None) -> np.ndarray:
    """The gains a design flies with, from its controller (``design.controller``).

    Parameters
    ----------
    design : Design
        The design; its controller says how the gains are found.
    T_C_prime : float, optional
        Another T_C' (dimensionless) than the design's: the member of a computed
        controller's family at that T_C' (pole placement for explicit gains, which
        belong to no other T_C'; see :class:`~workbench.model.controllers.Explicit`).

    Returns
    -------
    numpy.ndarray, shape (n_states,)
        K (SI, delta = -K x; theta rad, w m/s, q rad/s, z m[, z_I m s]).
    """
    from workbench.model.dynamics import reduced_model

    if T_C_prime is None and isinstance(design.controller, _explicit()):
        return gains_with_model(design, None, None)  # the numbers themselves: no model needed
    return gains_with_model(design, reduced_model(design), T_C_prime)


def gains_with_model(design, model, T_C_prime: float | None = None) -> np.ndarray:
    """:func:`design_gains` with the design's reduced model already built (a
    :class:`~workbench.model.loop.Loop` builds it once).

    Parameters
    ----------
    design : Design
        The design; its controller says how the gains are found.
    model : ReducedModel or None
        ``reduced_model(design)`` (None only for explicit gains at the design's T_C').
    T_C_prime : float, optional
        Another T_C' (dimensionless): the member of the controller's family there.

    Returns
    -------
    numpy.ndarray, shape (n_states,)
        K (SI, delta = -K x).
    """
    c = design.controller
    if T_C_prime is None:
        return c.gains(model, design.U0, design.T_C)
    return c.gains_at(model, design.U0, design.T_C, T_C_prime)


def _explicit():
    from workbench.model.controllers import Explicit

    return Explicit


def nominal_poles(design) -> np.ndarray:
    """The closed-loop poles at U0, sorted by real then imaginary part.

    For pole placement (with or without integral action) these are the poles the design
    asks for, all at -1/T_C: the eigenvalues of A - B K computed in floating point
    scatter around a four-fold root by about eps^(1/4) (a few per cent here), which says
    nothing about the design (the tests check the closed-loop polynomial itself).
    Explicit gains and LQR: the eigenvalues.

    Parameters
    ----------
    design : Design
        The design.

    Returns
    -------
    numpy.ndarray of complex
        One pole per state (1/s).
    """
    from workbench.model.dynamics import reduced_model

    return design.controller.nominal_poles(reduced_model(design), design.U0, design.T_C)


@checked(design=is_design, T_C_levels=finite_array(lo=0.01, hi=1.0e4))
def family_gains(design, T_C_levels) -> np.ndarray:
    """The design's controller family over ``T_C_levels``: the rows of a map.

    Pole placement: all poles at -1/T_C (five with integral action).  Explicit gains
    keep their own nominal pole pattern, scaled in time: the poles at U0 are
    p_i T_C(design)/T_C', so the family passes through the design's gains at its own
    T_C'.  An LQR scales its plane-angle weight: R (T_C'/T_C(design))^4, passing
    through the design's own LQR at its T_C'.

    Parameters
    ----------
    design : Design
        The design.
    T_C_levels : array_like of float
        T_C' values (dimensionless), 0.01 to 1e4.

    Returns
    -------
    numpy.ndarray, shape (len(T_C_levels), n_states)
        One row of gains (SI) per level.
    """
    from workbench.model.dynamics import reduced_model

    return design.controller.family(reduced_model(design), design.U0, design.T_C, T_C_levels)


@checked(design=design_or_loop, U=optional(SPEED), K=optional(gains()), T_C=optional(T_C_PRIME))
def closed_loop_ss(design, U: float | None = None, *, K=None, T_C: float | None = None):
    """The linear closed loop x' = (A(U) - B(U) K) x + e_w d_w as a python-control :class:`control.StateSpace`.

    Parameters
    ----------
    design : Design or Loop
        The design (its plant and, unless ``K`` is given, its gains), or its loop
        built once (:class:`~workbench.model.loop.Loop`).
    U : float, optional
        Speed (m/s); default U0.
    K : array_like, optional
        Gains (delta = -K x, SI; 4, or 5 with integral action); default the design's.
    T_C : float, optional
        T_C' (dimensionless) of the design's controller family instead of its own.

    Returns
    -------
    control.StateSpace
        States and outputs ``theta, w, q, z`` (and ``z_I``, ``delta`` with a servo, the
        four estimates with an observer: :func:`~workbench.model.plant.loop_state_names`); input ``d_w``, a heave
        acceleration (m/s^2) added to w', the same input as
        :func:`workbench.model.nonlinear.closed_loop_system`.
    """
    import control

    from workbench.model.loop import as_loop
    from workbench.model.plant import closed_loop_matrix, loop_state_names

    lp = as_loop(design, T_C, K)
    n = lp.n_states
    A = closed_loop_matrix(lp.model, lp.gains, lp.design.U0 if U is None else U)
    B = np.zeros((n, 1))
    B[1, 0] = 1.0
    names = loop_state_names(lp.model, lp.n_gains)
    return control.ss(A, B, np.eye(n), np.zeros((n, 1)), states=names, inputs=["d_w"], outputs=names,
                      name="dive_plane_closed_loop_linear")
