"""Pole placement: every closed-loop pole at -1/T_C at U0, by Ackermann's formula (eqns 14-19)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

__all__ = ["PolePlacement"]


@dataclass(frozen=True)
class PolePlacement:
    """All four poles at -1/T_C at U0 (the seed paper's autopilot; the default)."""

    TYPE: ClassVar[str] = "pole_placement"
    KEYS: ClassVar[dict] = {}

    @property
    def n_states(self) -> int:
        return 4

    @classmethod
    def from_table(cls, ctl: dict, *, source: str, src, delta_sat: float) -> PolePlacement:
        """The controller of a ``[controller]`` table whose keys were checked (it has none of its own)."""
        return cls()

    def gains(self, model, U0: float, T_C: float) -> np.ndarray:
        from workbench.model.control_law import desired_coefficients, gains_for_polynomials

        return gains_for_polynomials(model, desired_coefficients(T_C, U0, model.L))

    def gains_at(self, model, U0: float, T_C: float, T_C_other: float) -> np.ndarray:
        return self.gains(model, U0, T_C_other)

    def family(self, model, U0: float, T_C: float, T_C_levels) -> np.ndarray:
        from workbench.model.control_law import desired_coefficients, gains_for_polynomials

        return gains_for_polynomials(model, desired_coefficients(np.asarray(T_C_levels, dtype=float), U0, model.L))

    def nominal_poles(self, model, U0: float, T_C: float) -> np.ndarray:
        # the poles asked for: eig(A - B K) scatters around a four-fold root by eps^(1/4)
        return np.full(4, -U0 / (model.L * T_C), dtype=complex)

    def table(self) -> dict[str, Any]:
        return {}

    def to_dict(self) -> dict[str, Any]:
        return {"type": self.TYPE}

    def text(self) -> str:
        return "pole placement at -1/T_C"
