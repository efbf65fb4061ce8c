"""The secondary equilibria followed at fixed T_C' levels (bifurcation/secondary_scan.py).

Checked: every Hopf point the scan finds on `suboff-slow` lies on a curve continued from
its ZH point, and with those curves withheld the scan starts the same curves itself
(the same GH points, ending at the same ZH point); a point off a curve is not matched;
the baseline's branches end where the planes are hard over, at the equilibrium solved
for directly with the planes at their stop; beside the NPS AUV's BT point the scan finds
no Hopf point, as a scan ten times finer does not either.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.optimize as so

from workbench.bifurcation import secondary_scan as ss
from workbench.bifurcation.maps import bifurcation_map
from workbench.bifurcation.secondary import _Defining, secondary_hopf_curves
from workbench.model.design import load_design
from workbench.model.dynamics import reduced_model
from workbench.model.family import family_gains_at
from workbench.model.nonlinear import smooth_rhs


@pytest.fixture(scope="module")
def slow():
    d = load_design("designs/suboff-slow.toml")
    bm = bifurcation_map(d, codim2=True)
    window = (tuple(bm.u_ratio_range), tuple(d.T_C_range))
    (zh,) = [p for p in bm.codim2 if p.kind == "ZH"]
    curves = secondary_hopf_curves(d, [zh], window)
    levels = ss.secondary_levels((3.8981, 7.6961, 30.0), bm.codim2, window)
    branches = [b for T in levels for b in ss.scan_level(d, T, window)]
    return d, window, zh, curves, levels, branches


def test_levels_beside_the_zh_point_are_scanned(slow):
    d, window, zh, curves, levels, branches = slow
    assert levels == pytest.approx(sorted([3.8981, 7.6961, 30.0, zh.T_C * 0.98, zh.T_C * 1.02]), abs=1e-6)
    assert len(branches) == 2 * len(levels)  # one pitchfork crossing, both sides
    assert all(b.end.startswith("saturated") for b in branches)


def test_every_scanned_hopf_point_lies_on_a_curve_from_the_zh_point_suboff_slow(slow):
    """Hopf points at every level above the ZH point (the curves rise from it in T_C'),
    each confirmed by the eigenvalues at the scanned equilibrium, each on the curve of
    its side."""
    d, window, zh, curves, levels, branches = slow
    settled, new = ss.settle_scan(d, branches, curves, window)
    assert new == ()
    F = _Defining(d)
    for b in settled:
        assert len(b.hopf) == (1 if b.T_C > zh.T_C else 0), b
        for h in b.hopf:
            assert h["curve"] == ("Hs1" if b.side > 0 else "Hs2") and np.sign(h["z"]) == b.side
            f, J, _ = F(np.array([h["x"]]), np.array([h["u_ratio"]]), np.array([b.T_C]))
            lam = np.linalg.eigvals(J[0])
            k = int(np.argmin(np.abs(lam - 1j * h["omega"])))
            assert abs(lam[k].real) < 1e-7 * h["omega"] and abs(lam[k].imag - h["omega"]) < 1e-6 * h["omega"]
        js = json.loads(json.dumps(b.to_dict(), allow_nan=False))
        assert js["steps"] == b.steps and len(js["hopf"]) == len(b.hopf)


def test_without_the_zh_curves_the_scan_starts_the_same_curves_suboff_slow(slow):
    """Started from a scanned Hopf point and followed both ways, each curve runs back to
    the ZH point (within 1e-3 in U/U0 and T_C'/10) and has the GH points of the curve
    continued from the ZH point, to 1e-6."""
    d, window, zh, curves, levels, branches = slow
    settled, new = ss.settle_scan(d, branches, (), window)
    assert [c.label for c in new] == ["Hs1", "Hs2"] and [c.side for c in new] == [1, -1]
    assert {h["curve"] for b in settled for h in b.hopf if b.side > 0} == {"Hs1"}
    for c, ref in zip(new, curves, strict=True):
        assert c.zh is None and c.first_end.startswith("level_flight")
        u, t = (float(v) for v in c.first_end.split("near (")[1].split(")")[0].split(", "))
        assert np.hypot(u - zh.u_ratio, (t - zh.T_C) / 10) < 1e-3
        assert c.end == "window_edge"
        assert len(c.special) == len(ref.special)
        for a, b in zip(c.special, ref.special, strict=True):
            assert a["u_ratio"] == pytest.approx(b["u_ratio"], abs=1e-6)
            assert a["T_C"] == pytest.approx(b["T_C"], abs=1e-6)
        js = json.loads(json.dumps(c.to_dict(), allow_nan=False))
        assert js["from"]["kind"] == "scan" and js["ends"][0] == c.first_end
        assert "from a Hopf point of the secondary equilibria's scan" in c.text()


def test_a_point_off_the_curve_is_not_on_it(slow):
    d, window, zh, curves, levels, branches = slow
    F = _Defining(d)
    h = next(h for b in branches if b.side > 0 for h in b.hopf)
    assert ss.on_curve(F, h, curves[0]) and not ss.on_curve(F, h, curves[1])
    moved = {**h, "u_ratio": h["u_ratio"] + 1e-5, "x": list(h["x"])}
    assert not ss.on_curve(F, moved, curves[0])


def test_the_baseline_branches_end_where_the_planes_are_hard_over():
    """Each branch leaves the pitchfork at U/U0 0.2128 and ends saturated, with no Hopf
    point; the end is the equilibrium with the planes at their stop (delta = -+delta_sat,
    so z drops out), solved for (theta, w, U/U0) directly by scipy's fsolve: the same
    U/U0 to 1e-6 and pitch to the 3 digits the end prints."""
    d = load_design()
    window = (tuple(d.u_ratio_range), tuple(d.T_C_range))
    model = reduced_model(d)
    for T in (1.0, 7.6961):
        brs = ss.scan_level(d, T, window)
        assert len(brs) == 2 and all(b.end.startswith("saturated") and not b.hopf for b in brs)
        for b in brs:
            u_end = float(b.end.split("at U/U0 ")[1].split(",")[0])
            th_end = float(b.end.split("pitch ")[1].split(" deg")[0])
            z_end = float(b.end.split("depth offset ")[1].split(" m")[0])
            K = family_gains_at(d, [T], [u_end])[0]
            z = np.sign(z_end) * 1e6 * d.delta_sat / abs(K[3])  # deep in saturation, on the branch's side

            def rest(v, K=K, z=z):
                th, w, u = v
                x = [np.array(th), np.array(w), np.array(0.0), np.array(z)]
                f = smooth_rhs(x, np.array(u * d.U0), list(K), model, d.delta_sat)
                return [float(f[1]), float(f[2]), float(f[3])]

            guess = [np.radians(th_end), u_end * d.U0 * np.tan(np.radians(th_end)), u_end]
            sol, info, ier, _ = so.fsolve(rest, guess, full_output=True, xtol=1e-13)
            assert ier == 1
            assert sol[2] == pytest.approx(u_end, abs=1e-6)
            assert np.degrees(sol[0]) == pytest.approx(th_end, abs=5e-3)  # printed to 3 digits


def test_beside_the_bt_point_no_hopf_point_as_a_finer_scan_agrees_npsauv(monkeypatch):
    """At T_C' 2 % either side of the NPS AUV's BT point: no Hopf point; above it one real
    eigenvalue crosses zero on each branch.  The same with steps ten times shorter."""
    d = load_design("designs/codim2-bt-npsauv.toml")
    bm = bifurcation_map(d, codim2=True)
    (bt,) = [p for p in bm.codim2 if p.kind == "BT"]
    window = (tuple(bm.u_ratio_range), tuple(d.T_C_range))
    coarse = [b for s in (-1, 1) for b in ss.scan_level(d, bt.T_C * (1 + s * ss.BESIDE), window)]
    for name in ("DS_MAX", "PLANE_STEP", "COMMAND_STEP"):
        monkeypatch.setattr(ss, name, getattr(ss, name) / 10)
    fine = [b for s in (-1, 1) for b in ss.scan_level(d, bt.T_C * (1 + s * ss.BESIDE), window, max_steps=4000)]
    assert all(b.steps > 5 * a.steps and b.end.startswith("saturated") for a, b in zip(coarse, fine, strict=True))
    for brs in (coarse, fine):
        assert [len(b.hopf) + b.unlocated for b in brs] == [0, 0, 0, 0]
        assert [b.real_crossings for b in brs] == [0, 0, 1, 1]


def test_with_the_zh_curves_withheld_the_atlas_and_report_carry_the_scanned_curves_suboff_slow(monkeypatch):
    """The whole path, with the ZH points' curves withheld (as for a curve that meets no
    ZH point): the atlas starts Hs1 and Hs2 from the scan, LPC1's end still names Hs1's
    GH point, the JSON says where each curve came from, and the report's map page draws
    and lists them."""
    from concurrent.futures import Future

    import workbench.bifurcation.atlas as atlas
    from workbench.presentation.report import analyses, front

    monkeypatch.setattr(atlas, "_default_levels", lambda design: (3.8981,))
    monkeypatch.setattr(atlas, "secondary_hopf_curves", lambda *a, **k: ())
    # the secondary equilibria's cycles are another test's (test_secondary.py)
    monkeypatch.setattr(atlas, "gh_start", lambda *a, **k: [])
    monkeypatch.setattr(atlas, "level_starts", lambda *a, **k: ([], []))

    class OnlyFolds:
        def submit(self, fn, *args):
            fut = Future()
            fut.set_result(fn(*args) if fn is analyses._task_folds else None)
            return fut

    data = analyses._start([load_design("designs/suboff-slow.toml")], True, OnlyFolds(), folds=True)
    at = data.wait("folds").folds
    assert [c.label for c in at.secondary] == ["Hs1", "Hs2"] and all(c.zh is None for c in at.secondary)
    (lpc,) = at.curves
    assert "generalized Hopf point of its Hopf curve Hs1" in lpc.ends[0]
    js = json.loads(json.dumps(at.to_dict(), allow_nan=False))
    assert [c["from"]["kind"] for c in js["secondary_hopf"]] == ["scan", "scan"]
    assert all(c["ends"][0].startswith("level_flight") for c in js["secondary_hopf"])
    fig = front._map_page(data, 3)
    assert {ln.get_gid() for ax in fig.axes for ln in ax.get_lines()} >= {"Hs1", "Hs2"}
    text = " ".join(" ".join(t.get_text() for t in fig.texts).split())  # the notes are wrapped
    assert "Hs1 (Hopf points of the secondary equilibrium" in text and "from a Hopf point of the scan" in text


def test_a_hopf_point_where_the_planes_saturate_is_located_as_by_a_finer_scan_robust(monkeypatch):
    """`suboff-robust` at T_C' 0.5: its secondary equilibria have a Hopf point (U/U0
    0.21148, depth offset 8 cm) where the planes go hard over, the loop's gain falling
    through decades within one 30 % step in |z|.  The steps limited by the planes'
    command locate it; with steps ten times shorter the same point to 1e-9."""
    d = load_design("designs/suboff-robust.toml")
    window = (tuple(d.u_ratio_range), tuple(d.T_C_range))
    coarse = ss.scan_level(d, 0.5, window)
    for name in ("DS_MAX", "PLANE_STEP", "COMMAND_STEP"):
        monkeypatch.setattr(ss, name, getattr(ss, name) / 10)
    fine = ss.scan_level(d, 0.5, window, max_steps=4000)
    for a, b in zip(coarse, fine, strict=True):
        assert b.steps > 5 * a.steps and b.end.startswith("saturated") and a.unlocated == b.unlocated == 0
        assert len(a.hopf) == len(b.hopf) == 1
        assert a.hopf[0]["u_ratio"] == pytest.approx(b.hopf[0]["u_ratio"], abs=1e-9)
        assert a.hopf[0]["z"] == pytest.approx(b.hopf[0]["z"], rel=1e-6)


def test_the_mirrored_side_equals_the_side_followed_on_its_own_suboff_slow(slow):
    """The -z side comes from mirroring the +z side (x -> -x: equilibria, their Jacobians
    computed there); followed on its own it has the same Hopf point to 1e-9 in U/U0.  A
    model whose mirrored points are no equilibria (a constant heave force added) is
    followed on its own instead."""
    d, window, zh, curves, levels, branches = slow
    F = _Defining(d)
    T = 4.75
    (plus, minus) = ss.scan_level(d, T, window)
    alone, _ = ss._branch(F, T, plus.pitchfork_u_ratio, -1, window)
    assert minus.side == alone.side == -1 and len(minus.hopf) == len(alone.hopf) == 1
    assert minus.hopf[0]["u_ratio"] == pytest.approx(alone.hopf[0]["u_ratio"], abs=1e-9)
    assert minus.hopf[0]["z"] == pytest.approx(alone.hopf[0]["z"], rel=1e-6)
    assert minus.end.startswith("saturated") and "depth offset -" in minus.end

    class Heave:  # the same model with a constant heave force: no longer odd in x
        design = F.design

        def __call__(self, X, u, T_C):
            f, J, c = F(X, u, T_C)
            return f + np.array([0.0, 1e-4, 0.0, 0.0]), J, c

    _, pts = ss._branch(F, T, plus.pitchfork_u_ratio, 1, window)
    assert ss._mirrored(F, T, plus, pts) is not None and ss._mirrored(Heave(), T, plus, pts) is None
