"""The nonlinear closed loop in the vertical plane (eqns 1-4 with eqns 14 and 21).

Forces in body axes (x forward, z down), the vehicle neutrally buoyant (W = B):

    Z = (m + Z_q) U q + m z_G q^2 + Z_w U w + Z_cf + U^2 Z_delta delta'
    M = (M_q - m x_G) U q - m z_G w q + M_w U w + M_cf
        - x_GB W cos(theta) - z_GB W sin(theta) + U^2 M_delta delta'

with the plane angle saturated as in eqn (21), delta' = delta_sat tanh(delta/delta_sat),
delta = -K x, and the cross-flow drag over the hull's local beam b(x),

    Z_cf = -1/2 rho C_D  int b(x) v |v| dx,     v = w - x q,
    M_cf = -int x dZ_cf = +1/2 rho C_D  int b(x) x v |v| dx,

signed by M = -x Z (the paper's printed eqn 2 has the opposite sign; with this sign
the cross-flow damps pitch, d M_cf / d q = -rho C_D int b x^2 |v| dx <= 0).  Then
(w_dot, q_dot) follow from the constant mass matrix, theta_dot = q and
z_dot = -U sin(theta) + w cos(theta).

The smooth part (everything but the cross-flow drag, which is not three times
differentiable) is written once, against an ``ops`` namespace, and evaluated on plain
floats, on numpy arrays and on Taylor jets (:mod:`workbench.jets`).  The jets give the
Jacobian and the multilinear forms B and C at the equilibrium exactly: that is the
third-order model of Section 4.2 (eqns 22-28), derived, not typed in.

A plane servo (the model's lag T_a > 0, ``[actuator] time_constant``) makes the plane
angle delta' a state, appended last: the forces take it in place of the saturated
command, and

    delta'_dot = rate((delta_c - delta') / T_a),   delta_c = delta_sat tanh((k0 - K x) / delta_sat),

with rate(v) = v, or clipped to +-R with a rate limit R (``rate_limit_deg_s``).  The rate
limit is exactly inactive near the equilibrium (|v| < R there), so it adds nothing to
the Taylor coefficients: :func:`smooth_rhs` omits it, :meth:`ClosedLoop.rhs` applies it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from itertools import product

import numpy as np

from workbench._checks import SPEED, T_C_PRIME, checked, design_or_loop, flag, gains, optional
from workbench.model.design import Design
from workbench.model.dynamics import ReducedModel
from workbench.model.loop import Loop, as_loop
from workbench.numerics.jets import Jet, JetOps, NumpyOps

__all__ = ["ClosedLoop", "closed_loop", "taylor_tensors", "directional_derivatives", "MathOps",
           "smooth_rhs"]


class MathOps:
    """Elementary functions for scalars (fast path of the simulation)."""

    sin = staticmethod(math.sin)
    cos = staticmethod(math.cos)
    tanh = staticmethod(math.tanh)


def smooth_rhs(x, U, K, p: ReducedModel, delta_sat: float, ops=NumpyOps, k0=0.0):
    """Right-hand side without the cross-flow drag (eqns 1-4 with the control law, eqn 14).

    Parameters
    ----------
    x : sequence of 4 or 5
        theta (rad), w (m/s), q (rad/s), z (m) and, for an autopilot with integral
        action on depth, z_I (m s), the integral of the depth error: floats, arrays or jets.
    U : float or array
        Speed (m/s).
    K : sequence of the same length as x
        Gains, delta = -K x.
    p : ReducedModel
        The plant's reduced coefficients.
    delta_sat : float
        Saturation angle (rad) of eqn (21).
    ops : namespace with sin, cos, tanh
        The functions for ``x``'s kind: numpy's, or the jets' (:mod:`workbench.numerics.jets`).
    k0 : float
        Feedforward plane angle (rad) of eqn (55), delta = -K x + k0 (trim, Section 5.3).

    Returns
    -------
    list of 4 or 5 (one more with a servo)
        theta_dot, w_dot, q_dot, z_dot (and z_I_dot = z; and the plane angle's rate,
        rad/s, with a servo: ``x`` then holds the plane angle last), of ``x``'s kind.
    """
    ng = len(K)
    obs = p.observer
    n_obs = 4 if obs is not None else 0
    theta, w, q, z = x[:4]
    servo = len(x) - n_obs > ng  # the plane angle is a state: the forces take it, not the command
    fb = x[ng + (1 if servo else 0):][:4] if obs is not None else x[:4]  # the observer's estimates are fed back
    delta = k0 - (fb[0] * K[0] + fb[1] * K[1] + fb[2] * K[2] + fb[3] * K[3])
    if ng == 5:  # the integral state's equation is part of the closed loop
        delta = delta - x[4] * K[4]
    d_sat = ops.tanh(delta * (1.0 / delta_sat)) * delta_sat
    d_plane = x[ng] if servo else d_sat
    st, ct = ops.sin(theta), ops.cos(theta)
    Uq, Uw, U2 = q * U, w * U, U * U
    Z = Uq * (p.m + p.Z_q) + q * q * (p.m * p.z_G) + Uw * p.Z_w + d_plane * (U2 * p.Z_delta)
    M = (Uq * (p.M_q - p.m * p.x_G) - w * q * (p.m * p.z_G) + Uw * p.M_w
         - ct * (p.x_GB * p.W) - st * (p.z_GB * p.W) + d_plane * (U2 * p.M_delta))
    w_dot, q_dot = p.solve_accelerations(Z, M)
    z_dot = w * ct - st * U
    out = [q, w_dot, q_dot, z_dot]
    if ng == 5:
        out.append(z)
    if servo:
        out.append((d_sat - x[ng]) * (1.0 / p.T_a))
    if obs is not None:  # x_hat' = (A0 - L C) x_hat + B0 delta + L y: linear, any kind of x
        for i in range(4):
            r = d_plane * obs.B0[i]
            for j in range(4):
                r = r + fb[j] * obs.F[i][j]
            for j, k in enumerate(obs.measured):
                r = r + x[k] * obs.L[i][j]
            out.append(r)
    return out


@dataclass(frozen=True)
class ClosedLoop:
    """The nonlinear closed loop of one design at speed U with gains K.

    Attributes
    ----------
    design : Design
    model : ReducedModel
    U : float
        Actual speed (m/s).
    K : tuple of 4 or 5 float
        Gains (delta = -K x), designed at U0; five with integral action on depth, whose
        fifth state z_I (m s) obeys z_I' = z (see :func:`smooth_rhs`).
    drag : bool
        Include the cross-flow drag integrals (True for the full model).
    k0 : float
        Feedforward plane angle (rad).
    rate_limit : float or None
        The plane servo's rate limit (rad/s), applied exactly (a clipped rate) by
        :meth:`rhs`; None for none.  Only with a servo (``model.T_a > 0``).
    """

    design: Design
    model: ReducedModel
    U: float
    K: tuple
    drag: bool = True
    k0: float = 0.0
    rate_limit: float | None = None
    _x: np.ndarray = field(default=None, init=False, repr=False, compare=False)
    _kd: np.ndarray = field(default=None, init=False, repr=False, compare=False)
    _xs: list = field(default=None, init=False, repr=False, compare=False)
    _P: list = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self):
        x, wb = self.design.vehicle.hull.quadrature()
        kd = 0.5 * self.design.vehicle.rho * self.design.C_D * wb
        object.__setattr__(self, "_x", x)
        object.__setattr__(self, "_kd", kd)
        # the drag sums in closed form (see workbench.vectorfield): nodes sorted, prefix
        # sums of k x^m, so the scalar right-hand side needs no loop over the hull
        order = np.argsort(x, kind="stable")
        xs, ks = x[order], kd[order]
        P = np.concatenate([np.zeros((4, 1)), np.cumsum(np.stack([ks * xs**m for m in range(4)]), axis=1)], axis=1)
        object.__setattr__(self, "_xs", xs.tolist())
        object.__setattr__(self, "_P", [row.tolist() for row in P])

    @property
    def n_gains(self) -> int:
        """Gains: 4, or 5 with the integral of the depth error."""
        return len(self.K)

    @property
    def servo(self) -> bool:
        """The plane angle is a state (a servo lag, ``model.T_a > 0``)."""
        return self.model.T_a > 0

    @property
    def observer(self) -> bool:
        """The autopilot feeds back an observer's estimates (the last four states)."""
        return self.model.observer is not None

    @property
    def n(self) -> int:
        """Number of states: 4, or 5 with the integral of the depth error; one more
        (the plane angle) with a servo; four more (the estimates) with an observer."""
        return len(self.K) + (1 if self.servo else 0) + (4 if self.observer else 0)

    @property
    def state_names(self) -> list[str]:
        from workbench.model.plant import loop_state_names

        return loop_state_names(self.model, self.n_gains)

    def fed_back(self, x) -> np.ndarray:
        """The states the gains act on, (n_gains, ...): the states themselves, or the
        observer's estimates (and z_I)."""
        from workbench.model.plant import feedback_indices

        return np.asarray(x, dtype=float)[feedback_indices(self.model, self.n_gains)]

    def _rate_active(self, x) -> bool:
        """The servo's rate limit holds at state x (its commanded rate exceeds it)."""
        if not self.servo or self.rate_limit is None:
            return False
        v = (float(self.plane_command(x)) - float(x[self.n_gains])) / self.model.T_a
        return abs(v) > self.rate_limit

    def _drag_scalar(self, w: float, q: float) -> tuple[float, float]:
        """(Z_cf, M_cf) for one state, from the prefix sums (exactly the hull sums)."""
        from bisect import bisect_left, bisect_right

        P = self._P
        if q > 0:
            j = bisect_left(self._xs, w / q)
            Q = [2 * P[m][j] - P[m][-1] for m in range(4)]
        elif q < 0:
            j = bisect_right(self._xs, w / q)
            Q = [P[m][-1] - 2 * P[m][j] for m in range(4)]
        else:
            sg = (w > 0) - (w < 0)
            Q = [sg * P[m][-1] for m in range(4)]
        sv2 = w * w * Q[0] - 2 * w * q * Q[1] + q * q * Q[2]
        xsv2 = w * w * Q[1] - 2 * w * q * Q[2] + q * q * Q[3]
        return -sv2, xsv2

    # -- right-hand sides ---------------------------------------------------------
    def drag_accelerations(self, w, q):
        """(w_dot, q_dot) (m/s^2, rad/s^2) of the cross-flow drag alone; w, q any shape."""
        w = np.asarray(w, dtype=float)
        q = np.asarray(q, dtype=float)
        v = w[..., None] - self._x * q[..., None]
        f = self._kd * v * np.abs(v)
        Z = -f.sum(axis=-1)
        M = (f * self._x).sum(axis=-1)
        p = self.model
        return p.solve_accelerations(Z, M)

    def rhs(self, t: float, x) -> np.ndarray:
        """dx/dt of the full model at state x = [theta, w, q, z(, z_I)] (a scipy-style f(t, x))."""
        xs = [float(v) for v in x]
        w, q = xs[1], xs[2]
        out = smooth_rhs(xs, self.U, self.K, self.model, self.design.delta_sat, MathOps,
                         self.k0)
        self.clip_rate(out)
        if self.drag:
            Zd, Md = self._drag_scalar(w, q)
            p = self.model
            wd, qd = p.solve_accelerations(Zd, Md)
            out[1] += wd
            out[2] += qd
        return np.array(out)

    def clip_rate(self, out: list) -> list:
        """Clip the plane angle's rate (entry ``n_gains`` of a right-hand side ``out``, rad/s)
        to the servo's rate limit, exactly, in place; unchanged without one."""
        if self.servo and self.rate_limit is not None:
            i = self.n_gains
            out[i] = min(max(out[i], -self.rate_limit), self.rate_limit)
        return out

    def plane_command(self, x) -> np.ndarray:
        """The commanded plane angle delta_c (rad) after saturation, for states x (n, ...)."""
        x = np.asarray(x, dtype=float)
        delta = self.k0 - np.tensordot(np.asarray(self.K), self.fed_back(x), axes=(0, 0))
        s = self.design.delta_sat
        return s * np.tanh(delta / s)

    def plane_angle(self, x) -> np.ndarray:
        """Stern-plane angle delta' (rad), for states x (n, ...): the saturated command,
        or the servo's state."""
        x = np.asarray(x, dtype=float)
        if self.servo:
            return x[self.n_gains]
        return self.plane_command(x)

    def jacobian(self, x) -> np.ndarray:
        """d f / d x at state x (1/s etc.); the drag's derivative, 2|v|, is continuous."""
        x = np.asarray(x, dtype=float)
        n = self.n
        e = np.eye(n)
        jets = [Jet.variable(np.full(n, x[i]), e[i]) for i in range(n)]  # all n directions
        out = smooth_rhs(jets, self.U, self.K, self.model, self.design.delta_sat, JetOps, self.k0)
        J = np.array([o.c[1] if isinstance(o, Jet) else np.zeros(n) for o in out])
        if self._rate_active(x):  # the clipped rate does not move with the state
            J[self.n_gains] = 0.0
        if self.drag:
            v = x[1] - self._x * x[2]
            g = 2 * self._kd * np.abs(v)  # d(kd v|v|)/dv
            p = self.model
            dZ_dw, dZ_dq = -g.sum(), (g * self._x).sum()
            dM_dw, dM_dq = (g * self._x).sum(), -(g * self._x**2).sum()
            (a, b), (c, d) = p.solve_accelerations(dZ_dw, dM_dw), p.solve_accelerations(dZ_dq, dM_dq)
            J[1, 1] += a
            J[2, 1] += b
            J[1, 2] += c
            J[2, 2] += d
        return J

    # -- third-order model ------------------------------------------------------------
    def taylor(self):
        """(J, B, C) of the smooth part at the equilibrium x = 0.

        f(x) = J x + B(x, x) / 2 + C(x, x, x) / 6 + O(|x|^4), with B[i, j, k] and
        C[i, j, k, l] the symmetric second and third derivatives.
        """
        J, B, C = taylor_tensors(self.model, np.array([self.U]), np.asarray(self.K)[None, :],
                                 self.design.delta_sat)
        return J[0], B[0], C[0]

    def third_order_rhs(self, t: float, x) -> np.ndarray:
        """The paper's third-order model (eqns 23-28): f = A x + g(x), from ``taylor``."""
        J, B, C = self.taylor()
        x = np.asarray(x, dtype=float)
        return (J @ x + 0.5 * np.einsum("ijk,j,k->i", B, x, x)
                + np.einsum("ijkl,j,k,l->i", C, x, x, x) / 6.0)

    # -- python-control -----------------------------------------------------------
    def nlsys(self):
        """The closed loop as a python-control ``NonlinearIOSystem``.

        Input ``d_w``: an external heave acceleration (m/s^2) added to w_dot, e.g. a
        disturbance; outputs: the states (four, or five with integral action).
        """
        import control

        def upd(t, x, u, params):
            dx = self.rhs(t, x)
            dx[1] += u[0]
            return dx

        return control.nlsys(upd, None, states=self.state_names, inputs=["d_w"],
                             outputs=self.state_names, name="dive_plane_closed_loop")


def closed_loop(design: Design | Loop, u_ratio: float, K=None, *, T_C: float | None = None,
                drag: bool = True) -> ClosedLoop:
    """The nonlinear closed loop at U = u_ratio U0 with the design's gains (or K, or pole placement at T_C').

    Parameters
    ----------
    design : Design or Loop
        The design, or its loop built once (:class:`~workbench.model.loop.Loop`).
    u_ratio : float
        Speed ratio U/U0.
    K : array_like, optional
        Gains (SI, delta = -K x; 4, or 5 with integral action); default the design's.
    T_C : float, optional
        T_C' (dimensionless) of the design's family instead of its own gains.
    drag : bool
        Include the cross-flow drag.

    Returns
    -------
    ClosedLoop
        Its right-hand side, plane angle, Jacobian and Taylor coefficients.
    """
    lp = as_loop(design, T_C, K).frozen(u_ratio)  # a schedule flies its gains at this speed
    return ClosedLoop(design=lp.design, model=lp.model, U=float(u_ratio) * lp.design.U0, K=lp.K, drag=drag,
                      rate_limit=lp.design.rate_limit if lp.model.T_a > 0 else None)


@lru_cache(maxsize=None)
def _directions(n: int = 4):
    """Polarization directions for all (j, k) and (j, k, l) index tuples of n states."""
    e = np.eye(n)
    pairs = list(product(range(n), repeat=2))
    triples = list(product(range(n), repeat=3))
    d2 = [e[j] + e[k] for j, k in pairs] + [e[j] - e[k] for j, k in pairs]
    d3 = []
    for j, k, h in triples:
        d3 += [e[j] + e[k] + e[h], e[j] + e[k] - e[h], e[j] - e[k] + e[h], e[j] - e[k] - e[h]]
    return pairs, triples, np.array([*e, *d2, *d3])


def taylor_tensors(p: ReducedModel, U, K, delta_sat: float):
    """Jacobian and multilinear forms of the smooth right-hand side at x = 0, batched.

    Parameters
    ----------
    p : ReducedModel
        Reduced coefficients of the design.
    U : array (N,)
        Speeds (m/s).
    K : array (N, n)
        Gains; n = 4, or 5 with integral action on depth.
    delta_sat : float
        Saturation angle (rad) of eqn (21).

    Returns
    -------
    J : (N, n, n);  B : (N, n, n, n);  C : (N, n, n, n, n)
        (n + 1 with a servo, ``p.T_a > 0``: the plane angle after the plant's states;
        four more with an observer, its estimates last.)
        ``f(x) = J x + B(x,x)/2 + C(x,x,x)/6 + ...`` for each of the N closed loops.
    """
    U = np.asarray(U, dtype=float)
    K = np.asarray(K, dtype=float)
    ng = K.shape[1]
    ns = ng + (1 if p.T_a > 0 else 0) + (4 if p.observer is not None else 0)  # the plane angle, the estimates
    pairs, triples, dirs = _directions(ns)
    N, nd = len(U), len(dirs)
    jets = [Jet.variable(np.zeros((N, nd)), np.broadcast_to(dirs[:, i], (N, nd))) for i in range(ns)]
    out = smooth_rhs(jets, U[:, None], [K[:, i:i + 1] for i in range(ng)], p, delta_sat, JetOps)
    c = np.stack([o.c if isinstance(o, Jet) else Jet._lift(o, jets[0].c) for o in out], axis=-1)
    # c: (order, N, n_dirs, n outputs)
    J = np.transpose(c[1, :, :ns, :], (0, 2, 1))
    D2 = 2 * c[2]  # D^2 f[v, v]
    D3 = 6 * c[3]
    B = np.empty((N, ns, ns, ns))
    m = len(pairs)
    for idx, (j, k) in enumerate(pairs):
        B[:, :, j, k] = (D2[:, ns + idx] - D2[:, ns + m + idx]) / 4
    C = np.empty((N, ns, ns, ns, ns))
    base = ns + 2 * m
    for idx, (j, k, h) in enumerate(triples):
        d = D3[:, base + 4 * idx: base + 4 * idx + 4]
        C[:, :, j, k, h] = (d[:, 0] - d[:, 1] - d[:, 2] + d[:, 3]) / 24
    return J, B, C


def directional_derivatives(p: ReducedModel, U, K, delta_sat: float, V):
    """D^2 f[v, v] and D^3 f[v, v, v] at x = 0 for (complex) directions v, batched.

    Parameters
    ----------
    p : ReducedModel
        Reduced coefficients of the design.
    U : array (N,)
        Speeds (m/s).
    K : array (N, n)
        Gains; n = 4, or 5 with integral action on depth.
    delta_sat : float
        Saturation angle (rad) of eqn (21).
    V : array (N, m, n)
        m directions per closed loop (complex allowed: the smooth part is analytic).

    Returns
    -------
    D2, D3 : arrays (N, m, n)
    """
    U = np.asarray(U, dtype=float)
    K = np.asarray(K, dtype=float)
    V = np.asarray(V)
    zero = np.zeros(V.shape[:2], dtype=V.dtype)
    ng = K.shape[1]
    ns = ng + (1 if p.T_a > 0 else 0) + (4 if p.observer is not None else 0)  # the plane angle, the estimates
    jets = [Jet.variable(zero, V[..., i]) for i in range(ns)]
    out = smooth_rhs(jets, U[:, None], [K[:, i:i + 1] for i in range(ng)], p, delta_sat, JetOps)
    c = np.stack([o.c if isinstance(o, Jet) else Jet._lift(o, jets[0].c) for o in out], axis=-1)
    return 2 * c[2], 6 * c[3]


@checked(design=design_or_loop, U=optional(SPEED), K=optional(gains()), T_C=optional(T_C_PRIME), drag=flag)
def closed_loop_system(design: Design | Loop, U: float | None = None, *, K=None, T_C: float | None = None,
                       drag: bool = True):
    """The nonlinear closed loop (the full model, eqns 1-4 with saturation and drag) at
    speed U as a python-control ``NonlinearIOSystem`` (``wb.closed_loop``).

    Parameters
    ----------
    design : Design or Loop
        The design, or its loop built once (:class:`~workbench.model.loop.Loop`).
    U : float, optional
        Speed (m/s); default U0.
    K : array_like, optional
        Gains (delta = -K x, SI); default the design's.
    T_C : float, optional
        T_C' of the design's controller family instead of its own gains.
    drag : bool
        Keep the cross-flow drag.

    Returns
    -------
    control.NonlinearIOSystem
        States and outputs ``theta, w, q, z`` (and ``z_I``), input ``d_w`` (m/s^2).
    """
    lp = as_loop(design, T_C, K)
    u_ratio = 1.0 if U is None else float(U) / lp.design.U0
    return closed_loop(lp, u_ratio, drag=drag).nlsys()
