"""The continuation engine: collocation orbits, pseudo-arclength through folds, Floquet
multipliers (issue 9).  Checked against a normal form with a known answer, against
long simulations and the variational equations, and against the numbers the issue
reports from AUTO-07p for this model."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.model.design import load_design
from workbench.model.nonlinear import closed_loop
from workbench.model.vectorfield import dive_plane_field
from workbench.numerics.continuation import ContinuationSettings, continue_from_hopf


class Bautin:
    """r' = r (b1 + b2 r^2 - r^4), phi' = 1 in Cartesian form; parameter b1.

    Hopf point at b1 = 0 (subcritical for b2 > 0); the cycle branch folds at
    b1 = -b2^2 / 4 with r^2 = b2 / 2 and is stable beyond the fold."""

    n = 2

    def __init__(self, b2: float):
        self.b2 = b2

    def f(self, X, p):
        x, y = X
        r2 = x * x + y * y
        g = p + self.b2 * r2 - r2 * r2
        return np.stack([x * g - y, y * g + x])

    def jac(self, X, p):
        x, y = X
        r2 = x * x + y * y
        g = p + self.b2 * r2 - r2 * r2
        dg = self.b2 - 2 * r2
        J = np.empty((X.shape[1], 2, 2))
        J[:, 0, 0] = g + 2 * x * x * dg
        J[:, 0, 1] = 2 * x * y * dg - 1
        J[:, 1, 0] = 2 * x * y * dg + 1
        J[:, 1, 1] = g + 2 * y * y * dg
        return J

    def dfdp(self, X, p):
        return np.stack([X[0], X[1]])


def _bautin_run(b2, ntst):
    return continue_from_hopf(Bautin(b2), 0.0, 1.0, scale=np.ones(2), p_range=(-2.0, 1.0),
                              settings=ContinuationSettings(ntst=ntst, max_steps=300),
                              stop_amplitude=lambda o: o.half_swing(64)[0] > 1.5)


@pytest.mark.parametrize("b2", [0.6, 1.0, 1.5])
def test_bautin_normal_form_fold_of_cycles(b2):
    run = _bautin_run(b2, 16)
    (lpc,) = [s for s in run.special if s.kind == "LPC"]
    assert lpc.orbit.p == pytest.approx(-b2**2 / 4, abs=1e-8)
    assert lpc.orbit.half_swing(400)[0] == pytest.approx(np.sqrt(b2 / 2), rel=1e-6)
    assert lpc.orbit.T == pytest.approx(2 * np.pi, rel=1e-8)
    # a multiplier passes 1 at the fold: unstable before it, stable after
    k = lpc.index
    assert not run.stable[k - 1] and run.stable[k + 2]
    assert np.sort(np.abs(lpc.multipliers))[0] == pytest.approx(1.0, abs=1e-4)


def test_fold_location_does_not_change_when_ntst_doubles():
    a = [s for s in _bautin_run(1.0, 12).special if s.kind == "LPC"][0].orbit.p
    b = [s for s in _bautin_run(1.0, 24).special if s.kind == "LPC"][0].orbit.p
    assert abs(a - b) < 1e-5


@pytest.mark.parametrize("over", [[], ["vehicle=npsauv", "U0=1.5", "z_GB=0.061", "alpha=0.4"]])
def test_vector_field_and_jacobian_equal_the_closed_loop(over):
    d = load_design(None, over + ["T_C=10"])
    F = dive_plane_field(d)
    rng = np.random.default_rng(3)
    X = rng.normal(size=(4, 9)) * np.array([[0.4], [0.3], [0.1], [3.0]])
    for u in (0.6, 1.3):
        cl = closed_loop(d, u)
        ref = np.stack([cl.rhs(0.0, X[:, i]) for i in range(9)], axis=1)
        np.testing.assert_allclose(F.f(X, u), ref, rtol=1e-12, atol=1e-15 * np.abs(ref).max())
        J = np.stack([cl.jacobian(X[:, i]) for i in range(9)])
        np.testing.assert_allclose(F.jac(X, u), J, rtol=1e-12, atol=1e-14 * np.abs(J).max())
        h = 1e-6
        fd = (F.f(X, u + h) - F.f(X, u - h)) / (2 * h)
        np.testing.assert_allclose(F.dfdp(X, u), fd, rtol=1e-6, atol=1e-9 * np.abs(fd).max())


@pytest.fixture(scope="module")
def no_drag():
    from workbench.bifurcation.cycles import cycle_branches

    return cycle_branches(load_design(), 10.0, drag=False)


def test_fold_of_h1_cycles_without_drag_as_auto_reports(no_drag):
    """Issue 9 (AUTO-07p on this model): at T_C' = 10 without drag, U/U0 = 0.5178 has a
    stable 29.9 deg cycle and an unstable 40.8 deg one, on either side of a fold.

    The issue does not say how its amplitude was measured (AUTO prints max theta; here
    it is half peak-to-peak, 29.834 and 40.866, with max theta 29.810 and 40.818), so
    the tolerance is 0.1 deg, not the 0.05 of its last digit."""
    b = no_drag.branches[0]
    a = b.arrays()
    (lpc,) = [p for k, p in b.special if k == "LPC"]
    i = int(np.argmax(a["u_ratio"]))
    assert a["u_ratio"][i] == pytest.approx(lpc.u_ratio, abs=1e-4) and lpc.u_ratio > 0.5178
    below, above = b.at(0.5178)  # corrected to U/U0 = 0.5178 exactly, in branch order
    assert below.u_ratio == 0.5178 and above.u_ratio == 0.5178
    assert below.amplitude["theta_deg"] == pytest.approx(29.9, abs=0.1)
    assert above.amplitude["theta_deg"] == pytest.approx(40.8, abs=0.1)
    assert below.stable and not above.stable
    assert b.end == "amplitude_limit" and a["theta_deg"].max() >= 60.0


def test_dive_plane_fold_is_mesh_independent(no_drag):
    from workbench.bifurcation.cycles import cycle_branches

    fine = cycle_branches(load_design(), 10.0, drag=False, settings=ContinuationSettings(ntst=48))
    u24 = [p.u_ratio for k, p in no_drag.branches[0].special if k == "LPC"][0]
    u48 = [p.u_ratio for k, p in fine.branches[0].special if k == "LPC"][0]
    assert abs(u24 - u48) < 1e-5


@pytest.fixture(scope="module")
def with_drag():
    from workbench.bifurcation.cycles import cycle_branches

    return cycle_branches(load_design(), 10.0)


def test_h1_bridge_of_stable_cycles_with_drag(with_drag):
    """anchors.md: with drag, the two H1 Hopf points at one T_C' are joined by a bridge
    of stable cycles."""
    b = with_drag.branches[0]
    assert b.end == "hopf: the branch returns to level flight at its Hopf point U/U0 = 0.975874"
    assert all(p.stable for p in b.points)
    # the other end of the bridge starts no branch of its own
    assert not any(abs(x.hopf_u_ratio - 0.975874) < 1e-5 for x in with_drag.branches)


def test_collocation_orbit_equals_a_long_simulation(with_drag):
    """A stable cycle of the bridge against DOP853 over 4000 s (amplitude and period to
    0.5 %).  Depth is not compared: the slow depth mode (multiplier 0.9985 per period)
    has not settled in the simulation."""
    from workbench.timedomain.simulate import simulate

    b = with_drag.branches[0]
    p = min(b.points, key=lambda q: abs(q.u_ratio - 0.6))
    r = simulate(load_design(), p.u_ratio, T_C=10.0, duration=4000.0)
    assert r.outcome == "limit_cycle"
    assert r.amplitude["theta_deg"] == pytest.approx(p.amplitude["theta_deg"], rel=5e-3)
    assert r.amplitude["w"] == pytest.approx(p.amplitude["w"], rel=5e-3)
    assert r.period == pytest.approx(p.period, rel=5e-3)


def test_floquet_multipliers_equal_the_variational_equations(with_drag):
    from scipy.integrate import solve_ivp

    b = with_drag.branches[0]
    p = min(b.points, key=lambda q: abs(q.u_ratio - 0.6))
    cl = closed_loop(load_design(), p.u_ratio, T_C=10.0)

    def rhs(t, y):
        x, Phi = y[:4], y[4:].reshape(4, 4)
        return np.concatenate([cl.rhs(t, x), (cl.jacobian(x) @ Phi).ravel()])

    sol = solve_ivp(rhs, (0, p.period), np.concatenate([p.x0, np.eye(4).ravel()]),
                    method="DOP853", rtol=1e-11, atol=1e-13)
    mu_ref = np.sort(np.abs(np.linalg.eigvals(sol.y[4:, -1].reshape(4, 4))))
    mu = np.sort(np.abs(np.array(p.multipliers)))
    np.testing.assert_allclose(mu[1:], mu_ref[1:], rtol=2e-3)  # the largest three
    assert abs(p.multipliers[0] - 1) < 1e-3  # the trivial one is told apart and first


def test_cycles_cli_json_contract(cli, tmp_path):
    import json

    out, fig = tmp_path / "c.json", tmp_path / "c.png"
    r = cli("cycles", "--tc", "10", "--json", out, "-o", fig)
    assert r.code == 0, r.err
    d = json.loads(out.read_text())
    assert d["T_C"] == 10.0 and fig.exists()
    b = d["branches"][0]
    assert set(b) >= {"hopf", "points", "special", "end"} and set(b["hopf"]) == {"u_ratio", "omega"}
    pt = b["points"][0]
    assert set(pt) >= {"u_ratio", "period", "amplitude", "stable", "multipliers"}
    assert set(pt["amplitude"]) == {"theta_deg", "w", "z"}


def test_fold_and_hopf_agree_with_auto_07p(no_drag):
    """AUTO-07p 0.9.2 on the same model (benchmarks/cycles_vs_auto.py, NTST 24, NCOL 4,
    run 2026-12-14): HB at U/U0 = 0.50881503745, LP at 0.51830270271 with half
    peak-to-peak pitch 0.61767651838 rad over its mesh points.  Tolerances from the
    11 digits AUTO prints for the fold (its amplitude is over mesh points, ours over 400
    samples); AUTO locates Hopf points to its EPSS tolerance, about 1e-7 (anchors.md),
    while ours is the exact root."""
    b = no_drag.branches[0]
    (lpc,) = [p for k, p in b.special if k == "LPC"]
    assert b.hopf_u_ratio == pytest.approx(0.50881503745, abs=1e-7)
    assert lpc.u_ratio == pytest.approx(0.51830270271, abs=1e-10)
    assert np.radians(lpc.amplitude["theta_deg"]) == pytest.approx(0.61767651838, rel=1e-3)


def test_generalized_hopf_points_of_the_baseline():
    """Issue 9: l1 changes sign twice along H1 of the baseline, near (U/U0, T_C') =
    (0.5796, 5.854) and (0.8610, 5.657), read off the map's grid (so to 1e-4 in U/U0,
    the last digit printed give or take one).  Each GH point is solved for on the exact Hopf
    curve: there l1 vanishes, and a step of 1e-6 in T_C' along the curve changes its
    sign; the map JSON lists them."""
    from workbench.bifurcation.codim2 import _hopf_at
    from workbench.bifurcation.maps import bifurcation_map
    from workbench.bifurcation.normal_form import hopf_l1_batch
    from workbench.model.control_law import family_gains

    d = load_design()
    m = bifurcation_map(d, codim2=True)
    gh = sorted((p for p in m.codim2 if p.kind == "GH"), key=lambda p: p.u_ratio)
    assert [p.boundary for p in gh] == ["H1", "H1"]
    assert gh[0].u_ratio == pytest.approx(0.5796, abs=1e-4) and gh[0].T_C == pytest.approx(5.854, abs=5e-4)
    assert gh[1].u_ratio == pytest.approx(0.8610, abs=1e-4) and gh[1].T_C == pytest.approx(5.657, abs=5e-4)
    for p in gh:
        signs = []
        for T in (p.T_C - 1e-6, p.T_C + 1e-6):
            u, w = _hopf_at(d, T, p.u_ratio, p.omega, *m.u_ratio_range)
            signs.append(np.sign(hopf_l1_batch(d, [u * d.U0], family_gains(d, [T]), [w])[0]))
        assert signs[0] == -signs[1]
    js = m.to_dict()["codim2"]
    assert [x["kind"] for x in js] == ["GH", "GH"] and all("l2" in x for x in js)


def test_fold_curve_starts_at_its_generalized_hopf_point():
    """The curve of folds of cycles is born at the GH point with zero amplitude (the
    Bautin scenario): traced from the baseline's first GH point in the model without
    drag, its fold amplitude grows from 0 as T_C' moves away (four levels; the curve
    through T_C' = 10 is checked on the continued curves, tests/test_fold_continuation.py)."""
    from workbench.bifurcation.codim2 import fold_curves
    from workbench.bifurcation.maps import bifurcation_map

    d = load_design()
    m = bifurcation_map(d, codim2=True)
    gh = min((p for p in m.codim2 if p.kind == "GH"), key=lambda p: p.u_ratio)
    (c,) = fold_curves(d, m, gh_points=[gh], max_levels=4)
    assert c.T_C[0] == gh.T_C and c.u_ratio[0] == gh.u_ratio and c.theta_deg[0] == 0.0
    assert 0 < c.theta_deg[1] < 5.0 and np.all(np.diff(c.theta_deg) > 0) and np.all(np.diff(c.u_ratio) < 0)
    assert c.to_dict()["kind"] == "LPC"


def test_drag_extended_amplitude_law_holds_only_for_small_cycles(with_drag):
    """Issue 9: with drag, small cycles follow the drag-extended amplitude law (R' = mu R
    + d2 R^2 + omega0 l1 R^3) below 1 deg; beyond, the branch is the answer.  Measured
    on H1 at T_C' = 10: within 3.1 % below 1 deg (the error grows about linearly with
    the amplitude, 0.5 % at 0.2 deg), off by 55 % near 10 deg (the issue says about
    60 %)."""
    from workbench.bifurcation.normal_form import HopfNormalForm, normal_forms

    _, nfs = normal_forms(load_design(), T_C=10.0)
    nf = [n for n in nfs if isinstance(n, HopfNormalForm)][0]
    b = with_drag.branches[0]
    assert b.hopf_u_ratio == pytest.approx(nf.crossing.u_ratio, abs=1e-12)
    a = b.arrays()
    rising = b.points[: int(np.argmax(a["theta_deg"]))]  # near this Hopf point, not the bridge's far end
    for p in rising:
        th = p.amplitude["theta_deg"]
        law = nf.amplitudes(nf.radius(np.array([p.u_ratio]), drag=True))["theta_deg"][0, 0]
        if th < 1.0:
            assert law == pytest.approx(th, rel=0.05 * max(th, 0.1))
    p10 = min(rising, key=lambda q: abs(q.amplitude["theta_deg"] - 10.0))
    law10 = nf.amplitudes(nf.radius(np.array([p10.u_ratio]), drag=True))["theta_deg"][0, 0]
    assert law10 / p10.amplitude["theta_deg"] - 1 > 0.4


def test_l2_at_the_baseline_gh_points_is_what_the_cycle_branch_shows():
    """At a GH point (l1 = 0) the small cycles satisfy mu / omega + l2 R^4 = 0, with
    R = theta amplitude / (2 |q_theta|).  Fitting the collocation branch at the GH
    point's T_C' (model without drag, cycles of 0.5-3 deg) gives l2 to within 0.5 % of
    Kuznetsov's fifth-order formula, with its sign: negative at the faster GH point
    (the fold of cycles lies toward smaller T_C', where H1 is subcritical), positive
    at the slower (toward larger T_C')."""
    from workbench.bifurcation.cycles import cycle_branches
    from workbench.bifurcation.maps import bifurcation_map
    from workbench.bifurcation.normal_form import _critical_vectors
    from workbench.model.control_law import family_gains
    from workbench.model.dynamics import reduced_model
    from workbench.model.plant import closed_loop_matrix

    d = load_design()
    m = bifurcation_map(d, codim2=True)
    gh = sorted((p for p in m.codim2 if p.kind == "GH"), key=lambda p: p.u_ratio)
    assert [np.sign(p.l2) for p in gh] == [1.0, -1.0] and [p.fold_side for p in gh] == [1.0, -1.0]
    model = reduced_model(d)
    for g in gh:
        K = family_gains(d, [g.T_C])

        def mu(u, K=K, g=g):
            lam = np.linalg.eigvals(closed_loop_matrix(model, K, np.array([u * d.U0]))[0])
            return lam[np.argmin(np.abs(lam - 1j * g.omega))].real

        dmu = (mu(g.u_ratio + 1e-6) - mu(g.u_ratio - 1e-6)) / 2e-6
        J = closed_loop_matrix(model, K, np.array([g.u_ratio * d.U0]))
        q, _ = _critical_vectors(J, np.array([g.omega]))
        (b,) = cycle_branches(d, g.T_C, drag=False, max_amplitude_deg=4,
                              hopf_filter=lambda c, g=g: abs(c.u_ratio - g.u_ratio) < 1e-6).branches
        a = b.arrays()
        A = np.radians(a["theta_deg"])
        sel = (A > np.radians(0.5)) & (A < np.radians(3.0))
        R = A[sel] / (2 * abs(q[0, 0]))
        est = -(a["u_ratio"][sel] - g.u_ratio) * dmu / (g.omega * R**4)
        assert sel.sum() >= 3
        assert np.all(np.abs(est / g.l2 - 1) < 5e-3)


def test_fold_curves_leave_each_gh_point_on_the_side_l2_gives():
    """From each GH point of the baseline the traced curve of folds of cycles starts at
    zero amplitude and moves into T_C' on the side fold_side (from l2) names."""
    from workbench.bifurcation.codim2 import fold_curves
    from workbench.bifurcation.maps import bifurcation_map

    d = load_design()
    m = bifurcation_map(d, codim2=True)
    curves = fold_curves(d, m, max_levels=4)
    assert len(curves) == 2
    for c in curves:
        k = int(np.argmin(np.abs(c.T_C - c.gh.T_C)))
        assert c.theta_deg[k] == 0.0
        others = np.delete(c.T_C, k)
        assert len(others) >= 2 and np.all(np.sign(others - c.gh.T_C) == c.gh.fold_side)


# Designs with each kind of equilibrium codim-2 point in the window U/U0 0.05-3,
# T_C' 0.2-40 (found by scanning z_GB, alpha over the presets).
CODIM2_CASES = {
    "BT": ("npsauv-baseline.toml", {"z_GB": 0.02, "alpha": 0.0}),
    "ZH": ("suboff-slow.toml", {"z_GB": 0.02, "alpha": 0.5}),
    "HH": ("suboff-high-zgb.toml", {"z_GB": 0.02, "alpha": 0.0}),
}


@pytest.mark.parametrize("kind", ["BT", "ZH", "HH"])
def test_equilibrium_codim2_points_solve_their_defining_systems(kind):
    """Each point is confirmed by the exact crossings at its T_C': BT and ZH have a real
    crossing at their U/U0 (to 1e-8), ZH and HH Hopf crossings there (one with the ZH
    frequency; two with both HH frequencies); BT is where a Hopf crossing's frequency
    goes to 0 on the real crossing.  At an HH point H has a double root in U/U0, so the
    two Hopf crossings are checked 1e-5 beside it in T_C'.  A grid half as fine finds the
    same point to 1e-9."""
    from pathlib import Path

    from workbench.bifurcation.codim2 import equilibrium_codim2_points
    from workbench.bifurcation.maps import bifurcation_map
    from workbench.linear.crossings import find_crossings

    name, over = CODIM2_CASES[kind]
    d = load_design(Path(__file__).parent.parent / "designs" / name).with_(**over)
    m = bifurcation_map(d, l1=False, u_ratio_range=(0.05, 3.0), T_C_range=(0.2, 40.0))
    pts = [p for p in equilibrium_codim2_points(d, m) if p.kind == kind]
    assert len(pts) == 1
    (p,) = pts
    coarse = [q for q in equilibrium_codim2_points(d, m, grid=(120, 240)) if q.kind == kind]
    assert len(coarse) == 1 and abs(coarse[0].u_ratio - p.u_ratio) < 1e-9 and abs(coarse[0].T_C - p.T_C) < 1e-9
    cs = find_crossings(d, p.T_C, u_ratio_range=(0.05, 3.0))
    real = [c.u_ratio for c in cs.crossings if c.kind != "hopf"]
    hopf = [(c.u_ratio, c.omega) for c in cs.crossings if c.kind == "hopf"]
    if kind in ("BT", "ZH"):
        assert min(abs(u - p.u_ratio) for u in real) < 1e-8
    if kind == "ZH":
        assert min(abs(u - p.u_ratio) + abs(w - p.omega) for u, w in hopf) < 1e-7
    if kind == "HH":  # at T_C'(HH) itself H has a double root in u: look just beside it
        for T in (p.T_C * (1 - 1e-5), p.T_C * (1 + 1e-5)):
            hs = [(c.u_ratio, c.omega) for c in find_crossings(d, T, u_ratio_range=(0.05, 3.0)).crossings
                  if c.kind == "hopf" and abs(c.u_ratio - p.u_ratio) < 1e-3]
            for w0 in (p.omega, p.omega2):
                assert min(abs(w - w0) for u, w in hs) < 1e-3 * w0
    if kind == "BT":  # just off the point the Hopf pair is slow and beside the real crossing
        near = []
        for T in (p.T_C * (1 - 1e-3), p.T_C * (1 + 1e-3)):
            hs = [c for c in find_crossings(d, T, u_ratio_range=(0.05, 3.0)).crossings if c.kind == "hopf"]
            near += [c for c in hs if abs(c.u_ratio - p.u_ratio) < 1e-2]
        assert near and min(c.omega for c in near) < 0.05
    assert p.to_dict()["kind"] == kind and p.text().startswith(kind)


def test_the_baseline_has_no_bt_zh_or_hh_point_in_its_window():
    """The SUBOFF baseline's map: GH points only (its Hopf curves meet neither the real
    crossing nor each other inside U/U0 0.05-2, T_C' 0.5-30)."""
    from workbench.bifurcation.maps import bifurcation_map

    m = bifurcation_map(load_design(), codim2=True)
    assert sorted(p.kind for p in m.codim2) == ["GH", "GH"]


def test_branches_in_t_c_and_in_u_meet_at_the_same_cycles():
    """Continuation in T_C' at U/U0 = 0.515 and in U/U0 at T_C' = 10 (no drag) pass
    through the same two cycles at (0.515, 10): pitch amplitude to 1e-5 relative,
    period to 1e-9, the same stability.  The Hopf point along T_C' is H = 0 to 1e-13."""
    from workbench.bifurcation.cycles import cycle_branches, cycle_branches_in_T_C

    d = load_design()
    u = 0.515
    cbT = cycle_branches_in_T_C(d, u, drag=False)
    (bT,) = cbT.branches
    assert bT.end == "amplitude_limit" and [k for k, _ in bT.special] == ["LPC"]
    cbU = cycle_branches(d, 10.0, drag=False)
    bU = min(cbU.branches, key=lambda b: abs(b.hopf_u_ratio - 0.5088))
    a, b = bU.at(u), bT.at(10.0)
    assert len(a) == len(b) == 2
    for p, q in zip(a, b, strict=True):
        assert q.amplitude["theta_deg"] == pytest.approx(p.amplitude["theta_deg"], rel=1e-5)
        assert q.period == pytest.approx(p.period, rel=1e-9)
        assert q.stable == p.stable and q.T_C == pytest.approx(10.0, abs=1e-12)
    js = cbT.to_dict()
    assert js["parameter"] == "T_C" and js["u_ratio"] == u and "T_C" in js["branches"][0]["points"][0]


class BTHomoclinic:
    """x' = y, y' = b1 + b2 y + x^2 - x y (the Bogdanov-Takens normal form) at b1 = -1,
    shifted so that the focus (x = -1) is at the origin: xi = x + 1; parameter b2.
    Hopf at b2 = -1 (omega = sqrt 2); the cycles grow until they touch the saddle at
    xi = 2 (a homoclinic orbit)."""

    n = 2

    def f(self, X, p):
        xi, y = X
        return np.stack([y, xi * xi - 2 * xi + (p + 1) * y - xi * y])

    def jac(self, X, p):
        xi, y = X
        J = np.zeros((X.shape[1], 2, 2))
        J[:, 0, 1] = 1.0
        J[:, 1, 0] = 2 * xi - 2 - y
        J[:, 1, 1] = p + 1 - xi
        return J

    def dfdp(self, X, p):
        return np.stack([np.zeros_like(X[1]), X[1]])


def test_branch_ends_at_a_homoclinic_approach():
    """The branch ends because its period grows without bound, says so, and its last
    orbit passes within 1e-6 of the saddle while the parameter has stopped moving
    (the last five orbits within 1e-6): a homoclinic orbit, at b2 = -0.7434 (the BT
    asymptotics give -5/7 = -0.714 near b1 = 0)."""
    run = continue_from_hopf(BTHomoclinic(), -1.0, np.sqrt(2), scale=np.ones(2), p_range=(-3.0, 3.0),
                             settings=ContinuationSettings(ntst=40, max_steps=600, ds_max=0.2))
    assert run.end.startswith("period_growth") and run.end.endswith("a homoclinic approach")
    ps = np.array([o.p for o in run.orbits[-5:]])
    assert np.ptp(ps) < 1e-6 and ps[-1] == pytest.approx(-0.7434, abs=2e-4)
    X = run.orbits[-1].sample(4000)
    assert np.min(np.hypot(X[0] - 2.0, X[1])) < 1e-6
    assert run.orbits[-1].T > 25 * 2 * np.pi / np.sqrt(2)


def test_a_slow_mode_whose_period_grows_as_the_speed_moves_is_no_homoclinic_approach():
    """The NPS AUV with cross-flow drag at T_C' 15.19: the branch from the Hopf point at
    U/U0 0.9989 (the slow pair) grows its period past 25 times the Hopf period (to 1.5e5
    s) while U/U0 falls from 0.99 to 0.61, 0.18 of it while the period doubled.  That is
    the slow depth mode's cycle lengthening, not a homoclinic orbit (whose parameter
    would stand still): the end says so, where it used to say "a homoclinic approach"."""
    from workbench.bifurcation.atlas_scan import _hopf_points, _scan_branch
    from workbench.model.design import load_design

    d = load_design("designs/npsauv-baseline.toml")
    hopf = _hopf_points(d, 15.1949)
    h = min(hopf, key=lambda c: abs(c[0] - 0.9989))
    _, _, rec = _scan_branch(d, 15.1949, h, True, 60.0, others=tuple(c[0] for c in hopf))
    assert rec["end"].startswith("period_growth") and rec["end"].endswith("no homoclinic approach")
    assert rec["last_period"] > 25 * 2 * np.pi / h[1] and rec["last_u_ratio"] < 0.7


def test_period_growth_end_tells_settled_parameters_from_moving_ones():
    """The rule itself: settled (within SETTLED, relative, since the period was half as
    long) is a homoclinic approach, for one parameter or two; one that still moves is
    not; with fewer than three points since then, the last three are compared."""
    from workbench.numerics.continuation import SETTLED, period_growth_end

    T = np.array([10.0, 20.0, 40.0, 60.0, 80.0])
    still = np.array([[0.3], [0.5], [0.7000001], [0.7], [0.7]])
    assert period_growth_end(still, T, 25.0).endswith(": a homoclinic approach")
    assert "at 0.7 " in period_growth_end(still, T, 25.0)
    two = np.column_stack([still[:, 0], [1.0, 2.0, 3.0, 3.0 + 2 * SETTLED * 3, 3.0]])
    assert period_growth_end(two, T, 25.0).endswith("no homoclinic approach")
    assert period_growth_end(two[:, :1], T, 25.0).endswith(": a homoclinic approach")
    jump = np.array([[0.1], [0.2], [0.3]])  # the period jumped: the last three points, which moved
    assert period_growth_end(jump, np.array([1.0, 2.0, 100.0]), 25.0).endswith("no homoclinic approach")


@pytest.mark.parametrize("ncol", [2, 4, 6])
def test_lagrange_basis_is_exact_for_polynomials_of_its_degree(ncol):
    """The basis on ncol + 1 equidistant nodes reproduces any polynomial of degree ncol
    and its derivative to rounding, at random points and at the nodes themselves."""
    from workbench.numerics.collocation import _lagrange

    rng = np.random.default_rng(ncol)
    nodes = np.linspace(0.0, 1.0, ncol + 1)
    p = np.polynomial.Polynomial(rng.normal(size=ncol + 1))
    z = np.concatenate([rng.uniform(size=50), nodes])
    L, dL = _lagrange(nodes, z)
    assert np.max(np.abs(L @ p(nodes) - p(z))) < 1e-12
    assert np.max(np.abs(dL @ p(nodes) - p.deriv()(z))) < 1e-10
    assert np.allclose(L[50:], np.eye(ncol + 1), atol=0)


def test_the_fold_pair_at_one_is_no_neimark_sacker_point():
    """suboff-slow (with drag): the branch from the Hopf point at U/U0 0.982 turns at its
    fold at 0.61097.  Beside it the trivial multiplier and the fold's own came out as a
    pair 1.000002 +- 4e-6 i, and the one not taken for the trivial one crossing the
    circle was reported as a Neimark-Sacker point at 0.61122.  The cluster at 1 is now
    left out of the NS and PD test (as on the fold curves); a genuine pair still counts.
    (The branch used to list the fold twice: it passed through the Hopf point of a
    secondary equilibrium and came back along itself; it now ends there.)"""
    from workbench.bifurcation.cycles import cycle_branches
    from workbench.model.design import load_design
    from workbench.numerics.continuation import _crossing_kind

    cb = cycle_branches(load_design("designs/suboff-slow.toml"))
    b = min(cb.branches, key=lambda x: abs(x.hopf_u_ratio - 0.982))
    assert [k for k, _ in b.special] == ["LPC"] and b.special[0][1].u_ratio == pytest.approx(0.61097, abs=1e-5)
    before = np.array([0.999992, 1.000006, 0.519456, 0.005556], dtype=complex)
    after = np.array([1.000002 + 4e-6j, 1.000002 - 4e-6j, 0.538491, 0.005481])
    assert _crossing_kind(before[1:], after[1:]) is None
    ns_in = np.array([1.0, 0.98 * np.exp(0.5j), 0.98 * np.exp(-0.5j), 0.1])
    ns_out = np.array([1.0, 1.02 * np.exp(0.5j), 1.02 * np.exp(-0.5j), 0.1])
    assert _crossing_kind(ns_in[1:], ns_out[1:]) == "NS"
    assert _crossing_kind(np.array([-0.97, 0.5]), np.array([-1.03, 0.5])) == "PD"


def test_a_dip_of_the_amplitude_at_a_fold_is_no_approach_to_a_hopf_point():
    """The Bautin normal form with b2 = 0.1: fold of cycles at b1 = -0.0025, r^2 = 0.05,
    so close to the Hopf point b1 = 0 that the equilibrium's pair (b1 +- i) is on the
    axis to 0.25 % of its frequency at the fold too.  Two orbits shrinking toward the
    Hopf point, taken in reverse order of the branch, point at it: `approach_end` finds
    the equilibrium x = 0 and the Hopf point b1 = 0 to 1e-10.  Two orbits on either side
    of the fold, where the amplitude changes while b1 stands still, point nowhere near
    it: None, so a branch passing a fold of small cycles is not ended there."""
    from workbench.numerics.collapse import approach_end

    b2 = 0.1
    run = continue_from_hopf(Bautin(b2), 0.0, 1.0, scale=np.ones(2), p_range=(-2.0, 1.0),
                             settings=ContinuationSettings(ntst=40, max_steps=300),
                             stop_amplitude=lambda o: o.half_swing(64)[0] > 1.5)
    amps = [float(np.max(o.half_swing(64))) for o in run.orbits]
    found = approach_end(Bautin(b2), [run.orbits[3], run.orbits[2]], [amps[3], amps[2]], np.ones(2))
    assert found is not None
    x, p, omega = found
    assert np.max(np.abs(x)) < 1e-10 and abs(p) < 1e-10 and omega == pytest.approx(1.0, abs=1e-10)
    (fold,) = [sp for sp in run.special if sp.kind == "LPC"]
    k = fold.index  # the fold lies after orbit k
    assert fold.orbit.p == pytest.approx(-b2**2 / 4, abs=1e-7)
    pair = [k + 1, k] if amps[k + 1] > amps[k] else [k, k + 1]
    assert approach_end(Bautin(b2), [run.orbits[i] for i in pair], [amps[i] for i in pair], np.ones(2)) is None


def test_suboff_slow_branches_end_where_their_cycles_shrink_onto_the_secondary_equilibria():
    """suboff-slow at its T_C' 4.75, with drag: the branches of the Hopf points at U/U0
    0.5028 and 0.9820 grow, then shrink onto the two secondary equilibria of the
    pitchfork (trim +-2 deg, depth offset +-320 m) at their Hopf points near U/U0 0.621.
    They used to pass through zero amplitude there and come back along themselves: the
    first "returned to the starting Hopf point" with 279 cycles, the second listed its
    fold at 0.610970 twice.  Now each ends there, names the equilibrium and lists its
    fold once, and the third branch (from 1.0027) is kept.  Checked without the
    continuation's code: the equilibrium solved by scipy at U/U0 1e-5 either side of
    each Hopf point, with a finite-difference Jacobian, has its pair's real part
    changing sign, at the frequency the end gives."""
    from scipy.optimize import fsolve

    from workbench.bifurcation.cycles import cycle_branches

    d = load_design("designs/suboff-slow.toml")
    cb = cycle_branches(d, 4.75, drag=True)
    assert [round(b.hopf_u_ratio, 4) for b in cb.branches] == [0.5028, 0.9820, 1.0027]
    F = dive_plane_field(d, T_C=4.75, drag=True)
    depths = []
    for b in cb.branches[:2]:
        assert b.end.startswith("hopf: the cycle shrinks onto the equilibrium at pitch ")
        eq = b.to_dict()["end_equilibrium"]
        x, u, omega = np.array(eq["x"]), eq["u_ratio"], eq["omega"]
        assert 0.62 < u < 0.622 and abs(b.points[-1].u_ratio - u) < 1e-3
        kinds = [(k, round(p.u_ratio, 6)) for k, p in b.special]
        assert len(kinds) == len(set(kinds))
        depths.append(x[3])
        real = []
        for du in (-1e-5, 1e-5):
            xe = fsolve(lambda v, uu=u + du: F.f(v[:, None], uu)[:, 0], x, xtol=1e-10)
            assert np.max(np.abs(F.f(xe[:, None], u + du))) < 1e-12
            J = np.column_stack([(F.f((xe + h * e)[:, None], u + du)[:, 0] - F.f((xe - h * e)[:, None], u + du)[:, 0])
                                 / (2 * h) for e, h in zip(np.eye(4), 1e-7 * np.maximum(1.0, np.abs(xe)), strict=True)])
            ev = np.linalg.eigvals(J)
            lam = ev[np.argmin(np.abs(ev - 1j * omega))]
            assert abs(lam.imag - omega) < 1e-4 * omega
            real.append(lam.real)
        assert real[0] * real[1] < 0
    assert depths[0] * depths[1] < 0 and 300 < abs(depths[0]) < 340 and 300 < abs(depths[1]) < 340
    assert cb.branches[0].points[-1].u_ratio > 0.62 and len(cb.branches[0].points) < 200


def test_a_branch_that_leaves_its_hopf_point_slowly_has_not_returned_to_it():
    """suboff-slow's map row at T_C' 30: beside the Hopf point at U/U0 0.31690 the slow
    depth mode's eigenvalue is 1e-8 1/s, and the branch's first cycles grow slowly while
    U/U0 barely moves.  The end "returned to the starting Hopf point" (a cycle no larger
    than twice the first, within 1e-3 of the start) was taken after four cycles, before
    the branch had left; the atlas's scan then had nothing from that Hopf point.  A
    branch has returned only once it has grown (to 5 times its first cycle): here the
    cycles grow on every step."""
    from workbench.bifurcation.atlas_scan import _hopf_points
    from workbench.bifurcation.cycles import _state_scale
    from workbench.model.loop import family_member

    d = load_design("designs/suboff-slow.toml")
    hopf = _hopf_points(d, 30.0)
    h = min(hopf, key=lambda c: abs(c[0] - 0.3169))
    F = dive_plane_field(family_member(d, 30.0), drag=False)
    scale = _state_scale(d, h[1], F.n)
    assert abs(np.linalg.eigvals(F.jac(np.zeros((4, 1)), h[0])[0]).real).min() < 1e-7
    run = continue_from_hopf(F, h[0], h[1], scale=scale, p_range=d.u_ratio_range,
                             settings=ContinuationSettings(max_steps=20, ntst=16, ds_max=0.3),
                             other_hopf=tuple(c[0] for c in hopf if c is not h))
    amps = np.array([np.max(o.half_swing(64) / scale) for o in run.orbits])
    assert run.end == "max_steps" and len(run.orbits) == 20
    assert np.all(np.diff(amps) > 0) and amps[-1] > 2 * amps[0]


def test_beside_the_zh_point_level_flights_branches_reach_the_secondary_equilibria_not_each_other():
    """suboff-slow without drag, beside its ZH point (U/U0 0.6385, T_C' 3.536).  Below it
    (T_C' 3.52) the branch of the Hopf point at U/U0 0.642 is a bridge to level flight's
    other Hopf point, at 0.930.  Above it (T_C' 3.55) the secondary equilibria exist and
    have Hopf points beside the pitchfork: both branches of level flight (from 0.635 and
    0.934) end on them, one on each (depth offsets of opposite sign, U/U0 0.6385), as the
    unfolding has it.  The branch from 0.934 used to be ended as a bridge to level
    flight's Hopf point at 0.635, 0.0036 from where its cycle shrinks (within the
    bridge's reach of 0.01): its cycle circles the secondary equilibrium, not level
    flight."""
    from workbench.bifurcation.cycles import cycle_branches

    d = load_design("designs/suboff-slow.toml")
    below = cycle_branches(d, 3.52, drag=False).branches
    b = min(below, key=lambda x: abs(x.hopf_u_ratio - 0.642))
    assert b.end.startswith("hopf: the branch returns to level flight at its Hopf point U/U0 = 0.93")
    above = [b for b in cycle_branches(d, 3.55, drag=False).branches if b.hopf_u_ratio < 0.95]
    assert len(above) == 2
    eqs = [b.end_equilibrium for b in above]
    assert all(e is not None and abs(e["u_ratio"] - 0.6385) < 2e-4 for e in eqs)
    assert eqs[0]["x"][3] * eqs[1]["x"][3] < 0
