"""The Hopf curves of the pitchfork's secondary equilibria (issue 24, item 5).

``designs/suboff-slow.toml`` has a zero-Hopf point at (0.6385, 3.536) in its window.
The curves that leave it are checked three ways: against the unfolding's cubic
coefficients near the point, against eigenvalues at independently solved equilibria
along the curve (a brute-force crossing in U/U0 at fixed T_C'), and against the fold
curve LPC1 of the atlas, whose shrinking end is one of their GH points.
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
import scipy.optimize as so

from workbench.bifurcation.maps import bifurcation_map
from workbench.bifurcation.secondary import _Defining, _Tracer, secondary_hopf_curves, secondary_l1
from workbench.model.design import load_design
from workbench.model.dynamics import reduced_model
from workbench.model.family import family_gains_at
from workbench.model.plant import closed_loop_matrix
from workbench.numerics.continuation import ContinuationSettings, continue_from_hopf


@pytest.fixture(scope="module")
def slow():
    d = load_design("designs/suboff-slow.toml")
    bm = bifurcation_map(d, codim2=True)
    (zh,) = [p for p in bm.codim2 if p.kind == "ZH"]
    curves = secondary_hopf_curves(d, [zh], (tuple(bm.u_ratio_range), tuple(d.T_C_range)))
    return d, bm, zh, curves


def _state(d, c, i) -> np.ndarray:
    """The equilibrium at a curve's point i: q = 0 and z' = 0 give w = U tan(theta)."""
    th = np.radians(c.theta_deg[i])
    return np.array([th, c.u_ratio[i] * d.U0 * np.tan(th), 0.0, c.z[i]])


def test_two_curves_leave_the_zh_point_one_per_secondary_equilibrium(slow):
    d, bm, zh, curves = slow
    assert [c.label for c in curves] == ["Hs1", "Hs2"] and [c.side for c in curves] == [1, -1]
    for c in curves:
        assert np.hypot(c.u_ratio[0] - zh.u_ratio, (c.T_C[0] - zh.T_C) / 10) < 1e-3
        assert c.end == "window_edge" and len(c.u_ratio) > 50
        assert np.all(np.sign(c.z) == c.side)  # the equilibrium stays on its side of level flight
        js = json.loads(json.dumps(c.to_dict(), allow_nan=False))
        assert js["kind"] == "secondary_hopf" and js["from"]["kind"] == "ZH" and len(js["ends"]) == 2
        assert {"T_C", "u_ratio", "omega", "l1", "theta_deg", "z"} == set(js["points"][0])


def test_the_curves_leave_the_zh_point_as_its_cubic_unfolding_predicts_suboff_slow(slow):
    """Near the point, with w0 = <p0, x> the secondary equilibrium's coordinate along the
    zero eigenvector, the level equilibrium's eigenvalues at the curve's parameters (from
    the closed-loop matrix, not from the unfolding) obey mu1 = -g300 w0^2 / 6 and mu2 =
    -Re g110 w0 - Re g210 w0^2 / 2; the relative errors shrink with |w0| (below |w0| /
    z_sat for |w0| < 0.1 z_sat, z_sat the depth offset that saturates the planes: 227 m)."""
    d, bm, zh, curves = slow
    co = zh.unfolding.coefficients
    model = reduced_model(d)
    for c in curves:
        tr = _Tracer(_Defining(d), zh, co)
        z_sat = tr.sx[3]
        errors = []
        for i in range(len(c.u_ratio)):
            w0 = float(tr.p0 @ _state(d, c, i))
            if abs(w0) > 0.1 * z_sat:
                break
            K = family_gains_at(d, [c.T_C[i]], [c.u_ratio[i]])
            lam = np.linalg.eigvals(closed_loop_matrix(model, K, np.array([c.u_ratio[i] * d.U0]))[0])
            mu1 = lam[np.argmin(np.abs(lam))].real
            mu2 = lam[np.argmin(np.abs(lam - 1j * zh.omega))].real
            e1 = mu1 / (-co["g300"] * w0 ** 2 / 6) - 1
            e2 = (mu2 + co["g110"] * w0 + 0.5 * co["g210"] * w0 ** 2) / (0.5 * co["g210"] * w0 ** 2)
            errors.append((abs(w0) / z_sat, abs(e1), abs(e2)))
        e = np.array(errors)
        assert len(e) >= 5 and e[0, 1] < 1e-2 and e[0, 2] < 1e-2
        assert np.all(e[:, 1] < e[:, 0]) and np.all(e[:, 2] < e[:, 0])


@pytest.mark.parametrize("k", [0, 1])
def test_each_point_is_a_hopf_crossing_of_an_independently_solved_equilibrium(slow, k):
    """At points spread along each curve: the equilibrium solved again by scipy's fsolve
    from a guess 1 % off, its eigenvalues (not the Hurwitz determinant the curve
    solves) show a pair on the axis at the curve's frequency, and a step either way in
    U/U0 (T_C' fixed, the equilibrium solved again; the step 0.3 of the distance to the
    pitchfork line, beyond which the secondary equilibria do not exist) gives the pair's
    real part opposite signs: a crossing, not a touch."""
    d, bm, zh, curves = slow
    c = curves[k]
    F = _Defining(d)

    def solved(u, T, guess):
        def f(x):
            return F(np.asarray(x)[None], np.array([u]), np.array([T]))[0][0]

        with warnings.catch_warnings():  # "not making good progress" near rounding: the residual decides
            warnings.simplefilter("ignore", RuntimeWarning)
            x = so.fsolve(f, guess, xtol=1e-13)
        assert np.max(np.abs(f(x))) < 1e-13  # 1/s, m/s^2, rad/s^2, m/s: solved to rounding
        J = F(x[None], np.array([u]), np.array([T]))[1][0]
        return x, np.linalg.eigvals(J)

    for i in np.linspace(0, len(c.u_ratio) - 1, 7).astype(int):
        x0 = _state(d, c, i)
        x, lam = solved(c.u_ratio[i], c.T_C[i], x0 * 1.01)
        assert np.allclose(x, x0, rtol=1e-7, atol=1e-9)
        pair = lam[np.argmin(np.abs(lam - 1j * c.omega[i]))]
        assert abs(pair.real) < 1e-7 * c.omega[i] and pair.imag == pytest.approx(c.omega[i], rel=1e-6)
        sides = []
        step = 0.3 * abs(c.u_ratio[i] - zh.u_ratio)  # P is the line U/U0 = zh.u_ratio here
        assert step > 0
        for du in (-step, step):
            _, lam2 = solved(c.u_ratio[i] + du, c.T_C[i], x0)
            sides.append(lam2[np.argmin(np.abs(lam2 - 1j * c.omega[i]))].real)
        assert sides[0] * sides[1] < 0


def test_secondary_l1_equals_the_fifth_order_codes_l1(slow):
    """l1 along the curve (batched, :func:`secondary_l1`) against the one-point code the
    map's GH points use (:func:`.lyapunov.lyapunov_coefficients`, its own critical
    vectors and jets), at the equilibrium shifted to 0: equal to 1e-8."""
    from workbench.bifurcation.lyapunov import lyapunov_coefficients
    from workbench.model.nonlinear import smooth_rhs
    from workbench.numerics.jets import JetOps

    d, bm, zh, curves = slow
    c = curves[0]
    F = _Defining(d)
    idx = np.linspace(0, len(c.u_ratio) - 1, 5).astype(int)
    P = np.array([np.concatenate([_state(d, c, i), [c.u_ratio[i], c.T_C[i]]]) for i in idx])
    P[:, :4] = [so.fsolve(lambda x, p=p: F(np.asarray(x)[None], p[4:5], p[5:6])[0][0], p[:4], xtol=1e-14)
                for p in P]
    ours = secondary_l1(F, P, c.omega[idx])
    for p, w, l1 in zip(P, c.omega[idx], ours, strict=True):
        K = family_gains_at(d, [p[5]], [p[4]])[0]

        def f(x, p=p, K=K):
            return smooth_rhs([p[j] + x[j] for j in range(4)], p[4] * d.U0, list(K), F.model, d.delta_sat, JetOps)

        J = F(p[None, :4], p[4:5], p[5:6])[1][0]
        assert l1 == pytest.approx(lyapunov_coefficients(f, J, w)[0], rel=1e-8, abs=1e-12)


@pytest.fixture(scope="module")
def slow_atlas(slow):
    from workbench.bifurcation.atlas import fold_atlas

    d, bm, _, _ = slow
    return fold_atlas(d, bm, scan_levels=(3.8981,))


def test_lpc1_is_born_at_the_gh_point_of_hs1_suboff_slow(slow, slow_atlas):
    """The atlas's fold curve LPC1 (scanned at T_C' 3.8981, where it was found) ends
    where its cycle shrinks: onto Hs1's first GH point, within 2e-3 in T_C' and 1e-5 in
    U/U0, and its last cycle circles the secondary equilibrium (mean depth within 1 m
    and mean pitch within 0.02 deg of Hs1's equilibrium at that T_C'), not level flight.
    The end names the point."""
    d, bm, zh, curves = slow
    atlas = slow_atlas
    hs1 = atlas.secondary[0]
    gh = hs1.special[0]
    assert gh["kind"] == "GH" and gh["l1_left"] * gh["l1_right"] < 0
    lpc = atlas.curves[0]
    first = lpc._points[0]
    assert first.orbit.p == pytest.approx(gh["u_ratio"], abs=1e-5) and first.p2 == pytest.approx(gh["T_C"], abs=2e-3)
    mean = first.orbit.X.mean(axis=1)
    assert mean[3] == pytest.approx(np.interp(first.p2, hs1.T_C, hs1.z), abs=1.0)
    assert np.degrees(mean[0]) == pytest.approx(np.interp(first.p2, hs1.T_C, hs1.theta_deg), abs=0.02)
    assert lpc.ends[0].startswith("GH: the cycle shrinks to the secondary equilibrium") and "Hs1" in lpc.ends[0]
    js = json.loads(json.dumps(atlas.to_dict(), allow_nan=False))
    assert [c["label"] for c in js["secondary_hopf"]] == ["Hs1", "Hs2"]
    assert [p["boundary"] for p in js["codim2"] if p.get("equilibrium") == "secondary"][:1] == ["Hs1"]
    # the secondary equilibria scanned at that level and beside the ZH point: their Hopf points on Hs1 and Hs2
    sc = js["secondary_scan"]
    assert sc["levels"] == pytest.approx(sorted([3.8981, zh.T_C * 0.98, zh.T_C * 1.02]), abs=1e-6)
    assert [len(b["hopf"]) for b in sc["branches"]] == [0, 0, 1, 1, 1, 1]
    assert [h["curve"] for b in sc["branches"] for h in b["hopf"]] == ["Hs1", "Hs2", "Hs1", "Hs2"]
    summary = "secondary equilibria: 6 branches at 3 levels, ending 6 saturated; 4 Hopf points, on Hs1, Hs2"
    assert summary in atlas.text()


def test_hs1s_second_gh_point_starts_a_fold_curve_of_the_secondary_equilibriums_cycles_suboff_slow(slow_atlas):
    """Hs1's second GH point (0.637287, 7.233; the secondary equilibrium 5 km below the
    ordered depth) starts a fold curve of its own, LPC2: from the fold on the branch of
    the Hopf point of that equilibrium at T_C' 7.333.  Its first end names the point,
    and there its cycle circles that equilibrium (mean depth within 1 % of Hs1's);
    within its T_C' range, the curve's fold at T_C' 7.6 equals the fold of the cycle
    branch from the secondary equilibrium's Hopf point at that level, followed on twice
    the scan's mesh, to 1e-6 in U/U0 and 0.05 deg.  Each cycle branch of the scanned
    secondary equilibria (one each side at T_C' 3.8981 and 2 % above the ZH point; 2 %
    below it they have no Hopf point) has a record in the JSON."""
    from workbench.bifurcation.atlas_scan import _theta_deg
    from workbench.bifurcation.cycles import _state_scale
    from workbench.bifurcation.secondary_scan import scan_level
    from workbench.model.vectorfield import dive_plane_field

    atlas = slow_atlas
    d = atlas.design
    hs1 = atlas.secondary[0]
    gh = hs1.special[1]
    (lpc2,) = [c for c in atlas.curves if c.start.get("equilibrium") == "secondary"]
    assert lpc2.start["kind"] == "GH" and lpc2.start["hopf_curve"] == "Hs1"
    assert lpc2.start["T_C"] == pytest.approx(gh["T_C"], abs=1e-12)
    assert lpc2.ends[0].startswith("GH: the cycle shrinks to the secondary equilibrium")
    assert f"Hs1, U/U0 {gh['u_ratio']:.6f}, T_C' {gh['T_C']:.6f}" in lpc2.ends[0]
    first = lpc2._points[0]
    assert first.orbit.X[3].mean() == pytest.approx(np.interp(first.p2, hs1.T_C, hs1.z), rel=0.01)
    assert lpc2.what == "fold of cycles of a secondary equilibrium"
    T = 7.6
    assert lpc2.T_C.min() < T < lpc2.T_C.max()
    ((u_curve, th_curve),) = lpc2.folds_at_T_C(T)
    window = (tuple(d.u_ratio_range), tuple(d.T_C_range))
    (hp,) = [h for b in scan_level(d, T, window) if b.side == 1 for h in b.hopf]
    F = dive_plane_field(d, T_C=T, drag=False)
    scale = _state_scale(d, hp["omega"], F.n)
    scale[3] = abs(hp["z"])
    run = continue_from_hopf(F, hp["u_ratio"], hp["omega"], scale=scale, equilibrium=np.array(hp["x"]),
                             settings=ContinuationSettings(ntst=32, ds_max=0.3, max_steps=150),
                             stop_amplitude=lambda o: o.half_swing(200)[0] > np.radians(10))
    folds = [s.orbit for s in run.special if s.kind == "LPC"]
    near = min(folds, key=lambda o: abs(_theta_deg(o) - th_curve))
    assert near.p == pytest.approx(u_curve, abs=1e-6) and _theta_deg(near) == pytest.approx(th_curve, abs=0.05)
    js = json.loads(json.dumps(atlas.to_dict(), allow_nan=False))
    recs = js["secondary_cycles"]
    assert len(recs) == 4 and all(r["equilibrium"] == "secondary" and r["side"] in (1, -1) for r in recs)
    assert sorted(r["side"] for r in recs) == [-1, -1, 1, 1]
    assert "their cycles: 4 branches at 2 levels" in atlas.text()


def test_a_curve_that_does_not_start_is_said_not_left_out(slow, monkeypatch):
    """Where the unfolding's first point does not correct, the curve is there with no
    points and the end "no_start: ...": its text, JSON and drawing work."""
    from matplotlib.figure import Figure

    from workbench.bifurcation import secondary
    from workbench.presentation.plots.maps import plot_map

    d, bm, zh, _ = slow
    monkeypatch.setattr(secondary._Tracer, "follow", lambda self, window, max_steps, side: None)
    curves = secondary_hopf_curves(d, [zh], (tuple(bm.u_ratio_range), tuple(d.T_C_range)))
    assert len(curves) == 2 and all(len(c.u_ratio) == 0 and c.end.startswith("no_start") for c in curves)
    assert "0 points" in curves[0].text()
    js = json.loads(json.dumps(curves[0].to_dict(), allow_nan=False))
    assert js["points"] == [] and js["ends"][1].startswith("no_start")
    ax = plot_map(bm, ax=Figure().add_subplot(), folds=curves, regions=False)
    assert [ln.get_gid() for ln in ax.lines if ln.get_gid() == "Hs1"] == ["Hs1"]


def test_designs_of_more_than_four_states_get_no_curves():
    d = load_design("designs/suboff-integral.toml")
    assert secondary_hopf_curves(d, [], ((0.1, 2.0), (0.5, 10.0))) == ()


def test_level_flights_branches_end_on_the_secondary_equilibria_hopf_curves_suboff_slow():
    """Two computations that share no code past the model's field: the collocation
    branches of level flight's Hopf points at U/U0 0.5028 and 0.9820 (suboff-slow at
    T_C' 4.75, without drag) end where their cycle shrinks onto a secondary equilibrium,
    at its Hopf point (located by the engine from the shrinking cycle); the Hopf curves
    Hs1 and Hs2 of the secondary equilibria are continued from the ZH point on the
    Hurwitz determinant.  Each end is on one of the curves (the curve corrected at T_C'
    4.75 lands on it to 1e-7 in U/U0 and in depth offset), one end on each."""
    from workbench.bifurcation.cycles import cycle_branches
    from workbench.bifurcation.secondary_scan import on_curve

    d = load_design("designs/suboff-slow.toml")
    zh = [p for p in bifurcation_map(d, codim2=True).codim2 if p.kind == "ZH"]
    curves = secondary_hopf_curves(d, zh, (d.u_ratio_range, d.T_C_range))
    ends = [b.end_equilibrium for b in cycle_branches(d, 4.75, drag=False).branches if b.end_equilibrium]
    assert len(ends) == 2
    F = _Defining(d)
    hit = []
    for e in ends:
        hopf = {"x": e["x"], "u_ratio": e["u_ratio"], "T_C": 4.75, "omega": e["omega"], "z": e["x"][3]}
        hit.append([c.label for c in curves if on_curve(F, hopf, c)])
    assert sorted(h for (h,) in hit) == ["Hs1", "Hs2"]
