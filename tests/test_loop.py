"""workbench.model.loop: a design's loop (model and gains) built once and passed on."""

from __future__ import annotations

import numpy as np
import pytest

import workbench as wb
from workbench.errors import InputError
from workbench.linear.crossings import find_crossings
from workbench.linear.eigen import eigen_sweep, eigenvalues_at
from workbench.model import loop as loop_module
from workbench.model.control_law import design_gains, family_gains, nominal_poles
from workbench.model.design import load_design
from workbench.model.loop import Loop


@pytest.fixture(scope="module", params=["suboff-baseline", "suboff-lqr", "suboff-integral", "explicit"])
def design(request):
    """Every controller type: pole placement, LQR, integral action, explicit gains."""
    from dataclasses import replace
    from pathlib import Path

    from workbench.model.controllers import Explicit

    if request.param == "explicit":
        d = load_design()
        return replace(d, controller=Explicit(K=tuple(1.05 * design_gains(d))))
    return load_design(Path(__file__).resolve().parents[1] / "designs" / f"{request.param}.toml")


def test_a_loop_flies_the_gains_the_design_names(design):
    lp = Loop.of(design)
    np.testing.assert_array_equal(lp.gains, design_gains(design))
    assert lp.T_C == design.T_C and lp.n_states == design.n_states
    np.testing.assert_array_equal(lp.at(7.5).gains, design_gains(design, 7.5))
    np.testing.assert_array_equal(Loop.of(design, T_C=7.5).gains, design_gains(design, 7.5))
    if design.controller_type != "explicit":  # explicit gains: pole placement at another T_C'
        np.testing.assert_allclose(lp.at(7.5).gains, family_gains(design, [7.5])[0], rtol=1e-12)
    np.testing.assert_array_equal(lp.nominal_poles(), nominal_poles(design))
    assert Loop.of(lp) is lp and lp.at(7.5).model is lp.model


def test_every_analysis_gives_the_same_answer_from_a_loop(design):
    lp = Loop.of(design)
    assert find_crossings(lp).to_dict() == find_crossings(design).to_dict()
    assert find_crossings(lp.at(8.0)).to_dict() == find_crossings(design, T_C=8.0).to_dict()
    np.testing.assert_array_equal(eigen_sweep(lp).eigenvalues, eigen_sweep(design).eigenvalues)
    assert eigenvalues_at(lp, 0.9).to_dict() == eigenvalues_at(design, 0.9).to_dict()
    np.testing.assert_array_equal(wb.closed_loop_ss(lp).A, wb.closed_loop_ss(design).A)
    K = np.array(lp.K) * 1.1
    assert find_crossings(lp, K=K).to_dict() == find_crossings(design, K=K).to_dict()


def test_the_model_is_built_once_on_the_way_to_the_crossings(monkeypatch):
    d = load_design()
    calls = []
    real = loop_module.reduced_model
    monkeypatch.setattr(loop_module, "reduced_model", lambda x: calls.append(x) or real(x))
    lp = Loop.of(d)
    find_crossings(lp)
    eigen_sweep(lp)
    lp.at(6.0)
    assert len(calls) == 1
    find_crossings(d)
    assert len(calls) == 2


def test_a_loop_refuses_gains_that_do_not_fit_the_design():
    d = load_design()
    with pytest.raises(InputError, match="needs 4 gains"):
        Loop.of(d, K=[1.0, 2.0, 3.0, 4.0, 5.0])
    with pytest.raises(InputError, match="Design .* or a Loop"):
        find_crossings("suboff-baseline")
