"""workbench.numerics.linalg: the controllability matrix against python-control's."""

from __future__ import annotations

import numpy as np

from workbench.numerics.linalg import SINGULAR_CONDITION, controllability_matrix


def test_the_controllability_matrix_is_python_controls():
    control = __import__("control")
    rng = np.random.default_rng(5)
    for n in (2, 4, 5):
        A, b = rng.normal(size=(n, n)), rng.normal(size=n)
        assert np.allclose(controllability_matrix(A, b), control.ctrb(A, b[:, None]), rtol=1e-12, atol=1e-12)


def test_an_uncontrollable_pair_has_a_singular_matrix():
    """b in an invariant subspace of A: the matrix is singular to rounding."""
    A = np.diag([-1.0, -2.0, -3.0, -4.0])
    b = np.array([1.0, 1.0, 0.0, 0.0])
    assert np.linalg.cond(controllability_matrix(A, b)) > SINGULAR_CONDITION
