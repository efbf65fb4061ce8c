"""linear.responses: the linear closed loop's responses against python-control's
simulation of the same loop, and the standing depth error against integral action."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.constants import STANDARD_HEAVE_DISTURBANCE
from workbench.linear.responses import linear_response, peak_deflection, peak_response, steady_depth_offset
from workbench.model.control_law import closed_loop_ss, design_gains
from workbench.model.design import load_design


@pytest.fixture(scope="module")
def baseline():
    return load_design()


def test_the_exact_sampling_is_python_controls_initial_response(baseline):
    control = pytest.importorskip("control")
    K = design_gains(baseline)
    x0 = [0.0, STANDARD_HEAVE_DISTURBANCE, 0.0, 0.0]
    t, X, delta = linear_response(baseline, K, x0, duration=200.0, n=2000)
    ref = control.initial_response(closed_loop_ss(baseline, K=K), T=t, X0=x0)
    np.testing.assert_allclose(X, ref.states, rtol=1e-7, atol=1e-11)
    np.testing.assert_allclose(delta, -(K @ ref.states), rtol=1e-7, atol=1e-11)
    assert peak_deflection(baseline, K, x0, duration=200.0, n=2000) == pytest.approx(np.max(np.abs(delta)))
    assert peak_response(baseline, K, x0, duration=200.0, n=2000) == pytest.approx(
        (np.max(np.abs(delta)), np.max(np.abs(X[3]))))


def test_an_unstable_loop_has_no_response(baseline):
    from workbench.linear.eigen import closed_loop_eigenvalues

    K = -design_gains(baseline)  # every feedback reversed
    assert np.max(closed_loop_eigenvalues(baseline, 1.0, K=K).real) > 0  # the direct test first
    assert linear_response(baseline, K, [0.0, 0.03, 0.0, 0.0]) is None
    assert peak_response(baseline, K, [0.0, 0.03, 0.0, 0.0]) == (np.inf, np.inf)
    assert steady_depth_offset(baseline, K, 100.0) == np.inf


def test_a_standing_force_leaves_a_depth_error_that_integral_action_removes(baseline):
    from pathlib import Path

    K = design_gains(baseline)
    dz = steady_depth_offset(baseline, K, 100.0)
    assert dz != 0 and np.isfinite(dz)
    assert steady_depth_offset(baseline, K, 200.0) == pytest.approx(2 * dz, rel=1e-12)  # linear in the force
    integral = load_design(Path(__file__).resolve().parents[1] / "designs" / "suboff-integral.toml")
    assert abs(steady_depth_offset(integral, design_gains(integral), 100.0)) < 1e-12 * abs(dz) + 1e-15
