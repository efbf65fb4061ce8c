"""Normal-form coefficients at the codimension-2 points of equilibria: Bogdanov-Takens
(BT), zero-Hopf (ZH) and double Hopf (HH) (issue 24, item 5).

The formulas are Kuznetsov's (1999, "Numerical normalization techniques for all codim 2
bifurcations of equilibria in ODE's", SIAM J. Numer. Anal. 36; Elements of Applied
Bifurcation Theory, 3rd ed., Sec. 8.7), with the multilinear forms B and C of the
right-hand side taken from Taylor jets (:func:`workbench.numerics.jets.multilinear`) and
<p, q> = conj(p)^T q.

BT: A q0 = 0, A q1 = q0, A^T p1 = 0, A^T p0 = p1, <p0, q0> = <p1, q1> = 1,
<p0, q1> = <p1, q0> = 0, ||q0|| = 1 and q0 . q1 = 0 (MatCont's choice).  The normal form
w0' = w1, w1' = a w0^2 + b w0 w1 + ... has

    a = 1/2 <p1, B(q0, q0)>,   b = <p0, B(q0, q0)> + <p1, B(q0, q1)>     (eqn 8.56).

ZH: A q0 = 0, A q1 = i omega q1 (||q0|| = ||q1|| = 1), the adjoint vectors normalised to
<p, q> = 1.  The normal form w0' = 1/2 g200 w0^2 + g011 |w1|^2 + ...,
w1' = i omega w1 + g110 w0 w1 + ... has

    g200 = <p0, B(q0, q0)>,  g011 = <p0, B(q1, conj q1)>,  g110 = <p1, B(q0, q1)>.

HH: A q_k = i omega_k q_k (k = 1, 2), <p_k, q_k> = 1.  With the quadratic terms of the
centre manifold h_jklm (solved from (i(j - k) omega1 + i(l - m) omega2 - A) h = B(., .)),
the cubic coefficients are

    g2100 = 1/2 <p1, C(q1, q1, conj q1) + B(h2000, conj q1) + 2 B(h1100, q1)>,
    g1011 = <p1, C(q1, q2, conj q2) + B(h1010, conj q2) + B(h1001, q2) + B(h0011, q1)>,
    g1110 = <p2, C(q1, conj q1, q2) + B(h1100, q2) + B(h1010, conj q1) + B(h0110, q1)>,
    g0021 = 1/2 <p2, C(q2, q2, conj q2) + B(h0020, conj q2) + 2 B(h0011, q2)>,

and the amplitudes of the two oscillations obey

    r1' = r1 (mu1 + p11 r1^2 + p12 r2^2),   r2' = r2 (mu2 + p21 r1^2 + p22 r2^2),

with p11 = Re g2100, p12 = Re g1011, p21 = Re g1110, p22 = Re g0021 and mu_k the real
parts of the two critical pairs.  p11 / omega1 is the first Lyapunov coefficient of the
omega1 Hopf curve (same normalization as :func:`.lyapunov.first_lyapunov`).  The case is
"simple" where p11 p22 > 0 and "difficult" where p11 p22 < 0; theta = p12 / p22 and
delta = p21 / p11 place the curves of tori: the cycle of the first pair (r1^2 = -mu1 /
p11) has a Neimark-Sacker bifurcation on mu2 = delta mu1, the second's on mu1 = theta mu2.

The model's own structure.  The zero eigenvalue of the model's BT and ZH points is that
of its real crossing, which level flight survives (the pitchfork P): its eigenvector has
no pitch rate, and the model's only quadratic terms hold the pitch rate, so B(q0, q0) = 0
and a = 0 (BT) and g200 = 0 (ZH) exactly.  The generic BT and ZH unfoldings, which need
a != 0 and g200 != 0 (a saddle-node of equilibria), do not apply: these are BT and ZH
points on a curve of pitchforks, whose unfolding needs the cubic terms.  The functions
report the quadratic coefficients and say so (``generic`` False); they predict no
homoclinic curve there.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from workbench.model.design import Design
from workbench.model.dynamics import reduced_model
from workbench.model.family import family_gains_at
from workbench.model.plant import closed_loop_matrix

__all__ = ["Unfolding", "bt_coefficients", "jordan_chain", "zh_coefficients", "hh_coefficients", "model_unfolding"]

#: a quadratic coefficient below this fraction of the scale of B is structurally zero
STRUCTURAL_ZERO = 1e-8


@dataclass(frozen=True)
class Unfolding:
    """The normal-form coefficients at one codimension-2 point.

    Attributes
    ----------
    kind : str
        "BT", "ZH" or "HH".
    coefficients : dict
        BT: a, b, c (real); ZH: g200, g110 and g011 (real parts of complex ones with their
        imaginary parts as ``*_imag``); HH: p11, p12, p21, p22, theta, delta and the
        complex g's imaginary parts.
    generic : bool
        Whether the generic unfolding of the kind applies (BT: a b != 0; ZH: g200 != 0;
        HH: p11 p22 != 0).
    case : str
        HH: "simple" or "difficult"; BT: the sign of a b; ZH: the structural zero, or
        Kuznetsov's s = sign(g200 g011); "" where undecided.
    note : str
        Why a generic unfolding does not apply, or "".
    torus_directions : tuple
        HH: for each of the two cycles, the unit direction (d U/U0, d T_C') of its torus
        curve leaving the point, on the side where that cycle exists; empty otherwise.
    """

    kind: str
    coefficients: dict = field(default_factory=dict)
    generic: bool = True
    case: str = ""
    note: str = ""
    torus_directions: tuple = ()

    def to_dict(self) -> dict:
        out = {"kind": self.kind, "generic": self.generic, "case": self.case, "note": self.note,
               "coefficients": {k: float(v) if np.isfinite(v) else None for k, v in self.coefficients.items()}}
        if self.torus_directions:
            out["torus_directions"] = [[float(a), float(b)] for a, b in self.torus_directions]
        return out

    def text(self) -> str:
        c = ", ".join(f"{k} = {v:.6g}" for k, v in self.coefficients.items() if not k.endswith("_imag"))
        tail = f" ({self.case})" if self.case else ""
        return f"{self.kind} normal form{tail}: {c}" + (f"; {self.note}" if self.note else "")


def _forms(f):
    from workbench.numerics.jets import multilinear

    return lambda *v: multilinear(f, v)


def _scale(M, vectors) -> float:
    """A size of the quadratic terms on the critical vectors, to tell a structural zero."""
    sizes = [np.linalg.norm(M(a, b)) for a in vectors for b in vectors]
    return max(sizes) if sizes else 0.0


def _eigvec(A: np.ndarray, lam: complex) -> np.ndarray:
    """The unit eigenvector of A for the eigenvalue nearest lam (largest entry real)."""
    w, V = np.linalg.eig(A)
    v = V[:, int(np.argmin(np.abs(w - lam)))]
    k = int(np.argmax(np.abs(v)))
    return v * (np.abs(v[k]) / v[k]) / np.linalg.norm(v)


def _adjoint(A: np.ndarray, lam: complex, q: np.ndarray) -> np.ndarray:
    """p with A^T p = conj(lam) p and <p, q> = conj(p)^T q = 1."""
    p = _eigvec(A.T, np.conj(lam))
    return p / np.conj(np.vdot(p, q))


def jordan_chain(A: np.ndarray) -> tuple:
    """The Jordan chain of a double zero eigenvalue (one block) and its adjoint.

    Parameters
    ----------
    A : numpy.ndarray, shape (n, n)
        The Jacobian at a BT point (1/s).

    Returns
    -------
    (q0, q1, p0, p1) : numpy.ndarray, each shape (n,)
        A q0 = 0, A q1 = q0, A^T p1 = 0, A^T p0 = p1, with ||q0|| = 1, q0 . q1 = 0,
        <p0, q0> = <p1, q1> = 1 and <p0, q1> = 0.
    """
    _, _, Vt = np.linalg.svd(A)
    q0 = Vt[-1]
    q1 = np.linalg.lstsq(A, q0, rcond=None)[0]
    q1 = q1 - (q1 @ q0) * q0
    _, _, Wt = np.linalg.svd(A.T)
    p1 = Wt[-1]
    p1 = p1 / (p1 @ q1)
    p0 = np.linalg.lstsq(A.T, p1, rcond=None)[0]
    p0 = p0 - (p0 @ q1) * p1
    p0 = p0 / (p0 @ q0)
    return q0, q1, p0, p1


def bt_coefficients(f, J) -> Unfolding:
    """a, b and c of the Bogdanov-Takens normal form w0' = w1, w1' = a w0^2 + b w0 w1 +
    c w0^3.

    c = <p1, C(q0, q0, q0)> / 6 + <p1, B(q0, h20)> / 2 with A h20 = 2 a q1 - B(q0, q0)
    (h20 orthogonal to q0; the order-3 homological equation's w0^3 term projected on p1).
    It is the coefficient that matters where a = 0, as at the model's BT points on the
    pitchfork: there the secondary equilibria w0^2 = -beta1 / c leave the point (beta1 =
    <p1, J q0> at nearby parameters), and c does not depend on the choice of h20's
    component along q0, since B(q0, q0) = 0 there.

    Parameters
    ----------
    f : callable
        The smooth right-hand side on a list of n jets, with f(0) = 0
        (:func:`workbench.numerics.jets.multilinear`).
    J : array_like, shape (n, n)
        Its Jacobian at 0, with a double zero eigenvalue (one Jordan block).

    Returns
    -------
    Unfolding
        ``coefficients`` {"a", "b", "c"} (1/s^2, 1/s and 1/s^2, scaled by ||q0|| = 1);
        ``generic`` False where a or b is zero to rounding (``note`` says which).
    """
    A = np.asarray(J, dtype=float)
    q0, q1, p0, p1 = jordan_chain(A)
    M = _forms(f)
    B00, B01 = np.real(M(q0, q0)), np.real(M(q0, q1))
    a = 0.5 * float(p1 @ B00)
    b = float(p0 @ B00 + p1 @ B01)
    h20 = np.linalg.lstsq(A, 2 * a * q1 - B00, rcond=None)[0]
    h20 = h20 - (h20 @ q0) * q0
    c = float(p1 @ np.real(M(q0, q0, q0))) / 6 + 0.5 * float(p1 @ np.real(M(q0, h20)))
    # each coefficient against its own scale: B at unit vectors, times the adjoint vectors
    s2 = _scale(M, [q0, q1 / max(np.linalg.norm(q1), 1e-300)])
    zero_a = abs(a) <= STRUCTURAL_ZERO * np.linalg.norm(p1) * s2
    zero_b = abs(b) <= STRUCTURAL_ZERO * (np.linalg.norm(p0) + np.linalg.norm(p1) * np.linalg.norm(q1)) * s2
    notes = []
    if zero_a:
        notes.append("a = 0: B(q0, q0) vanishes (the zero eigenvalue is a pitchfork's, not a fold's), "
                     "so the generic BT unfolding and its homoclinic curve do not apply")
    if zero_b:
        notes.append("b = 0: a degenerate BT point")
    return Unfolding(kind="BT", coefficients={"a": 0.0 if zero_a else a, "b": b, "c": c},
                     generic=not (zero_a or zero_b),
                     case="" if (zero_a or zero_b) else ("ab > 0" if a * b > 0 else "ab < 0"),
                     note="; ".join(notes))


def zh_coefficients(f, J, omega: float) -> Unfolding:
    """g200, g011 and g110 of the zero-Hopf normal form.

    Parameters
    ----------
    f : callable
        The smooth right-hand side on a list of n jets, with f(0) = 0.
    J : array_like, shape (n, n)
        Its Jacobian at 0, with a simple zero and a simple pair +-i omega.
    omega : float
        The Hopf frequency (rad/s).

    Returns
    -------
    Unfolding
        ``coefficients`` {"g200", "g011", "g110", "g110_imag"} (1/s per unit of the
        states along the unit vectors); where g200 is a structural zero also
        {"g300", "g210", "g210_imag", "secondary_hopf_slope"} (:func:`_pitchfork_hopf`);
        ``case`` "s = +1" or "s = -1" (Kuznetsov's s = sign(g200 g011)) where generic.
    """
    A = np.asarray(J, dtype=float)
    q0 = np.real(_eigvec(A, 0.0))
    q1 = _eigvec(A, 1j * omega)
    p0 = np.real(_adjoint(A, 0.0, q0))
    p1 = _adjoint(A, 1j * omega, q1)
    M = _forms(f)
    g200 = float(np.real(np.vdot(p0, M(q0, q0))))
    g011 = float(np.real(np.vdot(p0, M(q1, np.conj(q1)))))
    g110 = complex(np.vdot(p1, M(q0, q1)))
    size = _scale(M, [q0, q1]) * max(np.linalg.norm(p0), np.linalg.norm(p1))
    zero = abs(g200) <= STRUCTURAL_ZERO * size
    coeff = {"g200": 0.0 if zero else g200, "g011": g011, "g110": g110.real, "g110_imag": g110.imag}
    note = ""
    if zero:
        coeff.update(_pitchfork_hopf(A, M, omega, q0, q1, p0, p1, g110))
        note = ("g200 = 0: B(q0, q0) vanishes (the zero eigenvalue is a pitchfork's, not a fold's), so the "
                "generic zero-Hopf unfolding does not apply; the pitchfork's secondary equilibria "
                "w0^2 = -6 mu1 / g300 have a Hopf curve mu2 = -Re g110 w0 - Re g210 w0^2 / 2")
    return Unfolding(kind="ZH", coefficients=coeff,
                     generic=not zero, case="" if zero or g011 == 0 else ("s = +1" if g200 * g011 > 0 else "s = -1"),
                     note=note)


def _pitchfork_hopf(A, M, omega: float, q0, q1, p0, p1, g110: complex) -> dict:
    """The cubic coefficients of a zero-Hopf point on a curve of pitchforks (g200 = 0).

    On the pitchfork's secondary equilibria x = w0 q0 + O(w0^3) (the quadratic part of
    the centre manifold along q0 solves A h200 = -B(q0, q0) = 0, so h200 = 0)
    the real eigenvalue mu1 and the critical pair's real part mu2 of the level
    equilibrium at the same parameters obey

        mu1 = -g300 w0^2 / 6,   Re lambda = mu2 + Re g110 w0 + Re g210 w0^2 / 2 + O(w0^3),

    with g300 = <p0, C(q0, q0, q0)> (the pitchfork's cubic coefficient) and
    g210 = <p1, C(q0, q0, q1) + 2 B(q0, h110)>, (i omega - A) h110 = B(q0, q1) - g110 q1,
    <p1, h110> = 0 (second-order perturbation of the pair by the equilibrium's shift:
    Kuznetsov's g210 with h200 = 0).  The secondary equilibria's Hopf curve, Re lambda =
    0, leaves the point tangent to the pitchfork line and, once Re g210 w0^2 outweighs
    Re g110 w0 (|w0| >> |2 g110 / g210|), runs along mu2 / mu1 = 3 Re g210 / g300.

    Returns
    -------
    dict
        "g300" (real), "g210" and "g210_imag", and "secondary_hopf_slope" = 3 Re g210 /
        g300 (d mu2 / d mu1 along the curve, dimensionless).
    """
    n = A.shape[0]
    border = np.zeros((n + 1, n + 1), dtype=complex)
    border[:n, :n] = 1j * omega * np.eye(n) - A
    border[:n, n] = q1
    border[n, :n] = np.conj(p1)
    rhs = np.concatenate([M(q0, q1) - g110 * q1, [0.0]])
    h110 = np.linalg.solve(border, rhs)[:n]
    g300 = float(np.real(np.vdot(p0, M(q0, q0, q0))))
    g210 = complex(np.vdot(p1, M(q0, q0, q1) + 2 * M(q0, h110)))
    return {"g300": g300, "g210": g210.real, "g210_imag": g210.imag,
            "secondary_hopf_slope": 3 * g210.real / g300 if g300 else float("nan")}


def hh_coefficients(f, J, omega1: float, omega2: float) -> Unfolding:
    """The cubic coefficients of the double-Hopf normal form.

    Parameters
    ----------
    f : callable
        The smooth right-hand side on a list of n jets, with f(0) = 0; derivatives to
        order 3 are taken.
    J : array_like, shape (n, n)
        Its Jacobian at 0, with two simple pairs +-i omega1, +-i omega2 (no strong
        resonance).
    omega1, omega2 : float
        The two frequencies (rad/s).

    Returns
    -------
    Unfolding
        ``coefficients`` {"p11", "p12", "p21", "p22", "theta", "delta"} and the
        imaginary parts of the g's; ``case`` "simple" (p11 p22 > 0) or "difficult".
    """
    A = np.asarray(J, dtype=float).astype(complex)
    n = A.shape[0]
    eye = np.eye(n)
    w1, w2 = float(omega1), float(omega2)
    q1, q2 = _eigvec(A.real, 1j * w1), _eigvec(A.real, 1j * w2)
    p1, p2 = _adjoint(A.real, 1j * w1, q1), _adjoint(A.real, 1j * w2, q2)
    M = _forms(f)
    c1, c2 = np.conj(q1), np.conj(q2)

    def h(freq, rhs):
        return np.linalg.solve(1j * freq * eye - A, rhs)

    h2000, h1100 = h(2 * w1, M(q1, q1)), h(0.0, M(q1, c1))
    h1010, h1001 = h(w1 + w2, M(q1, q2)), h(w1 - w2, M(q1, c2))
    h0020, h0011 = h(2 * w2, M(q2, q2)), h(0.0, M(q2, c2))
    h0110 = np.conj(h1001)
    g2100 = 0.5 * np.vdot(p1, M(q1, q1, c1) + M(h2000, c1) + 2 * M(h1100, q1))
    g1011 = np.vdot(p1, M(q1, q2, c2) + M(h1010, c2) + M(h1001, q2) + M(h0011, q1))
    g1110 = np.vdot(p2, M(q1, c1, q2) + M(h1100, q2) + M(h1010, c1) + M(h0110, q1))
    g0021 = 0.5 * np.vdot(p2, M(q2, q2, c2) + M(h0020, c2) + 2 * M(h0011, q2))
    p11, p12, p21, p22 = (float(g.real) for g in (g2100, g1011, g1110, g0021))
    coeff = {"p11": p11, "p12": p12, "p21": p21, "p22": p22,
             "theta": p12 / p22 if p22 else float("nan"), "delta": p21 / p11 if p11 else float("nan"),
             "g2100_imag": float(g2100.imag), "g1011_imag": float(g1011.imag),
             "g1110_imag": float(g1110.imag), "g0021_imag": float(g0021.imag)}
    generic = p11 != 0 and p22 != 0
    return Unfolding(kind="HH", coefficients=coeff, generic=generic,
                     case="" if not generic else ("simple" if p11 * p22 > 0 else "difficult"))


def _torus_directions(mu_of, x0: np.ndarray, unf: Unfolding, steps: np.ndarray) -> tuple:
    """The directions, in the parameters, of the two torus curves leaving an HH point.

    ``mu_of(x)`` gives (mu1, mu2), the real parts of the two critical pairs at parameters
    x; its Jacobian at x0 (central differences with ``steps``) maps the normal form's
    lines mu2 = delta mu1 (on the side mu1 / p11 < 0, where the first cycle exists) and
    mu1 = theta mu2 (mu2 / p22 < 0) to the parameters."""
    c = unf.coefficients
    if not unf.generic or not np.isfinite(c["theta"]) or not np.isfinite(c["delta"]):
        return ()
    G = np.empty((2, 2))
    for k in range(2):
        e = np.zeros(2)
        e[k] = steps[k]
        G[:, k] = (np.asarray(mu_of(x0 + e)) - np.asarray(mu_of(x0 - e))) / (2 * steps[k])
    out = []
    for mu in (np.array([-np.sign(c["p11"]), -np.sign(c["p11"]) * c["delta"]]),
               np.array([-np.sign(c["p22"]) * c["theta"], -np.sign(c["p22"])])):
        d = np.linalg.solve(G, mu)
        out.append(tuple(d / np.linalg.norm(d)))
    return tuple(out)


def model_unfolding(design: Design, kind: str, u_ratio: float, T_C: float, omega: float = 0.0,
                    omega2: float | None = None) -> Unfolding:
    """The normal-form coefficients of the model without cross-flow drag at a BT, ZH or
    HH point of its map.

    Parameters
    ----------
    design : Design
        The design (four states: the codimension-2 points of equilibria are found for the
        quartic loop only).
    kind : {"BT", "ZH", "HH"}
        The point's kind.
    u_ratio : float
        Its U/U0.
    T_C : float
        Its T_C' (the gains are the family's there).
    omega, omega2 : float
        Its frequencies (rad/s): ZH one, HH two.

    Returns
    -------
    Unfolding
        The coefficients (:func:`bt_coefficients`, :func:`zh_coefficients`,
        :func:`hh_coefficients`); for HH also the directions (d U/U0, d T_C') of the two
        predicted torus curves.
    """
    from workbench.model.nonlinear import smooth_rhs
    from workbench.numerics.jets import JetOps

    model = reduced_model(design)

    def loop(u, T):
        K = family_gains_at(design, [T], [u])[0]
        U = float(u) * design.U0
        return K, U, closed_loop_matrix(model, K[None], np.array([U]))[0]

    K, U, J = loop(u_ratio, T_C)

    def f(x):
        return smooth_rhs(x, U, list(K), model, design.delta_sat, JetOps)

    if kind == "BT":
        return bt_coefficients(f, J)
    if kind == "ZH":
        return zh_coefficients(f, J, omega)
    if kind != "HH" or omega2 is None:
        raise ValueError(f"kind must be 'BT', 'ZH' or 'HH' (with omega2), not {kind!r}")
    unf = hh_coefficients(f, J, omega, omega2)

    def mu_of(x):
        lam = np.linalg.eigvals(loop(x[0], x[1])[2])
        return [float(lam[np.argmin(np.abs(lam - 1j * w))].real) for w in (omega, omega2)]

    x0 = np.array([u_ratio, T_C])
    dirs = _torus_directions(mu_of, x0, unf, np.array([1e-5, 1e-5 * T_C]))
    return Unfolding(kind=unf.kind, coefficients=unf.coefficients, generic=unf.generic, case=unf.case,
                     note=unf.note, torus_directions=dirs)
