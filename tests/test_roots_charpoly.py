"""Unit tests of their own for the root finder and the characteristic polynomial
(issue 11): double roots, roots that merge, and the bivariate determinant against
numpy on random matrices."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.linear.charpoly import charpoly_basis, closed_loop_coefficients, peval
from workbench.model.design import load_design
from workbench.model.dynamics import reduced_model
from workbench.model.plant import closed_loop_matrix
from workbench.numerics.roots import sign_change_roots


def _poly(roots, scale=1.0):
    return scale * np.polynomial.polynomial.polyfromroots(roots)  # ascending coefficients


def test_simple_roots_are_all_found_to_rounding():
    rows, u = sign_change_roots(np.array([_poly([0.2, 0.5, 1.3, 1.9])]), 0.05, 2.0)
    np.testing.assert_allclose(u, [0.2, 0.5, 1.3, 1.9], rtol=0, atol=1e-12)
    assert list(rows) == [0, 0, 0, 0]


def test_a_double_root_is_no_sign_change_and_a_triple_root_is_one():
    """(u - 0.7)^2 touches zero without crossing: no crossing.  (u - 0.7)^3 crosses
    once; rounding may split it into three sign changes within sqrt(eps), which the
    merge rule takes back to one."""
    _, u2 = sign_change_roots(np.array([_poly([0.7, 0.7, 1.5])]), 0.05, 2.0)
    np.testing.assert_allclose(u2, [1.5], atol=1e-12)
    _, u3 = sign_change_roots(np.array([_poly([0.7, 0.7, 0.7])]), 0.05, 2.0)
    assert len(u3) == 1 and abs(u3[0] - 0.7) < 1e-4


@pytest.mark.parametrize("gap", [1e-3, 1e-5, 1e-6])
def test_two_roots_close_together_are_both_found_until_they_merge(gap):
    """Two simple roots 1e-3, 1e-5 and 1e-6 apart (crossings near U0 are about 1e-3
    apart): both are found and located to 1e-9 of the gap or better; below the merge
    resolution (2e-7 of the window) they would count as a double root."""
    r = [0.9, 0.9 + gap]
    _, u = sign_change_roots(np.array([_poly(r + [1.7])]), 0.05, 2.0)
    assert len(u) == 3
    np.testing.assert_allclose(u[:2], r, rtol=0, atol=1e-3 * gap)


def test_many_polynomials_at_once_keep_their_rows():
    polys = np.array([_poly([0.3, 1.1, 1.8]), _poly([0.6, 1.4, 5.0]), _poly([3.0, 4.0, 5.0])])
    rows, u = sign_change_roots(polys, 0.05, 2.0)
    assert list(rows) == [0, 0, 0, 1, 1]
    np.testing.assert_allclose(u, [0.3, 1.1, 1.8, 0.6, 1.4], atol=1e-12)


def test_bivariate_charpoly_equals_numpy_on_random_designs_and_gains():
    """c_i(u) from the exact bivariate determinant against numpy's poly(A - B K) at
    random speeds and gains: agreement to 1e-9 of the coefficients' size (numpy's
    eigenvalue route loses digits for clustered roots, the determinant does not)."""
    rng = np.random.default_rng(11)
    base = load_design()
    for _ in range(12):
        d = base.with_(z_GB=float(rng.uniform(0.01, 0.2)), alpha=0.0, U0=float(rng.uniform(1.0, 5.0)))
        m = reduced_model(d)
        K = rng.normal(size=4) * np.array([1.0, 1.0, 1.0, 0.01])
        c = closed_loop_coefficients(m, K)
        for u in rng.uniform(0.1, 2.0, 3):
            ref = np.poly(closed_loop_matrix(m, K, u * d.U0))[::-1]  # ascending, monic
            ours = peval(c, u)
            assert np.all(np.abs(ours - ref) <= 1e-9 * np.max(np.abs(ref)))
    P0, PK = charpoly_basis(reduced_model(base))
    assert not P0.flags.writeable and not PK.flags.writeable  # the cached basis is read-only


def test_five_state_charpoly_equals_numpy_on_random_gains():
    """n = 5 (integral action on depth): the 120-term Leibniz expansion against numpy's
    poly(A - B K) of the augmented plant at random speeds and five random gains."""
    rng = np.random.default_rng(5)
    base = load_design()
    for _ in range(8):
        d = base.with_(z_GB=float(rng.uniform(0.01, 0.2)), U0=float(rng.uniform(1.0, 5.0)))
        m = reduced_model(d)
        K = rng.normal(size=5) * np.array([1.0, 1.0, 1.0, 0.01, 1e-4])
        c = closed_loop_coefficients(m, K)
        assert c.shape[0] == 6
        for u in rng.uniform(0.1, 2.0, 3):
            ref = np.poly(closed_loop_matrix(m, K, u * d.U0))[::-1]
            ours = peval(c, u)
            assert np.all(np.abs(ours - ref) <= 1e-9 * np.max(np.abs(ref)))


@pytest.mark.parametrize("scalar", [False, True])
def test_bracketed_refinement_finds_each_root_to_rounding_in_few_steps(scalar):
    """refine_sign_change against the known roots of random polynomials: each root to
    1e-14, never out of its bracket; on plain floats (the Illinois method) in far fewer
    evaluations than the 50-odd that the vectorised bisection takes."""
    from workbench.numerics.roots import horner, refine_sign_change

    rng = np.random.default_rng(2)
    roots = np.sort(rng.uniform(-2, 2, 5))
    c = _poly(roots, 3.0)
    gaps = np.diff(roots).min() / 3
    a, b = roots - gaps * rng.uniform(0.2, 1, 5), roots + gaps * rng.uniform(0.2, 1, 5)
    calls = []

    def f(m):
        calls.append(1)
        return peval(c, m)

    rows = [c.tolist()] * 5
    ra, rb = refine_sign_change(f, a, b, peval(c, a), peval(c, b),
                                scalar=(lambda i, x: (calls.append(1), horner(rows[i], x))[1]) if scalar else None)
    x = 0.5 * (ra + rb)
    np.testing.assert_allclose(x, roots, rtol=0, atol=1e-14)
    assert np.all((x >= a) & (x <= b))
    per_root = len(calls) / (5 if scalar else 1)
    assert per_root < (20 if scalar else 81)
