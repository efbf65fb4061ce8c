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
  (NS: a complex pair through the unit circle, at least 0.05 rad off the real axis),
  located by interpolation; multipliers within 1e-2 of 1 (the trivial one, a fold's,
  the slow depth mode's) are left out of those two tests.
- A branch ends at a given amplitude, at the window edge, where its amplitude returns to
  zero at another Hopf point (a bridge), where its period passes a limit (a homoclinic
  approach where the parameter stood still meanwhile: ``continuation.period_growth_end``),
  after a number of steps, or where Newton's method fails at the smallest step; the end
  says which.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np
import scipy.linalg as sl
import scipy.sparse as sp

__all__ = ["Mesh", "Orbit", "evaluate", "floquet"]


def _lagrange(nodes: np.ndarray, z: np.ndarray, derivative: bool = True):
    """Values and derivatives of the Lagrange basis on ``nodes`` at points ``z``: (len(z),
    len(nodes)) each; the values alone without ``derivative`` (the costly part is the
    derivative's leave-one-out products)."""
    nodes = np.asarray(nodes, dtype=float)
    z = np.asarray(z, dtype=float)
    m = len(nodes)
    off = ~np.eye(m, dtype=bool)
    den = np.prod(np.where(off, nodes[:, None] - nodes[None, :], 1.0), axis=1)  # (m,)
    diff = z[:, None] - nodes[None, :]  # (T, m)
    # factor (k, i): z - nodes[i] for i != k, else 1; L_k = prod_i factor / den_k
    fac = np.where(off[None], diff[:, None, :], 1.0)  # (T, m, m)
    L = np.prod(fac, axis=2) / den
    if not derivative:
        return L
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

    @cached_property
    def h(self) -> np.ndarray:
        """The interval lengths (kept: every assembly asks for them)."""
        return np.diff(self.t)

    @staticmethod
    def uniform(ntst: int, ncol: int) -> "Mesh":
        return Mesh(t=np.linspace(0.0, 1.0, ntst + 1), ncol=ncol)

    @cached_property
    def _samplers(self) -> dict:
        """:func:`evaluate`'s basis values and node indices at m equally spaced times, by m."""
        return {}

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
    """The piecewise polynomial with node values X at ``times`` in [0, 1].

    Parameters
    ----------
    X : numpy.ndarray, shape (n, NTST * NCOL)
        The node values of an orbit (the periodic last node is the first).
    mesh : Mesh
        Its mesh.
    times : array_like
        Scaled times (fractions of the period; taken modulo 1).

    Returns
    -------
    numpy.ndarray, shape (n, len(times))
        The orbit's states there.
    """
    L, idx = _evaluation_basis(mesh, times)
    return np.einsum("tk,ntk->nt", L, X[:, idx])


def _evaluation_basis(mesh: Mesh, times):
    """The Lagrange basis values (len(times), NCOL + 1) at ``times`` and the node indices
    of the intervals they fall in, the same shape."""
    times = np.mod(np.asarray(times, dtype=float), 1.0)
    j = np.clip(np.searchsorted(mesh.t, times, side="right") - 1, 0, mesh.ntst - 1)
    zeta = (times - mesh.t[j]) / mesh.h[j]
    nodes = np.linspace(0.0, 1.0, mesh.ncol + 1)
    return _lagrange(nodes, zeta, derivative=False), mesh.node_index()[j]


@dataclass(frozen=True)
class Orbit:
    """One periodic orbit on a mesh: node values X (n, NTST*NCOL), period T, parameter p."""

    X: np.ndarray
    T: float
    p: float
    mesh: Mesh

    def sample(self, m: int = 400) -> np.ndarray:
        """States at m equally spaced times over one period: (n, m)."""
        cache = self.mesh._samplers
        if m not in cache:
            cache[m] = _evaluation_basis(self.mesh, np.arange(m) / m)
        L, idx = cache[m]
        return np.einsum("tk,ntk->nt", L, self.X[:, idx])

    def half_swing(self, m: int = 400) -> np.ndarray:
        """Half peak-to-peak of each state over one period."""
        s = self.sample(m)
        return 0.5 * (s.max(axis=1) - s.min(axis=1))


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
        self._AD = np.concatenate([self.A, self.D]).T  # (NCOL+1, 2 NCOL): both at once (at_gauss)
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
        self._csc = None  # the sparse pattern, built by jacobian() when first asked
        w = np.empty(self.size)
        w[: n * self.nn] = np.tile(1.0 / self.scale**2, self.nn) / self.nn
        w[-2] = 1.0 / self.T_scale**2
        w[-1] = 1.0
        self.W = w

    def _pattern(self):
        """The whole Jacobian's pattern in the order :meth:`jacobian` lists its values,
        and its CSC form: (permutation, indices, indptr)."""
        if self._csc is None:
            n, N, C = self.n, self.mesh.ntst, self.mesh.ncol
            nc = n * N * C
            rT = np.transpose(np.arange(nc).reshape(N, C, n), (2, 0, 1)).ravel()
            rows = np.concatenate([self._rows, rT, rT, np.full(n * self.nn, nc), np.full(self.size, nc + 1)])
            cols = np.concatenate([self._cols, np.full(nc, self.size - 2), np.full(nc, self.size - 1),
                                   np.arange(n * self.nn), np.arange(self.size)])
            pattern = sp.csc_matrix((np.arange(1, len(rows) + 1, dtype=float), (rows, cols)),
                                    shape=(self.size, self.size))
            pattern.sort_indices()
            self._csc = (pattern.data.astype(np.int64) - 1, pattern.indices.copy(), pattern.indptr.copy())
        return self._csc

    # -- unpacking -------------------------------------------------------------
    def split(self, Y):
        X = Y[: self.n * self.nn].reshape(self.nn, self.n).T
        return X, Y[-2], Y[-1]

    def pack(self, X, T, p):
        return np.concatenate([X.T.ravel(), [T, p]])

    def at_gauss(self, X):
        """States and their derivatives (d/dt on [0, 1]) at the collocation points."""
        both = X[:, self.idx] @ self._AD  # (n, NTST, 2 NCOL): the nodes (n, NTST, NCOL+1) through [A; D]
        C = self.mesh.ncol
        return both[:, :, :C], both[:, :, C:] / self.mesh.h[None, :, None]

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

    def _terms(self, Y):
        """(X, T, p, J, f, f_p) at the collocation points: J (NTST, NCOL, n, n), f and
        f_p (n, NTST, NCOL)."""
        X, T, p = self.split(Y)
        n, N, C = self.n, self.mesh.ntst, self.mesh.ncol
        flat = self.at_gauss(X)[0].reshape(n, -1)
        return (X, T, p, self.F.jac(flat, p).reshape(N, C, n, n), self.F.f(flat, p).reshape(n, N, C),
                self.F.dfdp(flat, p).reshape(n, N, C))

    def _phase_row(self, ref_dX) -> np.ndarray:
        """The phase condition's derivative in the node values, (NTST NCOL, n): d/dX of
        sum_jc wq h A[c, k] X[:, node] . ref_dX."""
        n = self.n
        coef = (self.wq[None, :] * self.mesh.h[:, None])[:, :, None] * self.A[None, :, :]  # (N, C, C+1)
        contrib = np.einsum("jck,njc->jkn", coef, ref_dX)  # (N, C+1, n): each interval's share
        row = np.zeros((self.nn, n))
        np.add.at(row, self.idx.ravel(), contrib.reshape(-1, n))
        return row

    def jacobian(self, Y, ref_dX, tangent):
        X, T, p, J, fc, fp = self._terms(Y)
        h = self.mesh.h
        j, c, i, k, ll = self._jj, self._cc, self._ii, self._kk, self._ll
        vals = self.D[c, k] / h[j] * (i == ll) - T * self.A[c, k] * J[j, c, i, ll]
        # T and p columns
        vT = (-fc).ravel()
        vp = (-T * fp).ravel()
        phase_row = self._phase_row(ref_dX).ravel()
        arc_row = self.W * tangent
        perm, indices, indptr = self._pattern()
        data = np.concatenate([vals, vT, vp, phase_row, arc_row])[perm]
        return sp.csc_matrix((data, indices, indptr), shape=(self.size, self.size)), J

    def interval_blocks(self, X, T, J):
        """Each interval's collocation block in its own nodes: (NTST, NCOL n, (NCOL+1) n),
        rows (c, i), columns (k, l)."""
        n, N, C = self.n, self.mesh.ntst, self.mesh.ncol
        eye = np.eye(n)
        B = (self.D[None, :, None, :, None] / self.mesh.h[:, None, None, None, None] * eye[None, None, :, None, :]
             - T * self.A[None, :, None, :, None] * J[:, :, :, None, :])  # (N, C, n, C+1, n)
        return B.reshape(N, C * n, (C + 1) * n)

    def condensed(self, Y, ref_dX, tangent) -> "_Condensed":
        """The Jacobian of :meth:`residual` at Y, factorised by condensation of parameters
        (:class:`_Condensed`; the same matrix as :meth:`jacobian`'s)."""
        X, T, p, J, fc, fp = self._terms(Y)
        n, N, C = self.n, self.mesh.ntst, self.mesh.ncol
        B = self.interval_blocks(X, T, J)
        cols = np.stack([np.transpose(-fc, (1, 2, 0)).reshape(N, C * n),
                         np.transpose(-T * fp, (1, 2, 0)).reshape(N, C * n)], axis=2)  # (N, C n, 2)
        rows = np.stack([np.concatenate([self._phase_row(ref_dX).ravel(), [0.0, 0.0]]), self.W * tangent])
        return _Condensed(B, cols, rows, n, N, C, J)

    def transfer(self, Y, J=None) -> np.ndarray:
        """Each interval's linearised map from its first node to its last (condensation
        of the collocation equations): G (NTST, n, n), monodromy = G[-1] ... G[0]."""
        X, T, p = self.split(Y)
        n, N, C = self.n, self.mesh.ntst, self.mesh.ncol
        if J is None:
            Xc, _ = self.at_gauss(X)
            J = self.F.jac(Xc.reshape(n, -1), p).reshape(N, C, n, n)
        B = self.interval_blocks(X, T, J)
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


@lru_cache(maxsize=16)
def _continuity_index(N: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The reduced system's continuity rows of each interval j (N, n) and the columns of
    the next interval's first node, (j + 1) mod N (N, n)."""
    j = np.arange(N)
    r = j[:, None] * n + np.arange(n)[None, :]
    nxt = ((j[:, None] + 1) % N) * n + np.arange(n)[None, :]
    r.flags.writeable = nxt.flags.writeable = False
    return r, nxt


class _Condensed:
    """The collocation system's Jacobian factorised by condensation of parameters
    (AUTO's method, in the form of :meth:`_System.transfer`): each mesh interval's NCOL n
    equations are solved for its interior and last node values in terms of its first
    node, T and p (one batched LU of the NTST square blocks).  That leaves the continuity
    of the mesh nodes, x_j+1 = Gamma_j x_j + ..., and the phase and arclength rows, whose
    interior entries are eliminated the same way: a dense system of NTST n + 2 unknowns,
    factorised by LU.  The same solution as the sparse LU of :meth:`_System.jacobian`,
    in a fraction of its time, and the interval maps Gamma_j come free (``transfer``).

    Parameters
    ----------
    B : numpy.ndarray, shape (NTST, NCOL n, (NCOL+1) n)
        Each interval's block in its nodes (:meth:`_System.interval_blocks`).
    cols : numpy.ndarray, shape (NTST, NCOL n, 2)
        Each interval's entries in the T and p columns.
    rows : numpy.ndarray, shape (2, NTST NCOL n + 2)
        The phase and arclength rows.
    n, N, C : int
        States, mesh intervals, collocation points per interval.
    J : numpy.ndarray, shape (NTST, NCOL, n, n)
        The vector field's Jacobian at the collocation points.
    """

    def __init__(self, B, cols, rows, n: int, N: int, C: int, J):
        self.n, self.N, self.C, self.J = n, N, C, J
        Cn = C * n
        rhs = np.concatenate([B[:, :, :n], cols, np.broadcast_to(np.eye(Cn), (N, Cn, Cn))], axis=2)
        try:
            sol = np.linalg.solve(B[:, :, n:], rhs)  # (N, C n, n + 2 + C n)
        except np.linalg.LinAlgError as exc:
            raise RuntimeError("singular interval block") from exc
        self.S = sol[:, :, : n + 2]  # [interior; last] = w - S [x_j, T, p]
        self.Binv = sol[:, :, n + 2:]
        size = N * n + 2
        M = np.zeros((size, size))
        r, nxt = _continuity_index(N, n)
        last = self.S[:, Cn - n:, :]  # (N, n, n + 2)
        M[r, nxt] = 1.0
        M[r[:, :, None], r[:, None, :]] += last[:, :, :n]  # each (row, column) once: no np.add.at
        M[r, N * n] = last[:, :, n]
        M[r, N * n + 1] = last[:, :, n + 1]
        # dense rows: their entries on interior nodes eliminated through S
        nodes = rows[:, : N * Cn].reshape(2, N, C, n)
        self.rows_inner = nodes[:, :, 1:, :].reshape(2, N, Cn - n)
        dense = np.zeros((2, size))
        dense[:, : N * n] = nodes[:, :, 0, :].reshape(2, N * n)
        dense[:, N * n:] = rows[:, -2:]
        shift = -np.einsum("rjm,jmb->rjb", self.rows_inner, self.S[:, : Cn - n, :])  # (2, N, n + 2)
        dense[:, : N * n] += shift[:, :, :n].reshape(2, N * n)
        dense[:, N * n:] += shift[:, :, n:].sum(axis=1)
        M[N * n:, :] = dense
        self.lu = sl.lu_factor(M, check_finite=False)
        if not np.all(np.isfinite(self.lu[0])) or np.any(np.diag(self.lu[0]) == 0):
            raise RuntimeError("singular reduced system")

    @property
    def transfer(self) -> np.ndarray:
        """Each interval's map from its first node to its last (NTST, n, n), as
        :meth:`_System.transfer` gives it."""
        return -self.S[:, -self.n:, : self.n]

    def solve(self, rhs) -> np.ndarray:
        """The solution of J x = rhs, in :meth:`_System.pack`'s order."""
        n, N, C = self.n, self.N, self.C
        Cn = C * n
        w = (self.Binv @ np.asarray(rhs[: N * Cn], dtype=float).reshape(N, Cn, 1))[:, :, 0]
        red = np.empty(N * n + 2)
        red[: N * n] = w[:, Cn - n:].ravel()
        red[N * n:] = rhs[-2:] - np.einsum("rjm,jm->r", self.rows_inner, w[:, : Cn - n])
        z = sl.lu_solve(self.lu, red, check_finite=False)
        x = z[: N * n].reshape(N, n)
        b = np.concatenate([x, np.broadcast_to(z[N * n:], (N, 2))], axis=1)
        u = w[:, : Cn - n] - (self.S[:, : Cn - n, :] @ b[:, :, None])[:, :, 0]
        out = np.empty(N * Cn + 2)
        nodes = out[: N * Cn].reshape(N, C, n)
        nodes[:, 0, :] = x
        nodes[:, 1:, :] = u.reshape(N, C - 1, n)
        out[-2:] = z[N * n:]
        return out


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

    The plain product G[-1] ... G[0] loses every multiplier small beside the largest (a
    strongly unstable mode gives 1e15 and more, and then even the trivial one comes out as
    1.7 or -144).  Then the multipliers are the finite eigenvalues of the cyclic pencil
    G_N x_{N-1} = mu x_0,  G_j x_{j-1} = x_j  (Fairgrieve & Jepson 1991), by the QZ
    algorithm, which is backward stable on the well-scaled blocks.  The trivial multiplier
    is the one whose eigenvector is the flow direction f(x(0)).

    Parameters
    ----------
    G : numpy.ndarray, shape (NTST, n, n)
        Each mesh interval's map from its first node to its last.
    f0 : numpy.ndarray, shape (n,)
        The flow direction at x(0).
    scale : numpy.ndarray, shape (n,)
        Typical size of each state.

    Returns
    -------
    numpy.ndarray of complex, shape (n,)
        The multipliers, the trivial one (near 1) first.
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


def __getattr__(name: str):
    """The continuation's names (:mod:`.continuation`), still importable from here."""
    if name in _CONTINUATION:
        from workbench.numerics import continuation

        return getattr(continuation, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


_CONTINUATION = ("ContinuationSettings", "SpecialPoint", "BranchRun", "continue_from_hopf", "orbit_at", "_newton",
                 "_locate_fold", "_crossing_kind", "_lu")
