"""Curves of folds of cycles continued in two parameters (issue 24).

Checked against normal forms whose fold curves are known in closed form (Bautin's,
in a rotated parameter frame so that the curve turns in one parameter; a cusp of
cycles), and against AUTO-07p's folds of the SUBOFF baseline without drag
(``benchmarks/folds_vs_auto.py`` runs AUTO side by side; the digits below are the ones
AUTO printed, 11 significant, NTST 24, NCOL 4 like ours)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from workbench.numerics.continuation import ContinuationSettings, continue_from_hopf
from workbench.numerics.fold_continuation import FoldSettings, continue_fold, fold_at
from workbench.numerics.fold_multipliers import _fold_kind
from workbench.numerics.fold_system import _Slice  # the two-parameter field at a fixed p2


class _Radial:
    """x' = x g(r^2, b) - y, y' = y g + x in Cartesian form, parameters p = (p1, p2)
    mapped to (b1, b2) by a rotation through ``phi``."""

    n = 2

    def __init__(self, phi: float = 0.0):
        self.c, self.s = np.cos(phi), np.sin(phi)

    def b(self, p):
        p1, p2 = p
        return self.c * p1 - self.s * p2, self.s * p1 + self.c * p2

    def f(self, X, p):
        x, y = X
        g = self.g(x * x + y * y, *self.b(p))
        return np.stack([x * g - y, y * g + x])

    def jac(self, X, p):
        x, y = X
        r2 = x * x + y * y
        g, dg = self.g(r2, *self.b(p)), self.dg(r2, *self.b(p))
        J = np.empty((X.shape[1], 2, 2))
        J[:, 0, 0] = g + 2 * x * x * dg
        J[:, 0, 1] = 2 * x * y * dg - 1
        J[:, 1, 0] = 2 * x * y * dg + 1
        J[:, 1, 1] = g + 2 * y * y * dg
        return J

    def dfdp(self, X, p):
        x, y = X
        g1, g2 = self.db(x * x + y * y, *self.b(p))  # dg/db1, dg/db2
        d1, d2 = np.stack([x * g1, y * g1]), np.stack([x * g2, y * g2])
        return np.stack([self.c * d1 + self.s * d2, -self.s * d1 + self.c * d2])


class Bautin(_Radial):
    """g = b1 + b2 r^2 - r^4: folds of cycles on b1 = -b2^2 / 4 (b2 > 0), r^2 = b2 / 2;
    a generalized Hopf point at b = 0."""

    def g(self, r2, b1, b2):
        return b1 + b2 * r2 - r2 * r2

    def dg(self, r2, b1, b2):
        return b2 - 2 * r2

    def db(self, r2, b1, b2):
        return np.ones_like(r2), r2


class CuspOfCycles(_Radial):
    """g = b1 + b2 rho - rho^3 with rho = r^2 - 1: folds where b2 = 3 rho^2, on
    27 b1^2 = 4 b2^3, meeting in a cusp of cycles at b = 0 on the circle r = 1."""

    def g(self, r2, b1, b2):
        rho = r2 - 1.0
        return b1 + b2 * rho - rho**3

    def dg(self, r2, b1, b2):
        return b2 - 3 * (r2 - 1.0) ** 2

    def db(self, r2, b1, b2):
        return np.ones_like(r2), r2 - 1.0


def _first_fold(F, p1_hopf, p2, stop=1.5):
    run = continue_from_hopf(_Slice(F, p2), p1_hopf, 1.0, scale=np.ones(2), p_range=(-5, 5),
                             settings=ContinuationSettings(ntst=16, max_steps=300),
                             stop_amplitude=lambda o: o.half_swing(64)[0] > stop)
    return [s for s in run.special if s.kind == "LPC"][0].orbit


def test_bautin_normal_form_fold_curve_b1_equals_minus_b2_squared_over_4_through_a_turn():
    """Kuznetsov, Elements of Applied Bifurcation Theory (3rd ed.), Sec. 8.3: the fold of
    cycles of the Bautin normal form lies on b1 = -b2^2/4.  In a frame rotated by 60 deg
    the parabola turns back in p1 (at p1 = 1.5); followed by arclength the curve passes that turn
    (a level-by-level trace in p1 cannot), stays on the parabola to 1e-9, and its other
    end reaches the GH point b = 0, where the cycle shrinks to nothing."""
    F = Bautin(np.radians(60))
    p2 = 0.8
    orbit = _first_fold(F, F.s / F.c * p2, p2)  # the Hopf point b1 = 0 at this p2
    runs = [continue_fold(F, orbit, p2, scale=np.ones(2), direction=d, p1_range=(-5, 5), p2_range=(-5, 10),
                          stop_amplitude=lambda o: o.half_swing(64)[0] > 2.5, settings=FoldSettings(max_steps=200))
            for d in (1.0, -1.0)]
    for run in runs:
        P = np.array([(pt.orbit.p, pt.p2) for pt in run.points])
        b1, b2 = F.b(P.T)
        assert np.max(np.abs(b1 + b2**2 / 4)) < 1e-9
        r = np.array([pt.orbit.half_swing(200)[0] for pt in run.points])
        assert np.max(np.abs(r**2 - b2 / 2)) < 1e-6
    up, down = runs
    assert [k for k, *_ in up.special] == ["turn_p1"] and up.end == "window_edge"
    p1 = np.array([pt.orbit.p for pt in up.points])
    # the turn: dp1/db2 = 0 at b2 = 2 tan(60 deg), where p1 = 3 sin(60 deg) tan(60 deg) - 3 cos(60 deg) = 1.5
    assert p1.max() == pytest.approx(1.5, abs=1e-3)
    assert p1[-1] < p1.max() - 0.1  # and came back
    assert down.end.startswith("GH") and F.b((down.points[-1].orbit.p, down.points[-1].p2))[1] < 0.01


def test_cusp_of_cycles_normal_form_meets_at_the_origin_on_27_b1_squared_equals_4_b2_cubed():
    """The two fold curves of g = b1 + b2 rho - rho^3 (rho = r^2 - 1) are the two halves of
    the semicubical parabola 27 b1^2 = 4 b2^3 (b2 > 0), joined at the cusp b = 0 (the
    codimension-2 point CPC).  Continued from one fold, the curve passes the cusp onto the
    other half; the cusp is located at the origin and the points stay on the curve."""
    F = CuspOfCycles(0.0)
    b2 = 0.3
    # on the slice b2 = 0.3 the branch from the Hopf point (g(0) = 0: b1 = 1 + b2 - ... ) has two
    # folds; start from the one at rho = +sqrt(b2/3) and go toward b2 -> 0
    b1_hopf = -(b2 * -1.0 - (-1.0) ** 3)  # g(r2 = 0) = b1 - b2 + 1 = 0
    run = continue_from_hopf(_Slice(F, b2), b1_hopf, 1.0, scale=np.ones(2), p_range=(-5, 5),
                             settings=ContinuationSettings(ntst=16, max_steps=300),
                             stop_amplitude=lambda o: o.half_swing(64)[0] > 1.4)
    folds = [s.orbit for s in run.special if s.kind == "LPC"]
    assert len(folds) == 2
    fr = continue_fold(F, folds[0], b2, scale=np.ones(2), direction=-1.0, p1_range=(-1, 1), p2_range=(-0.2, 0.31),
                       settings=FoldSettings(max_steps=200))
    P = np.array([(pt.orbit.p, pt.p2) for pt in fr.points])
    assert np.max(np.abs(27 * P[:, 0] ** 2 - 4 * P[:, 1] ** 3)) < 1e-9
    cusps = [pt for k, _, pt in fr.special if k == "CPC"]
    assert len(cusps) == 1
    assert abs(cusps[0].orbit.p) < 1e-6 and abs(cusps[0].p2) < 1e-6
    assert cusps[0].orbit.half_swing(200)[0] == pytest.approx(1.0, abs=1e-6)
    # both halves: b1 of each sign
    assert P[:, 0].min() < -1e-3 and P[:, 0].max() > 1e-3 and fr.end == "window_edge"


def test_fold_kind_ignores_the_cluster_of_multipliers_at_one():
    """The slow depth mode puts a multiplier beside the fold's double 1; together they can
    come out as a complex pair 1e-4 rad off the real axis (seen on the baseline's LPC2 at
    T_C' > 13): no torus.  A pair at a real angle crossing the circle is one, and a
    multiplier through -1 is a fold-flip."""
    cluster = np.array([1.0, 1.00003 * np.exp(1e-4j), 1.00003 * np.exp(-1e-4j), 0.3])
    before = np.array([1.0, 0.99999, 0.99998, 0.3])
    assert _fold_kind(before, cluster) is None
    ns_in = np.array([1.0, 1.0, 0.98 * np.exp(0.7j), 0.98 * np.exp(-0.7j)])
    ns_out = np.array([1.0, 1.0, 1.02 * np.exp(0.7j), 1.02 * np.exp(-0.7j)])
    assert _fold_kind(ns_in, ns_out) == "LPNS"
    assert _fold_kind(np.array([1.0, 1.0, -0.97, 0.1]), np.array([1.0, 1.0, -1.03, 0.1])) == "LPPD"


class _BautinTimesOscillator:
    """The Bautin normal form in (x, y) (:class:`Bautin`, p = (b1, b2)) beside a linear
    oscillator (u, v) that leaves it alone: the fold-of-cycles curve stays b1 = -b2^2/4,
    and u = v = 0 on every cycle, whose period is 2 pi.  The oscillator's multipliers
    over one period are known exactly:

    - ``kind="LPNS"``: (u, v) turns at the constant rate beta with growth sigma = b2 - 1,
      multipliers exp((sigma +- i beta) 2 pi): a complex pair on the unit circle at b2 = 1;
    - ``kind="LPPD"``: (u, v) turns at half the cycle's rate, with the growth rates
      sigma1 = b2 - 1 and sigma2 = -1 along axes that turn with the cycle's phase phi
      (w = R(phi/2) w_hat, w_hat' = diag(sigma1, sigma2) w_hat): after one period R(pi)
      = -1, multipliers -exp(2 pi sigma1) and -exp(2 pi sigma2), one through -1 at b2 = 1.

    So the fold curve has a fold-Neimark-Sacker (or a fold-flip) point exactly at
    (b1, b2) = (-1/4, 1)."""

    n = 4

    def __init__(self, kind: str, beta: float = 0.7):
        self.kind, self.beta, self.planar = kind, beta, Bautin()

    def _uv(self, X, p):
        """The (u, v) block's matrix (N, 2, 2) at the states X."""
        x, y = X[0], X[1]
        b2 = p[1]
        N = X.shape[1]
        if self.kind == "LPNS":
            sig = b2 - 1.0
            return np.broadcast_to(np.array([[sig, -self.beta], [self.beta, sig]]), (N, 2, 2)).copy()
        s1, s2 = b2 - 1.0, -1.0
        r = np.hypot(x, y)
        c, s = x / r, y / r  # cos phi, sin phi
        h, d = 0.5 * (s1 + s2), 0.5 * (s1 - s2)
        M = np.empty((N, 2, 2))
        M[:, 0, 0] = h + d * c
        M[:, 0, 1] = d * s - 0.5
        M[:, 1, 0] = d * s + 0.5
        M[:, 1, 1] = h - d * c
        return M

    def f(self, X, p):
        w = np.einsum("nij,jn->in", self._uv(X, p), X[2:])
        return np.concatenate([self.planar.f(X[:2], p), w])

    def jac(self, X, p):
        N = X.shape[1]
        J = np.zeros((N, 4, 4))
        J[:, :2, :2] = self.planar.jac(X[:2], p)
        J[:, 2:, 2:] = self._uv(X, p)
        if self.kind == "LPPD":  # the turning axes depend on the cycle's phase
            x, y = X[0], X[1]
            u, v = X[2], X[3]
            d = 0.5 * (p[1] - 1.0 + 1.0)
            r3 = np.hypot(x, y) ** 3
            dc = np.stack([y * y / r3, -x * y / r3])  # d(cos phi)/d(x, y)
            ds_ = np.stack([-x * y / r3, x * x / r3])  # d(sin phi)/d(x, y)
            for k in range(2):
                J[:, 2, k] = d * (dc[k] * u + ds_[k] * v)
                J[:, 3, k] = d * (ds_[k] * u - dc[k] * v)
        return J

    def dfdp(self, X, p):
        N = X.shape[1]
        out = np.zeros((2, 4, N))
        out[:, :2, :] = self.planar.dfdp(X[:2], p)
        u, v = X[2], X[3]
        if self.kind == "LPNS":  # d sigma / d b2 = 1
            out[1, 2], out[1, 3] = u, v
        else:  # d sigma1 / d b2 = 1: h and d each move by 1/2
            x, y = X[0], X[1]
            r = np.hypot(x, y)
            c, s = x / r, y / r
            out[1, 2] = 0.5 * ((1 + c) * u + s * v)
            out[1, 3] = 0.5 * (s * u + (1 - c) * v)
        return out


@pytest.mark.parametrize("kind", ["LPNS", "LPPD"])
def test_fold_neimark_sacker_and_fold_flip_points_are_located_exactly_on_the_fold_curve(kind):
    """A fold-of-cycles curve crossing a known fold-Neimark-Sacker (or fold-flip) point
    at b2 = 1 (:class:`_BautinTimesOscillator`): the continuation detects it between two
    folds and locates it on the curve by a secant on the step, so the recorded point has
    b2 = 1 to 1e-7 (the steps near it are about 0.05 long) and its multiplier on the
    unit circle to 1e-8; the point is one of the curve's."""
    from workbench.numerics.collocation import Mesh, Orbit

    F = _BautinTimesOscillator(kind)
    b2 = 0.8
    r = np.sqrt(b2 / 2)
    mesh = Mesh.uniform(16, 4)
    t = 2 * np.pi * mesh.node_times()
    X = np.stack([r * np.cos(t), r * np.sin(t), 0 * t, 0 * t])
    start = Orbit(X=X, T=2 * np.pi, p=-b2 * b2 / 4, mesh=mesh)
    run = continue_fold(F, start, b2, scale=np.ones(4), direction=1.0, p1_range=(-5, 5), p2_range=(0.5, 1.6),
                        settings=FoldSettings(max_steps=200, ds_max=0.05))
    P = np.array([(pt.orbit.p, pt.p2) for pt in run.points])
    assert np.max(np.abs(P[:, 0] + P[:, 1] ** 2 / 4)) < 1e-9  # still the Bautin fold curve
    found = [sp for sp in run.special if sp[0] == kind]
    assert len(found) == 1, [sp[0] for sp in run.special]
    _, i, pt = found[0]
    assert pt is run.points[i]
    assert pt.p2 == pytest.approx(1.0, abs=1e-7)
    m = pt.multipliers[np.abs(pt.multipliers - 1) > 0.1]
    assert np.min(np.abs(np.abs(m) - 1)) < 1e-8
    if kind == "LPPD":
        assert np.min(np.abs(m + 1)) < 1e-8
    else:
        assert np.max(np.abs(np.angle(m))) == pytest.approx(abs(0.7 * 2 * np.pi - 2 * np.pi), abs=1e-6)


# AUTO-07p 0.9.2, the baseline without drag, NTST 24, NCOL 4 (benchmarks/folds_vs_auto.py):
# LP of every cycle branch at T_C' = 6 and 10, U/U0 as AUTO prints it.
AUTO_FOLDS = {6.0: (0.57351656437, 0.87365342043), 10.0: (0.51830270271, 0.961028493)}


@pytest.fixture(scope="module")
def baseline_atlas():
    from workbench.bifurcation.atlas import fold_atlas
    from workbench.model.design import load_design

    return fold_atlas(load_design(), scan_levels=(10.0,))


def test_baseline_fold_curves_pass_all_four_folds_auto07p_finds_at_T_C_6_and_10(baseline_atlas):
    """Issue 24's done-when: AUTO-07p finds four folds of cycles at T_C' = 6 and 10 on the
    baseline without drag; the level-by-level trace showed two.  The continued curves pass
    within 2e-3 (U/U0, and T_C'/10) of all four, and the fold of each curve at exactly
    those T_C' equals AUTO's to 1e-7 in U/U0 (AUTO prints 11 digits; the two codes agree
    to about 1e-10 on the same mesh)."""
    atlas = baseline_atlas
    assert len(atlas.curves) == 2
    for T, us in AUTO_FOLDS.items():
        for u in us:
            assert atlas.distance(u, T) < 2e-3, (T, u)
            assert atlas.fold_at_T_C(T, u) == pytest.approx(u, abs=1e-7), (T, u)


def test_baseline_fold_curves_end_at_its_gh_points_and_pass_a_cusp(baseline_atlas):
    """Each of the baseline's two fold curves has one end at one of the map's two GH points
    (where the cycle shrinks onto the equilibrium) and the other at the window's edge
    T_C' = 30; the one through U/U0 0.96 at T_C' 10 turns back at a cusp of cycles near
    (0.8362, 5.344) before it reaches its GH point, which the level-by-level trace could
    not pass (it stopped at T_C' 5.39)."""
    import pickle

    atlas = baseline_atlas
    # report --folds computes the atlas on a worker process: it must come back whole
    back = pickle.loads(pickle.dumps(atlas))
    assert back.curves[0].folds_at_T_C(10.0) == atlas.curves[0].folds_at_T_C(10.0)
    gh = sorted((p.u_ratio, p.T_C) for p in atlas.bmap.codim2 if p.kind == "GH")
    ends = sorted(e for c in atlas.curves for e in c.ends)
    assert sum(e.startswith("GH") for e in ends) == 2 and sum(e == "window_edge" for e in ends) == 2
    for c in atlas.curves:
        (g,) = [e for e in c.ends if e.startswith("GH")]
        i = 0 if c.ends[0] == g else -1
        assert min(np.hypot(u - c.u_ratio[i], (t - c.T_C[i]) / 10) for u, t in gh) < 5e-3
        assert c.T_C.max() > 29.9
    lpc = min(atlas.curves, key=lambda c: abs(c.u_ratio[np.argmin(np.abs(c.T_C - 10))] - 0.961))
    cpc = [s for s in lpc.special if s[0] == "CPC"]
    assert len(cpc) == 1
    assert cpc[0][1] == pytest.approx(0.8362, abs=5e-4) and cpc[0][2] == pytest.approx(5.344, abs=5e-3)
    assert lpc.T_C.min() < 5.35  # through the cusp, below where the level-by-level trace stopped
    # the map's JSON: every curve kind "LPC", strict JSON, codim-2 points of cycles with the map's keys
    js = atlas.to_dict()
    json.dumps(js, allow_nan=False)
    assert all(c["kind"] == "LPC" and len(c["ends"]) == 2 for c in js["curves"])
    assert {"kind", "u_ratio", "T_C", "omega", "boundary", "l2"} <= set(js["codim2"][0])


def test_a_bridge_between_two_close_hopf_points_ends_at_the_second_without_false_folds():
    """At T_C' 15.19 the baseline (no drag) has Hopf points at U/U0 0.99323 and 1.00123,
    0.008 apart, joined by one branch of cycles that folds at U/U0 0.9863 (19.5 deg, on
    the curve LPC1).  Followed from 1.00123 the branch must end where its cycle shrinks
    back onto the equilibrium at 0.99323, with that one fold: before, it passed through
    the second Hopf point and came back along itself, and the turn at 0.3 deg was
    reported as three more folds (each then failed to correct as a fold of cycles, at a
    cost of 0.2 s a start).  Followed from 0.99323 it must not stop at once beside
    1.00123 (the two points are within the 1 % that once counted as 'returning')."""
    from workbench.bifurcation.atlas_scan import _branch_folds, _hopf_points, _theta_deg
    from workbench.model.design import load_design

    d = load_design()
    T = 15.1949
    hopf = _hopf_points(d, T)
    near = sorted(h for h in hopf if 0.98 < h[0] < 1.01)
    assert len(near) == 2 and near[1][0] - near[0][0] < 0.01
    others = [h[0] for h in hopf]
    for start in near:
        folds = _branch_folds(d, T, start, False, 60.0, others=others)
        assert len(folds) == 1, [(o.p, _theta_deg(o)) for o, _ in folds]
        assert folds[0][0].p == pytest.approx(0.9863, abs=5e-4)
        assert _theta_deg(folds[0][0]) == pytest.approx(19.5, abs=0.5)


def test_a_scanned_branch_lost_on_the_coarse_mesh_is_followed_on_a_finer_one_to_its_fold():
    """designs/suboff-slow.toml at T_C' 3.898 (no drag): the branch from the Hopf point
    at U/U0 1.0054 (the slow depth mode, period 274 s) stops at 31 deg on the scan's 16
    intervals (Newton's method fails as the period grows past 2000 s).  Followed again
    on 64 intervals it passes a fold at U/U0 1.125 (46 deg), which the scan never saw,
    and comes back to its own Hopf point.  The fold is real: it corrects on the fold
    system and the curve through it continues; the record says the branch was followed
    again."""
    from workbench.bifurcation.atlas_scan import _hopf_points, _scan_branch, _theta_deg
    from workbench.model.design import load_design
    from workbench.model.vectorfield import two_parameter_field

    d = load_design("designs/suboff-slow.toml")
    T = 3.8981
    hopf = _hopf_points(d, T)
    (start,) = [h for h in hopf if 1.0 < h[0] < 1.01]
    special, scale, record = _scan_branch(d, T, start, False, 60.0, others=[h[0] for h in hopf])
    assert record["tails"] == 1 and record["end"].startswith("hopf")
    (fold,) = [s for s in special if s.kind == "LPC"]
    assert fold.orbit.p == pytest.approx(1.1253, abs=1e-3) and _theta_deg(fold.orbit) == pytest.approx(45.9, abs=1.0)
    run = continue_fold(two_parameter_field(d, drag=False), fold.orbit, T, scale=scale,
                        settings=FoldSettings(max_steps=3), p1_range=d.u_ratio_range, p2_range=d.T_C_range)
    assert len(run.points) >= 3, run.end
    assert run.points[0].orbit.p == pytest.approx(fold.orbit.p, abs=1e-3)


@pytest.mark.parametrize("option", ["--folds", "--atlas"])
def test_map_folds_writes_the_curves_and_their_codim2_points_into_the_maps_json(cli, tmp_path, monkeypatch, option):
    """`workbench map --folds --json` (and `--atlas`, the same): the map's boundaries gain the LPC curves (kind "LPC",
    the keys docs/json.md lists, both ends named) and its codim2 list the GH points and
    any codim-2 point of cycles, strict JSON.  The NPS AUV near its GH point (1.0029,
    12.544) in a small window, scanned at one level, keeps the run short."""
    import workbench.bifurcation.atlas as atlas

    monkeypatch.setattr(atlas, "_default_levels", lambda design: (14.0,))
    src = (tmp_path / "small.toml")
    src.write_text('vehicle = "npsauv"\nU0 = 1.5\nz_GB = 0.061\nalpha = 0.0\nT_C = 4.75\n'
                   "[map]\nu_ratio = [0.9, 1.1]\nT_C = [12.0, 16.0]\n")
    out = tmp_path / "map.json"
    r = cli("map", src, option, "--json", out)
    assert r.code == 0, r.err
    js = json.loads(out.read_text(), parse_constant=lambda c: pytest.fail(f"non-strict JSON: {c}"))
    (lpc,) = [b for b in js["boundaries"] if b["kind"] == "LPC"]
    assert {"label", "kind", "drag", "from", "ends", "special", "points"} <= set(lpc)
    assert {"T_C", "u_ratio", "omega", "l1", "theta_deg", "period"} == set(lpc["points"][0])
    assert lpc["drag"] is False and len(lpc["ends"]) == 2
    assert any(e.startswith("GH") for e in lpc["ends"]) and "window_edge" in lpc["ends"]
    gh = [p for p in js["codim2"] if p["kind"] == "GH"]
    assert len(gh) == 1 and gh[0]["u_ratio"] == pytest.approx(1.0029, abs=1e-3)
    # every point is a fold: U/U0 within the window, and the curve passes T_C' 14 once
    T = np.array([p["T_C"] for p in lpc["points"]])
    assert np.sum(np.diff(T >= 14.0) != 0) == 1  # the scanned fold itself is a point of the curve
    assert "LPC1" in r.out
    # how far the scan saw: one record per branch of each Hopf point of the level
    scan = js["atlas_scan"]
    assert scan["levels"] == [14.0] and len(scan["branches"]) >= 1
    assert {"T_C", "hopf_u_ratio", "end", "tails", "last_u_ratio", "last_period", "last_theta_deg",
            "special", "refused_folds", "unresolved_ns"} == set(scan["branches"][0])
    assert all(b["refused_folds"] == [] for b in scan["branches"])  # its folds hold on twice the mesh
    assert all(b["T_C"] == 14.0 for b in scan["branches"]) and "scan: " in r.out
    assert scan["secondary_cycles"] == []  # the NPS AUV's secondary equilibria have no Hopf point here


@pytest.mark.parametrize("flag", ["--folds", "--atlas"])
def test_map_folds_refuses_a_gain_schedule_in_one_line(cli, flag):
    """A schedule's gains depend on U/U0 within each T_C' row: the two-parameter field is
    written for fixed gains at each T_C', so `map --folds` (or `--atlas`) says so, naming
    the flag given, and exits 2."""
    from pathlib import Path

    r = cli("map", Path(__file__).parents[1] / "designs" / "suboff-scheduled.toml", flag)
    assert r.code == 2 and len(r.err.strip().splitlines()) == 1 and f"{flag}:" in r.err


def test_report_folds_draws_the_curves_and_names_their_ends_on_the_map_page(tmp_path, monkeypatch):
    """`report --folds`: the map page draws each fold curve (one line per curve, its label
    as gid) and its note names the curve's ends.  The long analyses other than the folds
    are not needed by this page: a stand-in executor runs only the folds' task."""
    from concurrent.futures import Future

    import workbench.bifurcation.atlas as atlas
    from workbench.model.design import load_design
    from workbench.presentation.report import analyses, front

    monkeypatch.setattr(atlas, "_default_levels", lambda design: (14.0,))
    src = tmp_path / "small.toml"
    src.write_text('name = "nps-small"\nvehicle = "npsauv"\nU0 = 1.5\nz_GB = 0.061\nalpha = 0.0\nT_C = 4.75\n'
                   "[map]\nu_ratio = [0.9, 1.1]\nT_C = [12.0, 16.0]\n")

    class OnlyFolds:
        def submit(self, fn, *args):
            fut = Future()
            fut.set_result(fn(*args) if fn is analyses._task_folds else None)
            return fut

    data = analyses._start([load_design(src)], True, OnlyFolds(), folds=True)
    fig = front._map_page(data, 3)
    lines = [ln for ax in fig.axes for ln in ax.get_lines() if (ln.get_gid() or "").startswith("LPC")]
    assert [ln.get_gid() for ln in lines] == ["LPC1"]
    text = " ".join(t.get_text() for t in fig.texts)
    assert "LPC1 (fold of cycles, no drag)" in text and "GH point" in text and "window edge" in text


class R1Cycles:
    """x' = (u/r) x - y, y' = (u/r) y + x, u' = b1 + b2 u + rho^2 - rho u with r = |(x, y)|,
    rho = r - 1: a rotation at unit rate about the u axis, whose radius and u obey the
    Bogdanov-Takens normal form (Guckenheimer and Holmes, Sec. 7.3).  Its cycles are
    r = 1 + rho*, u = 0 with b1 + rho*^2 = 0, period 2 pi, and multipliers 1 and exp(2 pi
    lambda) for the eigenvalues lambda of the (rho, u) system's Jacobian.  So the folds of
    cycles lie on b1 = 0, with multipliers 1, 1 and exp(2 pi b2), and at b = 0 the third
    one reaches 1 too: a 1:1 resonance (R1: a triple multiplier 1, Kuznetsov, Elements of
    Applied Bifurcation Theory, 3rd ed., Sec. 9.5), where the torus curve (the Hopf curve
    of the (rho, u) system) ends on the fold curve.  Parameters p = (p1, p2) -> (b2, b1)
    by a rotation through ``phi``."""

    n = 3

    def __init__(self, phi: float = 0.0):
        self.c, self.s = np.cos(phi), np.sin(phi)

    def b(self, p):
        p1, p2 = p
        return self.c * p1 - self.s * p2, self.s * p1 + self.c * p2  # (b2, b1)

    def f(self, X, p):
        b2, b1 = self.b(p)
        x, y, u = X
        r = np.hypot(x, y)
        rho = r - 1
        return np.stack([u * x / r - y, u * y / r + x, b1 + b2 * u + rho * rho - rho * u])

    def jac(self, X, p):
        b2, _ = self.b(p)
        x, y, u = X
        r = np.hypot(x, y)
        rho, r3 = r - 1, r**3
        J = np.zeros((X.shape[1], 3, 3))
        J[:, 0, 0], J[:, 0, 1], J[:, 0, 2] = u * y * y / r3, -u * x * y / r3 - 1, x / r
        J[:, 1, 0], J[:, 1, 1], J[:, 1, 2] = -u * x * y / r3 + 1, u * x * x / r3, y / r
        J[:, 2, 0], J[:, 2, 1], J[:, 2, 2] = (2 * rho - u) * x / r, (2 * rho - u) * y / r, b2 - rho
        return J

    def dfdp(self, X, p):
        zero = np.zeros_like(X[2])
        d_b2, d_b1 = np.stack([zero, zero, X[2]]), np.stack([zero, zero, np.ones_like(zero)])
        return np.stack([self.c * d_b2 + self.s * d_b1, -self.s * d_b2 + self.c * d_b1])


def test_r1_on_a_fold_curve_where_a_third_multiplier_reaches_one():
    """On R1Cycles in a frame rotated by 30 deg: the fold curve followed from b2 = 0.5
    stays on b1 = 0 (to 1e-9), its third multiplier is exp(2 pi b2) (to 1e-6), and the one
    1:1 resonance recorded on it lies at b2 = 0 to 1e-6 (measured 3e-10), a point of the
    curve with three multipliers within 1e-6 of 1.  The other way (b2 growing) has none."""
    from workbench.numerics.collocation import Mesh, Orbit

    F = R1Cycles(np.radians(30))
    mesh = Mesh.uniform(16, 4)
    t = mesh.node_times()
    p1, p2 = F.c * 0.5, -F.s * 0.5  # (b2, b1) = (0.5, 0)
    o = Orbit(X=np.stack([np.cos(2 * np.pi * t), np.sin(2 * np.pi * t), 0 * t]), T=2 * np.pi, p=p1, mesh=mesh)
    down, up = (continue_fold(F, o, p2, scale=np.ones(3), direction=d, p1_range=(-3, 3), p2_range=(-3, 3),
                              settings=FoldSettings(max_steps=60)) for d in (1.0, -1.0))
    b = np.array([F.b((pt.orbit.p, pt.p2)) for pt in down.points])
    assert np.max(np.abs(b[:, 1])) < 1e-9 and b[:, 0].min() < -0.5
    third = np.array([sorted(pt.multipliers, key=lambda m: abs(m - 1))[2].real for pt in down.points])
    np.testing.assert_allclose(third, np.exp(2 * np.pi * b[:, 0]), rtol=1e-6)
    r1 = [pt for k, _, pt in down.special if k == "R1"]
    assert len(r1) == 1 and [k for k, *_ in up.special if k == "R1"] == []
    b2, b1 = F.b((r1[0].orbit.p, r1[0].p2))
    assert abs(b2) < 1e-6 and abs(b1) < 1e-9
    assert np.all(np.abs(r1[0].multipliers - 1) < 1e-6)


def test_r1_cycles_torus_curve_b1_equals_minus_b2_squared_ends_at_the_fold_curves_r1():
    """The torus curve of R1Cycles is the Hopf curve of its (rho, u) system, b1 = -b2^2
    (b2 < 0), the pair at angle 2 pi sqrt(-2 b2).  Continued from b2 = -0.05 toward b = 0
    it stays on the parabola (to 1e-12) and ends where its pair meets the real axis at
    +1: at the fold curve's R1 point b = 0 (its last point within 1e-5 of it, measured
    2.4e-6, since the steps close in on a resonance ahead; 3.5e-4 before).  The other
    way its pair touches -1 at b2 = -1/8 and goes on round the circle (on the pair's
    plane the monodromy is a rotation): a 1:2 resonance on the curve, located where
    cos(theta) turns, to 1e-4 in b1 and b2 (measured 2.2e-5: at the touch the torus
    system is singular); and +1 at b2 = -1/2 likewise (R1, measured 3.9e-5).
    Before each step was limited to a change of 0.1 in cos(theta), a step past the
    first landed on the torus system's neutral saddles and the curve ended there."""
    from workbench.numerics.collocation import Mesh, Orbit

    F = R1Cycles()
    mesh = Mesh.uniform(20, 4)
    t = mesh.node_times()
    o = Orbit(X=np.stack([0.95 * np.cos(2 * np.pi * t), 0.95 * np.sin(2 * np.pi * t), 0 * t]), T=2 * np.pi,
              p=-0.04, mesh=mesh)  # b1 = -0.0025: the NS point at b2 = -0.05, r = 0.95
    to_r1, to_r2 = (continue_fold(F, o, -0.0025, scale=np.ones(3), direction=d, p1_range=(-3, 3),
                                  p2_range=(-3, 0.5), condition="torus",
                                  settings=FoldSettings(max_steps=200, p2_scale=1.0)) for d in (1.0, -1.0))
    for run in (to_r1, to_r2):
        P = np.array([(pt.orbit.p, pt.p2) for pt in run.points])
        assert np.max(np.abs(P[:, 1] + P[:, 0] ** 2)) < 1e-12
    assert to_r1.end.startswith("R1") and [k for k, *_ in to_r1.special][-1] == "R1"
    assert np.hypot(to_r1.points[-1].orbit.p, to_r1.points[-1].p2) < 1e-5
    passed = [(k, pt.orbit.p, pt.p2) for k, _, pt in to_r2.special if k in ("R1", "R2")]
    assert [k for k, *_ in passed] == ["R2", "R1"], passed
    for (_, b2, b1), exact in zip(passed, (-1 / 8, -1 / 2), strict=True):
        assert abs(b1 + exact**2) < 1e-4 and abs(b2 - exact) < 1e-4


def test_r1_test_ignores_the_cluster_at_one_and_complex_pairs():
    """A third multiplier that moves from 1 + 5e-5 to 1 - 5e-5 (within the cluster's
    rounding) is no crossing, nor is a complex pair; a clear crossing is one, and a planar
    system (two multipliers) has none."""
    from workbench.numerics.fold_multipliers import _r1_crossed

    assert not _r1_crossed(np.array([1.0, 1.0, 1 + 5e-5]), np.array([1.0, 1.0, 1 - 5e-5]))
    assert _r1_crossed(np.array([1.0, 1.0, 1.2, 0.1]), np.array([1.0, 1.0, 0.8, 0.1]))
    assert not _r1_crossed(np.array([1.0, 1.0, 1.1 + 0.2j, 1.1 - 0.2j]), np.array([1.0, 1.0, 0.8, 0.7]))
    assert not _r1_crossed(np.array([1.0, 1.0]), np.array([1.0, 1.0]))


class _BTShifted:
    """x' = y, y' = b1 + b2 y + x^2 - x y (the Bogdanov-Takens normal form of Guckenheimer
    and Holmes) in the coordinates xi = x + sqrt(-b1) that keep its focus at the origin;
    parameters p = (b2, b1), b1 < 0."""

    n = 2

    def f(self, X, p):
        b2, b1 = p
        x, y = X[0] - np.sqrt(-b1), X[1]
        return np.stack([y, b1 + b2 * y + x * x - x * y])

    def jac(self, X, p):
        b2, b1 = p
        x, y = X[0] - np.sqrt(-b1), X[1]
        J = np.zeros((X.shape[1], 2, 2))
        J[:, 0, 1] = 1.0
        J[:, 1, 0] = 2 * x - y
        J[:, 1, 1] = b2 - x
        return J

    def dfdp(self, X, p):
        b2, b1 = p
        x, y = X[0] - np.sqrt(-b1), X[1]
        zero = np.zeros_like(y)
        return np.stack([np.stack([zero, y]), np.stack([zero, 1 + (2 * x - y) / (2 * np.sqrt(-b1))])])


def test_bt_normal_form_homoclinic_curve_tends_to_b1_equals_minus_49_25_b2_squared():
    """Guckenheimer & Holmes (1983), Sec. 7.3: the homoclinic curve of the Bogdanov-Takens
    normal form leaves the BT point as b1 = -(49/25) b2^2 + O(|b2|^(5/2)).  A cycle of
    fixed large period (T = 80, from the branch at b1 = -1, whose homoclinic end is at
    b2 = -0.7434) continued in (b2, b1) toward the BT point approximates that curve: the
    ratio b1 / b2^2 tends to -49/25, its error shrinking with |b2| (to 0.3 % at
    |b2| = 0.02)."""
    from test_collocation import BTHomoclinic

    run = continue_from_hopf(BTHomoclinic(), -1.0, np.sqrt(2), scale=np.ones(2), p_range=(-3.0, 3.0),
                             settings=ContinuationSettings(ntst=40, max_steps=600, ds_max=0.2))
    orbit = run.orbits[int(np.argmin(np.abs(np.array([o.T for o in run.orbits]) - 80.0)))]
    assert orbit.p == pytest.approx(-0.7434, abs=2e-4)
    fr = continue_fold(_BTShifted(), orbit, -1.0, scale=np.ones(2), direction=1.0, p1_range=(-3, 3),
                       p2_range=(-1.5, -1e-3), condition="period", settings=FoldSettings(max_steps=400, p2_scale=1.0))
    assert fr.end == "window_edge"
    P = np.array([(pt.orbit.p, pt.p2, pt.orbit.T) for pt in fr.points])
    assert np.ptp(P[:, 2]) < 1e-8 * 80  # the period held
    b2, b1 = P[:, 0], P[:, 1]
    err = np.abs(b1 / b2**2 + 49 / 25) / (49 / 25)
    assert b2[-1] > -0.03 and err[-1] < 3e-3
    assert np.all(np.diff(err) < 1e-9)  # it shrinks all the way toward the BT point
    assert np.all(err < 0.35 * np.abs(b2) + 1e-3)  # at the rate O(|b2|)


def test_folds_drag_goes_with_folds(cli):
    """`--folds-drag` chooses the model of `--folds`' curves: alone it is one line, exit 2."""
    r = cli("map", "--folds-drag")
    assert r.code == 2 and len(r.err.strip().splitlines()) == 1 and "--folds" in r.err


def test_with_drag_a_fold_curve_hugging_the_hopf_curve_is_not_said_to_end_at_a_gh_point():
    """With drag, the amplitude equation R' = mu R + d2 R^2 + omega0 l1 R^3 keeps a fold of
    small cycles wherever d2 l1 < 0, at R = -d2 / (2 omega0 l1).  On the bow-plane design
    (drag, one scan level) the fold curve runs beside the Hopf curve at 0.3-0.4 deg until
    it is followed no further; both its ends used to say "GH: ... (a generalized Hopf
    point)".  Now they say small_amplitude, and the fold's amplitude at each end is the
    normal form's prediction to 5 % (measured 0.5-2 %)."""
    import re

    from workbench.bifurcation.atlas import fold_atlas
    from workbench.model.design import load_design

    atlas = fold_atlas(load_design("designs/suboff-bowplanes.toml"), drag=True, scan_levels=(7.6961,))
    assert atlas.curves
    for c in atlas.curves:
        for end in c.ends:
            assert end.startswith("small_amplitude:") and "no generalized Hopf point" in end
            got, predicted = map(float, re.search(r", ([\d.]+) deg of pitch.*: ([\d.]+) deg predicted", end).groups())
            assert got == pytest.approx(predicted, rel=0.05)


def test_an_end_that_reaches_no_codim2_point_of_the_map_says_so():
    """A fold curve whose cycle shrinks where the map (level flight's equilibrium) has no
    GH point within 0.01 keeps the continuation's guess but says the map has none there,
    with the end's place; one within 0.01 is named."""
    from types import SimpleNamespace

    from workbench.bifurcation.atlas_ends import _name_gh_end

    pt = SimpleNamespace(orbit=SimpleNamespace(p=0.638456), p2=3.617751)
    zh = SimpleNamespace(kind="ZH", u_ratio=0.63852, T_C=3.53589)  # 0.008 away, but no GH
    run = SimpleNamespace(points=[pt], end="GH: the cycle shrinks to the equilibrium (a generalized Hopf point)")
    _name_gh_end(run, [zh])
    assert "has no GH point within 0.01" in run.end and "U/U0 0.638456, T_C' 3.617751" in run.end
    gh = SimpleNamespace(kind="GH", u_ratio=0.6385, T_C=3.62)
    run.end = "GH: the cycle shrinks to the equilibrium (a generalized Hopf point)"
    _name_gh_end(run, [zh, gh])
    assert run.end == ("GH: the cycle shrinks to the equilibrium at the generalized Hopf point "
                       "U/U0 0.638500, T_C' 3.620000")


def test_a_scanned_fold_that_is_no_fold_on_twice_the_mesh_starts_no_curve():
    """suboff-slow at T_C' 4.75: the branch from the Hopf point at U/U0 1.0027 (the slow
    depth mode's cycles, periods near 2600 s) has two folds on the scan's 16 intervals,
    at U/U0 1.0481 and 1.0489.  Followed from its Hopf point on 32 intervals the same
    branch has none: they are the coarse mesh's.  The scan now refuses both (listed in its
    record), while the branch of the Hopf point at 0.982 keeps its fold at 0.6377, which
    holds on twice the mesh to 1e-6 (once: that branch now ends where its cycle shrinks
    onto a secondary equilibrium, where it used to come back along itself and give the
    fold twice)."""
    from workbench.bifurcation.atlas_scan import _hopf_points, _scan_task
    from workbench.bifurcation.cycles import _state_scale
    from workbench.model.design import load_design
    from workbench.model.vectorfield import dive_plane_field

    d, T = load_design("designs/suboff-slow.toml"), 4.75
    hopf = _hopf_points(d, T)
    others = tuple(h[0] for h in hopf)
    slow = min(hopf, key=lambda h: abs(h[0] - 1.00274))
    starts, (record,) = _scan_task(("scan", d, (T, slow, others), False, 60.0, None))
    assert starts == [] and len(record["refused_folds"]) == 2
    assert sorted(round(f["u_ratio"], 4) for f in record["refused_folds"]) == [1.0481, 1.0489]
    assert all(f["mesh_ntst"] == 16 and 2500 < f["period"] < 2700 for f in record["refused_folds"])
    # the direct test: the same branch on 32 intervals has no fold at all
    F = dive_plane_field(d, T_C=T, drag=False)
    fine = continue_from_hopf(F, slow[0], slow[1], scale=_state_scale(d, slow[1], F.n), p_range=d.u_ratio_range,
                              settings=ContinuationSettings(max_steps=400, ntst=32, ds_max=0.3),
                              stop_amplitude=lambda o: o.half_swing(200)[0] > np.radians(60),
                              other_hopf=tuple(h for h in others if h != slow[0]))
    assert len(fine.orbits) > 100 and not [s for s in fine.special if s.kind == "LPC"]
    kept, (rec2,) = _scan_task(("scan", d, (T, min(hopf, key=lambda h: abs(h[0] - 0.98204)), others), False, 60.0,
                                None))
    assert rec2["refused_folds"] == [] and [round(st[1].p, 4) for st in kept] == [0.6377]


def test_the_report_does_not_call_an_unnamed_shrinking_end_a_gh_point():
    """The report's map page gives each curve's ends in a few words: a GH end that names
    the map's point is a "GH point"; one where the map has none (suboff-slow's LPC1) is
    not, and drag's small-amplitude end is "small cycles"."""
    from workbench.presentation.report.front import _end_word

    assert _end_word("GH: the cycle shrinks to the equilibrium at the generalized Hopf point U/U0 0.860991, "
                     "T_C' 5.656687") == "GH point"
    assert _end_word("GH: the cycle shrinks to the equilibrium (a generalized Hopf point); the map, whose points "
                     "are those of level flight's equilibrium, has no GH point within 0.01 of the end (U/U0 "
                     "0.638456, T_C' 3.617751)") == "cycle shrinks, no point of the map"
    assert _end_word("small_amplitude: followed no further") == "small cycles"
    assert _end_word("window_edge") == "window edge"


def test_a_rate_limited_servo_is_scanned_on_its_cycles_mesh_and_its_fold_starts_resolved():
    """suboff-servo (1 deg/s rate limit) at T_C' 15.1949, the branch from the Hopf point at
    U/U0 1.4644: the scan of a rate-limited design runs on the cycles' own mesh
    (RATE_LIMIT_NTST, 80 intervals, adapted), where it finds the fold at U/U0 1.6219 and
    24 deg (on 16 intervals its tail on 64 found it more than 1e-4 from the fold on twice
    that mesh, so that whether it started a curve depended on rounding).  Its start lies
    on a mesh whose fold agrees with the fold on twice that mesh to 1e-4."""
    from workbench.bifurcation.atlas_scan import _fold_start_mesh, _hopf_points, _scan_branch, _split
    from workbench.bifurcation.cycles import RATE_LIMIT_NTST
    from workbench.model.design import load_design
    from workbench.model.vectorfield import two_parameter_field

    d, T = load_design("designs/suboff-servo.toml"), 15.1949
    hopf = _hopf_points(d, T)
    h = min(hopf, key=lambda c: abs(c[0] - 1.46438))
    special, sc, _ = _scan_branch(d, T, h, False, 60.0, others=[c[0] for c in hopf])
    folds = [s for s in special if s.kind == "LPC"]
    assert folds and all(s.orbit.mesh.ntst >= RATE_LIMIT_NTST for s in folds)
    near = [s for s in folds if abs(s.orbit.p - 1.6219) < 2e-4]
    assert near
    field2 = two_parameter_field(d, drag=False)
    for s in near:
        start, why = _fold_start_mesh(d, T, s.orbit, sc, False)
        assert why is None
        assert abs(fold_at(field2, _split(start, 2), T, T, scale=sc).orbit.p - start.p) < 1e-4


class _MeshFolds:
    """A stand-in for fold_at whose fold lies at U/U0 1 + err (16 / NTST)^2 on a mesh of
    NTST intervals (None on the meshes in ``none``; from a cut mesh only with ``split``)."""

    def __init__(self, err, none=(), split=True):
        self.err, self.none, self.split, self.calls = err, set(none), split, []

    def __call__(self, field2, orbit, p2, target, *, scale):
        from types import SimpleNamespace

        n = orbit.mesh.ntst
        cut = not np.allclose(np.diff(orbit.mesh.t), 1.0 / n)  # the start's mesh is not uniform
        self.calls.append((n, cut))
        if n in self.none or (cut and not self.split):
            return None
        return SimpleNamespace(orbit=SimpleNamespace(p=1.0 + self.err * (16 / n) ** 2, mesh=orbit.mesh))


def test_a_scanned_fold_starts_on_the_first_mesh_whose_fold_agrees_with_twice_its_mesh(monkeypatch):
    """The rule of atlas_scan._fold_start_mesh, on folds that converge as NTST^-2: the start
    moves from the scan's 16 intervals to the first mesh whose fold lies within 1e-4 of the
    fold on twice it; none below FOLD_MESH_MAX that does is "not resolved"; no fold on a
    finer mesh is refused; and where Newton's method fails from the cut mesh, the uniform
    mesh of as many intervals is tried."""
    import workbench.numerics.fold_continuation as fc
    from workbench.bifurcation import atlas_scan
    from workbench.model.design import load_design
    from workbench.numerics.collocation import Mesh, Orbit

    t = np.concatenate([np.linspace(0.0, 0.5, 13)[:-1], np.linspace(0.5, 1.0, 5)])  # 16 adapted intervals
    mesh = Mesh(t=t, ncol=4)
    d, sc = load_design(), np.ones(4)

    def start(fake):  # the scan's fold on its 16 intervals is the stand-in's too
        monkeypatch.setattr(fc, "fold_at", fake)
        orbit = Orbit(X=np.zeros((4, mesh.ntst * mesh.ncol)), T=10.0, p=1.0 + fake.err, mesh=mesh)
        o, why = atlas_scan._fold_start_mesh(d, 5.0, orbit, sc, False)
        return (None if o is None else o.mesh.ntst), why

    # 16 -> 32 differ by 2.3e-3, 32 -> 64 by 5.6e-4, 64 -> 128 by 1.4e-4, 128 -> 256 by 3.5e-5
    assert start(_MeshFolds(3e-3)) == (128, None)
    assert start(_MeshFolds(3e-5)) == (16, None)  # the smooth designs' case: the scan's own mesh
    n, why = start(_MeshFolds(3e-2))
    assert n is None and why.startswith("not resolved") and "256 intervals" in why
    assert start(_MeshFolds(3e-3, none={64})) == (None, "no fold on 64 intervals")
    fake = _MeshFolds(3e-3, split=False)
    assert start(fake) == (128, None) and (32, True) in fake.calls and (32, False) in fake.calls


def test_a_fold_curve_that_fails_on_its_mesh_is_followed_on_twice_the_mesh(monkeypatch):
    """suboff-servo's fold curve from its fold at T_C' 15.1949 (U/U0 1.6219, 24 deg),
    forward: on the scan's 80 intervals Newton's method fails at the smallest step; the
    atlas follows it on from four points before the failure on 160 intervals, to the
    window's edge, keeping the points before those four."""
    from workbench.bifurcation import atlas
    from workbench.bifurcation.atlas_scan import _hopf_points, _scan_branch
    from workbench.model.design import load_design

    d, T = load_design("designs/suboff-servo.toml"), 15.1949
    hopf = _hopf_points(d, T)
    h = min(hopf, key=lambda c: abs(c[0] - 1.46438))
    special, sc, _ = _scan_branch(d, T, h, False, 60.0, others=[c[0] for c in hopf])
    (fold,) = [s for s in special if s.kind == "LPC"]
    item = (d, False, fold.orbit, T, sc, 1.0, (d.u_ratio_range, (0.5, 30.0)), 60.0, "fold")
    monkeypatch.setattr(atlas, "CURVE_TAILS", 0)
    plain = atlas._continue_task(item)
    assert plain.end == atlas.SMALLEST_STEP_FAILED and plain.tails == 0
    monkeypatch.setattr(atlas, "CURVE_TAILS", 2)
    run = atlas._continue_task(item)
    assert run.end == "window_edge" and run.tails >= 1 and run.points[-1].p2 >= 30.0
    meshes = [p.orbit.mesh.ntst for p in run.points]
    assert meshes[0] == 80 and meshes[-1] == 160 and len(run.points) > len(plain.points)
    kept = len(plain.points) - atlas.TAIL_BACK
    assert [p.orbit.p for p in run.points[:kept]] == [p.orbit.p for p in plain.points[:kept]]
