"""Loop margins at the plane input along U/U0 (issue 25, item 3).

The disk margin is checked against python-control's ``disk_margins`` (which evaluates
|S - 1/2| on the frequency grid it is given) at 20 speeds of the stable interval: on a
dense grid that also holds our peak frequency it gives our value to rounding, and no
grid point is below ours (ours is the exact minimum over all frequencies).  The
classical margins are checked against ``stability_margins`` at U0, and the gain margin's
approach to 0 dB at the Hopf end of the interval.  Tolerances: python-control evaluates
the same rational function, so 1e-9 relative.
"""

from __future__ import annotations

import json

import control
import numpy as np
import pytest

from workbench.linear.loop_margins import loop_margins, loop_polynomials, margins_at
from workbench.model.design import load_design
from workbench.model.loop import Loop
from workbench.model.plant import system_matrices


def _L(loop, u):
    A, B = system_matrices(loop.model, u * loop.design.U0, loop.n_states)
    K = np.atleast_2d(loop.gains_at_u(u))[-1]
    return control.ss(A, B, K[None, :], 0.0)


@pytest.mark.parametrize("path", ["designs/suboff-baseline.toml", "designs/suboff-lqr.toml",
                                  "designs/suboff-scheduled.toml"])
def test_disk_margins_equal_python_controls_disk_margins_at_20_speeds(path):
    d = load_design(path)
    lm = loop_margins(d, n_interval=40)
    loop = Loop.of(d)
    idx = np.nonzero(lm.in_interval)[0]
    idx = idx[np.linspace(0, len(idx) - 1, 20).round().astype(int)]
    for i in idx:
        u = lm.u_ratio[i]
        ours, w_star = lm.values["disk"][i], lm.values["disk_omega"][i]
        grid = np.logspace(-5, 3, 801)
        if np.isfinite(w_star):
            grid = np.sort(np.append(grid, w_star))
        dm, dgm, dpm = control.disk_margins(_L(loop, u), grid)
        assert dm >= ours * (1 - 1e-9), (u, dm, ours)  # no frequency beats the exact minimum
        if np.isfinite(w_star):
            assert dm == pytest.approx(ours, rel=1e-9)
            assert dgm == pytest.approx(lm.values["disk_gain_db"][i], rel=1e-8)
            assert dpm == pytest.approx(lm.values["disk_phase_deg"][i], rel=1e-8)
        else:  # the infimum is the high-frequency limit alpha = 2
            assert ours == 2.0 and dm == pytest.approx(2.0, rel=1e-3)


def test_classical_margins_at_U0_equal_python_controls_stability_margins():
    d = load_design()
    loop = Loop.of(d)
    D, N = loop_polynomials(loop, [1.0])
    v = margins_at(D, N)
    gm, pm, _, wpc, wgc, _ = control.stability_margins(_L(loop, 1.0))
    assert v["gain_up_db"][0] == pytest.approx(20 * np.log10(gm), rel=1e-9)
    assert v["gain_omega"][0] == pytest.approx(wpc, rel=1e-7)
    assert v["phase_deg"][0] == pytest.approx(abs(pm), rel=1e-9)
    assert v["phase_omega"][0] == pytest.approx(wgc, rel=1e-7)
    assert v["gain_down_db"][0] < 0  # the open loop is unstable: a lower gain margin exists


def test_gain_margin_tends_to_0_db_at_the_hopf_end_of_the_stable_interval():
    """The baseline's stable interval ends above U0 at a Hopf crossing: there the
    crossing pair is L(i omega) = -1, and the gain margin falls to 0 dB linearly in the
    distance to the end (each tenth of the distance, a tenth of the dB)."""
    from workbench.linear.margins import speed_margins

    d = load_design()
    sm = speed_margins(d)
    assert "Hopf" in sm.hi_kind
    loop = Loop.of(d)
    eps = np.array([1e-3, 1e-4, 1e-5, 1e-6])
    D, N = loop_polynomials(loop, sm.hi - eps)
    g = margins_at(D, N)["gain_db"]
    assert np.all(np.diff(g) < 0) and g[-1] < 1e-4
    assert g[:-1] / g[1:] == pytest.approx(np.full(3, 10.0), rel=0.02)


def test_loop_margins_are_undefined_where_the_loop_is_unstable_and_the_json_is_strict():
    d = load_design()
    lm = loop_margins(d, n_interval=16, n_window=21)
    out = lm.to_dict()
    json.dumps(out, allow_nan=False)
    for k in ("disk", "gain_db", "phase_deg"):
        assert all((v is None) for v, s in zip(out[k], out["stable"], strict=True) if not s)
    assert 1.0 in out["u_ratio"] and out["at_U0"]["disk"] == pytest.approx(lm.at_U0("disk"))
    # the points of the interval cluster toward both ends
    inside = np.array(out["u_ratio"])[np.array(out["in_interval"])]
    assert inside.min() - lm.lo < 0.02 * (lm.hi - lm.lo) and lm.hi - inside.max() < 0.02 * (lm.hi - lm.lo)
    assert out["worst"]["gain_db"]["value"] < out["at_U0"]["gain_db"] / 5  # toward the Hopf end


def test_cli_margins_writes_json_and_figure_and_refuses_bad_speeds_in_one_line(cli, tmp_path):
    r = cli("margins", "--json", str(tmp_path / "m.json"), "-o", str(tmp_path / "m.png"))
    assert r.code == 0 and (tmp_path / "m.png").stat().st_size > 0
    out = json.loads((tmp_path / "m.json").read_text())
    assert out["worst"]["disk"] is not None and out["units"]["gain_db"] == "dB"
    r = cli("margins", "--speeds", "2", "--json", str(tmp_path / "bad.json"))
    assert r.code == 2 and len(r.err.strip().splitlines()) == 1 and "--speeds" in r.err
    assert not (tmp_path / "bad.json").exists()


def test_baseline_disk_margin_dips_inside_the_interval_and_the_dip_is_the_dense_scans_minimum():
    """At T_C' 4.75 the baseline's subcritical Hopf curve passes just below the design's
    level near U/U0 0.7: the loop stays stable there but its disk margin nearly vanishes.
    The refined dip equals the minimum of an independent dense scan around it."""
    d = load_design()
    lm = loop_margins(d)
    (val, u), = lm.dips("disk")
    assert 0.6 < u < 0.8 and val < 0.05
    uu = np.linspace(u - 0.02, u + 0.02, 4001)
    scan = margins_at(*loop_polynomials(Loop.of(d), uu))["disk"]
    assert val <= scan.min() * (1 + 1e-9) and val == pytest.approx(scan.min(), rel=1e-3)
    assert lm.worst("disk")[0] <= val  # the approach to the Hopf end goes lower still


def test_lqr_design_has_the_guaranteed_lqr_margins_at_U0_safonov_athans():
    """Full-state LQR at its design point has an infinite upper gain margin, a lower one
    of at least a factor 1/2 (-6 dB) and a phase margin of at least 60 deg (Safonov and
    Athans 1977; Anderson and Moore, Optimal Control, Sec. 6.2): the loop at the plane
    input of designs/suboff-lqr.toml at U0 is that loop."""
    lm = loop_margins(load_design("designs/suboff-lqr.toml"), n_interval=16, n_window=11)
    assert np.isinf(lm.at_U0("gain_up_db"))
    assert lm.at_U0("gain_down_db") <= -20 * np.log10(2.0)
    assert lm.at_U0("phase_deg") >= 60.0
    # |1 + L| >= 1 (Kalman's inequality) gives |S| <= 1, so |S - 1/2| <= 3/2: alpha >= 2/3
    assert lm.at_U0("disk") >= 2.0 / 3.0
    D, N = loop_polynomials(Loop.of(load_design("designs/suboff-lqr.toml")), [1.0])
    w = np.logspace(-4, 2, 2001)
    assert np.all(np.abs(np.polyval(D[0, ::-1] + N[0, ::-1], 1j * w) / np.polyval(D[0, ::-1], 1j * w)) >= 1 - 1e-9)
