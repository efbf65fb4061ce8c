"""Cycles about an equilibrium off the origin, and the fold curves of the secondary
equilibria's cycles (issue 24, item 1).

On a textbook system whose answer is known in closed form: the Bautin normal form
carried along by an equilibrium that moves with both parameters, x -> x - e(p), so that
its cycles circle e(p) and its folds still lie on b1 = -b2^2 / 4 (Kuznetsov, Elements of
Applied Bifurcation Theory, 3rd ed., Sec. 8.3)."""

from __future__ import annotations

import numpy as np
import pytest
from test_fold_continuation import Bautin

import workbench.numerics.fold_continuation as fc
from workbench.numerics.continuation import ContinuationSettings, continue_from_hopf
from workbench.numerics.fold_continuation import FoldSettings, continue_fold
from workbench.numerics.fold_system import _Slice


class Carried:
    """A two-parameter field carried along by the equilibrium e(p) = E1 p1 + E2 p2:
    g(x, p) = f(x - e(p), p)."""

    n = 2

    def __init__(self, F, E1, E2):
        self.F, self.E1, self.E2 = F, np.asarray(E1, dtype=float), np.asarray(E2, dtype=float)

    def e(self, p):
        return self.E1 * p[0] + self.E2 * p[1]

    def f(self, X, p):
        return self.F.f(X - self.e(p)[:, None], p)

    def jac(self, X, p):
        return self.F.jac(X - self.e(p)[:, None], p)

    def dfdp(self, X, p):
        Xs = X - self.e(p)[:, None]
        d = np.array(self.F.dfdp(Xs, p), dtype=float)
        J = self.F.jac(Xs, p)
        d[0] -= (J @ self.E1).T
        d[1] -= (J @ self.E2).T
        return d


def _fold(G, p2, ntst=16):
    run = continue_from_hopf(_Slice(G, p2), 0.0, 1.0, scale=np.ones(2), p_range=(-5, 5),
                             settings=ContinuationSettings(ntst=ntst, max_steps=300),
                             stop_amplitude=lambda o: o.half_swing(64)[0] > 1.5, equilibrium=G.e((0.0, p2)))
    return [s.orbit for s in run.special if s.kind == "LPC"]


@pytest.mark.parametrize("E1", [(0.0, 0.0), (0.0, 0.3), (0.0, 3.0), (3.0, 0.0), (0.0, 30.0)])
def test_a_branch_from_a_hopf_point_off_the_origin_folds_where_the_bautin_form_does(E1):
    """The branch from the Hopf point of the equilibrium e(p) (``equilibrium=``) has its
    one fold at b1 = -b2^2/4 to 1e-10, its cycle of radius sqrt(b2/2) about e there.  With
    E1 = 3 the fold used to be placed at the last point before it, 1.2e-5 off: the
    tangent that said a fold was crossed came from a stale Jacobian, and the fold lay
    behind the point, not within the step searched."""
    G, p2 = Carried(Bautin(0.0), E1, (0.0, 0.0)), 0.8
    (lpc,) = _fold(G, p2)
    assert lpc.p == pytest.approx(-p2 ** 2 / 4, abs=1e-10)
    assert lpc.half_swing(400)[0] == pytest.approx(np.sqrt(p2 / 2), rel=1e-6)
    assert lpc.X.mean(axis=1) == pytest.approx(G.e((lpc.p, p2)), abs=1e-9)


def test_a_fold_curve_whose_cycles_move_bodily_stays_on_the_parabola_in_fewer_steps():
    """Carried 40 states per unit p2 (as the secondary equilibria's cycles move kilometres
    in depth along their fold curves), the fold curve still lies on b1 = -b2^2/4 to 1e-12
    to the window's edge.  Steps are held to half the cycle's swing only as far as a step
    changes the swing: limiting the whole step so took 200 steps to that edge, against 81
    without the carrying and 112 now."""
    p2 = 0.8
    lengths = {}
    for E2 in (0.0, 40.0):
        G = Carried(Bautin(0.0), (0.0, 3.0), (E2, 0.0))
        (lpc,) = _fold(G, p2)
        run = continue_fold(G, lpc, p2, scale=np.ones(2), direction=1.0, p1_range=(-5, 5), p2_range=(-5, 3),
                            settings=FoldSettings(max_steps=400))
        P = np.array([(pt.orbit.p, pt.p2) for pt in run.points])
        assert run.end == "window_edge" and np.max(np.abs(P[:, 0] + P[:, 1] ** 2 / 4)) < 1e-12
        assert all(pt.orbit.X.mean(axis=1) == pytest.approx(G.e((pt.orbit.p, pt.p2)), abs=1e-8) for pt in run.points)
        lengths[E2] = len(run.points)
    assert lengths[40.0] < 1.5 * lengths[0.0]
    with pytest.MonkeyPatch.context() as mp:  # the old rule: the whole step held to half the swing
        mp.setattr(fc, "_swing_rate", lambda fs, tangent: 1.0)
        old = continue_fold(G, lpc, p2, scale=np.ones(2), direction=1.0, p1_range=(-5, 5), p2_range=(-5, 3),
                            settings=FoldSettings(max_steps=400))
    assert len(old.points) > 1.6 * lengths[40.0]


def test_a_curve_that_crawls_ends_stalled_and_says_where():
    """A continuation whose steps stay below ``stall_ds`` for ``stall_steps`` steps in a
    row ends "stalled: ..." (naming the point), not after its whole step budget."""
    G, p2 = Carried(Bautin(0.0), (0.0, 0.0), (0.0, 0.0)), 0.8
    (lpc,) = _fold(G, p2)
    run = continue_fold(G, lpc, p2, scale=np.ones(2), direction=1.0, p1_range=(-5, 5), p2_range=(-5, 3),
                        settings=FoldSettings(max_steps=400, ds=1e-5, ds_max=5e-5, stall_steps=7))
    assert len(run.points) == 8 and run.end.startswith("stalled: 7 steps in a row shorter than 0.0001")
    last = run.points[-1]
    assert f"({last.orbit.p:.6g}, {last.p2:.6g})" in run.end


def test_a_fold_lies_on_a_curve_only_where_the_amplitude_matches_at_that_point():
    """Two fold curves can run within 1e-4 of each other in (U/U0, T_C') at different
    amplitudes (suboff-slow's beside its pitchfork line, at 0.6 and 5 deg): a fold is on a
    curve where a point of the curve is near it in all three at once."""
    from workbench.bifurcation.atlas import LPCCurve

    c = LPCCurve(label="LPC1", u_ratio=np.array([0.637, 0.637, 0.636]), T_C=np.array([7.0, 7.5, 8.0]),
                 theta_deg=np.array([0.5, 5.0, 9.0]), period=np.ones(3), start={}, ends=("", ""), special=(),
                 drag=False)
    assert c.holds(0.637, 7.25, 2.7)  # halfway along the first segment, halfway in amplitude
    assert not c.holds(0.637, 7.5, 0.6)  # where the curve is at 5 deg (its 0.5 deg lies 0.05 away)
    assert c.distance(0.637, 7.5) == 0.0
    assert not c.holds(0.640, 7.5, 5.0)


def test_the_atlas_scans_the_maps_rows_not_tc_for_explicit_gains_robust():
    """`suboff-robust` has explicit gains: a row of its map at T_C' is those gains with
    their poles scaled in time (``family_member``), while ``--tc`` gives pole placement
    there.  The atlas's scan used ``--tc``'s loop: at T_C' 4.75 it followed the branches
    of two Hopf points the map does not have (the map's Hopf curves lie below T_C' 0.58
    and above 23), and the cycle branches of its secondary equilibria failed at once,
    those equilibria being no equilibria of that loop.  Now the scan's Hopf points are the
    row's, and every cycle branch of the secondary equilibria at T_C' 0.579 starts."""
    from workbench.bifurcation.atlas_scan import _hopf_points
    from workbench.bifurcation.secondary_cycles import level_starts
    from workbench.bifurcation.secondary_scan import scan_level
    from workbench.linear.crossings import find_crossings
    from workbench.model.design import load_design
    from workbench.model.loop import family_member

    d = load_design("designs/suboff-robust.toml")
    for T in (4.75, 30.0):
        row = find_crossings(family_member(d, T))
        assert _hopf_points(d, T) == [(c.u_ratio, c.omega) for c in row.crossings if c.kind == "hopf" and c.omega > 0]
    assert _hopf_points(d, 4.75) == [] and [c for c in find_crossings(d, 4.75).crossings if c.kind == "hopf"]
    T = 0.579406
    branches = scan_level(d, T, (tuple(d.u_ratio_range), tuple(d.T_C_range)))
    _, records = level_starts(d, T, branches)
    assert len(records) == 4 and all(r["last_u_ratio"] is not None for r in records)


@pytest.mark.parametrize("bad", [[0.0], [0.0, np.nan], [[0.0, 0.0]], [0.0, 0.0, 0.0]])
def test_an_equilibrium_of_the_wrong_size_or_not_finite_is_refused_in_one_line(bad):
    field = _Slice(Carried(Bautin(0.0), (0.0, 0.0), (0.0, 0.0)), 0.8)
    with pytest.raises(ValueError, match="equilibrium must be 2 finite numbers"):
        continue_from_hopf(field, 0.0, 1.0, scale=np.ones(2), equilibrium=bad)
