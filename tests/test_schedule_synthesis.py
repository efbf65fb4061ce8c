"""The scheduled synthesis (issue 23, item 2): LMIs on every speed cell, then verified."""

from __future__ import annotations

import json

import numpy as np
import pytest

from workbench.model.design import load_design
from workbench.model.dynamics import reduced_model
from workbench.model.plant import dimensionless_parts
from workbench.synthesis.schedule import (
    ScheduleRequirements,
    cell_lmi,
    design_schedule,
    rate_certificate,
    write_schedule,
)

from conftest import DESIGNS


@pytest.fixture(scope="module")
def baseline():
    return load_design(DESIGNS / "suboff-baseline.toml")


@pytest.fixture(scope="module")
def nominal(baseline):
    """The nominal schedule of the paper's baseline over 0.35-2.0 U0, verified."""
    return design_schedule(baseline, ScheduleRequirements(delta_max=baseline.delta_sat))


def test_the_nominal_schedule_is_certified_and_verified(nominal, baseline):
    v = nominal.verification
    assert nominal.certified and v["passed"], v
    assert v["crossings_ok"] and v["decay_ok"] and v["rate_m_s2"] >= 0.05 and v["ramp"] == "returned"
    assert max(v["deflection"].values()) <= np.degrees(baseline.delta_sat)
    # the decay requirement by the eigenvalues on a grid too (the proof says every speed)
    assert np.all(nominal.decay >= nominal.decay_required)
    json.dumps(nominal.to_dict(), allow_nan=False)


def test_a_cells_certificate_holds_at_every_speed_checked_independently(baseline):
    """The Bernstein LMIs of one cell, re-checked with the numbers at 60 speeds of the
    cell: He(A_cl(u) Q) + 2 sigma(u) Q < 0 with the interpolated gains, and the
    eigenvalues left of -sigma(u)."""
    req = ScheduleRequirements(delta_max=baseline.delta_sat)
    t, A0h, A1h, bh = dimensionless_parts(reduced_model(baseline))
    a, b = 1.0, 2.0
    r = cell_lmi([(A0h, A1h, bh)], a, b, req, baseline.T_C, t)
    assert r is not None and r["worst"] < 0
    Q = r["Q"]
    sigma1 = req.decay_per_length / baseline.T_C
    for u in np.linspace(a, b, 60):
        tt = (u - a) / (b - a)
        Kh = ((1 - tt) * r["a"] + tt * r["b"]) * t
        A = A0h + u * A1h - u * u * bh @ Kh[None, :]
        M = A @ Q + Q @ A.T + 2 * sigma1 * u * Q
        assert np.linalg.eigvalsh(M).max() < 0
        assert np.max(np.linalg.eigvals(A).real) < -sigma1 * u


def test_a_loop_unstable_inside_the_envelope_gets_no_rate_certificate(baseline):
    """The paper's fixed gains lose stability at 1.048 U0: over 0.35-2.0 U0 no Lyapunov
    function exists, so the rate certificate is 0 (and a ramp through the envelope
    does not return); over 0.9-1.04 U0, where the loop is stable, it is positive."""
    from workbench.model.control_law import design_gains

    m = reduced_model(baseline)
    K = design_gains(baseline)
    assert rate_certificate(m, [1.0], [K], (0.35, 2.0)) == 0.0
    assert rate_certificate(m, [1.0], [K], (0.9, 1.04), rate_max=0.1) > 0.0


def test_the_saved_schedule_reads_back_with_its_provenance(nominal, tmp_path, cli):
    p = tmp_path / "s.toml"
    write_schedule(nominal, p)
    d = load_design(p)
    assert d.controller.u_ratio == nominal.knots and d.controller.K == nominal.K
    prov = dict(d.controller.provenance)
    assert prov["method"] == "lmi_schedule" and prov["verified"] == (0.35, 2.0) and prov["rate_m_s2"] >= 0.05
    r = cli("crossings", str(p), "--json", "-")
    assert r.code == 0 and r.json()["stable_interval"][1] is None


def test_optimize_schedule_refuses_bad_input_in_one_line(cli, tmp_path):
    for bad in (["--schedule", "--envelope", "1.0,2.0"], ["--schedule", "--envelope", "a,b"],
                ["--robust", "--envelope", "0.5,0.9"], ["--schedule", "--rate", "-1"],
                ["--schedule", "--save", str(tmp_path / "x.txt")],
                ["--schedule", "--envelope", "0.5,2,3"]):
        r = cli("optimize", *bad, "--json", str(tmp_path / "bad.json"))
        assert r.code == 2 and "Traceback" not in r.err and len(r.err.strip().splitlines()) == 1, (bad, r.err)
        assert not (tmp_path / "bad.json").exists() and not (tmp_path / "x.txt").exists()
    integral = load_design(DESIGNS / "suboff-integral.toml")
    with pytest.raises(Exception, match="four states"):
        design_schedule(integral)


def test_the_shipped_robust_schedule_is_what_its_provenance_says():
    """designs/suboff-scheduled.toml (optimize --schedule --robust on the baseline):
    re-verified here, each claim by its own test: stable over 0.35-2.0 U0 by the exact
    crossings; every pole of every vehicle of the box left of -0.8 (U/U0)/T_C by the
    robustness proof; the rate certificate at least 0.05 m/s^2."""
    from workbench.linear.crossings import find_crossings
    from workbench.synthesis.schedule import _decay_proof

    d = load_design(DESIGNS / "suboff-scheduled.toml")
    prov = dict(d.controller.provenance)
    assert prov["verified"] == (0.35, 2.0) and prov["box"] == "the vehicle file's bands"
    iv = find_crossings(d, u_ratio_range=(0.35, 2.0)).stable_interval()
    assert iv == (None, None)
    p = _decay_proof(d, ScheduleRequirements(robust=True, delta_max=d.delta_sat))
    assert p["status"] == "proven" and p["proven_interval"] == [0.35, 2.0]
    assert rate_certificate(reduced_model(d), d.controller.u_ratio, np.array(d.controller.K), (0.35, 2.0),
                            rate_max=0.05) == 0.05


def test_compare_puts_the_schedule_beside_fixed_gains_across_the_envelope(cli):
    """compare --envelope: the paper's fixed gains depart above 1.05 U0 and on the ramp;
    the shipped schedule converges at every speed and returns from the ramp; its map
    (the knots' family) gives it a region I like the others."""
    r = cli("compare", str(DESIGNS / "suboff-baseline.toml"), str(DESIGNS / "suboff-scheduled.toml"), "--envelope",
            "--json", "-")
    assert r.code == 0, r.err
    d = json.loads(r.out)
    base, sch = d["summaries"]
    assert d["maps"][1]["boundaries"] and 0 < sch["region_I_fraction"] <= 1 and sch["controller_type"] == "scheduled"
    assert base["envelope"]["ramp"]["outcome"] == "departed"
    assert sch["envelope"]["ramp"]["outcome"] == "returned"
    assert all(row["outcome"] == "converged" and row["decay"] > 0 for row in sch["envelope"]["speeds"])
    assert [row["u_ratio"] for row in sch["envelope"]["speeds"]] == [0.35, 0.5, 1.0, 1.5, 2.0]
    assert any(row["outcome"] == "departed" for row in base["envelope"]["speeds"])


def test_a_schedule_that_a_speed_change_destabilises_is_not_certified_for_that_rate():
    """Two gain rows at knots 0.99 and 1.01 U0, each placed at U0 on lightly damped
    poles of very different frequencies: every frozen speed between them is stable
    (exact crossings), but sweeping the speed to and fro between the knots at
    0.027 m/s^2 (each way in 2 s) makes the loop grow: the monodromy of the linear loop
    with U(t) prescribed, integrated over one period, has a multiplier outside the unit
    circle.  The rate certificate must then be below 0.027 m/s^2 (a Lyapunov function
    would contradict the growth); it certifies some smaller rate (not a trivial 0)."""
    from dataclasses import replace

    from scipy.integrate import solve_ivp

    from workbench.linear.crossings import find_crossings
    from workbench.model.control_law import gains_for_polynomials
    from workbench.model.controllers import Scheduled
    from workbench.model.plant import closed_loop_matrix
    from workbench.synthesis.rate import rate_certificate

    d = load_design(DESIGNS / "suboff-baseline.toml")
    m = reduced_model(d)
    poles = ([-0.0166 + 0.2394j, -0.0166 - 0.2394j, -0.3072, -0.0763],
             [-0.0114 + 0.9886j, -0.0114 - 0.9886j, -0.3917, -0.0575])
    K = np.array([gains_for_polynomials(m, np.real(np.poly(p))) for p in poles])
    knots = (0.99, 1.01)
    s = replace(d, controller=Scheduled(u_ratio=knots, K=tuple(tuple(float(k) for k in row) for row in K)))
    lo, hi = find_crossings(s).stable_interval()
    assert lo < knots[0] and hi > knots[1]  # every frozen speed of the sweep is stable
    half = 2.0  # s each way
    rate = (knots[1] - knots[0]) * d.U0 / half  # m/s^2

    def A(t):
        ph = (t % (2 * half)) / half
        u = knots[0] + (knots[1] - knots[0]) * (ph if ph <= 1 else 2 - ph)
        return closed_loop_matrix(m, s.controller.gains_at_u(u), u * d.U0)

    run = solve_ivp(lambda t, y: (A(t) @ y.reshape(4, 4)).ravel(), (0.0, 2 * half), np.eye(4).ravel(),
                    rtol=1e-10, atol=1e-12, max_step=0.01)
    multiplier = np.max(np.abs(np.linalg.eigvals(run.y[:, -1].reshape(4, 4))))
    assert multiplier > 1.2  # 1.55 per period: the swept loop grows
    certified = rate_certificate(m, knots, K, knots, rate_max=rate)
    assert 0.0 < certified < rate, certified


def test_fixed_gains_by_the_same_lmis_meet_the_decay_at_every_speed(baseline):
    """ScheduleRequirements(fixed_gains=True): one gain row and one Lyapunov matrix for
    the whole envelope.  Checked with the numbers: the Lyapunov inequality
    He(A_cl(u) Q) + 2 sigma(u) Q < 0 and the eigenvalues left of -sigma(u) at speeds
    that include U0 and cluster toward both ends of the envelope."""
    from workbench.linear.eigen import closed_loop_eigenvalues
    from workbench.model.controllers import Explicit

    req = ScheduleRequirements(delta_max=baseline.delta_sat, fixed_gains=True)
    r = design_schedule(baseline, req, verify=False)
    assert r.certified and isinstance(r.design.controller, Explicit) and r.knots == (1.0,)
    t, A0h, A1h, bh = dimensionless_parts(reduced_model(baseline))
    c = cell_lmi([(A0h, A1h, bh)], 0.35, 2.0, req, baseline.T_C, t, same_gains=True)
    assert np.allclose(c["a"], c["b"]) and np.allclose(c["a"], r.K[0], rtol=1e-6)
    x = 0.5 - 0.5 * np.cos(np.linspace(0, np.pi, 41))  # Chebyshev: clustered toward the ends
    u = np.unique(np.r_[0.35 + 1.65 * x, 1.0])
    sigma1 = req.decay_per_length / baseline.T_C
    Kh = np.asarray(r.K[0]) * t
    for uu in u:
        A = A0h + uu * A1h - uu * uu * bh @ Kh[None, :]
        M = A @ c["Q"] + c["Q"] @ A.T + 2 * sigma1 * uu * c["Q"]
        assert np.linalg.eigvalsh(0.5 * (M + M.T)).max() < 0, uu
    need = req.decay_per_length * u * baseline.U0 / (baseline.T_C * baseline.vehicle.L)
    assert np.all(-np.max(closed_loop_eigenvalues(r.design, u).real, axis=1) >= need)


def test_optimize_refuses_a_ramp_it_could_not_fly_before_any_synthesis(cli):
    """The verification flies 0.35 -> 2 -> 0.35 U0 at --rate: a rate whose ramp no
    simulation can fly is refused in one line, before the LMIs run (it was refused only
    after them)."""
    for rate, said in (("1e-9", "the rate must be from 1e-6"), ("1e-5", "steps can fly")):
        r = cli("optimize", "--robust", "--rate", rate, "--json", "-")
        assert r.code == 2 and said in r.err and len(r.err.strip().splitlines()) == 1, (rate, r.err)
        assert "Traceback" not in r.err and not r.out.strip()


def test_the_envelopes_worst_decay_and_damping_are_over_speeds_that_include_the_ends_and_U0():
    """envelope_worst: the slowest decay and the smallest damping over Chebyshev speeds
    of the envelope (clustered toward both ends) with U0; checked against a direct
    eigenvalue scan 10 times as dense.  The LQR's slowest decay is at the envelope's low
    end, 0.0349 1/s (docs/scheduling.md prints 4 digits)."""
    from workbench.linear.eigen import closed_loop_eigenvalues
    from workbench.synthesis.compare import ENVELOPE_WORST_POINTS, envelope_worst

    lqr = load_design(DESIGNS / "suboff-lqr.toml")
    w = envelope_worst(lqr, (0.35, 2.0))
    assert w["decay_at"] == 0.35 and round(w["decay"], 4) == 0.0349
    assert w["over"]["points"] >= ENVELOPE_WORST_POINTS
    u = np.linspace(0.35, 2.0, 10 * ENVELOPE_WORST_POINTS)
    ev = closed_loop_eigenvalues(lqr, u)
    assert w["decay"] <= np.min(-np.max(ev.real, axis=1)) + 1e-12
    zeta = np.where(np.abs(ev.imag) > 0, -ev.real / np.abs(ev), np.inf).min(axis=1)
    assert w["damping"] == pytest.approx(np.min(zeta), abs=2e-3)
