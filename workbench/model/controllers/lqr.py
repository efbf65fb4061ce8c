"""The linear-quadratic regulator: gains from the Riccati equation at U0, weights given or by Bryson's rule."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from workbench.errors import InputError
from workbench.model.controllers.base import sorted_eigenvalues
from workbench.model.vehicles._toml import as_float

__all__ = ["LQR", "LQRWeights"]


@dataclass(frozen=True)
class LQRWeights:
    """LQR weights J = int (x^T Q x + R delta^2) dt for x = (theta, w, q, z) in SI.

    ``rule`` says where they came from: "Q, R" (given) or "bryson" (from the largest
    acceptable excursions in ``maxima``, Q_ii = 1/max_i^2, R = 1/delta_max^2)."""

    Q: tuple[float, float, float, float]
    R: float
    rule: str = field(default="Q, R", compare=False)
    maxima: tuple = field(default=(), compare=False)

    def to_dict(self) -> dict:
        return {"Q": list(self.Q), "R": self.R, "rule": self.rule, "maxima": dict(self.maxima)}


@dataclass(frozen=True)
class LQR:
    """A linear-quadratic regulator designed at U0.

    Attributes
    ----------
    weights : LQRWeights
        Q (SI, per state) and R (1/rad^2).

    Its family scales the plane-angle weight: R (T_C'/T_C(design))^4 (a costlier plane
    slows the loop, as a larger T_C' does), passing through the design's own LQR at its
    T_C'.
    """

    weights: LQRWeights

    TYPE: ClassVar[str] = "lqr"
    KEYS: ClassVar[dict] = {
        "Q": ("SI", "--", "4 weights from 0 to 1e12, Q[3] > 0", "LQR state weights (with R)"),
        "R": ("1/rad^2", "--", "1e-12 to 1e12", "LQR input weight (with Q)"),
        "theta_max_deg": ("deg", "5", "> 0, <= 1e6", "Bryson's rule: largest acceptable pitch"),
        "w_max": ("m/s", "not weighted", "> 0, <= 1e6", "Bryson's rule: largest heave velocity"),
        "q_max_deg": ("deg/s", "not weighted", "> 0, <= 1e6", "Bryson's rule: largest pitch rate"),
        "z_max": ("m", "1", "> 0, <= 1e6", "Bryson's rule: largest depth error"),
        "delta_max_deg": ("deg", "delta_sat", "> 0, <= 1e6", "Bryson's rule: largest plane angle"),
    }

    @property
    def n_states(self) -> int:
        return 4

    @classmethod
    def from_table(cls, ctl: dict, *, source: str, src, delta_sat: float) -> LQR:
        """The weights from a ``[controller]`` table whose keys were checked: Q and R, or
        Bryson's maxima (the plane's defaulting to ``delta_sat``, rad)."""
        return cls(weights=_lqr_weights(ctl, src=src, delta_sat=delta_sat))

    def family(self, model, U0: float, T_C: float, T_C_levels) -> np.ndarray:
        from workbench.model.control_law import lqr_gains

        T = np.asarray(T_C_levels, dtype=float)
        return lqr_gains(model, self.weights.Q, self.weights.R, U0, scale=(T / T_C) ** 4)

    def gains(self, model, U0: float, T_C: float) -> np.ndarray:
        return self.family(model, U0, T_C, [T_C])[0]

    def gains_at(self, model, U0: float, T_C: float, T_C_other: float) -> np.ndarray:
        return self.family(model, U0, T_C, [T_C_other])[0]

    def nominal_poles(self, model, U0: float, T_C: float) -> np.ndarray:
        from workbench.model.plant import closed_loop_matrix

        return sorted_eigenvalues(np.linalg.eigvals(closed_loop_matrix(model, self.gains(model, U0, T_C), U0)))

    def table(self) -> dict[str, Any]:
        return {"type": self.TYPE, "Q": [float(q) for q in self.weights.Q], "R": float(self.weights.R)}

    def to_dict(self) -> dict[str, Any]:
        return {"type": self.TYPE, **self.weights.to_dict()}

    def text(self) -> str:
        w = self.weights
        if w.rule == "bryson":
            m = dict(w.maxima)
            parts = [f"theta {m['theta_max_deg']:g} deg", f"z {m['z_max']:g} m"]
            parts += [f"w {m['w_max']:g} m/s"] if "w_max" in m else []
            parts += [f"q {m['q_max_deg']:g} deg/s"] if "q_max_deg" in m else []
            return f"LQR, Bryson's rule ({', '.join(parts)}, plane {m['delta_max_deg']:.3g} deg)"
        return "LQR with the file's Q and R"


def _lqr_weights(ctl: dict, *, src, delta_sat: float) -> LQRWeights:
    given = [k for k in ("Q", "R") if k in ctl]
    rule_keys = [k for k in ("theta_max_deg", "w_max", "q_max_deg", "z_max", "delta_max_deg") if k in ctl]
    if given and rule_keys:
        raise InputError("give either Q and R or Bryson's maxima, not both", source=src(f"controller.{given[0]}"),
                         key=f"controller.{given[0]}", value=ctl[given[0]])
    if given:
        if len(given) < 2:
            missing = ({"Q", "R"} - set(given)).pop()
            raise InputError("Q and R go together", source=src(f"controller.{missing}"), key=f"controller.{missing}")
        qsrc = src("controller.Q")
        Q = ctl["Q"]
        if not isinstance(Q, list) or len(Q) != 4:
            raise InputError("must be a list of 4 diagonal weights [theta, w, q, z] >= 0 (SI)", source=qsrc,
                             key="controller.Q", value=Q)
        Q = tuple(as_float(v, source=qsrc, key="controller.Q") for v in Q)
        if any(q < 0 or q > 1e12 for q in Q):
            raise InputError("weights must be from 0 to 1e12", source=qsrc, key="controller.Q", value=ctl["Q"])
        if Q[3] == 0.0:
            raise InputError("the depth weight Q[3] must be > 0: an unweighted depth leaves the closed loop "
                             "an eigenvalue at 0 (the LQR has no stabilising solution)", source=qsrc,
                             key="controller.Q", value=ctl["Q"])
        R = as_float(ctl["R"], source=src("controller.R"), key="controller.R")
        if not 1e-12 <= R <= 1e12:
            raise InputError("must be from 1e-12 to 1e12 (1/rad^2)", source=src("controller.R"),
                             key="controller.R", value=ctl["R"])
        return LQRWeights(Q=Q, R=R)
    maxima = {"theta_max_deg": 5.0, "z_max": 1.0, "delta_max_deg": math.degrees(delta_sat)}
    for k in rule_keys:
        v = as_float(ctl[k], source=src(f"controller.{k}"), key=f"controller.{k}")
        if not 1e-6 <= v <= 1e6:  # 1/max^2 stays a finite weight the Riccati solver can take
            raise InputError("must be from 1e-6 to 1e6 (the largest acceptable excursion)",
                             source=src(f"controller.{k}"), key=f"controller.{k}", value=ctl[k])
        maxima[k] = v
    inv2 = lambda v: 1.0 / (v * v)  # noqa: E731
    Q = (inv2(math.radians(maxima["theta_max_deg"])), inv2(maxima["w_max"]) if "w_max" in maxima else 0.0,
         inv2(math.radians(maxima["q_max_deg"])) if "q_max_deg" in maxima else 0.0, inv2(maxima["z_max"]))
    return LQRWeights(Q=Q, R=inv2(math.radians(maxima["delta_max_deg"])), rule="bryson",
                      maxima=tuple(sorted(maxima.items())))
