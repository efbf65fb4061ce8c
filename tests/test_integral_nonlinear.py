"""The nonlinear model with integral action on depth (issue 11): the fifth state z_I,
z_I' = z, is part of the closed loop, and every nonlinear analysis takes it.

Each check compares two independent computations: the nonlinear model's Jacobian
against the linear plant of :mod:`workbench.linear`, the hand-written field against
finite differences and against the jets, three formulas for l1, shooting against
collocation, and the steady depth error of a simulation against the linear theory.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from workbench.bifurcation.normal_form import (
    first_lyapunov,
    hopf_l1_batch,
    lyapunov_coefficients,
    normal_forms,
    paper_K,
)
from workbench.linear.crossings import find_crossings
from workbench.model.design import load_design
from workbench.model.dynamics import reduced_model
from workbench.model.nonlinear import closed_loop, smooth_rhs
from workbench.model.plant import closed_loop_matrix
from workbench.model.vectorfield import dive_plane_field
from workbench.numerics.jets import JetOps

from shooting import periodic_orbit

DESIGNS = Path(__file__).parent.parent / "designs"


@pytest.fixture(scope="module")
def integral():
    return load_design(DESIGNS / "suboff-integral.toml")


@pytest.mark.parametrize("u", [0.3, 1.0, 1.5])
def test_jacobian_at_the_equilibrium_is_the_linear_five_state_plant(integral, u):
    """J of the nonlinear model (jets and the hand-written field) equals A - B K of the
    linear plant with the integral state, to rounding."""
    cl = closed_loop(integral, u)
    assert cl.n == 5 and cl.state_names[-1] == "z_I"
    A = closed_loop_matrix(reduced_model(integral), np.array(cl.K), cl.U)
    np.testing.assert_allclose(cl.jacobian(np.zeros(5)), A, atol=1e-13)
    np.testing.assert_allclose(dive_plane_field(integral).jac(np.zeros((5, 1)), u)[0], A, atol=1e-13)
    J, _, _ = cl.taylor()
    np.testing.assert_allclose(J, A, atol=1e-13)


def test_field_matches_the_scalar_model_and_finite_differences(integral):
    f = dive_plane_field(integral)
    cl = closed_loop(integral, 1.1)
    X = np.random.default_rng(3).normal(size=(5, 9)) * np.array([[0.2], [0.2], [0.05], [3.0], [20.0]])
    F = f.f(X, 1.1)
    np.testing.assert_allclose(F, np.stack([cl.rhs(0.0, x) for x in X.T], axis=1), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(F[4], X[3])  # z_I' = z
    h = 1e-6
    Jn = np.stack([(f.f(X + h * e[:, None], 1.1) - f.f(X - h * e[:, None], 1.1)) / (2 * h) for e in np.eye(5)], -1)
    np.testing.assert_allclose(f.jac(X, 1.1), np.transpose(Jn, (1, 0, 2)), atol=1e-8)
    dp = (f.f(X, 1.1 + h) - f.f(X, 1.1 - h)) / (2 * h)
    np.testing.assert_allclose(f.dfdp(X, 1.1), dp, atol=1e-8)


def test_l1_of_the_integral_loop_by_three_formulas(integral):
    """At every Hopf point of the five-state loop: l1 from the full tensors, from
    directional jets and from the generic Kuznetsov formula agree to 1e-9 relative,
    and the paper's K plus its dropped quadratic term equals omega0 l1 / 4."""
    cs = find_crossings(integral)
    hopf = [c for c in cs.crossings if c.kind == "hopf"]
    assert len(hopf) == 2
    m = reduced_model(integral)
    K = np.array(cs.K)
    for c in hopf:
        cl = closed_loop(integral, c.u_ratio, K=K)
        J, B, C = cl.taylor()
        l1_full, q, p = first_lyapunov(J[None], B[None], C[None], np.array([c.omega]))
        l1_dir = hopf_l1_batch(integral, np.array([cl.U]), K[None], np.array([c.omega]))
        l1_gen, _ = lyapunov_coefficients(lambda x, cl=cl: smooth_rhs(x, cl.U, list(K), m, integral.delta_sat, JetOps),
                                          J, c.omega)
        scale = max(abs(l1_full[0]), 1e-300)
        assert abs(l1_dir[0] - l1_full[0]) < 1e-9 * scale
        assert abs(l1_gen - l1_full[0]) < 1e-9 * scale
        Kp, Qp = paper_K(J, B, C, c.omega, q[0])
        assert Kp + Qp == pytest.approx(c.omega * l1_full[0] / 4, rel=1e-6, abs=1e-14)
    _, nfs = normal_forms(integral)
    assert all(nf.crossing.criticality is not None for nf in nfs)


def test_collocation_cycle_is_the_shooting_orbit(integral):
    """A cycle of the integral loop's first branch (collocation, pseudo-arclength) is
    the periodic orbit found by shooting from its start: period to 1e-6 relative,
    pitch amplitude to 1e-4; both say it is unstable (it bounds the basin)."""
    from workbench.bifurcation.cycles import cycle_branches

    cb = cycle_branches(integral, max_amplitude_deg=20.0)
    br = cb.branches[0]
    pt = br.points[len(br.points) // 2]
    assert len(pt.x0) == 5
    orb = periodic_orbit(integral, pt.u_ratio, np.array(pt.x0), pt.period)
    assert orb.converged
    assert orb.period == pytest.approx(pt.period, rel=1e-6)
    assert orb.amplitude["theta_deg"] == pytest.approx(pt.amplitude["theta_deg"], rel=1e-4)
    assert orb.stable is False and pt.stable is False


def _steady_depth(design, offset: float) -> float:
    """Depth (m) after a long run under a constant heave acceleration ``offset`` (m/s^2)."""
    cl = closed_loop(design, 1.0)

    def rhs(t, x):
        dx = cl.rhs(t, x)
        dx[1] += offset
        return dx

    sol = solve_ivp(rhs, (0.0, 600.0), np.zeros(cl.n), method="DOP853", rtol=1e-10, atol=1e-12)
    return float(sol.y[3, -1])


def test_integral_action_removes_the_standing_depth_error_in_the_nonlinear_model(integral):
    """Under a constant heave force the four-state autopilot keeps a standing depth
    error and the integral one returns to the ordered depth (the linear theory of
    ``compare``, here in the nonlinear model)."""
    base = load_design(DESIGNS / "suboff-baseline.toml")
    offset = 2e-4  # m/s^2: a small buoyancy offset
    assert abs(_steady_depth(base, offset)) > 0.1
    assert abs(_steady_depth(integral, offset)) < 1e-5


@pytest.mark.parametrize("command", [["simulate", "--u-ratio", "0.9"], ["cycles", "--max-amplitude", "20"]])
def test_nonlinear_commands_take_the_integral_state(cli, tmp_path, command):
    out = tmp_path / "r.json"
    r = cli(command[0], DESIGNS / "suboff-integral.toml", *command[1:], "--json", out)
    assert r.code == 0, r.err
    data = json.loads(out.read_text())
    assert data


def test_simulation_of_the_integral_loop_converges_inside_its_stable_range(integral):
    from workbench.timedomain.simulate import simulate

    r = simulate(integral, 0.9, duration=600.0)
    assert r.outcome == "converged" and r.x.shape[0] == 5
    with pytest.raises(Exception, match="5 finite numbers"):
        simulate(integral, 0.9, x0=[0.0, 0.03, 0.0, 0.0])


def test_trim_with_integral_action_is_held_by_the_integral_state(integral):
    """Section 5.3 with x_GB = 0.01 m: the integral state z_I0 holds the trim plane
    angle (k0 = 0, z = 0 at the equilibrium), the equilibrium is one of the full model,
    and the five closed-loop poles about it are the requested polynomial (s + 1/T_C)^5."""
    from workbench.linear.trim import _cl, trim
    from workbench.model.control_law import desired_coefficients

    d = integral.with_(x_GB=0.01)
    tr = trim(d)
    assert tr.k0 == 0.0 and tr.z_I0 is not None and len(tr.K) == 5
    x = np.array([tr.theta0, tr.w0, 0.0, 0.0, tr.z_I0])
    cl = _cl(d, d.U0, tr.K, tr.k0)
    assert np.max(np.abs(cl.rhs(0.0, x))) < 1e-10
    c = np.real(np.poly(cl.jacobian(x)))
    L = reduced_model(d, allow_trim=True).L
    np.testing.assert_allclose(c, desired_coefficients(d.T_C, d.U0, L, 5), rtol=1e-6, atol=1e-10)


def test_level_trim_crossings_of_the_integral_loop_are_the_exact_crossings(integral):
    """x_GB = 0: the trim analysis (equilibrium continued along U, eigenvalue counts,
    bisection) finds the exact crossings of the level loop to 1e-6."""
    from workbench.linear.trim import trim, trim_crossings

    tr = trim(integral)
    found, _ = trim_crossings(integral, tr, np.linspace(*integral.u_ratio_range, 200))
    exact = find_crossings(integral).crossings
    assert [k for _, k in found] == [c.kind for c in exact]
    np.testing.assert_allclose([u for u, _ in found], [c.u_ratio for c in exact], atol=1e-6)
