"""Integral action on depth: a fifth state z_I' = z and five poles at -1/T_C at U0.

Written last of the four types, as the check that a controller type is one module and
one row of the table of types (``workbench.model.controllers.TYPES``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

__all__ = ["Integral"]


@dataclass(frozen=True)
class Integral:
    """Pole placement with integral action on depth: five poles at -1/T_C at U0, the
    fifth gain on z_I (the integral of the depth error, m s), so a constant heave force
    leaves no steady depth error.  Every analysis takes the fifth state."""

    TYPE: ClassVar[str] = "integral"
    KEYS: ClassVar[dict] = {}

    @property
    def n_states(self) -> int:
        return 5

    @classmethod
    def from_table(cls, ctl: dict, *, source: str, src, delta_sat: float) -> Integral:
        """The controller of a ``[controller]`` table whose keys were checked (it has none of its own)."""
        return cls()

    def family(self, model, U0: float, T_C: float, T_C_levels) -> np.ndarray:
        from workbench.model.control_law import desired_coefficients, gains_for_polynomials

        return gains_for_polynomials(model, desired_coefficients(np.asarray(T_C_levels, dtype=float), U0,
                                                                 model.L, 5))

    def gains(self, model, U0: float, T_C: float) -> np.ndarray:
        return self.family(model, U0, T_C, [T_C])[0]

    def gains_at(self, model, U0: float, T_C: float, T_C_other: float) -> np.ndarray:
        return self.family(model, U0, T_C, [T_C_other])[0]

    def nominal_poles(self, model, U0: float, T_C: float) -> np.ndarray:
        return np.full(5, -U0 / (model.L * T_C), dtype=complex)

    def table(self) -> dict[str, Any]:
        return {"type": self.TYPE}

    def to_dict(self) -> dict[str, Any]:
        return {"type": self.TYPE}

    def text(self) -> str:
        return "integral action, 5 poles at -1/T_C"
