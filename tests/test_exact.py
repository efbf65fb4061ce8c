"""The exact reference the other tests lean on: rational characteristic polynomial and
Routh-Hurwitz test, checked against numpy and against textbook cases."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from exact import exact_charpoly, hurwitz_stable, matrix_is_hurwitz, term_scale


def test_charpoly_of_a_companion_matrix_is_exact():
    c = [Fraction(1), Fraction(3, 7), Fraction(-2), Fraction(5, 3), Fraction(1, 9)]
    comp = np.zeros((4, 4))
    comp[0, :] = [-float(x) for x in c[1:]]
    comp[1:, :-1] = np.eye(3)
    got = exact_charpoly(comp)
    assert got == [Fraction(float(x)) for x in c]  # the float entries, exactly


@pytest.mark.parametrize("n", [3, 4, 5])
def test_routh_hurwitz_agrees_with_roots_away_from_the_axis(n):
    rng = np.random.default_rng(n)
    checked = 0
    for _ in range(300):
        roots = rng.normal(size=n) + 1j * rng.normal(size=n) * (rng.random(n) < 0.5)
        roots = np.concatenate([roots.real[: n // 2] + 1j * abs(roots.imag[: n // 2]),
                                roots.real[: n // 2] - 1j * abs(roots.imag[: n // 2]),
                                roots.real[2 * (n // 2):]])
        if np.min(np.abs(roots.real)) < 1e-3:
            continue
        coeffs = np.real(np.poly(roots))
        assert hurwitz_stable([Fraction(float(x)) for x in coeffs]) == bool(np.all(roots.real < 0))
        checked += 1
    assert checked > 200


def test_roots_on_the_axis_are_not_stable():
    assert not hurwitz_stable([1, 0, 1])            # s^2 + 1
    assert not hurwitz_stable([1, 1, 1, 1])         # (s + 1)(s^2 + 1)
    assert not hurwitz_stable([1, 2, 1, 0])         # a root at 0
    assert hurwitz_stable([1, 4, 6, 4, 1])          # (s + 1)^4
    assert matrix_is_hurwitz(-np.eye(5)) and not matrix_is_hurwitz(np.diag([-1.0, 1e-300]))


def test_term_scale_counts_every_term():
    assert list(term_scale(np.ones((3, 3)))) == [1.0, 3.0, 6.0, 6.0]  # C(3,k) k!
