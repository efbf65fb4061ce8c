"""Loop margins at the plane input along the speed (issue 25, item 3).

The loop is broken at the plane command: with delta = -K x, the loop transfer function
seen by a perturbation entering at the planes is

    L(s) = K (s I - A(U))^-1 B(U) = N(s) / D(s),

with D(s) = det(s I - A(U)) the open-loop characteristic polynomial and
N(s) = K adj(s I - A(U)) B(U) = sum_j K_j (p_j - p_0) the gain directions of
:func:`~workbench.linear.charpoly.charpoly_basis` (so that D + N is the closed-loop
polynomial).  Every margin is then a statement about polynomials in omega, and is
computed from their roots, not read off a frequency grid:

- **Disk margin** (balanced, skew 0; Seiler, Packard and Gahinet 2020): alpha =
  1 / max_omega |S - 1/2| with S = 1 / (1 + L) = D / (D + N), so
  alpha = 2 min_omega |P(i omega)| / |Q(i omega)| with P = D + N, Q = D - N.  The ratio
  |P|^2 / |Q|^2 is rational in x = omega^2; its minimum over x >= 0 is at x = 0, at
  x -> infinity (where it tends to 1: alpha <= 2) or at a real root of
  (|P|^2)' |Q|^2 - |P|^2 (|Q|^2)'.  The disk-based gain margin is
  gamma = (1 + alpha/2) / (1 - alpha/2) (dB; infinite for alpha >= 2) and the disk-based
  phase margin arccos((1 + gamma_min gamma_max) / (gamma_min + gamma_max)), as
  python-control's ``disk_margins`` states them.
- **Gain margins**: where L(i omega) is real and negative (Im N conj(D) = 0, a
  polynomial in omega), a gain factor g = -1 / L puts a closed-loop root on the axis.
  The upper margin is the least such g above 1, the lower the largest below 1 (an
  open loop that is unstable has one), both in dB; ``gain_db`` is the smaller in size.
- **Phase margin**: where |L(i omega)| = 1 (|N|^2 = |D|^2, a polynomial in omega^2),
  the angle between L and -1; the least over those frequencies (deg).

Each is computed only where the closed loop is stable by its own eigenvalues (a direct
test at every speed); elsewhere the margins are undefined (None in the JSON).  The
speeds are the stable interval around U0 from :func:`~workbench.linear.margins.speed_margins`,
sampled with points that cluster toward both ends (Chebyshev) and include U0, and a
uniform grid over the window.

At an end closed by a Hopf crossing the margins vanish (the crossing pair is
L(i omega) = -1 there): the gain margin tends to 0 dB.  At an end closed by the
reversal-speed pitchfork they do not.  The plant's depth z feeds nothing back, so
D(0) = 0 (L has a pole at the origin), and the closed loop's c0 = N(0): the pitchfork
is where N(0), the planes' steady effect on depth, changes sign.  A zero of L crosses
its pole at the origin there, and no change of gain or phase at the planes moves that
root: loop margins do not see this loss of stability, the speed margins do.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench._checks import checked, integer, is_design
from workbench.linear.charpoly import charpoly_basis, loop_fraction
from workbench.linear.margins import speed_margins
from workbench.model.design import Design
from workbench.model.loop import Loop
from workbench.model.plant import closed_loop_matrix

__all__ = ["LoopMargins", "loop_margins", "margins_at", "loop_polynomials"]


def loop_polynomials(loop: Loop, u) -> tuple[np.ndarray, np.ndarray]:
    """D(s) and N(s) of L = N / D at each speed ratio: coefficients of s^0 ... s^n.

    Parameters
    ----------
    loop : Loop
        The design's loop (fixed gains or a schedule).
    u : array_like, shape (m,)
        U/U0.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        D (m, n + 1), monic, and N (m, n + 1) (its s^n coefficient is zero); one more
        column each with a servo, whose lag is then part of the loop (D = (T_a s + 1) det(sI - A) / T_a).
        With an observer the autopilot is a compensator and D = d_K d_P, N = n_K . n_P
        (:func:`~workbench.linear.charpoly.loop_fraction`), degree 8 or more.
    """
    u = np.atleast_1d(np.asarray(u, dtype=float))
    n = loop.n_gains
    if loop.model.observer is not None:  # the autopilot is a dynamic compensator: L = n_K n_P / (d_K d_P)
        D2, N2 = loop_fraction(loop.model, loop.gains)
        powers = u[:, None] ** np.arange(D2.shape[-1])[None, :]
        return np.einsum("ij,mj->mi", D2, powers), np.einsum("ij,mj->mi", N2, powers)
    P0, PK = charpoly_basis(loop.model, n)  # [.., i, j]: s^i u^j
    powers = u[:, None] ** np.arange(P0.shape[-1])[None, :]  # (m, deg_u + 1)
    D = np.einsum("ij,mj->mi", P0, powers)
    K = np.broadcast_to(loop.gains_at_u(u), (len(u), n))
    N = np.einsum("mk,kij,mj->mi", K, PK, powers)
    return D, N


def _on_axis(c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Real and imaginary parts of c(i omega) as polynomials in omega (coefficients of
    omega^0 ...), for a stack of real polynomials c (m, k)."""
    k = c.shape[-1]
    ipow = np.array([1, 1j, -1, -1j])[np.arange(k) % 4]
    z = c * ipow
    return z.real, z.imag


def _pmul(a, b):
    """Products of two stacks of polynomials (coefficients low to high)."""
    out = np.zeros(a.shape[:-1] + (a.shape[-1] + b.shape[-1] - 1,))
    for i in range(a.shape[-1]):
        out[..., i:i + b.shape[-1]] += a[..., i:i + 1] * b
    return out


def _abs2_in_x(c):
    """|c(i omega)|^2 as a polynomial in x = omega^2 (coefficients low to high)."""
    re, im = _on_axis(c)
    sq = _pmul(re, re) + _pmul(im, im)  # even in omega
    return sq[..., ::2]


def _real_nonneg_roots(poly: np.ndarray, tol: float = 1e-7) -> list[np.ndarray]:
    """The real roots >= 0 of each polynomial of a stack (coefficients low to high): the
    eigenvalues of the companion matrices, batched over the polynomials of each degree."""
    poly = np.asarray(poly, dtype=float)
    m, k = poly.shape
    nz = np.abs(poly) > 1e-300
    deg = np.where(nz.any(axis=1), k - 1 - np.argmax(nz[:, ::-1], axis=1), 0)
    out: list[np.ndarray] = [np.zeros(0)] * m
    for d in np.unique(deg):
        rows = np.nonzero(deg == d)[0]
        if d < 1:
            continue
        p = poly[rows, : d + 1]
        C = np.zeros((len(rows), d, d))
        C[:, 0, :] = -p[:, d - 1::-1] / p[:, d:d + 1]  # the monic polynomial's coefficients, high to low
        C[:, np.arange(1, d), np.arange(d - 1)] = 1.0
        r = np.linalg.eigvals(C)
        for j, i in enumerate(rows):
            keep = np.abs(r[j].imag) <= tol * np.maximum(1.0, np.abs(r[j]))
            rr = r[j].real[keep]
            out[i] = np.sort(rr[rr >= 0])
    return out


def _peval(c, x):
    """c (k,) at x (any shape), coefficients low to high."""
    return np.polynomial.polynomial.polyval(x, c)


def margins_at(D: np.ndarray, N: np.ndarray) -> dict:
    """The loop margins of L = N / D at each of a stack of speeds (see the module).

    Parameters
    ----------
    D, N : numpy.ndarray, shape (m, n + 1)
        :func:`loop_polynomials`.

    Returns
    -------
    dict of numpy.ndarray, each shape (m,)
        ``disk`` (alpha), ``disk_omega`` (rad/s, where |S - 1/2| peaks; inf where the peak
        is at high frequency), ``disk_gain_db``, ``disk_phase_deg``, ``gain_up_db``,
        ``gain_down_db`` (+-inf where there is none), ``gain_db``, ``gain_omega``,
        ``phase_deg``, ``phase_omega``.  No stability test here: the caller's.
    """
    m = D.shape[0]
    P, Q = D + N, D - N
    P2, Q2 = _abs2_in_x(P), _abs2_in_x(Q)
    dP2 = np.polynomial.polynomial.polyder(P2, axis=-1)
    dQ2 = np.polynomial.polynomial.polyder(Q2, axis=-1)
    crit = _pmul(dP2, Q2) - _pmul(P2, dQ2)
    roots = _real_nonneg_roots(crit)
    disk, disk_w = np.empty(m), np.empty(m)
    for i in range(m):
        xs = np.concatenate([[0.0], roots[i]])
        with np.errstate(divide="ignore", invalid="ignore"):
            r = _peval(P2[i], xs) / _peval(Q2[i], xs)
        r = np.where(np.isfinite(r) & (r >= 0), r, np.inf)
        k = int(np.argmin(r))
        if r[k] < 1.0:
            disk[i], disk_w[i] = 2.0 * np.sqrt(r[k]), np.sqrt(xs[k])
        else:  # the infimum is the high-frequency limit 1
            disk[i], disk_w[i] = 2.0, np.inf
    with np.errstate(divide="ignore", invalid="ignore"):
        gmin = (1 - 0.5 * disk) / (1 + 0.5 * disk)
        gmax = np.where(disk < 2.0, (1 + 0.5 * disk) / (1 - 0.5 * disk), np.inf)
        disk_gain = 20 * np.log10(np.minimum(1 / np.where(gmin > 0, gmin, 0.0), gmax))
        cosv = (1 + gmin * gmax) / (gmin + gmax)
        disk_phase = np.where(np.isinf(gmax), 90.0, np.degrees(np.arccos(np.clip(cosv, -1.0, 1.0))))
    # gain margins: Im(N(i w) conj D(i w)) = 0
    Nr, Ni = _on_axis(N)
    Dr, Di = _on_axis(D)
    imag = _pmul(Ni, Dr) - _pmul(Nr, Di)  # odd in omega: omega * poly(omega^2)
    real = _pmul(Nr, Dr) + _pmul(Ni, Di)
    D2 = _abs2_in_x(D)
    wroots = _real_nonneg_roots(imag[..., 1::2])  # in x = omega^2
    up, down, gw = np.full(m, np.inf), np.full(m, -np.inf), np.full(m, np.nan)
    for i in range(m):
        xs = np.concatenate([[0.0], wroots[i]])
        w = np.sqrt(xs)
        den = _peval(D2[i], xs)
        ok = den > 1e-14 * max(1.0, float(np.abs(D2[i]).max()))
        L = _peval(real[i], w)[ok] / den[ok]
        neg = L < 0
        db, wn = 20 * np.log10(-1.0 / L[neg]), w[ok][neg]  # the gain factors that reach the axis, in dB
        (up[i], wu), (down[i], wd) = _nearest(db, wn, 1.0), _nearest(db, wn, -1.0)
        gw[i] = wu if up[i] <= -down[i] else wd
    gain = np.minimum(up, -down)
    # phase margin: |N|^2 = |D|^2
    N2 = _abs2_in_x(N)
    proots = _real_nonneg_roots(N2 - D2)  # N has D's length (its s^n coefficient zero)
    pm, pw = np.full(m, np.inf), np.full(m, np.nan)
    for i in range(m):
        w = np.sqrt(proots[i])
        if len(w) == 0:
            continue
        s = 1j * w
        L = _peval(N[i], s) / _peval(D[i], s)
        phi = np.degrees(np.angle(-L))  # the angle from -1 to L
        k = int(np.argmin(np.abs(phi)))
        pm[i], pw[i] = abs(phi[k]), w[k]
    return {"disk": disk, "disk_omega": disk_w, "disk_gain_db": disk_gain, "disk_phase_deg": disk_phase,
            "gain_up_db": up, "gain_down_db": down, "gain_db": gain, "gain_omega": gw,
            "phase_deg": pm, "phase_omega": pw}


def _nearest(db: np.ndarray, w: np.ndarray, side: float) -> tuple[float, float]:
    """The gain margin on one side of 1 (dB, ``side`` +1 above, -1 below) and its
    frequency: the factor nearest 1 on that side; (side * inf, nan) where there is none."""
    sel = side * db > 0
    if not np.any(sel):
        return side * np.inf, np.nan
    j = int(np.argmin(side * db[sel]))
    return float(db[sel][j]), float(w[sel][j])


def _speeds(lo: float | None, hi: float | None, window: tuple[float, float], n_interval: int, n_window: int):
    """The speeds: Chebyshev points of the stable interval (clustering toward both ends,
    the ends themselves left out: the margins vanish there), U0, and a uniform grid of
    the window."""
    a = window[0] if lo is None else lo
    b = window[1] if hi is None else hi
    k = np.arange(1, n_interval)
    inner = a + (b - a) * 0.5 * (1 - np.cos(np.pi * k / n_interval))
    grid = np.linspace(window[0], window[1], n_window)
    u = np.unique(np.concatenate([inner, [1.0], grid]))
    return u, (u > a) & (u < b)


@dataclass(frozen=True)
class LoopMargins:
    """Loop margins at the plane input along U/U0.

    Attributes
    ----------
    design : Design
    u_ratio : numpy.ndarray
        The speeds (U/U0), sorted.
    stable : numpy.ndarray of bool
        The closed loop's own eigenvalues all in the left half-plane there.
    in_interval : numpy.ndarray of bool
        The speed lies inside the stable interval around U0.
    lo, hi : float or None
        That interval (None: to the window's edge).
    values : dict of numpy.ndarray
        :func:`margins_at`'s arrays, NaN where the loop is unstable.
    interior_dips : dict
        Per margin of :attr:`KEYS` but the lower gain margin, its refined interior local
        minima over the interval: a tuple of (value, U/U0).
    """

    design: Design
    u_ratio: np.ndarray
    stable: np.ndarray
    in_interval: np.ndarray
    lo: float | None
    hi: float | None
    values: dict
    interior_dips: dict

    KEYS = ("disk", "disk_gain_db", "disk_phase_deg", "gain_db", "gain_up_db", "gain_down_db", "phase_deg")

    def worst(self, key: str) -> tuple[float, float] | None:
        """The smallest value of ``key`` over the sampled speeds of the stable interval
        around U0 (U0 among them) and its refined interior dips (:meth:`dips`), and the
        U/U0 where it is; None without an interval."""
        v = np.abs(self.values[key]) if key == "gain_down_db" else self.values[key]
        sel = self.in_interval & self.stable & np.isfinite(v)
        if not np.any(sel):
            return None
        i = np.nonzero(sel)[0][int(np.argmin(v[sel]))]
        best = (float(self.values[key][i]), float(self.u_ratio[i]))
        if key != "gain_down_db":
            best = min((best,) + self.dips(key))
        return best

    def dips(self, key: str = "disk") -> tuple:
        """The interior local minima of ``key`` over the stable interval around U0: each
        (value, U/U0), refined (:func:`_dips`).  Where a Hopf curve passes near the
        design's T_C', the loop comes close to losing stability inside the interval, and
        the margins dip there."""
        return self.interior_dips.get(key, ())

    def at_U0(self, key: str) -> float:
        i = int(np.argmin(np.abs(self.u_ratio - 1.0)))
        return float(self.values[key][i])

    def to_dict(self) -> dict:
        def clean(a):
            return [None if not np.isfinite(x) else float(x) for x in a]

        out = {"design": self.design.name, "interval": {"lo": self.lo, "hi": self.hi},
               "u_ratio": [float(x) for x in self.u_ratio], "stable": [bool(s) for s in self.stable],
               "in_interval": [bool(s) for s in self.in_interval],
               "units": {"disk": "1", "disk_gain_db": "dB", "disk_phase_deg": "deg", "gain_db": "dB",
                         "gain_up_db": "dB", "gain_down_db": "dB", "phase_deg": "deg", "omega": "rad/s"},
               "worst": {}, "at_U0": {}}
        for k in self.KEYS + ("disk_omega", "gain_omega", "phase_omega"):
            out[k] = clean(self.values[k])
        for k in self.KEYS:
            w = self.worst(k)
            out["worst"][k] = None if w is None else {"value": w[0], "u_ratio": w[1]}
            x = self.at_U0(k)
            out["at_U0"][k] = x if np.isfinite(x) else None
        out["dips"] = {k: [{"value": a, "u_ratio": b} for a, b in self.dips(k)] for k in ("disk", "gain_db")}
        out["worst_over"] = ("the sampled speeds inside the stable interval around U0: Chebyshev points "
                             "clustering toward both ends, and U0")
        return out

    def text(self) -> str:
        d = self.design
        span = (f"U/U0 {'edge' if self.lo is None else format(self.lo, '.4f')}-"
                f"{'edge' if self.hi is None else format(self.hi, '.4f')}")
        lines = [f"{d.name}: loop margins at the plane input (loop broken at the plane command), "
                 f"stable interval {span}"]
        names = {"disk": ("disk margin alpha", "{:.3f}"), "disk_gain_db": ("disk gain margin", "{:.2f} dB"),
                 "disk_phase_deg": ("disk phase margin", "{:.1f} deg"), "gain_db": ("gain margin", "{:.2f} dB"),
                 "phase_deg": ("phase margin", "{:.1f} deg")}
        for k, (label, fmt) in names.items():
            w = self.worst(k)
            at0 = self.at_U0(k)
            s0 = fmt.format(at0) if np.isfinite(at0) else "-"
            sw = "-" if w is None else f"{fmt.format(w[0])} at U/U0 = {w[1]:.4f}"
            lines.append(f"  {label:<18} at U0 {s0:>10}; smallest over the interval {sw}")
        for val, uu in self.dips("disk"):
            lines.append(f"  the disk margin dips to {val:.4f} inside the interval at U/U0 = {uu:.4f}")
        lines.append("  (smallest over the sampled speeds inside the interval: Chebyshev points toward both ends, "
                     "and U0; the margins vanish at an end closed by a Hopf crossing, not at the reversal-speed "
                     "pitchfork, which no gain or phase change at the planes moves)")
        return "\n".join(lines)

    def plot(self, ax=None):
        """The margins against U/U0, the stable interval shaded (a ResultPlot)."""
        from workbench.presentation import plots

        return plots.ResultPlot.of(plots.plot_loop_margins(self, ax=ax))


@checked(design=is_design, n_interval=integer(8, 4000), n_window=integer(2, 4000))
def loop_margins(design: Design, *, n_interval: int = 160, n_window: int = 121) -> LoopMargins:
    """Loop margins at the plane input along U/U0 (see the module).

    Parameters
    ----------
    design : Design
        The design (fixed gains, or a gain schedule flown at each speed).
    n_interval : int
        Chebyshev points across the stable interval around U0.
    n_window : int
        Points of a uniform grid over the design's window in U/U0.

    Returns
    -------
    LoopMargins
        The margins at each speed where the closed loop is stable (by its eigenvalues).
    """
    loop = Loop.of(design)
    sm = speed_margins(design)
    lo, hi = (sm.lo, sm.hi) if sm.status == "stable" else (None, None)
    u, inside = _speeds(lo, hi, design.u_ratio_range, n_interval, n_window)
    if sm.status != "stable":
        inside = np.zeros_like(inside)
    K = np.broadcast_to(loop.gains_at_u(u), (len(u), loop.n_gains))
    lam = np.linalg.eigvals(closed_loop_matrix(loop.model, K, u * design.U0))
    stable = np.max(lam.real, axis=1) < 0
    D, N = loop_polynomials(loop, u)
    vals = margins_at(D, N)
    for k, v in vals.items():
        vals[k] = np.where(stable, v, np.nan)
    inside = inside & stable
    dips = {k: _dips(loop, u, inside, vals[k], k) for k in ("disk", "gain_db", "gain_up_db", "phase_deg")}
    # the disk-based gain and phase margins increase with alpha: their dips are alpha's
    at = {k: np.array([x[1] for x in dips["disk"]]) for k in ("disk_gain_db", "disk_phase_deg")}
    for k, where in at.items():
        vk = margins_at(*loop_polynomials(loop, where))[k] if len(where) else ()
        dips[k] = tuple((float(a), float(b)) for a, b in zip(vk, where, strict=True))
    return LoopMargins(design=design, u_ratio=u, stable=stable, in_interval=inside, lo=lo, hi=hi, values=vals,
                       interior_dips=dips)


def _dips(loop: Loop, u: np.ndarray, inside: np.ndarray, v: np.ndarray, key: str) -> tuple:
    """The interior local minima of one margin over consecutive speeds of the interval,
    each refined on three rounds of 41 points between its neighbours: ((value, U/U0), ...)."""
    sel = np.nonzero(inside)[0]
    out = []
    for a, i, b in zip(sel[:-2], sel[1:-1], sel[2:], strict=True):
        if not (b == i + 1 == a + 2 and v[i] < v[a] and v[i] < v[b]):
            continue
        lo, hi = float(u[a]), float(u[b])
        for _ in range(3):
            uu = np.linspace(lo, hi, 41)
            vals = margins_at(*loop_polynomials(loop, uu))[key]
            k = int(np.argmin(vals))
            lo, hi = float(uu[max(k - 1, 0)]), float(uu[min(k + 1, 40)])
        out.append((float(vals[k]), float(uu[k])))
    return tuple(out)
