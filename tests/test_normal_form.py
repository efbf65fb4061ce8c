"""Normal forms: l1 on systems with known answers, invariances, the paper's K."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.bifurcation.maps import bifurcation_map
from workbench.bifurcation.normal_form import first_lyapunov, normal_forms, paper_K, pitchfork_normal_form
from workbench.linear.crossings import find_crossings
from workbench.model.design import load_design
from workbench.model.nonlinear import closed_loop

from conftest import ROOT


def embedded_planar(omega, f2, g2, f3, g3, stable=(-1.0, -2.0)):
    """J, B, C of x' = -w y + f(x, y), y' = w x + g(x, y) with two decoupled stable modes.

    f2 = (f_xx, f_xy, f_yy), f3 = (f_xxx, f_xxy, f_xyy, f_yyy); likewise g.
    """
    J = np.zeros((4, 4))
    J[0, 1], J[1, 0] = -omega, omega
    J[2, 2], J[3, 3] = stable
    B = np.zeros((4, 4, 4))
    C = np.zeros((4, 4, 4, 4))
    for i, (d2, d3) in enumerate(((f2, f3), (g2, g3))):
        B[i, 0, 0], B[i, 1, 1] = d2[0], d2[2]
        B[i, 0, 1] = B[i, 1, 0] = d2[1]
        C[i, 0, 0, 0], C[i, 1, 1, 1] = d3[0], d3[3]
        for idx in ((0, 0, 1), (0, 1, 0), (1, 0, 0)):
            C[(i,) + idx] = d3[1]
        for idx in ((0, 1, 1), (1, 0, 1), (1, 1, 0)):
            C[(i,) + idx] = d3[2]
    return J, B, C


def guckenheimer_holmes(omega, f2, g2, f3, g3):
    fxx, fxy, fyy = f2
    gxx, gxy, gyy = g2
    fxxx, _, fxyy, _ = f3
    _, gxxy, _, gyyy = g3
    return ((fxxx + fxyy + gxxy + gyyy) / 16
            + (fxy * (fxx + fyy) - gxy * (gxx + gyy) - fxx * gxx + fyy * gyy) / (16 * omega))


def test_l1_of_the_cubic_normal_form():
    """z' = i w z + (a + i b)|z|^2 z, z = x + i y: with ||q|| = 1, l1 = 2 a / w."""
    w, a, b = 0.7, -0.3, 0.5
    f3 = (6 * a, -2 * b, 2 * a, -6 * b)  # x (a r^2) - y (b r^2)
    g3 = (6 * b, 2 * a, 2 * b, 6 * a)
    J, B, C = embedded_planar(w, (0, 0, 0), (0, 0, 0), f3, g3)
    l1 = first_lyapunov(J[None], B[None], C[None], np.array([w]))[0][0]
    assert l1 == pytest.approx(2 * a / w, rel=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_l1_with_quadratic_terms_matches_guckenheimer_holmes(seed):
    """A planar system whose quadratic terms matter: l1 = 2 a_GH / w (||q|| = 1)."""
    rng = np.random.default_rng(seed)
    w = rng.uniform(0.2, 2.0)
    f2, g2 = tuple(rng.normal(size=3)), tuple(rng.normal(size=3))
    f3, g3 = tuple(rng.normal(size=4)), tuple(rng.normal(size=4))
    J, B, C = embedded_planar(w, f2, g2, f3, g3)
    l1 = first_lyapunov(J[None], B[None], C[None], np.array([w]))[0][0]
    a = guckenheimer_holmes(w, f2, g2, f3, g3)
    assert l1 == pytest.approx(2 * a / w, rel=1e-10)
    quad_only = guckenheimer_holmes(w, f2, g2, (0,) * 4, (0,) * 4)
    assert abs(quad_only) > 0.01 * abs(a)  # the quadratic terms do matter here


def test_l1_independent_of_eigenvector_phase():
    d = load_design(None, ["T_C=10"])
    cs = find_crossings(d)
    c = [x for x in cs.crossings if x.kind == "hopf"][0]
    J, B, C = closed_loop(d, c.u_ratio, K=cs.K).taylor()
    l1, q, p = first_lyapunov(J[None], B[None], C[None], np.array([c.omega]))
    for phi in (0.3, 1.7, -2.5):
        ph = np.exp(1j * phi)
        l1b = first_lyapunov(J[None], B[None], C[None], np.array([c.omega]), q=q * ph, p=p * ph)[0]
        assert l1b[0] == pytest.approx(l1[0], rel=1e-12)


def test_predicted_amplitude_unchanged_by_state_units():
    """theta in degrees instead of radians: l1 changes (||q|| = 1 is unit-dependent) but
    the predicted cycle in physical units does not."""
    d = load_design(None, ["T_C=10"])
    cs = find_crossings(d)
    c = [x for x in cs.crossings if x.kind == "hopf"][0]
    J, B, C = closed_loop(d, c.u_ratio, K=cs.K).taylor()
    S = np.diag([180 / np.pi, 1.0, 1.0, 1.0])
    Si = np.linalg.inv(S)
    J2 = S @ J @ Si
    B2 = np.einsum("ia,abc,bj,ck->ijk", S, B, Si, Si)
    C2 = np.einsum("ia,abcd,bj,ck,dl->ijkl", S, C, Si, Si, Si)
    mu = 1e-3
    amp = []
    for (Jx, Bx, Cx), back in (((J, B, C), np.eye(4)), ((J2, B2, C2), Si)):
        l1, q, _ = first_lyapunov(Jx[None], Bx[None], Cx[None], np.array([c.omega]))
        R = np.sqrt(-mu / (c.omega * l1[0]))
        amp.append(2 * R * np.abs(back @ q[0]))  # amplitudes in SI units
    assert abs(amp[0][0] / amp[1][0] - 1) < 1e-10
    np.testing.assert_allclose(amp[0], amp[1], rtol=1e-10)


@pytest.mark.parametrize("over", [[], ["z_GB=0.12"], ["alpha=1"], ["U0=0.9"],
                                  ["vehicle=npsauv", "U0=1.5", "z_GB=0.061"]])
def test_paper_K_plus_dropped_quadratic_is_l1(over):
    """The paper's K (eqn 51) is the cubic part of the averaged coefficient; with the
    quadratic average Q it drops, K + Q = omega0 l1 / 4 with T = [Im q, Re q, ...]."""
    d = load_design(None, over)
    bmap = bifurcation_map(d, levels=24)
    from workbench.linear.crossings import gains_for_levels
    from workbench.model.dynamics import reduced_model

    model = reduced_model(d)
    n_agree = n_checked = 0
    for b in bmap.boundaries:
        if b.kind != "hopf":
            continue
        for T, u, w, l1 in zip(b.T_C, b.u_ratio, b.omega, b.l1, strict=True):
            K = gains_for_levels(model, [T])[0]
            J, B, C = closed_loop(d, u, K=K).taylor()
            Kp, Q = paper_K(J, B, C, w, first_lyapunov(J[None], B[None], C[None], np.array([w]))[1][0])
            assert Kp + Q == pytest.approx(w * l1 / 4, rel=1e-6, abs=1e-12 * abs(Kp))
            if abs(Q) < abs(Kp):  # the paper's assumption: quadratic terms negligible
                n_checked += 1
                n_agree += np.sign(Kp) == np.sign(l1)
    assert n_checked > 0 and n_agree == n_checked


def test_where_paper_K_and_l1_can_disagree():
    """K and l1 differ in sign only when the dropped quadratic average outweighs K:
    near a zero of l1 on a boundary (a Bautin point), or with large z_G."""
    d = load_design(None, ["z_GB=0.2", "U0=0.9", "T_C=12"])
    cs, nfs = normal_forms(d)
    for nf in nfs:
        if hasattr(nf, "K_paper"):
            if np.sign(nf.K_paper) != np.sign(nf.l1):
                assert abs(nf.Q_paper) > abs(nf.K_paper)


def test_pitchfork_branch_matches_full_equilibria():
    """The cubic normal form at the reversal speed predicts the secondary equilibria of
    the full model (drag included through e2) near the pitchfork."""
    from scipy.optimize import fsolve

    d = load_design()
    cs = find_crossings(d)
    p = [c for c in cs.crossings if c.kind == "pitchfork"][0]
    nf = pitchfork_normal_form(d, p, cs.K)
    assert nf.criticality in ("supercritical", "subcritical") and abs(nf.a2) < 1e-9 * abs(nf.a3)
    # the branch exists on the side where the level flight is unstable (supercritical)
    side = 1.0 if (nf.a3 < 0) == (p.transversality > 0) else -1.0
    # the null vector has a depth component of order 1e4 m per rad of pitch (the depth
    # gain is small): secondary equilibria lie at large depth offsets
    assert abs(nf.r[3]) > 1e3
    for du in (0.002, 0.005):
        u = p.u_ratio + side * du
        y = float(nf.branch(u, drag=True))
        assert np.isfinite(y) and y > 0
        cl = closed_loop(d, u, K=cs.K)
        x_eq = fsolve(lambda x, cl=cl: cl.rhs(0, x), y * nf.r, xtol=1e-13)
        assert np.max(np.abs(cl.rhs(0, x_eq))) < 1e-10
        assert abs(x_eq[0]) == pytest.approx(y, rel=0.1)
    # on the other side there is no small secondary equilibrium
    assert np.isnan(nf.branch(p.u_ratio - side * 0.005, drag=True))


def test_fast_l1_equals_tensor_l1_on_a_map():
    """hopf_l1_batch (polarized directional jets) against first_lyapunov (full tensors)."""
    from workbench.bifurcation.normal_form import hopf_l1_batch
    from workbench.model.control_law import family_gains
    from workbench.model.dynamics import reduced_model
    from workbench.model.nonlinear import taylor_tensors

    d = load_design(None, ["z_GB=0.06"])
    bmap = bifurcation_map(d, levels=30, l1=False)
    hopf = [b for b in bmap.boundaries if b.kind == "hopf"]
    U = np.concatenate([b.u_ratio for b in hopf]) * d.U0
    T = np.concatenate([b.T_C for b in hopf])
    w = np.concatenate([b.omega for b in hopf])
    K = family_gains(d, T)
    fast = hopf_l1_batch(d, U, K, w)
    J, B, C = taylor_tensors(reduced_model(d), U, K, d.delta_sat)
    ref = first_lyapunov(J, B, C, w)[0]
    np.testing.assert_allclose(fast, ref, rtol=1e-8, atol=1e-14)


def test_jets_of_order_five_give_the_derivatives_of_tanh_and_sin():
    """d^k tanh / dx^k at x = 0.3 for k <= 5 (closed forms from the recursion
    P_(k+1) = (1 - t^2) P_k'), and sin's cycle, from one jet of order 5."""
    from workbench.numerics.jets import Jet, JetOps

    x = 0.3
    t = np.tanh(x)
    exact = [t, 1 - t**2, -2 * t * (1 - t**2), (1 - t**2) * (6 * t**2 - 2),
             (1 - t**2) * (16 * t - 24 * t**3), (1 - t**2) * (120 * t**4 - 120 * t**2 + 16)]
    j = JetOps.tanh(Jet.variable(x, 1.0, order=5))
    fact = [1, 1, 2, 6, 24, 120]
    assert np.allclose(j.c * fact, exact, rtol=1e-13, atol=1e-14)
    s = JetOps.sin(Jet.variable(x, 1.0, order=5))
    assert np.allclose(s.c * fact, [np.sin(x), np.cos(x), -np.sin(x), -np.cos(x), np.sin(x), np.cos(x)], rtol=1e-14)


def test_multilinear_forms_by_polarization_equal_the_symmetric_derivative():
    """D^3 of x0^2 x1 is 2 (a0 b0 c1 + a0 c0 b1 + b0 c0 a1); complex vectors allowed."""
    from workbench.numerics.jets import multilinear

    rng = np.random.default_rng(3)
    a, b, c = (rng.normal(size=2) + 1j * rng.normal(size=2) for _ in range(3))
    out = multilinear(lambda x: [x[0] * x[0] * x[1], x[1] * 0.0], [a, b, c])
    assert out[0] == pytest.approx(2 * (a[0] * b[0] * c[1] + a[0] * c[0] * b[1] + b[0] * c[0] * a[1]), rel=1e-13)


@pytest.mark.parametrize("b2", [0.0, 0.3])
def test_lyapunov_coefficients_of_the_bautin_normal_form(b2):
    """z' = (i omega) z + b2 z|z|^2 - z|z|^4 in Cartesian form.  With x = w q + conj(w q)
    and ||q|| = 1, z = sqrt(2) w, so c1 = 2 b2 and c2 = -4: l1 = 2 b2 / omega and
    l2 = -4 / omega exactly (Kuznetsov's normalization, which l1 here shares)."""
    from workbench.bifurcation.normal_form import lyapunov_coefficients

    w = 1.7

    def f(x):
        X, Y = x
        r = X * X + Y * Y
        g = r * b2 - r * r
        return [X * g - Y * w, X * w + Y * g]

    l1, l2 = lyapunov_coefficients(f, np.array([[0.0, -w], [w, 0.0]]), w)
    assert l1 == pytest.approx(2 * b2 / w, abs=1e-14)
    assert l2 == pytest.approx(-4 / w, rel=1e-12)


BT_NPSAUV_T_C = 9.256449283366859  # workbench map designs/codim2-bt-npsauv.toml (key codim2, BT)


@pytest.mark.parametrize("rel, resolved", [(1e-12, False), (-1e-12, False), (-1e-9, False),
                                           (-1e-7, True), (-1e-5, True), (-1e-3, True)])
def test_a_hopf_point_within_rounding_of_bogdanov_takens_has_no_normal_form_and_no_error(rel, resolved):
    """Issue 20 item 8: explicit gains on the NPS AUV beside its BT point (omega0 ~1e-9
    rad/s) gave a LinAlgError in the normal form.  Where the crossing's omega0 and
    eig(J) disagree (the pair is not resolved) the Hopf point says so and has no l1;
    where they agree, K + Q = omega0 l1 / 4 still holds (docs/conventions.md)."""
    import json

    from workbench.model.control_law import design_gains

    d = load_design(ROOT / "designs" / "codim2-bt-npsauv.toml")
    K = design_gains(d, BT_NPSAUV_T_C * (1 + rel))
    cs, nfs = normal_forms(d, K=K)
    hopf = [n for n in nfs if n.crossing.kind == "hopf" and abs(n.crossing.u_ratio - 0.1522) < 1e-3]
    json.dumps([n.to_dict() for n in nfs], allow_nan=False)
    # within rounding of BT the Hopf root itself may or may not survive, by BLAS
    assert len(hopf) == 1 or (not resolved and not hopf), [n.crossing for n in nfs]
    if not hopf:
        return
    nf = hopf[0]
    assert "Traceback" not in cs.text()
    if resolved:  # omega0 well above rounding: resolved on every BLAS
        assert nf.resolved, nf.text()
        assert nf.K_paper + nf.Q_paper == pytest.approx(nf.omega0 * nf.l1 / 4, rel=1e-6)
    elif not nf.resolved:  # within rounding: which eigenvalues come out depends on the BLAS
        assert nf.crossing.l1 is None and nf.crossing.criticality is None
        assert "Bogdanov-Takens" in nf.text()


def test_criticality_runs_cover_the_curve_with_one_label_each():
    from workbench.bifurcation.normal_form import criticality_label, criticality_runs

    rng = np.random.default_rng(3)
    for _ in range(200):
        l1 = rng.choice([-1.0, 2.0, 0.0, np.nan], size=int(rng.integers(1, 12)))
        runs = criticality_runs(l1)
        assert runs[0][0] == 0 and runs[-1][1] == len(l1) - 1
        for (_, j, _), (i2, _, _) in zip(runs[:-1], runs[1:], strict=True):
            assert i2 == j  # consecutive runs share a point: no gap in the drawn curve
        for i, j, crit in runs:
            for k in range(i + 1 if j > i else i, j + 1):
                assert criticality_label(l1[k] if np.isfinite(l1[k]) else None) == crit
