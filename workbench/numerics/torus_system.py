"""The minimally augmented Neimark-Sacker (torus) system on one mesh (issue 24).

At a Neimark-Sacker point of a cycle (NS) a pair of Floquet multipliers is exp(+-i theta):
with kappa = cos(theta), M^2 - 2 kappa M + I is singular on a two-dimensional subspace
(M the monodromy matrix).  On the collocation equations that reads (Govaerts, Kuznetsov
and Dhooge 2005, SIAM J. Sci. Comput. 27, Sec. 3.3, as in MatCont): the variational
equation v' = T f_x(x(t)) v solved over two periods, t in [0, 2], with the boundary
condition

    v(0) - 2 kappa v(1) + v(2) = 0,

has a two-dimensional space of solutions.  Its matrix L (the collocation equations of the
doubled mesh, its last node distinct from the first, and the n boundary rows) is bordered
by two columns B and two rows C,

    [ L    B ] [ V ]   [ 0 ]
    [ C^T  0 ] [ G ] = [ I ],      G (2, 2),

and two entries of G vanish on the NS curve.  The unknowns are Y = (X, T, kappa, p1, p2):
one more than the fold system, and two conditions instead of one, so the solution set is
again a curve.  The gradient of each chosen g_ij is -w_i^T L_Y v_j, taken at the
collocation points as for the flip system (:meth:`~.fold_system._FoldSystem._flip_gradient`):
the two periods' contributions fall on the same node of the orbit.

The same bordered matrix vanishes on neutral saddles (real multipliers mu and 1/mu,
kappa = (mu + 1/mu)/2 with |kappa| > 1): ``kappa`` tells them apart.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from workbench.numerics.collocation import Mesh, Orbit
from workbench.numerics.fold_multipliers import MIN_NS_ANGLE
from workbench.numerics.fold_system import _csc_pattern, _FoldSystem, _jac_parameter_differences

__all__: list[str] = []


class _TorusSystem(_FoldSystem):
    """The NS system: unknowns Y = (X, T, kappa, p1, p2); equations (collocation, phase,
    g_a, g_b, arclength)."""

    def __init__(self, field2, mesh: Mesh, scale, T_scale: float, p2: float, p2_scale: float, kappa: float = 0.0):
        self.kappa0 = float(kappa)
        self.pair = ((0, 0), (1, 1))  # the two entries of G held at zero
        super().__init__(field2, mesh, scale, T_scale, p2, p2_scale, condition="torus")

    # -- layout --------------------------------------------------------------------
    def _patterns(self):
        b = self.base
        n, N, C = b.n, b.mesh.ntst, b.mesh.ncol
        nX = n * b.nn
        self.nX = nX
        # the doubled mesh: 2N intervals, nodes 0 .. 2 nn, the last one distinct
        idx2 = np.arange(2 * N)[:, None] * C + np.arange(C + 1)[None, :]  # (2N, C+1), no wrap
        self._idx2 = idx2
        jj, cc, ii, kk, ll = np.meshgrid(np.arange(2 * N), np.arange(C), np.arange(n), np.arange(C + 1),
                                         np.arange(n), indexing="ij")
        self._d = tuple(a.ravel() for a in (jj, cc, ii, kk, ll))
        rows = ((jj * C + cc) * n + ii).ravel()
        cols = (idx2[jj, kk] * n + ll).ravel()
        nc = 2 * N * C * n  # collocation rows of the doubled mesh
        self.m = nc + n  # = (2 nn + 1) n: plus the boundary rows
        ar = np.arange
        bc_r = np.tile(nc + ar(n), 3)
        bc_c = np.concatenate([ar(n), N * C * n + ar(n), 2 * N * C * n + ar(n)])  # v(0), v(1), v(2)
        m = self.m
        r = np.concatenate([rows, bc_r, np.repeat(ar(m), 2), m + np.tile([0, 1], m)])
        c = np.concatenate([cols, bc_c, m + np.tile([0, 1], m), np.repeat(ar(m), 2)])
        self._bpat = _csc_pattern(r, c, m + 2)
        self._coll = (rows, cols)
        # full Jacobian: rows (collocation, phase, g_a, g_b, arclength), columns (X, T, kappa, p1, p2)
        size = nX + 4
        cr, cc_ = b._rows, b._cols
        r = np.concatenate([cr, np.tile(ar(nX), 3), np.full(nX, nX), np.full(size, nX + 1),
                            np.full(size, nX + 2), np.full(size, nX + 3)])
        c = np.concatenate([cc_, nX + np.repeat([0, 2, 3], nX), ar(nX), ar(size), ar(size), ar(size)])
        self._fpat = _csc_pattern(r, c, size)

    @property
    def size(self) -> int:
        return self.nX + 4

    @property
    def W(self) -> np.ndarray:
        bw = self.base.W  # (X, T, p1)
        return np.concatenate([bw[:-1], [1.0], bw[-1:], [1.0 / self.p2_scale**2]])

    def split(self, Y):
        X = Y[: self.nX].reshape(self.base.nn, self.base.n).T
        return X, Y[self.nX], Y[self.nX + 2], Y[self.nX + 3]

    def kappa(self, Y) -> float:
        return float(Y[self.nX + 1])

    def pack(self, X, T, p1, p2, kappa=None):
        k = self.kappa0 if kappa is None else kappa
        return np.concatenate([X.T.ravel(), [T, k, p1, p2]])

    def orbit(self, Y) -> Orbit:
        X, T, p1, _ = self.split(Y)
        return Orbit(X=X, T=float(T), p=float(p1), mesh=self.base.mesh)

    def _base_Y(self, Y):
        return np.concatenate([Y[: self.nX + 1], Y[self.nX + 2: self.nX + 3]])  # (X, T, p1)

    def multipliers(self, Y) -> np.ndarray:
        from workbench.numerics.collocation import floquet

        X, T, p1, p2 = self.split(Y)
        self.slice.p2 = float(p2)
        return floquet(self.base.transfer(self._base_Y(Y)), self.slice.f(X[:, :1], p1)[:, 0], self.base.scale)

    def remesh(self, Y, tangent, new: Mesh):
        Yb, tb = self.base.remesh(self._base_Y(Y), self._base_Y(tangent), new)
        self._patterns()
        nX = self.nX

        def put(b, full):
            return np.concatenate([b[: nX + 1], [full[-3]], b[nX + 1:], [full[-1]]])
        return put(Yb, Y), put(tb, tangent)

    # -- the bordered matrix ------------------------------------------------------------
    def _L_values(self, J, T, kappa):
        """Values of L: the doubled collocation block, then the boundary rows."""
        b = self.base
        n = b.n
        jj, cc, ii, kk, ll = self._d
        h2 = np.concatenate([b.mesh.h, b.mesh.h]) / 2.0
        J2 = np.concatenate([J, J], axis=0)  # (2N, C, n, n): the orbit over both periods
        blk = b.D[cc, kk] / h2[jj] * (ii == ll) - 2.0 * T * b.A[cc, kk] * J2[jj, cc, ii, ll]
        bc = np.concatenate([np.ones(n), np.full(n, -2.0 * kappa), np.ones(n)])
        return np.concatenate([blk, bc])

    def _bordered(self, Y):
        X, T, p1, p2 = self.split(Y)
        b = self.base
        n, N, C = b.n, b.mesh.ntst, b.mesh.ncol
        Xc, _ = b.at_gauss(X)
        J = self.F2.jac(Xc.reshape(n, -1), (p1, p2)).reshape(N, C, n, n)
        perm, ind, ptr = self._bpat
        data = np.concatenate([self._L_values(J, T, self.kappa(Y)), self.b.ravel(), self.c.ravel()])[perm]
        M = sp.csc_matrix((data, ind, ptr), shape=(self.m + 2, self.m + 2))
        lu = spla.splu(M, permc_spec="MMD_AT_PLUS_A")
        E = np.zeros((self.m + 2, 2))
        E[-2:, :] = np.eye(2)
        VG = lu.solve(E)
        WG = lu.solve(E, trans="T")
        return VG[-2:, :], VG[:-2, :], WG[:-2, :]  # G (2, 2), V (m, 2), W (m, 2)

    def refresh_borders(self, Y, ref_dX, c=None):
        rng = np.random.default_rng(12345)
        self.c = np.linalg.qr(rng.standard_normal((self.m, 2)))[0]
        self.b = np.linalg.qr(rng.standard_normal((self.m, 2)))[0]
        for _ in range(2):
            self.update_borders(Y, ref_dX)
        self._choose_pair(Y)

    def update_borders(self, Y, ref_dX):
        _, V, W = self._bordered(Y)
        self.c, self.b = np.linalg.qr(V)[0], np.linalg.qr(W)[0]

    def _choose_pair(self, Y):
        """The two entries of G whose gradients in (kappa, p1, p2) are furthest from
        parallel (MatCont's choice of a regular pair)."""
        _, V, W = self._bordered(Y)
        grads = {(i, j): self._g_gradient(Y, V[:, j], W[:, i]) for i in range(2) for j in range(2)}
        pairs = [((0, 0), (1, 1)), ((0, 1), (1, 0)), ((0, 0), (0, 1)), ((1, 0), (1, 1)), ((0, 0), (1, 0)),
                 ((0, 1), (1, 1))]
        nX = self.nX

        def quality(pr):
            A = np.array([grads[pr[0]][nX + 1:], grads[pr[1]][nX + 1:]])  # (kappa, p1, p2)
            return np.linalg.svd(A, compute_uv=False)[-1]
        self.pair = max(pairs, key=quality)

    # -- the gradient ---------------------------------------------------------------------
    def _g_gradient(self, Y, v, w) -> np.ndarray:
        """-w^T L_Y v over Y = (X, T, kappa, p1, p2)."""
        b = self.base
        X, T, p1, p2 = self.split(Y)
        n, N, C = b.n, b.mesh.ntst, b.mesh.ncol
        Xc, _ = b.at_gauss(X)
        flat = Xc.reshape(n, -1)  # (n, N*C): the first period; the second is the same
        V = v.reshape(2 * b.nn + 1, n).T[:, self._idx2]  # (n, 2N, C+1)
        Vg = np.einsum("ck,njk->njc", b.A, V).reshape(n, 2, N * C)  # (n, period, N*C)
        Wg = w[: 2 * N * C * n].reshape(2, N * C, n)  # rows (period, j, c, i)
        p = (p1, p2)
        J = self.F2.jac(flat, p)  # (N*C, n, n)
        q = np.zeros((N * C, n))
        gT = 0.0
        for k in range(2):  # each period: f_xx[v_g, .] contracted with w_g, onto the same orbit point
            vk = Vg[:, k, :]
            sv = np.sqrt(np.mean(np.sum((vk / b.scale[:, None]) ** 2, axis=0))) + 1e-300
            eps = 1e-7 / sv
            dJ = (self.F2.jac(flat + eps * vk, p) - J) / eps
            q += np.einsum("gi,giq->gq", Wg[k], dJ)
            gT += float(np.sum(Wg[k] * np.einsum("gil,lg->gi", J, vk)))
        gX = np.zeros((b.nn, n))
        contrib = 2.0 * T * b.A[None, :, :, None] * q.reshape(N, C, 1, n)
        np.add.at(gX, b.idx.ravel(), contrib.sum(axis=1).reshape(-1, n))
        gp = [float(2.0 * T * sum(np.sum(Wg[m] * np.einsum("gil,lg->gi", dJp, Vg[:, m, :])) for m in range(2)))
              for dJp in _jac_parameter_differences(self.F2, flat, p, J)]
        mid = v[N * C * n: N * C * n + n]  # v(1)
        g_kappa = 2.0 * float(w[2 * N * C * n:] @ mid)
        return np.concatenate([gX.ravel(), [2.0 * gT, g_kappa], gp])

    def linearize(self, Y, ref_dX, Y0, tangent, ds, jacobian: bool = True):
        R, blk, vT, v1, v2 = self._values_base(Y)
        phase, row = self._phase(Y, ref_dX)
        G, V, W = self._bordered(Y)
        (a1, a2), (b1, b2) = self.pair
        res = np.concatenate([R, [phase, G[a1, a2], G[b1, b2], self.dot(Y - Y0, tangent) - ds]])
        if not jacobian:
            return res, None
        self.last_null = (V, W)
        ga = self._g_gradient(Y, V[:, a2], W[:, a1])
        gb = self._g_gradient(Y, V[:, b2], W[:, b1])
        perm, ind, ptr = self._fpat
        data = np.concatenate([blk, vT, v1, v2, row, ga, gb, self.W * tangent])[perm]
        return res, sp.csc_matrix((data, ind, ptr), shape=(self.size, self.size))

    def _values_base(self, Y):
        """The collocation residual and Jacobian values in (X, T, p1, p2) (kappa absent)."""
        return self._values_at(*self.split(Y))

    def adopt_null(self):
        """Borders from the corrector's last null vectors (orthonormal bases)."""
        V, W = self.last_null
        self.c, self.b = np.linalg.qr(V)[0], np.linalg.qr(W)[0]


#: A Neimark-Sacker point is confirmed by its multipliers: a complex pair within this of
#: the unit circle whose cos(theta) is within this of the system's kappa.  (Where the
#: monodromy matrix is far from normal, norm 1e6 with every multiplier inside the circle,
#: the bordered matrix can come out singular to rounding with no pair on the circle.)
NS_CHECK = 1e-4


def _not_ns(fs, Y, mu) -> str | None:
    """Why a converged point of the torus system is no Neimark-Sacker point, or None."""
    kappa = fs.kappa(Y)
    if abs(kappa) >= 1.0:
        return f"neutral_saddle: kappa = {kappa:.6g}, real multipliers mu and 1/mu (no torus)"
    mu = np.asarray(mu)[1:]
    pair = mu[np.abs(mu.imag) > 1e-9 * np.maximum(np.abs(mu), 1.0)]
    ok = (np.abs(np.abs(pair) - 1.0) < NS_CHECK) & (np.abs(pair.real / np.maximum(np.abs(pair), 1e-300) - kappa)
                                                      < NS_CHECK)
    if not np.any(ok):
        return (f"not_ns: no pair of multipliers on the unit circle at cos(theta) = {kappa:.6g} "
                "(the monodromy matrix is too far from normal for the test)")
    return None


def _torus_end(fs, run, Yn, mu) -> str | None:
    """Where the newest point of a torus curve is no NS point (:func:`_not_ns`): it is
    dropped, and the end says why; where the pair met the real axis since the point
    before, that point is a strong resonance, R1 (kappa -> 1) or R2 (kappa -> -1)."""
    end = _not_ns(fs, Yn, mu)
    if end is None:
        return None
    run.points.pop()
    if end.startswith("neutral"):  # the pair met the real axis between the two
        kind = "R1" if fs.kappa(Yn) > 0 else "R2"
        run.special.append((kind, len(run.points) - 1, run.points[-1]))
        end = (f"{kind}: the pair of multipliers meets the real axis at "
               f"{'+1 (a 1:1' if kind == 'R1' else '-1 (a 1:2'} resonance)")
    return end


def _ns_pair(mu, min_angle: float = 1e-6):
    """The multiplier of a complex pair nearest the unit circle, the trivial one (first)
    left out and a pair at least ``min_angle`` (rad, about) off the real axis; None if
    there is none."""
    mu = np.asarray(mu)[1:]
    pair = mu[np.abs(mu.imag) > min_angle * np.abs(mu)]
    return None if len(pair) == 0 else pair[np.argmin(np.abs(np.abs(pair) - 1.0))]


def _ns_kappa(mu) -> float | None:
    """cos(theta) of the complex pair of multipliers nearest the unit circle (None if
    there is no pair MIN_NS_ANGLE off the real axis)."""
    m = _ns_pair(mu, MIN_NS_ANGLE)
    return None if m is None else float(m.real / abs(m))
