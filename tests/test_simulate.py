"""Simulation against the normal-form predictions and the periodic-orbit solver."""

from __future__ import annotations

import json

import numpy as np
import pytest

from workbench.bifurcation.normal_form import normal_forms
from workbench.model.design import load_design
from workbench.timedomain.simulate import simulate

from shooting import orbit_branch, periodic_orbit


@pytest.fixture(scope="module")
def supercritical():
    """The low-speed Hopf point of the baseline at T_C' = 10 (curve H1): supercritical."""
    d = load_design(None, ["T_C=10"])
    cs, nfs = normal_forms(d)
    nf = [n for n in nfs if hasattr(n, "l1")][0]
    assert nf.criticality == "supercritical" and nf.criticality_with_drag == "supercritical"
    return d, cs, nf


@pytest.fixture(scope="module")
def subcritical():
    """The Hopf point just above U0 at T_C' = 4.75 (curve H2): subcritical."""
    d = load_design()
    cs, nfs = normal_forms(d)
    nf = [n for n in nfs if hasattr(n, "l1")][0]
    assert nf.criticality == "subcritical" and 1.0 < nf.crossing.u_ratio < 1.1
    return d, cs, nf


def _start_on_cycle(nf, R):
    return 2 * R * np.real(nf.q)


def test_supercritical_cycle_matches_drag_extended_prediction(supercritical):
    d, cs, nf = supercritical
    u = nf.crossing.u_ratio + 0.005
    R = float(nf.radius(u, drag=True)[0])
    sim = simulate(d, u, K=cs.K, x0=_start_on_cycle(nf, R), duration=3000)
    assert sim.outcome == "limit_cycle"
    predicted = nf.amplitudes(R)
    assert sim.amplitude["theta_deg"] == pytest.approx(predicted["theta_deg"], rel=0.2)
    assert sim.amplitude["w"] == pytest.approx(predicted["w"], rel=0.2)
    assert sim.period == pytest.approx(nf.period, rel=0.05)
    # the paper's sqrt law (no drag term) is wrong here by more than 5x: drag dominates
    paper = nf.amplitudes(nf.radius(u, drag=False)[0])["theta_deg"]
    assert paper > 5 * sim.amplitude["theta_deg"]


def test_without_drag_the_papers_sqrt_law_holds(supercritical):
    d, cs, nf = supercritical
    u = nf.crossing.u_ratio + 0.002
    R = float(nf.radius(u, drag=False)[0])
    sim = simulate(d, u, K=cs.K, x0=_start_on_cycle(nf, R), duration=4000, drag=False)
    assert sim.outcome == "limit_cycle"
    assert sim.amplitude["theta_deg"] == pytest.approx(nf.amplitudes(R)["theta_deg"], rel=0.2)
    assert sim.period == pytest.approx(nf.period, rel=0.05)


def test_periodic_orbit_solver_agrees_with_simulation(supercritical):
    d, cs, nf = supercritical
    u = nf.crossing.u_ratio + 0.01
    (orb,) = orbit_branch(d, nf, [u], K=cs.K)
    assert orb.converged and orb.stable
    R = float(nf.radius(u, drag=True)[0])
    sim = simulate(d, u, K=cs.K, x0=_start_on_cycle(nf, R), duration=3000)
    assert orb.amplitude["theta_deg"] == pytest.approx(sim.amplitude["theta_deg"], rel=0.02)
    assert orb.amplitude["z"] == pytest.approx(sim.amplitude["z"], rel=0.02)
    assert orb.period == pytest.approx(sim.period, rel=0.02)
    # Floquet: the trivial multiplier is 1, the others inside the unit circle
    assert abs(orb.multipliers[0] - 1) < 1e-2 and max(abs(m) for m in orb.multipliers[1:]) < 1


def test_subcritical_capture(subcritical):
    """Below U_C the level flight is stable: a small disturbance decays, a large one
    leaves; the unstable cycle from the orbit solver separates the two."""
    d, cs, nf = subcritical
    u = nf.crossing.u_ratio - 0.003
    assert simulate(d, u, K=cs.K, duration=2000).outcome == "converged"  # the paper's 0.03 m/s
    (orb,) = orbit_branch(d, nf, [u], K=cs.K, branch="unstable")
    assert orb.converged and not orb.stable
    x_orb = np.array(orb.x0)
    inside = simulate(d, u, K=cs.K, x0=0.8 * x_orb, duration=2500)
    outside = simulate(d, u, K=cs.K, x0=1.2 * x_orb, duration=2500)
    assert inside.outcome == "converged"
    assert outside.outcome == "departed"


def test_unstable_cycle_matches_prediction(subcritical):
    d, cs, nf = subcritical
    u = nf.crossing.u_ratio - 0.001
    (orb,) = orbit_branch(d, nf, [u], K=cs.K, branch="unstable")
    predicted = nf.amplitudes(nf.radius(u, drag=True)[1])["theta_deg"]
    assert orb.amplitude["theta_deg"] == pytest.approx(predicted, rel=0.2)


@pytest.mark.parametrize("u, T_C, outcome", [(1.0, 4.75, "converged"), (0.52, 10.0, "limit_cycle"),
                                             (1.5, 4.75, "departed"), (2.0, 30.0, "departed")])
def test_outcomes_are_classified(u, T_C, outcome):
    r = simulate(load_design(), u, T_C=T_C, duration=2000)
    assert r.outcome == outcome
    if outcome == "departed":
        assert r.departure and r.period is None
    if outcome == "limit_cycle":
        assert r.period == pytest.approx(24.9, rel=0.02)


def test_depth_limit_ends_a_run_cleanly():
    r = simulate(load_design(), 1.2, depth_limit=0.5, duration=2000)
    assert r.outcome == "departed" and "|z| reached 0.5 m" in r.departure
    assert np.max(np.abs(r.x[3])) <= 0.5 + 1e-6 and r.t_end < 2000


def test_converged_judged_by_envelope_not_by_reaching_zero():
    """At U = 0.5 U0 a real eigenvalue of about -6e-4 1/s (time constant ~30 min) lives
    beside the oscillatory pair: the oscillation dies out while z is still far from 0."""
    r = simulate(load_design(), 0.5, duration=2000)
    assert r.outcome == "converged"
    z_end = abs(r.x[3, -1])
    assert z_end > 0.1 * np.max(np.abs(r.x[3]))  # the depth mode has not decayed


def test_simulate_cli_json_contract(cli, tmp_path):
    out, fig = tmp_path / "s.json", tmp_path / "s.png"
    r = cli("simulate", "--u-ratio", "0.52", "--tc", "10", "--json", out, "-o", fig)
    assert r.code == 0 and fig.stat().st_size > 10_000
    d = json.loads(out.read_text())
    assert set(d) >= {"design", "outcome", "period", "amplitude", "t_end"}
    assert d["outcome"] == "limit_cycle" and set(d["amplitude"]) >= {"theta_deg", "w", "z"}


@pytest.mark.parametrize("args, message", [
    (["simulate", "--u-ratio", "0"], "--u-ratio must be a finite number > 0"),  # (--u-ratio defaults to 1)
    (["simulate", "--u-ratio", "1", "--disturbance", "v=1"], "STATE one of theta"),
    (["simulate", "--u-ratio", "1", "--disturbance", "theta=2"], "|theta| < pi/2"),
    (["simulate", "--u-ratio", "1", "--duration", "-5"], "--duration must be a finite number > 0"),
])
def test_simulate_bad_input(cli, args, message):
    r = cli(*args)
    assert r.code == 2 and message in r.err and r.err.count("\n") == 1


def test_crossings_json_carries_normal_forms(cli):
    d = cli("crossings", "--json", "-").json()
    hopf = [c for c in d["crossings"] if c["kind"] == "hopf"]
    assert hopf and all(c["l1"] is not None and c["d2"] is not None for c in hopf)
    assert all(c["criticality"] in ("supercritical", "subcritical") for c in d["crossings"])
    assert all("K_paper" in c for c in hopf)


def test_map_json_carries_l1(cli):
    d = cli("map", "--set", "map.levels=30", "--json", "-").json()
    for b in d["boundaries"]:
        if b["kind"] == "hopf":
            assert all(p["l1"] is not None for p in b["points"])


def test_periodic_orbit_rejects_collapse(supercritical):
    """Started below the Hopf point (stable equilibrium, no small cycle) the solver
    must report failure, not the equilibrium as an 'orbit'."""
    d, cs, nf = supercritical
    u = nf.crossing.u_ratio - 0.01
    guess = _start_on_cycle(nf, 0.05)
    guess[2] = 0.0
    orb = periodic_orbit(d, u, guess, nf.period, K=cs.K)
    assert not orb.converged


def test_drag_changes_the_criticality_the_paper_would_report():
    """With plane effectiveness 0.1x (Section 5.2) the H1 branch near U0 has l1 > 0: the
    paper would call it subcritical (no small stable cycle past the crossing).  The
    cross-flow drag term d2 < 0 makes the small cycle stable, and simulation finds it
    with the drag-extended amplitude."""
    d = load_design(None, ["plane_scale=0.1", "T_C=10"])
    cs, nfs = normal_forms(d)
    nf = [n for n in nfs if hasattr(n, "l1") and abs(n.crossing.u_ratio - 0.976) < 5e-3][0]
    assert nf.criticality == "subcritical" and nf.criticality_with_drag == "supercritical"
    u = nf.crossing.u_ratio + np.sign(nf.crossing.transversality) * 0.003  # unstable side
    assert np.isnan(nf.radius(u, drag=False)[0])  # the paper: no stable small cycle
    R = float(nf.radius(u, drag=True)[0])
    sim = simulate(d, u, K=cs.K, x0=_start_on_cycle(nf, R), duration=3000)
    assert sim.outcome == "limit_cycle"
    assert sim.amplitude["theta_deg"] == pytest.approx(nf.amplitudes(R)["theta_deg"], rel=0.2)
    assert sim.amplitude["theta_deg"] < 2.0  # a small cycle, not a jump to large amplitude


def test_verify_writes_the_papers_tables_and_figures(cli, tmp_path):
    r = cli("verify", "--quick", "-o", tmp_path, "--json", tmp_path / "v.json")
    assert r.code == 0
    names = {p.name for p in tmp_path.iterdir()}
    assert {"tables.json", "amplitude.json", "rootlocus.json", "l1.json", "tables.txt",
            "l1.png", "amplitude.png", "rootlocus.png", "v.json"} <= names
    t = json.loads((tmp_path / "tables.json").read_text())
    assert [row["label"] for row in t["table1"]] == list("abcde")
    d = next(row for row in t["table1"] if row["label"] == "d")
    # point d (1.03 U0) is stable and oscillates with the predicted period
    assert d["outcome"] == "converged"
    assert d["measured_period"] == pytest.approx(d["predicted_period"], rel=0.05)
    assert all(row["eigenvalues"] for row in t["table2"])
    rl = json.loads((tmp_path / "rootlocus.json").read_text())
    assert rl["break_points"]  # Fig. 6: a complex pair turns real along U
    amp = json.loads((tmp_path / "amplitude.json").read_text())
    assert amp["equilibria"] and amp["predictions"]["with_drag"]["u_ratio"]


def test_verify_table2_measures_at_the_bifurcation_and_prints_T_prime(cli, tmp_path):
    """Issue 19 items 5 and 9: Table 2's measured T' is its own run at the bifurcation's
    speed (was Table 1's run, so a pitchfork row showed a period), and the text prints
    T' as the report does, never "NA s"."""
    r = cli("verify", "--quick", "-o", tmp_path)
    assert r.code == 0
    t = json.loads((tmp_path / "tables.json").read_text())
    t1 = {row["label"]: row for row in t["table1"]}
    for row in t["table2"]:
        if "pitchfork" in row["outcome"]:
            assert row["measured_period"] is None and row["measured_period_nd"] is None
        elif row["measured_period"] is not None:  # the near-critical oscillation's period
            assert row["measured_period"] == pytest.approx(row["predicted_period"], rel=0.05)
    hopf = [row for row in t["table2"] if "Hopf" in row["outcome"] and row["measured_period"]]
    assert hopf and any(row["measured_period"] != t1[row["label"]]["measured_period"] for row in hopf)
    assert "NA s" not in r.out and " s, predicted" not in r.out and "T' measured" in r.out
    listed = r.out.strip().splitlines()[-1]
    written = sorted(p.name for p in tmp_path.iterdir())
    assert all(name in listed for name in written), (listed, written)


def test_verify_needs_an_existing_folder(cli, tmp_path):
    r = cli("verify", "-o", tmp_path / "nope")
    assert r.code == 2 and "folder does not exist" in r.err


def test_immediate_departure_is_reported_not_raised():
    """At 10 U0 (the largest U/U0 allowed) the loop departs within 5 s: no trend to
    judge, still a clean result."""
    r = simulate(load_design(), 10.0, duration=50)
    assert r.outcome == "departed" and r.departure and r.t[-1] == pytest.approx(r.t_end)
    assert r.t_end < 5.0


@pytest.mark.parametrize("args, message", [
    (["eig", "--u-ratio", "1e300"], "--u-ratio must be at most 10"),
    (["simulate", "--u-ratio", "1", "--duration", "1e7"], "--duration must be at most"),
])
def test_absurd_values_are_refused(cli, args, message):
    r = cli(*args)
    assert r.code == 2 and message in r.err and "Traceback" not in r.err


def test_slow_approach_near_a_hopf_point_is_not_settled():
    """Issue 9: just past a supercritical Hopf point (U/U0 = H1 + 1e-4 at T_C' = 10) the
    run decays, but the equilibrium is unstable there: it is approaching a small cycle,
    not converging, and after 8000 s it has still not settled.  Reported as such,
    never as "converged" or as a "limit_cycle" whose amplitude is not the cycle's."""
    from workbench.linear.crossings import find_crossings

    d = load_design()
    u_h = [c for c in find_crossings(d, 10.0).crossings if c.kind == "hopf"][0].u_ratio
    r = simulate(d, u_h + 1e-4, T_C=10.0, duration=2000.0)
    assert r.outcome == "not_settled" and r.t_end > 7900
    assert abs(r.growth_per_cycle) > 1e-4


def test_simulate_refuses_a_duration_shorter_than_its_sample_steps(cli, tmp_path):
    """Issue 19 item 14: --duration 1e-300 ran and exited 0."""
    r = cli("simulate", "--u-ratio", "1", "--duration", "1e-300", "--json", tmp_path / "s.json")
    assert r.code == 2 and "--duration" in r.err and "sample steps" in r.err
    assert len(r.err.strip().splitlines()) == 1 and not (tmp_path / "s.json").exists()
