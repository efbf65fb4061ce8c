"""The one protocol every depth autopilot follows (see :mod:`workbench.model.controllers`)."""

from __future__ import annotations

from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

__all__ = ["Controller", "article"]


@runtime_checkable
class Controller(Protocol):
    """A depth autopilot as a value: what the ``[controller]`` table of a design file says.

    ``TYPE`` is its ``[controller] type``; ``KEYS`` its own keys of that table, each with
    (unit, default, allowed, meaning) for ``workbench keys``.  The model is the design's
    :class:`~workbench.model.dynamics.ReducedModel`, ``U0`` its design speed (m/s) and
    ``T_C`` its dimensionless control time constant T_C'.
    """

    TYPE: ClassVar[str]
    KEYS: ClassVar[dict[str, tuple[str, str, str, str]]]

    @property
    def n_states(self) -> int:
        """States of the closed loop: 4 (theta, w, q, z), or 5 with integral action (z_I)."""

    def gains(self, model, U0: float, T_C: float) -> np.ndarray:
        """The gains K (SI, delta = -K x) the design flies with."""

    def gains_at(self, model, U0: float, T_C: float, T_C_other: float) -> np.ndarray:
        """The gains when another T_C' is asked for (``--tc``)."""

    def family(self, model, U0: float, T_C: float, T_C_levels: np.ndarray) -> np.ndarray:
        """Gains (levels, n_states) over ``T_C_levels``: the rows of a map."""

    def nominal_poles(self, model, U0: float, T_C: float) -> np.ndarray:
        """The closed-loop poles at U0 (1/s), sorted by real then imaginary part."""

    def table(self) -> dict[str, Any]:
        """The ``[controller]`` table of a design file that reads back to this value ({}: none)."""

    def to_dict(self) -> dict[str, Any]:
        """The JSON ``"controller"`` object (``type`` and its own keys)."""

    def text(self) -> str:
        """What kind of controller this is, in a few words (the report's)."""


def article(word: str) -> str:
    """"a" or "an" before ``word``.

    Parameters
    ----------
    word : str
        The word that follows.

    Returns
    -------
    str
        "an" before a vowel, else "a".
    """
    return "an" if word[0] in "aeiou" else "a"


def sorted_eigenvalues(ev: np.ndarray) -> np.ndarray:
    """Eigenvalues sorted by real, then imaginary part."""
    return np.array(sorted(ev, key=lambda z: (z.real, z.imag)))
