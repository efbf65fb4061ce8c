"""Small dense linear algebra the control laws share (model-free)."""

from __future__ import annotations

import numpy as np

__all__ = ["controllability_matrix", "SINGULAR_CONDITION"]

#: A condition number beyond which a matrix is singular in double precision (1/eps ~ 4.5e15).
SINGULAR_CONDITION = 1e16


def controllability_matrix(A, b) -> np.ndarray:
    """The controllability matrix [b, A b, ..., A^(n-1) b] of a single-input pair.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix (any consistent units; 1/s for the plant).
    b : array_like, shape (n,) or (n, 1)
        Input column, in the units of A times those of the state per unit input.

    Returns
    -------
    numpy.ndarray, shape (n, n)
        Column k is A^k b.
    """
    A = np.asarray(A, dtype=float)
    b = np.asarray(b, dtype=float).reshape(A.shape[0])
    return np.column_stack([np.linalg.matrix_power(A, k) @ b for k in range(A.shape[0])])

