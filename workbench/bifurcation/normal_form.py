"""Normal forms at the crossings: Hopf (l1, d2, the paper's K) and pitchfork.

Hopf.  With A q = i omega0 q, A^T p = -i omega0 p, ||q||_2 = 1 and <p, q> = conj(p)^T q
= 1, the first Lyapunov coefficient (Kuznetsov's invariant formula, docs/conventions.md) is

    l1 = 1/(2 omega0) Re <p, C(q,q,conj q) - 2 B(q, A^-1 B(q,conj q))
                             + B(conj q, (2 i omega0 I - A)^-1 B(q,q))>,

computed on the third-order model (no cross-flow drag).  On x ~ 2 Re(z q e^{i omega0 t}),
|z| = R, the averaged amplitude equation is

    R' = mu R + d2 R^2 + omega0 l1 R^3,

where mu = Re(lambda) and d2, beyond the paper, is the cycle average of the cross-flow
drag's projection, d2 = <Re(<p, D(2 Re(q e^{i phi}))> e^{-i phi})>_phi.  D is homogeneous
of degree 2 (|v| v) and does not average to zero, so at small amplitude it outweighs
the cubic term.  Without drag (d2 = 0) the small cycle has R^2 = -mu / (omega0 l1).
(an earlier conventions page wrote |z|^2 = -mu / l1; with its own l1, the R' equation above, which
the simulations confirm, gives the factor omega0.)

The paper's K (eqns 29-51): with T = [Im q, Re q, basis of the stable subspace],
||q||_2 = 1, the system in z = T^-1 x is reduced to its centre manifold (a quadratic
z_s = h(z_c), solved from the homological equation, eqns 32-36) and the cubic
coefficients r_ij of the reduced equations give K = (3 r11 + r13 + r22 + 3 r24) / 8.
The averaging of eqn (48)-(50) drops the quadratic terms p_ij of the reduced equations,
whose second-order average (the 1/(16 omega0) term of the Guckenheimer-Holmes
formula) the full coefficient keeps:  K + Q = omega0 l1 / 4  with this scaling of T.
So K and l1 agree in sign whenever |Q| < |K| (in particular when z_G -> 0, since the
only quadratic terms of the model are the z_G q^2 and z_G w q terms), and can disagree
where the quadratic terms dominate.

Pitchfork.  At the reversal speed A r = 0, l^T A = 0, l^T r = 1; on the centre manifold
y' = mu y + e2 y|y| + a3 y^3 with a3 = (1/6) l^T [C(r,r,r) + 3 B(r, w2)] (the paper's
cubic coefficient; B(r, r) = 0 since r has no pitch rate) and e2 = l^T D(r) the
cross-flow drag.  a3 < 0: supercritical (stable secondary equilibria where the level
flight is unstable); a3 > 0: subcritical.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench._checks import T_C_PRIME, checked, design_or_loop, gains, optional
from workbench.bifurcation.lyapunov import (  # noqa: F401  (re-exported: their old home)
    _critical_vectors,
    drag_d2,
    first_lyapunov,
    hopf_l1_batch,
    lyapunov_coefficients,
    model_lyapunov_coefficients,
    paper_K,
)
from workbench.linear.crossings import Crossing, find_crossings
from workbench.model.design import Design
from workbench.model.loop import Loop
from workbench.model.nonlinear import closed_loop

__all__ = ["with_normal_forms", "HopfNormalForm", "PitchforkNormalForm", "hopf_normal_form", "pitchfork_normal_form",
           "first_lyapunov", "hopf_l1_batch", "paper_K", "drag_d2", "normal_forms",
           "criticality_label", "criticality_runs", "lyapunov_coefficients", "model_lyapunov_coefficients"]


def criticality_label(value: float | None) -> str | None:
    """"supercritical" for a negative coefficient, "subcritical" for a positive one.

    Parameters
    ----------
    value : float or None
        l1 (Hopf) or a3 (pitchfork).

    Returns
    -------
    str or None
        None where the value is missing, zero or not finite (undecided).
    """
    if value is None or not np.isfinite(value) or value == 0:
        return None
    return "supercritical" if value < 0 else "subcritical"


def criticality_runs(l1) -> list[tuple[int, int, str | None]]:
    """A curve's points in runs of one criticality, as a map draws a Hopf boundary.

    Parameters
    ----------
    l1 : array_like, shape (n,)
        The first Lyapunov coefficient at each point of the curve (1/s).

    Returns
    -------
    list of (i, j, criticality)
        Index ranges ``i..j`` (inclusive; consecutive runs share their end point, so
        the drawn curve has no gap) and :func:`criticality_label` of the run's points
        after the first (the first is the previous run's last); None where l1 is zero
        or not finite (undecided).
    """
    l1 = np.asarray(l1, dtype=float)
    with np.errstate(invalid="ignore"):
        code = np.where(np.isfinite(l1), np.sign(l1), 0.0)
    cuts = np.nonzero(np.diff(code) != 0)[0]
    starts, ends = np.r_[0, cuts], np.r_[cuts, len(code) - 1]
    return [(int(i), int(j), criticality_label(float(code[min(j, i + 1)])))
            for i, j in zip(starts, ends, strict=True)]


K_PAPER_SCALING = ("T = [Im q, Re q, basis of the stable subspace] with A q = i omega0 q and "
                   "||q||_2 = 1; K + Q = omega0 l1 / 4 in these coordinates")


@dataclass(frozen=True)
class HopfNormalForm:
    """The Hopf bifurcation at one crossing.

    Attributes
    ----------
    crossing : Crossing
    l1 : float
        First Lyapunov coefficient (docs/conventions.md normalization), without drag.
    d2 : float
        Cross-flow drag term of the averaged amplitude equation (1/s per unit R).
    K_paper, Q_paper : float
        The paper's K (eqn 51) and the quadratic-term average it drops.
    q, p : ndarray (n,) complex
        Critical eigenvectors (||q|| = 1, <p, q> = 1), state order theta, w, q, z
        (and z_I, the integral of the depth error, with integral action).
    """

    crossing: Crossing
    l1: float
    d2: float
    K_paper: float
    Q_paper: float
    q: np.ndarray
    p: np.ndarray
    U0: float

    @property
    def omega0(self) -> float:
        return self.crossing.omega

    @property
    def resolved(self) -> bool:
        """False at a Hopf crossing double precision cannot tell from a Bogdanov-Takens
        point (:func:`pair_resolved`): l1, d2 and K are then NaN (None in ``to_dict``)."""
        return bool(np.isfinite(self.l1))

    @property
    def period(self) -> float:
        """Predicted period 2 pi / omega0 (s)."""
        return 2 * np.pi / self.crossing.omega

    @property
    def criticality(self) -> str | None:
        """From the sign of l1 (the paper's definition, without drag)."""
        return criticality_label(self.l1)

    @property
    def criticality_with_drag(self) -> str | None:
        """Stability of the small cycle with the drag term: d2 decides at small R."""
        return criticality_label(self.d2) if self.d2 != 0 else self.criticality

    def mu(self, u_ratio) -> np.ndarray:
        """Linear estimate of Re(lambda) (1/s) at U/U0 = u_ratio."""
        return self.crossing.transversality * (np.asarray(u_ratio, dtype=float) - self.crossing.u_ratio)

    def radius(self, u_ratio, *, drag: bool = True, mu=None) -> np.ndarray:
        """Predicted cycle radii R (|z|) at u_ratio: array (..., 2) of [stable, unstable]
        roots of mu + d2 R + omega0 l1 R^2 = 0 (NaN where none); without drag the
        paper's R^2 = -mu / (omega0 l1)."""
        mu = self.mu(u_ratio) if mu is None else np.asarray(mu, dtype=float)
        a, b = self.omega0 * self.l1, (self.d2 if drag else 0.0)
        disc = b * b - 4 * a * mu
        with np.errstate(invalid="ignore", divide="ignore"):
            sq = np.sqrt(disc)
            r1, r2 = (-b + sq) / (2 * a), (-b - sq) / (2 * a)
        roots = np.stack(np.broadcast_arrays(r1, r2), axis=-1)
        roots = np.where(np.isfinite(roots) & (roots > 0), roots, np.nan)
        # a root R is stable where d/dR of (mu R + b R^2 + a R^3) / R = b R + 2 a R^2 < 0
        slope = b * roots + 2 * a * roots**2
        with np.errstate(invalid="ignore"):
            stable = np.nanmax(np.where(slope < 0, roots, np.nan), axis=-1, initial=-np.inf)
            unstable = np.nanmax(np.where(slope > 0, roots, np.nan), axis=-1, initial=-np.inf)
        return np.stack([np.where(np.isfinite(stable), stable, np.nan),
                         np.where(np.isfinite(unstable), unstable, np.nan)], axis=-1)

    def amplitudes(self, R) -> dict:
        """Half peak-to-peak amplitudes of theta (deg), w (m/s), z (m) for cycle radius R."""
        R = np.asarray(R, dtype=float)
        a = 2 * np.abs(self.q)
        return {"theta_deg": np.degrees(a[0] * R), "w": a[1] * R, "q": a[2] * R, "z": a[3] * R}

    def drag_crossover(self) -> float | None:
        """The pitch amplitude (deg, half peak-to-peak) at which the drag term equals the
        cubic one, |d2| R^2 = omega0 |l1| R^3: drag decides the criticality of smaller
        cycles, l1 of larger ones.

        Returns
        -------
        float or None
            theta amplitude (deg); None when the point is not resolved or l1 or d2 is 0.
        """
        if not (self.resolved and self.l1 and self.d2):
            return None
        R = abs(self.d2) / (self.omega0 * abs(self.l1))
        return float(np.ravel(self.amplitudes(np.array([R]))["theta_deg"])[0])

    def amplitude_laws(self) -> dict:
        """Small-cycle amplitude laws in physical units.

        ``side``: where the small cycle lives ("above"/"below" U_C in U).  Paper (no
        drag): amplitude = coefficient * sqrt(|U/U0 - U_C/U0|); with drag, to first
        order: amplitude = coefficient * |U/U0 - U_C/U0|.  Amplitudes are half
        peak-to-peak: theta in deg, w in m/s, z in m.
        """
        a = self.amplitudes(1.0)
        trans = abs(self.crossing.transversality)
        out = {"period": self.period}
        if not self.resolved:
            return out
        if self.l1 != 0:
            k = np.sqrt(trans / (self.omega0 * abs(self.l1)))
            side = "above" if (self.crossing.transversality > 0) == (self.l1 < 0) else "below"
            out["paper_sqrt"] = {"side": side, "stable": self.l1 < 0,
                                 **{n: float(v * k) for n, v in a.items() if n != "q"}}
        if self.d2 != 0:
            k = trans / abs(self.d2)
            side = "above" if (self.crossing.transversality > 0) == (self.d2 < 0) else "below"
            out["drag_linear"] = {"side": side, "stable": self.d2 < 0,
                                  **{n: float(v * k) for n, v in a.items() if n != "q"}}
        return out

    def text(self) -> str:
        """The Hopf point, l1, d2 and the small-cycle law in one line."""
        c = self.crossing
        if not self.resolved:
            return (f"Hopf at U/U0 = {c.u_ratio:.6f} (omega0 {c.omega:.4g} rad/s): not resolved, omega0 is "
                    "within rounding of 0 (a Bogdanov-Takens point), no normal form")
        return (f"Hopf at U/U0 = {c.u_ratio:.6f} (omega0 {c.omega:.4g} rad/s, period {self.period:.3g} s): "
                f"l1 = {self.l1:.4g} ({self.criticality}), d2 = {self.d2:.4g} "
                f"({self.criticality_with_drag} with drag); paper's K = {self.K_paper:.4g}")

    def to_dict(self) -> dict:
        def num(v):
            return float(v) if np.isfinite(v) else None

        return {**self.crossing.to_dict(), "l1": num(self.l1), "d2": num(self.d2),
                "amplitude_laws": self.amplitude_laws(), "resolved": self.resolved,
                "K_paper": num(self.K_paper), "K_paper_dropped_quadratic": num(self.Q_paper),
                "K_paper_scaling": K_PAPER_SCALING, "criticality": self.criticality,
                "criticality_with_drag": self.criticality_with_drag, "period": self.period,
                "eigenvector_abs": np.abs(self.q).tolist()}


OMEGA_AGREEMENT = 1e-3  # relative: the crossing's omega0 (from c1/c3) against eig(J)


def pair_resolved(J: np.ndarray, omega: float) -> bool:
    """Whether double precision resolves J's critical pair +-i omega0 (rad/s).

    Two independent computations of omega0 must agree to ``OMEGA_AGREEMENT``: the
    crossing's, from the characteristic polynomial (:func:`.charpoly.hopf_omega2`), and the
    imaginary part of the eigenvalue of J nearest i omega0.  Close to a Bogdanov-Takens
    point the pair splits from a double zero like sqrt(distance): below about 1e-8 rad/s
    the eigenvalues carry rounding of the size of omega0 itself (on the NPS AUV at
    T_C' 1e-12 from its BT point, eig(J) gives a real pair +-1.1e-10 where the
    polynomial says +-9.5e-10 i), and the eigenvectors a normal form needs do not exist.
    """
    lam = np.linalg.eigvals(J)
    k = int(np.argmin(np.abs(lam - 1j * omega)))
    w = abs(float(lam[k].imag))
    return bool(omega > 0 and np.isfinite(omega) and abs(w - omega) <= OMEGA_AGREEMENT * omega)


def hopf_normal_form(design: Design | Loop, crossing: Crossing, K=None) -> HopfNormalForm:
    """Normal form at a Hopf crossing of the closed loop with gains K.

    Parameters
    ----------
    design : Design or Loop
        The design, or its loop (a schedule's gains frozen at the crossing, Loop.frozen).
    crossing : Crossing
        A Hopf crossing (its U/U0 and omega, rad/s).
    K : array_like, optional
        The gains (SI) the crossing was found with (default: the design's or loop's).

    Returns
    -------
    HopfNormalForm
        l1 (docs/conventions.md normalization), the drag term d2, the paper's K and Q
        (eqn 51) and the criticality; NaN coefficients and ``resolved`` False where the
        pair cannot be told from a Bogdanov-Takens point.
    """
    cl = closed_loop(design, crossing.u_ratio, K=K)
    J, B, C = cl.taylor()
    l1, q, p = first_lyapunov(J[None], B[None], C[None], np.array([crossing.omega]))
    q, p = q[0], p[0]
    from dataclasses import replace

    if not pair_resolved(J, crossing.omega):
        # a Bogdanov-Takens point within rounding: no Hopf normal form to compute
        cr = replace(crossing, l1=None, criticality=None, d2=None)
        return HopfNormalForm(crossing=cr, l1=np.nan, d2=np.nan, K_paper=np.nan, Q_paper=np.nan,
                              q=q, p=p, U0=cl.design.U0)
    Kp, Qp = paper_K(J, B, C, crossing.omega, q)
    d2 = drag_d2(cl, q, p) if cl.design.C_D > 0 else 0.0
    cr = replace(crossing, l1=float(l1[0]), criticality=criticality_label(float(l1[0])), d2=d2)
    return HopfNormalForm(crossing=cr, l1=float(l1[0]), d2=d2, K_paper=Kp, Q_paper=Qp,
                          q=q, p=p, U0=cl.design.U0)


@dataclass(frozen=True)
class PitchforkNormalForm:
    """The stern-plane-reversal pitchfork: y' = mu y + e2 y|y| + a3 y^3, x ~ y r.

    r is the null vector of A scaled so that its pitch component is 1: y is the pitch
    angle (rad) of the secondary equilibrium; a3 (1/(s rad^2)), e2 (1/(s rad)).
    """

    crossing: Crossing
    a3: float
    e2: float
    a2: float
    r: np.ndarray

    @property
    def criticality(self) -> str | None:
        """The paper's: from the cubic coefficient a3."""
        return criticality_label(self.a3)

    def branch(self, u_ratio, *, drag: bool = False) -> np.ndarray:
        """Secondary equilibria y(u) >= 0 (NaN where none); x = +-y r."""
        mu = self.crossing.transversality * (np.asarray(u_ratio, dtype=float) - self.crossing.u_ratio)
        if not drag:
            with np.errstate(invalid="ignore"):
                y2 = -mu / self.a3
            return np.where(y2 > 0, np.sqrt(np.abs(y2)), np.nan)
        # the root of a3 y^2 + e2 y + mu = 0 that starts from 0 at mu = 0 (stable form)
        a, b = self.a3, self.e2
        with np.errstate(invalid="ignore", divide="ignore"):
            qq = -0.5 * (b + np.copysign(np.sqrt(b * b - 4 * a * mu), b))
            y = mu / qq
        return np.where(y > 0, y, np.nan)

    def text(self) -> str:
        """The reversal pitchfork and its cubic coefficient in one line."""
        return (f"pitchfork at U/U0 = {self.crossing.u_ratio:.6f}: a3 = {self.a3:.4g} ({self.criticality}), "
                f"e2 = {self.e2:.4g}, a2 = {self.a2:.3g}")

    def to_dict(self) -> dict:
        return {**self.crossing.to_dict(), "a3": self.a3, "e2": self.e2, "a2": self.a2,
                "criticality": self.criticality, "eigenvector": self.r.tolist()}


def pitchfork_normal_form(design: Design | Loop, crossing: Crossing, K=None) -> PitchforkNormalForm:
    """Cubic coefficient on the one-dimensional centre manifold at the reversal speed.

    Parameters
    ----------
    design : Design or Loop
        The design, or its loop (a schedule's gains frozen at the crossing, Loop.frozen).
    crossing : Crossing
        A pitchfork crossing (a real eigenvalue through 0).
    K : array_like, optional
        The gains (SI) the crossing was found with (default: the design's or loop's).

    Returns
    -------
    PitchforkNormalForm
        a3 (1/(s rad^2)) and the drag term e2 (1/(s rad)) of y' = mu y + e2 y|y| + a3 y^3,
        y the pitch (rad) of the secondary equilibrium along the null vector r; a2 and
        the criticality.
    """
    cl = closed_loop(design, crossing.u_ratio, K=K)
    J, B, C = cl.taylor()
    w, V = np.linalg.eig(J)
    r = np.real(V[:, np.argmin(np.abs(w))])
    r = r / r[0]  # y is the pitch angle (rad) of the secondary equilibrium
    wl, Vl = np.linalg.eig(J.T)
    left = np.real(Vl[:, np.argmin(np.abs(wl))])
    left = left / (left @ r)
    Brr = np.einsum("ijk,j,k->i", B, r, r)
    a2 = 0.5 * float(left @ Brr)
    rhs = -(Brr - (left @ Brr) * r)
    w2 = np.linalg.lstsq(np.vstack([J, left]), np.concatenate([rhs, [0.0]]), rcond=None)[0]
    a3 = float(left @ (np.einsum("ijkl,j,k,l->i", C, r, r, r) + 3 * np.einsum("ijk,j,k->i", B, r, w2))) / 6
    wd, qd = cl.drag_accelerations(r[1], r[2])
    e2 = float(left[1] * wd + left[2] * qd)
    from dataclasses import replace

    cr = replace(crossing, criticality=criticality_label(a3), a3=a3)
    return PitchforkNormalForm(crossing=cr, a3=a3, e2=e2, a2=a2, r=r)


def with_normal_forms(cs):
    """The CrossingSet with l1, d2 and criticality filled in at every crossing.

    The integral state of an autopilot with integral action is part of the closed loop,
    so its five-state normal forms are computed the same way.

    Parameters
    ----------
    cs : CrossingSet
        The crossings of one design and its gains.

    Returns
    -------
    (CrossingSet, list)
        The crossings with their normal-form coefficients, and the normal form of each
        (:class:`HopfNormalForm` or :class:`PitchforkNormalForm`), in u order.
    """
    from dataclasses import replace

    from workbench.model.controllers import Scheduled

    ctl = cs.design.controller
    if isinstance(ctl, Scheduled) and not ctl.fixed:  # a schedule: the frozen gains K(u_c) at each crossing
        lp = Loop.of(cs.design)
        args = [(lp.frozen(c.u_ratio), None) for c in cs.crossings]
    else:
        args = [(cs.design, cs.K)] * len(cs.crossings)
    nfs = [hopf_normal_form(d, c, K) if c.kind == "hopf" else pitchfork_normal_form(d, c, K)
           for (d, K), c in zip(args, cs.crossings, strict=True)]
    return replace(cs, crossings=tuple(nf.crossing for nf in nfs)), nfs


@checked(design=design_or_loop, T_C=optional(T_C_PRIME), K=optional(gains()))
def normal_forms(design: Design | Loop, T_C: float | None = None, K=None):
    """Normal forms at every crossing of the design (Hopf and pitchfork), in u order.

    Parameters
    ----------
    design : Design or Loop
        The design, or its loop built once (:class:`~workbench.model.loop.Loop`).
    T_C : float, optional
        T_C' of the design's controller family instead of its own gains.
    K : array_like, optional
        Explicit gains (SI, delta = -K x).

    Returns
    -------
    (CrossingSet, list)
        As :func:`with_normal_forms`.
    """
    return with_normal_forms(find_crossings(design, T_C=T_C, K=K))
