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
                ["--robust"], ["--schedule", "--rate", "-1"], ["--schedule", "--save", str(tmp_path / "x.txt")],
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
