"""Exact crossings: closed forms, paper facts and an independent brute-force scan."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.linear.crossings import find_crossings, gains_for_levels
from workbench.model.design import load_design
from workbench.model.dynamics import reduced_model
from workbench.model.plant import closed_loop_matrix

from conftest import random_designs

KNOT = 1852.0 / 3600.0


def reversal_speed_closed_form(design) -> float:
    """det(A - B K) = 0: (b1 a21 - b2 a11) U^2 + (b1 a23 - b2 a13) z_GB = 0 (eqn 19)."""
    m = reduced_model(design)
    return float(np.sqrt(-(m.b1 * m.a23 - m.b2 * m.a13) * m.z_GB / (m.b1 * m.a21 - m.b2 * m.a11)))


def pitchforks(cs):
    return [c for c in cs.crossings if c.kind == "pitchfork"]


# -- pitchfork ------------------------------------------------------------------------

@pytest.mark.parametrize("T_C", [0.5, 2.0, 4.75, 12.0, 30.0])
def test_pitchfork_independent_of_TC_and_matches_closed_form(baseline, T_C):
    (p,) = pitchforks(find_crossings(baseline, T_C))
    assert p.U == pytest.approx(reversal_speed_closed_form(baseline), rel=1e-12)


def test_pitchfork_scales_with_sqrt_zGB():
    U = [pitchforks(find_crossings(load_design(None, [f"z_GB={z}"])))[0].U for z in (0.03, 0.12)]
    assert U[1] / U[0] == pytest.approx(2.0, rel=1e-12)


def test_pitchfork_tends_to_zero_as_alpha_tends_to_one():
    # roughly U_p ~ sqrt(1 - alpha): the plane force vanishes as alpha -> 1
    U = [reversal_speed_closed_form(load_design(None, [f"alpha={a}"]))
         for a in (0.0, 0.5, 0.9, 0.99, 0.9999)]
    assert all(np.diff(U) < 0) and U[-1] < 0.02 * U[0]
    cs = find_crossings(load_design(None, ["alpha=1"]), u_ratio_range=(1e-3, 2.0))
    assert pitchforks(cs) == []


def test_seed_paper_reversal_speed_in_knots():
    # docs/vehicles.md, "What the seed paper says": near 1.1 kt at z_GB = 3 cm and 2.2 kt at 12 cm (the paper
    # quotes 1.2 and 2.4 kt with data it does not give); 2 digits printed.
    for z, kt in ((0.03, 1.1), (0.12, 2.2)):
        U = pitchforks(find_crossings(load_design(None, [f"z_GB={z}"])))[0].U
        assert U / KNOT == pytest.approx(kt, abs=0.05)


# -- Hopf -----------------------------------------------------------------------------

def test_papoulias_table2_point_d_hopf_near_U0(baseline):
    """Table 2, point d: at T_C' = 4.75 a Hopf crossing at U_C ~ 1.02 U0, omega0 0.0558.

    The paper's z_GB, C_D and bow-plane data for that figure are not given, so this
    compares magnitudes: U_C within 1.00-1.06 U0 and omega0 within 5 % of the table.
    """
    hopf = [c for c in find_crossings(baseline).crossings if c.kind == "hopf"]
    first = min(hopf, key=lambda c: c.u_ratio)
    assert 1.0 < first.u_ratio < 1.06
    assert first.omega == pytest.approx(0.0558, rel=0.05)
    assert first.transversality > 0  # loss of stability as U grows past U_C


def test_papoulias_table1_near_zero_real_eigenvalue_beside_pair(baseline):
    """Table 1, points a-c: a real eigenvalue of order -1e-4..-1e-2 1/s beside the
    oscillatory pair; the crossing labels must not be fooled by it."""
    m = reduced_model(baseline)
    K = gains_for_levels(m, [baseline.T_C])[0]
    for u in (0.50, 0.62, 0.94):
        ev = np.linalg.eigvals(closed_loop_matrix(m, K, u * baseline.U0))
        real = ev[np.abs(ev.imag) < 1e-12]
        assert np.min(np.abs(real)) < 2e-2 and np.sum(np.abs(ev.imag) > 1e-3) == 2


def test_close_crossings_near_U0_are_separated(baseline):
    cs = find_crossings(baseline, T_C=30.0)
    near = [c for c in cs.crossings if abs(c.u_ratio - 1) < 2e-3]
    assert len(near) == 2 and all(c.kind == "hopf" for c in near)
    assert 5e-4 < near[1].u_ratio - near[0].u_ratio < 2e-3
    assert near[0].transversality < 0 < near[1].transversality


def test_each_crossing_has_the_eigenvalue_it_claims(baseline):
    m = reduced_model(baseline)
    for T_C in (4.75, 10.0, 30.0):
        cs = find_crossings(baseline, T_C)
        for c in cs.crossings:
            ev = np.linalg.eigvals(closed_loop_matrix(m, cs.K, c.U))
            target = 1j * c.omega
            k = np.argmin(np.abs(ev - target))
            assert abs(ev[k] - target) < 1e-9 * max(1.0, c.omega) + 1e-12
            # transversality against a central difference of that eigenvalue
            h = 1e-6
            lam = [np.linalg.eigvals(closed_loop_matrix(m, cs.K, (c.u_ratio + s * h) * baseline.U0))
                   for s in (-1, 1)]
            re = [lv[np.argmin(np.abs(lv - target))].real for lv in lam]
            assert (re[1] - re[0]) / (2 * h) == pytest.approx(c.transversality, rel=1e-4, abs=1e-9)


def test_stable_interval_is_stable(baseline):
    cs = find_crossings(baseline)
    lo, hi = cs.stable_interval()
    m = reduced_model(baseline)
    inside = np.linspace(lo, hi, 200)[1:-1] * baseline.U0
    assert np.all(np.linalg.eigvals(closed_loop_matrix(m, cs.K, inside)).real < 0)
    for edge, step in ((lo, -1e-4), (hi, 1e-4)):
        ev = np.linalg.eigvals(closed_loop_matrix(m, cs.K, (edge + step) * baseline.U0))
        assert np.max(ev.real) > 0


def test_map_unchanged_when_plane_effectiveness_scaled():
    """Section 5.2: the linear maps are identical for 0.1x to 1x plane coefficients."""
    ref = find_crossings(load_design(), T_C=12.0).crossings
    for s in (0.1, 0.3):
        got = find_crossings(load_design(None, [f"plane_scale={s}"]), T_C=12.0).crossings
        assert [c.kind for c in got] == [c.kind for c in ref]
        np.testing.assert_allclose([c.u_ratio for c in got], [c.u_ratio for c in ref], rtol=1e-9)
        np.testing.assert_allclose([c.omega for c in got], [c.omega for c in ref], rtol=1e-8)


# -- brute force ----------------------------------------------------------------------

def n_unstable(model, K, u, U0):
    ev = np.linalg.eigvals(closed_loop_matrix(model, K, np.atleast_1d(u) * U0))
    return np.sum(ev.real > 0, axis=-1)


def brute_force_crossings(design, K, lo, hi, n=3000):
    """Independent of the polynomial route: the number N of eigenvalues with Re > 0 on a
    dense grid; N changes by 1 when a real eigenvalue crosses (pitchfork) and by 2 when a
    pair does (Hopf); break-ins in the right half plane leave N unchanged.  Each change
    is located by bisection on N."""
    m = reduced_model(design)
    u = np.linspace(lo, hi, n)
    N = n_unstable(m, K, u, design.U0)
    out = []
    for i in np.nonzero(np.diff(N))[0]:
        a, b, Na, Nb = u[i], u[i + 1], N[i], N[i + 1]
        for _ in range(60):
            mid = 0.5 * (a + b)
            Nm = n_unstable(m, K, mid, design.U0)[0]
            if Nm == Na:
                a = mid
            else:
                b, Nb = mid, Nm
        kind = {1: "pitchfork", 2: "hopf"}.get(abs(int(Nb) - int(Na)), "multiple")
        out.append((0.5 * (a + b), kind))
    return out, (hi - lo) / (n - 1)


@pytest.mark.parametrize("chunk", range(4))
def test_crossings_agree_with_brute_force_scan(chunk):
    designs = random_designs(200)[chunk * 50:(chunk + 1) * 50]
    for d in designs:
        cs = find_crossings(d)
        lo, hi = d.u_ratio_range
        bf, h = brute_force_crossings(d, cs.K, lo, hi)
        ours = list(cs.crossings)
        # every crossing the scan sees is ours, same kind, same place
        for u, kind in bf:
            match = [c for c in ours if abs(c.u_ratio - u) < 1e-8 * max(1.0, u)]
            assert len(match) == 1, (d.to_dict(), u, kind, [(c.u_ratio, c.kind) for c in ours])
            assert match[0].kind == kind
        # ours that the coarse scan missed come in pairs within one grid step; a local
        # scan 1000x finer must see them
        seen = {round(u, 6) for u, _ in bf}
        missed = [c for c in ours if round(c.u_ratio, 6) not in seen and
                  not any(abs(c.u_ratio - u) < 1e-8 for u, _ in bf)]
        for c in missed:
            fine, _ = brute_force_crossings(d, cs.K, max(lo, c.u_ratio - 2 * h), min(hi, c.u_ratio + 2 * h), n=4000)
            assert any(abs(c.u_ratio - u) < 1e-8 and k == c.kind for u, k in fine), (d.to_dict(), c)


@pytest.mark.parametrize("sets, window, want", [
    (["U0=9.000248", "T_C=1.261701", "z_GB=0.008026", "alpha=0.2414"], [0.0099, 7.7135], [(0.0383, 0.0611),
                                                                                          (0.12406, 0.2491)]),
    (["U0=3.691", "z_GB=0.00445", "T_C=0.5455"], [0.019, 7.97], [(0.06951, 0.1032), (0.16743, 0.2337)]),
])
def test_integral_action_keeps_its_hopf_crossings_in_a_wide_window(sets, window, want):
    """Issue 20 item 1: with integral action and a window reaching close to U = 0 the
    companion roots of the window-shifted polynomial were lost in the cluster of roots
    at u = 0: the Hopf crossings vanished and the stable interval was not resolved (a
    sweep reported P(stable) = 0 where it is 1).  The answer must not depend on the
    window, and the eigenvalues say so directly."""
    from workbench.linear.eigen import closed_loop_eigenvalues

    base = load_design(None, sets + ['controller.type="integral"'])
    wide = base.with_(map={"u_ratio": window})
    cs = find_crossings(wide)
    hopf = [(c.u_ratio, c.omega) for c in cs.crossings if c.kind == "hopf"]
    for u, w in want:
        assert any(abs(u - a) < 1e-4 and abs(w - b) < 1e-3 for a, b in hopf), (u, w, hopf)
    narrow = find_crossings(base.with_(map={"u_ratio": [0.05, 2.0]}))
    iv, ivn = cs.stable_interval(), narrow.stable_interval()
    assert iv is not None and ivn is not None and iv[0] == pytest.approx(ivn[0], abs=1e-9)
    for u in np.linspace(iv[0] + 1e-3, min(iv[1] or 2.0, 2.0) - 1e-3, 25):
        assert np.max(closed_loop_eigenvalues(wide, u).real) < 0


def test_a_slow_integral_autopilot_keeps_its_hopf_crossing_and_its_frequency():
    """Issue 20 campaign (oracle test at 20x): SUBOFF at U0 0.25 m/s, z_GB 1 m,
    alpha 1, T_C' 10^4, integral action.  omega^2 = (c4 c1 - c0) / (c4 c3 - c2) is a
    ratio of two cancellations there (c0, c1 ~ 1e-21): it came out 1/0, a crossing with
    omega = inf and RuntimeWarnings.  The Hopf point is at U/U0 0.8331174, and its
    omega is the eigenvalues' (1.2507 rad/s), with no warning."""
    import warnings

    from workbench.linear.eigen import closed_loop_eigenvalues

    d = load_design(None, ["U0=0.25", "z_GB=1.0", "T_C=10000.0", "alpha=1.0", 'controller.type="integral"',
                           "map.u_ratio=[0.1, 2.0]"])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        cs = find_crossings(d)
    hopf = [c for c in cs.crossings if c.kind == "hopf"]
    assert len(hopf) == 1 and hopf[0].u_ratio == pytest.approx(0.8331174, abs=1e-6)
    ev = closed_loop_eigenvalues(d, hopf[0].u_ratio)
    k = np.argmin(np.abs(ev.real) + np.where(ev.imag > 0.1, 0, np.inf))
    assert hopf[0].omega == pytest.approx(ev[k].imag, rel=1e-6) and hopf[0].transversality > 0
