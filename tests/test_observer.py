"""The state observer (issue 25, item 2): the autopilot feeds back the estimates of a
full-order observer on the measured states, designed on the plant at U0.

The exact core takes it through det(sI - A_cl) = d_K d_P + n_K . n_P (``charpoly``'s
:func:`loop_fraction`): no longer linear in K, still polynomial in u.  These tests check
it and everything built on it against loops assembled independently:

- the loop [[A(U), -B(U) K], [L C, A0 - B0 K - L C]] built by hand here, with L from
  scipy's ``place_poles`` (or the Kalman gain from ``solve_continuous_are``) called here,
  and python-control's interconnection of the plant and the observer-based compensator;
- crossings against a dense eigenvalue scan of that hand-built loop, each change of the
  number of unstable eigenvalues bisected to 1e-12, agreeing to 1e-9 in U/U0 (the issue's
  tolerance), on the shipped design and on random designs (hypothesis);
- separation at U0: the loop's polynomial is the controller's times the observer's;
- the loop margins against python-control's ``disk_margins`` at 20 speeds;
- the vector field, the simulation and the robustness pencil against the same loop.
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
from scipy import linalg, signal

from workbench.linear.crossings import find_crossings
from workbench.model.design import default_design, load_design
from workbench.model.loop import Loop
from workbench.model.plant import closed_loop_matrix, plant_parts, system_matrices

LUENBERGER = ['observer.type="luenberger"', "observer.poles=[-1.0,-1.2,-1.4,-1.6]"]
SHIPPED = "designs/suboff-observer.toml"


def _design(sets=(), base=None):
    return default_design([*LUENBERGER, *sets]) if base is None else load_design(base, list(sets))


def _gain(d) -> np.ndarray:
    """L designed here, independently of workbench.model.observer."""
    m = Loop.of(d).model
    A0, A1, b = plant_parts(m)
    A, B = A0 + d.U0 * A1, (d.U0**2 * b)[:, None]
    C = np.eye(4)[[("theta", "w", "q", "z").index(s) for s in d.observer.measured]]
    if d.observer.gain:  # written out in the design (the shipped one)
        return np.array(d.observer.gain), A, B, C
    if d.observer.type == "luenberger":
        return signal.place_poles(A.T, C.T, np.array(d.observer.poles)).gain_matrix.T, A, B, C
    P = linalg.solve_continuous_are(A.T, C.T, np.diag(d.observer.process_noise), np.diag(d.observer.measurement_noise))
    return P @ C.T @ np.linalg.inv(np.diag(d.observer.measurement_noise)), A, B, C


_PARTS: dict = {}


def _parts(d):
    """The loop and the observer's gain of a design, built once per design."""
    if id(d) not in _PARTS:
        _PARTS[id(d)] = (d, Loop.of(d), _gain(d))
    return _PARTS[id(d)][1:]


def _hand_loop(d, u: float) -> np.ndarray:
    """The observer loop at U/U0 = u, states (x, [z_I], [delta], x_hat), by hand."""
    lp, (L, A0, B0, C) = _parts(d)
    K = lp.gains
    ng = len(K)
    A, B = system_matrices(lp.model, u * d.U0, ng)
    Kx, KI = K[:4], K[4:]
    T_a = d.T_a
    n_p = ng + (1 if T_a > 0 else 0)
    M = np.zeros((n_p + 4, n_p + 4))
    M[:ng, :ng] = A
    xh = slice(n_p, n_p + 4)
    if T_a > 0:  # planes at the servo's angle; the observer takes the measured angle
        M[:ng, ng] = B[:, 0]
        M[ng, ng] = -1.0 / T_a
        M[ng, xh] = -Kx / T_a
        M[ng, 4:ng] = -KI / T_a
        M[xh, ng] = B0[:, 0]
        M[xh, xh] = A0 - L @ C
    else:  # planes at the command -Kx x_hat - K_I z_I; the observer takes it too
        M[:ng, xh] = -np.outer(B[:, 0], Kx)
        M[:ng, 4:ng] -= np.outer(B[:, 0], KI)
        M[xh, xh] = A0 - B0 @ Kx[None, :] - L @ C
        M[xh, 4:ng] = -np.outer(B0[:, 0], KI)
    M[xh, :4] += L @ C
    return M


def _unstable_count(d, u) -> int:
    return int(np.sum(np.linalg.eigvals(_hand_loop(d, u)).real > 0))


def _scan_changes(d, lo: float, hi: float, m: int = 3001) -> list[float]:
    """Every change of the number of unstable eigenvalues on a dense grid, clustered
    toward U0 (where an observer's poles and the controller's crowd), bisected to 1e-12."""
    near = np.geomspace(1e-7, 0.1, 300)
    u = np.unique(np.concatenate([np.linspace(lo, hi, m), 1.0 - near, 1.0 + near, [1.0]]))
    u = u[(u >= lo) & (u <= hi)]
    k = np.array([_unstable_count(d, x) for x in u])
    out = []
    for i in np.nonzero(np.diff(k))[0]:
        a, b, ka = u[i], u[i + 1], k[i]
        while b - a > 1e-12:
            c = 0.5 * (a + b)
            if _unstable_count(d, c) == ka:
                a = c
            else:
                b = c
        out.append(0.5 * (a + b))
    return out


VARIANTS = [[], ["actuator.time_constant=0.3"], ['controller.type="integral"'],
            ["actuator.time_constant=0.3", 'controller.type="integral"'],
            ['observer.measured=["theta","z"]'], ['controller.type="lqr"']]


# -- the loop and its polynomial ---------------------------------------------------------

@pytest.mark.parametrize("sets", VARIANTS)
def test_observer_loop_matrix_is_the_hand_built_loop(sets):
    d = _design(sets)
    lp = Loop.of(d)
    assert d.n_states == lp.n_gains + (1 if d.servo else 0) + 4
    for u in (0.3, 1.0, 1.6):
        M = closed_loop_matrix(lp.model, lp.gains, u * d.U0)
        np.testing.assert_allclose(M, _hand_loop(d, u), rtol=1e-12, atol=1e-14)


def test_observer_loop_is_python_controls_interconnection_of_plant_and_compensator():
    """The plant and the observer-based compensator joined by python-control: the same poles."""
    d = _design(["actuator.time_constant=0"])
    lp = Loop.of(d)
    L, A0, B0, C = _gain(d)
    K = lp.gains
    comp = control.ss(A0 - B0 @ K[None, :] - L @ C, L, K[None, :], 0.0)  # y -> -delta
    for u in (0.5, 0.9, 1.3):
        A, B = system_matrices(lp.model, u * d.U0, 4)
        cl = control.feedback(control.ss(A, B, C, 0.0), comp)
        ref = np.poly(cl.poles())
        got = np.poly(np.linalg.eigvals(closed_loop_matrix(lp.model, K, u * d.U0)))
        np.testing.assert_allclose(got.real, ref.real, rtol=1e-8, atol=1e-12 * np.max(np.abs(ref)))


@pytest.mark.parametrize("sets", VARIANTS + [["observer.poles=[-0.3,-0.3,-0.35,-0.4]"]])
def test_observer_charpoly_is_the_hand_built_loops_polynomial(sets):
    from workbench.linear.charpoly import loop_coefficients
    from workbench.numerics.polynomials import peval

    d = _design(sets)
    lp = Loop.of(d)
    c, mag = loop_coefficients(lp.model, lp.gains)
    assert c.shape[0] == d.n_states + 1 and np.all(mag >= np.abs(c) * (1 - 1e-12))
    for u in (0.2, 0.7, 1.0, 1.45, 1.9):
        ref = np.real(np.poly(np.linalg.eigvals(_hand_loop(d, u))))[::-1]
        got = peval(c, u)
        scale = np.abs(ref) + np.max(np.abs(ref)) * 1e-9
        assert np.max(np.abs(got - ref) / scale) < 1e-6, (u, got, ref)


def test_separation_at_U0_the_polynomial_is_the_controllers_times_the_observers():
    from workbench.linear.charpoly import loop_coefficients
    from workbench.numerics.polynomials import peval

    d = _design(["actuator.time_constant=0"])
    lp = Loop.of(d)
    c, _ = loop_coefficients(lp.model, lp.gains)
    Tc = d.T_C_seconds
    want = np.polymul(np.poly([-1 / Tc] * 4), np.poly(d.observer.poles))[::-1]
    np.testing.assert_allclose(peval(c, 1.0), want[:-1] if len(want) > c.shape[0] else want, rtol=1e-9,
                               atol=1e-12)


def test_the_charpoly_basis_refuses_an_observer_loop_which_is_not_linear_in_K():
    from workbench.errors import InputError
    from workbench.linear.charpoly import charpoly_basis

    with pytest.raises(InputError, match="not linear in the gains"):
        charpoly_basis(Loop.of(_design()).model)


# -- crossings ---------------------------------------------------------------------------

@pytest.mark.parametrize("sets", [[], ["actuator.time_constant=0"], ['controller.type="integral"']])
def test_observer_crossings_equal_a_dense_eigen_scan_of_the_hand_built_loop(sets):
    d = _design(sets, base=SHIPPED)
    cs = find_crossings(d)
    lo, hi = d.u_ratio_range
    scan = _scan_changes(d, lo, hi)
    got = [c.u_ratio for c in cs.crossings]
    assert len(got) == len(scan), (got, scan)
    np.testing.assert_allclose(got, scan, atol=1e-9)
    iv = cs.stable_interval()
    assert iv is not None and iv[0] < 1.0 < iv[1]
    for u in (iv[0] + 1e-6, 1.0, iv[1] - 1e-6):
        assert _unstable_count(d, u) == 0
    for u in (iv[0] - 1e-6, iv[1] + 1e-6):
        assert _unstable_count(d, u) > 0


@settings(max_examples=12, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(z_GB=st.floats(0.01, 0.1), T_C=st.floats(2.0, 12.0), T_a=st.sampled_from([0.0, 0.1, 0.5]),
       scale=st.floats(2.0, 20.0), spread=st.floats(0.05, 0.5),
       measured=st.sampled_from(['["theta","q","z"]', '["theta","z"]', '["z"]', '["q","z"]', '["w","z"]']))
def test_random_observer_designs_crossings_equal_the_scan(z_GB, T_C, T_a, scale, spread, measured):
    p0 = scale / (T_C * 5.0 / 2.7)  # scale x the controller's pole rate
    poles = [-p0 * (1 + spread * k) for k in range(4)]
    d = default_design([f"z_GB={z_GB}", f"T_C={T_C}", f"actuator.time_constant={T_a}",
                        'observer.type="luenberger"', f"observer.poles={poles}", f"observer.measured={measured}",
                        "map.u_ratio=[0.3, 1.8]"])
    cs = find_crossings(d)
    scan = np.array(_scan_changes(d, 0.3, 1.8, m=1201))
    got = [c.u_ratio for c in cs.crossings]
    # every crossing reported is one the scan sees (to 1e-9); when the interval is reported,
    # all of them.  Observer poles beside the controller's fourfold pole can leave the loop
    # stable only within 1e-3 of U0, where H's expanded coefficients (u-degree ~50) miss
    # crossings by more than the direct H can confirm: those are not reported, and the
    # interval must then be refused, never reported wrong
    for g in got:
        assert np.min(np.abs(scan - g)) < 1e-9, (got, scan)
    if cs.stability.status == "stable":
        assert len(got) == len(scan), (got, scan)
        below, above = [x for x in scan if x < 1], [x for x in scan if x > 1]
        assert (cs.stability.lo is None) == (not below) and (cs.stability.hi is None) == (not above)
        if below:
            assert cs.stability.lo == pytest.approx(max(below), abs=1e-9)
        if above:
            assert cs.stability.hi == pytest.approx(min(above), abs=1e-9)
    else:
        assert cs.stability.status == "not_resolved" and len(got) <= len(scan)


def test_the_observer_costs_stable_speed_range_against_state_feedback():
    """The shipped design's observer shrinks the servo loop's stable interval (the map's point)."""
    obs = find_crossings(load_design(SHIPPED)).stable_interval()
    full = find_crossings(load_design("designs/suboff-servo.toml", ["actuator.rate_limit_deg_s=1000"]))
    sf = full.stable_interval()
    assert sf[0] < obs[0] < 1.0 < obs[1]


def test_kalman_observer_gain_is_the_filter_riccati_solution():
    d = default_design(['observer.type="kalman"', "observer.process_noise=[1e-6, 1e-4, 1e-6, 1e-4]",
                        "observer.measurement_noise=[1e-6, 1e-6, 1e-4]"])
    L, A0, B0, C = _gain(d)
    np.testing.assert_allclose(Loop.of(d).model.observer.gain, L, rtol=1e-10, atol=1e-14)
    assert np.max(np.linalg.eigvals(A0 - L @ C).real) < 0
    cs = find_crossings(d)
    scan = _scan_changes(d, *d.u_ratio_range)
    np.testing.assert_allclose([c.u_ratio for c in cs.crossings], scan, atol=1e-9)


# -- margins, the pencil, the vector field, the simulation --------------------------------

@pytest.mark.parametrize("T_a", [0.0, 0.2])
def test_observer_disk_margins_equal_python_controls_at_20_speeds(T_a):
    from workbench.linear.loop_margins import loop_margins, loop_polynomials, margins_at
    from workbench.model.plant import with_servo

    d = _design([f"actuator.time_constant={T_a}"], base=SHIPPED)
    lp = Loop.of(d)
    L, A0, B0, C = _gain(d)
    K = lp.gains
    iv = find_crossings(lp).stable_interval()
    us = np.linspace(iv[0] + 1e-3, iv[1] - 1e-3, 20)
    grid = np.logspace(-4, 3, 20000)
    D, N = loop_polynomials(lp, us)
    v = margins_at(D, N)
    for i, u in enumerate(us):
        A, B = system_matrices(lp.model, u * d.U0, 4)
        if T_a > 0:
            Ap, Bp = with_servo(A, B, T_a)
            P = control.ss(Ap, Bp, np.vstack([np.hstack([C, np.zeros((len(C), 1))]), np.eye(5)[4:]]), 0.0)
            comp = control.ss(A0 - L @ C, np.hstack([L, B0]), K[None, :], 0.0)
        else:
            P = control.ss(A, B, C, 0.0)
            comp = control.ss(A0 - B0 @ K[None, :] - L @ C, L, K[None, :], 0.0)
        w = v["disk_omega"][i]  # python-control's grid, refined about the exact minimum's frequency
        fine = np.concatenate([grid, w * np.linspace(0.995, 1.005, 4001)]) if np.isfinite(w) else grid
        dm, _, _ = control.disk_margins(comp * P, np.sort(fine))
        assert v["disk"][i] <= dm * (1 + 1e-9)  # the exact infimum is no larger than any grid's (to rounding)
        assert dm == pytest.approx(v["disk"][i], rel=1e-7)
    m = loop_margins(d)
    at_ends = [x for x in m.to_dict()["gain_db"] if x is not None]
    assert min(at_ends) < 0.5  # the gain margin tends to 0 dB toward a boundary


def test_robust_pencil_with_an_observer_is_the_loop_and_the_proof_refuses_it_in_one_line():
    from workbench.linear.robust.pencil import matrices, pencil

    for sets in ([], ["actuator.time_constant=0"], ['controller.type="integral"']):
        d = _design(sets, base=SHIPPED)
        lp = Loop.of(d)
        pc = pencil(d, ("Z_w", "M_q", "Z_delta"), lp.gains)
        assert pc.n == d.n_states
        u = np.array([0.4, 1.0, 1.6])
        E, N = matrices(pc, u, np.ones((3, 3)))
        for i in range(3):
            got = np.real(np.poly(np.linalg.eigvals(np.linalg.solve(E[i], N[i]))))
            ref = np.real(np.poly(np.linalg.eigvals(_hand_loop(d, u[i]))))
            np.testing.assert_allclose(got, ref, rtol=1e-8, atol=1e-13)
    r = subprocess.run([sys.executable, "-m", "workbench", "robust", SHIPPED], capture_output=True, text=True)
    assert r.returncode == 2 and "robustness proof" in r.stderr and len(r.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("sets", [[], ["actuator.rate_limit_deg_s=2"], ['controller.type="integral"'],
                                  ["actuator.time_constant=0"]])
def test_observer_vector_field_against_finite_differences_and_the_closed_loop(sets):
    from workbench.model.nonlinear import closed_loop
    from workbench.model.vectorfield import dive_plane_field

    d = _design(sets, base=SHIPPED)
    F, Fx = dive_plane_field(d), dive_plane_field(d, rate="exact")
    rng = np.random.default_rng(3)
    X = 0.03 * rng.normal(size=(F.n, 6))
    u = 0.93
    cl = closed_loop(d, u)
    assert F.n == cl.n == d.n_states
    np.testing.assert_allclose(Fx.f(X, u), np.stack([cl.rhs(0.0, X[:, i]) for i in range(6)], axis=1),
                               rtol=1e-12, atol=1e-15)
    h = 1e-6
    J = F.jac(X, u)
    for k in range(F.n):
        e = np.zeros((F.n, 1))
        e[k] = h
        fd = (F.f(X + e, u) - F.f(X - e, u)) / (2 * h)
        np.testing.assert_allclose(J[:, :, k].T, fd, rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(F.dfdp(X, u), (F.f(X, u + h) - F.f(X, u - h)) / (2 * h), rtol=1e-6, atol=1e-8)
    lp = Loop.of(d)
    np.testing.assert_allclose(cl.jacobian(np.zeros(cl.n)) if not cl.drag else
                               closed_loop(d, u, drag=False).jacobian(np.zeros(cl.n)),
                               closed_loop_matrix(lp.model, lp.gains, u * d.U0), rtol=1e-12, atol=1e-14)


def test_simulation_with_an_observer_settles_inside_its_interval_and_departs_outside():
    """At U/U0 0.9 the servo loop with all states fed back is stable and the observer loop
    is not (its interval starts at 0.973): the nonlinear simulation says the same."""
    from workbench.timedomain.simulate import simulate

    d = load_design(SHIPPED)
    full = load_design("designs/suboff-servo.toml", ["actuator.rate_limit_deg_s=1000"])
    assert find_crossings(full).stable_interval()[0] < 0.9 < find_crossings(d).stable_interval()[0]
    inside = simulate(d, 1.0, disturbance_w=0.01, duration=600)
    outside = simulate(d, 0.9, disturbance_w=0.01, duration=600)
    assert inside.x.shape[0] == 9 and inside.x0[5:] == (0.0, 0.0, 0.0, 0.0)  # the estimates start at 0
    assert inside.outcome == "converged"
    assert outside.outcome != "converged" and np.max(np.abs(outside.x[0, -50:])) > np.max(np.abs(outside.x[0, :50]))


# -- inputs ------------------------------------------------------------------------------

def _cli(*args):
    return subprocess.run([sys.executable, "-m", "workbench", *args], capture_output=True, text=True)


@pytest.mark.parametrize("sets, says", [
    (['observer.measured=["theta","v"]'], "observer.measured"),
    (['observer.measured=["theta","theta"]'], "observer.measured"),
    (['observer.measured=["theta","q"]'], "z cannot be estimated"),
    (['observer.measured=[]'], "observer.measured"),
    (["observer.poles=[-1,-1.2,0.5,-1.6]"], "observer.poles"),
    (["observer.poles=[-1,-1.2,-1.4]"], "observer.poles"),
    (["observer.poles=[-1,-1,-1,-1]"], "repeats a pole"),
    (['observer.type="kalmann"'], "observer.type"),
    (["observer.process_noise=[1,1,1,1]"], "not a key of a luenberger"),
    (["observer.gain=[[1,2,3]]"], "observer.gain"),
    (["observer.poles=[-1,-1.2,-1.4,-1.6]"], "not both"),
    (['observer.type="kalman"'], "not a key of a kalman"),
])
def test_bad_observer_inputs_give_one_line_and_exit_2(sets, says):
    base = [] if any("gain" in s or "not both" in says for s in sets) or "not both" in says else LUENBERGER
    argv = ["crossings", SHIPPED if not base else "designs/suboff-baseline.toml"] + [
        a for s in [*base, *sets] for a in ("--set", s)]
    r = _cli(*argv)
    assert r.returncode == 2, r.stderr
    assert says in r.stderr and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr


def test_an_observer_on_a_gain_schedule_is_refused_in_one_line():
    r = _cli("crossings", "designs/suboff-scheduled.toml", *[a for s in LUENBERGER for a in ("--set", s)])
    assert r.returncode == 2 and "gain schedule" in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_kalman_inputs_are_checked(tmp_path):
    base = ['observer.type="kalman"']
    for sets, says in ((base, "observer.process_noise"),
                       (base + ["observer.process_noise=[1,1,1,-1]", "observer.measurement_noise=[1,1,1]"],
                        "observer.process_noise"),
                       (base + ["observer.process_noise=[1,1,1,1]", "observer.measurement_noise=[1,1]"],
                        "observer.measurement_noise"),
                       (base + ["observer.process_noise=[0,0,0,0]", "observer.measurement_noise=[1,1,1]"],
                        "observer.process_noise")):  # no stabilising Riccati solution, or a pole on the axis
        p = tmp_path / "k.toml"
        p.write_text('name = "k"\nvehicle = "suboff"\nU0 = 2.7\nz_GB = 0.03\nT_C = 4.75\n[observer]\n')
        r = _cli("crossings", str(p), *[a for s in sets for a in ("--set", s)])
        assert r.returncode == 2 and says in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_analyses_the_observer_does_not_reach_refuse_it_in_one_line():
    r = _cli("optimize", SHIPPED)
    assert r.returncode == 2 and "observer" in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    r = _cli("study", "trim", SHIPPED)  # the study reports the refusal on each of its rows
    assert "not an observer's estimates" in r.stdout and "Traceback" not in r.stderr


def test_observer_design_round_trips_and_writes_its_json(tmp_path):
    d = load_design(SHIPPED)
    p = tmp_path / "again.toml"
    p.write_text(d.to_toml(path=p))
    again = load_design(p)
    assert again.observer == d.observer and again.actuator == d.actuator
    assert d.with_(z_GB=0.04).observer == d.observer
    assert default_design().to_dict()["observer"] is None
    out = tmp_path / "c.json"
    assert _cli("crossings", SHIPPED, "--json", str(out)).returncode == 0
    j = json.loads(out.read_text())
    o = j["design"]["observer"]
    assert o["type"] == "luenberger" and o["measured"] == ["theta", "q", "z"] and o["poles"] is None
    assert o["gain"] == [list(r) for r in d.observer.gain] and o["process_noise"] is None
    # the written-out gain places the poles it says (-1, -1.2, -1.4, -1.6 1/s)
    F = np.array(Loop.of(d).model.observer.F)
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(F).real), [-1.6, -1.4, -1.2, -1.0], rtol=1e-9)


def test_simulated_cycle_of_the_observer_loop_matches_the_continued_cycle():
    """Above the upper (supercritical) Hopf point the observer loop has a stable cycle: the
    continuation (nine states, the estimates scaled as their states) and a simulation
    started on it agree at U/U0 1.10 (measured: 3e-9 in period, 8e-6 in pitch amplitude)."""
    from workbench.bifurcation.cycles import cycle_branches
    from workbench.numerics.continuation import ContinuationSettings
    from workbench.timedomain.simulate import simulate

    d = load_design(SHIPPED)
    cb = cycle_branches(d, hopf_filter=lambda c: abs(c.u_ratio - 1.087) < 1e-3,
                        settings=ContinuationSettings(max_steps=60), max_amplitude_deg=20)
    p, = cb.branches[0].at(1.10)
    assert p.stable and p.multipliers_accurate and len(p.x0) == 9
    r = simulate(d, 1.10, x0=np.array(p.x0), duration=2000, sample_dt=0.05)
    assert r.outcome == "limit_cycle"
    th = r.x[0] - np.mean(r.x[0][r.t > 1000])  # the period from the up-crossings after 1000 s
    k = np.nonzero((th[:-1] < 0) & (th[1:] >= 0) & (r.t[:-1] > 1000))[0]
    t_up = r.t[k] - th[k] * (r.t[k + 1] - r.t[k]) / (th[k + 1] - th[k])
    assert np.mean(np.diff(t_up)) == pytest.approx(p.period, rel=1e-6)
    assert r.amplitude["theta_deg"] == pytest.approx(p.amplitude["theta_deg"], rel=1e-4)


def test_the_map_of_an_observer_design_says_what_the_observer_costs():
    from dataclasses import replace

    from workbench.linear.maps import linear_map

    d = load_design(SHIPPED)
    m = linear_map(d, levels=40)
    c = m.observer_cost
    assert c["region_I_fraction"] == pytest.approx(m.region_I_fraction(), rel=1e-12)
    sf = linear_map(replace(d, observer=None), levels=40)
    assert sf.observer_cost is None and c["state_feedback_region_I_fraction"] == pytest.approx(
        sf.region_I_fraction(), rel=1e-12)
    assert 0 < c["region_I_fraction"] < c["state_feedback_region_I_fraction"]
    assert "observer: region I is" in m.text() and m.to_dict()["observer_cost"] == c
    assert "observer_cost" not in linear_map(default_design(), levels=10).to_dict()


@pytest.mark.parametrize("sets", [[], ['controller.type="integral"']])
def test_the_describing_functions_linear_part_is_the_observer_loop(sets):
    """With the rate limit inactive the describing function is the servo's lag, so at
    every Hopf crossing of the observer loop 1 + G(i w) / (1 + i w T_a) = 0: the loop it
    balances is the compensator's, not the state feedback's."""
    from workbench.bifurcation.describing import _G

    d = load_design(SHIPPED, sets)
    lp = Loop.of(d)
    hopf = [c for c in find_crossings(d).crossings if c.kind == "hopf"]
    assert len(hopf) >= 2
    for c in hopf:
        g = _G(lp, c.u_ratio, np.array([c.omega]))[0] / (1 + 1j * c.omega * d.T_a)
        assert abs(1 + g) < 1e-10


@pytest.mark.parametrize("path", [SHIPPED, "designs/suboff-servo.toml"])
def test_a_speed_profile_flies_the_servo_and_observer_loops(path):
    """The speed-profile flight takes every state of the loop (it crashed on both: its
    state count and plane angle were the four-state loop's).  From U0 to 1.04 U0, inside
    both stable intervals, the boat returns; the plane angle recorded is the servo's."""
    from workbench.model.control_law import closed_loop_ss
    from workbench.timedomain.profile import fly_profile

    d = load_design(path)
    r = fly_profile(d, "1.0:1.04:0.01")
    assert r.x.shape[0] == d.n_states and r.outcome == "returned"
    np.testing.assert_array_equal(r.delta, r.x[d.n_gains])
    assert closed_loop_ss(d).nstates == d.n_states and len(closed_loop_ss(d).state_labels) == d.n_states
