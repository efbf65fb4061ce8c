"""Periodic orbits by orthogonal collocation, continued by pseudo-arclength (issue 9).

The method of AUTO-07p (Doedel et al.) and MatCont, on a :class:`~workbench.vectorfield.VectorField`:

- Time is scaled to [0, 1]; an orbit of period T solves x' = T f(x, p).  The interval
  is cut into NTST mesh intervals; on each, x is the polynomial of degree NCOL through
  NCOL + 1 equally spaced nodes (neighbouring intervals share their end node, the last
  node is the first: periodicity), and the equation holds at the NCOL Gauss-Legendre
  points of the interval (collocation).
- The phase is fixed by the integral condition  int_0^1 x(t) . x_ref'(t) dt = 0  with
  the previous orbit as reference (the least phase shift between neighbours).
- The branch (x, T, p) is followed by pseudo-arclength continuation: a predictor
  along the tangent, then Newton's method on the collocation system plus the
  condition <Y - Y_prev, Ydot_prev> = ds.  The Jacobian is sparse (blocks per mesh
  interval and two dense rows) and factorised by SuperLU.  Folds of the branch need
  nothing special: the arclength condition keeps the system regular there.
- Floquet multipliers come from the same Jacobian by condensation of parameters: each
  interval's collocation equations map its first node to its last, and the product of
  these NTST maps is the monodromy matrix.  The trivial multiplier is the one whose
  eigenvector is the flow direction f(x(0)); the slow depth mode's multiplier, within
  1e-3 of 1 beside it, is told apart that way, not by its distance from 1.
- Mesh adaptation (every few steps) equidistributes AUTO's monitor, the NCOL-th
  derivative's size to the power 1/(NCOL + 1).
- Along the branch: folds of cycles (LPC: the tangent's dp changes sign; located by a
  secant search on the step length, so its parameter value is exact to the corrector's
  tolerance), period doubling (PD: a real multiplier through -1) and Neimark-Sacker
  (NS: a complex pair through the unit circle), located by interpolation.
- A branch ends at a given amplitude, at the window edge, where its amplitude returns to
  zero at another Hopf point (a bridge), where its period grows without bound (a
  homoclinic approach), after a number of steps, or where Newton's method fails at the
  smallest step; the end says which.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

__all__ = ["Mesh", "Orbit", "ContinuationSettings", "continue_from_hopf", "BranchRun", "SpecialPoint",
           "orbit_at"]


def _lagrange(nodes: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Values and derivatives of the Lagrange basis on ``nodes`` at points ``z``: (len(z), len(nodes))."""
    nodes = np.asarray(nodes, dtype=float)
    z = np.asarray(z, dtype=float)
    m = len(nodes)
    off = ~np.eye(m, dtype=bool)
    den = np.prod(np.where(off, nodes[:, None] - nodes[None, :], 1.0), axis=1)  # (m,)
    diff = z[:, None] - nodes[None, :]  # (T, m)
    # factor (k, i): z - nodes[i] for i != k, else 1; L_k = prod_i factor / den_k
    fac = np.where(off[None], diff[:, None, :], 1.0)  # (T, m, m)
    L = np.prod(fac, axis=2) / den
    # dL_k = sum over i != k of the product over r != k, i: leave out one factor at a time
    dL = np.zeros_like(L)
    for i in range(m):
        without = fac.copy()
        without[:, :, i] = 1.0
        dL += np.where(off[None, :, i], np.prod(without, axis=2), 0.0)
    return L, dL / den


@dataclass(frozen=True)
class Mesh:
    """NTST intervals of [0, 1] with NCOL collocation points each."""

    t: np.ndarray  # (NTST + 1,) interval ends
    ncol: int

    @property
    def ntst(self) -> int:
        return len(self.t) - 1

    @property
    def h(self) -> np.ndarray:
        return np.diff(self.t)

    @staticmethod
    def uniform(ntst: int, ncol: int) -> "Mesh":
        return Mesh(t=np.linspace(0.0, 1.0, ntst + 1), ncol=ncol)

    def basis(self):
        """(A, D, w, zeta): basis values and derivatives at the Gauss points, weights."""
        return _basis(self.ncol)

    def node_times(self) -> np.ndarray:
        """Times of the NTST * NCOL distinct nodes."""
        frac = np.arange(self.ncol) / self.ncol
        return (self.t[:-1, None] + self.h[:, None] * frac[None, :]).ravel()

    def node_index(self) -> np.ndarray:
        """(NTST, NCOL + 1) indices of each interval's nodes (the last wraps to 0)."""
        j = np.arange(self.ntst)[:, None] * self.ncol + np.arange(self.ncol + 1)[None, :]
        return j % (self.ntst * self.ncol)


_BASIS: dict[int, tuple] = {}


def _basis(ncol: int):
    if ncol not in _BASIS:
        g, w = np.polynomial.legendre.leggauss(ncol)
        zeta = 0.5 * (g + 1.0)
        nodes = np.linspace(0.0, 1.0, ncol + 1)
        A, D = _lagrange(nodes, zeta)
        _BASIS[ncol] = (A, D, 0.5 * w, zeta, nodes)
    return _BASIS[ncol]


def evaluate(X: np.ndarray, mesh: Mesh, times: np.ndarray) -> np.ndarray:
    """The piecewise polynomial with node values X (n, NTST*NCOL) at ``times`` in [0, 1]."""
    times = np.mod(np.asarray(times, dtype=float), 1.0)
    j = np.clip(np.searchsorted(mesh.t, times, side="right") - 1, 0, mesh.ntst - 1)
    zeta = (times - mesh.t[j]) / mesh.h[j]
    nodes = np.linspace(0.0, 1.0, mesh.ncol + 1)
    L, _ = _lagrange(nodes, zeta)  # (len(times), NCOL + 1)
    idx = mesh.node_index()[j]  # (len(times), NCOL + 1)
    return np.einsum("tk,ntk->nt", L, X[:, idx])


@dataclass(frozen=True)
class Orbit:
    """One periodic orbit on a mesh: node values X (n, NTST*NCOL), period T, parameter p."""

    X: np.ndarray
    T: float
    p: float
    mesh: Mesh

    def sample(self, m: int = 400) -> np.ndarray:
        """States at m equally spaced times over one period: (n, m)."""
        return evaluate(self.X, self.mesh, np.arange(m) / m)

    def half_swing(self, m: int = 400) -> np.ndarray:
        """Half peak-to-peak of each state over one period."""
        s = self.sample(m)
        return 0.5 * (s.max(axis=1) - s.min(axis=1))


@dataclass(frozen=True)
class ContinuationSettings:
    """Settings of a branch (AUTO's NTST, NCOL, DS, DSMIN, DSMAX, NMX, EPSL)."""

    ntst: int = 24
    ncol: int = 4
    ds: float = 0.004
    ds_min: float = 1e-7
    ds_max: float = 0.1
    max_steps: int = 400
    newton_tol: float = 1e-9
    max_newton: int = 10
    adapt_every: int = 4
    start_amplitude: float = 0.004  # of the scaled state, in the arclength norm
    period_growth: float = 25.0     # end: T above this times the Hopf period


@dataclass(frozen=True)
class SpecialPoint:
    kind: str  # "LPC", "PD", "NS"
    index: int  # the point after which it lies
    orbit: Orbit
    multipliers: np.ndarray


@dataclass
class BranchRun:
    """What continue_from_hopf returns: the orbits, their multipliers and stability,
    the special points and how the branch ended."""

    orbits: list = field(default_factory=list)
    multipliers: list = field(default_factory=list)
    stable: list = field(default_factory=list)
    accurate: list = field(default_factory=list)  # multipliers to be trusted (trivial one = 1)
    special: list = field(default_factory=list)
    end: str = ""
    newton_steps: int = 0
    last_dp: float = 0.0  # the tangent's dp at the last orbit (sign change: a fold)


class _System:
    """The collocation system of one vector field on one mesh."""

    def __init__(self, field, mesh: Mesh, scale: np.ndarray, T_scale: float):
        self.F, self.mesh = field, mesh
        self.n = field.n
        self.scale = np.asarray(scale, dtype=float)
        self.T_scale = T_scale
        self._setup()

    def _setup(self):
        m = self.mesh
        self.A, self.D, self.wq, _, _ = m.basis()
        self.idx = m.node_index()  # (NTST, NCOL+1)
        self.nn = m.ntst * m.ncol
        self.size = self.n * self.nn + 2
        n, N, C = self.n, m.ntst, m.ncol
        # sparsity pattern of the collocation block: rows (j, c, i), cols (node(j, k), l)
        jj, cc, ii, kk, ll = np.meshgrid(np.arange(N), np.arange(C), np.arange(n), np.arange(C + 1),
                                         np.arange(n), indexing="ij")
        self._rows = ((jj * C + cc) * n + ii).ravel()
        self._cols = (self.idx[jj, kk] * n + ll).ravel()
        self._jj, self._cc, self._ii, self._kk, self._ll = (a.ravel() for a in (jj, cc, ii, kk, ll))
        # the whole pattern, in the order jacobian() lists its values, and its CSC form
        nc = n * N * C
        rT = np.transpose(np.arange(nc).reshape(N, C, n), (2, 0, 1)).ravel()
        rows = np.concatenate([self._rows, rT, rT, np.full(n * self.nn, nc), np.full(self.size, nc + 1)])
        cols = np.concatenate([self._cols, np.full(nc, self.size - 2), np.full(nc, self.size - 1),
                               np.arange(n * self.nn), np.arange(self.size)])
        pattern = sp.csc_matrix((np.arange(1, len(rows) + 1, dtype=float), (rows, cols)),
                                shape=(self.size, self.size))
        pattern.sort_indices()
        self._perm = pattern.data.astype(np.int64) - 1
        self._indices, self._indptr = pattern.indices.copy(), pattern.indptr.copy()
        w = np.empty(self.size)
        w[: n * self.nn] = np.tile(1.0 / self.scale**2, self.nn) / self.nn
        w[-2] = 1.0 / self.T_scale**2
        w[-1] = 1.0
        self.W = w

    # -- unpacking -------------------------------------------------------------
    def split(self, Y):
        X = Y[: self.n * self.nn].reshape(self.nn, self.n).T
        return X, Y[-2], Y[-1]

    def pack(self, X, T, p):
        return np.concatenate([X.T.ravel(), [T, p]])

    def at_gauss(self, X):
        """States and their derivatives (d/dt on [0, 1]) at the collocation points."""
        Xj = X[:, self.idx]  # (n, NTST, NCOL+1)
        Xc = np.einsum("ck,njk->njc", self.A, Xj)
        dX = np.einsum("ck,njk->njc", self.D, Xj) / self.mesh.h[None, :, None]
        return Xc, dX

    def dot(self, a, b) -> float:
        return float(np.sum(self.W * a * b))

    # -- residual and Jacobian ------------------------------------------------------
    def residual(self, Y, ref_dX, Y0, tangent, ds):
        X, T, p = self.split(Y)
        n, N, C = self.n, self.mesh.ntst, self.mesh.ncol
        Xc, dX = self.at_gauss(X)
        fc = self.F.f(Xc.reshape(n, -1), p).reshape(n, N, C)
        R = dX - T * fc  # (n, NTST, NCOL)
        phase = np.sum(self.wq[None, None, :] * self.mesh.h[None, :, None] * Xc * ref_dX)
        arc = self.dot(Y - Y0, tangent) - ds
        return np.concatenate([np.transpose(R, (1, 2, 0)).ravel(), [phase, arc]])

    def jacobian(self, Y, ref_dX, tangent):
        X, T, p = self.split(Y)
        n, N, C = self.n, self.mesh.ntst, self.mesh.ncol
        Xc, _ = self.at_gauss(X)
        flat = Xc.reshape(n, -1)
        J = self.F.jac(flat, p).reshape(N, C, n, n)
        fc = self.F.f(flat, p).reshape(n, N, C)
        fp = self.F.dfdp(flat, p).reshape(n, N, C)
        h = self.mesh.h
        j, c, i, k, ll = self._jj, self._cc, self._ii, self._kk, self._ll
        vals = self.D[c, k] / h[j] * (i == ll) - T * self.A[c, k] * J[j, c, i, ll]
        # T and p columns
        vT = (-fc).ravel()
        vp = (-T * fp).ravel()
        # phase row: d/dX of sum_jc wq h A[c,k] X[:, node] . ref_dX
        coef = (self.wq[None, :] * h[:, None])[:, :, None] * self.A[None, :, :]  # (N, C, C+1)
        phase_row = np.zeros(self.n * self.nn)
        contrib = np.einsum("jck,njc->jkn", coef, ref_dX)  # (N, C+1, n)
        np.add.at(phase_row.reshape(self.nn, n), self.idx.ravel(), contrib.reshape(-1, n))
        arc_row = self.W * tangent
        data = np.concatenate([vals, vT, vp, phase_row, arc_row])[self._perm]
        return sp.csc_matrix((data, self._indices, self._indptr), shape=(self.size, self.size)), J

    def transfer(self, Y, J=None) -> np.ndarray:
        """Each interval's linearised map from its first node to its last (condensation
        of the collocation equations): G (NTST, n, n), monodromy = G[-1] ... G[0]."""
        X, T, p = self.split(Y)
        n, N, C = self.n, self.mesh.ntst, self.mesh.ncol
        if J is None:
            Xc, _ = self.at_gauss(X)
            J = self.F.jac(Xc.reshape(n, -1), p).reshape(N, C, n, n)
        h = self.mesh.h
        # block of interval j: rows (c, i), cols (k, l)
        eye = np.eye(n)
        B = (self.D[None, :, None, :, None] / h[:, None, None, None, None] * eye[None, None, :, None, :]
             - T * self.A[None, :, None, :, None] * J[:, :, :, None, :])  # (N, C, n, C+1, n)
        B = B.reshape(N, C * n, (C + 1) * n)
        return -np.linalg.solve(B[:, :, n:], B[:, :, :n])[:, -n:, :]  # (N, n, n): end <- start

    def remesh(self, Y, tangent, new: Mesh):
        """The solution and the tangent on a new mesh (interpolated)."""
        X, T, p = self.split(Y)
        Xt, Tt, pt = self.split(tangent)
        times = new.node_times()
        old = self.mesh
        Xn, Xtn = evaluate(X, old, times), evaluate(Xt, old, times)
        self.mesh = new
        self._setup()
        return self.pack(Xn, T, p), self.pack(Xtn, Tt, pt)


def _adapted(mesh: Mesh, X: np.ndarray) -> Mesh:
    """AUTO's equidistribution of |x^(NCOL)|^(1/(NCOL+1)) over the intervals."""
    C = mesh.ncol
    idx = mesh.node_index()
    Xj = X[:, idx]  # (n, NTST, C+1)
    diff = Xj
    for _ in range(C):
        diff = np.diff(diff, axis=-1)
    deriv = np.linalg.norm(diff[..., 0], axis=0) / (mesh.h / C) ** C  # (NTST,)
    mon = (deriv + 1e-12 * deriv.max() + 1e-300) ** (1.0 / (C + 1))
    mon = (mon + np.roll(mon, 1) + np.roll(mon, -1)) / 3  # smooth
    cum = np.concatenate([[0.0], np.cumsum(mon * mesh.h)])
    cum /= cum[-1]
    t_new = np.interp(np.linspace(0.0, 1.0, mesh.ntst + 1), cum, mesh.t)
    t_new[0], t_new[-1] = 0.0, 1.0
    # keep intervals from collapsing
    h = np.maximum(np.diff(t_new), 0.05 / mesh.ntst)
    t_new = np.concatenate([[0.0], np.cumsum(h / h.sum())])
    return Mesh(t=t_new, ncol=C)


def floquet(G: np.ndarray, f0: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Floquet multipliers from the interval maps G, the trivial one first.

    The plain product G[-1] ... G[0] loses every multiplier small beside the largest
    (a strongly unstable mode gives 1e15 and more, and then even the trivial one comes
    out as 1.7 or -144).  Then the multipliers are the finite eigenvalues of the cyclic
    pencil  G_N x_{N-1} = mu x_0,  G_j x_{j-1} = x_j  (Fairgrieve & Jepson 1991), by the
    QZ algorithm, which is backward stable on the well-scaled blocks.  The trivial
    multiplier is the one whose eigenvector is the flow direction f(x(0)).
    """
    N, n, _ = G.shape
    M = np.eye(n)
    for Gj in G:
        M = Gj @ M
    mu, V = np.linalg.eig(M)
    if not np.all(np.isfinite(mu)) or np.max(np.abs(mu)) > 1e6:
        import scipy.linalg as sl

        size = N * n
        A = np.zeros((size, size))
        B = np.zeros((size, size))
        A[:n, (N - 1) * n:] = G[-1]
        B[:n, :n] = np.eye(n)
        for j in range(1, N):
            A[j * n:(j + 1) * n, (j - 1) * n:j * n] = G[j - 1]
            A[j * n:(j + 1) * n, j * n:(j + 1) * n] = -np.eye(n)
        w, vr = sl.eig(A, B, homogeneous_eigvals=True)
        alpha, beta = w
        finite = np.argsort(-np.abs(beta))[:n]
        with np.errstate(divide="ignore", invalid="ignore"):
            mu = np.where(np.abs(beta[finite]) > 1e-300 * np.abs(alpha[finite]),
                          alpha[finite] / beta[finite], np.inf)
        V = vr[:n, finite]
    v = V / scale[:, None]
    g = f0 / scale
    cos = np.abs(np.conj(v).T @ g) / (np.linalg.norm(v, axis=0) * np.linalg.norm(g) + 1e-300)
    k = int(np.argmax(cos))
    order = [k] + [i for i in np.argsort(-np.abs(mu)) if i != k]
    return mu[order]


def continue_from_hopf(field, p_hopf: float, omega: float, *, scale, settings: ContinuationSettings | None = None,
                       p_range: tuple[float, float] = (-np.inf, np.inf), stop_amplitude=None,
                       other_hopf=()) -> BranchRun:
    """Follow the branch of periodic orbits born at a Hopf point.

    The branch leaves the Hopf point along the critical eigenvector's cycle (the tangent
    of the branch there is pure amplitude), so it has one direction.

    Parameters
    ----------
    field : VectorField
        The vector field f(x, p) and its derivatives.
    p_hopf : float
        Parameter value of the Hopf point (the equilibrium is x = 0).
    omega : float
        Its frequency (rad per time unit of the field).
    scale : array (n,)
        Typical size of each state (the norm of the arclength condition uses x / scale).
    settings : ContinuationSettings, optional
        Mesh, tolerances and step control (default ``ContinuationSettings()``).
    p_range : (lo, hi)
        The window; the branch ends at its edge.
    stop_amplitude : callable(Orbit) -> bool, optional
        True where the branch has reached its largest wanted amplitude.
    other_hopf : sequence of float
        Parameter values of other Hopf points, where a branch may end (a bridge).

    Returns
    -------
    BranchRun
        The orbits, their Floquet multipliers and stability, the special points (LPC, PD,
        NS) and why the branch ended.
    """
    s = settings or ContinuationSettings()
    scale = np.asarray(scale, dtype=float)
    n = field.n
    A0 = field.jac(np.zeros((n, 1)), p_hopf)[0]
    ev, V = np.linalg.eig(A0)
    k = int(np.argmin(np.abs(ev - 1j * omega)))
    q = V[:, k]
    mesh = Mesh.uniform(s.ntst, s.ncol)
    T0 = 2 * np.pi / omega
    sysm = _System(field, mesh, scale, T0)
    times = mesh.node_times()
    Xt = np.real(q[:, None] * np.exp(2j * np.pi * times)[None, :])
    tangent = sysm.pack(Xt, 0.0, 0.0)
    tangent /= np.sqrt(sysm.dot(tangent, tangent))
    Y_prev = sysm.pack(np.zeros_like(Xt), T0, p_hopf)
    run = BranchRun()
    ds = s.start_amplitude
    ref_dX = sysm.at_gauss(Xt)[1]
    amp0 = amp_prev = None
    p_lo, p_hi = p_range
    while len(run.orbits) < s.max_steps:
        Y = Y_prev + ds * tangent
        ok, Y, J, its = _newton(sysm, Y, ref_dX, Y_prev, tangent, ds, s)
        run.newton_steps += its
        if not ok:
            if ds / 2 < s.ds_min:
                run.end = "no_convergence: Newton's method failed at the smallest step"
                break
            ds /= 2
            continue
        # new tangent: solve J z = e_last (J's last row is the old tangent)
        e = np.zeros(sysm.size)
        e[-1] = 1.0
        z = _lu(J).solve(e)
        z /= np.sqrt(sysm.dot(z, z))
        X, T, p = sysm.split(Y)
        orbit = Orbit(X=X, T=float(T), p=float(p), mesh=sysm.mesh)
        mu = floquet(sysm.transfer(Y), field.f(X[:, :1], p)[:, 0], scale)
        nontriv = mu[1:]
        # the trivial multiplier is 1 exactly; far from it, the others are not to be trusted
        # (a strongly unstable cycle: multipliers beyond 1e15 swamp the rest)
        accurate = bool(np.isfinite(mu[0]) and abs(mu[0] - 1.0) < 1e-3)
        stable = accurate and bool(np.all(np.abs(nontriv) < 1.0))
        amp = float(np.max(orbit.half_swing(64) / scale))
        if amp0 is None:
            amp0 = amp
        # special points between the previous orbit and this one
        if run.orbits:
            prev_t = run.last_dp
            tiny = min(amp_prev, amp) < 5 * amp0  # near a Hopf point dp ~ 0: no fold there
            if np.sign(prev_t) != np.sign(z[-1]) and prev_t != 0 and not tiny:
                lpc = _locate_fold(sysm, Y_prev, tangent, ds, ref_dX, s)
                if lpc is not None:
                    Xf, Tf, pf = sysm.split(lpc[0])
                    of = Orbit(X=Xf, T=float(Tf), p=float(pf), mesh=sysm.mesh)
                    if float(np.max(of.half_swing(64) / scale)) > 5 * amp0:  # not a Hopf end
                        run.special.append(SpecialPoint("LPC", len(run.orbits) - 1, of, lpc[1]))
            kind = _crossing_kind(run.multipliers[-1][1:], nontriv) if accurate and run.accurate[-1] else None
            if kind is not None:
                run.special.append(SpecialPoint(kind, len(run.orbits) - 1, orbit, mu))
        run.orbits.append(orbit)
        run.multipliers.append(mu)
        run.stable.append(stable)
        run.accurate.append(accurate)
        run.last_dp = z[-1]
        amp_prev = amp
        # ends
        if stop_amplitude is not None and stop_amplitude(orbit):
            run.end = "amplitude_limit"
            break
        if not p_lo <= p <= p_hi:
            run.end = "window_edge"
            break
        if T > s.period_growth * T0:
            run.end = "period_growth: the period grows without bound (a homoclinic approach)"
            break
        if len(run.orbits) > 3 and amp < max(10 * amp0, 0.03):
            near = [h for h in other_hopf if abs(h - p) < 0.01 * max(1.0, abs(h))]
            if near:
                run.end = f"hopf: the branch returns to the equilibrium at the Hopf point p = {near[0]:.6g}"
                break
            if amp < 2 * amp0 and abs(p - p_hopf) < 1e-3 * max(1.0, abs(p_hopf)):
                run.end = "returned to the starting Hopf point"
                break
        lpcs = [sp_ for sp_ in run.special if sp_.kind == "LPC"]
        if len(lpcs) >= 2 and any(abs(a.orbit.p - lpcs[-1].orbit.p) < 1e-7 * max(1.0, abs(a.orbit.p))
                                  and abs(a.orbit.T - lpcs[-1].orbit.T) < 1e-6 * a.orbit.T for a in lpcs[:-1]):
            run.end = "closed: the branch comes back onto itself"
            break
        # step size
        if its <= 3:
            ds = min(ds * 1.4, s.ds_max)
        elif its >= 6:
            ds = max(ds * 0.6, s.ds_min)
        # small cycles: steps no longer than the amplitude, so that no step jumps across
        # a Hopf point onto the equilibrium
        ds = min(ds, max(amp, s.start_amplitude))
        # adapt mesh, carry on
        Y_prev, tangent = Y, z
        if s.adapt_every and len(run.orbits) % s.adapt_every == 0:
            new = _adapted(sysm.mesh, X)
            Y_prev, tangent = sysm.remesh(Y_prev, tangent, new)
            tangent /= np.sqrt(sysm.dot(tangent, tangent))
        ref_dX = sysm.at_gauss(sysm.split(Y_prev)[0])[1]
    else:
        run.end = "max_steps"
    return run


def _crossing_kind(before: np.ndarray, after: np.ndarray) -> str | None:
    """PD or NS if a non-trivial multiplier crossed the unit circle between two orbits.

    Only the number of multipliers outside the circle is compared (huge multipliers of
    strongly unstable modes flicker between real and complex in floating point, which
    is no bifurcation); the one that crossed is the one nearest the circle.  A real
    positive one crossing is a fold or a branch point, which the tangent detects.
    """
    if int(np.sum(np.abs(before) > 1.0)) == int(np.sum(np.abs(after) > 1.0)):
        return None
    m = after[np.argmin(np.abs(np.abs(after) - 1.0))]
    if abs(abs(m) - 1.0) > 0.3:
        return None
    if abs(m.imag) > 1e-6 * abs(m):
        return "NS"
    return "PD" if m.real < 0 else None


def _lu(J):
    """SuperLU with the minimum-degree ordering of J^T + J: the collocation matrix is
    nearly symmetric in structure, and this ordering keeps the fill-in (and the time)
    about five times below the default."""
    return spla.splu(J, permc_spec="MMD_AT_PLUS_A")


def _newton(sysm: _System, Y, ref_dX, Y0, tangent, ds, s: ContinuationSettings):
    """Newton's method; the factorisation is kept while the corrections shrink fast
    (the chord method), and refreshed when they do not.  Returns (ok, Y, J, iterations)
    with J the Jacobian at the solution."""
    lu, last = None, np.inf
    for it in range(1, s.max_newton + 1):
        R = sysm.residual(Y, ref_dX, Y0, tangent, ds)
        if lu is None:
            J, _ = sysm.jacobian(Y, ref_dX, tangent)
            try:
                lu = _lu(J)
            except RuntimeError:  # singular
                return False, Y, None, it
        dY = lu.solve(-R)
        if not np.all(np.isfinite(dY)):
            return False, Y, None, it
        Y = Y + dY
        size = np.sqrt(sysm.dot(dY, dY))
        if size < s.newton_tol * (1.0 + np.sqrt(sysm.dot(Y, Y))):
            J, _ = sysm.jacobian(Y, ref_dX, tangent)
            return True, Y, J, it
        if size > 0.3 * last:
            lu = None  # slow convergence: a fresh Jacobian next time
        last = size
    return False, Y, None, s.max_newton


def _locate_fold(sysm: _System, Y_prev, tangent, ds, ref_dX, s: ContinuationSettings):
    """The fold between Y_prev and the step ds: where the tangent's dp vanishes (secant on ds)."""
    e = np.zeros(sysm.size)
    e[-1] = 1.0

    def at(step):
        ok, Y, J, _ = _newton(sysm, Y_prev + step * tangent, ref_dX, Y_prev, tangent, step, s)
        if not ok:
            return None
        z = _lu(J).solve(e)
        z /= np.sqrt(sysm.dot(z, z))
        return Y, z

    a, b = 0.0, ds
    fa = tangent[-1]
    rb = at(b)
    if rb is None:
        return None
    fb = rb[1][-1]
    best = rb
    for _ in range(40):
        if fb == fa:
            break
        c = b - fb * (b - a) / (fb - fa)
        if not (min(a, b) < c < max(a, b)):
            c = 0.5 * (a + b)
        rc = at(c)
        if rc is None:
            break
        fc = rc[1][-1]
        best = rc
        if abs(fc) < 1e-10:
            break
        if np.sign(fc) == np.sign(fa):
            a, fa = c, fc
        else:
            b, fb = c, fc
        if abs(b - a) < 1e-12:
            break
    Y, _ = best
    X, T, p = sysm.split(Y)
    mu = floquet(sysm.transfer(Y), sysm.F.f(X[:, :1], p)[:, 0], sysm.scale)
    return Y, mu


def orbit_at(field, orbit: Orbit, p: float, *, scale, settings: ContinuationSettings | None = None):
    """The orbit at parameter value exactly ``p``, corrected from a nearby ``orbit``.

    Natural-parameter Newton: the arclength condition is replaced by p fixed.

    Parameters
    ----------
    field : VectorField
        The vector field.
    orbit : Orbit
        A nearby orbit (the initial guess).
    p : float
        The parameter value wanted.
    scale : array (n,)
        Typical size of each state.
    settings : ContinuationSettings, optional
        Mesh and tolerances (default ``ContinuationSettings()``).

    Returns
    -------
    (Orbit, numpy.ndarray, bool) or None
        The orbit, its Floquet multipliers and whether it is stable; None if Newton's
        method fails.
    """
    s = settings or ContinuationSettings()
    sysm = _System(field, orbit.mesh, np.asarray(scale, dtype=float), orbit.T)
    Y0 = sysm.pack(orbit.X, orbit.T, orbit.p)
    e = np.zeros(sysm.size)
    e[-1] = 1.0  # W[-1] = 1: <Y - Y0, e>_W = p - p0
    ref_dX = sysm.at_gauss(orbit.X)[1]
    Y = Y0.copy()
    Y[-1] = p
    ok, Y, J, _ = _newton(sysm, Y, ref_dX, Y0, e, p - orbit.p, s)
    if not ok:
        return None
    X, T, pp = sysm.split(Y)
    mu = floquet(sysm.transfer(Y), field.f(X[:, :1], pp)[:, 0], sysm.scale)
    accurate = bool(np.isfinite(mu[0]) and abs(mu[0] - 1.0) < 1e-3)
    return Orbit(X=X, T=float(T), p=float(pp), mesh=orbit.mesh), mu, accurate and bool(np.all(np.abs(mu[1:]) < 1.0))
