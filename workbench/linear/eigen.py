"""Closed-loop eigenvalues along U: the paper's pseudo root locus (eqn 20)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench._checks import T_C_PRIME, checked, design_or_loop, finite_array, gains, optional, reals
from workbench.constants import IMAG_ZERO
from workbench.model.design import Design
from workbench.model.loop import Loop, as_loop
from workbench.model.plant import closed_loop_matrix
from workbench.numerics.roots import bisect_change

__all__ = ["EigenSweep", "eigen_sweep", "closed_loop_eigenvalues", "classify_unstable", "PointEigenvalues",
           "eigenvalues_at"]


def _frozen(a) -> np.ndarray:
    a = np.array(a)
    a.setflags(write=False)
    return a


def classify_unstable(eigenvalues: np.ndarray, im_tol: float = IMAG_ZERO):
    """(n_real, n_pairs): unstable real eigenvalues and unstable complex pairs.

    Parameters
    ----------
    eigenvalues : numpy.ndarray, shape (..., n)
        Eigenvalues (1/s); counts are over the last axis.
    im_tol : float
        An imaginary part (rad/s) at most this counts as real (``constants.IMAG_ZERO``).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Integer counts, shape (...) each.
    """
    ev = np.asarray(eigenvalues)
    unstable = ev.real > 0
    cplx = np.abs(ev.imag) > im_tol * np.maximum(1.0, np.abs(ev))
    n_real = np.sum(unstable & ~cplx, axis=-1)
    n_pairs = np.sum(unstable & cplx & (ev.imag > 0), axis=-1)
    return n_real, n_pairs


@checked(design=design_or_loop, u_ratio=finite_array(lo=0.0, lo_open=True, hi=10.0), T_C=optional(T_C_PRIME),
         K=optional(gains()))
def closed_loop_eigenvalues(design: Design | Loop, u_ratio, T_C: float | None = None, K=None) -> np.ndarray:
    """Eigenvalues (1/s) of A(U) - B(U) K at U = u_ratio U0.

    Parameters
    ----------
    design : Design or Loop
        The design (its plant and its controller's gains), or its loop built once
        (:class:`~workbench.model.loop.Loop`).
    u_ratio : float or array
        U/U0.
    T_C : float, optional
        T_C' of the design's controller family instead of its own gains.
    K : array_like (4,), optional
        Explicit gains (delta = -K x, SI).

    Returns
    -------
    numpy.ndarray of complex
        Shape u_ratio.shape + (n_states,).
    """
    lp = as_loop(design, T_C, K)
    u = np.asarray(u_ratio, dtype=float)
    return np.linalg.eigvals(closed_loop_matrix(lp.model, lp.gains_at_u(u), u * lp.design.U0))


@dataclass(frozen=True)
class PointEigenvalues:
    """The closed-loop eigenvalues at one speed (``workbench eig``).

    Attributes
    ----------
    design : Design
    u_ratio : float
        U/U0.
    T_C : float
        T_C' of the gains.
    K : tuple of float
        Gains (delta = -K x, SI; five with integral action).
    eigenvalues : ndarray (n,), complex (1/s)
        Sorted by real, then imaginary part.
    """

    design: Design
    u_ratio: float
    T_C: float
    K: tuple
    eigenvalues: np.ndarray

    @property
    def stable(self) -> bool:
        """Every eigenvalue in the open left half-plane (the direct test)."""
        return bool(np.all(self.eigenvalues.real < 0))

    def to_dict(self) -> dict:
        return {"design": self.design.to_dict(), "T_C": self.T_C, "u_ratio": self.u_ratio,
                "K": [float(k) for k in self.K],
                "eigenvalues": [{"re": float(e.real), "im": float(e.imag)} for e in self.eigenvalues],
                "units": "1/s"}

    def text(self) -> str:
        from workbench._format import fixed

        d = self.design
        lines = [f"{d.name}: T_C' = {self.T_C:g}, U/U0 = {self.u_ratio:g} (U = {self.u_ratio * d.U0:.4g} m/s)",
                 "K = [" + ", ".join(f"{k:.6g}" for k in self.K) + "]  (delta = -K x)"]
        lines += [f"  {fixed(e.real, 6, True)} {fixed(e.imag, 6, True)}j  1/s" for e in self.eigenvalues]
        return "\n".join(lines)

    def plot(self, ax=None):
        """The eigenvalues in the complex plane (a ResultPlot)."""
        from workbench.presentation import plots

        return plots.ResultPlot.of(plots.plot_eigenvalues(self, ax=ax))


def eigenvalues_at(design: Design | Loop, u_ratio: float, T_C: float | None = None, K=None) -> PointEigenvalues:
    """The closed-loop eigenvalues at U = u_ratio U0.

    With the design's gains, a member of its family at ``T_C``, or explicit gains ``K``.

    Parameters
    ----------
    design : Design or Loop
        The design (its plant and its controller's gains), or its loop built once
        (:class:`~workbench.model.loop.Loop`).
    u_ratio : float
        U/U0.
    T_C : float, optional
        T_C' of the design's controller family instead of its own gains.
    K : array_like, optional
        Explicit gains (delta = -K x, SI).

    Returns
    -------
    PointEigenvalues
        The eigenvalues (1/s) with their damping and periods.
    """
    lp = as_loop(design, T_C, K).frozen(u_ratio)  # a schedule's gains at this speed
    ev = closed_loop_eigenvalues(lp, u_ratio)
    ev = _frozen(ev[np.lexsort((ev.imag, ev.real))])
    return PointEigenvalues(design=lp.design, u_ratio=float(u_ratio), T_C=lp.T_C, K=lp.K, eigenvalues=ev)


@dataclass(frozen=True)
class EigenSweep:
    """Closed-loop eigenvalues along U/U0 at a fixed gain (the pseudo root locus).

    Attributes
    ----------
    u_ratio : ndarray, shape (n,)
    eigenvalues : ndarray, shape (n, 4), complex (1/s), each row sorted by real part
    T_C : float
        T_C' of the gains.
    K : tuple of float
    """

    u_ratio: np.ndarray
    eigenvalues: np.ndarray
    T_C: float
    K: tuple
    break_u: tuple = ()
    break_points: tuple = ()

    def to_dict(self) -> dict:
        return {"T_C": self.T_C, "K": list(self.K), "u_ratio": self.u_ratio.tolist(),
                "break_points": [{"u_ratio": u, "lambda": float(lam.real)}
                                 for u, lam in zip(self.break_u, self.break_points, strict=True)],
                "eigenvalues": [[{"re": float(e.real), "im": float(e.imag)} for e in row]
                                for row in self.eigenvalues], "units": "1/s"}

    def text(self) -> str:
        """Where the sweep runs, the most unstable eigenvalue's range and the break points."""
        re_max = np.max(self.eigenvalues.real, axis=-1)
        unstable = self.u_ratio[re_max > 0]
        lines = [f"closed-loop eigenvalues at T_C' = {self.T_C:g} along U/U0 {self.u_ratio[0]:g}-{self.u_ratio[-1]:g} "
                 f"({len(self.u_ratio)} speeds, {self.eigenvalues.shape[-1]} eigenvalues each)",
                 ("  unstable at " + f"{len(unstable)} of them (U/U0 {unstable.min():.4g}-{unstable.max():.4g})")
                 if len(unstable) else "  stable at every speed of the sweep"]
        lines += [f"  a pair meets the real axis at U/U0 = {u:.5f} (lambda = {complex(lam).real:.4g} 1/s)"
                  for u, lam in zip(self.break_u, self.break_points, strict=True)]
        return "\n".join(lines)

    def plot(self, ax=None):
        """Root locus parametrised by U (the paper's Fig. 6; a ResultPlot)."""
        from workbench.presentation import plots

        return plots.ResultPlot.of(plots.plot_root_locus(self, ax=ax))


@checked(design=design_or_loop, u_ratio=optional(reals(1e-9, 10.0, min_len=2)), T_C=optional(T_C_PRIME),
         K=optional(gains()))
def eigen_sweep(design: Design | Loop, u_ratio=None, T_C: float | None = None, K=None) -> EigenSweep:
    """Eigenvalues along U/U0 (default: 400 points over the design's range).

    Parameters
    ----------
    design : Design or Loop
        The design (its plant and its controller's gains), or its loop built once
        (:class:`~workbench.model.loop.Loop`).
    u_ratio : array_like, optional
        The speeds U/U0.
    T_C : float, optional
        T_C' of the design's controller family instead of its own gains.
    K : array_like (4,), optional
        Explicit gains (delta = -K x, SI).

    Returns
    -------
    EigenSweep
        The eigenvalues (1/s) at each speed and the break points of the root locus.
    """
    lp = as_loop(design, T_C, K)
    design, model, T_C = lp.design, lp.model, lp.T_C
    if u_ratio is None:
        u_ratio = np.linspace(*design.u_ratio_range, 400)
    u = np.asarray(u_ratio, dtype=float)
    ev = np.linalg.eigvals(closed_loop_matrix(model, lp.gains_at_u(u), u * design.U0))
    ev = np.take_along_axis(ev, np.argsort(ev.real, axis=-1, kind="stable"), axis=-1)
    bu, bl = _break_points(model, lp.gains_at_u, u, ev, design.U0)
    return EigenSweep(u_ratio=_frozen(u), eigenvalues=_frozen(ev), T_C=T_C,
                      K=tuple(float(k) for k in lp.K), break_u=bu, break_points=bl)


def _n_real(ev, tol=IMAG_ZERO):
    return np.sum(np.abs(ev.imag) <= tol * np.maximum(1.0, np.abs(ev)), axis=-1)


def _break_points(model, K_of, u, ev, U0):
    """Speeds where a complex pair meets the real axis (break-in or break-away), located
    by bisection on the number of real eigenvalues between sweep samples; the double
    real eigenvalue there is returned with its u.  ``K_of(u)``: the gains at U/U0 = u."""
    nr = _n_real(ev)
    bu, bl = [], []

    def eig(m):
        m = np.asarray(m, dtype=float)
        return np.linalg.eigvals(closed_loop_matrix(model, K_of(m), m * U0))

    for i in np.nonzero(np.diff(nr))[0]:
        na = nr[i]
        a, b = bisect_change(lambda m, na=na: _n_real(eig(m)) == na, u[i], u[i + 1], steps=50, rtol=0.0)
        a, b = float(a), float(b)
        e = eig(b)
        # the meeting pair: the two eigenvalues closest to each other
        d = np.abs(e[:, None] - e[None, :]) + np.eye(len(e)) * 1e300
        j, k = np.unravel_index(np.argmin(d), d.shape)
        bu.append(float(0.5 * (a + b)))
        bl.append(complex(0.5 * (e[j] + e[k]).real, 0.0))
    return tuple(bu), tuple(bl)
