"""The state observer of a design: ``[observer] type``, ``measured``, ``poles`` or the noise intensities.

The paper's autopilot feeds back all four states.  On a boat the heave velocity w is not
measured: the autopilot feeds back an estimate x_hat from a full-order observer on the
measured states y = C x (default theta, q and z), built like the gains on the plant at
the design speed U0 (A0 = A(U0), B0 = B(U0)):

    x_hat' = A0 x_hat + B0 delta + L (y - C x_hat),      delta_c = -K_x x_hat - K_I z_I,

where delta is the plane angle (the command itself without a servo; the servo's measured
angle with one) and z_I the integral of the measured depth (integral action).  L places
the observer's poles (``type = "luenberger"``, ``poles``), or is the steady Kalman-Bucy
gain L = P C^T R^-1 of the process and measurement noise intensities (``type =
"kalman"``).  At U0 the loop's poles are the controller's and the observer's
(separation); away from U0 the observer's model is wrong too, and the loop's
polynomial is no longer the product of the two.

The loop's state is (x, [z_I], [delta], x_hat): the plant's states, then the observer's
four estimates.  :class:`ObserverGain` is the designed observer (hashable, held by the
:class:`~workbench.model.dynamics.ReducedModel`); :func:`controller_blocks` gives the
autopilot as a linear system from the measured outputs to the plane command, which the
exact characteristic polynomial (:mod:`workbench.linear.charpoly`) and the closed-loop
matrix (:func:`workbench.model.plant.closed_loop_matrix`) are assembled from.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from workbench.errors import InputError
from workbench.model.vehicles._toml import as_float, as_str, check_keys

__all__ = ["Observer", "ObserverGain", "KEYS", "KEY_ROWS", "checked_with_design", "TYPES", "STATES",
           "design_observer", "controller_blocks", "POLE_MAX", "ESTIMATE_NAMES"]

KEYS = ("type", "measured", "poles", "gain", "process_noise", "measurement_noise")
TYPES = ("luenberger", "kalman")
#: the states an observer can measure (the plant's, in the loop's order)
STATES = ("theta", "w", "q", "z")
DEFAULT_MEASURED = ("theta", "q", "z")
#: the names of the observer's states in the loop (after the plant's)
ESTIMATE_NAMES = ("theta_hat", "w_hat", "q_hat", "z_hat")
#: the fastest observer pole taken (1/s): beyond it the observer is a differentiator, not a model
POLE_MAX = 1000.0


#: the rows of ``workbench keys`` for the ``[observer]`` table: unit, default, allowed, meaning
KEY_ROWS = {
    "observer.type": ("--", "none (all states fed back)", "luenberger, kalman",
                      "feed back a state observer's estimates (adds four states)"),
    "observer.measured": ("--", "[theta, q, z]", "distinct states from theta, w, q, z",
                          "the states the observer measures"),
    "observer.poles": ("1/s", "required (luenberger)", f"4 real poles from -{POLE_MAX:g} to < 0",
                       "the observer's poles at U0"),
    "observer.gain": ("SI", "none", "4 rows, one number per measured state",
                      "luenberger: the gain L itself instead of poles (reproducible on any machine)"),
    "observer.process_noise": ("SI^2/s", "required (kalman)", "4 intensities >= 0 (theta, w, q, z)",
                               "Kalman filter: process noise on each state's equation"),
    "observer.measurement_noise": ("SI^2 s", "required (kalman)", "> 0, one per measured state",
                                   "Kalman filter: measurement noise intensities"),
}


def checked_with_design(design, src):
    """The checks an observer needs the whole design for: no gain schedule, and (level
    flight) observable measurements and a stable observer, by designing it now rather
    than at the first analysis.

    Parameters
    ----------
    design : Design
        The design, built.
    src : callable
        key -> where its value came from (the file or ``--set``).

    Returns
    -------
    Design
        The design, checked.

    Raises
    ------
    InputError
        A gain schedule, or anything :func:`design_observer` refuses.
    """
    if design.gain_schedule is not None:
        raise InputError("does not take a gain schedule: the observer loop is analysed with fixed gains (use one "
                         "knot, or remove [observer])", source=src("observer.type"), key="observer.type",
                         value=design.observer.type)
    if design.x_GB == 0.0:
        from workbench.model.dynamics import reduced_model

        reduced_model(design)
    return design


@dataclass(frozen=True)
class Observer:
    """The ``[observer]`` table: what is measured and how the gain L is chosen.

    Attributes
    ----------
    type : str
        "luenberger" (``poles``) or "kalman" (``process_noise``, ``measurement_noise``).
    measured : tuple of str
        The measured states, from theta, w, q, z (default theta, q, z).
    poles : tuple of float
        The observer's four poles (1/s, real, < 0): luenberger.
    gain : tuple of tuple of float
        Luenberger: the gain L itself (4 rows, one column per measured state), instead of
        ``poles``.  With several measurements the gains placing given poles form a family
        and scipy's iterative choice can differ between BLAS kernels; a gain written out
        gives the same loop everywhere.
    process_noise : tuple of float
        Kalman: the intensities (power spectral densities) of white noise driving each
        state's equation, theta, w, q, z (rad^2/s, m^2/s^3, rad^2/s^3, m^2/s), >= 0.
    measurement_noise : tuple of float
        Kalman: the intensities of the measurement noise, one per measured state (its
        unit squared times s), > 0.
    """

    type: str = "luenberger"
    measured: tuple = DEFAULT_MEASURED
    poles: tuple = ()
    gain: tuple = ()
    process_noise: tuple = ()
    measurement_noise: tuple = ()

    @property
    def indices(self) -> tuple[int, ...]:
        """The measured states' places in (theta, w, q, z)."""
        return tuple(STATES.index(s) for s in self.measured)

    def to_dict(self) -> dict[str, Any]:
        """As written in JSON (``"observer"``)."""
        return {"type": self.type, "measured": list(self.measured), "poles": list(self.poles) or None,
                "gain": [list(r) for r in self.gain] or None,
                "process_noise": list(self.process_noise) or None,
                "measurement_noise": list(self.measurement_noise) or None}

    def table(self) -> dict[str, Any]:
        """The ``[observer]`` table of a design file."""
        out: dict[str, Any] = {"type": self.type, "measured": list(self.measured)}
        for k in ("poles", "process_noise", "measurement_noise"):
            if getattr(self, k):
                out[k] = list(getattr(self, k))
        if self.gain:
            out["gain"] = [list(r) for r in self.gain]
        return out

    @classmethod
    def from_table(cls, table: Any, *, source: str, src) -> "Observer":
        """The ``[observer]`` table, validated (not yet its observability: :func:`design_observer`).

        Parameters
        ----------
        table : dict
            The table as read.
        source : str
            The design file (for errors).
        src : callable
            key -> where its value came from (the file or ``--set``).

        Returns
        -------
        Observer

        Raises
        ------
        InputError
            An unknown key or type, an unknown or repeated measured state, poles that are
            not four real numbers < 0 (and >= -POLE_MAX) or repeat more often than states
            are measured, noise intensities of the wrong length or sign, or keys of the
            other type.
        """
        if not isinstance(table, dict):
            raise InputError("must be a table", source=source, key="observer")
        check_keys(table, set(KEYS), (), source=source, prefix="observer.")
        if "type" not in table:
            raise InputError(f"is required in an [observer] table: one of {', '.join(TYPES)}",
                             source=source, key="observer.type")
        kind = as_str(table["type"], source=src("observer.type"), key="observer.type")
        if kind not in TYPES:
            raise InputError(f"must be one of {', '.join(TYPES)}", source=src("observer.type"), key="observer.type",
                             value=kind)
        key = "observer.measured"
        meas = table.get("measured", list(DEFAULT_MEASURED))
        if (not isinstance(meas, list) or not meas or any(not isinstance(m, str) or m not in STATES for m in meas)
                or len(set(meas)) != len(meas)):
            raise InputError(f"must be a list of distinct states from {', '.join(STATES)}", source=src(key), key=key,
                             value=meas)
        meas = tuple(s for s in STATES if s in meas)  # the loop's order
        own = {"luenberger": ("poles", "gain"), "kalman": ("process_noise", "measurement_noise")}[kind]
        for k in ("poles", "gain", "process_noise", "measurement_noise"):
            if k in table and k not in own:
                raise InputError(f"is not a key of a {kind} observer (its keys: {', '.join(own)})",
                                 source=src(f"observer.{k}"), key=f"observer.{k}", value=table[k])
            if k in own and k not in table and (kind == "kalman" or ("poles" not in table and "gain" not in table)):
                raise InputError(f"is required for a {kind} observer" + (" (or gain)" if k == "poles" else ""),
                                 source=source, key=f"observer.{k}")
        if "poles" in table and "gain" in table:
            raise InputError("goes with observer.poles or observer.gain, not both", source=src("observer.gain"),
                             key="observer.gain", value=table["gain"])

        def numbers(k, length, test, allowed):
            key = f"observer.{k}"
            v = table[k]
            if not isinstance(v, list) or len(v) != length:
                raise InputError(f"must be a list of {length} numbers: {allowed}", source=src(key), key=key, value=v)
            out = tuple(as_float(x, source=src(key), key=key) for x in v)
            if not all(math.isfinite(x) and test(x) for x in out):
                raise InputError(f"must be a list of {length} numbers: {allowed}", source=src(key), key=key, value=v)
            return out

        if kind == "luenberger" and "gain" in table:
            key, g = "observer.gain", table["gain"]
            what = f"must be 4 rows of {len(meas)} finite numbers (one per measured state)"
            if not isinstance(g, list) or len(g) != 4 or any(not isinstance(r, list) or len(r) != len(meas) for r in g):
                raise InputError(what, source=src(key), key=key, value=g)
            rows = tuple(tuple(as_float(x, source=src(key), key=key) for x in r) for r in g)
            if not all(math.isfinite(x) for r in rows for x in r):
                raise InputError(what, source=src(key), key=key, value=g)
            return cls(type=kind, measured=meas, gain=rows)
        if kind == "luenberger":
            poles = numbers("poles", 4, lambda x: -POLE_MAX <= x < 0.0, f"real poles from -{POLE_MAX:g} to < 0 (1/s)")
            most = max(poles.count(p) for p in poles)
            if most > len(meas):
                raise InputError(f"repeats a pole {most} times: with {len(meas)} measured state(s) a pole can repeat "
                                 f"at most {len(meas)} times", source=src("observer.poles"), key="observer.poles",
                                 value=list(poles))
            return cls(type=kind, measured=meas, poles=poles)
        pn = numbers("process_noise", 4, lambda x: x >= 0.0, "intensities >= 0 for theta, w, q, z")
        mn = numbers("measurement_noise", len(meas), lambda x: x > 0.0,
                     "intensities > 0, one per measured state")
        return cls(type=kind, measured=meas, process_noise=pn, measurement_noise=mn)


@dataclass(frozen=True)
class ObserverGain:
    """A designed observer: the measured states and the gain L at U0.

    Attributes
    ----------
    measured : tuple of int
        The measured states' places in (theta, w, q, z).
    L : tuple of tuple of float
        The gain, 4 rows (theta, w, q, z) by one column per measured state (SI: 1/s for a
        state measured in its own unit, and the units' ratio otherwise).
    """

    measured: tuple
    L: tuple
    #: A(U0) - L C, the observer's own dynamics (4 x 4, 1/s)
    F: tuple = ()
    #: B(U0), the observer's model of the plane input (4,)
    B0: tuple = ()

    @property
    def C(self) -> np.ndarray:
        """The measurement matrix (m, 4): y = C x."""
        return np.eye(4)[list(self.measured)]

    @property
    def gain(self) -> np.ndarray:
        """L as an array, shape (4, m)."""
        return np.array(self.L, dtype=float)


def _unobserved(A: np.ndarray, C: np.ndarray) -> str | None:
    """The state that the measurements C do not observe through A (by the PBH test), or None."""
    scale = np.linalg.norm(A) + 1.0
    for lam in np.linalg.eigvals(A):
        M = np.vstack([lam * np.eye(4) - A, C.astype(complex)])
        _, s, vh = np.linalg.svd(M)
        if s[-1] <= 1e-9 * scale:
            return STATES[int(np.argmax(np.abs(vh[-1])))]
    return None


def design_observer(observer: Observer, A0: np.ndarray, B0: np.ndarray, *, source: str) -> ObserverGain:
    """The observer's gain L for the plant (A0, B0) at the design speed.

    Parameters
    ----------
    observer : Observer
        What is measured and how L is chosen.
    A0 : numpy.ndarray, shape (4, 4)
        The plant at U0 (1/s).
    B0 : numpy.ndarray, shape (4, 1)
        Its plane input (per rad).
    source : str
        The design file (for errors).

    Returns
    -------
    ObserverGain

    Raises
    ------
    InputError
        The measured states do not observe the plant at U0 (the state they miss is
        named), or the Kalman filter's Riccati equation has no stabilising solution; or
        the gain found does not put the observer's poles in the left half plane (checked
        by their eigenvalues).
    """
    from scipy import linalg, signal

    C = np.eye(4)[list(observer.indices)]
    miss = _unobserved(A0, C)
    if miss is not None:
        raise InputError(f"does not observe the plant at U0: {miss} cannot be estimated from "
                         f"{', '.join(observer.measured)} (measure it or a state it drives)",
                         source=source, key="observer.measured", value=list(observer.measured))
    if observer.type == "luenberger" and observer.gain:
        L = np.array(observer.gain, dtype=float)
    elif observer.type == "luenberger":
        try:
            L = signal.place_poles(A0.T, C.T, np.array(observer.poles, dtype=float)).gain_matrix.T
        except (ValueError, np.linalg.LinAlgError) as exc:
            raise InputError(f"cannot be placed with these measurements ({exc})", source=source,
                             key="observer.poles", value=list(observer.poles)) from None
    else:
        Q = np.diag(observer.process_noise)
        R = np.diag(observer.measurement_noise)
        try:
            P = linalg.solve_continuous_are(A0.T, C.T, Q, R)
        except (ValueError, np.linalg.LinAlgError):
            P = None
        if P is None or not np.all(np.isfinite(P)):
            raise InputError("leaves the Kalman filter's Riccati equation without a stabilising solution: put "
                             "noise on the states the measurements do not see", source=source,
                             key="observer.process_noise", value=list(observer.process_noise))
        L = P @ C.T @ np.linalg.inv(R)
    ev = np.linalg.eigvals(A0 - L @ C)
    # a pole within 1e-6 of the fastest's scale from the axis is an integrator in all but rounding: an
    # estimate the observer never corrects (a Kalman filter with no process noise reaching a mode)
    if not np.all(np.isfinite(ev)) or np.max(ev.real) >= -1e-6 * np.max(np.abs(ev)):
        key = ("observer.process_noise" if observer.type == "kalman" else
               "observer.gain" if observer.gain else "observer.poles")
        hint = "" if observer.type == "luenberger" else ": put process noise on the states it does not correct"
        raise InputError(f"gives an observer that is not stable: its slowest pole's real part is "
                         f"{np.max(ev.real):.3g} 1/s{hint}", source=source, key=key,
                         value=list(getattr(observer, key.split('.')[1])))
    rows = lambda M: tuple(tuple(float(v) for v in row) for row in M)  # noqa: E731
    return ObserverGain(measured=observer.indices, L=rows(L), F=rows(A0 - L @ C),
                        B0=tuple(float(v) for v in np.ravel(B0)))


def controller_blocks(obs: ObserverGain, K, *, servo: bool):
    """The autopilot as a linear system from its inputs to the plane command.

    delta_c = -(C_K x_hat + D_K v), x_hat' = A_K x_hat + B_K v, with inputs v = (the
    measured states, [z_I], [delta]): z_I with integral action (``K`` of 5), delta (the
    servo's measured plane angle) with a servo.

    Parameters
    ----------
    obs : ObserverGain
        The observer.
    K : array_like, shape (..., 4) or (..., 5)
        Gains (SI), on (theta, w, q, z[, z_I]).
    servo : bool
        The plane angle is a measured state (a servo lag).

    Returns
    -------
    A_K : numpy.ndarray, shape (..., 4, 4)
    B_K : numpy.ndarray, shape (..., 4, r)
    C_K : numpy.ndarray, shape (..., 4)
    D_K : numpy.ndarray, shape (..., r)
        r = m (+1 with integral action, +1 with a servo): the inputs in the order above.
    """
    K = np.asarray(K, dtype=float)
    Kx = K[..., :4]
    L = obs.gain
    B0 = np.array(obs.B0)[:, None]  # the observer's model of the plane input, B(U0)
    m = L.shape[1]
    integral = K.shape[-1] == 5
    r = m + int(integral) + int(servo)
    lead = K.shape[:-1]
    A_K = np.broadcast_to(np.array(obs.F), lead + (4, 4)).copy()  # A(U0) - L C
    B_K = np.zeros(lead + (4, r))
    B_K[..., :, :m] = L
    D_K = np.zeros(lead + (r,))
    if servo:
        B_K[..., :, -1] = B0[:, 0]  # the observer takes the measured plane angle
    else:
        A_K -= B0 @ Kx[..., None, :]  # the plane angle is the command -K x_hat (- K_I z_I)
        if integral:
            B_K[..., :, m] = -B0[:, 0] * K[..., 4, None]
    if integral:
        D_K[..., m] = K[..., 4]
    return A_K, B_K, Kx.copy(), D_K
