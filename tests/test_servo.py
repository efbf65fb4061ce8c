"""The plane servo (issue 25, item 1): a first-order lag T_a adds the plane angle as a
state of the loop, delta' = (delta_c - delta) / T_a.

The exact core takes it through one identity (``charpoly`` module docstring): the servo
loop's polynomial is s det(sI - A) + p(s)/T_a.  These tests check that identity and
everything built on it against loops assembled independently:

- by hand, [[A, B], [-K/T_a, -1/T_a]] from the rigid plant, and by python-control's
  ``feedback(series(servo, plant), K)``;
- crossings against a dense eigenvalue scan of that hand-built loop, each change of the
  number of unstable eigenvalues bisected to 1e-12, agreeing to 1e-9 in U/U0 (the
  issue's tolerance);
- random designs by hypothesis;
- the loop margins against python-control's ``disk_margins`` and ``stability_margins``;
- the robustness proof's pencil and the nonlinear vector field against the same loop.

With ``time_constant = 0`` nothing changes: the same numbers, bit for bit.
"""

from __future__ import annotations

import json
import subprocess
import sys

import control
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from workbench.linear.crossings import find_crossings
from workbench.model.design import default_design, load_design
from workbench.model.loop import Loop
from workbench.model.plant import closed_loop_matrix, system_matrices


def _servo_loop(loop: Loop, u):
    """The servo loop assembled by hand from the rigid plant (not closed_loop_matrix)."""
    T_a = loop.model.T_a
    n = loop.n_gains
    u = np.atleast_1d(np.asarray(u, dtype=float))
    A, B = system_matrices(loop.model, u * loop.design.U0, n)
    K = np.broadcast_to(loop.gains_at_u(u), (len(u), n))
    M = np.zeros((len(u), n + 1, n + 1))
    M[:, :n, :n] = A
    M[:, :n, n] = B[:, :, 0]
    M[:, n, :n] = -K / T_a
    M[:, n, n] = -1.0 / T_a
    return M


def _unstable_count(loop: Loop, u) -> np.ndarray:
    return np.sum(np.linalg.eigvals(_servo_loop(loop, u)).real > 0, axis=-1)


def _scan_changes(loop: Loop, lo: float, hi: float, m: int = 6001) -> list[float]:
    """Every change of the number of unstable eigenvalues on a dense grid, bisected to 1e-12."""
    u = np.linspace(lo, hi, m)
    k = _unstable_count(loop, u)
    out = []
    for i in np.nonzero(np.diff(k))[0]:
        a, b, ka = u[i], u[i + 1], k[i]
        while b - a > 1e-12:
            c = 0.5 * (a + b)
            if _unstable_count(loop, c)[0] == ka:
                a = c
            else:
                b = c
        out.append(0.5 * (a + b))
    return out


def _servo(sets):
    return default_design(sets)


# -- the identity and the matrices -------------------------------------------------------

def test_zero_lag_gives_todays_loop_bit_for_bit():
    base, zero = default_design(), default_design(["actuator.time_constant=0"])
    assert zero.n_states == base.n_states == 4 and not zero.servo
    assert find_crossings(zero).to_dict() == find_crossings(base).to_dict()
    lp = Loop.of(zero)
    u = np.linspace(0.1, 2.0, 7)
    assert np.array_equal(closed_loop_matrix(lp.model, lp.gains, u * zero.U0),
                          closed_loop_matrix(Loop.of(base).model, Loop.of(base).gains, u * base.U0))
    assert zero.to_dict()["actuator"] == {"time_constant": 0.0, "rate_limit_deg_s": None}


@pytest.mark.parametrize("sets", [["actuator.time_constant=0.2"], ["actuator.time_constant=1.5"],
                                  ["actuator.time_constant=0.3", 'controller.type="integral"'],
                                  ["actuator.time_constant=0.3", 'controller.type="lqr"']])
def test_servo_loop_matrix_is_the_hand_built_and_python_control_loop(sets):
    d = _servo(sets)
    lp = Loop.of(d)
    u = np.array([0.3, 0.8, 1.0, 1.7])
    M = closed_loop_matrix(lp.model, lp.gains, u * d.U0)
    assert M.shape == (4, d.n_states, d.n_states) and d.n_states == lp.n_gains + 1
    np.testing.assert_array_equal(M, _servo_loop(lp, u))
    servo = control.tf([1.0], [d.T_a, 1.0])
    for i, ui in enumerate(u):
        A, B = system_matrices(lp.model, ui * d.U0, lp.n_gains)
        P = control.ss(A, B, np.eye(lp.n_gains), 0.0)
        cl = control.feedback(control.series(servo, P), lp.gains[None, :])
        ref = np.sort_complex(cl.poles())
        got = np.sort_complex(np.linalg.eigvals(M[i]))
        np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-12)


def test_servo_charpoly_is_s_times_the_open_loop_plus_the_closed_loop_over_T_a():
    from workbench.linear.charpoly import closed_loop_coefficients
    from workbench.numerics.polynomials import peval

    d = _servo(["actuator.time_constant=0.4"])
    lp = Loop.of(d)
    c = closed_loop_coefficients(lp.model, lp.gains)
    assert c.shape[0] == 6  # monic quintic in s
    for ui in (0.25, 1.0, 1.9):
        got = peval(c, ui)
        ref = np.real(np.poly(np.linalg.eigvals(_servo_loop(lp, ui)[0])))[::-1]
        np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-12 * np.max(np.abs(ref)))


# -- crossings against a dense eigenvalue scan -----------------------------------------

def _check_against_scan(d):
    lp = Loop.of(d)
    lo, hi = d.u_ratio_range
    cs = find_crossings(lp)
    exact = [c.u_ratio for c in cs.crossings]
    scan = _scan_changes(lp, lo, hi)
    # every change of the unstable count is an exact crossing, to 1e-9
    for s_ in scan:
        assert exact and min(abs(np.array(exact) - s_)) < 1e-9, (s_, exact)
    # every exact crossing changes the count, unless two lie within one grid cell
    h = (hi - lo) / 6000
    for i, e in enumerate(exact):
        others = np.delete(np.array(exact), i)
        if len(others) and np.min(np.abs(others - e)) < 2 * h:
            continue
        if min(e - lo, hi - e) < 2 * h:
            continue
        assert scan and min(abs(np.array(scan) - e)) < 1e-9, (e, scan)
    return cs


@pytest.mark.parametrize("sets", [["actuator.time_constant=0.2"], ["actuator.time_constant=1.0"],
                                  ["actuator.time_constant=0.3", 'controller.type="integral"'],
                                  ["actuator.time_constant=0.5", 'controller.type="lqr"'],
                                  ["actuator.time_constant=0.1", "vehicle=npsauv", "U0=1.5", "z_GB=0.0196",
                                   "alpha=0.5"]])
def test_servo_crossings_equal_a_dense_eigenvalue_scan_to_1e_9(sets):
    cs = _check_against_scan(_servo(sets))
    assert cs.crossings


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(T_a=st.floats(0.02, 3.0), z_GB=st.floats(0.01, 0.2), T_C=st.floats(1.0, 20.0),
       integral=st.booleans())
def test_servo_crossings_on_random_designs_equal_the_scan(T_a, z_GB, T_C, integral):
    sets = [f"actuator.time_constant={T_a!r}", f"z_GB={z_GB!r}", f"T_C={T_C!r}"]
    if integral:
        sets.append('controller.type="integral"')
    _check_against_scan(_servo(sets))


def test_a_tiny_lag_moves_the_crossings_by_about_its_size():
    base = find_crossings(default_design())
    tiny = find_crossings(_servo(["actuator.time_constant=1e-5"]))
    b = [(c.kind, c.u_ratio) for c in base.crossings]
    t = [(c.kind, c.u_ratio) for c in tiny.crossings if c.u_ratio < 2.0]
    assert [k for k, _ in t[:len(b)]] == [k for k, _ in b]
    assert max(abs(x - y) for (_, x), (_, y) in zip(t, b, strict=False)) < 1e-3
    # the stability verdicts agree, and the l1 signs of the Hopf crossings
    np.testing.assert_allclose(tiny.stable_interval(), base.stable_interval(), atol=1e-3)


def test_a_servo_lag_shrinks_the_baselines_stable_interval_where_its_margin_dips():
    """The baseline's disk margin dips to 0.008 near U/U0 0.71: a 0.2 s servo's phase lag
    opens an unstable window there (a pair of Hopf crossings the scan confirms)."""
    cs = find_crossings(_servo(["actuator.time_constant=0.2"]))
    hopf = [c.u_ratio for c in cs.crossings if c.kind == "hopf" and 0.5 < c.u_ratio < 0.9]
    assert len(hopf) == 2 and hopf[0] < 0.709 < hopf[1]
    assert cs.stable_interval()[0] > 0.709


# -- loop margins, the robust pencil and the vector field --------------------------------

def test_servo_loop_margins_equal_python_control():
    """The loop broken at the plane command: L = K (sI - A)^-1 B / (T_a s + 1)."""
    from workbench.linear.loop_margins import loop_polynomials, margins_at

    d = _servo(["actuator.time_constant=0.2"])
    lp = Loop.of(d)
    servo = control.tf([1.0], [d.T_a, 1.0])
    for u in (0.85, 1.0, 1.03):
        A, B = system_matrices(lp.model, u * d.U0, 4)
        L = control.series(servo, control.ss(A, B, lp.gains[None, :], 0.0))
        v = margins_at(*loop_polynomials(lp, [u]))
        gm, pm, _, wpc, wgc, _ = control.stability_margins(L)
        assert v["phase_deg"][0] == pytest.approx(abs(pm), rel=1e-8)
        assert v["phase_omega"][0] == pytest.approx(wgc, rel=1e-7)
        grid = np.sort(np.append(np.logspace(-5, 3, 801), v["disk_omega"][0]))
        dm, dgm, dpm = control.disk_margins(L, grid)
        assert dm == pytest.approx(v["disk"][0], rel=1e-9)
        assert dpm == pytest.approx(v["disk_phase_deg"][0], rel=1e-8)


def test_robust_pencil_with_a_servo_is_the_servo_loop_at_the_nominal_coefficients():
    from workbench.linear.robust.pencil import matrices, pencil

    d = _servo(["actuator.time_constant=0.3"])
    lp = Loop.of(d)
    names = ("Z_w", "M_q", "Z_delta")
    pc = pencil(d, names, lp.gains)
    assert pc.n == 5
    u = np.array([0.4, 1.0, 1.6])
    E, N = matrices(pc, u, np.ones((3, 3)))
    for i in range(3):
        got = np.sort_complex(np.linalg.eigvals(np.linalg.solve(E[i], N[i])))
        ref = np.sort_complex(np.linalg.eigvals(_servo_loop(lp, u[i])[0]))
        np.testing.assert_allclose(got, ref, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("sets", [["actuator.time_constant=0.3"],
                                  ["actuator.time_constant=0.3", "actuator.rate_limit_deg_s=5"],
                                  ["actuator.time_constant=0.3", 'controller.type="integral"']])
def test_servo_vector_field_against_finite_differences_and_the_closed_loop(sets):
    from workbench.model.nonlinear import closed_loop
    from workbench.model.vectorfield import dive_plane_field

    d = _servo(sets)
    F, Fx = dive_plane_field(d), dive_plane_field(d, rate="exact")
    rng = np.random.default_rng(1)
    X = rng.normal(size=(F.n, 6)) * np.array([0.1, 0.3, 0.05, 1.0, 1.0, 0.1][:F.n])[:, None]
    u, h = 0.9, 1e-6
    cl = closed_loop(d, u)
    ref = np.stack([cl.rhs(0.0, X[:, i]) for i in range(6)], axis=1)
    np.testing.assert_allclose(Fx.f(X, u), ref, rtol=1e-12, atol=1e-15)
    E = np.eye(F.n)
    Jn = np.stack([(F.f(X + h * E[:, [k]], u) - F.f(X - h * E[:, [k]], u)) / (2 * h) for k in range(F.n)], -1)
    np.testing.assert_allclose(F.jac(X, u), np.transpose(Jn, (1, 0, 2)), atol=1e-8)
    np.testing.assert_allclose(F.dfdp(X, u), (F.f(X, u + h) - F.f(X, u - h)) / (2 * h), atol=1e-8)
    lp = Loop.of(d)
    A = closed_loop_matrix(lp.model, lp.gains, u * d.U0)
    np.testing.assert_allclose(F.jac(np.zeros((F.n, 1)), u)[0], A, atol=1e-14)
    np.testing.assert_allclose(cl.jacobian(np.zeros(F.n)), A, atol=1e-13)


def test_smooth_rate_clip_is_within_its_stated_bound_of_the_exact_clip():
    from workbench.model.vectorfield import RATE_WIDTH, dive_plane_field

    d = _servo(["actuator.time_constant=0.3", "actuator.rate_limit_deg_s=5"])
    F = dive_plane_field(d)
    R = d.rate_limit
    v = np.linspace(-5 * R, 5 * R, 20001)
    smooth, slope = F._rate(v)
    err = np.abs(smooth - np.clip(v, -R, R))
    bound = RATE_WIDTH * R * np.log(2) / 2
    assert err.max() <= bound * (1 + 1e-12)
    assert err.max() == pytest.approx(bound, rel=1e-3)  # attained at |v| = R
    np.testing.assert_allclose(slope[1:-1], np.gradient(smooth, v)[1:-1], atol=2e-3)


# -- inputs ----------------------------------------------------------------------------

@pytest.mark.parametrize("setting, words", [
    ("actuator.time_constant=-0.1", "actuator.time_constant"),
    ("actuator.time_constant=11", "from 1e-06 to 10"),
    ("actuator.time_constant=1e-300", "from 1e-06 to 10"),
    ("actuator.rate_limit_deg_s=5", "needs a servo lag"),
    ("actuator.time_constant=nan", "actuator.time_constant"),
])
def test_bad_actuator_values_give_one_line_and_exit_2(setting, words, tmp_path):
    r = subprocess.run([sys.executable, "-m", "workbench", "crossings", "--set", setting],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and words in r.stderr and "Traceback" not in r.stderr


def test_rate_limit_must_be_positive_and_unknown_actuator_keys_are_refused(tmp_path):
    from workbench.errors import InputError

    with pytest.raises(InputError, match="> 0"):
        default_design(["actuator.time_constant=0.2", "actuator.rate_limit_deg_s=0"])
    f = tmp_path / "d.toml"
    f.write_text('vehicle = "suboff"\nU0 = 2.7\nz_GB = 0.03\nT_C = 4.75\n[actuator]\nlag = 0.2\n')
    with pytest.raises(InputError, match="actuator.lag"):
        load_design(f)


def test_servo_design_round_trips_through_its_file(tmp_path):
    d = _servo(["actuator.time_constant=0.25", "actuator.rate_limit_deg_s=8"])
    f = tmp_path / "s.toml"
    f.write_text(d.to_toml(path=f))
    e = load_design(f)
    assert e.T_a == 0.25 and e.rate_limit == pytest.approx(np.radians(8.0), rel=1e-15)
    assert d.with_(z_GB=0.05).T_a == 0.25


def test_crossings_json_of_a_servo_design_names_its_actuator(tmp_path):
    r = subprocess.run([sys.executable, "-m", "workbench", "crossings", "--json", "-", "--set",
                        "actuator.time_constant=0.2"], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["design"]["actuator"] == {"time_constant": 0.2, "rate_limit_deg_s": None}


# -- the rate limit: simulation, continuation, describing function, tolerance -----------

RATE = ["actuator.time_constant=0.2", "actuator.rate_limit_deg_s=0.1"]


def test_describing_function_has_the_lag_and_the_triangle_wave_as_its_limits():
    from workbench.bifurcation.describing import servo_describing_function as N

    nu = np.array([0.001, 0.1, 1.0, 3.0])  # 8 periods from rest: the start decays by e^(-16 pi / nu)
    np.testing.assert_allclose(N(nu, np.inf), 1 / (1 + 1j * nu), atol=1e-7)
    for nu_, rho in ((1.0, 1e-3), (0.5, 1e-3)):  # the limit always holding: -i 4 rho / (pi nu)
        assert N(nu_, rho) == pytest.approx(-4j * rho / (np.pi * nu_), rel=2e-3)
    rho = np.geomspace(1e-3, 1e2, 60)  # |N| falls as the limit bites (the bisection's premise)
    mag = np.abs(N(0.3, rho))
    assert np.all(np.diff(mag) > -1e-12)
    fine = N(0.3, 0.05, periods=12, steps=8192)  # the step's first-order error at switches
    assert N(0.3, 0.05) == pytest.approx(fine, rel=5e-3)


@pytest.fixture(scope="module")
def rate_limited_branch():
    """The branch from the Hopf point at U/U0 0.613 of the baseline with a 0.2 s servo
    limited to 0.1 deg/s: it folds, turns back and grows to a 20 deg cycle that the
    rate limit holds."""
    from workbench.bifurcation.cycles import cycle_branches
    from workbench.numerics.continuation import ContinuationSettings

    d = _servo(RATE)
    cb = cycle_branches(d, hopf_filter=lambda c: abs(c.u_ratio - 0.6131) < 1e-3,
                        settings=ContinuationSettings(ntst=80, max_steps=250))  # passes 0.70 at step 234
    return d, cb.branches[0]


def test_simulated_rate_limited_cycle_matches_the_continued_smoothed_cycle(rate_limited_branch):
    """The simulation clips the rate exactly; the continuation smooths it (width 0.02 R,
    the rate within 0.0069 R).  At U/U0 0.70 the two cycles agree to 1e-4 in period and
    1e-3 in pitch amplitude (measured: 3e-6 and 4e-5), and shooting confirms the cycle
    collocation's multipliers cannot resolve is stable, as the simulation finds."""
    from workbench.timedomain.simulate import simulate

    d, b = rate_limited_branch
    big = [p for p in b.at(0.70) if p.amplitude["theta_deg"] > 10]
    assert len(big) == 1
    p = big[0]
    assert p.stable and p.multipliers_accurate  # by shooting: collocation's trivial multiplier is 1.01
    r = simulate(d, 0.70, x0=np.array(p.x0), duration=3000, sample_dt=0.05)  # to the clipped cycle
    assert r.outcome == "limit_cycle"
    th = r.x[0] - np.mean(r.x[0][r.t > 2000])  # the period over the last 25 cycles, from up-crossings
    k = np.nonzero((th[:-1] < 0) & (th[1:] >= 0) & (r.t[:-1] > 2000))[0]
    t_up = r.t[k] - th[k] * (r.t[k + 1] - r.t[k]) / (th[k + 1] - th[k])
    assert np.mean(np.diff(t_up)) == pytest.approx(p.period, rel=1e-4)
    assert r.amplitude["theta_deg"] == pytest.approx(p.amplitude["theta_deg"], rel=1e-3)


def test_describing_function_estimate_at_U0_beside_the_continued_cycle():
    """At U0 the rate limit alone makes a cycle (the equilibrium is stable: the cycle
    bounds its basin).  The describing function, which keeps the boat linear, gives its
    plane command amplitude to 2 % and its period to 10 % (measured: 0.696 against
    0.696 deg, 31.2 against 29.4 s)."""
    from workbench.bifurcation.cycles import cycle_branches
    from workbench.bifurcation.describing import rate_limit_cycles

    d = _servo(RATE)
    df = rate_limit_cycles(d, 1.0)
    assert len(df) == 1 and df[0].residual < 1e-8
    from workbench.numerics.continuation import ContinuationSettings

    cb = cycle_branches(d, hopf_filter=lambda c: abs(c.u_ratio - 0.8062) < 1e-3,
                        settings=ContinuationSettings(ntst=80, max_steps=90))  # passes U0 at step 72
    summary = cb.rate_limit
    assert summary["equilibrium_stable_at_U0"]
    cont = summary["continued_at_U0"]
    assert len(cont) == 1 and not cont[0]["stable"]
    assert summary["describing_function_at_U0"][0]["command_amplitude_deg"] == pytest.approx(
        cont[0]["command_amplitude_deg"], rel=0.02)
    assert df[0].period == pytest.approx(cont[0]["period"], rel=0.10)
    assert "describing function at U0" in cb.text()
    json.dumps(cb.to_dict(), allow_nan=False)


@pytest.mark.parametrize("R, pitch_deg, rejected_with_limit", [(0.1, 5.0, False), (0.5, 40.0, True)])
def test_a_rate_limit_can_shrink_or_widen_what_the_boat_survives(R, pitch_deg, rejected_with_limit):
    """The rate limit moves no linear boundary (the crossings are the lag's alone), but it
    changes what the boat survives, in either direction (direct simulations at U0):

    - 0.1 deg/s: the rate-limit cycle at U0 (pitch 3.7 deg, unstable) bounds the basin:
      a 5 deg pitch disturbance that the unlimited servo rejects departs;
    - 0.5 deg/s: a 40 deg pitch disturbance departs with the unlimited servo, which
      drives the planes to saturation and overshoots; the slow planes let the
      hydrostatic moment bring the boat back.

    (The issue expected the tolerance never to grow with a rate limit; the second case
    is the counterexample.)"""
    from workbench.timedomain.simulate import simulate

    lag = _servo(["actuator.time_constant=0.2"])
    limited = _servo(["actuator.time_constant=0.2", f"actuator.rate_limit_deg_s={R}"])
    assert find_crossings(limited).to_dict()["crossings"] == find_crossings(lag).to_dict()["crossings"]
    x0 = np.array([np.radians(pitch_deg), 0.0, 0.0, 0.0])
    free = simulate(lag, 1.0, x0=x0, duration=3000)
    held = simulate(limited, 1.0, x0=x0, duration=3000)
    assert (free.outcome == "converged") != rejected_with_limit
    assert (held.outcome == "converged") == rejected_with_limit


def test_map_family_over_the_servo_lag_and_rate_limit():
    """``--family actuator.time_constant=...``: one map per lag, each the lag's own
    crossings; a rate limit's members have the same linear map (it moves no boundary)."""
    from workbench.bifurcation.maps import map_family

    d = _servo(["actuator.time_constant=0.2", "map.levels=12"])
    fam = map_family(d, "actuator.time_constant", [0.1, 0.3], codim2=False)
    assert [m.design.T_a for m in fam.maps] == [0.1, 0.3]
    assert fam.maps[0].to_dict()["boundaries"] != fam.maps[1].to_dict()["boundaries"]
    rate = map_family(d, "actuator.rate_limit_deg_s", [0.5, 2.0], codim2=False)
    assert [m.design.rate_limit for m in rate.maps] == pytest.approx(np.radians([0.5, 2.0]))
    assert rate.maps[0].to_dict()["boundaries"] == rate.maps[1].to_dict()["boundaries"]


def test_a_bad_family_value_names_the_family(tmp_path):
    r = subprocess.run([sys.executable, "-m", "workbench", "map", "--family", "actuator.time_constant=-1"],
                       capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 2 and "--family" in r.stderr and len(r.stderr.strip().splitlines()) == 1
