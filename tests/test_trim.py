"""Trim (Section 5.3): equilibrium, linearisation, feedforward, crossings, fold."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.linear.crossings import find_crossings
from workbench.linear.trim import _equilibrium, trim, trim_crossings
from workbench.model.design import load_design
from workbench.model.dynamics import reduced_model
from workbench.model.nonlinear import ClosedLoop


def test_zero_trim_reproduces_the_level_crossings():
    d = load_design()
    cr, _ = trim_crossings(d, trim(d))
    exact = find_crossings(d).crossings
    assert [k for _, k in cr] == [c.kind for c in exact]
    np.testing.assert_allclose([u for u, _ in cr], [c.u_ratio for c in exact], rtol=1e-9)


@pytest.mark.parametrize("x_GB", [0.005, 0.01, -0.01])
def test_papoulias_eqns_56_to_61_trim_and_feedforward(x_GB):
    d = load_design(None, [f"x_GB={x_GB}"])
    tr = trim(d)
    assert np.sign(tr.delta0) == -np.sign(x_GB)  # planes supply the balancing moment
    assert tr.w0 == pytest.approx(d.U0 * np.tan(tr.theta0), rel=1e-12)  # eqn 57
    m = reduced_model(d, allow_trim=True)
    cl = ClosedLoop(design=d, model=m, U=d.U0, K=tr.K, k0=tr.k0)
    x0 = np.array([tr.theta0, tr.w0, 0.0, 0.0])  # eqns 58-59: q0 = 0, z0 = 0
    assert np.max(np.abs(cl.rhs(0.0, x0))) < 1e-12
    # eqn 61: the feedforward holds the trim; the poles about it are the placed ones
    a = d.U0 / (d.vehicle.L * d.T_C)
    c = np.real(np.poly(np.linalg.eigvals(cl.jacobian(x0))))
    np.testing.assert_allclose(c, [1, 4 * a, 6 * a**2, 4 * a**3, a**4], rtol=1e-6)


def test_trim_mirrors_with_the_static_moment():
    """x_GB > 0 (G forward of B) gives the bow-down static moment -x_GB W; the planes
    balance it with a bow-up moment (delta0 < 0, since M_delta < 0) and the vehicle
    trims at a small incidence; reversing x_GB mirrors the trim."""
    fwd = trim(load_design(None, ["x_GB=0.01"]))
    aft = trim(load_design(None, ["x_GB=-0.01"]))
    assert fwd.delta0 < 0 < aft.delta0
    assert fwd.theta0 == pytest.approx(-aft.theta0, rel=1e-6)
    assert fwd.delta0 == pytest.approx(-aft.delta0, rel=1e-6)


def test_linearisation_carries_the_papers_tan_theta0_terms():
    """Section 5.3: about the trim a12, a22 gain -m z_G U tan(theta0) and the heave
    derivatives gain the cross-flow terms -2 C_D A_w U |tan(theta0)| (the paper's C_D
    includes 1/2 rho)."""
    d = load_design(None, ["x_GB=0.01"])
    tr = trim(d)
    m = reduced_model(d, allow_trim=True)
    v = d.vehicle
    U, t0 = d.U0, np.tan(tr.theta0)
    Aw, xA = v.hull.planform_area(), v.hull.planform_centroid()
    Cp = 0.5 * v.rho * d.C_D
    Zw = m.Z_w * U - 2 * Cp * Aw * U * abs(t0)
    Mw = m.M_w * U + 2 * Cp * Aw * xA * U * abs(t0)
    a11 = (m.IM * Zw + m.mxZ * Mw) / m.D_v
    a21 = (m.mZ * Mw + m.mxM * Zw) / m.D_v
    np.testing.assert_allclose(tr.A[1, 1], a11, rtol=1e-6)
    np.testing.assert_allclose(tr.A[2, 1], a21, rtol=1e-6)
    Mq = m.M_q * U - m.m * m.x_G * U - m.m * m.z_G * U * t0
    Zq = (m.m + m.Z_q) * U
    dz_M = 2 * Cp * U * abs(t0) * (v.hull.quadrature()[1] * v.hull.quadrature()[0] ** 2).sum()
    dz_Z = 2 * Cp * U * abs(t0) * (v.hull.quadrature()[1] * v.hull.quadrature()[0]).sum()
    a12 = (m.IM * (Zq + dz_Z) + m.mxZ * (Mq - dz_M)) / m.D_v
    np.testing.assert_allclose(tr.A[1, 2], a12, rtol=1e-6)
    # kinematics: z_dot = -U sin(theta) + w cos(theta)
    assert tr.A[3, 0] == pytest.approx(-U * np.cos(tr.theta0) - tr.w0 * np.sin(tr.theta0), rel=1e-9)
    assert tr.A[3, 1] == pytest.approx(np.cos(tr.theta0), rel=1e-12)


def test_trim_turns_the_reversal_pitchfork_into_a_fold():
    d = load_design(None, ["x_GB=0.01"])
    tr = trim(d)
    cr, N = trim_crossings(d, tr)
    folds = [u for u, k in cr if k == "fold"]
    assert len(folds) == 1 and not any(k == "pitchfork" for _, k in cr)
    u_f = folds[0]
    # the equilibrium continued from U0 exists just above the fold and not below it
    g = np.array([tr.theta0, 0.0])
    for u in np.linspace(1.0, u_f + 1e-4, 60):
        x, _, ok = _equilibrium(d, u * d.U0, tr.K, tr.k0, g)
        assert ok
        g = np.array([x[0], x[3]])
    _, _, ok = _equilibrium(d, (u_f - 5e-3) * d.U0, tr.K, tr.k0, g)
    assert not ok


def test_trim_study_cli(cli, tmp_path):
    r = cli("study", "trim", "--set", "map.levels=6", "-o", tmp_path / "t.png", "--json", tmp_path / "t.json")
    assert r.code == 0 and (tmp_path / "t.png").exists()
    assert "x_GB = 0.01 m" in r.out
