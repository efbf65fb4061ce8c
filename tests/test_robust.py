"""linear.robust: the proven speed interval over the coefficient bands (issue 22).

Every claim is checked against the exact test: the Routh-Hurwitz status of the
closed-loop polynomial of the vehicle in question (the exact core's own test), and its
eigenvalues."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from workbench.errors import InputError
from workbench.linear.charpoly import charpoly_basis, charpoly_magnitudes
from workbench.linear.crossings import find_crossings
from workbench.linear.robust import cell_bounds, charpoly, pencil, robust_interval
from workbench.linear.stability import STABLE, UNSTABLE, hurwitz_status
from workbench.model.control_law import design_gains
from workbench.model.design import load_design
from workbench.model.dynamics import reduced_model
from workbench.numerics.intervals import Dual, Interval

DESIGNS = Path(__file__).resolve().parents[1] / "designs"
FEW = ["M_w", "M_q", "Z_delta", "M_delta"]


@pytest.fixture(scope="module")
def lqr():
    return load_design(DESIGNS / "suboff-lqr.toml")


@pytest.fixture(scope="module")
def lqr_few(lqr):
    """The LQR design proven over four coefficients' bands."""
    return robust_interval(lqr, coefficients=FEW)


def _exact_status(design, K, names, mu, u) -> int:
    """The exact core's Hurwitz status of the vehicle ``mu`` at U/U0 = u (1 stable, -1
    unstable, 0 unresolved)."""
    d = replace(design, vehicle=design.vehicle.scaled(dict(zip(names, mu, strict=True))))
    m = reduced_model(d)
    P0, PK = charpoly_basis(m, len(K))
    c = P0 + np.tensordot(K, PK, axes=(0, 0))
    return int(hurwitz_status(c, charpoly_magnitudes(m, K), [u])[0])


def test_the_pencil_is_the_exact_cores_characteristic_polynomial(lqr):
    K = design_gains(lqr)
    names = [k for k, _ in lqr.vehicle.bands]
    pc = pencil(lqr, names, K)
    rng = np.random.default_rng(2)
    for _ in range(20):
        mu = rng.uniform(0.8, 1.2, len(names))
        u = rng.uniform(0.1, 2.0)
        a = charpoly(pc, Dual(Interval.of(np.array([u]))), [Dual(Interval.of(np.array([x]))) for x in mu])
        got = np.array([x.value.lo[0] for x in a])
        d = replace(lqr, vehicle=lqr.vehicle.scaled(dict(zip(names, mu, strict=True))))
        P0, PK = charpoly_basis(reduced_model(d), 4)
        ref = (P0 + np.tensordot(K, PK, axes=(0, 0))) @ u ** np.arange(P0.shape[1])
        np.testing.assert_allclose(got / got[-1], ref, rtol=1e-11, atol=1e-14 * np.abs(ref).max())
        assert got[-1] == pytest.approx(reduced_model(d).D_v, rel=1e-12)  # the leading coefficient is D_v


_LQR = load_design(DESIGNS / "suboff-lqr.toml")
_LQR_FEW = (_LQR, design_gains(_LQR), pencil(_LQR, FEW, design_gains(_LQR)))


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(0.5, 1.5), min_size=4, max_size=4), st.floats(0.15, 2.0), st.floats(0.0, 0.05))
def test_the_enclosures_never_contradict_the_exact_test(mu, u, w):
    """A cell around a vehicle in or out of the box: where every condition's lower bound
    is positive the exact test says stable; where one's upper bound is negative, unstable."""
    lqr, K, pc = _LQR_FEW
    lo = np.r_[u, np.array(mu) * (1 - w)][:, None]
    hi = np.r_[u * (1 + w), np.array(mu) * (1 + w)][:, None]
    b = cell_bounds(pc, lo, hi)
    exact = _exact_status(lqr, K, FEW, list(np.array(mu) * (1 + w / 2)), u * (1 + w / 2))
    if np.all(b[0] > 0):
        assert exact == STABLE
    if np.any(b[1] < 0):
        assert exact == UNSTABLE


def test_every_vehicle_in_the_box_is_stable_on_the_proven_interval(lqr, lqr_few):
    r = lqr_few
    assert r.status == "proven"
    lo, hi = r.proven_interval
    K = np.array(r.K)
    rng = np.random.default_rng(11)
    box = np.array([[a, b] for _, a, b in r.box])
    for _ in range(200):
        mu = rng.uniform(box[:, 0], box[:, 1])
        if rng.uniform() < 0.3:  # the vertices are where the worst vehicles are
            mu = np.where(rng.uniform(size=len(mu)) < 0.5, box[:, 0], box[:, 1])
        u = rng.uniform(lo, hi) if rng.uniform() < 0.7 else (lo + 1e-9 if rng.uniform() < 0.5 else hi - 1e-9)
        assert _exact_status(lqr, K, FEW, mu, u) == STABLE, (mu, u)


def test_the_worst_vehicles_found_are_unstable_just_outside(lqr, lqr_few):
    r = lqr_few
    K = np.array(r.K)
    names = [n for n, _, _ in r.box]
    assert r.worst_found[0] <= r.proven_interval[0] and r.proven_interval[1] <= r.worst_found[1]
    assert r.gap <= 0.005  # the target
    mu = [r.worst_vehicles["lower"][n] for n in names]
    assert _exact_status(lqr, K, names, mu, r.worst_found[0] - 1e-6) == UNSTABLE


def test_a_box_of_one_point_gives_the_nominal_interval(lqr):
    r = robust_interval(lqr, coefficients=FEW, scale=0.0, gap=1e-10)
    nominal = find_crossings(lqr).stable_interval()
    assert r.status == "proven"
    assert r.proven_interval[0] == pytest.approx(nominal[0], abs=1e-9)
    assert r.proven_interval[0] >= nominal[0]  # sound: never wider than the truth
    assert r.proven_interval[1] == lqr.u_ratio_range[1] and nominal[1] is None  # stable to the window's edge


def test_the_papers_baseline_is_not_robust_at_U0_and_the_counterexample_is_real():
    d = load_design()
    r = robust_interval(d)
    assert r.status == "not_robust_at_U0" and r.proven_interval is None
    c = r.counterexample
    names = list(c["multipliers"])
    mu = list(c["multipliers"].values())
    box = {n: (a, b) for n, a, b in r.box}
    assert all(box[n][0] <= m <= box[n][1] for n, m in zip(names, mu, strict=True))  # a vehicle of the box
    K = design_gains(d)
    assert _exact_status(d, K, names, mu, 1.0) == UNSTABLE and c["max_real_eig"] > 0
    from workbench.linear.eigen import closed_loop_eigenvalues

    v = replace(d, vehicle=d.vehicle.scaled(dict(zip(names, mu, strict=True))))
    assert np.max(closed_loop_eigenvalues(v, 1.0, K=K).real) == pytest.approx(c["max_real_eig"], rel=1e-6)


def test_a_box_so_wide_that_U0_is_unstable_gives_an_unstable_counterexample(lqr):
    """The LQR design, proven over the file's bands, is not robust when they are eight
    times as wide: the counterexample lies in the box and is unstable by the exact core's
    test and by its eigenvalues."""
    r = robust_interval(lqr, scale=8.0)
    assert r.status == "not_robust_at_U0" and r.proven_interval is None
    c = r.counterexample
    names, mu = list(c["multipliers"]), list(c["multipliers"].values())
    box = {n: (a, b) for n, a, b in r.box}
    assert all(box[n][0] <= m <= box[n][1] for n, m in zip(names, mu, strict=True))
    assert c["verified"] and _exact_status(lqr, np.array(r.K), names, mu, c["u_ratio"]) == UNSTABLE
    assert max(e["re"] for e in c["eigenvalues"]) == pytest.approx(c["max_real_eig"], rel=1e-9)
    assert c["max_real_eig"] > 0


def test_one_coefficient_against_a_dense_scan(lqr):
    """The box of Z_delta alone: the robust lower end is the largest reversal speed over
    the band; a dense scan of the band brackets it with the proof."""
    r = robust_interval(lqr, coefficients=["Z_delta"])
    K = design_gains(lqr)
    (name, a, b), = r.box
    scan = []
    for x in np.linspace(a, b, 61):
        v = replace(lqr, vehicle=lqr.vehicle.scaled({name: x}))
        scan.append(find_crossings(v, K=K).stable_interval()[0])
    worst = max(scan)
    assert r.worst_found[0] <= worst + 1e-12 <= r.proven_interval[0] + 1e-12
    assert r.proven_interval[0] - worst <= r.gap + 1e-6


def test_the_result_is_strict_json_with_the_contracts_keys(lqr_few):
    d = lqr_few.to_dict()
    json.dumps(d, allow_nan=False)
    for k in ("design", "box", "u_ratio_range", "status", "proven_interval", "worst_found", "counterexample",
              "cells", "elapsed_s"):
        assert k in d
    assert d["cells"] > 0 and d["elapsed_s"] > 0 and d["box"]["M_w"] == [0.95, 1.05]


def test_bad_boxes_are_refused_in_one_line(lqr):
    with pytest.raises(InputError, match="no uncertainty band"):
        robust_interval(lqr, coefficients=["Iy_prime"])
    with pytest.raises(InputError, match="multiplier positive"):
        robust_interval(lqr, scale=11.0)


def test_the_cli_writes_the_json_and_refuses_bad_input(cli, tmp_path):
    out, fig = tmp_path / "r.json", tmp_path / "r.png"
    r = cli("robust", str(DESIGNS / "suboff-lqr.toml"), "--coefficients", "M_w,M_q", "--json", str(out), "-o", str(fig))
    assert r.code == 0, r.err
    assert json.loads(out.read_text())["status"] == "proven"
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for bad in (["--coefficients", "X_w"], ["--coefficients", "M_w,M_w"], ["--scale", "-1"], ["--max-cells", "0"]):
        r = cli("robust", *bad, "--json", str(tmp_path / "bad.json"))
        assert r.code == 2 and "Traceback" not in r.err and len(r.err.strip().splitlines()) == 1, bad
        assert not (tmp_path / "bad.json").exists()


def test_compare_states_the_proof_per_design(cli):
    r = cli("compare", str(DESIGNS / "suboff-baseline.toml"), "--robust", "--json", "-")
    assert r.code == 0, r.err
    rob = json.loads(r.out)["summaries"][0]["robust"]
    assert rob["status"] == "not_robust_at_U0" and rob["counterexample"]["max_real_eig"] > 0
    plain = cli("compare", str(DESIGNS / "suboff-baseline.toml"), "--json", "-")
    assert json.loads(plain.out)["summaries"][0]["robust"] is None  # the key is there, not computed


@pytest.mark.parametrize("per_u", [False, True])
def test_a_decay_is_proven_on_the_shifted_polynomial(lqr, per_u):
    """--decay: every pole of every vehicle of the box left of -sigma (or -sigma U/U0) on
    the proven interval, by eigenvalues; the nominal vehicle's own limit lies outside."""
    from workbench.linear.eigen import closed_loop_eigenvalues

    sigma = 0.02
    r = robust_interval(lqr, coefficients=["M_w", "M_q"], decay=sigma, decay_per_u=per_u)
    assert r.status == "proven" and r.to_dict()["decay"] == {"sigma": sigma, "per_u_ratio": per_u}
    lo, hi = r.proven_interval
    assert r.nominal_interval[0] <= lo and r.gap <= 0.005
    K = np.array(r.K)
    rng = np.random.default_rng(4)
    for _ in range(60):
        mu = np.where(rng.uniform(size=2) < 0.5, [0.95, 0.9], [1.05, 1.1])
        u = rng.uniform(lo, min(hi, 1.5))
        v = replace(lqr, vehicle=lqr.vehicle.scaled({"M_w": mu[0], "M_q": mu[1]}))
        assert np.max(closed_loop_eigenvalues(v, u, K=K).real) < -sigma * (u if per_u else 1.0)


def test_the_sweep_states_the_proof_beside_the_samples(tmp_path):
    """A sweep over the LQR design's bands: every drawn vehicle stable at a speed of the
    proven interval is what the proof promises; the summary carries the proof."""
    from workbench.synthesis.executors import SerialExecutor
    from workbench.synthesis.store import SweepStore
    from workbench.synthesis.sweep import load_spec, run_sweep, summarize

    p = tmp_path / "s.toml"
    p.write_text(f'name = "lqr-unc"\ndesign = "{DESIGNS / "suboff-lqr.toml"}"\nseed = 1\n'
                 '[uncertainty]\ndraws = 12\nmethod = "lhs"\ncoefficients = ["M_w", "M_q"]\n[worst_case]\nstarts = 0\n')
    spec = load_spec(p)
    with SweepStore(tmp_path / "s.sqlite") as st:
        run_sweep(spec, st, SerialExecutor())
        s = summarize(spec, st)
    pt = s.points[0]
    assert pt.proven["status"] == "proven"
    lo, hi = pt.proven["proven_interval"]
    inside = (s.u_ratio > lo) & (s.u_ratio < hi)
    assert np.all(pt.p_stable[inside] == 1.0)  # no sampled vehicle contradicts the proof
    assert "proven over the box" in s.text()


def test_every_controller_type_is_proven_with_its_own_gains(lqr, lqr_few):
    """Explicit gains equal to the LQR's give the LQR's proof; integral action (five
    states) is proven with its fifth gain, and its answer agrees with the exact test."""
    from workbench.model.controllers import Explicit

    ex = replace(lqr, controller=Explicit(K=tuple(design_gains(lqr))))
    r = robust_interval(ex, coefficients=FEW)
    assert r.proven_interval == lqr_few.proven_interval and r.K == lqr_few.K
    integral = load_design(DESIGNS / "suboff-integral.toml")
    ri = robust_interval(integral, coefficients=["M_w"], scale=0.2)
    K = design_gains(integral)
    assert len(ri.K) == 5
    if ri.status == "proven":
        lo, hi = ri.proven_interval
        for u in np.linspace(lo, hi, 9)[1:-1]:
            for m in (1 - 0.01, 1 + 0.01):
                assert _exact_status(integral, K, ["M_w"], [m], u) == STABLE
    else:
        c = ri.counterexample
        assert _exact_status(integral, K, ["M_w"], [c["multipliers"]["M_w"]], c["u_ratio"]) == UNSTABLE


def _tiny_sweep(folder, gains="nominal"):
    folder.mkdir(exist_ok=True)
    p = folder / "tiny.toml"
    p.write_text(f'name = "tiny"\ndesign = "{DESIGNS / "suboff-lqr.toml"}"\nseed = 3\n[uncertainty]\ndraws = 16\n'
                 f'coefficients = ["M_w", "M_q"]\ngains = "{gains}"\n[outputs]\ncriticality = false\n'
                 '[worst_case]\nstarts = 0\n')
    return p


def test_robust_beside_a_sweep_draws_the_sampled_share_and_agrees_with_it(cli, tmp_path):
    """``robust --sweep``: the proof over the sweep's own box, its P(stable) beside it;
    no sampled vehicle is unstable on the proven interval (the proof and the samples
    answer the same question); the figure is written."""
    spec, out, fig = _tiny_sweep(tmp_path), tmp_path / "r.json", tmp_path / "r.png"
    r = cli("robust", "--sweep", str(spec), "--quiet", "--json", str(out), "-o", str(fig))
    assert r.code == 0, r.err
    d = json.loads(out.read_text())
    assert d["status"] == "proven" and set(d["box"]) == {"M_w", "M_q"}
    sm = d["sampled"]
    assert sm["spec"] == "tiny" and sm["draws"] == 16 and len(sm["u_ratio"]) == len(sm["p_stable"])
    u, p = np.array(sm["u_ratio"]), np.array(sm["p_stable"])
    lo, hi = d["proven_interval"]
    assert np.all(p[(u >= lo) & (u <= hi)] == 1.0)
    assert sm["p_stable_U0_ci"][0] <= sm["p_stable_U0"] <= sm["p_stable_U0_ci"][1]
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "sampled (sweep tiny, 16 draws)" in r.out


def test_robust_beside_a_sweep_refuses_what_does_not_fit(cli, tmp_path):
    spec = _tiny_sweep(tmp_path)
    for bad in (["--sweep", str(spec), str(DESIGNS / "suboff-lqr.toml")], ["--sweep", str(spec), "--scale", "0.5"],
                ["--sweep", str(spec), "--coefficients", "M_w"], ["--sweep", str(spec), "--point", "3"],
                ["--point", "1"], ["--sweep", str(_tiny_sweep(tmp_path / "retuned", gains="retuned"))],
                ["--sweep", str(tmp_path / "missing.toml")]):
        r = cli("robust", *bad, "--json", str(tmp_path / "bad.json"))
        assert r.code == 2 and "Traceback" not in r.err and len(r.err.strip().splitlines()) == 1, (bad, r.err)
        assert not (tmp_path / "bad.json").exists()


def test_the_sampled_share_is_decided_by_the_exact_conditions_and_agrees_with_eigenvalues():
    """20,000 uniform draws of the baseline's box at U0 (the README's sampled figure):
    the exact conditions decide every draw, and the eigenvalues agree draw by draw."""
    from workbench.linear.robust import max_real_eigenvalue, sampled_share
    from workbench.model.loop import Loop

    d = load_design(DESIGNS / "suboff-baseline.toml")
    s = sampled_share(d, draws=20_000, seed=0)
    assert s.undecided == 0 and s.stable + s.unstable == s.draws
    names = [n for n, _, _ in s.box]
    lo, hi = np.array([a for _, a, _ in s.box]), np.array([b for _, _, b in s.box])
    mu = np.random.default_rng(0).uniform(lo[:, None], hi[:, None], (len(names), s.draws))
    re = max_real_eigenvalue(pencil(d, names, Loop.of(d).gains), np.ones(s.draws), mu)
    assert int((re < 0).sum()) == s.stable
    # the 20,000 independent draws: 78.2 +- 0.3 %; a different seed stays within 4 standard errors
    assert abs(s.share - 0.782) < 4 * s.to_dict()["standard_error"]
    assert json.loads(json.dumps(s.to_dict(), allow_nan=False))["draws"] == 20_000
