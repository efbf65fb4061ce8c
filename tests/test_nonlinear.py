"""The nonlinear model: the derived third-order model, the paper's eqns 22-28, signs."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.model.design import load_design
from workbench.model.nonlinear import closed_loop
from workbench.model.plant import closed_loop_matrix

from conftest import random_designs

DESIGNS = [load_design(), load_design(None, ["vehicle=npsauv", "U0=1.5", "z_GB=0.061", "alpha=0.4"])] \
    + random_designs(4, seed=11)


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: f"{d.vehicle.name}-{d.U0:.3g}")
def test_third_order_model_has_the_full_models_derivatives(design):
    """J, B, C from the jets equal finite differences of the full model without drag."""
    cl = closed_loop(design, 1.13, drag=False)
    J, B, C = cl.taylor()
    f = lambda x: cl.rhs(0.0, x)  # noqa: E731
    scale = np.array([0.05, 0.05 * design.U0, 0.01, 1.0])  # typical state sizes
    e = np.eye(4)
    h1 = 1e-6 * scale
    Jfd = np.column_stack([(f(h1[j] * e[j]) - f(-h1[j] * e[j])) / (2 * h1[j]) for j in range(4)])
    np.testing.assert_allclose(Jfd * scale, J * scale, rtol=1e-6, atol=1e-9 * np.abs(J * scale).max())
    h2 = 1e-3 * scale
    for j in range(4):
        for k in range(4):
            a, b = h2[j] * e[j], h2[k] * e[k]
            fd = (f(a + b) - f(a - b) - f(-a + b) + f(-a - b)) / (4 * h2[j] * h2[k])
            np.testing.assert_allclose(fd, B[:, j, k], rtol=1e-5, atol=1e-8 * np.abs(B).max() + 1e-14)
    h3 = 3e-3 * scale
    for j, k, m in [(0, 0, 0), (0, 0, 1), (0, 1, 2), (3, 3, 3), (2, 2, 2), (0, 3, 3), (1, 1, 1)]:
        a, b, c = h3[j] * e[j], h3[k] * e[k], h3[m] * e[m]
        fd = sum(s1 * s2 * s3 * f(s1 * a + s2 * b + s3 * c)
                 for s1 in (1, -1) for s2 in (1, -1) for s3 in (1, -1)) / (8 * h3[j] * h3[k] * h3[m])
        ref = C[:, j, k, m]
        np.testing.assert_allclose(fd, ref, rtol=2e-3, atol=1e-3 * np.abs(C[:, j, k, m]).max() + 1e-10)


def test_papoulias_eqns_25_to_28_third_order_terms(baseline):
    """The derived third-order model equals A x + g(x) of eqns (23)-(28), with g2 and g3
    carrying the z_G q^2 and z_G w q terms (conventions.md)."""
    cl = closed_loop(baseline, 0.9)
    m, U, K, s = cl.model, cl.U, np.array(cl.K), baseline.delta_sat
    A = closed_loop_matrix(m, K, U)
    rng = np.random.default_rng(0)
    for _ in range(20):
        x = rng.normal(size=4) * [0.05, 0.05, 0.01, 0.5]
        th, w, q, z = x
        delta = -K @ x
        d3 = -delta**3 / (3 * s**2)  # eqn 22: delta' = delta - delta^3 / (3 delta_sat^2)
        g = np.array([0.0,
                      m.b1 * U**2 * d3 - m.a13 * m.z_GB * th**3 / 6 + m.c11 * q**2 + m.c12 * w * q,
                      m.b2 * U**2 * d3 - m.a23 * m.z_GB * th**3 / 6 + m.c21 * w * q + m.c22 * q**2,
                      -0.5 * w * th**2 + U * th**3 / 6])
        np.testing.assert_allclose(cl.third_order_rhs(0.0, x), A @ x + g, rtol=1e-11, atol=1e-16)


def test_full_model_linearises_to_the_plant(baseline):
    cl = closed_loop(baseline, 1.4)
    np.testing.assert_allclose(cl.jacobian(np.zeros(4)), closed_loop_matrix(cl.model, cl.K, cl.U),
                               rtol=1e-13, atol=1e-15)


def test_cross_flow_opposes_heave_and_damps_pitch(baseline):
    """Signs from first principles (M = -x Z), not the printed eqn (2)."""
    cl = closed_loop(baseline, 1.0)
    x, kd = cl._x, cl._kd
    for w, q in ((0.1, 0.0), (-0.1, 0.0), (0.0, 0.05), (0.0, -0.05)):
        v = w - x * q
        Z = -(kd * v * np.abs(v)).sum()
        M = (kd * x * v * np.abs(v)).sum()
        if q == 0:
            assert np.sign(Z) == -np.sign(w)  # drag opposes heave
        else:
            assert np.sign(M) == -np.sign(q)  # drag damps pitch
    # and with the mass matrix: a pure pitch rate decays under drag alone
    _, qd = cl.drag_accelerations(0.0, 0.05)
    assert qd < 0


def test_cross_flow_is_second_order_homogeneous(baseline):
    cl = closed_loop(baseline, 1.0)
    a = np.array(cl.drag_accelerations(0.02, 0.004))
    b = np.array(cl.drag_accelerations(0.06, 0.012))
    np.testing.assert_allclose(b, 9 * a, rtol=1e-12)


def test_saturation_limits_the_plane_angle(baseline):
    cl = closed_loop(baseline, 1.0)
    big = np.array([1.0, 0.0, 0.0, 50.0])
    assert abs(cl.plane_angle(big)) <= baseline.delta_sat
    assert cl.plane_angle(big * 1e-6) == pytest.approx(-np.dot(cl.K, big * 1e-6), rel=1e-9)


def test_python_control_nonlinear_system(baseline):
    import control

    cl = closed_loop(baseline, 0.9)
    sys_ = cl.nlsys()
    x = np.array([0.01, 0.02, 0.0, 0.1])
    np.testing.assert_allclose(sys_._rhs(0.0, x, [0.0]), cl.rhs(0.0, x))
    T = np.linspace(0, 20, 201)
    r = control.input_output_response(sys_, T, 0.0, X0=x, solve_ivp_kwargs={"max_step": 0.1, "rtol": 1e-9})
    from scipy.integrate import solve_ivp

    ref = solve_ivp(cl.rhs, (0, 20), x, t_eval=T, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(r.states, ref.y, atol=1e-6)
