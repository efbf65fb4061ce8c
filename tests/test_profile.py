"""Flying through speed changes (issue 23, item 3): the nonlinear model with U(t)."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from workbench.errors import InputError
from workbench.model.controllers import Scheduled
from workbench.model.design import load_design
from workbench.model.loop import Loop
from workbench.timedomain.profile import _profile_rhs, fly_profile, parse_speed_profile
from workbench.timedomain.simulate import simulate

from conftest import DESIGNS, examples


@pytest.fixture(scope="module")
def lqr():
    return load_design(DESIGNS / "suboff-lqr.toml")


def test_profiles_parse_and_bad_ones_are_refused_in_one_line():
    p = parse_speed_profile("0.35:2.0:0.05,0.35:0.1", 2.7)
    assert p.segments == ((0.35, 2.0, 0.05), (2.0, 0.35, 0.1))
    assert p.duration == pytest.approx(1.65 * 2.7 / 0.05 + 1.65 * 2.7 / 0.1)
    assert p.u_ratio(p.times[1]) == pytest.approx(2.0) and p.rate(1.0) == 0.05 and p.rate(p.duration + 1) == 0.0
    for bad in ("", "1:2", "a:b:c", "1:2:0", "1:2:0.05,1.5:1:0.05", "1:1:0.05", "0:1:0.05", "1:2:0.05,,1:0.05",
                "1:2:1e9", "nan:2:0.05"):
        with pytest.raises(InputError) as e:
            parse_speed_profile(bad, 2.7)
        assert "\n" not in str(e.value)


def test_the_surge_acceleration_pitches_the_bow_down(lqr):
    """Rigid-body pitch equation: + m z_G dU/dt on the left, so accelerating with the
    centre of gravity below the origin gives q' < 0 at the equilibrium, by exactly the
    moment -m z_G a through the mass matrix; decelerating gives the opposite."""
    lp = Loop.of(lqr)
    p = lp.model
    for rate, sign in ((0.05, -1), (-0.05, 1)):
        prof = parse_speed_profile("1.0:1.5:0.05" if rate > 0 else "1.5:1.0:0.05", lqr.U0)
        f = _profile_rhs(lp, prof, drag=False)
        x = np.zeros(4)
        u = prof.u_ratio(1.0)
        still = _profile_rhs(lp, parse_speed_profile(f"{u}:{u + 1e-9}:100", lqr.U0), drag=False)
        dq = f(1.0, x)[2] - still(10.0, x)[2]
        assert np.sign(dq) == sign
        assert dq == pytest.approx(p.solve_accelerations(0.0, -p.m * p.z_G * rate)[1], rel=1e-12)


def test_a_step_to_a_speed_then_holding_is_the_fixed_speed_simulation(lqr):
    """A profile that reaches U/U0 1.2 in a millisecond, then holds: the same run as the
    fixed-speed simulation at 1.2 (the plumbing of U(t) and the gains)."""
    run = fly_profile(lqr, "1.2:1.2000001:100", hold=200.0, sample_dt=1.0, rtol=1e-10)
    ref = simulate(lqr, 1.2, duration=200.0, sample_dt=1.0, rtol=1e-10, max_extend=1.0)
    z = np.interp(ref.t, run.t, run.x[3])
    assert np.max(np.abs(z - ref.x[3])) < 1e-4 * np.max(np.abs(ref.x[3]))
    assert run.outcome == "returned"


def test_a_schedule_is_flown_with_the_gains_of_the_instantaneous_speed(lqr):
    from workbench.model.control_law import design_gains

    K = design_gains(lqr)
    knots = (0.5, 1.0, 1.5)
    s = replace(lqr, controller=Scheduled(u_ratio=knots, K=tuple(tuple(float(k) for k in K * (1 + 0.2 * (u - 1)))
                                                                 for u in knots)))
    run = fly_profile(s, "1.0:1.5:0.1", hold=50.0, sample_dt=1.0)
    Ku = s.controller.gains_at_u(run.u_ratio)
    delta = lqr.delta_sat * np.tanh(-np.sum(Ku.T * run.x, axis=0) / lqr.delta_sat)
    assert np.allclose(run.delta, delta, rtol=0, atol=1e-15) and run.scheduled


def test_a_schedule_unstable_at_a_frozen_speed_of_the_profile_does_not_return():
    """The naive schedule (pole placement at each knot's speed) is unstable at every
    frozen speed of (0.352, 0.597) U0 (its exact crossings): slowing into that band and
    holding there, the boat does not come back to depth."""
    from workbench.linear.crossings import find_crossings
    from workbench.model.control_law import desired_coefficients, gains_for_polynomials
    from workbench.model.dynamics import reduced_model

    d = load_design(DESIGNS / "suboff-baseline.toml")
    m = reduced_model(d)
    knots = (0.35, 0.6, 1.0, 1.5, 2.0)
    K = tuple(tuple(float(k) for k in gains_for_polynomials(m, desired_coefficients(d.T_C, u * d.U0, m.L),
                                                            U0=u * d.U0)) for u in knots)
    s = replace(d, controller=Scheduled(u_ratio=knots, K=K))
    assert not any(a < 0.45 < b for a, b in find_crossings(s).stable_ranges)
    run = fly_profile(s, "1.0:0.45:0.05", hold=400.0, sample_dt=2.0)
    assert run.outcome in ("departed", "not_returned")


def test_the_cli_flies_a_profile_and_refuses_what_does_not_fit(cli, tmp_path):
    out, fig = tmp_path / "p.json", tmp_path / "p.png"
    r = cli("simulate", str(DESIGNS / "suboff-lqr.toml"), "--speed-profile", "1.0:1.3:0.1,1.0:0.1",
            "--duration", "100", "--json", str(out), "-o", str(fig), "--series")
    assert r.code == 0, r.err
    d = json.loads(out.read_text())
    assert d["outcome"] == "returned" and d["profile"]["segments"][1]["to_u_ratio"] == 1.0
    assert len(d["series"]["t"]) == len(d["series"]["z_m"]) and fig.read_bytes()[:4] == b"\x89PNG"
    json.dumps(d, allow_nan=False)
    for bad in (["--speed-profile", "1:2"], ["--speed-profile", "1:2:0.05", "--u-ratio", "1.2"],
                ["--speed-profile", "1:2:0.05", "--tc", "6"], ["--speed-profile", "1:2:-1"]):
        r = cli("simulate", *bad, "--json", str(tmp_path / "bad.json"))
        assert r.code == 2 and "Traceback" not in r.err and len(r.err.strip().splitlines()) == 1, (bad, r.err)
        assert not (tmp_path / "bad.json").exists()


@settings(max_examples=examples(200), deadline=None)
@given(st.text(alphabet="0123456789.:,-+eainf ", max_size=40))
def test_fuzzed_profiles_are_parsed_or_refused_in_one_line(text):
    try:
        p = parse_speed_profile(text, 2.7)
    except InputError as e:
        assert "\n" not in str(e)
        return
    assert p.duration > 0 and all(0 < a <= 10 and 0 < b <= 10 for a, b, _ in p.segments)


def test_a_flight_longer_than_the_step_budget_is_refused_before_any_work(cli, tmp_path):
    r = cli("simulate", str(DESIGNS / "suboff-lqr.toml"), "--speed-profile", "1.0:2.0:1e-6", "--json",
            str(tmp_path / "p.json"))
    assert r.code == 2 and "--speed-profile" in r.err and "steps" in r.err and len(r.err.strip().splitlines()) == 1
    assert not (tmp_path / "p.json").exists()
