"""The plane servo of a design: ``[actuator] time_constant`` and ``rate_limit_deg_s``.

A first-order lag T_a (s) between the autopilot's command delta_c and the plane angle
delta, delta' = (delta_c - delta) / T_a, with an optional rate limit |delta'| <= R.  With
T_a = 0 (the default) the planes follow the command at once, as in the seed paper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from workbench.errors import InputError
from workbench.model.vehicles._toml import as_float, check_keys

__all__ = ["Actuator", "KEYS", "T_A_MIN", "T_A_MAX", "RATE_LIMIT_MAX_DEG_S"]

KEYS = ("time_constant", "rate_limit_deg_s")
#: The servo's lag (s) and rate limit (deg/s): real plane servos lag 0.05-0.5 s and move
#: 2-20 deg/s; beyond these bounds it is not a plane actuator.
T_A_MAX = 10.0
#: The shortest lag taken (s): below it 1/T_a overflows the loop's coefficients, and a
#: microsecond servo is no servo beside the boat's seconds (give 0 for none).
T_A_MIN = 1e-6
RATE_LIMIT_MAX_DEG_S = 1000.0


@dataclass(frozen=True)
class Actuator:
    """The plane servo.

    Attributes
    ----------
    T_a : float
        The lag (s); 0: none.
    rate_limit : float or None
        The rate limit R (rad/s), or None.
    """

    T_a: float = 0.0
    rate_limit: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """As written in JSON (``"actuator"``): time_constant (s), rate_limit_deg_s (deg/s or None)."""
        return {"time_constant": self.T_a,
                "rate_limit_deg_s": None if self.rate_limit is None else math.degrees(self.rate_limit)}

    def table(self) -> dict[str, Any]:
        """The ``[actuator]`` table of a design file: its keys that are not defaults."""
        return {k: v for k, v in self.to_dict().items() if v}

    @classmethod
    def from_table(cls, table: Any, *, source: str, src) -> "Actuator":
        """The ``[actuator]`` table, validated.

        Parameters
        ----------
        table : dict
            The table as read.
        source : str
            The design file (for errors).
        src : callable
            key -> where its value came from (the file or ``--set``).

        Returns
        -------
        Actuator

        Raises
        ------
        InputError
            An unknown key, a lag outside 0..T_A_MAX s, a rate limit outside
            (0, RATE_LIMIT_MAX_DEG_S] deg/s, or a rate limit without a lag.
        """
        if not isinstance(table, dict):
            raise InputError("must be a table", source=source, key="actuator")
        check_keys(table, set(KEYS), (), source=source, prefix="actuator.")
        T_a = 0.0
        if "time_constant" in table:
            key = "actuator.time_constant"
            T_a = as_float(table["time_constant"], source=src(key), key=key)
            if not (T_a == 0.0 or T_A_MIN <= T_a <= T_A_MAX):
                raise InputError(f"must be 0 (no servo lag) or from {T_A_MIN:g} to {T_A_MAX:g} (s)", source=src(key),
                                 key=key, value=table["time_constant"])
        rate = None
        if "rate_limit_deg_s" in table:
            key = "actuator.rate_limit_deg_s"
            r = as_float(table["rate_limit_deg_s"], source=src(key), key=key)
            if not 0.0 < r <= RATE_LIMIT_MAX_DEG_S:
                raise InputError(f"must be > 0 and <= {RATE_LIMIT_MAX_DEG_S:g} (deg/s)", source=src(key), key=key,
                                 value=table["rate_limit_deg_s"])
            if T_a == 0.0:
                raise InputError("a rate limit needs a servo lag: set actuator.time_constant > 0 (s)",
                                 source=src(key), key=key, value=table["rate_limit_deg_s"])
            rate = math.radians(r)
        return cls(T_a=T_a, rate_limit=rate)
