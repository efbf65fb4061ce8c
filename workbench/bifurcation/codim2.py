"""Codimension-2 points on a bifurcation map (issue 9, part).

Generalized Hopf (Bautin, "GH") points: where the first Lyapunov coefficient changes
sign along a Hopf curve.  There the Hopf bifurcation turns from super- to subcritical,
and a fold of cycles is born: between the Hopf curve and that fold, a large cycle
coexists with stable level flight (the paper's dynamic loss of stability).

Each GH point is located by solving its defining system  {H(u, T_C') = 0 (a Hopf
crossing, exact: :mod:`.crossings`), l1(u, T_C') = 0}  as one equation in T_C': along the
Hopf curve, u(T_C') is the exact crossing nearest the previous point of the curve,
and l1 (Kuznetsov's formula, :func:`.normal_form.hopf_l1_batch`) is bracketed between
two map points of opposite sign and solved by Brent's method to 1e-10 in T_C'.  Not a
grid: the grid only brackets.

At each GH point the second Lyapunov coefficient l2 (Kuznetsov's fifth-order formula,
:func:`.normal_form.lyapunov_coefficients`, on order-5 jets of the model) says on
which side the fold lies: the small cycles satisfy mu/omega + l1 R^2 + l2 R^4 = 0, so
the fold of cycles is born on the side of the Hopf curve where l1 has the sign
opposite to l2.  From each GH point :func:`fold_curves` traces that curve of folds.

The other codimension-2 points of equilibria (:func:`equilibrium_codim2_points`) are
defined by the closed-loop characteristic polynomial p(s) = s^4 + c3 s^3 + c2 s^2 +
c1 s + c0 (:mod:`.charpoly`, exact in u and, through the gains, smooth in T_C'):

- Bogdanov-Takens (BT, a double zero eigenvalue): c0 = c1 = 0;
- zero-Hopf (ZH, a Hopf curve meets the real crossing): c0 = 0, c2 c3 = c1, with
  omega^2 = c1 / c3 > 0 (then H = c1 (c2 c3 - c1) - c0 c3^2 = 0 and p = s (s + c3)(s^2 + c2));
- double Hopf (HH, two Hopf curves cross): c1 = c3 = 0 with c2 > 0, c0 > 0,
  c2^2 > 4 c0 (p = (s^2 + omega_1^2)(s^2 + omega_2^2)).

Each is bracketed on a grid in (u, T_C') (a cell where both defining functions change
sign), then solved by Newton's method on the two defining equations to 1e-12, and
kept only if the eigenvalues of the closed-loop matrix there confirm it (a direct
test: the grid alone proves nothing).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench._checks import checked, flag, instance, integer, is_design, real
from workbench.bifurcation.unfolding import model_unfolding
from workbench.linear.charpoly import charpoly_basis
from workbench.linear.crossings import family_crossings
from workbench.model.design import Design
from workbench.model.dynamics import reduced_model
from workbench.model.family import family_gains_at
from workbench.numerics.roots import _illinois_scalar

__all__ = ["Codim2Point", "generalized_hopf_points", "equilibrium_codim2_points", "codim2_points",
           "FoldCurve", "fold_curves"]


@dataclass(frozen=True)
class Codim2Point:
    """A codimension-2 point: kind ("GH", "BT", "ZH", "HH"), where (U/U0, T_C'), the
    frequencies there (rad/s; GH and ZH one, HH two, BT none), on which boundary, the
    values of l1 either side (GH) and the second Lyapunov coefficient l2 (GH; the fold
    of cycles lies on the side where l1 has the sign opposite to l2)."""

    kind: str
    u_ratio: float
    T_C: float
    omega: float
    boundary: str
    l1_left: float = float("nan")
    l1_right: float = float("nan")
    l2: float | None = None
    omega2: float | None = None
    T_C_left: float | None = None  # GH: the map levels the sign change was bracketed by
    T_C_right: float | None = None
    unfolding: object | None = None  # BT, ZH, HH: the normal form there (bifurcation/unfolding.py)

    @property
    def fold_side(self) -> float:
        """GH: +1 if the fold of cycles is born toward larger T_C', -1 toward smaller, 0 unknown."""
        if self.kind != "GH" or self.l2 is None or not np.isfinite(self.l2) or self.l2 == 0:
            return 0.0
        if self.T_C_left is None or self.T_C_right is None:
            return 0.0
        left_ok = np.sign(self.l1_left) == -np.sign(self.l2)
        return float(np.sign((self.T_C_left if left_ok else self.T_C_right) - self.T_C))

    def to_dict(self) -> dict:
        out = {"kind": self.kind, "u_ratio": self.u_ratio, "T_C": self.T_C,
               "omega": self.omega if self.kind != "BT" else 0.0, "boundary": self.boundary,
               "l2": self.l2 if self.l2 is None or np.isfinite(self.l2) else None}
        if self.kind == "HH":
            out["omega2"] = self.omega2
        if self.unfolding is not None:
            out["normal_form"] = self.unfolding.to_dict()
        return out

    def text(self) -> str:
        where = f"U/U0 = {self.u_ratio:.8f}, T_C' = {self.T_C:.8f}"
        if self.kind == "GH":
            side = {1.0: "larger", -1.0: "smaller"}.get(self.fold_side, "unknown")
            return (f"GH on {self.boundary}: {where}, omega = {self.omega:.6f} rad/s, l2 = {self.l2:.4g} "
                    f"(fold of cycles toward {side} T_C')")
        if self.kind == "HH":
            return f"HH: {where}, omega = {self.omega:.6f} and {self.omega2:.6f} rad/s"
        if self.kind == "ZH":
            return f"ZH: {where}, omega = {self.omega:.6f} rad/s"
        return f"BT: {where}"

    def details(self) -> str:
        """:meth:`text` and, for BT, ZH and HH, the normal form's coefficients."""
        return self.text() + (f"\n    {self.unfolding.text()}" if self.unfolding is not None else "")


def _hopf_at(design, T: float, u_guess: float, w_guess: float, lo: float, hi: float):
    """The exact Hopf crossing at T_C' = T nearest (u_guess, w_guess), or None."""
    b = family_crossings(design, [T], lo, hi)
    k = np.nonzero(b.hopf)[0]
    if len(k) == 0:
        return None
    cost = np.abs(b.u[k] - u_guess) / (hi - lo) + np.abs(np.log(b.omega[k] / w_guess))
    j = k[np.argmin(cost)]
    return float(b.u[j]), float(b.omega[j])


def generalized_hopf_points(design: Design, bmap) -> tuple:
    """Every GH point (l1 = 0) on the Hopf boundaries of a map.

    l1 = 0 is solved along T_C' by the Illinois method on plain floats (no
    scipy.optimize import on the CLI's map path).

    Parameters
    ----------
    design : Design
        The design.
    bmap : BifurcationMap
        Its map, which must carry l1 on its Hopf curves.

    Returns
    -------
    tuple of Codim2Point
        One per sign change of l1, with l2 and the side the folds of cycles lie on.
    """
    from workbench.bifurcation.normal_form import hopf_l1_batch, model_lyapunov_coefficients

    lo, hi = bmap.u_ratio_range
    out = []
    for b in bmap.boundaries:
        if b.kind != "hopf" or b.l1 is None or len(b.l1) < 2:
            continue
        s = np.sign(b.l1)
        for i in np.nonzero(s[:-1] * s[1:] < 0)[0]:
            Ta, Tb = float(b.T_C[i]), float(b.T_C[i + 1])
            if Ta == Tb:
                continue
            guess = {"u": float(b.u_ratio[i]), "w": float(b.omega[i])}

            def l1_of(T, guess=guess):
                h = _hopf_at(design, T, guess["u"], guess["w"], lo, hi)
                if h is None:
                    raise ValueError("the Hopf curve leaves the window")
                guess["u"], guess["w"] = h
                K = family_gains_at(design, [T], [h[0]])
                return float(hopf_l1_batch(design, [h[0] * design.U0], K, [h[1]])[0])

            try:
                fa, fb = l1_of(Ta), l1_of(Tb)
                if fa * fb > 0:
                    continue
                T = _illinois_scalar(l1_of, Ta, Tb, fa, fb, 1e-12)
            except ValueError:
                continue
            u, w = _hopf_at(design, T, guess["u"], guess["w"], lo, hi)
            _, l2 = model_lyapunov_coefficients(design, u * design.U0, family_gains_at(design, T, u), w)
            out.append(Codim2Point(kind="GH", u_ratio=u, T_C=float(T), omega=w, boundary=b.label,
                                   l1_left=fa, l1_right=fb, l2=l2, T_C_left=Ta, T_C_right=Tb))
    return tuple(sorted(out, key=lambda p: (p.boundary, p.T_C)))



def _coefficients(design, P0, PK, T, u) -> np.ndarray:
    """c_i(u, T_C') of the monic closed-loop polynomial: array (len(T), len(u), 5).

    The gains of each point are frozen there (a schedule's depend on u), so
    c(u) = P0(u) + sum_k K_k(T_C', u) PK_k(u)."""
    from workbench.linear.charpoly import peval

    u = np.asarray(u, dtype=float)
    K = family_gains_at(design, np.atleast_1d(T)[:, None], u[None, :])  # (nT, nu, n)
    P0u = peval(P0, u[:, None])  # (nu, 5)
    PKu = peval(PK, u[:, None, None])  # (nu, n, 5)
    return P0u[None] + np.einsum("tuk,uki->tui", K, PKu)


def _defining(kind: str, c: np.ndarray) -> np.ndarray:
    """The two defining functions of a codim-2 point, from c[..., 0:5]; shape (..., 2)."""
    c0, c1, c2, c3 = c[..., 0], c[..., 1], c[..., 2], c[..., 3]
    if kind == "BT":
        f = (c0, c1)
    elif kind == "ZH":
        f = (c0, c2 * c3 - c1)
    else:  # HH
        f = (c1, c3)
    return np.stack(f, axis=-1)


def _admissible(kind: str, c: np.ndarray) -> bool:
    c0, c1, c2, c3 = c[0], c[1], c[2], c[3]
    if kind == "ZH":
        return c3 != 0 and c1 / c3 > 0
    if kind == "HH":
        return c2 > 0 and c0 > 0 and c2 * c2 > 4 * c0
    return c2 != 0  # BT: a double, not a triple, zero


def _confirmed(design, kind: str, u: float, T: float, omega: float, omega2: float | None) -> bool:
    """The direct test: the eigenvalues of A - B K at (u, T_C') are those of the point."""
    from workbench.model.plant import closed_loop_matrix

    K = family_gains_at(design, [T], [u])
    lam = np.linalg.eigvals(closed_loop_matrix(reduced_model(design), K, np.array([u * design.U0]))[0])
    tol = 1e-5 * max(1.0, float(np.max(np.abs(lam))))
    near = lambda s: np.min(np.abs(lam - s)) < tol  # noqa: E731
    if kind == "BT":
        return int(np.sum(np.abs(lam) < np.sqrt(tol))) >= 2
    if kind == "ZH":
        return near(0.0) and near(1j * omega)
    return near(1j * omega) and near(1j * omega2)


def equilibrium_codim2_points(design: Design, bmap, *, grid: tuple[int, int] = (240, 480)) -> tuple:
    """Bogdanov-Takens, zero-Hopf and double-Hopf points in the map's window.

    Parameters
    ----------
    design : Design
        The design.
    bmap : BifurcationMap
        Gives the window (U/U0 range and T_C' levels).
    grid : (n_T, n_u)
        The bracketing grid: a cell in which both defining functions change sign seeds a
        Newton solve; a point is reported only where Newton converges (to 1e-12) inside
        the window and the closed-loop eigenvalues confirm it.

    Returns
    -------
    tuple of Codim2Point
        Sorted by kind and U/U0.  Empty for a loop with integral action or a plane servo:
        the defining functions above are those of a quartic (the GH points of
        :func:`generalized_hopf_points` are found for any number of states).
    """
    if design.n_states != 4:
        return ()
    model = reduced_model(design)
    P0, PK = charpoly_basis(model)
    ulo, uhi = bmap.u_ratio_range
    tlo, thi = float(bmap.T_C_levels[0]), float(bmap.T_C_levels[-1])
    nt, nu = grid
    Tg = np.geomspace(tlo, thi, nt) if tlo > 0 else np.linspace(tlo, thi, nt)
    ug = np.linspace(ulo, uhi, nu)
    cg = _coefficients(design, P0, PK, Tg, ug)
    out = []
    for kind in ("BT", "ZH", "HH"):
        F = np.sign(_defining(kind, cg))  # (nT, nu, 2)
        cells = np.ones((nt - 1, nu - 1), bool)
        for k in range(2):
            corners = np.stack([F[:-1, :-1, k], F[1:, :-1, k], F[:-1, 1:, k], F[1:, 1:, k]])
            cells &= (corners.max(axis=0) > 0) & (corners.min(axis=0) < 0)
        found = []
        for i, j in zip(*np.nonzero(cells), strict=True):
            x0 = np.array([0.5 * (ug[j] + ug[j + 1]), np.log(0.5 * (Tg[i] + Tg[i + 1]))])
            scale = np.abs(_defining(kind, cg[i, j])) + np.abs(_defining(kind, cg[i + 1, j + 1])) + 1e-300

            def fun(x, kind=kind, scale=scale):
                c = _coefficients(design, P0, PK, [np.exp(x[1])], [x[0]])[0, 0]
                return _defining(kind, c) / scale

            from scipy.optimize import root  # only where a candidate cell needs it

            sol = root(fun, x0, method="hybr", options={"xtol": 1e-13})
            u, T = float(sol.x[0]), float(np.exp(sol.x[1]))
            if not (sol.success and ulo < u < uhi and tlo <= T <= thi):
                continue
            if np.max(np.abs(fun(sol.x))) > 1e-9 or abs(u - x0[0]) > 4 * (ug[1] - ug[0]):
                continue
            c = _coefficients(design, P0, PK, [T], [u])[0, 0]
            if not _admissible(kind, c):
                continue
            omega, omega2 = 0.0, None
            if kind == "ZH":
                omega = float(np.sqrt(c[1] / c[3]))
            elif kind == "HH":
                r = np.sqrt(np.roots([1.0, c[2], c[0]]).real * -1)
                omega, omega2 = float(r.min()), float(r.max())
            if any(abs(u - f[0]) < 1e-7 and abs(T - f[1]) < 1e-7 * T for f in found):
                continue
            if not _confirmed(design, kind, u, T, omega, omega2):
                continue
            found.append((u, T))
            unf = model_unfolding(design, kind, u, T, omega, omega2)
            out.append(Codim2Point(kind=kind, u_ratio=u, T_C=T, omega=omega, boundary="", omega2=omega2,
                                   unfolding=unf))
    return tuple(sorted(out, key=lambda p: (p.kind, p.u_ratio)))


@checked(design=is_design, bmap=instance('.linear.maps:BifurcationMap'))
def codim2_points(design: Design, bmap) -> tuple:
    """Every codimension-2 point of a map: GH on its Hopf curves, then BT, ZH, HH.

    Parameters
    ----------
    design : Design
        The design.
    bmap : BifurcationMap
        Its map, which must carry l1.

    Returns
    -------
    tuple of Codim2Point
        The GH points, then the equilibria's BT, ZH and HH points.
    """
    return generalized_hopf_points(design, bmap) + equilibrium_codim2_points(design, bmap)


@dataclass(frozen=True)
class FoldCurve:
    """A curve of folds of cycles (LPC) in (U/U0, T_C'), from a GH point.

    Traced level by level in T_C': at each level the cycle branch from the Hopf point
    of the GH point's boundary is continued in U/U0 and its fold located exactly (the
    tangent's dU = 0, to 1e-10); the fold nearest the previous one is taken.  The step
    in T_C' grows while the fold moves little and shrinks when it moves much.  The curve
    starts at the GH point itself (a fold of zero amplitude) and leaves it on the side
    l2 gives.  This is a sequence of exact folds, not a two-parameter continuation of
    the fold's defining system (AUTO's and MatCont's LPC continuation); it cannot pass
    a point where the fold curve turns back in T_C'.  ``map --folds`` uses the
    continuation instead (:func:`workbench.bifurcation.atlas.fold_atlas`)."""

    label: str
    gh: Codim2Point
    T_C: np.ndarray
    u_ratio: np.ndarray
    theta_deg: np.ndarray
    period: np.ndarray
    drag: bool

    def to_dict(self) -> dict:
        return {"label": self.label, "kind": "LPC", "drag": self.drag,
                "from": {"kind": "GH", "u_ratio": self.gh.u_ratio, "T_C": self.gh.T_C},
                "points": [{"T_C": float(t), "u_ratio": float(u), "omega": float(2 * np.pi / p) if p > 0 else None,
                            "l1": None, "theta_deg": float(a), "period": float(p)}
                           for t, u, a, p in zip(self.T_C, self.u_ratio, self.theta_deg, self.period, strict=True)]}


def _folds_at(design, T: float, u_near: float, drag: bool, max_amplitude_deg: float):
    """(u, theta_deg, period) of every fold on the branch from the Hopf crossing at T_C'
    = T nearest u_near."""
    from workbench.bifurcation.cycles import cycle_branches
    from workbench.linear.crossings import find_crossings
    from workbench.model.loop import family_member

    row = family_member(design, T)  # the map's row (explicit gains: their poles scaled in time)
    hopf = [c for c in find_crossings(row).crossings if c.kind == "hopf"]
    if not hopf:
        return []
    start = min(hopf, key=lambda c: abs(c.u_ratio - u_near))
    cb = cycle_branches(row, drag=drag, max_amplitude_deg=max_amplitude_deg,
                        hopf_filter=lambda c: c is start or abs(c.u_ratio - start.u_ratio) < 1e-12)
    return [(p.u_ratio, p.amplitude["theta_deg"], p.period) for b in cb.branches for k, p in b.special
            if k == "LPC"]


@checked(design=is_design, bmap=instance('.linear.maps:BifurcationMap'), drag=flag,
         max_amplitude_deg=real(0.0, 89.0, lo_open=True, unit='deg'), max_levels=integer(1, 20000))
def fold_curves(design: Design, bmap, *, drag: bool = False, max_amplitude_deg: float = 60.0,
                max_levels: int = 30, gh_points=None, progress=None) -> tuple:
    """The fold-of-cycles curve from each GH point of the map (see :class:`FoldCurve`).

    ``drag`` is False by default: l1, and so the GH points, belong to the model without
    the cross-flow drag; with it, small cycles follow the drag term and (for the SUBOFF
    baseline) the H1 branches have no folds at all near the GH points.

    Parameters
    ----------
    design : Design
        The design.
    bmap : BifurcationMap
        The map (with its codim-2 points, unless ``gh_points`` are given).
    drag : bool
        Keep the cross-flow drag in the cycles.
    max_amplitude_deg : float
        Pitch amplitude (deg) at which each level's branch ends.
    max_levels : int
        The most T_C' levels traced per curve.
    gh_points : sequence of Codim2Point, optional
        The GH points to start from (default: the map's).
    progress : workbench.progress.Progress, optional
        Told of each curve as it starts.

    Returns
    -------
    tuple of FoldCurve
        One curve per GH point: its exact folds level by level in T_C' (U/U0, T_C',
        amplitude in deg, period in s).
    """
    tlo, thi = float(bmap.T_C_levels[0]), float(bmap.T_C_levels[-1])
    out = []
    chosen = [p for p in bmap.codim2 if p.kind == "GH"] if gh_points is None else list(gh_points)
    if progress is not None:
        progress.begin(len(chosen), "fold curves")
    for n, gh in enumerate(chosen):
        if progress is not None:
            progress.step(f"fold curve from GH at U/U0 {gh.u_ratio:.3f}")
        best = None
        # the fold is born on the side l2 says; try the other only where l2 is unknown
        sides = (gh.fold_side,) if gh.fold_side else (1.0, -1.0)
        for side in sides:
            T, h = gh.T_C, 0.02 * side
            pts = [(gh.T_C, gh.u_ratio, 0.0, 2 * np.pi / gh.omega)]
            misses = 0
            for _ in range(max_levels):
                Tn = T + h
                if not tlo <= Tn <= thi:
                    break
                folds = _folds_at(design, Tn, pts[-1][1], drag, max_amplitude_deg)
                last = pts[-1]
                near = [f for f in folds if abs(f[0] - last[1]) < 0.05 and abs(f[1] - last[2]) < 15.0]
                if not near:
                    misses += 1
                    if misses >= 2 or len(pts) > 1:
                        break
                    h *= 2
                    continue
                f = min(near, key=lambda f: abs(f[0] - last[1]) + abs(f[1] - last[2]) / 60)
                pts.append((Tn, f[0], f[1], f[2]))
                T = Tn
                h = float(np.clip(h * (1.6 if abs(f[1] - last[2]) < 5 else 0.7), -2.0, 2.0))
            if len(pts) > 1 and (best is None or len(pts) > len(best)):
                best = pts
        if best is not None:
            a = np.array(sorted(best))
            out.append(FoldCurve(label=f"LPC{n + 1}", gh=gh, T_C=a[:, 0], u_ratio=a[:, 1], theta_deg=a[:, 2],
                                 period=a[:, 3], drag=drag))
    return tuple(out)
