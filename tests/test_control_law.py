"""Pole placement: poles at -1/T_C at U0, Ackermann vs python-control vs eqns 16-19."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import random_designs
from workbench.analysis.crossings import find_crossings
from workbench.control_law import desired_coefficients, pole_placement
from workbench.design import load_design
from workbench.dynamics import reduced_model
from workbench.errors import UncontrollableError
from workbench.plant import closed_loop_matrix, system_matrices


def faddeev_leverrier(A: np.ndarray) -> np.ndarray:
    """Characteristic polynomial coefficients [1, c3, c2, c1, c0] without eigenvalues."""
    n = A.shape[0]
    M = np.zeros_like(A)
    c = [1.0]
    for k in range(1, n + 1):
        M = A @ M + c[-1] * np.eye(n)
        c.append(-np.trace(A @ M) / k)
    return np.array(c)


DESIGNS = [load_design(), load_design(None, ["vehicle=npsauv", "U0=1.5", "z_GB=0.061"])] + random_designs(40, seed=7)


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: f"{d.vehicle.name}-U0={d.U0:.3g}-zGB={d.z_GB:.3g}-a={d.alpha:.2g}-Tc={d.T_C:.3g}")
def test_closed_loop_polynomial_at_U0_is_four_fold_pole(design):
    m = reduced_model(design)
    law = pole_placement(m, design.T_C)
    a = design.U0 / (design.vehicle.L * design.T_C)
    target = np.array([1, 4 * a, 6 * a**2, 4 * a**3, a**4])
    got = faddeev_leverrier(closed_loop_matrix(m, law.K, design.U0))
    np.testing.assert_allclose(got, target, rtol=1e-9, atol=0)


def test_gains_agree_with_control_acker():
    import control

    for d in DESIGNS[:6]:
        m = reduced_model(d)
        A, B = system_matrices(m, d.U0)
        a = d.U0 / (d.vehicle.L * d.T_C)
        K_ref = np.ravel(control.acker(A, B, [-a] * 4))
        np.testing.assert_allclose(pole_placement(m, d.T_C).K, K_ref, rtol=1e-9)


def test_papoulias_eqns_16_to_19_gain_matching():
    """The paper's coefficient matching (delta = +k x), with eqn 17's missing U0^2."""
    for d in DESIGNS[:10]:
        m = reduced_model(d)
        U0, z = d.U0, m.z_GB
        a11, a12, a13, a21, a22, a23, b1, b2 = (m.a11, m.a12, m.a13, m.a21, m.a22, m.a23, m.b1, m.b2)
        _, al3, al2, al1, al0 = desired_coefficients(d.T_C, U0, m.L)
        # rows: eqns (16), (17), (18), (19); unknowns k1..k4
        M = np.array([
            [0, b1 * U0**2, b2 * U0**2, 0],
            [b2 * U0**2, (b2 * a12 - b1 * a22) * U0**3, (b1 * a21 - b2 * a11) * U0**3, b1 * U0**2],
            [(b2 * a11 - b1 * a21) * U0**3, (b1 * a23 - b2 * a13) * z * U0**2, 0,
             (b2 + b1 * a22 - b2 * a12) * U0**3],
            [0, 0, 0, (b1 * a21 - b2 * a11) * U0**4 + (b1 * a23 - b2 * a13) * z * U0**2]])
        rhs = np.array([-al3 - (a11 + a22) * U0,
                        -al2 - a23 * z + (a11 * a22 - a21 * a12) * U0**2,
                        al1 + (a13 * a21 - a23 * a11) * z * U0,
                        al0])
        k = np.linalg.solve(M, rhs)
        np.testing.assert_allclose(-k, pole_placement(m, d.T_C).K, rtol=1e-8)


def test_general_characteristic_polynomial():
    m = reduced_model(load_design())
    poles = np.array([-0.1, -0.2, -0.3 + 0.1j, -0.3 - 0.1j])
    law = pole_placement(m, coefficients=np.real(np.poly(poles)))
    ev = np.linalg.eigvals(closed_loop_matrix(m, law.K, m.U0))
    np.testing.assert_allclose(np.sort_complex(ev), np.sort_complex(poles), atol=1e-9)


def test_gains_scale_inversely_with_plane_effectiveness():
    K1 = np.array(pole_placement(reduced_model(load_design()), 4.75).K)
    K2 = np.array(pole_placement(reduced_model(load_design(None, ["plane_scale=0.1"])), 4.75).K)
    np.testing.assert_allclose(K2, 10 * K1, rtol=1e-10)


def test_uncontrollable_at_reversal_speed(cli):
    d = load_design()
    U_p = find_crossings(d).crossings[0].U  # the pitchfork: stern-plane reversal speed
    with pytest.raises(UncontrollableError, match="uncontrollable at U0"):
        pole_placement(reduced_model(d.with_(U0=U_p)), 4.75)
    r = cli("crossings", "--set", f"U0={U_p!r}")
    assert r.code == 2 and "uncontrollable" in r.err and r.err.count("\n") == 1
