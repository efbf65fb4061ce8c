"""The full closed-loop vector field, its exact Jacobian and its speed derivative,
evaluated on many states at once (issue 9: the inner loops of collocation and of
ensembles of simulations).

For states X of shape (n, N) (n = 4: theta, w, q, z; n = 5 adds z_I, the integral of
the depth error, z_I' = z, for an autopilot with integral action; N points) and the speed
ratio u = U/U0 the field is eqns (1)-(4) with the control law delta = -K x + k0
saturated by eqn (21) and the cross-flow drag over the hull (see
:mod:`workbench.nonlinear`, whose ``smooth_rhs`` stays the source of the Taylor jets
and normal forms).  Everything is numpy broadcasting: no Python loop over points.
Derivatives are written out by hand from

    Z = U q (m + Z_q) + m z_G q^2 + U w Z_w + U^2 Z_delta delta' + Z_cf
    M = U q (M_q - m x_G) - m z_G w q + U w M_w - x_GB W cos(theta) - z_GB W sin(theta)
        + U^2 M_delta delta' + M_cf
    (w_dot, q_dot) = mass-matrix solve of (Z, M);  theta_dot = q;
    z_dot = w cos(theta) - U sin(theta)

with delta' = s tanh((k0 - K x) / s), d delta'/dx = -(1 - tanh^2) K, and the drag
Z_cf = -sum k_i v_i |v_i|, M_cf = sum k_i x_i v_i |v_i|, v_i = w - x_i q (whose
derivative 2 k_i |v_i| is continuous).  The sums are the hull quadrature's, evaluated
exactly from prefix sums of k_i x_i^m: v changes sign at most once along the hull.  Tests
check them against finite differences and against
:meth:`workbench.model.nonlinear.ClosedLoop.rhs`.

With a plane servo (the model's lag T_a > 0) the plane angle delta' is the last state;
the forces take it instead of the saturated command delta_c, and
delta'_dot = rate((delta_c - delta') / T_a).  A rate limit R enters as the smooth clip

    rate(v) = (eps / 2) [log cosh((v + R) / eps) - log cosh((v - R) / eps)],

which differs from the exact clip min(max(v, -R), R) by at most eps ln(2) / 2 for every
v (the most at |v| = R) and equals v to exp(-2 (R - |v|) / eps) well inside the limit:
continuation needs a smooth field.  ``rate_width`` is eps (rad/s); 0 gives the exact
clip (simulations).

A :class:`VectorField` is the interface the continuation engine uses; any system with
``n``, ``f``, ``jac`` and ``dfdp`` (the Bautin normal form of the tests, a five-state
loop with integral action is this same class with five gains) plugs in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import partial
from typing import Protocol

import numpy as np

from workbench.model.design import Design
from workbench.model.dynamics import ReducedModel
from workbench.model.loop import Loop

__all__ = ["VectorField", "DivePlaneField", "GainFamilyField", "TwoParameterField", "dive_plane_field",
           "gain_family_field", "two_parameter_field"]


class VectorField(Protocol):
    """x' = f(x, p) for states X (n, N) and a scalar parameter p."""

    n: int

    def f(self, X: np.ndarray, p: float) -> np.ndarray:
        """(n, N) right-hand sides."""

    def jac(self, X: np.ndarray, p: float) -> np.ndarray:
        """(N, n, n) Jacobians d f / d x."""

    def dfdp(self, X: np.ndarray, p: float) -> np.ndarray:
        """(n, N) derivatives d f / d p."""


@dataclass(frozen=True)
class DivePlaneField:
    """The dive-plane closed loop, parameter p = u = U/U0.

    Attributes
    ----------
    model : ReducedModel
    K : ndarray (4,) or (5,)
        Gains (delta = -K x), designed at U0; five with integral action on depth, the
        fifth state z_I (m s) obeying z_I' = z.
    delta_sat : float
        Saturation angle of eqn (21) (rad).
    drag : bool
        Include the cross-flow drag.
    k0 : float
        Feedforward plane angle (rad).
    schedule : Scheduled or None
        A gain schedule: the gains are then K(u) at the state's own speed (``K`` is their
        value at U0, for display), and ``dfdp`` carries dK/du.
    rate_limit : float or None
        The servo's rate limit R (rad/s); only with a servo (``model.T_a > 0``).
    rate_width : float
        eps (rad/s) of the smooth clip of the rate (module docstring); 0: the exact clip.
    """

    model: ReducedModel
    K: np.ndarray
    delta_sat: float
    x_nodes: np.ndarray
    k_nodes: np.ndarray
    drag: bool = True
    k0: float = 0.0
    schedule: object = None
    rate_limit: float | None = None
    rate_width: float = 0.0
    n: int = field(default=4, init=False)
    n_gains: int = field(default=4, init=False)

    def __post_init__(self):
        ng = int(np.asarray(self.K).shape[0])
        object.__setattr__(self, "n_gains", ng)
        object.__setattr__(self, "n", ng + (1 if self.model.T_a > 0 else 0)
                           + (4 if self.model.observer is not None else 0))

    @property
    def servo(self) -> bool:
        """The plane angle is a state (a servo lag)."""
        return self.model.T_a > 0

    @property
    def _fb(self) -> list[int] | slice:
        """The places of the states the gains act on: (theta, w, q, z[, z_I]), or the
        observer's estimates (after the plant's states) and z_I; a slice where they are
        the first states (no observer), which indexes without a copy."""
        fb = self.__dict__.get("_fb_cache")
        if fb is None:
            from workbench.model.plant import feedback_indices

            fb = feedback_indices(self.model, self.n_gains)
            if fb == list(range(len(fb))):
                fb = slice(0, len(fb))
            object.__setattr__(self, "_fb_cache", fb)
        return fb

    def _observer_rows(self, X, d_plane):
        """x_hat' = (A0 - L C) x_hat + B0 delta + L y (4, N) of the observer's rows."""
        obs = self.model.observer
        n_p = self.n_gains + (1 if self.servo else 0)
        return (np.asarray(obs.F) @ X[n_p:n_p + 4] + np.outer(obs.B0, d_plane)
                + np.asarray(obs.L) @ X[list(obs.measured)])

    def _rate(self, v):
        """(rate(v), d rate / dv) of the servo: v itself without a rate limit, else the
        smooth clip (``rate_width`` > 0) or the exact clip."""
        R = self.rate_limit
        if R is None:
            return v, np.ones_like(v)
        eps = self.rate_width
        if eps <= 0:
            return np.clip(v, -R, R), (np.abs(v) <= R).astype(float)
        a, b = (v + R) / eps, (v - R) / eps

        def logcosh(x):
            ax = np.abs(x)
            return ax + np.log1p(np.exp(-2.0 * ax)) - math.log(2.0)

        return 0.5 * eps * (logcosh(a) - logcosh(b)), 0.5 * (np.tanh(a) - np.tanh(b))

    @property
    def U0(self) -> float:
        return self.model.U0

    def _gains(self, u, N: int):
        """The gains (N, n) at the speed ratio(s) u of N states (a schedule's), or None
        for the field's fixed gains."""
        if self.schedule is None:
            return None
        Ku = self.schedule.gains_at_u(np.broadcast_to(np.asarray(u, dtype=float), (N,)))
        return Ku.T

    def _slope(self, u, N: int) -> np.ndarray:
        """dK/du (n, N) of the schedule at u (the slope of the piece holding u; 0 outside
        the knots; at a knot the piece above)."""
        uu = np.broadcast_to(np.asarray(u, dtype=float), (N,))
        out = np.zeros((self.n_gains, N))
        for pc in self.schedule.pieces():
            sel = (uu >= pc.lo) & (uu < pc.hi)
            out[:, sel] = pc.K1[:, None]
        return out

    def _parts(self, X, u, K=None):
        """The terms f, jac and dfdp share, kept for the last (X, u): the collocation
        Jacobian asks for all three at the same states, one after the other."""
        if K is not None or np.ndim(u) != 0:  # one speed or gain per state: not kept
            return self._parts_of(X, u, K)
        last = self.__dict__.get("_parts_last")  # one tuple, replaced whole: safe across threads
        if (last is not None and last[0] == u and last[1].shape == X.shape
                and np.array_equal(last[1], X)):
            return last[2]
        own = np.array(X, dtype=float)  # the parts view the states: a private copy, never the caller's
        out = self._parts_of(own, u, None)
        object.__setattr__(self, "_parts_last", (u, own, out))
        return out

    def _parts_of(self, X, u, K=None):
        p = self.model
        th, w, q, z = X[:4]
        U = u * p.U0
        if K is None and self.schedule is not None:
            K = self._gains(u, X.shape[1])
        ng = self.n_gains
        xf = X[self._fb]
        if K is None:
            delta = self.k0 - self.K @ xf
        else:  # one gain vector per state: K (n, N)
            delta = self.k0 - np.einsum("in,in->n", K, xf)
        s = self.delta_sat
        tnh = np.tanh(delta / s)
        ds = s * tnh  # the saturated command; with a servo the planes stand at X[ng]
        dp = X[ng] if self.servo else ds
        st, ct = np.sin(th), np.cos(th)
        Z = U * q * (p.m + p.Z_q) + q * q * (p.m * p.z_G) + U * w * p.Z_w + U * U * p.Z_delta * dp
        M = (U * q * (p.M_q - p.m * p.x_G) - w * q * (p.m * p.z_G) + U * w * p.M_w
             - ct * (p.x_GB * p.W) - st * (p.z_GB * p.W) + U * U * p.M_delta * dp)
        return th, w, q, z, U, tnh, ds, st, ct, Z, M

    def _signed_moments(self, w, q):
        """Q_m = sum_i k_i s_i x_i^m, m = 0..3, with s_i = sign(w - x_i q).

        v = w - x q is linear in x, so it changes sign at most once along the sorted
        nodes, at x = w/q: with prefix sums of k x^m the quadrature sums of v|v| (and
        of its derivatives) are exact in O(log nodes) per state instead of O(nodes)."""
        x, P = self.x_nodes, self._prefix  # P (4, nodes + 1)
        S = P[:, -1]
        with np.errstate(divide="ignore", invalid="ignore"):
            c = np.where(q != 0, w / np.where(q != 0, q, 1.0), 0.0)
        jp = np.searchsorted(x, c, side="left")   # q > 0: v > 0 for x < c
        jn = np.searchsorted(x, c, side="right")  # q < 0: v > 0 for x > c
        Qpos = 2 * P[:, jp] - S[:, None]
        Qneg = S[:, None] - 2 * P[:, jn]
        Qzero = np.sign(w)[None, :] * S[:, None]
        return np.where(q > 0, Qpos, np.where(q < 0, Qneg, Qzero))

    def _drag(self, w, q):
        """(Q, Z_cf, M_cf): the cross-flow drag force and moment for states w, q (N,)."""
        w, q = np.asarray(w, dtype=float), np.asarray(q, dtype=float)
        Q = self._signed_moments(w.ravel(), q.ravel()).reshape((4,) + w.shape)
        sv2 = w * w * Q[0] - 2 * w * q * Q[1] + q * q * Q[2]   # sum k s v^2 = sum k v|v|
        xsv2 = w * w * Q[1] - 2 * w * q * Q[2] + q * q * Q[3]  # sum k x v|v|
        return Q, -sv2, xsv2

    @property
    def _prefix(self) -> np.ndarray:
        P = self.__dict__.get("_prefix_cache")
        if P is None:
            x, k = self.x_nodes, self.k_nodes
            P = np.concatenate([np.zeros((4, 1)), np.cumsum(np.stack([k * x**m for m in range(4)]), axis=1)],
                               axis=1)
            object.__setattr__(self, "_prefix_cache", P)
        return P

    def f(self, X: np.ndarray, u, K=None) -> np.ndarray:
        """Right-hand sides (n, N); ``u`` a scalar or one speed ratio per state, ``K``
        optionally one gain vector per state (n, N) instead of the field's own."""
        X = np.asarray(X, dtype=float)
        p = self.model
        th, w, q, z, U, tnh, ds, st, ct, Z, M = self._parts(X, u, K)
        if self.drag:
            _, Zc, Mc = self._drag(w, q)
            Z, M = Z + Zc, M + Mc
        wd, qd = p.solve_accelerations(Z, M)
        rows = [q, wd, qd, w * ct - U * st]
        if self.n_gains == 5:
            rows.append(z)  # z_I' = z
        if self.servo:
            rows.append(self._rate((ds - X[self.n_gains]) / p.T_a)[0])
        if self.model.observer is not None:
            rows.extend(self._observer_rows(X, X[self.n_gains] if self.servo else ds))
        return np.stack(rows)

    def jac(self, X: np.ndarray, u: float) -> np.ndarray:
        X = np.asarray(X, dtype=float)
        p = self.model
        th, w, q, z, U, tnh, ds, st, ct, Z, M = self._parts(X, u)
        N, n, ng = X.shape[1], self.n, self.n_gains
        Kx = self.K[None, :] if self.schedule is None else self._gains(u, N).T  # (1 or N, ng)
        dds = np.zeros((N, n))
        dds[:, self._fb] = -(1.0 - tnh * tnh)[:, None] * Kx  # d delta_c / dx
        if self.servo:  # the forces take the servo's angle; its rate, the command
            dpl = np.zeros((N, n))
            dpl[:, ng] = 1.0
            _, drate = self._rate((ds - X[ng]) / p.T_a)
        else:
            dpl = dds
        dZ = (U * U * p.Z_delta) * dpl
        dM = (U * U * p.M_delta) * dpl
        dZ[:, 1] += U * p.Z_w
        dZ[:, 2] += U * (p.m + p.Z_q) + 2 * q * (p.m * p.z_G)
        dM[:, 0] += st * (p.x_GB * p.W) - ct * (p.z_GB * p.W)
        dM[:, 1] += -q * (p.m * p.z_G) + U * p.M_w
        dM[:, 2] += U * (p.M_q - p.m * p.x_G) - w * (p.m * p.z_G)
        if self.drag:  # d(k v|v|)/dv = 2 k |v| = 2 k s v
            Q, _, _ = self._drag(w, q)
            dZ[:, 1] += -2 * (w * Q[0] - q * Q[1])
            dZ[:, 2] += 2 * (w * Q[1] - q * Q[2])
            dM[:, 1] += 2 * (w * Q[1] - q * Q[2])
            dM[:, 2] += -2 * (w * Q[2] - q * Q[3])
        J = np.zeros((N, n, n))
        J[:, 0, 2] = 1.0
        J[:, 1, :], J[:, 2, :] = p.solve_accelerations(dZ, dM)
        J[:, 3, 0] = -w * st - U * ct
        J[:, 3, 1] = ct
        if ng == 5:
            J[:, 4, 3] = 1.0
        if self.servo:
            J[:, ng, :] = (drate / p.T_a)[:, None] * dds
            J[:, ng, ng] -= drate / p.T_a
        obs = p.observer
        if obs is not None:  # the observer's rows: constant, and the plane angle through B0
            n_p = ng + (1 if self.servo else 0)
            J[:, n_p:, n_p:] = np.asarray(obs.F)
            J[:, n_p:, list(obs.measured)] += np.asarray(obs.L)
            J[:, n_p:, :] += np.asarray(obs.B0)[None, :, None] * dpl[:, None, :]
        return J

    def dfdp(self, X: np.ndarray, u: float) -> np.ndarray:
        X = np.asarray(X, dtype=float)
        p = self.model
        th, w, q, z, U, tnh, ds, st, ct, Z, M = self._parts(X, u)
        ng = self.n_gains
        dp = X[ng] if self.servo else ds
        dZ = q * (p.m + p.Z_q) + w * p.Z_w + 2 * U * p.Z_delta * dp
        dM = q * (p.M_q - p.m * p.x_G) + w * p.M_w + 2 * U * p.M_delta * dp
        U0 = p.U0  # d/du = U0 d/dU
        dds = None
        if self.schedule is not None:  # the gains move with u: d delta_c/du = -(1 - tanh^2) dK/du . x
            dds = -(1.0 - tnh * tnh) * np.einsum("in,in->n", self._slope(u, X.shape[1]), X[self._fb])
            if not self.servo:
                dZ = dZ + (U * p.Z_delta / U0) * U * dds
                dM = dM + (U * p.M_delta / U0) * U * dds
        wd, qd = p.solve_accelerations(dZ, dM)
        rows = [np.zeros_like(q), wd, qd, -st]
        if ng == 5:
            rows.append(np.zeros_like(q))
        if self.servo:
            if dds is None:
                rows.append(np.zeros_like(q))
            else:
                _, drate = self._rate((ds - X[ng]) / p.T_a)
                rows.append(drate * dds / (p.T_a * U0))
        if p.observer is not None:  # the observer's model is fixed at U0: only the plane angle moves it
            d_plane = np.zeros_like(q) if (self.servo or dds is None) else dds / U0
            rows.extend(np.outer(p.observer.B0, d_plane))
        return U0 * np.stack(rows)


#: The smooth clip's width eps as a share of the rate limit R: the rate of a continued
#: cycle is then within eps ln(2) / 2 = 0.0069 R of the exactly clipped rate.
RATE_WIDTH = 0.02


def dive_plane_field(design: Design | Loop, K=None, *, T_C: float | None = None, drag: bool = True,
                     k0: float = 0.0, rate: str = "smooth") -> DivePlaneField:
    """The vector field of a design's closed loop (its gains, or pole placement at T_C').

    Parameters
    ----------
    design : Design or Loop
        The design, or its loop built once (:class:`~workbench.model.loop.Loop`).
    K : array_like, optional
        Gains (SI, delta = -K x); default the design's.
    T_C : float, optional
        T_C' (dimensionless) of the design's family instead of its own gains.
    drag : bool
        Include the cross-flow drag.
    k0 : float
        Feedforward plane angle (rad), delta = -K x + k0 (trim, Section 5.3).
    rate : {"smooth", "exact"}
        A servo's rate limit as the smooth clip of width :data:`RATE_WIDTH` R
        (continuation), or clipped exactly (simulations).

    Returns
    -------
    DivePlaneField
        f(X, u) and its exact Jacobian on arrays of states, u = U/U0 the parameter.
    """
    from workbench.model.loop import as_loop

    lp = as_loop(design, T_C, K)
    design, model = lp.design, lp.model
    K = lp.K if lp.schedule is not None else lp.gains
    x, wb = design.vehicle.hull.quadrature()
    kd = 0.5 * design.vehicle.rho * design.C_D * wb
    order = np.argsort(x, kind="stable")  # the drag sums need the nodes sorted
    R = design.rate_limit if model.T_a > 0 else None
    width = RATE_WIDTH * R if (R is not None and rate == "smooth") else 0.0
    return DivePlaneField(model=model, K=np.asarray(K, dtype=float), delta_sat=design.delta_sat,
                          x_nodes=np.asarray(x, dtype=float)[order], k_nodes=np.asarray(kd, dtype=float)[order],
                          drag=drag, k0=k0, schedule=lp.schedule, rate_limit=R, rate_width=width)


@dataclass(frozen=True)
class GainFamilyField:
    """The dive-plane closed loop at a fixed speed, parameter p = T_C' of the gain family.

    For continuation in T_C' (a cycle branch at fixed U/U0, the second parameter of
    the map): f(x, T_C') is :class:`DivePlaneField` with the gains K(T_C') of the
    design's family (:func:`workbench.control_law.family_gains`).  d f / d T_C' goes
    through the saturated plane angle only: d delta' / d T_C' = -(1 - tanh^2) (dK/dT_C' . x),
    with dK/dT_C' by a central difference of the (smooth) gain family.

    Attributes
    ----------
    base : DivePlaneField
    u : float
        Speed ratio U/U0 (fixed).
    gains : callable
        T_C' -> K (n,).
    """

    base: DivePlaneField
    u: float
    gains: object
    n: int = field(default=4, init=False)

    def __post_init__(self):
        object.__setattr__(self, "n", self.base.n)

    def _at(self, T: float) -> DivePlaneField:
        from dataclasses import replace

        return replace(self.base, K=np.asarray(self.gains(T), dtype=float))

    def f(self, X: np.ndarray, T: float) -> np.ndarray:
        return self._at(T).f(X, self.u)

    def jac(self, X: np.ndarray, T: float) -> np.ndarray:
        return self._at(T).jac(X, self.u)

    def dfdp(self, X: np.ndarray, T: float) -> np.ndarray:
        h = 1e-4 * max(abs(T), 1e-3)
        dK = (np.asarray(self.gains(T + h)) - np.asarray(self.gains(T - h))) / (2 * h)
        return _dfdK(self._at(T), X, self.u, dK)


def _dfdK(b: DivePlaneField, X: np.ndarray, u: float, dK: np.ndarray) -> np.ndarray:
    """d f / d s for gains moving as dK/ds (n, N): through the saturated plane angle
    only, d delta' / d s = -(1 - tanh^2) dK . x (the gains of ``b`` at s)."""
    X = np.asarray(X, dtype=float)
    p = b.model
    U = u * p.U0
    ng = b.n_gains
    xf = X[b._fb]
    ds = b.delta_sat * np.tanh((b.k0 - np.tensordot(b.K, xf, axes=(0, 0))) / b.delta_sat)
    d = -(1.0 - (ds / b.delta_sat) ** 2) * np.tensordot(dK, xf, axes=(0, 0))
    zero = np.zeros_like(d)
    obs = p.observer
    if b.servo:  # the gains reach the planes through the servo's rate
        _, drate = b._rate((ds - X[ng]) / p.T_a)
        return np.stack([zero] * ng + [drate * d / p.T_a] + ([zero] * 4 if obs is not None else []))
    wd, qd = p.solve_accelerations(U * U * p.Z_delta * d, U * U * p.M_delta * d)
    rows = [zero, wd, qd, zero] + [zero] * (ng - 4)
    if obs is not None:  # the observer takes the plane angle through B0
        rows += [bi * d for bi in obs.B0]
    return np.stack(rows)


def _family_row(design: Design, T: float) -> np.ndarray:
    """The design's gains at T_C' = T (a module-level function: fields pickle, so that a
    fold atlas computed on a worker process comes back)."""
    from workbench.model.control_law import family_gains

    return family_gains(design, [T])[0]


def gain_family_field(design: Design, u_ratio: float, *, drag: bool = True) -> GainFamilyField:
    """The closed loop at U/U0 = ``u_ratio`` as a field in T_C' (see :class:`GainFamilyField`).

    Parameters
    ----------
    design : Design
        The design; its gain family gives the gains at each T_C'.
    u_ratio : float
        The fixed speed ratio U/U0.
    drag : bool
        Include the cross-flow drag.

    Returns
    -------
    GainFamilyField
        f(X, T_C') with the gains of the design's family at each T_C'.
    """
    from workbench.model.control_law import family_gains

    return GainFamilyField(base=dive_plane_field(design, K=family_gains(design, [design.T_C])[0], drag=drag),
                           u=float(u_ratio), gains=partial(_family_row, design))


@dataclass(frozen=True)
class TwoParameterField:
    """The dive-plane closed loop with both map parameters free: p = (U/U0, T_C').

    For continuation of codimension-1 curves of cycles in the map's plane (a fold of
    cycles in (U/U0, T_C'), :mod:`workbench.numerics.fold_continuation`).  At each T_C'
    the field is :class:`DivePlaneField` with the gains K(T_C') of the design's family
    (fixed gains at each T_C'); ``dfdp`` returns the U/U0 derivative
    (:meth:`DivePlaneField.dfdp`) and the T_C' derivative (:class:`GainFamilyField`'s,
    through the plane angle only).  The gains of each T_C' are computed once and kept.

    Attributes
    ----------
    base : DivePlaneField
    gains : callable
        T_C' -> K (n,), the family's gains (SI).
    """

    base: DivePlaneField
    gains: object
    n: int = field(default=4, init=False)

    def __post_init__(self):
        object.__setattr__(self, "n", self.base.n)
        object.__setattr__(self, "_cache", {})

    def _at(self, T: float) -> DivePlaneField:
        from dataclasses import replace

        T = float(T)
        got = self._cache.get(T)
        if got is None:
            if len(self._cache) > 64:
                self._cache.clear()
            got = self._cache[T] = replace(self.base, K=np.asarray(self.gains(T), dtype=float))
        return got

    def f(self, X: np.ndarray, p) -> np.ndarray:
        return self._at(p[1]).f(X, p[0])

    def jac(self, X: np.ndarray, p) -> np.ndarray:
        return self._at(p[1]).jac(X, p[0])

    def _dK(self, T: float) -> np.ndarray:
        """dK/dT_C' by a central difference of the (smooth) family, kept per T_C'."""
        T = float(T)
        got = self._cache.get(("dK", T))
        if got is None:
            h = 1e-4 * max(abs(T), 1e-3)
            got = self._cache[("dK", T)] = (np.asarray(self.gains(T + h)) - np.asarray(self.gains(T - h))) / (2 * h)
        return got

    def dfdp(self, X: np.ndarray, p) -> np.ndarray:
        """(2, n, N): d f / d(U/U0) and d f / d T_C' (through the plane angle only:
        d delta' / d T_C' = -(1 - tanh^2) dK/dT_C' . x)."""
        u, T = float(p[0]), float(p[1])
        b = self._at(T)
        return np.stack([b.dfdp(X, u), _dfdK(b, X, u, self._dK(T))])


def two_parameter_field(design: Design, *, drag: bool = True) -> TwoParameterField:
    """The design's closed loop as a field in (U/U0, T_C') (see :class:`TwoParameterField`).

    Parameters
    ----------
    design : Design
        A design with fixed gains at each T_C' (not a gain schedule).
    drag : bool
        Include the cross-flow drag.

    Returns
    -------
    TwoParameterField
        f(X, (U/U0, T_C')) with the gains of the design's family at each T_C'.
    """
    from workbench.model.control_law import family_gains

    if design.gain_schedule is not None:
        raise ValueError("a fold curve in (U/U0, T_C') needs fixed gains at each T_C'; this design is a gain schedule")
    return TwoParameterField(base=dive_plane_field(design, K=family_gains(design, [design.T_C])[0], drag=drag),
                             gains=partial(_family_row, design))
