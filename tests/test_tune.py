"""The tuner, driven headless under Agg: sliders, a click, save and reload."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.backend_bases import MouseEvent  # noqa: E402

from workbench.analysis.maps import bifurcation_map  # noqa: E402
from workbench.design import load_design  # noqa: E402
from workbench.tune import Tuner  # noqa: E402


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
    for a, b in zip(m.boundaries, tuner.bmap.boundaries):
        np.testing.assert_allclose(a.u_ratio, b.u_ratio)


def test_uncontrollable_slider_state_is_reported_not_raised(tuner):
    from workbench.analysis.crossings import find_crossings

    U_p = find_crossings(load_design()).crossings[0].U
    before = tuner.design
    tuner.set(U0=U_p)
    assert "uncontrollable" in tuner.message and tuner.design is before


def test_tune_cli_needs_a_display(cli):
    r = cli("tune")
    assert r.code == 2 and "opens no window" in r.err and "python3-tk" in r.err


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
