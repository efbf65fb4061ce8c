"""Normal-form coefficients at BT, ZH and HH points (issue 24, item 5).

Each formula is checked on a system whose normal form is known by construction
(Kuznetsov, Elements of Applied Bifurcation Theory, 3rd ed., Sec. 8.7), seen through a
random rotation of the state so that no coordinate is special; the double-Hopf
coefficients are cross-checked on the model against the first Lyapunov coefficients of
the two Hopf curves through the point, computed by the map's own code.  The model's BT
and ZH points have a structural zero (the zero eigenvalue is the pitchfork's), which the
report states instead of a generic unfolding.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from workbench.bifurcation.unfolding import bt_coefficients, hh_coefficients, model_unfolding, zh_coefficients


def _rotation(n: int, seed: int) -> np.ndarray:
    Q, _ = np.linalg.qr(np.random.default_rng(seed).standard_normal((n, n)))
    return Q


def _rotated(g, Q):
    """f(x) = Q^T g(Q x) on lists of jets (or floats)."""
    n = Q.shape[0]

    def f(x):
        y = [sum(Q[i, j] * x[j] for j in range(n)) for i in range(n)]
        gy = g(y)
        return [sum(Q[j, i] * gy[j] for j in range(n)) for i in range(n)]

    return f


def _jacobian(f, n: int) -> np.ndarray:
    from workbench.numerics.jets import multilinear

    return np.real(np.stack([multilinear(f, [np.eye(n)[k]]) for k in range(n)], axis=1))


def test_bt_coefficients_of_a_rotated_normal_form_kuznetsov_8_7():
    a, b = 0.7, -1.3

    def g(x):  # w0' = w1, w1' = a w0^2 + b w0 w1, a stable mode driven by w0^2
        return [x[1], a * x[0] * x[0] + b * x[0] * x[1], -2.0 * x[2] + x[0] * x[0]]

    f = _rotated(g, _rotation(3, 1))
    unf = bt_coefficients(f, _jacobian(f, 3))
    # ||q0|| = 1 and q0 . q1 = 0 hold in the rotated frame too; q0 = +-e0 flips both signs
    assert abs(unf.coefficients["a"]) == pytest.approx(a, rel=1e-10)
    assert unf.coefficients["b"] * np.sign(unf.coefficients["a"]) == pytest.approx(b, rel=1e-10)
    assert unf.generic and unf.case == "ab < 0"


def test_bt_with_no_quadratic_term_in_the_zero_direction_is_not_generic():
    def g(x):  # a = 0: the only quadratic term involves w1
        return [x[1], 0.5 * x[0] * x[1] + x[1] * x[1], -x[2]]

    f = _rotated(g, _rotation(3, 2))
    unf = bt_coefficients(f, _jacobian(f, 3))
    assert not unf.generic and unf.coefficients["a"] == 0.0
    assert abs(unf.coefficients["b"]) == pytest.approx(0.5, rel=1e-10)
    assert "a = 0" in unf.note


def test_zh_coefficients_of_a_rotated_normal_form_kuznetsov_8_7():
    G, C, A, omega = -0.8, 0.45, 0.3 - 0.2j, 1.7

    def g(x):  # xi' = G/2 xi^2 + C |z|^2, z' = i omega z + A xi z, z = x1 + i x2
        xi, u, v = x[0], x[1], x[2]
        return [0.5 * G * xi * xi + C * (u * u + v * v),
                -omega * v + A.real * xi * u - A.imag * xi * v,
                omega * u + A.imag * xi * u + A.real * xi * v,
                -3.0 * x[3] + u * v]

    f = _rotated(g, _rotation(4, 3))
    unf = zh_coefficients(f, _jacobian(f, 4), omega)
    c = unf.coefficients
    # unit q1 = (1, -i)/sqrt 2 makes z = sqrt 2 w1, so |z|^2 = 2 |w1|^2: g011 = 2 C
    assert abs(c["g200"]) == pytest.approx(abs(G), rel=1e-10)
    assert c["g011"] * np.sign(c["g200"]) * np.sign(G) == pytest.approx(2 * C, rel=1e-10)
    assert c["g110"] * np.sign(c["g200"]) * np.sign(G) == pytest.approx(A.real, rel=1e-10)
    assert unf.generic and unf.case == "s = -1"


def _pitchfork_hopf_system(a, e, gamma, c, kappa, omega):
    """x' = mu1 x + a x^3 + e |z|^2,  z' = (i omega + mu2 + gamma x + c x^2) z + kappa x y,
    y' = -y + x Re z (z = u + i v): a zero-Hopf point on a curve of pitchforks (x = 0 stays
    an equilibrium, no x^2 term), with a stable mode y that the pair drives and feeds
    back.  Returned at mu = 0 (on jets) and at any mu (on floats)."""

    def g(x, mu1=0.0, mu2=0.0):
        xi, u, v, y = x
        grow = mu2 + gamma * xi + c * xi * xi
        return [mu1 * xi + a * xi * xi * xi + e * (u * u + v * v),
                grow * u - omega * v + kappa * xi * y,
                omega * u + grow * v,
                -y + xi * u]

    return g


def test_zh_on_a_pitchfork_cubic_coefficients_of_a_rotated_normal_form():
    """With q1 = (1, -i)/sqrt 2 in (u, v): g300 = 6 a, g011 = 2 e, g110 = gamma and, the
    pair driving y = x u / (1 + i omega) on the centre manifold, g210 = 2 c + kappa / (1 +
    i omega) (the h110 term).  Exact by construction."""
    a, e, gamma, c, kappa, omega = -0.7, 0.4, 0.25, -0.9, 1.3, 1.6
    g = _pitchfork_hopf_system(a, e, gamma, c, kappa, omega)
    f = _rotated(g, _rotation(4, 5))
    unf = zh_coefficients(f, _jacobian(f, 4), omega)
    co = unf.coefficients
    sign = np.sign(co["g110"]) * np.sign(gamma)  # q0 = -e_x flips g110 alone
    assert not unf.generic and co["g200"] == 0.0 and "secondary equilibria" in unf.note
    assert co["g300"] == pytest.approx(6 * a, rel=1e-9)
    assert co["g011"] * sign == pytest.approx(2 * e, rel=1e-9)
    assert co["g110"] * sign == pytest.approx(gamma, rel=1e-9)
    g210 = 2 * c + kappa / (1 + 1j * omega)
    assert co["g210"] == pytest.approx(g210.real, rel=1e-9)
    assert co["g210_imag"] == pytest.approx(g210.imag, rel=1e-9)
    assert co["secondary_hopf_slope"] == pytest.approx(3 * g210.real / (6 * a), rel=1e-9)
    json.dumps(unf.to_dict(), allow_nan=False)


def test_zh_on_a_pitchfork_predicts_the_secondary_equilibria_hopf_condition():
    """The prediction itself, against eigenvalues: at the secondary equilibrium x^2 =
    -mu1 / a (mu1 > 0, a < 0) of the system above, the pair's real part is mu2 + Re g110 x
    + Re g210 x^2 / 2 to O(x^3): the remainder over x^3 stays bounded as x -> 0 (computed
    from the eigenvalues of the Jacobian there, not from the formula)."""
    a, e, gamma, c, kappa, omega = -0.7, 0.4, 0.25, -0.9, 1.3, 1.6
    g = _pitchfork_hopf_system(a, e, gamma, c, kappa, omega)
    f = _rotated(g, _rotation(4, 5))
    co = zh_coefficients(f, _jacobian(f, 4), omega).coefficients
    sign = np.sign(co["g110"]) * np.sign(gamma)
    mu2 = 0.0
    rest = []
    for xs in (0.1, 0.03, 0.01, 0.003):
        mu1 = -a * xs * xs
        at = g([xs, 0.0, 0.0, 0.0], mu1, mu2)  # zero: the secondary equilibrium

        def shifted(x, xs=xs, mu1=mu1, at=at):
            return [gi - g0 for gi, g0 in zip(g([x[0] + xs] + list(x[1:]), mu1, mu2), at, strict=True)]

        J = _jacobian(shifted, 4)
        lam = np.linalg.eigvals(J)
        re = lam[np.argmin(np.abs(lam.imag - omega))].real
        predicted = mu2 + co["g110"] * sign * xs + 0.5 * co["g210"] * xs * xs
        rest.append(abs(re - predicted) / xs**3)
    # the remainder's x^3 coefficient is about 0.02; without the h110 term the error would
    # be kappa x^2 / (2 (1 + omega^2)), 60 x^3 at x = 0.003
    assert max(rest) < 0.1


def test_hh_coefficients_of_a_rotated_normal_form_with_a_centre_manifold_term():
    """z_k' = i w_k z_k + z_k (c_k1 |z1|^2 + c_k2 |z2|^2), and z1 also driven by a
    stable mode s' = -lam s + |z1|^2 through k z1 s: on the centre manifold s = |z1|^2 /
    lam, so with z = sqrt 2 w the normal form has p11 = 2 c11 + 2 k / lam, p12 = 2 c12,
    p21 = 2 c21, p22 = 2 c22."""
    w1, w2 = 1.0, 2.3
    c11, c12, c21, c22 = -0.5, 0.8, -1.1, -0.25
    k, lam = 0.6, 1.5

    def g(x):
        x1, y1, x2, y2, s = x
        r1, r2 = x1 * x1 + y1 * y1, x2 * x2 + y2 * y2
        a1 = c11 * r1 + c12 * r2 + k * s
        a2 = c21 * r1 + c22 * r2
        return [-w1 * y1 + a1 * x1, w1 * x1 + a1 * y1, -w2 * y2 + a2 * x2, w2 * x2 + a2 * y2, -lam * s + r1]

    f = _rotated(g, _rotation(5, 4))
    unf = hh_coefficients(f, _jacobian(f, 5), w1, w2)
    c = unf.coefficients
    assert c["p11"] == pytest.approx(2 * c11 + 2 * k / lam, rel=1e-10)
    assert c["p12"] == pytest.approx(2 * c12, rel=1e-10)
    assert c["p21"] == pytest.approx(2 * c21, rel=1e-10)
    assert c["p22"] == pytest.approx(2 * c22, rel=1e-10)
    assert c["theta"] == pytest.approx(c12 / c22, rel=1e-10)
    assert c["delta"] == pytest.approx(c21 / (c11 + k / lam), rel=1e-10)
    assert unf.case == "simple"


def _point(path: str, kind: str):
    from workbench.bifurcation.codim2 import equilibrium_codim2_points
    from workbench.bifurcation.maps import bifurcation_map
    from workbench.model.design import load_design

    d = load_design(path)
    pts = [p for p in equilibrium_codim2_points(d, bifurcation_map(d, l1=False)) if p.kind == kind]
    assert pts, f"no {kind} point in {path}'s window"
    return d, pts[0]


def test_model_hh_coefficients_equal_the_two_hopf_curves_first_lyapunov_coefficients():
    """p11 / omega1 and p22 / omega2 are l1 of the two Hopf curves through the HH point
    (designs/codim2-hh-suboff.toml), which the map computes by its own code (the batched
    polarization of hopf_l1_batch): the two agree to rounding."""
    from workbench.bifurcation.lyapunov import hopf_l1_batch
    from workbench.model.family import family_gains_at

    d, p = _point("designs/codim2-hh-suboff.toml", "HH")
    unf = model_unfolding(d, "HH", p.u_ratio, p.T_C, p.omega, p.omega2)
    K = family_gains_at(d, [p.T_C, p.T_C], [p.u_ratio, p.u_ratio])
    l1 = hopf_l1_batch(d, [p.u_ratio * d.U0] * 2, K, [p.omega, p.omega2])
    assert unf.coefficients["p11"] / p.omega == pytest.approx(l1[0], rel=1e-6)
    assert unf.coefficients["p22"] / p.omega2 == pytest.approx(l1[1], rel=1e-6)
    assert unf.case in ("simple", "difficult") and len(unf.torus_directions) == 2
    json.dumps(unf.to_dict(), allow_nan=False)


@pytest.mark.parametrize("path, kind", [("designs/codim2-bt-npsauv.toml", "BT"),
                                        ("designs/codim2-zh-suboff-slow.toml", "ZH")])
def test_model_bt_and_zh_points_lie_on_the_pitchfork_and_are_not_generic(path, kind):
    """The zero eigenvector at the model's BT and ZH points has no pitch rate (it is the
    pitchfork's), and every quadratic term of the model holds the pitch rate: a = 0 and
    g200 = 0 exactly, so the generic unfoldings (and the BT homoclinic curve) do not
    apply, and the report says so."""
    d, p = _point(path, kind)
    unf = model_unfolding(d, kind, p.u_ratio, p.T_C, p.omega)
    assert not unf.generic and "pitchfork" in unf.note
    assert unf.coefficients["a" if kind == "BT" else "g200"] == 0.0
    json.dumps(unf.to_dict(), allow_nan=False)


def test_hh_torus_direction_is_the_tangent_of_the_continued_torus_curve_coupled_oscillators():
    """Two coupled Hopf oscillators (``numerics.textbook.CoupledOscillators``) have a double
    Hopf point at mu = nu = 0 and an exact torus curve nu = b mu + c mu^2 (mu > 0, where the
    first cycle exists).  The normal form at the point (p11 = -2, p21 = -2 b, so delta = b)
    predicts its direction; the torus points that ``fold_at`` corrects at small mu leave
    that line quadratically, by c mu^2: the prediction is the continued curve's tangent."""
    from workbench.bifurcation.unfolding import _torus_directions
    from workbench.numerics.collocation import Mesh
    from workbench.numerics.fold_continuation import fold_at
    from workbench.numerics.textbook import CoupledOscillators

    F = CoupledOscillators(b=0.7, c=-1.0, d=0.1)

    def g(x):  # the same field at nu = mu = 0, on jets
        x1, y1, x2, y2 = x
        r1, r2 = x1 * x1 + y1 * y1, x2 * x2 + y2 * y2
        a = -F.b * r1 - F.c * r1 * r1
        w = F.d * r1 + F.w2
        return [-F.w1 * y1 - r1 * x1, F.w1 * x1 - r1 * y1, a * x2 - w * y2 - r2 * x2, w * x2 + a * y2 - r2 * y2]

    J = F.jac(np.zeros((4, 1)), (0.0, 0.0))[0]
    unf = hh_coefficients(g, J, F.w1, F.w2)
    c = unf.coefficients
    assert (c["p11"], c["p12"], c["p21"], c["p22"]) == pytest.approx((-2.0, 0.0, -2 * F.b, -2.0), abs=1e-12)
    assert unf.case == "simple" and c["delta"] == pytest.approx(F.b, rel=1e-12)

    def mu_of(x):  # the real parts of the two pairs at (p1, p2) = (nu, mu)
        lam = np.linalg.eigvals(F.jac(np.zeros((4, 1)), x)[0])
        return [float(lam[np.argmin(np.abs(lam - 1j * w))].real) for w in (F.w1, F.w2)]

    d_nu, d_mu = _torus_directions(mu_of, np.zeros(2), unf, np.array([1e-6, 1e-6]))[0]
    assert d_mu > 0 and d_nu / d_mu == pytest.approx(F.b, rel=1e-8)
    for mu in (0.04, 0.02, 0.01):
        pt = fold_at(F, F.cycle(mu, F.b * mu, Mesh.uniform(20, 4)), mu, mu, scale=np.ones(4), condition="torus")
        off = pt.orbit.p - d_nu / d_mu * mu  # the continued curve against the predicted line
        assert off / mu**2 == pytest.approx(F.c, rel=1e-5)


def test_bt_cubic_coefficient_where_a_vanishes_of_a_rotated_normal_form():
    """w0' = w1, w1' = b w0 w1 + c w0^3 + e w0 x2, x2' = -2 x2 + w0^2: a = 0, and on the
    centre manifold x2 = w0^2 / 2 + ..., so the coefficient of w0^3 is c + e / 2 (the
    h20 term).  Its sign does not depend on q0's (q0 -> -q0 flips b, not c)."""
    b, c, e = 0.4, -0.9, 0.6

    def g(x):
        return [x[1], b * x[0] * x[1] + c * x[0] ** 3 + e * x[0] * x[2], -2.0 * x[2] + x[0] * x[0]]

    f = _rotated(g, _rotation(3, 5))
    unf = bt_coefficients(f, _jacobian(f, 3))
    assert not unf.generic and unf.coefficients["a"] == 0.0
    assert abs(unf.coefficients["b"]) == pytest.approx(b, rel=1e-10)
    assert unf.coefficients["c"] == pytest.approx(c + e / 2, rel=1e-10)
    assert "c = " in unf.text()


def test_the_npsauv_bt_cubic_coefficient_predicts_its_secondary_equilibria_only_very_near_it():
    """The model's BT point (a = 0): at T_C' = T_BT (1 - rel) the secondary equilibrium
    of depth offset 0.1 mm has w0^2 = -beta1 / c (beta1 = <p1, J q0> of level flight at
    its speed) to 3 % for |rel| <= 1e-7 and to 11 % at 1e-6; at 1e-5 it is off by a
    factor of 3: the nearly semisimple double zero (||q1|| ~ 1e6) confines the unfolding
    to a relative T_C' of about 1e-6.  (At z = 1e-4 m the speed offset is ~1e-14, some
    hundreds of ulps of U/U0: the ratio's floor is about 2 %.)"""
    from workbench.bifurcation.maps import bifurcation_map
    from workbench.bifurcation.secondary_scan import _bt_prediction
    from workbench.model.design import load_design

    d = load_design("designs/codim2-bt-npsauv.toml")
    (bt,) = [p for p in bifurcation_map(d, codim2=True).codim2 if p.kind == "BT"]
    assert bt.unfolding.coefficients["c"] < 0
    for rel in (1e-7, -1e-7):
        assert _bt_prediction(d, bt, rel) == pytest.approx(1.0, abs=0.03)
    for rel in (1e-6, -1e-6):
        assert _bt_prediction(d, bt, rel) == pytest.approx(1.0, abs=0.11)
    assert abs(_bt_prediction(d, bt, 1e-5) - 1.0) > 0.5
