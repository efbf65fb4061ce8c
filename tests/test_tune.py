"""The tuner, driven headless under Agg: sliders, a click, save and reload."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.backend_bases import MouseEvent  # noqa: E402

from workbench.bifurcation.maps import bifurcation_map
from workbench.model.control_law import family_gains
from workbench.model.design import load_design
from workbench.presentation.tune import Tuner


@pytest.fixture
def tuner(tmp_path):
    t = Tuner(load_design(), save_path=tmp_path / "tuned.toml", report_path=tmp_path / "tuned.pdf")
    yield t
    import matplotlib.pyplot as plt

    plt.close(t.fig)


def _segments(t, crit):
    return [np.asarray(s) for s in t.lc[crit].get_segments()]


def test_slider_moves_update_map_and_design_point(tuner):
    tuner.set(alpha=0.5, z_GB=0.06, T_C=8.0)
    d = tuner.design
    assert (d.alpha, d.z_GB, d.T_C) == (0.5, 0.06, 8.0)
    ref = bifurcation_map(load_design(None, ["alpha=0.5", "z_GB=0.06", "T_C=8.0"]), levels=tuner.levels)
    # the drawn segments are exactly the reference map's Hopf boundaries
    drawn = np.concatenate(_segments(tuner, "supercritical") + _segments(tuner, "subcritical"))
    ref_pts = np.concatenate([np.column_stack([b.u_ratio, b.T_C]) for b in ref.boundaries if b.kind == "hopf"])
    assert set(map(tuple, np.round(drawn, 12))) == set(map(tuple, np.round(ref_pts, 12)))
    np.testing.assert_allclose(tuner.pitchfork_line.get_xdata(), ref.boundary("P").u_ratio)
    assert list(tuner.point.get_ydata()) == [8.0]
    lo, hi = tuner.interval
    np.testing.assert_allclose(tuner.interval_line.get_xdata(), [lo, hi])


def test_click_simulates_the_point(tuner):
    tuner.set(T_C=10.0)
    ax = tuner.ax_map
    tuner.fig.canvas.draw()
    x, y = ax.transData.transform((0.53, 10.0))
    ev = MouseEvent("button_press_event", tuner.fig.canvas, x, y, button=1)
    tuner.fig.canvas.callbacks.process("button_press_event", ev)
    r = tuner.last_simulation
    # past H1 the run approaches a stable cycle; in the tuner's 1000 s it may not have
    # settled to 1e-4 per cycle, and then it says so
    assert r is not None and r.outcome in ("limit_cycle", "not_settled") and r.amplitude["theta_deg"] > 1
    assert tuner.last_click == pytest.approx((0.53, 10.0), abs=1e-6)
    (line,) = [ln for ln in tuner.ax_resp.get_lines() if ln.get_gid() == "response"]
    np.testing.assert_allclose(line.get_ydata(), np.degrees(r.x[0]))


def test_saved_design_reproduces_the_shown_state(tuner):
    tuner.set(alpha=0.3, z_GB=0.09, T_C=6.0, U0=3.5)
    path = tuner.save()
    d = load_design(path)
    assert (d.alpha, d.z_GB, d.T_C, d.U0) == pytest.approx((0.3, 0.09, 6.0, 3.5))
    m = bifurcation_map(d, levels=tuner.levels)
    for a, b in zip(m.boundaries, tuner.bmap.boundaries, strict=True):
        np.testing.assert_allclose(a.u_ratio, b.u_ratio)


def test_an_invalid_state_is_reported_not_raised(tuner, monkeypatch):
    """An InputError from the analysis (U0 at the reversal speed makes the plant
    uncontrollable) is said in red, and the shown design stays the last valid one."""
    import workbench.presentation.tune as tune
    from workbench.errors import InputError

    def refuse(*a, **k):
        raise InputError("the plant is uncontrollable at this U0", source="U0")

    import workbench.presentation.tuner_core as core

    before = tuner.design
    monkeypatch.setattr(core, "find_crossings", refuse)  # the map view both front ends share
    tuner.set(U0=3.3)
    assert "uncontrollable" in tuner.message and tuner.message_kind == "error" and tuner.design is before
    assert tuner.msg_text.get_color() == tune.COLOURS["error"]


def test_typed_values_are_checked(tuner):
    tuner._typed("z_GB", "abc")
    assert tuner.message_kind == "error" and "z_GB (cm)" in tuner.message and "0.5 to 25" in tuner.message
    tuner._typed("z_GB", "3")
    assert tuner.design.z_GB == 0.03 and tuner.sliders["z_GB"].val == 3.0


def test_steps_and_units_are_consistent(tuner):
    """z_GB is in cm on the slider and in the title; values sit on the slider steps, so
    0.03 m can be hit again after any move, and the stable interval is given in m/s and
    knots as well."""
    tuner.set(z_GB=0.0612345)
    assert tuner.design.z_GB == 0.061
    tuner.set(z_GB=0.03)
    assert tuner.design.z_GB == 0.03 and tuner.sliders["z_GB"].val == 3.0
    assert tuner.sliders["z_GB"].label.get_text() == "z_GB (cm)"
    assert " m/s" in tuner.info_text.get_text() and " kn" in tuner.info_text.get_text()
    tuner.set(T_C=4.7549)
    assert tuner.design.T_C == 4.75


def test_a_slider_move_clears_the_old_response(tuner):
    tuner.simulate_at(0.9, 6.0)
    assert len(tuner.resp_line.get_xdata()) > 0 and len(tuner.click_marker.get_xdata()) == 1
    assert "zeta" in tuner.info_text.get_text() and "nearest boundary" in tuner.info_text.get_text()
    tuner.set(alpha=0.2)
    assert len(tuner.resp_line.get_xdata()) == 0 and len(tuner.click_marker.get_xdata()) == 0
    assert tuner.resp_title.get_text() == "click the map to simulate a point" and tuner.readout is None


def test_readout_of_a_clicked_point_is_the_direct_eigenvalue_test(tuner):
    from workbench.linear.eigen import closed_loop_eigenvalues

    tuner.simulate_at(0.9, 6.0)
    r = tuner.readout
    ev = closed_loop_eigenvalues(tuner.design, 0.9, K=family_gains(tuner.design, [6.0])[0])
    np.testing.assert_allclose(sorted(np.real(r.eigenvalues)), sorted(ev.real), rtol=1e-12)
    assert r.region == "I" and r.nearest_kind == "hopf"
    for e, zeta, wn in r.pairs():
        assert zeta == pytest.approx(-e.real / abs(e)) and wn == pytest.approx(abs(e))


def test_undo_and_reset(tuner):
    start = tuner.design.T_C
    tuner.set(T_C=8.0)
    tuner.set(T_C=9.0)
    tuner.undo()
    assert tuner.design.T_C == 8.0
    tuner.undo()
    assert tuner.design.T_C == start
    tuner.set(alpha=0.7, T_C=12.0)
    tuner.reset()
    assert (tuner.design.alpha, tuner.design.T_C) == (0.0, start) and tuner.message_kind == "ok"


def test_keys_select_and_nudge_a_slider(tuner):
    from matplotlib.backend_bases import KeyEvent

    def press(key):
        tuner.fig.canvas.callbacks.process("key_press_event", KeyEvent("key_press_event", tuner.fig.canvas, key))

    press("3")
    press("+")
    assert tuner.design.T_C == pytest.approx(4.76)
    press("2")
    press("-")
    assert tuner.design.z_GB == pytest.approx(0.029)
    press("ctrl+z")
    assert tuner.design.z_GB == pytest.approx(0.03)


def test_the_design_point_can_be_dragged_along_T_C(tuner):
    canvas = tuner.fig.canvas
    canvas.draw()
    ax = tuner.ax_map

    def event(name, u, T):
        x, y = ax.transData.transform((u, T))
        canvas.callbacks.process(name, MouseEvent(name, canvas, x, y, button=1))

    event("button_press_event", 1.0, tuner.design.T_C)
    event("motion_notify_event", 1.0, 8.0)
    event("motion_notify_event", 1.01, 9.5)
    event("button_release_event", 1.01, 9.5)
    assert tuner.design.T_C == pytest.approx(9.5, abs=0.02)
    assert tuner.last_simulation is None  # a drag is not a click


def test_save_asks_before_overwriting_and_describes_the_design(tuner, tmp_path):
    tuner.set(alpha=0.5, z_GB=0.06)
    p = tmp_path / "t.toml"
    assert tuner.save(p) == p and tuner.message_kind == "ok"
    text = p.read_text()
    assert "bow and stern planes, alpha = 0.5" in text and "z_GB = 6 cm" in text
    assert "alpha = 0.5\n" in text and "z_GB = 0.06\n" in text  # no 0.49996...
    tuner.set(alpha=0.6)
    assert tuner.save(p) is None and "exists" in tuner.message  # asks first
    assert load_design(p).alpha == 0.5
    assert tuner.save(p) == p and load_design(p).alpha == 0.6  # the second press overwrites


def test_background_simulation_finishes_and_does_not_show_a_stale_result(tmp_path):
    t = Tuner(load_design(), background=True, save_path=tmp_path / "a.toml")
    try:
        assert t.simulate_at(0.9, 6.0) is None and "simulating" in t.resp_title.get_text()
        t.wait()
        assert t.last_simulation is not None and len(t.resp_line.get_xdata()) > 0
        t.simulate_at(0.9, 6.0)
        t.set(alpha=0.3)  # the design moves on before the run ends
        t.wait()
        assert t.last_simulation is None and len(t.resp_line.get_xdata()) == 0
    finally:
        import matplotlib.pyplot as plt

        plt.close(t.fig)


def test_the_figure_fits_a_notebook_cell(tuner):
    w, h = tuner.fig.get_size_inches()
    assert w <= 10.0 and h <= 6.5


def test_a_drag_ends_where_the_mouse_is_let_go(tuner):
    """JupyterLab (ipympl) can drop a drag's last motion events while a frame is in
    flight, seen in Chromium: the slider and the design point still end where the
    mouse was released, not where the last delivered motion left them."""
    canvas = tuner.fig.canvas
    canvas.draw()
    sl = tuner.sliders["T_C"]

    def at(ax, name, x, y):
        px, py = ax.transData.transform((x, y))
        canvas.callbacks.process(name, MouseEvent(name, canvas, px, py, button=1))

    at(sl.ax, "button_press_event", 6.0, 0.5)
    at(sl.ax, "button_release_event", 9.0, 0.5)  # no motion event in between
    assert tuner.design.T_C == pytest.approx(9.0, abs=0.12)  # a pixel of the slider
    at(tuner.ax_map, "button_press_event", 1.0, tuner.design.T_C)
    at(tuner.ax_map, "button_release_event", 1.0, 7.5)
    assert tuner.design.T_C == pytest.approx(7.5, abs=0.12)  # a pixel of the map
    assert tuner.last_simulation is None  # a drag is not a click


def test_the_tuner_fits_jupyterlab_beside_the_file_browser():
    """Under ipympl the figure is 9 x 6 in (900 px: JupyterLab's cell beside the file
    browser is about 930 px wide at 1366 px, as measured in Chromium by
    benchmarks/tune_jupyterlab.py), without ipympl's header; the readout lines are
    folded to the panel's width."""
    import importlib.util

    if importlib.util.find_spec("ipympl") is None:  # not imported here: importing it changes the backend
        pytest.skip("ipympl is not installed")
    import subprocess
    import sys

    code = ("import matplotlib; matplotlib.use('module://ipympl.backend_nbagg'); "
            "from workbench.design import load_design; from workbench.tune import Tuner; "
            "t = Tuner(load_design(), background=False); t.simulate_at(1.0043, 10.4); t._info(); "
            "w = t.ax_info.get_position().width * 900 / (0.6 * 8.5 * 100 / 72); "
            "print(*t.fig.get_size_inches(), t.fig.canvas.header_visible, "
            "max(map(len, t.info_text.get_text().splitlines())) <= w)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["9.0", "6.0", "False", "True"]


def test_tune_cli_needs_a_display(cli, monkeypatch):
    """With a display but a backend that opens no window the message names the backend
    and how to get a toolkit; without a display it names the display (issue 19 item 20:
    it used to tell a machine without a display to install python3-tk)."""
    monkeypatch.setattr("matplotlib.get_backend", lambda: "agg")
    monkeypatch.setenv("DISPLAY", ":99")
    r = cli("tune")
    assert r.code == 2 and "opens no window" in r.err and "python3-tk" in r.err
    monkeypatch.delenv("DISPLAY")
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    r = cli("tune")
    assert r.code == 2 and "no display" in r.err and "python3-tk" not in r.err


def test_tuner_runs_on_the_ipympl_canvas():
    """Jupyter's %matplotlib widget backend: the tuner builds and updates on it (here
    outside a notebook; skipped where ipympl is not installed)."""
    pytest.importorskip("ipympl")
    import subprocess
    import sys

    code = ("import matplotlib; matplotlib.use('module://ipympl.backend_nbagg'); "
            "from workbench.design import load_design; from workbench.tune import Tuner; "
            "t = Tuner(load_design()); t.set(alpha=0.4); "
            "print(type(t.fig.canvas).__name__, t.design.alpha)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["Canvas", "0.4"]


def test_a_tuner_nobody_keeps_stays_alive():
    """matplotlib holds widget callbacks weakly; the figure must keep its tuner."""
    import gc
    import weakref

    from matplotlib.figure import Figure

    fig = Figure()
    ref = weakref.ref(Tuner(load_design(), fig=fig, levels=20))
    gc.collect()
    assert ref() is not None
    ref().set(alpha=0.2)
    assert ref().design.alpha == 0.2


_REAL_WINDOW = r"""
import sys, time
import matplotlib
matplotlib.use("TkAgg")
import matplotlib.pyplot as plt
from workbench.design import load_design
from workbench.tune import Tuner

out = sys.argv[1]
t = Tuner(load_design(), save_path=out + "/tuned.toml", report_path=out + "/tuned.pdf")
plt.show(block=False)
for _ in range(4):
    plt.pause(0.2)
w = t.fig.canvas.get_tk_widget()
H = t.fig.canvas.figure.bbox.height

def tk_xy(ax, x, y):
    px, py = ax.transData.transform((x, y))
    return int(px), int(H - py)

def click(ax, x, y, data=True):
    if not data:
        px, py = ax.transAxes.transform((x, y))
        X, Y = int(px), int(H - py)
    else:
        X, Y = tk_xy(ax, x, y)
    w.event_generate("<Motion>", x=X, y=Y)
    w.event_generate("<ButtonPress-1>", x=X, y=Y)
    w.event_generate("<ButtonRelease-1>", x=X, y=Y)
    plt.pause(0.05)

assert t.background and t._bg is not None, "blitting from a cached background"
# drag the design point from T_C' = 4.75 to about 8 through real Tk events
X, Y = tk_xy(t.ax_map, 1.0, t.design.T_C)
w.event_generate("<Motion>", x=X, y=Y)
w.event_generate("<ButtonPress-1>", x=X, y=Y)
for T in (5.5, 6.5, 8.0):
    X2, Y2 = tk_xy(t.ax_map, 1.0, T)
    w.event_generate("<B1-Motion>", x=X2, y=Y2)
    plt.pause(0.02)
w.event_generate("<ButtonRelease-1>", x=X2, y=Y2)
plt.pause(0.05)
assert abs(t.design.T_C - 8.0) < 0.1, t.design.T_C
# a key nudges the selected slider (T_C') by one step
T_before = t.design.T_C
w.focus_force()
w.event_generate("<KeyPress>", keysym="plus")
plt.pause(0.05)
T_after = t.design.T_C
assert abs(T_after - T_before - 0.01) < 1e-9, (T_before, T_after)
# a click on the map: readout at once, the simulation in the background, then shown
click(t.ax_map, 0.6, 20.0)
# (a fast machine may have finished the background run within the pause: either is right)
assert t.readout is not None and ("simulating" in t.resp_title.get_text() or t.last_simulation is not None)
t0 = time.time()
while t.last_simulation is None and time.time() - t0 < 60:
    plt.pause(0.1)
assert t.last_simulation is not None and len(t.resp_line.get_xdata()) > 0
# the Save design button, pressed in the window
click(t.buttons["Save design"].ax, 0.5, 0.5, data=False)
assert t.message_kind == "ok", t.message
print("OK", round(T_after, 2), t.last_simulation.outcome)
plt.close(t.fig)
"""


def test_the_tuner_in_a_real_tk_window_under_xvfb(tmp_path):
    """Issue 10: drive the tuner in a real TkAgg window on an X server (Xvfb) through Tk
    events: drag the design point, nudge by a key, click the map (background
    simulation, readout at once), press Save.  Skipped where xvfb-run or tkinter is
    missing (``.ci/run`` installs xvfb)."""
    import shutil
    import subprocess
    import sys

    if shutil.which("xvfb-run") is None:
        pytest.skip("xvfb-run not installed (apt-get install xvfb)")
    try:
        import tkinter  # noqa: F401
    except ImportError:
        pytest.skip("no tkinter in this Python (apt-get install python3-tk)")
    script = tmp_path / "drive.py"
    script.write_text(_REAL_WINDOW)
    r = subprocess.run(["xvfb-run", "-a", sys.executable, str(script), str(tmp_path)], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    ok = [ln for ln in r.stdout.splitlines() if ln.startswith("OK")]
    assert ok, r.stdout + r.stderr
    _, T_after, _outcome = ok[0].split()
    assert abs(float(T_after) - 8.01) < 0.1
    assert load_design(tmp_path / "tuned.toml").T_C == pytest.approx(float(T_after), abs=0.011)


@pytest.mark.parametrize("name", ["suboff-lqr.toml", "suboff-integral.toml", "suboff-scheduled.toml"])
def test_the_tuner_takes_every_controller_type(name, tmp_path):
    """LQR, integral-action and scheduled designs tune along their own T_C' family,
    simulate (five states with integral action) and colour their Hopf curves by
    criticality; a schedule's knots stand on the speed axis."""
    from pathlib import Path

    import matplotlib.pyplot as plt
    from matplotlib.figure import Figure

    d = load_design(Path(__file__).parent.parent / "designs" / name)
    t = Tuner(d, fig=Figure(figsize=(10, 6.4)), save_path=tmp_path / "t.toml")
    try:
        t.set(T_C=6.0)
        assert t.design.T_C == 6.0 and t.interval is not None
        r = t.simulate_at(0.9, 6.0)
        assert t.readout is not None and t.readout.region == "I"
        assert r is not None and r.x.shape[0] == d.n_states  # integral action: the fifth state simulated
        hopf = [b for b in t.bmap.boundaries if b.kind == "hopf"]
        assert all(b.l1 is not None for b in hopf)  # criticality known for every type
        assert (len(t.lc["supercritical"].get_segments()) + len(t.lc["subcritical"].get_segments()) > 0) == bool(hopf)
        assert not t.lc[None].get_segments()
        assert load_design(t.save(tmp_path / "t.toml")).controller_type == d.controller_type
        if d.gain_schedule is not None:
            assert list(t.knots.get_xdata()) == list(d.controller.u_ratio)
            assert any("knots of the gain schedule" in x.get_text() for x in t.ax_info.get_legend().get_texts())
    finally:
        plt.close(t.fig)


def test_the_tuner_colours_hopf_curves_as_the_map_figure_does(tuner):
    """One rule for criticality (bifurcation.normal_form.criticality_runs): every
    segment the tuner draws in a criticality's colour lies on a line that plot_map draws
    in that colour, and no segment is coloured in both."""
    import matplotlib.pyplot as plt

    from workbench.presentation import plots

    tuner.set(alpha=0.5, T_C=8.0)
    fig, ax = plt.subplots()
    plots.plot_map(tuner.bmap, ax=ax)
    colour_of = {v: k for k, v in plots.CRITICALITY_COLOURS.items()}
    drawn = {k: set() for k in colour_of.values()}
    for ln in ax.get_lines():
        crit = colour_of.get(matplotlib.colors.to_hex(ln.get_color()))
        if crit is not None or ln.get_color() in plots.CRITICALITY_COLOURS.values():
            pts = np.column_stack([ln.get_xdata(), ln.get_ydata()])
            drawn[crit] |= {tuple(np.round(np.r_[a, b], 12)) for a, b in zip(pts[:-1], pts[1:], strict=True)}
    plt.close(fig)
    n = 0
    for crit in ("supercritical", "subcritical"):
        mine = {tuple(np.round(np.r_[a, b], 12)) for s in _segments(tuner, crit)  # polylines, pieces compared
                for a, b in zip(s[:-1], s[1:], strict=True)}
        n += len(mine)
        assert mine == drawn[crit], crit
    assert n > 0 and not drawn["supercritical"] & drawn["subcritical"]


class _StubAtlas:
    """What the tuner draws from a FoldAtlas: its curves' kind, U/U0 and T_C'."""

    def __init__(self, d):
        from types import SimpleNamespace

        shift = 100 * d.z_GB  # the curves move with z_GB, so a stale one would show
        self.all_curves = (SimpleNamespace(kind="LPC", u_ratio=np.array([0.9, 0.95]) + 0.001 * shift,
                                           T_C=np.array([5.0, 10.0])),
                           SimpleNamespace(kind="PD", u_ratio=np.array([1.0, 1.01]), T_C=np.array([4.0, 6.0])))


@pytest.mark.parametrize("background", [False, True])
def test_tune_folds_draws_the_curves_off_the_hot_path_and_never_a_stale_one(tmp_path, monkeypatch, background):
    """`tune --folds`: the atlas is computed once for each (alpha, z_GB, U0), not on a
    T_C' drag; a z_GB move hides the old curves at once and draws the new design's when
    they come (a stub stands for fold_atlas, which takes seconds; with background=True it
    runs on a worker, as on an interactive backend, here a thread instead of a process)."""
    import concurrent.futures

    import matplotlib.pyplot as plt

    import workbench.bifurcation.atlas as atlas
    import workbench.presentation.tuner_core as core

    calls = []

    def stub(d, **kw):
        calls.append((d.z_GB, d.T_C, kw.get("scan_levels")))
        return _StubAtlas(d)

    monkeypatch.setattr(atlas, "fold_atlas", stub)
    monkeypatch.setattr(core, "worker_pool", lambda n, start=None: concurrent.futures.ThreadPoolExecutor(n))
    t = Tuner(load_design(), save_path=tmp_path / "t.toml", folds=True, background=background)
    try:
        t.wait()
        assert len(calls) == 1 and t.design.T_C not in calls[0][2]  # the levels leave out the design's T_C'
        lpc = t.fold_lines["LPC"].get_segments()
        assert len(lpc) == 1 and np.allclose(lpc[0][:, 0], _StubAtlas(t.design).all_curves[0].u_ratio)
        assert len(t.fold_lines["PD"].get_segments()) == 1 and t.fold_lines["NS"].get_segments() == []
        t.set(T_C=t.design.T_C + 1.0)
        t.wait()
        assert len(calls) == 1  # T_C' moves the design point only
        t.set(z_GB=t.design.z_GB + 0.01)
        if background:  # hidden at once, until the new ones come
            assert t.fold_lines["LPC"].get_segments() == [] and t._fold_job is not None
        t.wait()
        assert len(calls) == 2
        seg = t.fold_lines["LPC"].get_segments()[0]
        assert np.allclose(seg[:, 0], _StubAtlas(t.design).all_curves[0].u_ratio)
    finally:
        plt.close(t.fig)


def test_tune_folds_refuses_a_gain_schedule_in_one_line(tmp_path):
    from workbench.errors import InputError

    with pytest.raises(InputError, match="gain schedule"):
        Tuner(load_design("designs/suboff-scheduled.toml"), save_path=tmp_path / "t.toml", folds=True)
