"""The disturbance a boat survives (issue 9): the ensemble integrator against DOP853,
and the threshold against single reference simulations on either side of it."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.model.design import load_design
from workbench.model.vectorfield import dive_plane_field
from workbench.numerics.ensemble import integrate_ensemble
from workbench.timedomain.simulate import simulate


def test_ensemble_equals_dop853():
    """RK4 at the step stable_step chooses, against DOP853 (rtol 1e-9), 100 s after the
    standard 0.03 m/s heave disturbance: to 1e-3 of the motion's size."""
    d = load_design()
    F = dive_plane_field(d)
    u = np.array([0.5, 0.9, 1.04])
    X0 = np.zeros((4, 3))
    X0[1] = 0.03
    r = integrate_ensemble(F, X0, u, 100.0)
    from scipy.integrate import solve_ivp

    from workbench.model.nonlinear import closed_loop

    for k, ui in enumerate(u):
        cl = closed_loop(d, ui)
        s = solve_ivp(cl.rhs, (0, 100.0), X0[:, k], method="DOP853", rtol=1e-10, atol=1e-13,
                      dense_output=True)
        size = np.abs(s.sol(np.linspace(0, 100, 400))).max(axis=1)
        assert np.all(np.abs(r.x_end[:, k] - s.y[:, -1]) <= 1e-3 * size), (ui, r.x_end[:, k], s.y[:, -1])


def test_departures_end_cleanly_and_separately():
    d = load_design()
    F = dive_plane_field(d)
    X0 = np.zeros((4, 2))
    X0[1] = [0.03, 6.0]  # the second one throws the boat past 90 deg
    r = integrate_ensemble(F, X0, np.array([0.9, 0.9]), 300.0)
    assert list(r.departed) == [False, True] and np.isfinite(r.t_departed[1])
    assert np.isinf(r.t_departed[0])


@pytest.fixture(scope="module")
def near_h2():
    from workbench.timedomain.tolerance import disturbance_tolerance

    return disturbance_tolerance(load_design(), u_ratios=[0.9836])


def test_pitch_threshold_agrees_with_single_simulations(near_h2):
    """At U/U0 = 0.9836 (below the subcritical H2 point 1.0478) a pitch disturbance a
    little below the threshold is rejected by the reference integrator, one a little
    above it is not; and the unstable cycle there is larger than zero (it bounds the
    basin)."""
    (p,) = near_h2.points
    assert p.theta_deg is not None and 30 < p.theta_deg < 60
    d = load_design()
    below = simulate(d, p.u_ratio, x0=[np.radians(p.theta_deg * 0.95), 0, 0, 0], duration=8000.0,
                     max_extend=1.0)
    above = simulate(d, p.u_ratio, x0=[np.radians(p.theta_deg * 1.05), 0, 0, 0], duration=8000.0,
                     max_extend=1.0)
    assert below.outcome == "converged"
    assert above.outcome in ("departed", "limit_cycle", "not_settled")
    assert p.unstable_cycle_theta_deg is not None and p.unstable_cycle_theta_deg > 0


def test_tolerance_cli_json_contract(cli, tmp_path):
    import json

    out = tmp_path / "t.json"
    r = cli("tolerance", "--speeds", "1", "--duration", "300", "--json", out)
    assert r.code == 0, r.err
    d = json.loads(out.read_text())
    assert set(d) >= {"design", "T_C", "points"}
    assert set(d["points"][0]) >= {"u_ratio", "theta_deg", "w", "unstable_cycle_theta_deg"}


def test_dynamic_loss_cells_are_stable_and_really_not_rejected():
    """Fig. 14 with 0.1x plane effectiveness: every cell marked lost is linearly stable
    (direct eigenvalue test), and a reference DOP853 run of the 0.03 m/s disturbance
    there does not converge; a cell marked rejected converges."""
    from workbench.model.control_law import family_gains
    from workbench.model.dynamics import reduced_model
    from workbench.model.plant import closed_loop_matrix
    from workbench.timedomain.loss import dynamic_loss

    # Fig. 14's window (the README's command), where the lost cells are
    d = load_design(None, ["plane_scale=0.1", "map.u_ratio=[0.98,1.01]", "map.T_C=[18.0,30.0]"])
    L = dynamic_loss(d, n_u=12, n_T=6)
    it, iu = np.nonzero(L.lost)
    assert len(it) >= 1
    m = reduced_model(d)
    for i, j in zip(it, iu, strict=True):
        K = family_gains(d, [L.T_C[i]])[0]
        assert np.max(np.linalg.eigvals(closed_loop_matrix(m, K, L.u_ratio[j] * d.U0)).real) < 0
    i, j = it[-1], iu[-1]
    r = simulate(d, L.u_ratio[j], T_C=L.T_C[i], duration=2000.0, max_extend=1.0)
    assert r.outcome != "converged"
    ok_i, ok_j = [x[0] for x in np.nonzero(L.status == 1)]
    r = simulate(d, L.u_ratio[ok_j], T_C=L.T_C[ok_i], duration=2000.0, max_extend=1.0)
    assert r.outcome == "converged"


def test_tolerance_speeds_include_U0_and_cluster_toward_both_ends():
    """Issue 19 item 2: the default grid ended at U/U0 0.9836 (12 speeds), never reaching
    U0 nor the last 2.5 % before the boundary at 1.0478."""
    from workbench.timedomain.tolerance import tolerance_speeds

    a, b = 0.2128, 1.0478
    u = tolerance_speeds([(a, b)], 12)
    assert 1.0 in u and np.all((u > a) & (u < b)) and len(u) == 13
    uniform = (b - a) / 13
    assert u[0] - a < 0.3 * uniform and b - u[-1] < 0.3 * uniform
    assert u[-1] > 1.0478 * 0.975  # inside the last 2.5 %
    # two ranges share the points by length, and U0 is added only where it is stable
    u2 = tolerance_speeds([(0.2, 0.4), (0.6, 0.9)], 10)
    assert 1.0 not in u2 and np.sum(u2 < 0.5) == 4 and np.sum(u2 > 0.5) == 6


def test_tolerance_is_zero_at_the_crossings_and_says_where_its_smallest_is(cli, tmp_path):
    """Issue 19 items 1-2: each end of the stable range that is a crossing carries the
    exact value 0; the smallest over the simulated speeds says where, over which speeds
    and what it is at U0; the text says how long the runs really were."""
    import json

    out = tmp_path / "t.json"
    r = cli("tolerance", "--speeds", "2", "--duration", "300", "--json", out)
    assert r.code == 0, r.err
    d = json.loads(out.read_text())
    ends = [p for p in d["points"] if p["at_boundary"]]
    assert [round(p["u_ratio"], 4) for p in ends] == [0.2128, 1.0478]
    assert all(p["theta_deg"] == 0.0 and p["w"] == 0.0 for p in ends)
    s = d["smallest"]
    assert s["U0_sampled"] and s["n_speeds"] == 3 and s["boundaries"] == [p["u_ratio"] for p in ends]
    assert s["over_u_ratio"][0] > 0.2128 and s["over_u_ratio"][1] < 1.0478
    assert "at U0" in r.out and "U/U0" in r.out.splitlines()[-1]
    assert d["requested_duration"] == 300.0
    if d["duration"] != 300.0:
        assert "300 s asked" in r.out


def test_compare_tolerance_includes_U0_and_the_ends(monkeypatch):
    """Issue 19 item 1: compare --tolerance sampled U/U0 0.38, 0.55, 0.71, 0.88 only."""
    from workbench.synthesis import compare as cmp

    monkeypatch.setattr(cmp, "COMPARE_TOLERANCE_SPEEDS", 2)
    c = cmp.compare([load_design()], tolerance=True, levels=20)
    t = c.summaries[0].tolerance
    assert t["U0_sampled"] and t["at_U0_theta_deg"] is not None
    assert t["boundaries"] and min(t["speeds"]) < 0.25 and max(t["speeds"]) > 1.04
    assert "at U0" in c.text()
