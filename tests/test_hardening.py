"""Issue 8, part 2: every case a user found that gave a traceback, a hang, a stray file
or a replaced device.  Each must give one line naming the file or option, exit 2, and
no output."""

from __future__ import annotations

import errno
import os
import time
from pathlib import Path

import pytest

from conftest import DESIGNS, ROOT

NPSAUV = (ROOT / "workbench" / "model" / "vehicles" / "presets" / "npsauv.toml").read_text()
SUBOFF = (ROOT / "workbench" / "model" / "vehicles" / "presets" / "suboff.toml").read_text()


def one_line(r, *words):
    assert r.code == 2, (r.code, r.err)
    assert r.err.count("\n") == 1 and "Traceback" not in r.err, r.err
    for w in words:
        assert w in r.err, (w, r.err)


def _vehicle_design(tmp_path, text):
    (tmp_path / "v.toml").write_text(text)
    d = tmp_path / "d.toml"
    d.write_text((DESIGNS / "suboff-baseline.toml").read_text().replace('vehicle = "suboff"', 'vehicle = "v.toml"'))
    return d


def test_huge_integers_are_refused(cli, tmp_path):
    one_line(cli("eig", "--set", "U0=9" + "0" * 400), "--set", "U0", "401 digits")
    d = tmp_path / "d.toml"
    d.write_text((DESIGNS / "suboff-baseline.toml").read_text().replace("U0 = 2.7", "U0 = 9" + "0" * 400))
    one_line(cli("crossings", d), str(d), "U0")
    v = _vehicle_design(tmp_path, SUBOFF.replace("value = 9.81", "value = 9" + "0" * 400))
    one_line(cli("crossings", v), "v.toml", "constants.g")


@pytest.mark.parametrize("args, words", [
    (["crossings", "--tc", "1e-300", "--json", "-"], ["--tc", "at least 0.01"]),
    (["eig", "--set", "T_C=5e-324"], ["T_C", "from 0.01 to 10000"]),
    (["eig", "--set", "T_C=1e300"], ["T_C", "from 0.01 to 10000"]),
    (["crossings", "--set", "T_C=1.69e-5"], ["T_C"]),
    (["eig", "--set", "U0=1e-300"], ["U0", "from 0.1 to 25"]),
    (["crossings", "--set", "controller.K=[0,0,0,0]"], ["controller.K", "depth gain"]),
    (["map", "--set", "plane_scale=1e-9"], ["plane_scale"]),
])
def test_degenerate_parameters_are_refused(cli, args, words):
    one_line(cli(*args), *words)


def test_extreme_but_allowed_parameters_work(cli):
    for args in (["crossings", "--tc", "0.01"], ["crossings", "--tc", "10000"],
                 ["eig", "--set", "U0=0.1"], ["eig", "--set", "U0=25"],
                 ["crossings", "--set", "plane_scale=0.01"], ["crossings", "--set", "plane_scale=100"]):
        r = cli(*args, "--json", "-")
        assert r.code == 0, (args, r.err)


def test_absurd_vehicle_constants_are_refused(cli, tmp_path):
    one_line(cli("crossings", _vehicle_design(tmp_path, SUBOFF.replace("value = 9.81", "value = 1.797e308"))),
             "constants.g")


def test_vehicle_with_cg_far_from_cb_names_the_vehicle_file(cli, tmp_path):
    (tmp_path / "v.toml").write_text(NPSAUV.replace('x_B = { value = 0.0,', 'x_B = { value = -3.2,'))
    d = tmp_path / "d.toml"
    d.write_text('vehicle = "v.toml"\nU0 = 1.5\nz_GB = 0.061\nT_C = 4.75\n')
    one_line(cli("crossings", d), "v.toml", "x_G")


def test_uncontrollable_plant_names_the_file(cli, tmp_path):
    from workbench.linear.crossings import find_crossings
    from workbench.model.design import load_design

    U_p = find_crossings(load_design()).crossings[0].U
    d = tmp_path / "d.toml"
    d.write_text((DESIGNS / "suboff-baseline.toml").read_text().replace("U0 = 2.7", f"U0 = {U_p!r}"))
    one_line(cli("crossings", d), str(d), "uncontrollable", "U0")


def test_output_paths_that_cannot_be_created(cli):
    one_line(cli("crossings", "--json", "/proc/x.json"), "--json", "/proc")


def test_verify_checks_its_folder_before_computing(cli, tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    os.chmod(ro, 0o500)
    try:
        if os.access(ro, os.W_OK) and os.geteuid() == 0:
            # root ignores permissions: use a folder on a read-only place instead
            ro = Path("/proc/self")
        t0 = time.perf_counter()
        one_line(cli("verify", "-o", ro, "--quick"), "--out-dir")
        assert time.perf_counter() - t0 < 5
    finally:
        os.chmod(tmp_path / "ro", 0o700)


def test_all_outputs_or_none(cli, tmp_path):
    fig = tmp_path / "x.png"
    one_line(cli("map", "-o", fig, "--json", "/proc/out.json", "--set", "map.levels=20"), "--json")
    assert not fig.exists()


def test_full_disk_gives_one_line_and_no_files(cli, tmp_path, monkeypatch):
    """ENOSPC while the second of two outputs is written: neither appears, nor a temp."""
    import workbench._atomic as atomic

    real = atomic._Staged.__init__
    calls = []

    def failing(self, path, write):
        calls.append(path)
        if len(calls) == 2:
            def full(tmp):
                raise OSError(errno.ENOSPC, "No space left on device")
            return real(self, path, full)
        return real(self, path, write)

    monkeypatch.setattr(atomic._Staged, "__init__", failing)
    fig, js = tmp_path / "m.png", tmp_path / "m.json"
    one_line(cli("map", "-o", fig, "--json", js, "--set", "map.levels=20"), "No space left")
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_zlib_failure_from_a_full_disk_is_one_line(cli, tmp_path, monkeypatch):
    """matplotlib's PDF writer reports a full disk as a zlib error."""
    import zlib

    from matplotlib.figure import Figure

    def broken(self, fname, **kwargs):
        Path(fname).write_bytes(b"%PDF")
        raise zlib.error("Error -2 while flushing: inconsistent stream state")

    monkeypatch.setattr(Figure, "savefig", broken)
    out = tmp_path / "m.pdf"
    one_line(cli("map", "-o", out, "--set", "map.levels=20"), "m.pdf", "disk may be full")
    assert list(tmp_path.iterdir()) == []


def test_dev_null_is_written_not_replaced(cli):
    import stat

    before = os.stat("/dev/null")
    r = cli("crossings", "--json", "/dev/null")
    assert r.code == 0
    after = os.stat("/dev/null")
    assert stat.S_ISCHR(after.st_mode) and after.st_rdev == before.st_rdev


def test_stale_temp_files_of_dead_writers_are_removed(cli, tmp_path):
    import subprocess

    dead = subprocess.Popen(["true"])
    dead.wait()
    stale = tmp_path / f".m.json.{dead.pid}.abcd.tmp"
    stale.write_text("half")
    old = tmp_path / ".m.json.k2j4h.tmp"  # the earlier naming, without a pid
    old.write_text("half")
    os.utime(old, (time.time() - 7200, time.time() - 7200))
    mine = tmp_path / f".m.json.{os.getpid()}.live.tmp"  # a live writer's: kept
    mine.write_text("in progress")
    assert cli("crossings", "--json", tmp_path / "m.json").code == 0
    assert not stale.exists() and not old.exists() and mine.exists()


def test_non_regular_input_files_are_refused(cli, tmp_path):
    fifo = tmp_path / "v.toml"
    os.mkfifo(fifo)
    d = tmp_path / "d.toml"
    d.write_text((DESIGNS / "suboff-baseline.toml").read_text().replace('vehicle = "suboff"', 'vehicle = "v.toml"'))
    one_line(cli("crossings", d), "v.toml", "not a regular file")
    one_line(cli("crossings", fifo), "not a regular file")


def test_report_bytes_do_not_depend_on_how_the_path_was_given(tmp_path, monkeypatch):
    from workbench.model.design import load_design
    from workbench.presentation.report import file_label

    rel = os.path.relpath(DESIGNS / "suboff-high-zgb.toml")
    a, b = load_design(rel), load_design(DESIGNS / "suboff-high-zgb.toml")
    assert a.source != b.source and file_label(a.source) == file_label(b.source)


def test_tune_names_what_is_missing(cli, monkeypatch):
    import workbench.presentation.cli as wcli

    monkeypatch.setattr("matplotlib.get_backend", lambda: "TkAgg")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    one_line(cli("tune"), "no display")
    monkeypatch.setenv("DISPLAY", ":99")
    monkeypatch.setattr("importlib.util.find_spec", lambda name: None)
    assert "no tkinter" in wcli._gui_problem("TkAgg")
    assert "no Qt binding" in wcli._gui_problem("QtAgg")
    assert "python3-tk" in wcli._GUI_HELP and "workbench[gui]" in wcli._GUI_HELP


def test_the_tuner_writes_when_its_buttons_are_clicked(cli, tmp_path, monkeypatch):
    """Other commands commit their outputs together at the end; the interactive tuner's
    'Save design' must write at the click, not when the window closes."""
    import workbench.presentation.cli as wcli
    from workbench._atomic import atomic_write

    out = tmp_path / "saved.toml"
    seen = []

    def fake_tune(args, design):
        atomic_write(out, lambda tmp: Path(tmp).write_text("x"))
        seen.append(out.exists())  # written already, inside the session
        return {}

    monkeypatch.setitem(wcli._COMMANDS, "tune", fake_tune)
    assert cli("tune").code == 0 and seen == [True]


def test_tune_without_a_display_says_so_even_where_matplotlib_fell_back_to_agg(cli, monkeypatch):
    """Issue 19 item 20: with tkinter installed but no display, matplotlib picks Agg; the
    message must name the missing display, not tell the user to install python3-tk."""
    monkeypatch.setattr("matplotlib.get_backend", lambda: "agg")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    r = cli("tune")
    one_line(r, "no display")
    assert "python3-tk" not in r.err


def test_deeply_nested_toml_is_one_line(cli, tmp_path):
    """Issue 20 item 6: about 500 levels of nesting gave RecursionError in every command."""
    head = 'vehicle = "suboff"\nU0 = 2.7\nz_GB = 0.03\nT_C = 4.75\n'
    for body in ("x = " + "[" * 600 + "]" * 600 + "\n", "[" + ".".join(["a"] * 500) + "]\n"):
        p = tmp_path / "deep.toml"
        p.write_text(head + body)
        one_line(cli("crossings", p), "nested")
    one_line(cli("crossings", "--set", "T_C=" + "[" * 600 + "]" * 600), "nested")


def test_compare_of_a_design_unstable_at_U0_writes_strict_json(cli, tmp_path):
    """Issue 20 item 8: explicit gains unstable at U0 gave peak_deflection_deg = inf and
    the JSON write crashed."""
    import json

    p = tmp_path / "bad.toml"
    p.write_text('vehicle = "suboff"\nU0 = 2.7\nz_GB = 0.03\nT_C = 4.75\n[controller]\nK = [1.0, 2.0, 3.0, 4.0]\n')
    out = tmp_path / "c.json"
    r = cli("compare", p, "--json", out)
    assert r.code == 0, r.err

    def no_constant(name):
        raise AssertionError(f"non-strict JSON: {name}")

    s = json.loads(out.read_text(), parse_constant=no_constant)["summaries"][0]
    assert s["stable_interval"] is None and s["peak_deflection_deg"] is None


def test_report_table_without_rows_is_typeset(tmp_path):
    """Issue 20 item 8: an empty Table 2 (no crossing in the window) raised IndexError."""
    from matplotlib.figure import Figure

    import workbench.presentation.report.layout as rep

    fig = Figure(figsize=rep.PAGE)
    rep._table(fig, [0.1, 0.1, 0.5, 0.2], ["a", "b"], [])
    assert rep.overflowing_texts(fig) == []


def test_outputs_are_all_or_nothing_with_a_full_device_or_stdout(tmp_path):
    """Issue 20 item 5: `eig -o e.png --json /dev/full` exited 2 but wrote e.png; `eig
    --json - -o e2.png > /dev/full` exited 1 and left e2.png."""
    import os
    import subprocess
    import sys

    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full")
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    png = tmp_path / "e.png"
    r = subprocess.run([sys.executable, "-m", "workbench", "eig", "--json", "/dev/full", "-o", str(png)],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 2 and not png.exists() and "No space" in r.stderr
    png2 = tmp_path / "e2.png"
    with open("/dev/full", "w") as full:
        r = subprocess.run([sys.executable, "-m", "workbench", "eig", "--json", "-", "-o", str(png2)],
                           stdout=full, stderr=subprocess.PIPE, text=True, env=env)
    assert r.returncode == 2 and not png2.exists() and "standard output" in r.stderr


def test_paths_and_streams_are_refused_before_the_work(cli, tmp_path):
    """Issue 20 item 14: `-o -` for a figure or the report, a name over 255 bytes (it
    failed after the computation), a FIFO with no reader (it blocked forever)."""
    import os

    one_line(cli("eig", "-o", "-"), "only for --json")
    one_line(cli("report", "-o", "-"), "only for --json")
    one_line(cli("eig", "-o", tmp_path / ("x" * 300 + ".png")), "at most 200")
    fifo = tmp_path / "f"
    os.mkfifo(fifo)
    one_line(cli("eig", "--json", fifo), "FIFO with no reader")


def test_a_closed_pipe_ends_quietly():
    """Issue 20 item 14: `workbench crossings --json - | head -1` exited 1."""
    import os
    import subprocess
    import sys

    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    p = subprocess.Popen([sys.executable, "-m", "workbench", "map", "--json", "-"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, env=env)
    p.stdout.read(10)
    p.stdout.close()
    err = p.stderr.read().decode()
    assert p.wait(timeout=120) == 0 and "Traceback" not in err and "internal error" not in err


def test_messages_name_the_real_source(cli, tmp_path):
    """Issue 20 item 16: `vehicle = "."` said ".: is a directory" without the design file
    or key; `--set x_GB=0.1` was blamed on "built-in"; --save-direct errors said --save;
    a FIFO as the sweep spec said "no such file"."""
    import os

    p = tmp_path / "d.toml"
    p.write_text('vehicle = "."\nU0 = 2.7\nz_GB = 0.03\nT_C = 4.75\n')
    r = cli("crossings", p)
    one_line(r, "is a directory")
    assert str(p) in r.err and "key 'vehicle'" in r.err
    one_line(cli("crossings", "--set", "x_GB=0.1"), "--set: key 'x_GB'")
    one_line(cli("optimize", "--save-direct", tmp_path / "x.txt"), "--save-direct")
    fifo = tmp_path / "spec"
    os.mkfifo(fifo)
    one_line(cli("sweep", fifo), "not a regular file")


def test_a_process_pool_forks_no_more_workers_than_items():
    """Issue 20 item 16: --workers 300 forked 300 processes for 4 cases."""
    from workbench.synthesis.executors import ProcessExecutor

    ex = ProcessExecutor(300)
    try:
        assert sorted(r for _, r in ex.map_unordered(abs, [-1, -2, -3])) == [1, 2, 3]
        assert ex._pool._max_workers == 3
    finally:
        ex.close()


@pytest.mark.parametrize("args, words", [
    (["--set", "controller.type=\"lqr\"", "--set", "controller.theta_max_deg=1e-200"], "from 1e-6 to 1e6"),
    (["--set", "delta_sat=1e-150"], "at least 0.0001"),
])
def test_bounds_make_every_admitted_value_computable(cli, args, words):
    """Issue 20 item 7: theta_max_deg = 1e-200 gave ZeroDivisionError, delta_sat = 1e-150
    NaN in l1: bounds must make every admitted value computable, not only finite."""
    one_line(cli("crossings", *args), words)


def test_a_huge_integer_in_provenance_and_a_vanishing_density_are_one_line(cli, tmp_path):
    from importlib import resources

    p = tmp_path / "d.toml"
    p.write_text('vehicle = "suboff"\nU0 = 2.7\nz_GB = 0.03\nT_C = 4.75\n[controller]\nK = [0.35, -2.2, 3.4, 0.0003]\n'
                 "[controller.provenance]\ncertified = [" + "9" * 400 + ", 1.0]\n")
    one_line(cli("crossings", p), "controller.provenance.certified")
    text = (resources.files("workbench.model.vehicles") / "presets" / "suboff.toml").read_text()
    v = tmp_path / "v.toml"
    v.write_text(text.replace("value = 998.1", "value = 5e-324"))
    one_line(cli("crossings", "--set", f"vehicle={v}"), "constants.rho")


def test_a_slow_integral_autopilot_on_a_stiff_hull_gives_exact_stable_ranges(cli, tmp_path):
    """Issue 20 item 2: NPS AUV, z_GB = 2.13 m, T_C' = 2903.88, integral action (gains
    down to 6.5e-20) accepted omega^2 = inf, printed 18 RuntimeWarnings and failed writing
    JSON.  Now: no warning, strict JSON, and every range it calls stable is stable by an
    exact Routh-Hurwitz test on the float matrix, every gap between them unstable."""
    import warnings

    import numpy as np

    from workbench import closed_loop_matrix, design_gains, load_design, reduced_model

    from exact import matrix_is_hurwitz

    over = ["z_GB=2.13", "T_C=2903.88", "controller.type=integral"]
    out = tmp_path / "c.json"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = cli("crossings", DESIGNS / "npsauv-baseline.toml", *[a for o in over for a in ("--set", o)],
                "--json", out)
    assert r.code == 0, r.err
    import json

    data = json.loads(out.read_text(), parse_constant=lambda c: pytest.fail(c))
    d = load_design(DESIGNS / "npsauv-baseline.toml", over)
    m, K = reduced_model(d), design_gains(d)
    ranges = [tuple(x) for x in data["stable_ranges"]]
    assert ranges, data
    edges = sorted({e for rg in ranges for e in rg} | {0.05, 2.0})
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        mid = 0.5 * (a + b)
        claimed = any(lo <= mid <= hi for lo, hi in ranges)
        assert matrix_is_hurwitz(closed_loop_matrix(m, K, mid * d.U0)) == claimed, (a, b, claimed)
    assert np.isfinite([c["omega"] for c in data["crossings"]]).all()


@pytest.mark.parametrize("args, words", [
    (["simulate", "--duration", "1e6"], ["--duration", "at most 100,000"]),
    (["simulate", "--disturbance", "w=1e300"], ["--disturbance", "w / U = 1"]),
    (["simulate", "--disturbance", "q=5"], ["--disturbance", "q L / U = 1"]),
    (["tolerance", "--set", "T_C=0.01", "--speeds", "1", "--duration", "20"], ["--set", "T_C", "raise T_C'"]),
])
def test_valid_but_extreme_inputs_are_bounded_before_the_work(cli, args, words):
    """Issue 20 item 15: simulate --duration 1e6 and --disturbance w=1e300 ran for
    minutes; tolerance at T_C' = 0.01 (the allowed minimum) took over 120 s.  Each is
    now refused in one line before any integration, saying what is allowed."""
    t = time.perf_counter()
    one_line(cli(*args), *words)
    assert time.perf_counter() - t < 30  # not a timing test: a refusal computes nothing


def test_stiff_gains_are_integrated_by_lsoda_and_agree_with_dop853(monkeypatch):
    """Issue 20 item 15: T_C' = 0.01 puts eigenvalues at -1400 1/s; DOP853 then steps at
    its stability limit (verify --quick took 702 s).  The run switches to LSODA with the
    exact Jacobian, and its answer is DOP853's: final states agree to 1e-6."""
    import numpy as np
    from scipy.integrate import solve_ivp

    from workbench import load_design, simulate
    from workbench.model.nonlinear import closed_loop

    d = load_design(None, ["T_C=0.03"])
    r = simulate(d, 0.5, duration=100.0, max_extend=1.0)
    assert r.to_dict()["method"]["integrator"] == "scipy solve_ivp LSODA"
    cl = closed_loop(d, 0.5)
    ref = solve_ivp(cl.rhs, (0, r.t[-1]), np.array(r.x0), method="DOP853", rtol=1e-9,
                    atol=[1e-12, 1e-12, 1e-13, 1e-10], max_step=r.to_dict()["method"]["max_step"])
    assert np.allclose(r.x[:, -1], ref.y[:, -1], rtol=1e-6, atol=1e-8)
    # a fixed run length asked by a caller (verify, the report) is shortened, and says so
    import importlib

    sim_module = importlib.import_module("workbench.analysis.simulate")

    monkeypatch.setattr(sim_module, "MAX_STEPS", 3000)  # the same logic, smaller budgets
    monkeypatch.setattr(sim_module, "MAX_EVALUATIONS", 20_000)
    s = simulate(d, 0.5, duration=1e6, max_extend=1.0, shorten=True)
    method = s.to_dict()["method"]
    assert method["shortened_from"] == 1e6 and s.t_end < 3000 * method["max_step"]
    # and the work of any run is bounded: it stops cleanly where the budget runs out
    assert "work budget of 20,000" in method["stopped"] and "stopped at t" in s.text()
    assert s.outcome != "converged"
