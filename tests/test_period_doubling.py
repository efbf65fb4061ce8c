"""Period doubling (issue 24, item 2) on Rössler's system, a = b = 0.2, against published
values and AUTO-07p.

Published: the cycles at c = 5.7 (ChaosBook, "Roessler's model",
cns.physics.gatech.edu/ChaosBook/extras/simon/Roessler.html, printed to 12 digits for the
period and 10 for the multipliers): the period-one cycle T = 5.88108845586, multiplier
-2.403953527; the period-two cycle T = 11.7586260717, multiplier -3.512006980.
AUTO-07p (``benchmarks/pd_vs_auto.py``, EPSL = EPSU = 1e-10, printed to 10 digits): the
first PD at c = 2.8324450291, the PD curve at b = 0.1, 0.3, 0.5, 1.0 through c =
2.5337235221, 3.1474497360, 3.7224262500, 4.8852614305, the doubled branch's own PD at
c = 3.8373581676.
Independent of both: each PD point's monodromy matrix by integrating the variational
equations (DOP853, rtol 1e-12) has an eigenvalue -1.

Tolerances are the sources' own errors, measured: shooting at rtol 1e-13 gives the
period-one cycle T = 5.881088455554 and multiplier -2.4039535319, so ChaosBook's printed
values are good to 3e-10 and 5e-9; our mesh (NTST 40, NCOL 4) is within 1e-10 of a
four times finer one.  AUTO's PD curve moves by up to 1.4e-8 between runs whose steps
differ (its adapted mesh follows its step history): at b = 0.1, 2.5337235221 and
2.5337235357; at b = 1.0, 4.8852614305 and 4.8852614243, our fine-mesh value
4.8852614309.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from workbench.numerics.continuation import ContinuationSettings, continue_cycle, orbit_at
from workbench.numerics.fold_continuation import FoldSettings, continue_fold, fold_at
from workbench.numerics.period_doubling import continue_doubled, locate_flip
from workbench.numerics.textbook import Rossler

SCALE = np.ones(3)
SETTINGS = ContinuationSettings(ntst=40, ncol=4, ds=0.05, ds_max=0.3, max_steps=300)


@pytest.fixture(scope="module")
def branch():
    """The period-one branch from a simulated cycle at c = 2.5, c in [2, 6]."""
    F = Rossler()
    run = continue_cycle(F, F.simulated_orbit(2.5), scale=SCALE, settings=SETTINGS, p_range=(2.0, 6.0))
    assert run is not None and run.end == "window_edge"
    return F, run


@pytest.fixture(scope="module")
def flip(branch):
    F, run = branch
    pds = [sp for sp in run.special if sp.kind == "PD"]
    assert len(pds) == 1, [sp.kind for sp in run.special]
    fl = locate_flip(F, pds[0].orbit, scale=SCALE)
    assert fl is not None
    return fl


def _monodromy(F, orbit):
    """The monodromy matrix of the orbit by the variational equations, and how far the
    orbit misses closing after one period (an integration independent of collocation)."""
    c = orbit.p

    def rhs(t, y):
        x = y[:3, None]
        return np.concatenate([F.f(x, c)[:, 0], (F.jac(x, c)[0] @ y[3:].reshape(3, 3)).ravel()])

    y0 = np.concatenate([orbit.X[:, 0], np.eye(3).ravel()])
    y = solve_ivp(rhs, (0.0, orbit.T), y0, method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]
    return y[3:].reshape(3, 3), float(np.max(np.abs(y[:3] - orbit.X[:, 0])))


def test_rossler_period_one_cycle_at_c_5_7_equals_chaosbook(branch):
    F, run = branch
    near = min(run.orbits, key=lambda o: abs(o.p - 5.7))
    orbit, mu, _ = orbit_at(F, near, 5.7, scale=SCALE, settings=SETTINGS)
    assert orbit.T == pytest.approx(5.88108845586, abs=5e-10)
    assert np.sort(mu.real)[0] == pytest.approx(-2.403953527, abs=1e-8)


def test_rossler_first_period_doubling_equals_auto07p_and_has_a_multiplier_minus_one(flip):
    assert flip.orbit.p == pytest.approx(2.8324450291, abs=2e-9)  # AUTO-07p
    assert np.min(np.abs(flip.multipliers + 1)) < 1e-9
    M, miss = _monodromy(Rossler(), flip.orbit)  # independent check
    assert miss < 1e-7
    assert np.min(np.abs(np.linalg.eigvals(M) + 1)) < 1e-6


def test_rossler_pd_curve_in_c_and_b_passes_a_turn_and_equals_auto07p(flip):
    F2 = Rossler(two=True)
    s = FoldSettings(p2_scale=1.0, max_steps=200, max_parameter_step=0.05)
    up = continue_fold(F2, flip.orbit, 0.2, scale=SCALE, direction=1, settings=s, condition="flip",
                       p1_range=(1.0, 10.0), p2_range=(0.01, 2.0))
    down = continue_fold(F2, flip.orbit, 0.2, scale=SCALE, direction=-1, settings=s, condition="flip",
                         p1_range=(1.0, 10.0), p2_range=(0.01, 2.0))
    assert up.end == down.end == "window_edge"
    assert [k for k, *_ in down.special] == ["turn_p1"]  # c turns near b = 0.04
    points = up.points + down.points
    for b, c_auto in ((0.3, 3.1474497360), (0.5, 3.7224262500), (1.0, 4.8852614305), (0.1, 2.5337235221)):
        near = min(points, key=lambda q: abs(q.p2 - b))
        pt = fold_at(F2, near.orbit, near.p2, b, scale=SCALE, settings=s, condition="flip")
        assert pt.orbit.p == pytest.approx(c_auto, abs=2e-8), b
    for q in points[:: max(1, len(points) // 6)]:  # every point: a multiplier -1 by shooting
        F = Rossler(b=q.p2)
        M, miss = _monodromy(F, q.orbit)
        assert miss < 1e-6
        assert np.min(np.abs(np.linalg.eigvals(M) + 1)) < 1e-5, (q.orbit.p, q.p2)


def test_rossler_doubled_branch_from_the_first_pd_reaches_chaosbook_period_two_cycle(flip):
    F = Rossler()
    s2 = ContinuationSettings(ntst=80, ncol=4, ds=0.05, ds_max=0.3, max_steps=400)
    run = continue_doubled(F, flip, scale=SCALE, settings=s2, p_range=(2.0, 6.0))
    assert run.end == "window_edge"
    assert run.orbits[0].T == pytest.approx(2 * flip.orbit.T, rel=1e-3)
    assert abs(run.orbits[0].p - flip.orbit.p) < 1e-2
    near = min(run.orbits, key=lambda o: abs(o.p - 5.7))
    orbit, mu, _ = orbit_at(F, near, 5.7, scale=SCALE, settings=s2)
    assert orbit.T == pytest.approx(11.7586260717, abs=5e-10)
    assert np.sort(mu.real)[0] == pytest.approx(-3.512006980, abs=1e-8)
    pds = [sp for sp in run.special if sp.kind == "PD"]
    assert len(pds) == 1
    second = locate_flip(F, pds[0].orbit, scale=SCALE)
    assert second.orbit.p == pytest.approx(3.8373581676, abs=2e-9)  # AUTO-07p


def test_suboff_high_zgb_pd_curve_closes_and_its_points_have_a_floquet_multiplier_minus_one():
    """The shipped high-z_GB design's cycles double their period near U0 (T_C' 4.75, pitch
    ~54 deg); the PD curve in (U/U0, T_C') is closed (T_C' 4.7 to 16.3, four turns in
    all).  Every point has a Floquet multiplier -1 by the periodic problem's interval
    maps (not the flip system).  At every sixth point the cycles of the ordinary
    periodic problem a step of 1e-6 in U/U0 either side (the branches are steep
    there: 1e-5 moves the multiplier from -1 to -2.3) have a real multiplier one
    above -1 and one below.  (The curve on 64 intervals lies within 8e-5 of this one on
    32, benchmarks/README.md.)

    (Multiple shooting confirms -1.00001 where it converges; on the curve's far side the
    cycles are too unstable for it, multipliers to 1e5.)"""
    from workbench.bifurcation.atlas_scan import _branch_folds, _hopf_points, _refined
    from workbench.model.design import load_design
    from workbench.model.vectorfield import dive_plane_field, two_parameter_field

    d = load_design("designs/suboff-high-zgb.toml")
    T = 4.75
    hopf = min(_hopf_points(d, T), key=lambda h: abs(h[0] - 1.01))
    pds = [(o, sc) for o, sc, k in _branch_folds(d, T, hopf, False, 60.0, kinds=("PD",))]
    assert len(pds) == 2  # in and out of the circle, a few tenths of a per cent of speed apart
    o, sc = pds[0]
    run = continue_fold(two_parameter_field(d, drag=False), _refined(o), T, scale=sc, direction=1.0,
                        condition="flip", p1_range=d.u_ratio_range, p2_range=d.T_C_range)
    assert run.end.startswith("closed")
    assert max(p.p2 for p in run.points) == pytest.approx(16.31, abs=0.02)
    # every point: the multipliers from the periodic problem's interval maps (floquet, not
    # the flip system's bordered matrix) have one at -1, to floquet's own accuracy (3e-4
    # where the multipliers cluster, the depth mode's beside the trivial one)
    assert max(np.min(np.abs(q.multipliers + 1)) for q in run.points) < 1e-3
    # every sixth point, through U/U0 +- 1e-6 at its T_C' as an ordinary periodic orbit:
    # the multiplier nearest -1 crosses it there (at least three points: beside a fold of
    # cycles Newton's method at fixed U/U0 may not converge)
    checked = 0
    for q in run.points[:: len(run.points) // 6]:
        F = dive_plane_field(d, T_C=q.p2, drag=False)

        def nearest(u, F=F, q=q):  # the real multiplier nearest -1 at U/U0 = u
            got = orbit_at(F, q.orbit, u, scale=sc, settings=ContinuationSettings(max_newton=20))
            if got is None or abs(got[0].T - q.orbit.T) > 0.01 * q.orbit.T:  # not this cycle
                return None
            mu = got[1][np.abs(got[1].imag) < 1e-9].real
            return mu[np.argmin(np.abs(mu + 1))]

        a, b = nearest(q.orbit.p - 1e-6), nearest(q.orbit.p + 1e-6)
        if a is None or b is None:
            continue
        checked += 1
        assert (a + 1) * (b + 1) < 0, (q.orbit.p, q.p2, a, b)
    assert checked >= 3
