"""Neimark-Sacker (torus) curves of cycles (issue 24, item 2) on two coupled Hopf
oscillators whose NS curve is known exactly (``numerics.textbook.CoupledOscillators``):
nu = b mu + c mu^2, kappa = cos(theta) = cos(2 pi (w2 + d mu) / w1).  With b = 1, c = -1 the
curve turns back in nu at mu = 0.5, where a trace level by level in nu would stop."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.numerics.collocation import Mesh
from workbench.numerics.fold_continuation import FoldSettings, continue_fold, fold_at
from workbench.numerics.textbook import CoupledOscillators

F = CoupledOscillators()
SCALE = np.ones(4)


def _kappa(mu):
    """cos(theta) of the complex pair of multipliers."""
    pair = mu[np.abs(mu.imag) > 1e-3]
    return float(pair[0].real / abs(pair[0]))


def test_coupled_oscillators_ns_point_is_exact_and_its_pair_on_the_unit_circle():
    mu = 0.3
    nu, kappa = F.ns_curve(mu)
    pt = fold_at(F, F.cycle(mu, nu + 0.01, Mesh.uniform(20, 4)), mu, mu, scale=SCALE, condition="torus")
    assert pt.orbit.p == pytest.approx(nu, abs=1e-12)
    pair = pt.multipliers[np.abs(pt.multipliers.imag) > 1e-3]
    assert np.abs(np.abs(pair) - 1).max() < 1e-10
    assert _kappa(pt.multipliers) == pytest.approx(kappa, abs=1e-10)


def test_coupled_oscillators_ns_curve_equals_nu_b_mu_plus_c_mu2_through_its_turn_in_nu():
    mu = 0.3
    o = F.cycle(mu, F.ns_curve(mu)[0] + 0.01, Mesh.uniform(20, 4))
    s = FoldSettings(p2_scale=1.0, max_steps=300, max_parameter_step=0.02)
    runs = [continue_fold(F, o, mu, scale=SCALE, direction=d, settings=s, condition="torus", p1_range=(-1, 1),
                          p2_range=(0.05, 0.95)) for d in (1.0, -1.0)]
    assert [r.end for r in runs] == ["window_edge", "window_edge"]
    pts = runs[0].points + runs[1].points
    m = np.array([q.p2 for q in pts])
    nu = np.array([q.orbit.p for q in pts])
    exact_nu, exact_kappa = F.ns_curve(m)
    assert np.abs(nu - exact_nu).max() < 1e-10
    assert np.abs(np.array([_kappa(q.multipliers) for q in pts]) - exact_kappa).max() < 1e-9
    assert m.min() < 0.06 and m.max() > 0.94  # across the window, both ways
    turns = [p for k, _, p in runs[0].special if k == "turn_p1"]
    assert len(turns) == 1 and turns[0].p2 == pytest.approx(0.5, abs=0.02)


def test_suboff_integral_spurious_ns_start_is_refused_not_continued():
    """The integral design's branch at T_C' 30 reports an NS crossing near U0 where its
    pair of multipliers is at |mu| 0.75: the corrected point has kappa beyond -1 (the
    monodromy matrix, norm 1e6 with every multiplier inside the circle, is singular to
    rounding in the torus test), so no torus curve starts there."""
    from workbench.bifurcation.atlas_scan import _branch_folds, _hopf_points, _refined
    from workbench.model.design import load_design
    from workbench.model.vectorfield import two_parameter_field

    d = load_design("designs/suboff-integral.toml")
    T = 30.0
    hopf = min(_hopf_points(d, T), key=lambda h: abs(h[0] - 1.00026))
    starts = _branch_folds(d, T, hopf, False, 60.0, kinds=("NS",))
    assert starts
    o, sc, _ = starts[0]
    run = continue_fold(two_parameter_field(d, drag=False), _refined(o), T, scale=sc, condition="torus",
                        p1_range=d.u_ratio_range, p2_range=d.T_C_range)
    # refused by the multipliers' check, or (where the branch's steps put the start
    # elsewhere on this ill-conditioned stretch) not even corrected: never continued
    assert run.points == [] and run.end.startswith(("neutral_saddle", "not_ns", "no_convergence")), run.end
    # the direct test the refusal rests on: no pair of the start's multipliers is on the circle
    from workbench.model.vectorfield import dive_plane_field
    from workbench.numerics.continuation import orbit_at

    _, mu, _ = orbit_at(dive_plane_field(d, T_C=T, drag=False), o, o.p, scale=sc)
    pairs = mu[1:][np.abs(mu[1:].imag) > 1e-6 * np.abs(mu[1:])]
    assert len(pairs) == 0 or np.min(np.abs(np.abs(pairs) - 1.0)) > 0.1


@pytest.fixture(scope="module")
def hh_atlas():
    """designs/codim2-hh-suboff.toml's atlas with only its HH point kept in the map (its GH
    points' fold curves are not these tests'), and that point."""
    import dataclasses

    from workbench.bifurcation.atlas import fold_atlas
    from workbench.bifurcation.maps import bifurcation_map
    from workbench.model.design import load_design

    d = load_design("designs/codim2-hh-suboff.toml")
    bmap = bifurcation_map(d, codim2=True)
    (hh,) = [p for p in bmap.codim2 if p.kind == "HH"]
    return d, hh, fold_atlas(d, dataclasses.replace(bmap, codim2=(hh,)), scan_levels=())


def test_the_hh_points_torus_curve_arrives_at_it_along_the_normal_forms_predicted_direction(hh_atlas):
    """designs/codim2-hh-suboff.toml has a double-Hopf point at (U/U0, T_C') (2.5373,
    2.6018).  The atlas scans the branches of the Hopf points at T_C' 2 % either side of
    it; the fast pair's branch at -2 % has an NS point, and the torus curve continued
    from it runs from the window's edge to the HH point, where its cycle shrinks onto the
    equilibrium: that end is named (before, the curve went through the point, came
    back along itself with ten turns and was reported 'closed').  It arrives along the
    second of the two torus directions the HH normal form predicts
    (``bifurcation.unfolding``: Kuznetsov's mu1 = theta mu2 mapped to the parameters) to
    2e-3; the other prediction is 0.33 rad away."""
    _, hh, atlas = hh_atlas
    assert atlas.curves == ()
    assert all(c.kind == "NS" for c in atlas.pd_curves)
    (ns,) = [c for c in atlas.pd_curves if c.period[0] < 10.0]  # the fast pair's cycles (period 2.2 s)
    (end,) = [e for e in ns.ends if e.startswith("HH")]
    assert f"U/U0 {hh.u_ratio:.6f}" in end and "window_edge" in ns.ends
    i = 0 if ns.ends[0] == end else -1
    chord = np.array([ns.u_ratio[i] - hh.u_ratio, ns.T_C[i] - hh.T_C])
    assert np.linalg.norm(chord) < 1e-2  # it ends next to the point
    chord /= np.linalg.norm(chord)
    first, second = (np.array(v) for v in hh.unfolding.torus_directions)
    assert np.linalg.norm(chord - second) < 2e-3
    assert np.linalg.norm(chord - first) > 0.3
    js = atlas.to_dict()
    assert any(e.startswith("HH") for c in js["curves"] for e in c["ends"])


def _kappa_of(point) -> float:
    """cos(theta) of the complex pair of multipliers nearest the unit circle."""
    from workbench.numerics.torus_system import _ns_pair

    m = _ns_pair(point.multipliers, 1e-9)
    return float(m.real / abs(m))


def test_the_slow_pairs_torus_runs_from_the_hh_point_along_the_first_predicted_direction(hh_atlas):
    """The slow pair's cycle has a torus too, on mu2 = delta mu1 (the first of
    ``torus_directions``), where the fast pair's multipliers come back onto the unit
    circle.  Its branch at T_C' -2 % starts at U/U0 2.953, 0.42 from the HH point, so the
    atlas scans every Hopf point of the two levels (before: only those within 0.3 of the
    point, and this NS point went unseen).  The torus curve from that NS point runs to
    the amplitude limit one way and to the HH point the other, arriving along the first
    predicted direction to 1e-4 within 1e-4 of the point (0.34 off the second).  The fast
    pair turns about 22 times in one slow period, so along the curve the pair's angle
    sweeps past 0 and pi: cos(theta) comes within 0.02 of +1 and of -1 at least twice
    each between the ends, and where it turns there it touches +-1: the curve records
    R1 and R2 points in turn, at least two of each.  Before each step was limited to a change of 0.1 in
    cos(theta), steps went past such a turn onto a neutral saddle of the torus system
    and the curve ended at a 'resonance' both ways.  Every point tested is an NS point by
    the multipliers of the periodic problem on twice the curve's mesh (a pair within
    1e-3 of the circle)."""
    from workbench.bifurcation.atlas_scan import _on_mesh
    from workbench.model.loop import family_member
    from workbench.model.vectorfield import dive_plane_field
    from workbench.numerics.continuation import orbit_at

    d, hh, atlas = hh_atlas
    (ns,) = [c for c in atlas.pd_curves if c.period[0] > 10.0]  # the slow pair's cycles (period 47 s)
    (end,) = [e for e in ns.ends if e.startswith("HH")]
    assert f"U/U0 {hh.u_ratio:.6f}" in end and "amplitude_limit" in ns.ends
    k = 1 if ns.ends[0] == end else -2  # the point next to the end
    chord = np.array([ns.u_ratio[k] - hh.u_ratio, ns.T_C[k] - hh.T_C])
    assert np.linalg.norm(chord) < 1e-4
    first, second = (np.array(v) for v in hh.unfolding.torus_directions)
    assert np.linalg.norm(chord / np.linalg.norm(chord) - first) < 1e-4
    assert np.linalg.norm(chord / np.linalg.norm(chord) - second) > 0.3
    kappa = np.array([_kappa_of(p) for p in ns._points])
    assert np.abs(kappa).max() < 1.0
    inner = kappa[1:-1]
    peaks = (np.abs(inner) > np.abs(kappa[:-2])) & (np.abs(inner) >= np.abs(kappa[2:])) & (np.abs(inner) > 0.98)
    assert np.sum(peaks & (inner > 0)) >= 2 and np.sum(peaks & (inner < 0)) >= 2
    # where it turns it touches +-1: the strong resonances the curve passes, R1 and R2 in turn
    res = [k for k, *_ in ns.special if k in ("R1", "R2")]
    assert res.count("R1") >= 2 and res.count("R2") >= 2
    assert all(a != b for a, b in zip(res, res[1:], strict=False))
    assert ns.theta_deg.min() < 1.0 and ns.theta_deg.max() > 59.0
    scanned = [r for r in atlas.to_dict()["scanned"] if abs(r["hopf_u_ratio"] - 2.953) < 1e-3]
    assert len(scanned) == 1 and scanned[0]["special"] >= 1 and scanned[0]["unresolved_ns"] == []
    for k in (0, len(ns.u_ratio) // 2, -1):
        o, T = ns._points[k].orbit, ns._points[k].p2
        field_ = dive_plane_field(family_member(d, T), drag=False)
        got = orbit_at(field_, _on_mesh(o, 2 * o.mesh.ntst), o.p, scale=ns._scale)
        assert got is not None
        mu = got[1][1:]
        pair = mu[np.abs(mu.imag) > 1e-6 * np.abs(mu)]
        assert len(pair) == 2 and np.abs(np.abs(pair) - 1.0).max() < 1e-3


def test_the_multiplier_that_crossed_is_taken_on_the_side_it_crossed_to():
    """The slow cycle's multipliers either side of a 0.3 step of the scan at T_C' 2.5498
    (designs/codim2-hh-suboff.toml): its fast pair went from 1.371 into the circle at
    0.698 while its real multiplier stayed outside at 1.283.  The nearest to the circle
    of all is that real one, which had made the test say nothing; the one that crossed is
    the pair, too far past the circle to tell how (so a branch shortens the step), and
    a step that ends closer names it NS.  A count that does not change is no crossing."""
    from workbench.numerics.fold_multipliers import _circle_crossing, _crossed, unresolved_crossing

    before = np.array([1.0, 1.3712 * np.exp(0.94j), 1.3712 * np.exp(-0.94j), 1.2436])
    after = np.array([1.0, 1.283, 0.698 * np.exp(0.15j), 0.698 * np.exp(-0.15j)])
    assert abs(_crossed(before, after)) == pytest.approx(0.698)
    assert _circle_crossing(before, after) is None and unresolved_crossing(before, after)
    closer = np.array([1.0, 1.27, 0.95 * np.exp(0.5j), 0.95 * np.exp(-0.5j)])
    assert _circle_crossing(before, closer) == "NS" and not unresolved_crossing(before, closer)
    assert _crossed(before, before) is None and not unresolved_crossing(before, before)
    # outward: of those outside after the step, the one nearest the circle
    inside, outside = (np.array([1.0, r * np.exp(0.5j), r * np.exp(-0.5j), 0.2]) for r in (0.95, 1.05))
    assert _circle_crossing(inside, outside) == "NS"
    assert _circle_crossing(np.array([1.0, 0.9, 0.2]), np.array([1.0, 0.8, -1.1])) == "PD"


def test_the_slow_cycles_branch_at_minus_2_percent_reports_its_ns_point_at_the_scans_step():
    """The branch the atlas scans (16 intervals, ds_max 0.3) from the slow Hopf point at
    T_C' 2 % below designs/codim2-hh-suboff.toml's HH point reports the NS point that the
    default steps (ds_max 0.1) find; before the crossing was taken on the side it crossed
    to and an unresolved step shortened, it reported none.  Its location is within 0.01
    in U/U0 of the branch's on 64 intervals, where the pair is resolved."""
    from workbench.bifurcation.atlas_scan import _hopf_points, _scan_branch
    from workbench.model.design import load_design

    d = load_design("designs/codim2-hh-suboff.toml")
    T = 2.6018418994919656 * 0.98
    hopf = _hopf_points(d, T)
    (slow,) = [h for h in hopf if h[1] < 1.0]
    special, _, record = _scan_branch(d, T, slow, False, 60.0, others=[h[0] for h in hopf])
    (ns,) = [s for s in special if s.kind == "NS"]
    fine = [s for s in _scan_branch(d, T, slow, False, 60.0, ntst=64, others=[h[0] for h in hopf])[0]
            if s.kind == "NS"]
    assert len(fine) == 1 and abs(ns.orbit.p - fine[0].orbit.p) < 0.01
    assert record["end"] == "amplitude_limit"
