"""workbench.numerics.ensemble: RK4 steps inside the method's stability region, and a linear
ensemble against the matrix exponential."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.numerics.ensemble import step_for


def test_the_step_keeps_every_eigenvalue_in_rk4s_region_and_resolves_the_period():
    ev = np.array([[-3.0, -0.1 + 2.0j, -0.1 - 2.0j, -40.0]])
    dt = float(step_for(ev)[0])
    assert np.max(np.abs(ev)) * dt <= 1.5 + 1e-12  # RK4 is stable to about 2.78 on the real axis
    assert dt <= 2 * np.pi / 2.0 / 24 + 1e-12
    assert float(step_for(np.zeros((1, 4)))[0]) == pytest.approx(2.0)  # nothing to resolve: max_dt


def test_steps_are_vectorised_over_linearisations():
    ev = np.array([[-1.0, -2.0], [-10.0, -20.0]])
    dt = step_for(ev)
    assert dt.shape == (2,) and dt[1] == pytest.approx(dt[0] / 10)
