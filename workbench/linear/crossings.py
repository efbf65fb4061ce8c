"""Exact crossings of the imaginary axis along the speed ratio u = U/U0.

Every crossing is a real root of a polynomial in u (see :mod:`.charpoly`): c_0(u) = 0
for a real eigenvalue through 0 (pitchfork, the stern-plane reversal), and the
Hurwitz determinant H(u) = 0 with omega^2 = c_1/c_3 > 0 for a complex pair through
+-i omega (Hopf).  The label says what crosses, by construction: no eigenvalue is
picked by its distance from the axis.  The transversality follows from the implicit
function theorem on p(lambda, u) = 0:

    d lambda / du = -(dp/du) / (dp/ds)  at  s = lambda (0 or i omega).

This module is the one source of crossings for the CLI, the maps, reports and the
optimiser.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from workbench._checks import T_C_PRIME, checked, design_or_loop, gains, optional, real_range
from workbench.linear.charpoly import (
    affine_gain_coefficients,
    hopf_omega2,
    hurwitz_h,
    hurwitz_poly,
    hurwitz_values,
    loop_coefficients,
    pder,
    peval,
)
from workbench.linear.stability import (
    UNRESOLVED,
    StabilityPieces,
    StableInterval,
    hurwitz_status,
    stability_pieces,
    stable_interval,
)
from workbench.model.control_law import desired_coefficients, gains_for_polynomials
from workbench.model.design import Design
from workbench.model.dynamics import ReducedModel
from workbench.model.loop import Loop, as_loop
from workbench.numerics.polynomials import delta3_quartic
from workbench.numerics.roots import horner, refine_sign_change, row_lists, sign_change_roots

__all__ = ["Crossing", "CrossingSet", "find_crossings", "crossings_batch", "gains_for_levels"]


@dataclass(frozen=True)
class Crossing:
    """One crossing of the imaginary axis.

    Attributes
    ----------
    u_ratio : float
        U_C / U0 at the crossing.
    U : float
        Critical speed U_C (m/s).
    kind : {"pitchfork", "hopf"}
        A real eigenvalue through 0, or a complex pair through +-i omega.
    omega : float
        omega_0 (rad/s); 0 for a pitchfork.
    transversality : float
        d Re(lambda) / d(U/U0) at the crossing (1/s); > 0: unstable above U_C.
    d_omega : float
        d Im(lambda) / d(U/U0) (rad/s), 0 for a pitchfork.
    l1, criticality
        First Lyapunov coefficient and its verdict (the paper's: sign of l1; for the
        pitchfork, sign of the cubic coefficient a3), filled by the nonlinear analysis
        (:func:`workbench.analysis.normal_form.with_normal_forms`).
    d2 : float or None
        Hopf: the cross-flow drag term of the averaged amplitude equation.
    a3 : float or None
        Pitchfork: cubic coefficient on the centre manifold (1/(s rad^2)).
    """

    u_ratio: float
    U: float
    kind: str
    omega: float
    transversality: float
    d_omega: float = 0.0
    l1: float | None = None
    criticality: str | None = None
    d2: float | None = None
    a3: float | None = None

    @property
    def period(self) -> float | None:
        """Predicted period 2 pi / omega0 (s) of a Hopf crossing."""
        return 2 * np.pi / self.omega if self.kind == "hopf" else None

    def to_dict(self) -> dict:
        d = {"u_ratio": self.u_ratio, "kind": self.kind, "omega": self.omega,
             "transversality": self.transversality, "l1": self.l1,
             "criticality": self.criticality, "U": self.U, "d_omega": self.d_omega}
        if self.kind == "hopf":
            d["d2"] = self.d2
            d["period"] = self.period
        else:
            d["a3"] = self.a3
        return d


@dataclass(frozen=True)
class CrossingSet:
    """All crossings of a design's closed loop over its U/U0 range."""

    design: Design
    T_C: float
    K: tuple  # 4 gains, 5 with integral action on depth
    crossings: tuple[Crossing, ...]
    u_ratio_range: tuple[float, float] = field(default=(0.05, 2.0))

    stability: StableInterval = field(default=StableInterval("not_resolved", reason="not computed"))
    stable_ranges: tuple[tuple[float, float], ...] = ()

    def stable_interval(self) -> tuple[float | None, float | None] | None:
        """(lo, hi) of U/U0 around 1 where all eigenvalues are stable, or None.

        Decided by a direct Hurwitz test on every piece of the range between places
        where a condition can change sign (:mod:`.stability`), never by assuming the
        loop is stable at U0.  An end is ``None`` where the loop stays stable to the
        edge of the range.  ``None`` as a whole: unstable at U0, or not resolved (see
        ``stability.reason``).
        """
        if not self.stability.ok:
            return None
        return (self.stability.lo, self.stability.hi)

    def text(self) -> str:
        """The crossings as a table, the stable interval and any other stable range."""
        lines = [f"{self.design.name}: T_C' = {self.T_C:g}, U/U0 in [{self.u_ratio_range[0]:g}, "
                 f"{self.u_ratio_range[1]:g}]",
                 f"{'U/U0':>12} {'U (m/s)':>9} {'kind':>10} {'omega (rad/s)':>14} {'dRe/d(U/U0)':>12}"
                 f" {'l1':>11} {'d2':>11}  criticality"]
        for c in self.crossings:
            l1 = f"{c.l1:11.4g}" if c.l1 is not None else f"{'-':>11}"
            d2 = f"{c.d2:11.4g}" if c.d2 is not None else f"{'-':>11}"
            lines.append(f"{c.u_ratio:12.8f} {c.U:9.4f} {c.kind:>10} {c.omega:14.6f} {c.transversality:12.5g}"
                         f" {l1} {d2}  {c.criticality or '-'}")
        iv = self.stable_interval()

        def fmt(v, e):
            return f"{v:.6g}" if v is not None else f"beyond {e:g}"

        if iv is None:
            lines.append(f"no stable interval: {self.stability.reason}")
        else:
            lines.append(f"stable for U/U0 from {fmt(iv[0], self.u_ratio_range[0])} to "
                         f"{fmt(iv[1], self.u_ratio_range[1])}")
        others = [r for r in self.stable_ranges if not r[0] < 1.0 < r[1]]
        if others:
            lines.append("also stable (away from U0) for U/U0 in "
                         + ", ".join(f"({a:.6g}, {b:.6g})" for a, b in others))
        return "\n".join(lines)

    def plot(self, ax=None):
        """The closed-loop eigenvalues along U/U0 with these crossings marked (a ResultPlot)."""
        import numpy as np

        from workbench.linear.eigen import eigen_sweep
        from workbench.presentation import plots

        sweep = eigen_sweep(self.design, np.linspace(*self.u_ratio_range, 1200), K=np.array(self.K))
        return plots.ResultPlot.of(plots.plot_root_locus(sweep, ax=ax, crossings=[(c.kind, c.omega, c.u_ratio)
                                                                                   for c in self.crossings]))

    def to_dict(self) -> dict:
        iv = self.stable_interval()
        return {"design": self.design.to_dict(), "T_C": self.T_C, "K": list(self.K),
                "u_ratio_range": list(self.u_ratio_range),
                "stable_interval": None if iv is None else list(iv),
                "stable_interval_status": self.stability.status,
                "stable_interval_reason": self.stability.reason,
                "stable_ranges": [list(r) for r in self.stable_ranges],
                "crossings": [c.to_dict() for c in self.crossings]}


@dataclass(frozen=True)
class _Batch:
    rows: np.ndarray
    u: np.ndarray
    hopf: np.ndarray  # bool
    omega: np.ndarray
    dlam: np.ndarray  # complex d lambda / du


def gains_for_levels(model: ReducedModel, T_C_prime) -> np.ndarray:
    """Pole-placement gains for an array of T_C' at the design speed.

    Parameters
    ----------
    model : ReducedModel
        The plant.
    T_C_prime : array_like of float
        Dimensionless time constants T_C'.

    Returns
    -------
    numpy.ndarray, shape (len(T_C_prime), 4)
        Gains (SI), all four poles at -1/T_C at U0.
    """
    return gains_for_polynomials(model, desired_coefficients(T_C_prime, model.U0, model.L))


def _dlambda(c: np.ndarray, u: np.ndarray, s: np.ndarray) -> np.ndarray:
    """-p_u / p_s at (s, u) for stacked coefficients c[n, i(s), j(u)], i = 0..4."""
    m = c.shape[1]  # n + 1 coefficients
    ci = peval(c, u[:, None])  # (k, n + 1): c_i(u)
    dci = peval(pder(c), u[:, None])
    powers = s[:, None] ** np.arange(m)
    p_u = np.sum(dci * powers, axis=1)
    p_s = np.sum(ci[:, 1:] * np.arange(1, m) * powers[:, :m - 1], axis=1)
    return -p_u / p_s


def _direct_h(ch: np.ndarray, u: np.ndarray) -> np.ndarray:
    """H = Delta_(n-1) from the values c_i(u), not from H's expanded coefficients (which
    cancel)."""
    n = ch.shape[1] - 1
    if n == 4:
        c0, c1, c2, c3 = (peval(ch[:, i, :], u) for i in range(4))
        return delta3_quartic(c0, c1, c2, c3)
    cv = np.stack([peval(ch[:, i, :], u) for i in range(n)])
    return hurwitz_values(cv, n - 1)


def _polish_hopf(ch: np.ndarray, u: np.ndarray, h: float) -> np.ndarray:
    """Relocate Hopf roots on H evaluated from c_i(u) within u +- h (a bracketed
    refinement, :func:`.roots.refine_sign_change`).

    The expanded coefficients of H = c1 c2 c3 - c1^2 - c0 c3^2 cancel badly where all
    poles meet (near U0 for a slow controller), which moves its roots by up to 1e-9;
    evaluated from the c_i, H keeps its sign right to about 1e-13 there.  A root whose
    bracket shows no sign change of the direct H is kept as it was, except for a loop of
    degree 7 or more (an observer), where it is dropped (NaN): where its poles cluster
    near U0, H's expanded coefficients (u-degree ~50) can put a root 1e-3 from any
    crossing, and a crossing not confirmed by the direct H is not reported (the stable
    interval then refuses, as its ends must be labelled crossings).
    """
    if len(u) == 0:
        return u
    a, b = u - h, u + h
    fa, fb = _direct_h(ch, a), _direct_h(ch, b)
    ok = np.sign(fa) * np.sign(fb) < 0
    if ch.shape[1] - 1 >= 7:
        # a loop with an observer: H's expanded coefficients (u-degree ~50) can move a root
        # by 1e-5 where poles cluster near U0, so wider brackets are tried where the first
        # shows no sign change of the direct H
        for grow in (1e1, 1e2, 1e3):
            if ok.all():
                break
            wa, wb = u - grow * h, u + grow * h
            ga, gb = _direct_h(ch, wa), _direct_h(ch, wb)
            new = ~ok & (np.sign(ga) * np.sign(gb) < 0)
            a, b = np.where(new, wa, a), np.where(new, wb, b)
            fa, fb = np.where(new, ga, fa), np.where(new, gb, fb)
            ok = ok | new
    out = np.array(u, dtype=float)
    if ok.any():
        c_ok = ch[ok]
        rows = row_lists(c_ok)
        n = ch.shape[1] - 1

        def scalar(i, x):
            cv = [horner(rows(i)[k], x) for k in range(n)]
            if n == 4:
                return delta3_quartic(*cv)
            return float(hurwitz_values(np.array(cv)[:, None], n - 1)[0])

        a, b = refine_sign_change(lambda m: _direct_h(c_ok, m), a[ok], b[ok], fa[ok], fb[ok], scalar=scalar,
                                  steps=60)
        out[ok] = 0.5 * (a + b)
    if ch.shape[1] - 1 >= 7:
        out[~ok] = np.nan
    return out


def crossings_batch(c: np.ndarray, lo: float, hi: float) -> _Batch:
    """Crossings of many closed loops at once (all the levels of a map).

    Parameters
    ----------
    c : numpy.ndarray, shape (m, n + 1, deg)
        Closed-loop coefficients c[k, i, j] of s^i u^j, one loop per row (from charpoly).
    lo, hi : float
        The U/U0 window.

    Returns
    -------
    _Batch
        Flat arrays over every crossing found: ``rows`` (the loop), ``u`` (U/U0),
        ``omega`` (rad/s, 0 for a pitchfork), ``dlam`` (the crossing speed dRe/du) and
        ``hopf`` (True for a complex pair).
    """
    rows_p, u_p = sign_change_roots(c[:, 0, :], lo, hi)
    n = c.shape[1] - 1
    H = hurwitz_h(c) if n == 4 else hurwitz_poly(c, n - 1)
    H = H[:, :np.max(np.nonzero(np.any(H != 0, axis=0))[0], initial=0) + 1]
    rows_h, u_h = sign_change_roots(H, lo, hi)
    ch = c[rows_h]
    u_h = _polish_hopf(ch, u_h, 2e-8 * (hi - lo))
    confirmed = np.isfinite(u_h)  # all, below degree 7
    rows_h, u_h, ch = rows_h[confirmed], u_h[confirmed], ch[confirmed]
    w2 = hopf_omega2(np.stack([peval(ch[:, i, :], u_h) for i in range(n)]))
    # H = 0 with omega^2 <= 0: roots +-a, not a crossing; nor where omega^2 is not finite
    # (NaN where Im p(i w) = 0 has no real root omega^2)
    real_pair = ~((w2 > 0) & np.isfinite(w2))
    rows_h, u_h, w = rows_h[~real_pair], u_h[~real_pair], np.sqrt(w2[~real_pair])
    dl_h = _dlambda(c[rows_h], u_h, 1j * w)
    dl_p = _dlambda(c[rows_p], u_p, np.zeros(len(u_p), dtype=complex))
    rows = np.concatenate([rows_p, rows_h])
    u = np.concatenate([u_p, u_h])
    order = np.lexsort((u, rows))
    return _Batch(rows=rows[order], u=u[order],
                  hopf=np.concatenate([np.zeros(len(u_p), bool), np.ones(len(u_h), bool)])[order],
                  omega=np.concatenate([np.zeros(len(u_p)), w])[order],
                  dlam=np.concatenate([dl_p, dl_h])[order])


def family_coefficient_pieces(design: Design, T_C_levels, lo: float, hi: float, only: int | None = None):
    """The closed-loop coefficients of a design's family over T_C', piece by piece in U/U0.

    Parameters
    ----------
    design : Design
        The design (fixed gains: one piece; a schedule: one per piece of [lo, hi]
        between its knots, :func:`~workbench.model.family.family_pieces`).
    T_C_levels : array_like of float
        T_C' (dimensionless).
    lo, hi : float
        The U/U0 window.
    only : int, optional
        Only this piece's coefficients (by its place among the pieces in the window; the
        others' are None): what a map's tracker asks for on one piece.

    Returns
    -------
    list of (a, b, c)
        Each piece's ends (U/U0) and c[k, i, j], the coefficient of s^i u^j for level k.
    """
    from workbench.model.dynamics import reduced_model
    from workbench.model.family import family_pieces

    model = reduced_model(design)
    T = np.atleast_1d(np.asarray(T_C_levels, dtype=float))
    pieces = family_pieces(design, T)
    if len(pieces) == 1:
        return [(lo, hi, loop_coefficients(model, pieces[0][2])[0])]
    out = []
    for a, b, K0, K1 in pieces:
        a, b = max(lo, a), min(hi, b)
        if b > a:
            keep = only is None or only == len(out)
            out.append((a, b, affine_gain_coefficients(model, K0, K1)[0] if keep else None))
    return out


def family_crossings(design: Design, T_C_levels, lo: float, hi: float) -> _Batch:
    """Every crossing of a design's family on each T_C' level in [lo, hi], all levels at
    once (:func:`crossings_batch` on each piece of a schedule; a crossing at a knot,
    found on both of its pieces, counted once).

    Parameters
    ----------
    design : Design
        The design.
    T_C_levels : array_like of float
        T_C' (dimensionless).
    lo, hi : float
        The U/U0 window.

    Returns
    -------
    _Batch
        As :func:`crossings_batch`, rows indexing ``T_C_levels``.
    """
    parts = [crossings_batch(c, a, b) for a, b, c in family_coefficient_pieces(design, T_C_levels, lo, hi)]
    if len(parts) == 1:
        return parts[0]
    cat = {k: np.concatenate([getattr(p, k) for p in parts]) for k in ("rows", "u", "hopf", "omega", "dlam")}
    order = np.lexsort((cat["u"], cat["rows"]))
    cat = {k: v[order] for k, v in cat.items()}
    same = np.r_[False, (np.diff(cat["rows"]) == 0) & (np.abs(np.diff(cat["u"])) <= 1e-12 * (hi - lo))
                 & (cat["hopf"][1:] == cat["hopf"][:-1])]
    return _Batch(**{k: v[~same] for k, v in cat.items()})


@checked(design=design_or_loop, T_C=optional(T_C_PRIME), K=optional(gains()),
         u_ratio_range=optional(real_range(1e-6, 10.0, 'U/U0')))
def find_crossings(design: Design | Loop, T_C: float | None = None, K=None, *,
                   u_ratio_range: tuple[float, float] | None = None) -> CrossingSet:
    """Every crossing of the imaginary axis in the design's U/U0 range.

    Parameters
    ----------
    design : Design or Loop
        The design (its plant and its controller's gains), or its loop built once
        (:class:`~workbench.model.loop.Loop`).
    T_C : float, optional
        Dimensionless time constant T_C' of the design's controller family (default: the
        design's own gains).
    K : array_like, optional
        Explicit gains (delta = -K x, SI).
    u_ratio_range : (float, float), optional
        Range of U/U0 (default: the design's map range).

    Returns
    -------
    CrossingSet
        Sorted by u_ratio; each crossing labelled pitchfork or Hopf by what crosses, and
        the stable intervals decided by the direct Hurwitz test.
    """
    lp = as_loop(design, T_C, K)
    design, T_C = lp.design, lp.T_C
    lo, hi = u_ratio_range or design.u_ratio_range
    out, at_U0, edges, status = [], None, [np.array([lo])], []
    for a, b, c, mag in _polynomial_pieces(lp, lo, hi):
        bt = crossings_batch(c[None], a, b)
        for u, h, w, d in zip(bt.u, bt.hopf, bt.omega, bt.dlam, strict=True):
            if out and abs(u - out[-1].u_ratio) <= 1e-12 * (hi - lo) and out[-1].kind == ("hopf" if h else "pitchfork"):
                continue  # the same crossing at a knot, found on both of its pieces
            out.append(Crossing(u_ratio=float(u), U=float(u * design.U0), kind="hopf" if h else "pitchfork",
                                omega=float(w), transversality=float(d.real), d_omega=float(d.imag) if h else 0.0))
        pc = stability_pieces(c, mag, a, b)
        edges.append(pc.edges[1:])
        status.append(pc.status)
        if a <= 1.0 <= b and at_U0 is None:
            at_U0 = int(hurwitz_status(c, mag, [1.0])[0])
    pieces = StabilityPieces(edges=np.concatenate(edges), status=np.concatenate(status).astype(np.int8))
    iv = stable_interval(pieces, [x.u_ratio for x in out], at_U0=UNRESOLVED if at_U0 is None else at_U0)
    return CrossingSet(design=design, T_C=T_C, K=tuple(float(k) for k in lp.K), crossings=tuple(out),
                       u_ratio_range=(lo, hi), stability=iv,
                       stable_ranges=tuple(pieces.stable_ranges()))


def _polynomial_pieces(lp: Loop, lo: float, hi: float):
    """(a, b, c, mag) for each piece of [lo, hi] on which the closed-loop polynomial is
    one polynomial in u: the whole range for fixed gains, each piece of a gain schedule
    (K affine in u there) otherwise; c[i, j] is the coefficient of s^i u^j and mag its
    rounding bounds."""
    if lp.schedule is None:
        return [(lo, hi, *loop_coefficients(lp.model, lp.gains))]
    out = []
    for p in lp.schedule.pieces():
        a, b = max(lo, p.lo), min(hi, p.hi)
        if b > a:
            out.append((a, b, *affine_gain_coefficients(lp.model, p.K0, p.K1)))
    return out
