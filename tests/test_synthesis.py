"""Robust gain search: certificates confirmed exactly, the 5x target, solver checks."""

from __future__ import annotations

import json

import numpy as np
import pytest

from workbench.linear.crossings import find_crossings
from workbench.model.design import load_design
from workbench.model.dynamics import reduced_model
from workbench.model.plant import closed_loop_matrix
from workbench.synthesis import lmi
from workbench.synthesis.lmi import LMIProblem
from workbench.synthesis.search import default_constraints, nominal_ok, optimize, peak_deflection

from conftest import DESIGNS, random_designs


@pytest.fixture(scope="module")
def baseline_result():
    return optimize(load_design(), direct=False)


def test_optimized_margin_is_at_least_5x_pole_placement(baseline_result):
    r = baseline_result
    pp_margin = r.pole_placement["verified"][1] - 1
    opt_margin = r.verified[1] - 1
    print(f"margin above U0: optimised {opt_margin:.4f}, pole placement {pp_margin:.4f}, "
          f"ratio {opt_margin / pp_margin:.1f}")
    assert opt_margin >= 5 * pp_margin
    # the same constraints hold for the optimised gains, checked exactly
    assert nominal_ok(r.design, r.K, r.constraints)
    assert r.peak_deflection <= r.constraints.delta_max
    assert all(e["outcome"] == "converged" for e in r.edge_simulations)


def test_certified_interval_lies_inside_the_verified_one(baseline_result):
    r = baseline_result
    assert r.verified[0] <= r.certified[0] and r.certified[1] <= r.verified[1]
    assert r.pdl_certified is not None and r.pdl_certified[1] >= r.certified[1]  # less conservative
    assert r.pdl_certified[1] <= r.verified[1]


def test_every_certificate_is_confirmed_by_the_exact_analysis():
    """Each certificate the LMIs return holds exactly, on random designs and intervals.

    Clarabel cannot always decide these feasibility problems: where it stops
    (InsufficientProgress, seen as its dual objective diverges on an infeasible
    interval) no certificate is claimed, which is safe.  So that the test cannot pass
    having checked nothing, it counts what it confirmed and requires most of it.
    """
    checked = failed = 0
    for design in random_designs(6, seed=5) + [load_design()]:
        cons = default_constraints(design, lower=0.9)
        prob = LMIProblem(reduced_model(design), cons)
        for hi in (1.02, 1.1, 1.3):
            try:
                cert = prob.solve(0.9, hi)
            except RuntimeError:
                failed += 1
                continue
            if cert is None:
                continue
            iv = find_crossings(design, K=cert.K).stable_interval()
            assert iv is not None, "certified, but the exact analysis finds no stable interval"
            lo_v, hi_v = iv
            assert (lo_v is None or lo_v <= 0.9) and (hi_v is None or hi_v >= hi)
            u = np.linspace(0.9, hi, 300)
            ev = np.linalg.eigvals(closed_loop_matrix(reduced_model(design), cert.K, u * design.U0))
            assert np.all(ev.real < 0)
            checked += 1
    assert checked >= 12 and failed <= 9, (checked, failed)


def test_pitchfork_speed_does_not_move_under_any_gain():
    """det(A - B K) has only the depth gain in it, times a factor that vanishes at the
    stern-plane reversal speed whatever K is: the plant loses controllability there."""
    d = load_design()
    u_p = [c for c in find_crossings(d).crossings if c.kind == "pitchfork"][0].u_ratio
    rng = np.random.default_rng(1)
    for _ in range(20):
        K = rng.normal(size=4) * [1.0, 3.0, 3.0, 0.05]
        p = [c for c in find_crossings(d, K=K).crossings if c.kind == "pitchfork"]
        assert len(p) == 1 and p[0].u_ratio == pytest.approx(u_p, rel=1e-10)


def test_solver_is_clarabel_and_status_is_checked(monkeypatch):
    """Issue 20 item 9: any status but optimal / optimal_inaccurate is a solver failure
    (RuntimeError, counted by optimize as not certified); an inaccurate answer is kept
    only if it verifies, and none of cvxpy's warnings reaches the user."""
    import warnings

    assert lmi.SOLVER == "CLARABEL"
    d = load_design()
    prob = LMIProblem(reduced_model(d), default_constraints(d))
    real_solve = prob.problem.solve

    def with_status(status, warn=False):
        def solve(*a, **k):
            real_solve(*a, **k)
            if warn:
                warnings.warn("Solution may be inaccurate.", UserWarning, stacklevel=2)
            prob.problem._status = status
        return solve

    monkeypatch.setattr(type(prob.problem), "status", property(lambda self: self._status))
    monkeypatch.setattr(prob.problem, "solve", with_status("unbounded"))
    with pytest.raises(RuntimeError, match="unbounded"):
        prob.solve(0.8, 1.05)
    monkeypatch.setattr(prob.problem, "solve", with_status("optimal_inaccurate", warn=True))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        cert = prob.solve(0.8, 1.05)
    assert cert is not None and cert.status == "optimal_inaccurate" and cert.worst_margin < 0


def test_violated_certificate_is_rejected(monkeypatch):
    """An 'optimal' answer whose LMIs do not hold with the numbers is refused."""
    d = load_design()
    prob = LMIProblem(reduced_model(d), default_constraints(d))
    assert prob.solve(0.8, 1.05) is not None
    orig = prob.problem.solve

    def tampered(*a, **k):
        orig(*a, **k)
        prob.P.value = -prob.P.value  # no longer positive definite

    monkeypatch.setattr(prob.problem, "solve", tampered)
    assert prob.solve(0.8, 1.05) is None


def test_infeasible_constraints_give_a_clear_error(cli):
    r = cli("optimize", "--delta-max", "0.5", "--no-direct")
    assert r.code == 2 and "infeasible" in r.err and r.err.count("\n") == 1


def test_optimized_design_works_with_every_command(cli, tmp_path, baseline_result):
    from workbench.synthesis.search import write_design

    path = tmp_path / "opt.toml"
    write_design(baseline_result, path)
    d = load_design(path)
    assert d.K == pytest.approx(baseline_result.K)
    cs = cli("crossings", path, "--json", "-").json()
    assert cs["stable_interval"][1] == pytest.approx(baseline_result.verified[1], rel=1e-9)
    assert cli("eig", path, "--u-ratio", "1.5", "--json", "-").code == 0
    m = cli("map", path, "--set", "map.levels=40", "--json", "-").json()
    assert m["design"]["K"] == pytest.approx(list(baseline_result.K))
    s = cli("simulate", path, "--u-ratio", "1.5", "--json", "-").json()
    assert s["outcome"] == "converged"  # pole placement departs here


def test_map_family_of_explicit_gains_passes_through_the_design(baseline_result, tmp_path):
    from workbench.model.control_law import family_gains
    from workbench.synthesis.search import write_design

    path = tmp_path / "opt.toml"
    write_design(baseline_result, path)
    d = load_design(path)
    np.testing.assert_allclose(family_gains(d, [d.T_C])[0], d.K, rtol=1e-8)


def test_saved_gains_carry_their_provenance(baseline_result, tmp_path):
    """A design saved by the search says where its gains came from (method, the file it
    was searched from with its sha256, the certified and verified intervals), reads
    back to an equal design, and shows it in JSON; a bad provenance entry is one error."""
    import hashlib
    from pathlib import Path

    from workbench.errors import InputError
    from workbench.synthesis.search import write_design

    path = tmp_path / "opt.toml"
    write_design(baseline_result, path)
    d = load_design(path)
    p = dict(d.provenance)
    assert p["method"] == "lmi" and p["workbench"]
    assert p["certified"] == pytest.approx(tuple(baseline_result.certified), rel=1e-15)
    assert p["verified"] == pytest.approx(tuple(baseline_result.verified), rel=1e-15)
    src = baseline_result.design.source
    if src != "built-in":
        assert p["from_sha256"] == hashlib.sha256(Path(src).read_bytes()).hexdigest()
    assert d.to_dict()["controller"]["provenance"]["method"] == "lmi"
    again = tmp_path / "again.toml"
    again.write_text(d.to_toml())
    assert load_design(again).provenance == d.provenance and load_design(again).K == d.K
    bad = path.read_text().replace('method = "lmi"', 'methd = "lmi"')
    (tmp_path / "bad.toml").write_text(bad)
    with pytest.raises(InputError, match="controller.provenance.methd"):
        load_design(tmp_path / "bad.toml")
    bad = path.read_text().replace("certified = [", "certified = [1.5, ")
    (tmp_path / "bad2.toml").write_text(bad)
    with pytest.raises(InputError, match="controller.provenance.certified"):
        load_design(tmp_path / "bad2.toml")


def test_optimize_cli_contract(cli, tmp_path, baseline_result, monkeypatch):
    """The command's JSON keys and its saved design, on the search's result (the
    fixture's: the search itself is tested above)."""
    import workbench.synthesis.search as search

    monkeypatch.setattr(search, "optimize", lambda *a, **k: baseline_result)
    out, save = tmp_path / "o.json", tmp_path / "o.toml"
    r = cli("optimize", "--no-direct", "--json", out, "--save", save)
    assert r.code == 0 and save.exists()
    d = json.loads(out.read_text())
    assert set(d) >= {"design", "K", "certified", "verified", "pole_placement", "constraints"}
    assert set(d["pole_placement"]) >= {"K", "verified"}


def test_direct_search_is_an_upper_reference():
    d = load_design()
    r = optimize(d, simulate_edges=False, pdl=False)
    ds = r.direct_search
    assert ds is not None and ds["verified"][1] >= r.verified[1] - 1e-9
    K = np.array(ds["K"])
    assert nominal_ok(d, K, r.constraints)
    assert peak_deflection(d, K, r.constraints.disturbance) <= r.constraints.delta_max * (1 + 1e-6)


def test_compare_cli(cli, tmp_path, baseline_result):
    from workbench.synthesis.search import write_design

    path = tmp_path / "opt.toml"
    write_design(baseline_result, path)
    fig = tmp_path / "cmp.png"
    r = cli("compare", DESIGNS / "suboff-baseline.toml", path, "-o", fig, "--json", tmp_path / "c.json")
    assert r.code == 0 and fig.exists()
    d = json.loads((tmp_path / "c.json").read_text())
    names = [s["name"] for s in d["summaries"]]
    assert names == ["suboff-baseline", "suboff-baseline-optimized"]
    for s in d["summaries"]:
        assert set(s) >= {"K", "nominal_poles", "stable_interval", "region_I_fraction",
                          "bounding_crossings", "peak_deflection_deg"}
    assert d["summaries"][1]["region_I_fraction"] > d["summaries"][0]["region_I_fraction"]


def test_verification_data_use_the_designs_own_gains(baseline_result, tmp_path):
    from workbench.paper.verification import amplitude_response, eigen_tables
    from workbench.synthesis.search import write_design

    path = tmp_path / "opt.toml"
    write_design(baseline_result, path)
    d = load_design(path)
    t = eigen_tables(d, simulate_points=False)
    ev = np.array([complex(e) for e in t.points[3].eigenvalues])  # point d, U = 1.03 U0
    ref = np.linalg.eigvals(closed_loop_matrix(reduced_model(d), d.K, 1.03 * d.U0))
    np.testing.assert_allclose(np.sort_complex(ev), np.sort_complex(ref), rtol=1e-10)
    amp = amplitude_response(d, n_sim=0, orbit_steps=0)
    # the Hopf point that closes the optimised design's verified interval is there
    assert any(abs(h["u_ratio"] - baseline_result.verified[1]) < 1e-9 for h in amp.hopf)


def test_optimize_on_a_design_where_clarabel_breaks_down_is_quiet_and_certified(cli):
    """Issue 20 item 9: NPS AUV at z_GB = 0.19802 ended with "solver status
    'optimal_inaccurate'" and cvxpy's raw warning; five of its twelve solves were
    Clarabel NumericalErrors.  Now each is retried, every answer verified, no warning."""
    from conftest import DESIGNS

    r = cli("optimize", DESIGNS / "npsauv-baseline.toml", "--set", "z_GB=0.19802", "--no-direct", "--json", "-")
    assert r.code == 0, r.err
    assert r.err == "", r.err
    data = r.json()
    assert data["solver_failures"] == 0 and data["solver_status"] in ("optimal", "optimal_inaccurate")
    lo, hi = data["certified"]
    assert data["verified"][0] <= lo < 1 < hi <= data["verified"][1]
