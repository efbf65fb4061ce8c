"""Gains scheduled on speed (issue 23): the controller type, its exact crossings piece
by piece against a dense eigenvalue scan, a schedule of one knot against fixed gains,
and the analyses that take fixed gains refusing a schedule in one line."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from workbench.errors import InputError
from workbench.linear.crossings import find_crossings
from workbench.linear.eigen import closed_loop_eigenvalues, eigenvalues_at
from workbench.model.control_law import design_gains, desired_coefficients, gains_for_polynomials
from workbench.model.controllers import Scheduled
from workbench.model.design import load_design
from workbench.model.dynamics import reduced_model
from workbench.model.loop import Loop

from conftest import DESIGNS, examples


def _knot_gains(d, knots, T_C=None):
    """Pole placement at each knot's own speed: four poles at -(U/U0) / T_C (the same
    T_C' in boat lengths at every speed)."""
    m = reduced_model(d)
    T = d.T_C if T_C is None else T_C
    return tuple(tuple(float(k) for k in gains_for_polynomials(m, desired_coefficients(T, u * d.U0, m.L),
                                                                 U0=u * d.U0)) for u in knots)


@pytest.fixture(scope="module")
def baseline():
    return load_design(DESIGNS / "suboff-baseline.toml")


@pytest.fixture(scope="module")
def scheduled(baseline):
    knots = (0.35, 0.6, 1.0, 1.5, 2.0)
    return replace(baseline, controller=Scheduled(u_ratio=knots, K=_knot_gains(baseline, knots)))


def test_the_schedule_is_linear_between_knots_and_constant_outside(scheduled):
    s = scheduled.controller
    K = np.array(s.K)
    assert np.allclose(s.gains_at_u(np.array(s.u_ratio)), K, rtol=0, atol=0)
    assert np.allclose(s.gains_at_u(0.8), 0.5 * (K[1] + K[2]), rtol=1e-14)
    assert np.array_equal(s.gains_at_u(0.1), K[0]) and np.array_equal(s.gains_at_u(3.0), K[-1])
    for p in s.pieces():  # each piece reproduces the interpolation
        u = np.clip(np.linspace(p.lo if np.isfinite(p.lo) else 0.05, p.hi if np.isfinite(p.hi) else 3, 7), 0.05, 3)
        assert np.allclose(p.K0 + u[:, None] * p.K1, s.gains_at_u(u), rtol=1e-12, atol=1e-15)


def test_a_schedule_of_one_knot_is_the_fixed_gain_design(baseline):
    K = design_gains(baseline)
    one = replace(baseline, controller=Scheduled(u_ratio=(1.0,), K=(tuple(float(k) for k in K),)))
    a, b = find_crossings(one), find_crossings(baseline)
    assert a.stable_interval() == b.stable_interval()
    assert [c.u_ratio for c in a.crossings] == [c.u_ratio for c in b.crossings]
    assert np.array_equal(closed_loop_eigenvalues(one, 0.7), closed_loop_eigenvalues(baseline, 0.7))


def _scan_changes(d, n=40001, window=None):
    u = np.linspace(*(window or d.u_ratio_range), n)
    st_ = np.all(closed_loop_eigenvalues(d, u).real < 0, axis=1)
    i = np.nonzero(st_[1:] != st_[:-1])[0]
    return u, 0.5 * (u[i] + u[i + 1])


def _assert_ends_are_the_scans_changes(d, cs, n):
    """The ends of the exact stable ranges against an n-point eigenvalue scan (spacing h):
    every change of stability the scan sees is an end, to h; an end the scan misses is
    one of two closer together than h (a sliver of stability or of instability that falls
    between two grid points), and a local scan 1000 times finer sees every end, to its
    own spacing."""
    u, changes = _scan_changes(d, n)
    h = u[1] - u[0]
    ends = np.array(sorted({e for r in cs.stable_ranges for e in r} - set(d.u_ratio_range)))
    assert all(np.any(np.abs(ends - c) < h) for c in changes), (changes, ends)
    missed = [e for e in ends if not np.any(np.abs(changes - e) < h)]
    assert len(missed) % 2 == 0, missed
    assert all(b - a < h for a, b in zip(missed[::2], missed[1::2], strict=True)), missed
    for e in ends:
        fine, near = _scan_changes(d, 2001, (e - h, e + h))
        assert np.any(np.abs(near - e) < fine[1] - fine[0]), (e, near)
    return ends


def test_crossings_of_a_schedule_equal_a_dense_eigenvalue_scan(scheduled):
    """Every change of stability along a 40,001-point eigenvalue scan is an exact
    crossing (to the grid spacing), and every crossing that changes the stability is
    such a change; the stable interval's ends are among them."""
    cs = find_crossings(scheduled)
    ends = _assert_ends_are_the_scans_changes(scheduled, cs, 40001)
    cu = np.array([c.u_ratio for c in cs.crossings])
    assert all(np.min(np.abs(cu - e)) < 1e-9 for e in ends)
    lo, hi = cs.stable_interval()
    assert lo < 1.0 < hi and np.all(closed_loop_eigenvalues(scheduled, np.linspace(lo, hi, 50)[1:-1]).real < 0)


@settings(max_examples=examples(12), deadline=None)
@given(st.lists(st.floats(0.7, 1.3), min_size=12, max_size=12), st.floats(3.0, 8.0))
@example(scales=[0.8125, 1.1171875, 1.26953125] + [1.0] * 9, T_C=5.4453125)
def test_crossings_of_random_schedules_equal_the_scan(scales, T_C):
    """Random schedules (the knot designs' gains scaled by 0.7-1.3 each): the exact
    crossings still equal the dense scan.  The example is one hypothesis found: a stable
    sliver U/U0 0.2128407-0.2128549 (between the pitchfork and a Hopf crossing, 1.4e-5
    wide) that falls between two points of the 20,001-point scan, which the finer local
    scan sees."""
    d = load_design(DESIGNS / "suboff-baseline.toml")
    knots = (0.4, 1.0, 1.7)
    K = np.array(_knot_gains(d, knots, T_C)) * np.array(scales).reshape(3, 4)
    K[:, 3] = np.abs(K[:, 3])
    ds = replace(d, controller=Scheduled(u_ratio=knots, K=tuple(tuple(map(float, r)) for r in K)))
    _assert_ends_are_the_scans_changes(ds, find_crossings(ds), 20001)


def test_eigenvalues_of_a_schedule_use_the_gains_at_that_speed(scheduled):
    s = scheduled.controller
    pe = eigenvalues_at(scheduled, 0.8)
    assert np.allclose(pe.K, s.gains_at_u(0.8), rtol=1e-15)
    fixed = replace(scheduled, controller=Scheduled(u_ratio=(1.0,), K=(tuple(s.gains_at_u(0.8)),)))
    assert np.allclose(np.sort_complex(pe.eigenvalues), np.sort_complex(closed_loop_eigenvalues(fixed, 0.8)))


def test_normal_forms_of_a_schedule_freeze_the_gains_at_each_crossing(scheduled):
    from workbench.bifurcation.normal_form import hopf_normal_form, normal_forms

    cs, nfs = normal_forms(scheduled)
    c = next(x for x in cs.crossings if x.kind == "hopf" and x.u_ratio > 0.5)
    frozen = Loop.of(scheduled).frozen(c.u_ratio)
    assert hopf_normal_form(frozen, c).l1 == pytest.approx(c.l1, rel=1e-12)


def test_the_design_file_reads_back_and_bad_schedules_are_refused(tmp_path, scheduled, cli):
    from workbench.model.design import load_design as load

    text = (DESIGNS / "suboff-baseline.toml").read_text()
    t = scheduled.controller.table()
    good = tmp_path / "s.toml"
    good.write_text(text + f'\n[controller]\ntype = "scheduled"\nu_ratio = {list(t["u_ratio"])}\nK = {t["K"]}\n')
    assert load(good).controller == scheduled.controller
    bad = {
        "decreasing": 'u_ratio = [1.0, 0.5]\nK = [[1, 1, 1, 1e-4], [1, 1, 1, 1e-4]]',
        "rows": 'u_ratio = [0.5, 1.0]\nK = [[1, 1, 1, 1e-4]]',
        "short row": 'u_ratio = [0.5, 1.0]\nK = [[1, 1, 1, 1e-4], [1, 1, 1]]',
        "no depth": 'u_ratio = [1.0]\nK = [[1, 1, 1, 0]]',
        "no K": 'u_ratio = [1.0]',
        "text": 'u_ratio = ["fast"]\nK = [[1, 1, 1, 1e-4]]',
        "zero": 'u_ratio = [0.0, 1.0]\nK = [[1, 1, 1, 1e-4], [1, 1, 1, 1e-4]]',
    }
    for name, body in bad.items():
        p = tmp_path / f"bad-{name.replace(' ', '_')}.toml"
        p.write_text(text + f'\n[controller]\ntype = "scheduled"\n{body}\n')
        with pytest.raises(InputError):
            load(p)
        r = cli("crossings", str(p))
        assert r.code == 2 and "Traceback" not in r.err and len(r.err.strip().splitlines()) == 1, (name, r.err)


def test_map_and_tc_take_a_schedule(tmp_path, scheduled, cli):
    """map, crossings --tc and eig --tc fly the member of the knots' family (the map's
    row at that T_C')."""
    from workbench.model.loop import family_member

    text = (DESIGNS / "suboff-baseline.toml").read_text()
    t = scheduled.controller.table()
    p = tmp_path / "s.toml"
    p.write_text(text + f'\n[controller]\ntype = "scheduled"\nu_ratio = {list(t["u_ratio"])}\nK = {t["K"]}\n')
    r = cli("crossings", str(p), "--tc", "9", "--json", "-")
    assert r.code == 0, r.err
    want = find_crossings(family_member(load_design(p), 9.0))
    assert [c["u_ratio"] for c in r.json()["crossings"]] == [c.u_ratio for c in want.crossings]
    assert r.json()["design"]["controller"]["type"] == "scheduled"
    r = cli("eig", str(p), "--tc", "9", "--u-ratio", "0.8", "--json", "-")
    assert r.code == 0, r.err
    r = cli("map", str(p), "--json", "-")
    assert r.code == 0, r.err
    assert {b["kind"] for b in r.json()["boundaries"]} >= {"pitchfork"}


@pytest.fixture(scope="module")
def lqr_schedule():
    """The LQR design's gains, scaled by 1 + 0.2 (U/U0 - 1) at three knots."""
    d = load_design(DESIGNS / "suboff-lqr.toml")
    K = design_gains(d)
    knots = (0.5, 1.0, 1.5)
    return d, replace(d, controller=Scheduled(u_ratio=knots, K=tuple(tuple(float(k) for k in K * (1 + 0.2 * (u - 1)))
                                                                       for u in knots)))


def test_the_robustness_proof_of_one_knot_is_that_of_the_fixed_gains(lqr_schedule):
    from workbench.linear.robust import robust_interval

    d, _ = lqr_schedule
    one = replace(d, controller=Scheduled(u_ratio=(1.0,), K=(tuple(float(k) for k in design_gains(d)),)))
    a, b = (robust_interval(x, coefficients=["M_w", "M_q"]) for x in (one, d))
    assert a.proven_interval == b.proven_interval and a.worst_found == b.worst_found


def test_the_robustness_proof_of_a_schedule_holds_piece_by_piece(lqr_schedule):
    """Over the pieces of a schedule: a box of one point gives the exact nominal interval
    (to 1e-9), and 200 vehicles of the box at speeds of the proven interval, across the
    knots, are stable by the eigenvalues of their own loop with the gains of that speed."""
    from workbench.linear.robust import robust_interval

    _, s = lqr_schedule
    names = ["M_w", "M_q", "Z_delta", "M_delta"]
    point = robust_interval(s, coefficients=names, scale=0.0, gap=1e-10)
    nominal = find_crossings(s).stable_interval()
    assert point.proven_interval[0] == pytest.approx(nominal[0], abs=1e-9)
    r = robust_interval(s, coefficients=names)
    assert r.status == "proven" and r.gap <= 0.005
    lo, hi = r.proven_interval
    rng = np.random.default_rng(7)
    box = {n: (a, b) for n, a, b in r.box}
    for i in range(200):
        u = float(rng.uniform(lo, hi)) if i % 4 else float(rng.choice([0.5, 1.0, 1.5, lo, hi]))
        mu = {n: float(rng.uniform(*box[n]) if i % 3 else box[n][rng.integers(2)]) for n in names}
        v = replace(s, vehicle=s.vehicle.scaled(mu))
        assert np.max(closed_loop_eigenvalues(v, u).real) < 0, (u, mu)


def test_the_vector_field_of_a_schedule_flies_the_gains_of_each_speed(scheduled):
    """The field's f at each state's own speed equals the fixed-gain field with the gains
    of that speed; its Jacobian and d f/du (which carries dK/du) match central
    differences inside a piece."""
    from workbench.model.vectorfield import dive_plane_field

    f = dive_plane_field(scheduled)
    rng = np.random.default_rng(3)
    X = rng.normal(scale=[0.05, 0.05, 0.02, 1.0], size=(6, 4)).T
    u = np.array([0.4, 0.7, 0.9, 1.2, 1.7, 1.9])
    s = scheduled.controller
    for j in range(len(u)):
        one = Scheduled(u_ratio=(1.0,), K=(tuple(s.gains_at_u(u[j])),))
        fixed = dive_plane_field(replace(scheduled, controller=one))
        assert np.allclose(f.f(X[:, [j]], u[j]), fixed.f(X[:, [j]], u[j]), rtol=1e-13, atol=1e-15)
    x, uu, h = X[:, [2]], 0.8, 1e-6
    J = f.jac(x, uu)[0]
    Jn = np.stack([(f.f(x + h * e[:, None], uu) - f.f(x - h * e[:, None], uu))[:, 0] / (2 * h) for e in np.eye(4)],
                  axis=1)
    assert np.allclose(J, Jn, rtol=1e-6, atol=1e-9)
    dp = (f.f(x, uu + h) - f.f(x, uu - h))[:, 0] / (2 * h)
    assert np.allclose(f.dfdp(x, uu)[:, 0], dp, rtol=1e-6, atol=1e-10)


def test_cycles_of_a_schedule_are_periodic_orbits_of_the_frozen_loop(scheduled):
    """Cycles continued from the schedule's Hopf point at 1.302 U0: each orbit, flown for
    one period by the scalar nonlinear model with the gains frozen at its own speed (an
    independent integration, not the collocation's field), comes back to its start."""
    from scipy.integrate import solve_ivp

    from workbench.bifurcation.cycles import cycle_branches
    from workbench.model.nonlinear import closed_loop

    cb = cycle_branches(scheduled, max_amplitude_deg=5.0, hopf_filter=lambda c: abs(c.u_ratio - 1.302) < 1e-3)
    assert len(cb.branches) == 1
    pts = cb.branches[0].points
    for p in (pts[len(pts) // 3], pts[-1]):
        cl = closed_loop(Loop.of(scheduled).frozen(p.u_ratio), p.u_ratio)
        x0 = np.array(p.x0)
        sol = solve_ivp(cl.rhs, (0.0, p.period), x0, method="DOP853", rtol=1e-11, atol=1e-13)
        scale = np.array([0.01, 0.01, 0.001, 1.0])
        assert np.max(np.abs(sol.y[:, -1] - x0) / scale) < 1e-4, (p.u_ratio, sol.y[:, -1] - x0)


def test_the_tolerance_of_a_schedule_at_a_speed_is_that_of_its_frozen_gains(scheduled):
    """The disturbance tolerance at U/U0 1.06 of the schedule equals that of fixed gains
    equal to the schedule's there: the ensemble flies each speed's own gains."""
    from workbench.timedomain.tolerance import disturbance_tolerance

    u = 1.06
    s = scheduled.controller
    frozen = replace(scheduled, controller=Scheduled(u_ratio=(1.0,), K=(tuple(float(k) for k in s.gains_at_u(u)),)))
    a = disturbance_tolerance(scheduled, u_ratios=[u], duration=300.0, cycles=False, rounds=2)
    b = disturbance_tolerance(frozen, u_ratios=[u], duration=300.0, cycles=False, rounds=2)
    pa = [p for p in a.points if not p.at_boundary]
    pb = [p for p in b.points if not p.at_boundary]
    assert len(pa) == len(pb) == 1 and pa[0].theta_deg == pb[0].theta_deg and pa[0].w == pb[0].w
    assert pa[0].theta_deg is not None


_values = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-5, 5), st.text(max_size=3),
                    st.booleans(), st.none())


@settings(max_examples=examples(200), deadline=None)
@given(st.one_of(st.lists(_values, max_size=5), _values),
       st.one_of(st.lists(st.one_of(st.lists(_values, max_size=6), _values), max_size=5), _values))
def test_fuzzed_schedule_tables_are_read_or_refused_in_one_line(u, K):
    """Any [controller] table of type scheduled: a Scheduled value, or one InputError line."""
    from workbench.model.controllers import from_table

    try:
        c = from_table({"type": "scheduled", "u_ratio": u, "K": K}, source="f.toml", src=lambda k: "f.toml",
                       delta_sat=0.4)
    except InputError as e:
        assert "\n" not in str(e)
        return
    assert isinstance(c, Scheduled) and len(c.K) == len(c.u_ratio) and all(np.isfinite(np.array(c.K)).ravel())


# -- the map of a schedule ---------------------------------------------------------------

def test_the_knot_family_passes_through_the_schedule_and_scales_its_poles(scheduled):
    """At the design's own T_C' the family's knot gains are the schedule's; at another
    T_C' the closed-loop poles at each knot's speed are the schedule's scaled by
    T_C(design) / T_C'."""
    from workbench.model.plant import closed_loop_matrix

    d, s = scheduled, scheduled.controller
    m = reduced_model(d)
    Kk = s.knot_family(m, d.U0, d.T_C, [d.T_C, 2.5 * d.T_C])
    assert np.allclose(Kk[0], np.array(s.K), rtol=1e-9, atol=1e-12)
    for u, K_own, K_slow in zip(s.u_ratio, s.K, Kk[1], strict=True):
        # the characteristic polynomials (this fixture's poles are four-fold: their
        # floating-point eigenvalues scatter by eps^(1/4))
        p = np.poly(closed_loop_matrix(m, np.array(K_own), u * d.U0)).real
        q = np.poly(closed_loop_matrix(m, K_slow, u * d.U0)).real
        assert np.allclose(q, p / 2.5 ** np.arange(5), rtol=1e-8, atol=0), (u, q, p)


def test_a_one_knot_schedules_map_is_the_fixed_gains_map(baseline):
    """The map of a schedule of one knot is that of its gains given as explicit gains."""
    from workbench.linear.maps import linear_map
    from workbench.model.controllers import Explicit

    K = tuple(float(k) for k in design_gains(baseline))
    one = replace(baseline, controller=Scheduled(u_ratio=(1.0,), K=(K,)))
    fixed = replace(baseline, controller=Explicit(K=K))
    a, b = linear_map(one, levels=40), linear_map(fixed, levels=40)
    assert [x.label for x in a.boundaries] == [x.label for x in b.boundaries]
    for x, y in zip(a.boundaries, b.boundaries, strict=True):
        assert np.array_equal(x.u_ratio, y.u_ratio) and np.array_equal(x.T_C, y.T_C)


@pytest.fixture(scope="module")
def shipped_map():
    from workbench.bifurcation.maps import bifurcation_map

    d = load_design(DESIGNS / "suboff-scheduled.toml")
    return d, bifurcation_map(d, levels=60, strips=True, codim2=True)


def test_the_map_of_a_schedule_is_its_members_crossings_level_by_level(shipped_map):
    """On each level of the shipped schedule's map the boundary points are the exact
    crossings of the family's member there (find_crossings, itself checked against an
    eigenvalue scan above), and the stable strips are its stable ranges."""
    from workbench.model.loop import family_member

    d, bmap = shipped_map
    for k in (0, 15, 30, 45, 59):
        T = float(bmap.T_C_levels[k])
        cs = find_crossings(family_member(d, T))
        want = sorted(c.u_ratio for c in cs.crossings)
        got = sorted(float(u) for b in bmap.boundaries for t, u in zip(b.T_C, b.u_ratio, strict=True) if t == T)
        assert len(got) == len(want) and np.allclose(got, want, rtol=0, atol=1e-9), (T, got, want)
        st = bmap.strips
        mine = [(float(a), float(b)) for a, b, r, c in zip(st.u_lo, st.u_hi, st.row, st.code, strict=True)
                if r == k and c == 0]
        assert len(mine) == len(cs.stable_ranges)
        assert np.allclose(mine, [(a, b) for a, b in cs.stable_ranges], rtol=0, atol=1e-6), (T, mine)


def test_every_point_of_a_schedules_map_is_on_the_imaginary_axis(shipped_map):
    """The direct test at every boundary point: an eigenvalue of A - B K(T_C', U/U0)
    (the member's gains at that speed) lies on the axis, at 0 on the pitchfork and at
    +-i omega on a Hopf curve; the codimension-2 points pass the same test."""
    from workbench.model.family import family_gains_at
    from workbench.model.plant import closed_loop_matrix

    d, bmap = shipped_map
    m = reduced_model(d)
    for b in bmap.boundaries:
        K = family_gains_at(d, b.T_C, b.u_ratio)
        ev = np.linalg.eigvals(closed_loop_matrix(m, K, b.u_ratio * d.U0))
        target = 1j * np.asarray(b.omega)
        miss = np.min(np.abs(ev - target[:, None]), axis=1)
        assert np.all(miss < 1e-6 * np.maximum(1.0, np.max(np.abs(ev), axis=1))), (b.label, miss.max())
    for p in bmap.codim2:
        K = family_gains_at(d, p.T_C, p.u_ratio)
        ev = np.linalg.eigvals(closed_loop_matrix(m, K, p.u_ratio * d.U0))
        assert np.min(np.abs(ev.real)) < 1e-6, p


def test_a_schedules_curves_are_joined_across_its_knots(shipped_map):
    """The gains are continuous at a knot, so a curve does not end there: no boundary
    of the map ends at an interior knot inside the T_C' window."""
    d, bmap = shipped_map
    knots = [k for k in d.controller.u_ratio if d.u_ratio_range[0] < k < d.u_ratio_range[1]]
    T0, T1 = float(bmap.T_C_levels[0]), float(bmap.T_C_levels[-1])
    for b in bmap.boundaries:
        for e in (0, -1):
            inside = T0 < b.T_C[e] < T1
            assert not (inside and min(abs(b.u_ratio[e] - k) for k in knots) < 1e-9), (b.label, e)


def test_the_map_figure_marks_a_schedules_knots(shipped_map):
    from matplotlib.figure import Figure

    from workbench.presentation import plots

    d, bmap = shipped_map
    ax = plots.plot_map(bmap, ax=Figure().add_subplot())
    (ticks,) = [ln for ln in ax.lines if ln.get_gid() == "knots"]
    assert list(ticks.get_xdata()) == list(d.controller.u_ratio)
    assert "knots of the gain schedule" in " ".join(t.get_text() for t in ax.get_legend().get_texts())
    # clipped to the x limits (the report's zoom drew the knots outside it, beside the page's map)
    assert ticks.get_clip_on() and ticks.get_clip_box() is not None
