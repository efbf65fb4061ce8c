"""numerics.intervals: outward-rounded interval arithmetic contains the exact result
(checked in exact rational arithmetic), and the mean-value form contains the range."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from workbench.numerics.intervals import Dual, Interval, mean_value_bounds, variables

finite = st.floats(min_value=-1e12, max_value=1e12, allow_nan=False, allow_infinity=False)


def _inside(x: Fraction, iv: Interval) -> bool:
    return Fraction(float(iv.lo)) <= x <= Fraction(float(iv.hi))


@settings(max_examples=300, deadline=None)
@given(finite, finite, finite, finite, st.floats(0, 1), st.floats(0, 1))
def test_sums_and_products_contain_the_exact_result(a, b, c, d, s, t):
    A, B = Interval.of(min(a, b), max(a, b)), Interval.of(min(c, d), max(c, d))
    # exact points inside the operands, as rationals
    x = Fraction(min(a, b)) + Fraction(s) * (Fraction(max(a, b)) - Fraction(min(a, b)))
    y = Fraction(min(c, d)) + Fraction(t) * (Fraction(max(c, d)) - Fraction(min(c, d)))
    assert _inside(x + y, A + B)
    assert _inside(x - y, A - B)
    assert _inside(x * y, A * B)
    assert _inside(x * Fraction(2.5), A * 2.5) and _inside(x * Fraction(-0.1), A * -0.1)


def test_rounding_is_outward_even_where_the_float_result_is_exact_to_the_eye():
    third = Interval.of(1.0) * (1.0 / 3.0)
    assert third.lo < 1.0 / 3.0 < third.hi
    s = Interval.of(0.1) + Interval.of(0.2)
    assert _inside(Fraction(0.1) + Fraction(0.2), s) and s.lo < 0.30000000000000004


def test_an_overflow_or_infinite_operand_gives_the_whole_line():
    big = Interval.of(1e308) * Interval.of(10.0)
    assert big.lo == -np.inf and big.hi == np.inf
    z = Interval.of(0.0) * Interval.of(-np.inf, 1.0)
    assert z.lo == -np.inf and z.hi == np.inf


def test_the_mean_value_form_contains_the_range_of_a_polynomial():
    """f(x, y) = x^3 y - 2 x y^2 + 5 over random boxes: the enclosure contains f at many
    points of each box, and is tighter than the natural extension on small boxes."""
    rng = np.random.default_rng(7)
    c = rng.uniform(-2, 2, (2, 50))
    w = rng.uniform(0, 0.2, (2, 50))
    lo, hi = c - w, c + w
    x, y = variables(lo, hi)
    f = x * x * x * y - 2.0 * (x * y * y) + 5.0
    px, py = (Dual(Interval.of(c[k])) for k in range(2))
    fc = px * px * px * py - 2.0 * (px * py * py) + 5.0
    b = mean_value_bounds(fc.value, f, lo, hi, c)
    pts = lo[:, :, None] + (hi - lo)[:, :, None] * rng.uniform(0, 1, (2, 1, 400))
    vals = pts[0] ** 3 * pts[1] - 2 * pts[0] * pts[1] ** 2 + 5
    assert np.all(vals >= b.lo[:, None] - 1e-12) and np.all(vals <= b.hi[:, None] + 1e-12)
    assert np.all(b.hi - b.lo <= f.value.hi - f.value.lo + 1e-12)
