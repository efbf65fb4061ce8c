"""workbench.numerics.jets: Taylor coefficients of compositions against closed forms, and
the polarized multilinear forms against finite differences."""

from __future__ import annotations

import math

import numpy as np
import pytest

from workbench.numerics.jets import Jet, JetOps, multilinear


@pytest.mark.parametrize("x0", [0.0, 0.3, -1.2])
def test_sin_cos_tanh_and_products_have_their_taylor_coefficients(x0):
    t = Jet.variable(np.array(x0), np.array(1.0), order=5)
    s, c, h = JetOps.sin(t), JetOps.cos(t), JetOps.tanh(t)
    for k in range(6):
        assert s.c[k] == pytest.approx(math.sin(x0 + k * math.pi / 2) / math.factorial(k), abs=1e-14)
        assert c.c[k] == pytest.approx(math.cos(x0 + k * math.pi / 2) / math.factorial(k), abs=1e-14)
    # tanh' = 1 - tanh^2, tanh'' = -2 tanh (1 - tanh^2)
    th = math.tanh(x0)
    assert h.c[1] == pytest.approx(1 - th**2, rel=1e-13)
    assert h.c[2] == pytest.approx(-th * (1 - th**2), rel=1e-12, abs=1e-14)
    one = s * s + c * c  # the identity, to every order
    assert one.c[0] == pytest.approx(1.0, rel=1e-14) and np.allclose(one.c[1:], 0.0, atol=1e-14)


def test_multilinear_forms_match_finite_differences():
    """D^2 f[u, v] of f(x) = (x0^2 x1, sin(x0) x1): the bilinear form against a central
    difference of the gradient."""

    def f(x):
        return [x[0] * x[0] * x[1], JetOps.sin(x[0]) * x[1]]

    u, v = np.array([0.3, -0.7]), np.array([1.1, 0.4])
    B = multilinear(f, [u, v])

    def g(x):
        return np.array([x[0] ** 2 * x[1], math.sin(x[0]) * x[1]])

    h = 1e-4
    fd = (g(h * (u + v)) - g(h * (u - v)) - g(-h * (u - v)) + g(-h * (u + v))) / (4 * h * h)
    assert np.allclose(B, fd, rtol=1e-6, atol=1e-8)
