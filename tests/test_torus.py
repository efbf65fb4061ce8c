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


def test_the_hh_points_torus_curve_arrives_at_it_along_the_normal_forms_predicted_direction():
    """designs/codim2-hh-suboff.toml has a double-Hopf point at (U/U0, T_C') (2.5373,
    2.6018).  The atlas scans the branches of the Hopf points near it at T_C' 2 % either
    side; the fast pair's branch at -2 % has an NS point, and the torus curve continued
    from it runs from the window's edge to the HH point, where its cycle shrinks onto the
    equilibrium: that end is named (before, the curve went through the point, came
    back along itself with ten turns and was reported 'closed').  It arrives along the
    second of the two torus directions the HH normal form predicts
    (``bifurcation.unfolding``: Kuznetsov's mu1 = theta mu2 mapped to the parameters) to
    2e-3; the other prediction is 0.33 rad away.  Only the HH point is kept in the map
    (its GH points' fold curves are not this test's)."""
    import dataclasses

    from workbench.bifurcation.atlas import fold_atlas
    from workbench.bifurcation.maps import bifurcation_map
    from workbench.model.design import load_design

    d = load_design("designs/codim2-hh-suboff.toml")
    bmap = bifurcation_map(d, codim2=True)
    (hh,) = [p for p in bmap.codim2 if p.kind == "HH"]
    atlas = fold_atlas(d, dataclasses.replace(bmap, codim2=(hh,)), scan_levels=())
    assert atlas.curves == ()
    (ns,) = atlas.pd_curves
    assert ns.kind == "NS"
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
