"""Pole placement: poles at -1/T_C at U0, Ackermann vs python-control vs eqns 16-19."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from workbench.errors import UncontrollableError
from workbench.linear.crossings import find_crossings
from workbench.model.control_law import controllability_condition, desired_coefficients, pole_placement
from workbench.model.design import load_design
from workbench.model.dynamics import reduced_model
from workbench.model.plant import closed_loop_matrix, system_matrices

from conftest import random_designs
from exact import EPS, exact_charpoly, term_scale

DESIGNS = [load_design(), load_design(None, ["vehicle=npsauv", "U0=1.5", "z_GB=0.061"])] + random_designs(40, seed=7)


def _pole_placement_error(design, K=None):
    """|c_k - target_k| and the attainable accuracy of each coefficient c_k.

    The closed-loop polynomial of the computed float matrix A - B K is formed exactly
    (rational arithmetic), so the only errors left are those of the gains.  Ackermann's
    gains solve a system with the controllability matrix, so their relative error is
    about eps * kappa (kappa its condition number, dimensionless); each coefficient c_k
    is a sum of products of plant entries and gains that can be many orders of
    magnitude larger than c_k itself (c0 = (1/T_C)^4 is tiny for slow controllers), so
    c_k is good to about eps * kappa * (sum of |terms|), not to eps * |c_k|.  Measured
    on 240 random designs under the Prescott, Haswell and SkylakeX kernels, the error
    is at most 0.1 of that product; the bound allows n = 4 times it.
    """
    m = reduced_model(design)
    K = np.array(pole_placement(m, design.T_C).K if K is None else K)
    A, B = system_matrices(m, design.U0)
    a = design.U0 / (design.vehicle.L * design.T_C)
    target = [1, 4 * a, 6 * a**2, 4 * a**3, a**4]
    got = exact_charpoly(closed_loop_matrix(m, K, design.U0))
    err = np.array([abs(float(g - Fraction(t))) for g, t in zip(got, target, strict=True)])
    scale = term_scale(np.abs(A) + np.abs(B) * np.abs(K)[None, :])
    return err, 4 * EPS * controllability_condition(m) * scale


@pytest.mark.parametrize("design", DESIGNS, ids=lambda d: (f"{d.vehicle.name}-U0={d.U0:.3g}-zGB={d.z_GB:.3g}"
                                                          f"-a={d.alpha:.2g}-Tc={d.T_C:.3g}"))
def test_closed_loop_polynomial_at_U0_is_four_fold_pole(design):
    err, bound = _pole_placement_error(design)
    assert np.all(err <= bound), (err, bound)


def test_four_fold_pole_bound_catches_misplaced_gains():
    """The conditioning bound is tight enough to fail: a 1e-7 relative error in one gain
    (far below anything a plot would show) breaks it for the baseline."""
    d = load_design()
    K = np.array(pole_placement(reduced_model(d), d.T_C).K)
    err, bound = _pole_placement_error(d)
    assert np.all(err <= bound)
    for j in range(4):
        K_bad = K.copy()
        K_bad[j] *= 1 + 1e-7
        err, bound = _pole_placement_error(d, K_bad)
        assert np.any(err > bound), j


def test_gains_agree_with_control_acker():
    import control

    for d in DESIGNS[:6]:
        m = reduced_model(d)
        A, B = system_matrices(m, d.U0)
        a = d.U0 / (d.vehicle.L * d.T_C)
        K_ref = np.ravel(control.acker(A, B, [-a] * 4))
        # Both solve with a controllability matrix (ours dimensionless, acker's in SI):
        # each is good to about eps times its condition number (measured: at most 0.6 of it).
        kappa = max(np.linalg.cond(control.ctrb(A, B)), controllability_condition(m))
        np.testing.assert_allclose(pole_placement(m, d.T_C).K, K_ref, rtol=16 * EPS * kappa)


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
    # exact in real arithmetic; in floating point good to eps times the conditioning
    kappa = controllability_condition(reduced_model(load_design()))
    np.testing.assert_allclose(K2, 10 * K1, rtol=16 * EPS * kappa)


def test_uncontrollable_at_reversal_speed(cli):
    d = load_design()
    U_p = find_crossings(d).crossings[0].U  # the pitchfork: stern-plane reversal speed
    with pytest.raises(UncontrollableError, match="uncontrollable at U0"):
        pole_placement(reduced_model(d.with_(U0=U_p)), 4.75)
    r = cli("crossings", "--set", f"U0={U_p!r}")
    assert r.code == 2 and "uncontrollable" in r.err and r.err.count("\n") == 1
