"""workbench.numerics.polynomials: the stacked polynomial algebra against numpy's, and the
Hurwitz determinants against the roots they decide about (the Routh-Hurwitz theorem)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from workbench.numerics.polynomials import (
    delta3_quartic,
    hopf_omega2,
    hurwitz_monomials,
    hurwitz_poly,
    hurwitz_values,
    lienard_chipart,
    pder,
    permutation_sign,
    peval,
    pmul,
)

RNG = np.random.default_rng(21)


def test_products_values_and_derivatives_agree_with_numpy_polynomial():
    a, b = RNG.normal(size=(3, 5)), RNG.normal(size=(3, 4))
    x = RNG.normal(size=3)
    for i in range(3):
        P, Q = np.polynomial.Polynomial(a[i]), np.polynomial.Polynomial(b[i])
        assert np.allclose(pmul(a, b)[i], (P * Q).coef, rtol=1e-13, atol=1e-13)
        assert peval(a[i], x[i]) == pytest.approx(P(x[i]), rel=1e-13, abs=1e-13)
        assert np.allclose(pder(a)[i], P.deriv().coef, rtol=1e-13)


def test_the_sign_of_a_permutation_is_its_parity():
    for perm in itertools.permutations(range(5)):
        inversions = sum(perm[i] > perm[j] for i in range(5) for j in range(i + 1, 5))
        assert permutation_sign(perm) == (-1) ** inversions


def _monic_from_roots(roots) -> np.ndarray:
    """c_0..c_(n-1) of prod (s - r), ascending, the s^n coefficient 1 left out."""
    return np.real(np.poly(roots))[::-1][:-1]


@pytest.mark.parametrize("n", [4, 5])
def test_lienard_chipart_decides_stability_as_the_roots_do(n):
    """Positive coefficients and positive Delta_(n-1), Delta_(n-3), ...: every root in the
    left half plane, exactly when numpy's roots say so (random real polynomials)."""
    agree = 0
    for _ in range(400):
        pairs = RNG.integers(0, n // 2 + 1)
        re = RNG.normal(-0.3, 1.0, size=n)
        im = np.abs(RNG.normal(0.0, 2.0, size=pairs))
        roots = list(re[: n - 2 * pairs]) + [complex(r, w) for r, w in zip(re[n - 2 * pairs:], im, strict=False)]
        roots += [np.conj(r) for r in roots if isinstance(r, complex)]
        c = _monic_from_roots(roots[:n])
        stable_by_roots = bool(np.all(np.real(np.roots(np.r_[1.0, c[::-1]])) < 0))
        stable_by_hurwitz = bool(np.all(c > 0) and all(hurwitz_values(c, k) > 0 for k in lienard_chipart(n)))
        assert stable_by_hurwitz == stable_by_roots, c
        agree += 1
    assert agree == 400


def test_delta3_of_the_quartic_is_its_hurwitz_determinant():
    c = RNG.normal(size=(4, 50))
    assert np.allclose(delta3_quartic(*c), hurwitz_values(c, 3), rtol=1e-12, atol=1e-12)
    assert hurwitz_monomials(4, 3) == hurwitz_monomials(4, 3)  # cached, and a tuple


@pytest.mark.parametrize("n", [4, 5])
def test_hopf_omega2_is_the_square_of_the_imaginary_pair(n):
    """A polynomial with roots +-i omega and the rest stable: Delta_(n-1) = 0 there and
    omega^2 is returned to rounding."""
    for omega in (0.01, 0.3, 2.0):
        rest = list(-RNG.uniform(0.2, 3.0, size=n - 2))
        c = _monic_from_roots([1j * omega, -1j * omega, *rest])
        assert abs(hurwitz_values(c, n - 1)) < 1e-9 * max(1.0, np.max(np.abs(c)) ** (n - 1))
        assert hopf_omega2(c[:, None])[0] == pytest.approx(omega**2, rel=1e-8)


def test_hurwitz_poly_evaluates_to_hurwitz_values():
    """Delta_k(u) as a polynomial in u, evaluated, equals Delta_k of the coefficients' values."""
    c = RNG.normal(size=(5, 3))  # c_i(u) of degree 2 for i = 0..3, monic in s (row 4)
    c[4] = [1.0, 0.0, 0.0]
    u = 0.7
    values = peval(c[:4], u)
    for k in (1, 2, 3):
        assert peval(hurwitz_poly(c, k), u) == pytest.approx(hurwitz_values(values, k), rel=1e-11, abs=1e-12)
