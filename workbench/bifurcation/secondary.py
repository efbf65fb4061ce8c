"""The Hopf curves of the pitchfork's secondary equilibria (issue 24, item 5).

Level flight, the map's equilibrium, survives every pitchfork P; off it, where its real
eigenvalue mu1 has crossed zero, a pair of secondary equilibria x = w0 q0 + O(w0^3)
branches off (a steady pitch with the planes holding a depth offset: q0 is mostly
depth).  At a zero-Hopf (ZH) point of the map, where P meets a Hopf curve, the
secondary equilibria are born with a critical pair of their own, and a curve of their
Hopf points leaves the ZH point.  Its unfolding (:func:`.unfolding._pitchfork_hopf`):

    mu1 = -g300 w0^2 / 6,    mu2 + Re g110 w0 + Re g210 w0^2 / 2 = 0,

with mu1, mu2 the level equilibrium's real eigenvalue and critical pair's real part at
the same parameters.  The map shows level flight only: these curves are where the
*secondary* equilibria gain or lose stability, and where cycles of the Hopf curves
through the ZH point can end, shrinking onto one of them.

Each curve is continued by pseudo-arclength in (x, U/U0, T_C') on the defining system

    f(x; U/U0, T_C') = 0   (4 equations: an equilibrium of the smooth model),
    Delta_3(J(x)) = c1 c2 c3 - c1^2 - c0 c3^2 = 0,   omega^2 = c1 / c3 > 0,

with J(x) the Jacobian at x (jets, exact), c its characteristic polynomial's
coefficients, normalised by the size of the terms.  Delta_3 also vanishes for a real
pair +-a (c1 / c3 < 0): the curve ends where omega^2 falls towards 0, and where the
equilibrium comes back to level flight (another ZH point).  Started from the
unfolding's point at a small w0 on either side (the two secondary equilibria are not
mirror images: Re g110 w0 is odd), corrected with w0 = <p0, x> held, then followed
outwards.  Every point is confirmed by the eigenvalues of J there (a pair within
1e-7 omega of the axis and |f| at rounding); the first point that fails ends the curve.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from workbench.model.design import Design
from workbench.model.dynamics import reduced_model
from workbench.model.family import family_gains_at
from workbench.model.nonlinear import smooth_rhs
from workbench.numerics.jets import Jet, JetOps
from workbench.numerics.polynomials import delta3_quartic

__all__ = ["SecondaryHopfCurve", "curve_through", "secondary_hopf_curves", "secondary_l1"]

#: the first corrected point's |w0|, as a fraction of the depth offset that saturates the planes
START_FRACTION = 0.02
#: a point is confirmed where the pair's real part is within this fraction of omega
CONFIRM = 1e-7
#: the curve ends where omega^2 falls below this fraction of its value at the ZH point
OMEGA2_END = 1e-3
#: the largest step, in the norm of (x / its scales, U/U0, T_C' / 10)
DS_MAX = 0.05
#: the unfolding's curve is drawn from the ZH point to this many times the first point's |w0|
PREDICTED_REACH = 3.0


@dataclass(frozen=True)
class SecondaryHopfCurve:
    """One curve of Hopf points of a secondary equilibrium, from a ZH point.

    Attributes
    ----------
    label : str
        "Hs1", "Hs2", ...
    zh : tuple of float or None
        (U/U0, T_C') of the ZH point the curve leaves; None for a curve started at a
        Hopf point the scan of the secondary equilibria found (:mod:`.secondary_scan`)
        on no other curve.
    side : int
        +1 or -1: the sign of w0 = <p0, x>, which secondary equilibrium of the pair (for a
        scanned start, the sign of its depth offset z).
    u_ratio, T_C : numpy.ndarray
        The curve's points (U/U0; T_C' dimensionless), from the ZH point outwards (from a
        scanned start: from one end to the other, through the start).
    omega : numpy.ndarray
        The secondary equilibrium's Hopf frequency there (rad/s).
    z, theta_deg : numpy.ndarray
        Its depth offset (m, positive down) and pitch angle (deg).
    l1 : numpy.ndarray
        The first Lyapunov coefficient there (:func:`secondary_l1`; the map's
        normalization): negative, the Hopf bifurcation of the secondary equilibrium is
        supercritical.
    end : str
        Why the curve ends ("window_edge", "omega_to_zero: ...", "max_steps", ...).
    special : tuple of dict
        Its generalized Hopf points (l1 = 0): kind "GH", u_ratio, T_C, omega, z,
        theta_deg, l1 either side and ``real_eigenvalue`` (1/s), the equilibrium's real
        eigenvalue nearest 0 (the slow mode beside the pair: 1e-8 to 1e-2 1/s on the
        shipped designs, small where the depth gain is).
    predicted : numpy.ndarray, shape (k, 2)
        (U/U0, T_C') of the unfolding's curve near the ZH point
        (:func:`.unfolding._pitchfork_hopf`), from the point out to three times the
        first continued point's |w0|; empty for a scanned start.
    start : dict or None
        A scanned start's point: u_ratio, T_C, z (m).
    first_end : str
        A scanned start's other end (the first point's); "" for a ZH point's curve.
    """

    label: str
    zh: tuple
    side: int
    u_ratio: np.ndarray
    T_C: np.ndarray
    omega: np.ndarray
    z: np.ndarray
    theta_deg: np.ndarray
    l1: np.ndarray
    end: str
    special: tuple = ()
    predicted: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))
    kind: str = "secondary_hopf"
    drag: bool = False  # the smooth model's (the map's ZH points are)
    start: dict | None = None
    first_end: str = ""

    @property
    def origin(self) -> str:
        """Where the curve was started, in words."""
        if self.zh is not None:
            return f"from the ZH point ({self.zh[0]:.4g}, {self.zh[1]:.4g})"
        at = f"({self.start['u_ratio']:.4g}, {self.start['T_C']:.4g})"
        return f"from a Hopf point of the secondary equilibria's scan at {at}"

    def to_dict(self) -> dict:
        """The curve as a boundary of the map's JSON (docs/json.md): ``points`` hold the
        secondary equilibrium's pitch angle ``theta_deg`` and depth offset ``z`` (m), not a
        cycle's amplitude."""
        if self.zh is not None:
            start = {"kind": "ZH", "u_ratio": float(self.zh[0]), "T_C": float(self.zh[1]), "side": int(self.side)}
            first = (f"ZH: the secondary equilibria are born at the zero-Hopf point U/U0 {self.zh[0]:.6f}, "
                     f"T_C' {self.zh[1]:.6f}")
        else:
            start = {"kind": "scan", "u_ratio": float(self.start["u_ratio"]), "T_C": float(self.start["T_C"]),
                     "z": float(self.start["z"]), "side": int(self.side)}
            first = self.first_end
        return {"label": self.label, "kind": self.kind, "drag": False, "from": start, "ends": [first, self.end],
                "special": [dict(sp) for sp in self.special],
                "points": [{"T_C": float(t), "u_ratio": float(u), "omega": float(w), "l1": float(l1),
                            "theta_deg": float(th), "z": float(z)}
                           for u, t, w, z, th, l1 in zip(self.u_ratio, self.T_C, self.omega, self.z, self.theta_deg,
                                                         self.l1, strict=True)],
                "predicted": [{"u_ratio": float(u), "T_C": float(t)} for u, t in self.predicted]}

    def text(self) -> str:
        gh = "".join(f"; GH at ({sp['u_ratio']:.6g}, {sp['T_C']:.6g}), depth offset {sp['z']:.3g} m"
                     for sp in self.special)
        depth = (f", depth offset {np.min(np.abs(self.z)):.3g}-{np.max(np.abs(self.z)):.3g} m" if len(self.z)
                 else "")
        ends = f"ends {self.first_end} / {self.end}" if self.zh is None else f"ends {self.end}"
        return (f"{self.label}: Hopf points of the secondary equilibrium ({'+' if self.side > 0 else '-'} side) "
                f"{self.origin}, {len(self.u_ratio)} points{depth}{gh}; {ends}")

    def distance(self, u_ratio: float, T_C: float) -> float:
        """The distance (U/U0, and T_C'/10) from a point to the nearest point of the curve."""
        if not len(self.u_ratio):
            return float("inf")
        return float(np.min(np.hypot(self.u_ratio - u_ratio, (self.T_C - T_C) / 10)))


class _Defining:
    """The defining system's values at a batch of points (x, U/U0, T_C')."""

    def __init__(self, design: Design):
        self.design, self.model = design, reduced_model(design)

    def __call__(self, X: np.ndarray, u: np.ndarray, T: np.ndarray):
        """(f (m, 4) in the states' units per s, J (m, 4, 4), c (m, 4): c0..c3)."""
        m, n = X.shape
        K = family_gains_at(self.design, T, u)  # (m, 4)
        e = np.eye(n)
        jets = [Jet.variable(np.repeat(X[:, i], n), np.tile(e[i], m), order=1) for i in range(n)]
        rep = [np.repeat(K[:, j], n) for j in range(n)]
        out = smooth_rhs(jets, np.repeat(u * self.design.U0, n), rep, self.model, self.design.delta_sat, JetOps)
        f = np.stack([o.c[0].reshape(m, n)[:, 0] for o in out], axis=1)
        J = np.stack([o.c[1].reshape(m, n) for o in out], axis=1)
        return f, J, _charpoly(J)


def _charpoly(J: np.ndarray) -> np.ndarray:
    """c0..c3 of det(s I - J) = s^4 + c3 s^3 + c2 s^2 + c1 s + c0 (Faddeev-LeVerrier, batched)."""
    n = J.shape[-1]
    eye = np.eye(n)
    Mk = J
    c = []
    for k in range(1, n + 1):
        ck = -np.trace(Mk, axis1=-2, axis2=-1) / k
        c.append(ck)
        if k < n:
            Mk = J @ (Mk + ck[:, None, None] * eye)
    return np.stack(c[::-1], axis=1)  # c[k-1] is the coefficient of s^(n-k)


def _hopf_value(c: np.ndarray) -> np.ndarray:
    """Delta_3 over the size of its terms (dimensionless)."""
    c0, c1, c2, c3 = c.T
    size = np.abs(c1 * c2 * c3) + c1 * c1 + np.abs(c0) * c3 * c3
    return delta3_quartic(c0, c1, c2, c3) / np.where(size > 0, size, 1.0)


def secondary_hopf_curves(design: Design, zh_points, window, *, max_steps: int = 600) -> tuple:
    """The Hopf curves of the secondary equilibria leaving each ZH point (both sides).

    Parameters
    ----------
    design : Design
        A four-state design (the map's ZH points are found for the quartic loop only).
    zh_points : sequence of Codim2Point
        The map's ZH points, each with its ``unfolding`` (``g300`` among its coefficients).
    window : ((u_lo, u_hi), (T_lo, T_hi))
        The map's window (U/U0; T_C'); a curve ends at its edge.
    max_steps : int
        Steps allowed to each curve.

    Returns
    -------
    tuple of SecondaryHopfCurve
        Two per ZH point whose unfolding has the cubic coefficients (``g300`` not 0); a
        curve whose first point does not correct has no points and ends "no_start: ...";
        none for a design of more than four states.
    """
    if design.n_states != 4:
        return ()
    F = _Defining(design)
    out = []
    for zh in zh_points:
        unf = getattr(zh, "unfolding", None)
        co = unf.coefficients if unf is not None else {}
        if not co.get("g300"):
            continue
        tracer = _Tracer(F, zh, co)
        for side in (1, -1):
            got = tracer.follow(window, max_steps, side)
            if got is None:  # said, not left out: the atlas's text and JSON show the curve that did not start
                got = (np.empty((0, 6)), np.empty(0), "no_start: the unfolding's first point did not correct")
            pred = tracer.predicted(side * tracer.w_start * np.linspace(0.0, PREDICTED_REACH, 11))
            out.append(_curve(f"Hs{len(out) + 1}", tracer, *got, zh=(zh.u_ratio, zh.T_C), side=side,
                              predicted=pred[:, 4:6]))
    return tuple(out)


def _curve(label: str, tracer: _Tracer, P: np.ndarray, omega: np.ndarray, end: str, **fields) -> SecondaryHopfCurve:
    """The curve of points P (k, 6) = (x, U/U0, T_C') and frequencies ``omega`` (rad/s),
    with l1 along it and its GH points; ``fields`` the rest of SecondaryHopfCurve's."""
    l1 = secondary_l1(tracer.F, P, omega)
    return SecondaryHopfCurve(label=label, u_ratio=P[:, 4], T_C=P[:, 5], omega=omega, z=P[:, 3],
                              theta_deg=np.degrees(P[:, 0]), l1=l1, end=end,
                              special=tuple(_gh_points(tracer, P, omega, l1)), **fields)


def curve_through(F: _Defining, hopf: dict, window, label: str, *, max_steps: int = 600):
    """The Hopf curve of the secondary equilibrium through a Hopf point a scan found
    (:mod:`.secondary_scan`), both ways.

    Parameters
    ----------
    F : _Defining
        The design's defining system.
    hopf : dict
        The point: ``x`` (theta rad, w m/s, q rad/s, z m), u_ratio, T_C, omega (rad/s).
    window : ((u_lo, u_hi), (T_lo, T_hi))
        The map's window.
    label : str
        The curve's label ("Hs3").
    max_steps : int
        Steps allowed to each direction.

    Returns
    -------
    SecondaryHopfCurve or None
        From its first end to its other through the point (``zh`` None, ``start`` the
        point, ``first_end`` and ``end`` why each end ends); None if the point does not
        correct.
    """
    P = np.concatenate([hopf["x"], [hopf["u_ratio"], hopf["T_C"]]])
    tracer = _Tracer.at_point(F, P, hopf["omega"])
    got = tracer.through(P, window, max_steps)
    if got is None:
        return None
    (Pb, wb, end_b), (Pf, wf, end_f) = got
    if not len(Pf):
        return None
    Pall = np.concatenate([Pb[::-1], Pf[1:]]) if len(Pb) else Pf
    omega = np.concatenate([wb[::-1], wf[1:]]) if len(Pb) else wf
    return _curve(label, tracer, Pall, omega, end_f, zh=None, side=int(np.sign(hopf["z"]) or 1), first_end=end_b,
                  start={"u_ratio": float(hopf["u_ratio"]), "T_C": float(hopf["T_C"]), "z": float(hopf["z"])})


class _Tracer:
    """The continuation of the curves from one ZH point (either side): their unknowns
    P = (x, U/U0, T_C') in physical units, scaled for Newton's method by (sx, the depth's
    scale at least |z|, 1, 10)."""

    def __init__(self, F: _Defining, zh, co: dict):
        from workbench.bifurcation.unfolding import _adjoint, _eigvec

        self.F, self.zh = F, zh
        _, J, _ = F(np.zeros((1, 4)), np.array([zh.u_ratio]), np.array([zh.T_C]))
        self.q0 = np.real(_eigvec(J[0], 0.0))
        self.p0 = np.real(_adjoint(J[0], 0.0, self.q0))
        self.G = _mu_derivative(F, zh)
        z_sat = _z_sat(F.design, zh.u_ratio, zh.T_C)
        self.sx = _scales(F.design, z_sat, 0.1 * max(zh.omega, 1e-3))
        self.w_start = START_FRACTION * z_sat / max(abs(self.q0[3]), 1e-12)  # |w0| of the first point
        self.co, self.omega_ref = co, zh.omega
        self.floor = None  # |x / sx| below which the curve is back at level flight (set by its start)

    @classmethod
    def at_point(cls, F: _Defining, P: np.ndarray, omega: float) -> _Tracer:
        """A tracer for the curve through a Hopf point P = (x, U/U0, T_C') of a secondary
        equilibrium found by a scan (:mod:`.secondary_scan`), not from a ZH point."""
        self = cls.__new__(cls)
        self.F, self.zh, self.co, self.omega_ref = F, None, {}, float(omega)
        self.q0 = self.p0 = self.G = self.w_start = None  # no unfolding: ``follow`` and ``predicted`` do not apply
        self.sx = _scales(F.design, _z_sat(F.design, P[4], P[5]), 0.1 * max(omega, 1e-3))
        self.floor = 0.5 * START_FRACTION
        return self

    def predicted(self, w0) -> np.ndarray:
        """(x, U/U0, T_C') the unfolding gives at w0 (array): x = w0 q0, the parameters from
        mu1 = -g300 w0^2 / 6 and mu2 = -Re g110 w0 - Re g210 w0^2 / 2 through the
        derivative of (mu1, mu2).  Shape (len(w0), 6)."""
        w0 = np.atleast_1d(np.asarray(w0, dtype=float))
        mu = np.stack([-self.co["g300"] * w0 ** 2 / 6, -self.co["g110"] * w0 - 0.5 * self.co["g210"] * w0 ** 2])
        d = np.linalg.solve(self.G, mu).T
        return np.concatenate([w0[:, None] * self.q0[None, :], self.zh.u_ratio + d[:, :1], self.zh.T_C + d[:, 1:]],
                              axis=1)

    def scale(self, P) -> np.ndarray:
        return np.concatenate([self.sx[:3], [max(self.sx[3], abs(P[3]))], [1.0, 10.0]])

    def newton(self, P, scale, row, value):
        """Newton's method on the defining system and the row <row, P / scale> = value.
        Returns (P, tangent) in physical units (the tangent: the null vector of the
        defining system's Jacobian, normalised in the scaled norm), or (None, None)."""
        F, sx = self.F, self.sx

        def system(Yb):  # Yb (m, 6), scaled
            Q = Yb * scale
            f, _, c = F(Q[:, :4], Q[:, 4], Q[:, 5])
            return np.concatenate([f / sx, _hopf_value(c)[:, None]], axis=1)

        Y = P / scale
        for _ in range(12):
            R, jac = _with_jacobian(system, Y)
            A = np.vstack([jac, row])
            try:
                dY = np.linalg.solve(A, -np.concatenate([R, [row @ Y - value]]))
            except np.linalg.LinAlgError:
                return None, None
            Y = Y + dY
            if np.linalg.norm(dY) < 1e-11 * (1 + np.linalg.norm(Y)):
                _, jac = _with_jacobian(system, Y)
                t = np.linalg.solve(np.vstack([jac, row]), np.eye(6)[-1])
                return Y * scale, t / np.linalg.norm(t) * scale
        return None, None

    def follow(self, window, max_steps: int, side: int):
        """(points (k, 6), omega (k,), end) of the curve of the secondary equilibrium on
        ``side`` (the sign of w0): the corrected start, then outwards."""
        w0 = side * self.w_start
        P = self.predicted(w0)[0]
        scale = self.scale(P)
        P, tangent = self.newton(P, scale, np.concatenate([self.p0, [0.0, 0.0]]) * scale, w0)
        if P is None:
            return None
        tangent *= np.sign(tangent[:4] @ self.p0 * side)  # outwards: |w0| grows
        self.floor = 0.5 * np.linalg.norm(P[:4] / self.sx)
        return self.march(P, tangent, window, max_steps)

    def through(self, P: np.ndarray, window, max_steps: int):
        """Both directions of the curve through the point P (a scan's, corrected with its
        T_C' held): ((points, omega, end) backwards, the same forwards), each from P; the
        forward direction is the one in which T_C' grows (U/U0 where T_C' does not move).
        None if P does not correct."""
        scale = self.scale(P)
        row = np.eye(6)[5]
        P, tangent = self.newton(P, scale, row, P[5] / scale[5])
        if P is None:
            return None
        lead = 5 if abs(tangent[5] / scale[5]) > 1e-3 * np.linalg.norm(tangent / scale) else 4
        tangent *= np.sign(tangent[lead])
        return self.march(P, -tangent, window, max_steps), self.march(P, tangent, window, max_steps)

    def march(self, P: np.ndarray, tangent: np.ndarray, window, max_steps: int):
        """(points (k, 6), omega (k,), end): the curve from the corrected point P along
        ``tangent`` (physical units)."""
        points, omegas, ds = [], [], 1e-3
        while len(points) < max_steps:
            if points and _through_level(points[-1][:4], P[:4], self.sx):  # on to the other secondary equilibrium
                a = points[-1][3] / (points[-1][3] - P[3])
                u, T = points[-1][4:6] + a * (P[4:6] - points[-1][4:6])
                return np.array(points), np.array(omegas), (
                    f"level_flight: the secondary equilibrium passes through level flight near ({u:.6g}, {T:.6g}) "
                    "(a zero-Hopf point)")
            if points and np.linalg.norm(P[:4] / self.sx) < self.floor:  # onto level flight's Hopf curve next
                return np.array(points), np.array(omegas), (
                    f"level_flight: the secondary equilibrium returns to level flight near ({P[4]:.6g}, {P[5]:.6g}) "
                    "(a zero-Hopf point)")
            omega = _confirmed(self.F, P, self.sx)
            if omega is None:
                return np.array(points), np.array(omegas), ("unconfirmed: the eigenvalues at the next point do "
                                                            "not show a pair on the axis")
            points.append(P)
            omegas.append(omega)
            u, T = P[4], P[5]
            if not (window[0][0] <= u <= window[0][1] and window[1][0] <= T <= window[1][1]):
                return np.array(points), np.array(omegas), "window_edge"
            if omega * omega < OMEGA2_END * self.omega_ref ** 2:
                return np.array(points), np.array(omegas), (
                    f"omega_to_zero: the pair's frequency falls to {omega:.3g} rad/s at ({u:.6g}, {T:.6g}) "
                    "(a double zero eigenvalue of the secondary equilibrium ahead)")
            scale = self.scale(P)
            t_s = tangent / scale
            t_s /= np.linalg.norm(t_s)
            while True:
                Pn, t_new = self.newton(P + ds * t_s * scale, scale, t_s, t_s @ (P / scale) + ds)
                if Pn is not None:
                    break
                ds /= 2
                if ds < 1e-7:
                    return np.array(points), np.array(omegas), ("no_convergence: Newton's method failed at the "
                                                                "smallest step")
            tangent = t_new * np.sign((t_new / scale) @ t_s)
            P, ds = Pn, min(ds * 1.5, DS_MAX)
        return np.array(points), np.array(omegas), "max_steps"

    def between(self, Pa, Pb, frac: float):
        """The curve's point at the fraction ``frac`` of the chord from Pa to Pb (the
        defining system with the chord's direction held)."""
        scale = self.scale(Pa)
        d = (Pb - Pa) / scale
        d /= np.linalg.norm(d)
        P, _ = self.newton(Pa + frac * (Pb - Pa), scale, d, d @ ((Pa + frac * (Pb - Pa)) / scale))
        return P


def _through_level(xa: np.ndarray, xb: np.ndarray, sx: np.ndarray) -> bool:
    """Whether the chord from xa to xb passes through level flight: z changes sign and
    the chord's x there is under a tenth of the size (in units of sx) of either end."""
    if xa[3] * xb[3] >= 0:
        return False
    x0 = xa + xa[3] / (xa[3] - xb[3]) * (xb - xa)
    return bool(np.linalg.norm(x0 / sx) < 0.1 * max(np.linalg.norm(xa / sx), np.linalg.norm(xb / sx)))


def _scales(design: Design, z_scale: float, q_scale: float = 0.1) -> np.ndarray:
    """Newton's scales of an equilibrium's states (theta rad, w m/s, q rad/s, z m): 0.1
    rad, 0.1 U0, ``q_scale`` and ``z_scale``."""
    return np.array([0.1, 0.1 * design.U0, q_scale, z_scale])


def _z_sat(design: Design, u_ratio: float, T_C: float) -> float:
    """The depth offset (m) whose depth feedback alone saturates the planes at (U/U0, T_C')."""
    K = family_gains_at(design, [T_C], [u_ratio])[0]
    return design.delta_sat / max(abs(float(K[3])), 1e-12)


def _mu_derivative(F: _Defining, zh) -> np.ndarray:
    """d(mu1, mu2) / d(U/U0, T_C') at the ZH point, by central differences on the level
    equilibrium's eigenvalues (mu1 the real one nearest 0, mu2 the pair's real part)."""
    h = np.array([1e-6, 1e-6 * max(1.0, zh.T_C)])
    pts = np.array([[zh.u_ratio + s * h[0] * (k == 0), zh.T_C + s * h[1] * (k == 1)] for k in (0, 1) for s in (1, -1)])
    _, Jp, _ = F(np.zeros((4, 4)), pts[:, 0], pts[:, 1])
    lam = np.linalg.eigvals(Jp)  # (4, 4)
    real = np.take_along_axis(lam, np.argmin(np.abs(lam), axis=1)[:, None], axis=1)[:, 0].real
    pair = np.take_along_axis(lam, np.argmin(np.abs(lam - 1j * zh.omega), axis=1)[:, None], axis=1)[:, 0].real
    mu = np.stack([real, pair], axis=1)
    return np.stack([(mu[0] - mu[1]) / (2 * h[0]), (mu[2] - mu[3]) / (2 * h[1])], axis=1)


def _with_jacobian(system, Y: np.ndarray, h: float = 1e-7):
    """The residual at Y and its Jacobian by central differences, in one batched call."""
    steps = np.concatenate([np.eye(6) * h, -np.eye(6) * h])
    R = system(np.vstack([Y[None, :], Y[None, :] + steps]))
    return R[0], ((R[1:7] - R[7:]) / (2 * h)).T


def _confirmed(F: _Defining, P: np.ndarray, sx: np.ndarray) -> float | None:
    """The Hopf frequency (rad/s) at P = (x, U/U0, T_C') if the eigenvalues there show a
    pair on the axis and f vanishes to rounding (in units of ``sx``); else None."""
    f, J, c = F(P[None, :4], P[4:5], P[5:6])
    lam = np.linalg.eigvals(J[0])
    c0, c1, c2, c3 = c[0]
    if not c1 / c3 > 0:
        return None
    omega = float(np.sqrt(c1 / c3))
    k = int(np.argmin(np.abs(lam - 1j * omega)))
    if (abs(lam[k].real) > CONFIRM * omega or abs(lam[k].imag - omega) > 1e-6 * omega
            or np.max(np.abs(f[0] / sx)) > 1e-9):
        return None
    return omega


def secondary_l1(F: _Defining, P: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """The first Lyapunov coefficient at Hopf points of secondary equilibria (batched).

    Parameters
    ----------
    F : _Defining
        The design's defining system.
    P : numpy.ndarray, shape (k, 6)
        (x, U/U0, T_C') at each point: x the equilibrium (rad, m/s, rad/s, m).
    omega : numpy.ndarray, shape (k,)
        The Hopf frequencies (rad/s).

    Returns
    -------
    numpy.ndarray, shape (k,)
        l1 in the normalization of :func:`.lyapunov.first_lyapunov` (||q|| = 1, <p, q> = 1):
        :func:`.lyapunov.l1_from_forms` on the jets' forms at x.
    """
    from workbench.bifurcation.lyapunov import _critical_vectors, l1_from_forms
    from workbench.numerics.jets import multilinear

    P = np.atleast_2d(P)
    omega = np.asarray(omega, dtype=float)
    K = family_gains_at(F.design, P[:, 5], P[:, 4])
    U = (P[:, 4] * F.design.U0)[:, None]
    xs = P[:, :4]

    def f(x):  # the field about each equilibrium; jets of batch shape (k, m)
        return smooth_rhs([xs[:, i, None] + x[i] for i in range(4)], U, [K[:, j, None] for j in range(4)],
                          F.model, F.design.delta_sat, JetOps)

    _, J, _ = F(xs, P[:, 4], P[:, 5])
    q, p = _critical_vectors(J, omega)
    return l1_from_forms(J, lambda a, b: multilinear(f, [a, b]), lambda a, b, c: multilinear(f, [a, b, c]),
                         omega, q, p)


def _gh_points(tracer: _Tracer, P: np.ndarray, omega: np.ndarray, l1: np.ndarray) -> list:
    """Where l1 changes sign between neighbouring points: the secant method (Illinois) on
    the fraction of the chord, each trial point corrected onto the curve; to |l1| below
    1e-9 of its size either side, or a chord fraction 1e-10 wide."""
    out = []
    for i in np.flatnonzero(np.sign(l1[:-1]) * np.sign(l1[1:]) < 0):
        a, b, fa, fb = 0.0, 1.0, l1[i], l1[i + 1]
        best, side = None, 0
        for _ in range(60):
            c = b - fb * (b - a) / (fb - fa)
            Pc = tracer.between(P[i], P[i + 1], c)
            if Pc is None:
                break
            om = _confirmed(tracer.F, Pc, tracer.sx)
            if om is None:
                break
            fc = float(secondary_l1(tracer.F, Pc[None], np.array([om]))[0])
            best = (Pc, om, fc)
            if abs(fc) < 1e-9 * max(abs(l1[i]), abs(l1[i + 1])) or abs(b - a) < 1e-10:
                break
            if np.sign(fc) == np.sign(fb):
                b, fb = c, fc
                fa = fa / 2 if side == -1 else fa
                side = -1
            else:
                a, fa = c, fc
                fb = fb / 2 if side == 1 else fb
                side = 1
        if best is not None:
            Pc, om, fc = best
            lam = np.linalg.eigvals(tracer.F(Pc[None, :4], Pc[4:5], Pc[5:6])[1][0])
            slow = lam[np.argsort(np.abs(lam.imag))[:2]]  # the two real ones (the pair has +-omega)
            out.append({"kind": "GH", "u_ratio": float(Pc[4]), "T_C": float(Pc[5]), "omega": float(om),
                        "z": float(Pc[3]), "theta_deg": float(np.degrees(Pc[0])), "l1_left": float(l1[i]),
                        "l1_right": float(l1[i + 1]),
                        "real_eigenvalue": float(slow[np.argmin(np.abs(slow))].real)})
    return out
