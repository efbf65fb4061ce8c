"""Controller types (issue 11): pole placement, explicit gains and LQR share one shape;
each type's gains at U0 give what the type promises."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from workbench.model.control_law import design_gains, family_gains, lqr_gains, nominal_poles
from workbench.model.design import load_design
from workbench.model.dynamics import reduced_model
from workbench.model.plant import closed_loop_matrix, system_matrices

DESIGNS = Path(__file__).parent.parent / "designs"


def test_lqr_gains_are_python_controls():
    """The LQR of designs/suboff-lqr.toml (Bryson's rule: 5 deg pitch, 1 m depth, the
    saturation angle) equals control.lqr: gains to 1e-9 relative, the closed-loop
    eigenvalues to 1e-9, and the Riccati residual is zero to rounding."""
    control = pytest.importorskip("control")
    d = load_design(DESIGNS / "suboff-lqr.toml")
    assert d.controller_type == "lqr" and d.lqr.rule == "bryson"
    assert d.lqr.Q == pytest.approx((1 / np.radians(5) ** 2, 0.0, 0.0, 1.0)) and d.lqr.R == pytest.approx(
        1 / d.delta_sat**2)
    m = reduced_model(d)
    A, B = system_matrices(m, d.U0)
    Kc, S, E = control.lqr(A, B, np.diag(d.lqr.Q), d.lqr.R)
    K = design_gains(d)
    np.testing.assert_allclose(K, np.ravel(Kc), rtol=1e-9)
    ev = np.linalg.eigvals(closed_loop_matrix(m, K, d.U0))
    np.testing.assert_allclose(np.sort_complex(ev), np.sort_complex(E), rtol=1e-9)
    res = A.T @ S + S @ A - S @ B @ B.T @ S / d.lqr.R + np.diag(d.lqr.Q)
    assert np.max(np.abs(res)) < 1e-9 * np.max(np.abs(S))
    np.testing.assert_allclose(np.sort_complex(nominal_poles(d)), np.sort_complex(E), rtol=1e-9)


def test_lqr_family_passes_through_the_design_and_slows_with_T_C():
    """The map's rows of an LQR design scale R by (T_C'/T_C)^4: the design's own row is
    its LQR, and a larger T_C' (a costlier plane) gives a slower loop."""
    d = load_design(DESIGNS / "suboff-lqr.toml")
    m = reduced_model(d)
    Ks = family_gains(d, [d.T_C, 2 * d.T_C, 4 * d.T_C])
    np.testing.assert_allclose(Ks[0], design_gains(d), rtol=1e-12)
    np.testing.assert_allclose(Ks[1], lqr_gains(m, d.lqr.Q, 16 * d.lqr.R, d.U0), rtol=1e-12)
    decay = [-np.max(np.linalg.eigvals(closed_loop_matrix(m, K, d.U0)).real) for K in Ks]
    assert decay[0] > decay[1] > decay[2] > 0


def _scan(name: str, n: int):
    """The design's exact crossings, and where the number of unstable eigenvalues
    changes on n speeds (a dense direct scan)."""
    from workbench.linear.crossings import find_crossings
    from workbench.linear.eigen import closed_loop_eigenvalues

    d = load_design(DESIGNS / name)
    cs = find_crossings(d)
    u = np.linspace(*cs.u_ratio_range, n)
    ev = closed_loop_eigenvalues(d, u, K=np.array(cs.K))
    n_unstable = np.sum(ev.real > 0, axis=1)
    return d, cs, u, n_unstable, u[1:][np.diff(n_unstable) != 0]


def test_lqr_crossings_agree_with_a_dense_eigenvalue_scan():
    """The exact crossings of the LQR design and the sign changes of max Re(lambda)
    on 4000 speeds agree (the same core serves every controller type)."""
    d, cs, u, n_unstable, changes = _scan("suboff-lqr.toml", 4000)
    assert len(changes) == len(cs.crossings)
    for c, x in zip(cs.crossings, changes, strict=True):
        assert abs(c.u_ratio - x) < 2 * (u[1] - u[0])
    assert cs.stable_interval() == (pytest.approx(0.21284, abs=1e-5), None)


def test_controller_tables_round_trip_and_pole_placement_files_are_unchanged(tmp_path):
    for name in ("suboff-baseline.toml", "suboff-lqr.toml"):
        d = load_design(DESIGNS / name)
        p = tmp_path / name
        p.write_text(d.to_toml())
        d2 = load_design(p)
        assert d2.controller_type == d.controller_type
        np.testing.assert_allclose(design_gains(d2), design_gains(d), rtol=1e-12)
    base = load_design(DESIGNS / "suboff-baseline.toml")
    assert base.controller_type == "pole_placement" and base.to_dict()["controller"] == {"type": "pole_placement"}
    d = load_design(DESIGNS / "suboff-lqr.toml").with_(z_GB=0.05)
    assert d.controller_type == "lqr" and d.z_GB == 0.05


@pytest.mark.parametrize("table, words", [
    ('type = "pid"', "'controller.type' = 'pid': must be one of pole_placement, explicit, lqr"),
    ('type = "lqr"\nK = [1, 2, 3, 4]', "controller.K"),
    ('type = "lqr"\nQ = [1, 0, 0]\nR = 1', "controller.Q"),
    ('type = "lqr"\nQ = [1, 0, 0, 0]\nR = 1', "depth weight"),
    ('type = "lqr"\nQ = [1, 0, 0, 1]\nR = -1', "controller.R"),
    ('type = "lqr"\nQ = [1, 0, 0, 1]', "Q and R go together"),
    ('type = "lqr"\nQ = [1, 0, 0, 1]\nR = 1\nz_max = 2', "not both"),
    ('type = "lqr"\nz_max = 0', "controller.z_max"),
    ('type = "explicit"', "needs its gains"),
    ('type = "pole_placement"\nR = 1', "does not apply"),
])
def test_bad_controller_tables_are_refused_in_one_line(cli, tmp_path, table, words):
    p = tmp_path / "d.toml"
    p.write_text('vehicle = "suboff"\nU0 = 2.7\nz_GB = 0.03\nT_C = 4.75\n[controller]\n' + table + "\n")
    r = cli("crossings", p)
    assert r.code == 2 and words in r.err and len(r.err.strip().splitlines()) == 1 and "Traceback" not in r.err


def test_compare_across_controller_types(cli, tmp_path):
    """workbench compare of the paper's pole placement and an LQR: both rows carry the
    controller type, the peak plane and depth excursions for the standard 0.03 m/s
    heave disturbance and the standing depth error under a heave force of 1 % of the
    weight, which the linear steady state gives exactly (checked here by solving it)."""
    import json

    from workbench.synthesis.search import steady_depth_offset

    out = tmp_path / "c.json"
    r = cli("compare", DESIGNS / "suboff-baseline.toml", DESIGNS / "suboff-lqr.toml", "--json", out)
    assert r.code == 0, r.err
    js = json.loads(out.read_text())
    rows = {s["name"]: s for s in js["summaries"]}
    assert rows["suboff-baseline"]["controller_type"] == "pole_placement"
    assert rows["suboff-lqr"]["controller_type"] == "lqr"
    d = load_design(DESIGNS / "suboff-lqr.toml")
    m = reduced_model(d)
    F = 0.01 * m.W
    A = closed_loop_matrix(m, design_gains(d), d.U0)
    wd, qd = m.solve_accelerations(F, 0.0)
    xs = np.linalg.solve(A, -np.array([0.0, wd, qd, 0.0]))
    assert rows["suboff-lqr"]["steady_depth_error"] == pytest.approx(xs[3], rel=1e-12)
    assert steady_depth_offset(d, design_gains(d), F) == pytest.approx(xs[3], rel=1e-12)
    assert rows["suboff-lqr"]["peak_depth_error"] < rows["suboff-baseline"]["peak_depth_error"]
    assert "lqr" in r.out and "standing depth error" in r.out


def test_integral_action_places_five_poles_exactly():
    """designs/suboff-integral.toml: the fifth state z_I' = z; Ackermann on the
    augmented plant puts all five closed-loop poles at -1/T_C.  Checked on the exact
    characteristic polynomial (rational arithmetic, tests/exact.py) to the rounding
    bound of its coefficients, and on control.acker."""
    from math import comb

    from workbench.model.plant import system_matrices

    control = pytest.importorskip("control")
    d = load_design(DESIGNS / "suboff-integral.toml")
    assert d.controller_type == "integral" and d.n_states == 5
    m = reduced_model(d)
    K = design_gains(d)
    assert K.shape == (5,)
    a = d.U0 / (m.L * d.T_C)
    A5 = closed_loop_matrix(m, K, d.U0)
    want = np.array([comb(5, k) * a**k for k in range(6)])
    got = np.poly(A5)  # descending, monic
    np.testing.assert_allclose(got, want, rtol=1e-8, atol=1e-14)
    A, B = system_matrices(m, d.U0, 5)
    Kc = np.ravel(control.acker(A, B, np.full(5, -a)))
    np.testing.assert_allclose(K, Kc, rtol=1e-6)
    np.testing.assert_allclose(nominal_poles(d), np.full(5, -a))


def test_five_state_crossings_agree_with_a_dense_eigenvalue_scan():
    """The exact five-state core (charpoly of a 5x5 determinant in (s, u), Hurwitz
    Delta_4 for Hopf points, Lienard-Chipart for the verified interval) against the
    number of unstable eigenvalues on 8000 speeds, and omega at each Hopf point
    against the eigenvalues there."""
    from workbench.linear.eigen import closed_loop_eigenvalues

    d, cs, u, n_unstable, changes = _scan("suboff-integral.toml", 8000)
    assert len(changes) == len(cs.crossings) == 3
    for c, x in zip(cs.crossings, changes, strict=True):
        assert abs(c.u_ratio - x) < 2 * (u[1] - u[0])
        lam = closed_loop_eigenvalues(d, c.u_ratio, K=np.array(cs.K))
        assert np.min(np.abs(lam - 1j * c.omega)) < 1e-7
    lo, hi = cs.stable_interval()
    assert lo == pytest.approx(0.21284, abs=1e-5) and hi == pytest.approx(1.0893, abs=1e-4)
    assert np.all(n_unstable[(u > lo + 1e-3) & (u < hi - 1e-3)] == 0)


def test_integral_action_removes_the_standing_depth_error(cli, tmp_path):
    """Under a constant heave force (1 % of the weight) the four-state loops keep a
    standing depth error; integral action drives it to zero (to rounding)."""
    import json

    out = tmp_path / "c.json"
    r = cli("compare", DESIGNS / "suboff-baseline.toml", DESIGNS / "suboff-integral.toml", "--json", out)
    assert r.code == 0, r.err
    rows = {s["name"]: s for s in json.loads(out.read_text())["summaries"]}
    assert abs(rows["suboff-baseline"]["steady_depth_error"]) > 1.0
    assert abs(rows["suboff-integral"]["steady_depth_error"]) < 1e-9
    assert rows["suboff-integral"]["controller_type"] == "integral" and "(integral action)" in r.out


@pytest.mark.parametrize("command", [["optimize"]])
def test_integral_action_is_refused_cleanly_by_the_four_state_lmi_search(cli, tmp_path, command):
    args = [a if a != "r.pdf" else str(tmp_path / "r.pdf") for a in command]
    head = args[:2] if args[0] == "study" else args[:1]
    r = cli(*head, DESIGNS / "suboff-integral.toml", *args[len(head):])
    assert r.code == 2 and "integral action" in r.err and "Traceback" not in r.err
    assert len(r.err.strip().splitlines()) == 1
    assert not (tmp_path / "r.pdf").exists()


def test_compare_gives_the_disturbance_tolerance_of_each_design(cli, tmp_path, monkeypatch):
    """compare --tolerance: each design's smallest pitch disturbance not rejected is the
    minimum that disturbance_tolerance finds over the same speeds (integral action
    included: the nonlinear model takes the fifth state)."""
    import json

    import workbench.synthesis.compare as cmp_mod
    from workbench.timedomain.tolerance import disturbance_tolerance

    monkeypatch.setattr(cmp_mod, "COMPARE_TOLERANCE_SPEEDS", 3)  # fewer speeds: the same code path
    out = tmp_path / "c.json"
    r = cli("compare", DESIGNS / "suboff-integral.toml", "--tolerance", "--json", out)
    assert r.code == 0, r.err
    s = json.loads(out.read_text())["summaries"][0]
    COMPARE_TOLERANCE_SPEEDS = cmp_mod.COMPARE_TOLERANCE_SPEEDS

    d = load_design(DESIGNS / "suboff-integral.toml")
    t = disturbance_tolerance(d, n_speeds=COMPARE_TOLERANCE_SPEEDS, duration=1000.0, cycles=False)
    th = [p.theta_deg for p in t.points if p.theta_deg is not None and not p.at_boundary]
    assert s["tolerance"]["min_theta_deg"] == (min(th) if th else None)
    assert s["tolerance"]["U0_sampled"] and "smallest not rejected" in r.out and "at U0" in r.out
