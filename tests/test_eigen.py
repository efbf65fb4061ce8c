"""linear.eigen: the pseudo root locus (eqn 20) against the closed-loop characteristic
polynomial, and its break points against the count of real eigenvalues."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.linear.charpoly import charpoly_basis
from workbench.linear.eigen import closed_loop_eigenvalues, eigen_sweep, eigenvalues_at
from workbench.model.design import load_design
from workbench.model.dynamics import reduced_model


@pytest.fixture(scope="module")
def baseline():
    return load_design()


def test_the_locus_is_the_roots_of_the_characteristic_polynomial(baseline):
    """At each speed the eigenvalues of A(U) - B(U) K are the roots of the closed-loop
    polynomial P0(U) + K . PK(U), built independently (charpoly_basis)."""
    sw = eigen_sweep(baseline, np.linspace(0.3, 1.6, 57))
    P0, PK = charpoly_basis(reduced_model(baseline), 4)
    c = P0 + np.tensordot(np.array(sw.K), PK, axes=(0, 0))  # c[i, j]: coefficient of s^i u^j
    for u, ev in zip(sw.u_ratio, sw.eigenvalues, strict=True):
        a = c @ u ** np.arange(c.shape[1])  # coefficients of s^0..s^4 at this speed
        assert a[-1] == pytest.approx(1.0, rel=1e-12)  # monic
        roots = np.roots(a[::-1])
        assert np.sort_complex(roots) == pytest.approx(np.sort_complex(ev), rel=1e-6, abs=1e-9)


def test_break_points_separate_different_counts_of_real_eigenvalues(baseline):
    sw = eigen_sweep(baseline, np.linspace(0.25, 1.8, 400))
    assert len(sw.break_u) >= 1
    for u in sw.break_u:
        h = 1e-4
        ev = closed_loop_eigenvalues(baseline, np.array([u - h, u + h]))
        n_real = np.sum(np.abs(ev.imag) < 1e-9, axis=-1)
        assert n_real[0] != n_real[1], u


def test_one_point_is_the_sweep_at_that_point(baseline):
    p = eigenvalues_at(baseline, 0.87)
    sw = eigen_sweep(baseline, [0.87, 0.9])
    assert np.sort_complex(np.array(p.eigenvalues)) == pytest.approx(np.sort_complex(sw.eigenvalues[0]), rel=1e-12)
    assert list(np.real(p.eigenvalues)) == sorted(np.real(p.eigenvalues))
