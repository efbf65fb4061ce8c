"""The linear plant: structure, units, signs from first principles, python-control."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.model.design import load_design
from workbench.model.dynamics import reduced_model
from workbench.model.plant import STATE_NAMES, closed_loop_matrix, plant, system_matrices

from conftest import DESIGNS


def test_signs_from_first_principles(baseline):
    m = reduced_model(baseline)
    # heave and pitch damping
    assert m.a11 < 0 and m.a22 < 0
    # metacentric righting: bow up (theta > 0) gives a bow-down pitch acceleration
    assert m.a23 * m.z_GB < 0
    # positive stern plane: upward force at the stern (w_dot < 0) and bow down (q_dot < 0)
    assert m.b11 < 0 and m.b21 < 0
    # SUBOFF's Munk moment is destabilising: M_w > 0 gives a21 > 0
    assert m.a21 > 0


def test_bow_planes_add_pitching_moment():
    """SUBOFF's assumed bow planes mirror the stern planes' force: at alpha = 1 the plane
    forces cancel and only the couple is left, so b1 is the mass-coupling term alone."""
    d = load_design(None, ["alpha=1"])
    v, m = d.vehicle, reduced_model(d)
    a0 = reduced_model(load_design(None, ["alpha=0"]))
    assert abs(m.b2) > 1.9 * abs(a0.b2)
    half = 0.5 * v.rho
    M_planes = (v.M_ds + v.M_db) * half * v.L**3
    assert m.b1 == pytest.approx(m.mxZ * M_planes / m.D_v, rel=1e-12)


def test_rho_cancels_g_does_not(tmp_path):
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "workbench/model/vehicles/presets/suboff.toml").read_text()
    (tmp_path / "salt.toml").write_text(text.replace("value = 998.1,", "value = 1025.0,"))
    (tmp_path / "moon.toml").write_text(text.replace("value = 9.81,", "value = 1.62,"))
    keys = ("a11", "a12", "a13", "a21", "a22", "a23", "b11", "b12", "b21", "b22")
    ref = reduced_model(load_design()).to_dict()
    salt = reduced_model(load_design(None, [f"vehicle={tmp_path / 'salt.toml'}"])).to_dict()
    moon = reduced_model(load_design(None, [f"vehicle={tmp_path / 'moon.toml'}"])).to_dict()
    for k in keys:
        assert salt[k] == pytest.approx(ref[k], rel=1e-12)
    assert moon["a23"] == pytest.approx(ref["a23"] * 1.62 / 9.81, rel=1e-12)


def test_matrices_follow_eqns_9_to_12(baseline):
    m = reduced_model(baseline)
    U = 1.7
    A, B = system_matrices(m, U)
    expected = np.array([[0, 0, 1, 0],
                         [m.a13 * m.z_GB, m.a11 * U, m.a12 * U, 0],
                         [m.a23 * m.z_GB, m.a21 * U, m.a22 * U, 0],
                         [-U, 1, 0, 0]])
    np.testing.assert_array_equal(A, expected)
    np.testing.assert_array_equal(B[:, 0], [0, m.b1 * U**2, m.b2 * U**2, 0])


def test_python_control_plant(baseline):
    sys_ = plant(baseline, 2.0)
    A, B = system_matrices(reduced_model(baseline), 2.0)
    np.testing.assert_array_equal(sys_.A, A)
    np.testing.assert_array_equal(sys_.B, B)
    assert tuple(sys_.state_labels) == STATE_NAMES and sys_.input_labels == ["delta"]


def test_closed_loop_broadcasting(baseline):
    m = reduced_model(baseline)
    K = np.array([[1.0, 2, 3, 4], [0.5, 1, 1, 1]])
    U = np.array([1.0, 2.0, 3.0])
    Acl = closed_loop_matrix(m, K[:, None, :], U[None, :])
    assert Acl.shape == (2, 3, 4, 4)
    A, B = system_matrices(m, 2.0)
    np.testing.assert_allclose(Acl[1, 1], A - B @ K[1][None, :])


def test_readme_plant_call_works_after_the_analysis_is_imported():
    """README: wb.plant(d, U=2.0) once find_crossings has been used (a public function
    must not be shadowed by a submodule of the same name)."""
    import workbench as wb

    d = wb.load_design()
    wb.find_crossings(d).stable_interval()
    sys_ = wb.plant(d, U=2.0)
    assert sys_.nstates == 4


def test_plant_and_closed_loops_exported_as_python_control_expects():
    """Issue 19 item 21: wb.plant() of an integral design had 4 states while its K has 5.
    The plant's states match the gains; the linear closed loop at U0 has the
    characteristic polynomial (s + 1/T_C)^n; the nonlinear closed loop linearised at
    level flight equals the linear one at another speed."""
    import control

    import workbench as wb

    for f in ("suboff-baseline.toml", "suboff-integral.toml", "suboff-lqr.toml"):
        d = wb.load_design(DESIGNS / f)
        K = wb.design_gains(d)
        P = wb.plant(d)
        assert P.nstates == len(K) == d.n_states and P.ninputs == 1
        cl = wb.closed_loop_ss(d)
        np.testing.assert_allclose(cl.A, P.A - P.B @ np.atleast_2d(K), rtol=1e-12, atol=1e-15)
        if d.controller_type != "lqr":
            want = np.poly(np.full(d.n_states, -1.0 / d.T_C_seconds))
            np.testing.assert_allclose(np.poly(cl.A), want, rtol=1e-7, atol=1e-12)
        # without the drag (|v| v has no slope at 0 but finite differences see one)
        nl = wb.closed_loop(d, U=2.0, drag=False)
        lin = control.linearize(nl, np.zeros(d.n_states), [0.0])
        np.testing.assert_allclose(lin.A, wb.closed_loop_ss(d, U=2.0).A, rtol=1e-5, atol=1e-8)
        assert wb.closed_loop(d).nstates == d.n_states
