"""Sweeps and coefficient uncertainty (issue 12): the same store from every engine, a
killed sweep resumes to the same store, bad specifications are refused before any work,
zero bands reproduce the single design exactly, and the robust answers agree with
direct tests (eigenvalues of the perturbed closed loop, finite differences)."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from workbench.linear.crossings import find_crossings
from workbench.linear.eigen import closed_loop_eigenvalues
from workbench.model.control_law import design_gains
from workbench.model.design import load_design
from workbench.synthesis.executors import ProcessExecutor, SerialExecutor
from workbench.synthesis.store import SweepStore
from workbench.synthesis.sweep import case_rows, load_spec, perturbed, run_sweep, summarize, to_pandas, write_csv

ROOT = Path(__file__).parent.parent


def _spec(tmp_path, text: str, name: str = "s.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


UNC = """
name = "unc"
seed = 3
[uncertainty]
draws = {draws}
method = "{method}"
[outputs]
criticality = {crit}
[worst_case]
starts = {starts}
"""


def _unc(tmp_path, draws=24, method="lhs", crit="true", starts=0, name="s.toml"):
    return load_spec(_spec(tmp_path, UNC.format(draws=draws, method=method, crit=crit, starts=starts), name))


def test_vehicle_bands_come_from_roddy_appendix_c():
    """The SUBOFF preset's bands are Roddy's Appendix C (static 4-5 %, rotary about 10 %,
    stern planes about 6 %, added mass about 7 %, m' about 2 %), each with its source."""
    v = load_design().vehicle
    b = dict(v.bands)
    assert b["Z_w"] == b["M_w"] == 0.05 and b["Z_q"] == b["M_q"] == 0.10
    assert b["Z_delta"] == b["M_delta"] == 0.06 and b["Z_wdot"] == 0.07 and b["m_prime"] == 0.02
    assert all(v.provenance[f"uncertainty.{k}"].source == "roddy1990" for k in b)


def test_zero_bands_reproduce_the_single_design_exactly(tmp_path):
    """scale = 0: every draw is the nominal vehicle, and every case's crossings and
    interval are those of find_crossings on the design point, bit for bit; likewise for
    each point of a z_GB grid."""
    p = _spec(tmp_path, """
seed = 1
[parameters]
z_GB = [0.03, 0.06]
[uncertainty]
draws = 3
scale = 0.0
""")
    spec = load_spec(p)
    with SweepStore(tmp_path / "s.sqlite") as st:
        run_sweep(spec, st, SerialExecutor())
        rows = st.get(c.key for c in spec.cases())
    base = load_design()
    for c in spec.cases():
        res = rows[c.key][1]
        cs = find_crossings(base.with_(**dict(c.params)))
        assert (res["lo"], res["hi"]) == (cs.stability.lo, cs.stability.hi)
        assert [x["u_ratio"] for x in res["crossings"]] == [x.u_ratio for x in cs.crossings]
        assert [x["kind"] for x in res["crossings"]] == [x.kind for x in cs.crossings]


def test_serial_pool_and_dask_give_the_same_store(tmp_path):
    """The same seed gives the same store on one process, on a pool of two and on a
    Dask LocalCluster (loopback only): same keys, same results, to the byte."""
    distributed = pytest.importorskip("distributed")
    from workbench.synthesis.executors import DaskExecutor

    spec = _unc(tmp_path, draws=30)
    dumps = []
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        for name, make in (("serial", SerialExecutor), ("pool", lambda: ProcessExecutor(2)),
                           ("dask", lambda: DaskExecutor(cluster.scheduler_address))):
            ex = make()
            try:
                with SweepStore(tmp_path / f"{name}.sqlite") as st:
                    r = run_sweep(spec, st, ex)
                    assert r.computed == 31 and r.errors == 0
                    dumps.append(st.dump())
            finally:
                ex.close()
    assert dumps[0] == dumps[1] == dumps[2] and len(dumps[0]) == 31


def test_dask_scheduler_that_does_not_answer_is_one_line(cli, tmp_path, monkeypatch):
    pytest.importorskip("distributed")
    from workbench.synthesis.executors import DaskExecutor

    monkeypatch.setattr(DaskExecutor, "connect_timeout", 1.0)
    p = _spec(tmp_path, UNC.format(draws=2, method="lhs", crit="false", starts=0))
    r = cli("sweep", p, "--scheduler", "tcp://127.0.0.1:9", "--quiet")
    assert r.code == 2 and "Dask scheduler" in r.err and len(r.err.strip().splitlines()) == 1


@pytest.mark.parametrize("address", ["garbage", "http://x:1", "inproc://", "tcp://[::1", "ucx://x:1",
                                     "tcp://127.0.0.1", "tcp://127.0.0.1:0", "tcp://127.0.0.1:99999", "tcp://:8786"])
def test_scheduler_address_checked_before_anything_connects(cli, tmp_path, address):
    """Issue 19 item 12 / issue 20 item 10: a malformed address is one line, exit 2, and
    leaves no store."""
    p = _spec(tmp_path, UNC.format(draws=2, method="lhs", crit="false", starts=0))
    r = cli("sweep", p, "--scheduler", address, "--quiet")
    assert r.code == 2 and "--scheduler" in r.err and len(r.err.strip().splitlines()) == 1, r.err
    assert not Path(p).with_suffix(".sqlite").exists()


def test_a_port_that_is_not_a_dask_scheduler_is_one_line_and_leaves_no_store(cli, tmp_path, monkeypatch):
    """Issue 19 item 12: a loopback server that answers like an HTTP server (not Dask)
    made Dask allocate 3 EiB and print a traceback after 20 s, leaving a store."""
    pytest.importorskip("distributed")
    import socket
    import threading

    from workbench.synthesis.executors import DaskExecutor

    monkeypatch.setattr(DaskExecutor, "connect_timeout", 3.0)
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(4)
    srv.settimeout(10.0)
    stop = threading.Event()

    def serve():  # bounded: at most 4 connections, each answered once, for at most 10 s
        for _ in range(4):
            if stop.is_set():
                break
            try:
                conn, _ = srv.accept()
            except OSError:
                break
            with conn:
                conn.sendall(b"HTTP/1.1 200 OK\r\nContent-Length: 2\r\n\r\nok" * 64)
        srv.close()

    t = threading.Thread(target=serve, daemon=True)
    t.start()
    port = srv.getsockname()[1]
    p = _spec(tmp_path, UNC.format(draws=2, method="lhs", crit="false", starts=0))
    try:
        r = cli("sweep", p, "--scheduler", f"tcp://127.0.0.1:{port}", "--quiet")
    finally:
        stop.set()
    assert r.code == 2 and "Dask scheduler" in r.err and len(r.err.strip().splitlines()) == 1, r.err
    assert "Traceback" not in r.err
    assert not Path(p).with_suffix(".sqlite").exists()


def _count(path: Path) -> int:
    try:
        con = sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=1)
        try:
            return int(con.execute("SELECT COUNT(*) FROM cases").fetchone()[0])
        finally:
            con.close()
    except sqlite3.Error:
        return 0


def test_a_killed_sweep_resumes_to_the_same_store(tmp_path):
    """SIGKILL mid-run, then the same command again: the store equals an uninterrupted
    run's (no duplicate, no partial row), and the second run reuses what the first one
    stored."""
    spec_path = _spec(tmp_path, UNC.format(draws=600, method="lhs", crit="true", starts=0))
    killed = tmp_path / "killed.sqlite"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = [sys.executable, "-m", "workbench", "sweep", str(spec_path), "--store", str(killed), "--workers", "2",
           "--quiet"]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.time()
    while _count(killed) < 60 and time.time() - t0 < 120 and proc.poll() is None:
        time.sleep(0.05)
    assert proc.poll() is None, "the sweep finished before it could be killed"
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    partial = _count(killed)
    assert 0 < partial < 601
    r = subprocess.run(cmd + ["--json", str(tmp_path / "r.json")], env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    run = json.loads((tmp_path / "r.json").read_text())["run"]
    assert run["reused"] >= partial and run["reused"] + run["computed"] == 601
    spec = load_spec(spec_path)
    with SweepStore(tmp_path / "whole.sqlite") as whole:
        run_sweep(spec, whole, SerialExecutor())
        ref = whole.dump()
    with SweepStore(killed) as st:
        got = st.dump()
    assert got == ref
    assert all(json.loads(res)["status"] for _, _, res, _ in got)


def test_a_changed_spec_recomputes_only_what_changed(tmp_path):
    """More random draws reuse the earlier ones (same seed, same stream); other outputs
    change every key."""
    a, b = _unc(tmp_path, draws=10, method="random", name="a.toml"), _unc(tmp_path, draws=16, method="random",
                                                                           name="b.toml")
    with SweepStore(tmp_path / "s.sqlite") as st:
        assert run_sweep(a, st, SerialExecutor()).computed == 11
        r = run_sweep(b, st, SerialExecutor())
        assert (r.reused, r.computed) == (11, 6)
        c = _unc(tmp_path, draws=10, method="random", crit="false", name="c.toml")
        assert run_sweep(c, st, SerialExecutor()).computed == 11


@pytest.mark.parametrize("body, key, words", [
    ('[parameters]\nzGB = [0.03]', "parameters.zGB", "unknown parameter"),
    ('[parameters]\nz_GB = { range = [0.05, 0.05] }', "parameters.z_GB.range", "empty"),
    ('[parameters]\nz_GB = []', "parameters.z_GB", "empty"),
    ('[parameters]\nz_GB = { range = [-0.02, 0.05] }', "parameters.z_GB", "no valid design"),
    ('[uncertainty]\ndraws = 5\nbands = { M_w = -0.05 }', "uncertainty.bands.M_w", ">= 0"),
    ('[uncertainty]\ndraws = 5\nbands = { M_w = 1.5 }', "uncertainty.bands.M_w", "below 100 %"),
    ('[uncertainty]\ndraws = 5\nscale = -1', "uncertainty.scale", "from 0 to 100"),
    ('[uncertainty]\ndraws = 5\ncoefficients = ["M_x"]', "uncertainty.coefficients", "unknown coefficient"),
    ('[uncertainty]\ndraws = 5\ncoefficients = ["Iy_prime"]', "uncertainty.coefficients", "has no band"),
    ('[uncertainty]\ndraws = 5\ncoefficients = ["M_q"]\nbands = { M_q = 0.95 }', "uncertainty.bands.M_q",
     "unstable at every speed"),
    ('[sampling]\nmethod = "lhs"\n[parameters]\nz_GB = [0.03, 0.05]', "parameters.z_GB", "range"),
    ('seed = -4', "seed", ">= 0"),
    ('[uncertainty]\ndraws = 2.5', "uncertainty.draws", "whole number"),
    ('[outputs]\nregion = 2', "outputs.region", "4 to 400"),
    ('[colour]\nx = 1', "colour", "unknown"),
])
def test_bad_specs_are_refused_with_one_line_before_any_work(cli, tmp_path, body, key, words):
    p = _spec(tmp_path, body + "\n")
    r = cli("sweep", p, "--quiet")
    assert r.code == 2, r.out
    assert len(r.err.strip().splitlines()) == 1 and "Traceback" not in r.err
    assert key in r.err and words in r.err and str(p) in r.err
    assert not (tmp_path / "s.sqlite").exists()  # refused before the store was opened


def _direct_stable(design, K, u) -> bool:
    return bool(np.max(closed_loop_eigenvalues(design, u, K=K).real) < 0)


def test_probability_of_stability_is_the_direct_eigenvalue_test(tmp_path):
    """P(stable at U/U0) from the stored intervals equals the share of draws whose
    perturbed closed loop, flown with the nominal gains, has every eigenvalue in the left
    half-plane there; the nominal answer is the design's own."""
    spec = _unc(tmp_path, draws=40, crit="false")
    with SweepStore(tmp_path / "s.sqlite") as st:
        run_sweep(spec, st, SerialExecutor())
        summ = summarize(spec, st)
    p = summ.points[0]
    base = load_design()
    K = design_gains(base)
    draws = [c for c in spec.cases() if c.draw > 0]
    for u in (0.3, 0.7, 0.95, 1.0, 1.04, 1.1):
        j = int(np.argmin(np.abs(summ.u_ratio - u)))
        uu = float(summ.u_ratio[j])
        direct = np.mean([_direct_stable(perturbed(base, dict(c.multipliers)), K, uu) for c in draws])
        assert p.p_stable[j] == pytest.approx(direct, abs=1e-12), uu
    assert p.nominal["hi"] == pytest.approx(find_crossings(base).stability.hi, abs=0)
    assert 0 <= p.p_stable_U0 <= 1


def test_rank_correlation_agrees_with_finite_differences(tmp_path):
    """The coefficients that move the upper end most (Spearman) move it the same way in
    a one-at-a-time finite difference of the exact analysis (M_w first, as the report's
    one-at-a-time sensitivity says)."""
    spec = _unc(tmp_path, draws=80, crit="false")
    with SweepStore(tmp_path / "s.sqlite") as st:
        run_sweep(spec, st, ProcessExecutor(2))
        summ = summarize(spec, st)
    sens = summ.points[0].sensitivity
    top = sorted(sens, key=lambda k: -abs(sens[k]["hi"]))[:2]
    assert top[0] == "M_w"
    base = load_design()
    K = design_gains(base)
    for k in top:
        h = 0.01
        up = find_crossings(perturbed(base, {k: 1 + h}), K=K).stability.hi
        dn = find_crossings(perturbed(base, {k: 1 - h}), K=K).stability.hi
        assert np.sign(up - dn) == np.sign(sens[k]["hi"])


def test_worst_case_found_is_checked_by_the_exact_analysis(tmp_path):
    """The worst upper end found lies in the box, is no better than the worst draw, and
    re-analysed exactly from its multipliers gives the interval reported."""
    spec = _unc(tmp_path, draws=20, crit="false", starts=1)
    with SweepStore(tmp_path / "s.sqlite") as st:
        run_sweep(spec, st, SerialExecutor())
        summ = summarize(spec, st)
        again = summarize(spec, st)  # cached in the store
    w = summ.points[0].worst["hi"]
    assert again.points[0].worst == summ.points[0].worst
    bands = dict(spec.bands)
    assert all(abs(f - 1) <= bands[k] + 1e-12 for k, f in w["multipliers"].items())
    base = load_design()
    cs = find_crossings(perturbed(base, w["multipliers"]), K=design_gains(base))
    assert cs.stability.status == w["status"]
    if w["status"] == "stable":
        assert cs.stability.hi == pytest.approx(w["hi"], abs=1e-12)
        assert w["margin"] <= summ.points[0].hi_quantiles["5"] - 1 + 1e-12


def test_exports_csv_and_pandas(tmp_path, cli):
    p = _spec(tmp_path, UNC.format(draws=8, method="lhs", crit="true", starts=0))
    out, csv_path, fig = tmp_path / "s.json", tmp_path / "s.csv", tmp_path / "s.png"
    r = cli("sweep", p, "--workers", "1", "--json", out, "--csv", csv_path, "-o", fig, "--quiet")
    assert r.code == 0, r.err
    assert fig.exists()
    d = json.loads(out.read_text())  # strict JSON
    assert set(d) >= {"spec", "run", "points", "u_ratio"} and d["run"]["computed"] == 9
    assert set(d["points"][0]) >= {"p_stable_U0", "hi_quantiles", "lo_quantiles", "p_stable", "sensitivity"}
    lines = csv_path.read_text().splitlines()
    assert len(lines) == 10 and "x_M_w" in lines[0] and "hi_criticality" in lines[0]
    spec = load_spec(p)
    with SweepStore(tmp_path / "s.sqlite") as st:
        rows = case_rows(spec, st)
        write_csv(rows, tmp_path / "again.csv")
        pytest.importorskip("pandas")
        df = to_pandas(spec, st)
    assert len(df) == 9 and df["status"].notna().all()
    assert (tmp_path / "again.csv").read_text() == csv_path.read_text()


def test_design_grid_and_region_output(tmp_path):
    """A grid over T_C' with region data: the region I share of the nominal point is
    the stable share of the map the strips give, and the probability map is in [0, 1]."""
    p = _spec(tmp_path, """
[parameters]
T_C = [4.75, 8.0]
[uncertainty]
draws = 4
[outputs]
region = 8
criticality = false
[worst_case]
starts = 0
""")
    spec = load_spec(p)
    with SweepStore(tmp_path / "s.sqlite") as st:
        run_sweep(spec, st, SerialExecutor())
        summ = summarize(spec, st)
    assert len(summ.points) == 2 and summ.T_C_levels is not None
    pm = summ.points[0].p_map
    assert pm.shape == (8, len(summ.u_ratio)) and pm.min() >= 0 and pm.max() <= 1
    assert summ.points[0].region_I["50"] > 0
    assert "sweep" in summ.text()


def test_sobol_indices_rank_M_w_first(tmp_path):
    """Method "sobol" (SALib's Saltelli design): the total Sobol index of the margin
    above U0 ranks M_w first, as the rank correlation does, and each total index is at
    least its first-order index (within SALib's confidence)."""
    pytest.importorskip("SALib")
    spec = _unc(tmp_path, draws=32, method="sobol", crit="false", starts=0)
    assert len(spec.cases()) == 1 + 32 * (len(spec.bands) + 2)
    with SweepStore(tmp_path / "s.sqlite") as st:
        run_sweep(spec, st, ProcessExecutor(2))
        summ = summarize(spec, st)
    sob = summ.points[0].sobol
    assert max(sob, key=lambda k: sob[k]["ST"]) == "M_w"
    assert all(v["ST"] >= v["S1"] - 2 * v["ST_conf"] - 0.05 for v in sob.values())


def test_retuned_gains_place_every_draw_at_minus_one_over_T_C(tmp_path):
    """gains = "retuned": each draw's autopilot is designed on its own coefficients, so
    every draw is stable at U0 with its poles at -1/T_C there (a 4-fold root, checked on
    the characteristic polynomial); with the nominal gains some draws are not stable."""
    from workbench.model.control_law import desired_coefficients
    from workbench.model.dynamics import reduced_model
    from workbench.model.plant import closed_loop_matrix

    text = UNC.format(draws=30, method="lhs", crit="false", starts=0)
    spec_r = load_spec(_spec(tmp_path, text.replace("[outputs]", 'gains = "retuned"\n[outputs]'), "r.toml"))
    spec_n = load_spec(_spec(tmp_path, text, "n.toml"))
    with SweepStore(tmp_path / "s.sqlite") as st:
        run_sweep(spec_r, st, SerialExecutor())
        run_sweep(spec_n, st, SerialExecutor())
        pr, pn = summarize(spec_r, st).points[0], summarize(spec_n, st).points[0]
    assert pr.p_stable_U0 == 1.0 and pn.p_stable_U0 < 1.0
    base = load_design()
    for c in spec_r.cases()[1:6]:
        d = perturbed(base, dict(c.multipliers))
        m = reduced_model(d)
        poly = np.real(np.poly(closed_loop_matrix(m, design_gains(d), d.U0)))
        np.testing.assert_allclose(poly, desired_coefficients(d.T_C, d.U0, m.L), rtol=1e-8, atol=1e-12)


def test_tolerance_and_simulation_outputs(tmp_path):
    """The optional nonlinear outputs: the nominal case's disturbance tolerance is the
    single design's (same speeds), and a simulation inside the stable range converges."""
    from workbench.timedomain.tolerance import disturbance_tolerance

    p = _spec(tmp_path, """
[uncertainty]
draws = 0
[outputs]
criticality = false
tolerance = 1
simulate = [0.9]
[worst_case]
starts = 0
""")
    spec = load_spec(p)
    with SweepStore(tmp_path / "s.sqlite") as st:
        run_sweep(spec, st, SerialExecutor())
        got = st.get(c.key for c in spec.cases())
    nominal = got[spec.cases()[0].key][1]
    assert nominal["simulations"] == [{"u_ratio": 0.9, "outcome": "converged"}]
    tol = disturbance_tolerance(load_design(), n_speeds=1, duration=1000.0, cycles=False)
    # the smallest over the simulated speeds (the boundary points, exactly 0, left out)
    th = [q.theta_deg for q in tol.points if q.theta_deg is not None and not q.at_boundary]
    assert nominal["tolerance"]["min_theta_deg"] == (min(th) if th else None) == tol.smallest()["min_theta_deg"]


def test_latin_hypercube_and_spearman_match_their_definitions():
    """One point per stratum on every axis; the rank correlation equals scipy's
    (ties included)."""
    from scipy.stats import spearmanr

    from workbench.synthesis.sweep import latin_hypercube, spearman

    x = latin_hypercube(50, 3, np.random.default_rng(0))
    assert x.shape == (50, 3) and np.all((x >= 0) & (x < 1))
    for j in range(3):
        assert sorted(np.floor(x[:, j] * 50).astype(int)) == list(range(50))
    rng = np.random.default_rng(1)
    a, b = rng.integers(0, 6, 40).astype(float), rng.normal(size=40)
    assert spearman(a, b) == pytest.approx(spearmanr(a, b).statistic, abs=1e-12)


@pytest.mark.parametrize("args, words", [
    (["sweep", "/nonexistent/s.toml"], "no such file"),
    (["sweep", "{tmp}"], "is a folder"),
    (["sweep", "{spec}", "--store", "{tmp}"], "must be a file"),
    (["sweep", "{spec}", "--workers", "0"], "from 1 to 1024"),
    (["sweep", "{spec}", "--csv", "{tmp}/x.txt"], ".csv"),
    (["report", "--sweep", "/nonexistent/s.toml", "-o", "{tmp}/r.pdf", "--quiet"], "no such file"),
])
def test_careless_sweep_arguments_are_one_line(cli, tmp_path, args, words):
    spec = _spec(tmp_path, "[uncertainty]\ndraws = 0\n")
    r = cli(*[a.format(tmp=tmp_path, spec=spec) for a in args])
    assert r.code == 2 and words in r.err and len(r.err.strip().splitlines()) == 1
    assert not (tmp_path / "r.pdf").exists() and not (tmp_path / "s.sqlite").exists()


def test_a_huge_grid_is_counted_before_it_is_built(cli, tmp_path):
    """Issue 20 item 11: three parameters of 10,000 levels each built the whole product
    (3.8 GB, then MemoryError) before counting."""
    import time

    p = tmp_path / "huge.toml"
    p.write_text("[parameters]\nz_GB = { range = [0.01, 0.1], levels = 10000 }\n"
                 "T_C = { range = [3.0, 8.0], levels = 10000 }\nalpha = { range = [0.0, 1.0], levels = 10000 }\n")
    t0 = time.perf_counter()
    r = cli("sweep", p, "--quiet")
    assert r.code == 2 and "cases" in r.err and "at most" in r.err, r.err
    assert time.perf_counter() - t0 < 30 and not p.with_suffix(".sqlite").exists()


def test_another_sqlite_file_as_store_is_one_line(cli, tmp_path):
    """Issue 20 item 12: --store at another SQLite file said "no such column: key"."""
    other = tmp_path / "other.sqlite"
    con = sqlite3.connect(other)
    con.execute("CREATE TABLE cases (id INTEGER, name TEXT)")
    con.commit()
    con.close()
    p = _spec(tmp_path, UNC.format(draws=2, method="lhs", crit="false", starts=0))
    r = cli("sweep", p, "--store", other, "--quiet")
    assert r.code == 2 and "is not a sweep store" in r.err and "columns" in r.err
    assert len(r.err.strip().splitlines()) == 1


def test_a_full_disk_during_a_sweep_is_one_line_and_the_store_stays_whole(tmp_path, monkeypatch):
    """Issue 20 item 12: disk full during a sweep gave OperationalError, exit 1."""
    from workbench.errors import OutputError

    with SweepStore(tmp_path / "s.sqlite") as st:
        st.put([("a", {"x": 1}, {"y": 2}, True, 0.1)])
        real = st._conn

        class Full:
            def __getattr__(self, name):
                return getattr(real, name)

            def __enter__(self):
                return real.__enter__()

            def __exit__(self, *a):
                return real.__exit__(*a)

            def executemany(self, *a):
                raise sqlite3.OperationalError("database or disk is full")

        st._conn = Full()
        with pytest.raises(OutputError, match="disk is full"):
            st.put([("b", {"x": 2}, {"y": 3}, True, 0.1)])
        st._conn = real
        assert set(st.get(["a", "b"])) == {"a"}


def _square(x):
    return x * x


def _fail(x):
    raise ValueError(f"bad {x}")


def test_the_report_and_the_sweep_share_one_executor_interface():
    """submit (a Future) beside map_unordered, on the serial and the process executor:
    the report's long analyses run on these, an exception reaches whoever waits, and a
    block left by an error cancels what has not started."""
    import time

    from workbench.presentation.report.analyses import _executor

    assert isinstance(_executor(), (SerialExecutor, ProcessExecutor))
    for make in (SerialExecutor, lambda: ProcessExecutor(2)):
        with make() as ex:
            assert ex.submit(_square, 7).result() == 49
            with pytest.raises(ValueError, match="bad 3"):
                ex.submit(_fail, 3).result()
            assert sorted(ex.map_unordered(_square, [1, 2, 3])) == [(0, 1), (1, 4), (2, 9)]
    ex = ProcessExecutor(1)
    with pytest.raises(KeyboardInterrupt), ex:
        first = ex.submit(time.sleep, 0.5)
        later = [ex.submit(_square, k) for k in range(20)]
        raise KeyboardInterrupt
    # concurrent.futures marks a call running when it moves it to the workers' queue
    # (room for workers + 1 calls beside the one a worker holds), so up to two of the
    # later calls may have started; every other one was cancelled, none left pending
    started = [f for f in later if not f.cancelled()]
    assert first.done() and len(started) <= 2 and all(f.done() for f in started)
