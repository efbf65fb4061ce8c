"""model.dynamics: the reduced coefficients (eqns 6-8 and 13) against a direct solve
of the mass matrix, for random vehicles in and beyond the coefficient bands."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from workbench.errors import InputError
from workbench.model.design import load_design
from workbench.model.dynamics import reduced_model
from workbench.model.vehicles.vehicle import BAND_ATTRIBUTES


def _vehicles(n: int, spread: float, seed: int):
    d = load_design()
    rng = np.random.default_rng(seed)
    for _ in range(n):
        f = {k: float(rng.uniform(1 - spread, 1 + spread)) for k in BAND_ATTRIBUTES}
        try:
            yield replace(d, vehicle=d.vehicle.scaled(f), z_GB=float(rng.uniform(0.005, 0.1)),
                          alpha=float(rng.uniform(-1, 1)))
        except InputError:  # a mass matrix that is not positive definite: no vehicle
            continue


def test_reduced_coefficients_solve_the_mass_matrix_equations():
    """M [w', q']^T = F: the a_ij, b_ij, c_ij of eqns 6-8 are M^-1 times the force and
    moment derivatives (w, q, theta, stern and bow planes, buoyancy moment)."""
    n = 0
    for d in _vehicles(60, 0.3, 1):
        m = reduced_model(d)
        M = np.array([[m.mZ, -m.mxZ], [-m.mxM, m.IM]])
        v, h, L, s = d.vehicle, d.vehicle.half_rho, d.vehicle.L, d.plane_scale
        F = np.array([[m.Z_w, m.Z_q + m.m, 0.0, s * v.Z_ds * h * L**2, s * v.Z_db * h * L**2],
                      [m.M_w, m.M_q - m.m * m.x_G, -m.W, s * v.M_ds * h * L**3, s * v.M_db * h * L**3]])
        X = np.linalg.solve(M, F)
        got = np.array([[m.a11, m.a12, m.a13, m.b11, m.b12], [m.a21, m.a22, m.a23, m.b21, m.b22]])
        np.testing.assert_allclose(got, X, rtol=1e-11, atol=1e-14 * np.abs(X).max())
        # the plane pair of eqn 13: stern plus alpha times bow
        assert m.b1 == pytest.approx(m.b11 + d.alpha * m.b12, rel=1e-14)
        # the buoyancy terms' coefficients: the columns of M^-1 times m z_G (eqn 8's
        # heave and pitch parts of the restoring force and moment)
        C = np.linalg.inv(M) * m.m * m.z_G
        np.testing.assert_allclose([m.c11, m.c12, m.c21, m.c22], [C[0, 0], -C[0, 1], -C[1, 1], C[1, 0]],
                                   rtol=1e-12)
        n += 1
    assert n > 40


def test_the_determinant_is_the_mass_matrix_determinant():
    for d in _vehicles(30, 0.2, 2):
        m = reduced_model(d)
        assert m.D_v == pytest.approx(np.linalg.det([[m.mZ, -m.mxZ], [-m.mxM, m.IM]]), rel=1e-12)
        assert m.D_v > 0 and d.vehicle.mass_matrix_ok


def test_a_trimmed_design_is_refused_by_the_level_analysis():
    d = load_design().with_(x_GB=0.01)
    with pytest.raises(InputError, match="x_GB"):
        reduced_model(d)
    assert reduced_model(d, allow_trim=True).x_GB == 0.01
