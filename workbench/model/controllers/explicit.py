"""Explicit gains: K given in the design file (for example by ``workbench optimize --save``)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from workbench.errors import InputError
from workbench.model.controllers.base import sorted_eigenvalues
from workbench.model.vehicles._toml import as_float, as_str, check_keys

__all__ = ["Explicit", "PROVENANCE_KEYS"]

#: Keys of ``[controller.provenance]``: where explicit gains came from (written by
#: ``workbench optimize --save``), each with its type.
PROVENANCE_KEYS = {"method": str, "from": str, "from_sha256": str, "workbench": str, "date": str,
                   "certified": list, "verified": list, "objective": str, "rate_m_s2": float, "box": str,
                   "decay_per_length": float}


def gain_row(raw, *, sizes: tuple, source: str, shape: str) -> tuple:
    """One row of gains from a design file, checked: a list of ``sizes`` numbers, the
    depth gain K[3] not 0, every gain at most 1e12 in magnitude (SI).

    Parameters
    ----------
    raw : object
        The file's value.
    sizes : tuple of int
        The lengths allowed.
    source : str
        Where it came from (for errors).
    shape : str
        What is allowed, for the error line ("a list of 4 gains ...").

    Returns
    -------
    tuple of float

    Raises
    ------
    InputError
        One line naming the file, the key, the value and what is allowed.
    """
    if not isinstance(raw, list) or len(raw) not in sizes:
        raise InputError(f"must be {shape}", source=source, key="controller.K", value=raw)
    K = tuple(as_float(v, source=source, key="controller.K") for v in raw)
    if K[3] == 0.0:
        raise InputError("the depth gain K[3] must not be 0: without depth feedback the closed loop keeps an "
                         "eigenvalue at 0 at every speed (z enters no other equation)", source=source,
                         key="controller.K", value=raw)
    if max(abs(k) for k in K) > 1e12:
        raise InputError("gains must be at most 1e12 in magnitude (SI)", source=source, key="controller.K",
                         value=raw)
    return K


@dataclass(frozen=True)
class Explicit:
    """Gains given as numbers, delta = -K x (SI).

    Attributes
    ----------
    K : tuple of float
        One gain per state (theta rad, w m/s, q rad/s, z m; z_I m s with integral action).
    provenance : tuple of (str, value)
        ``[controller.provenance]``: where the gains came from.

    Their family (the rows of a map) keeps the gains' own pole pattern at U0, scaled in
    time: the poles at U0 are p_i T_C(design)/T_C', so the family passes through K at the
    design's T_C'.  Five gains (integral action) have the integral controller's family.
    At another T_C' (``--tc``) the gains belong to no T_C': pole placement at that T_C'
    is used (five poles with integral action).
    """

    K: tuple
    provenance: tuple = ()

    TYPE: ClassVar[str] = "explicit"
    KEYS: ClassVar[dict] = {
        "K": ("SI", "--", "4 finite gains, |K| <= 1e12, K[3] != 0",
              "explicit gains, delta = -K x with x = (theta, w, q, z)"),
        "provenance": ("--", "--", "table: " + ", ".join(sorted(PROVENANCE_KEYS)),
                       "where explicit gains came from (written by optimize --save)"),
    }

    @property
    def n_states(self) -> int:
        return len(self.K)

    @classmethod
    def from_table(cls, ctl: dict, *, source: str, src, delta_sat: float) -> Explicit:
        """The gains and their provenance from a ``[controller]`` table whose keys were checked."""
        if "K" not in ctl:
            raise InputError("an explicit controller needs its gains K = [theta, w, q, z]",
                             source=source, key="controller.K")
        K = gain_row(ctl["K"], sizes=(4,), source=src("controller.K"),
                     shape="a list of 4 gains [theta, w, q, z] (delta = -K x, SI)")
        return cls(K=K, provenance=_provenance(ctl.get("provenance"), src=src("controller.provenance")))

    def gains(self, model, U0: float, T_C: float) -> np.ndarray:
        return np.array(self.K, dtype=float)

    def gains_at(self, model, U0: float, T_C: float, T_C_other: float) -> np.ndarray:
        from workbench.model.control_law import desired_coefficients, gains_for_polynomials

        if self.n_states == 5:
            return gains_for_polynomials(model, desired_coefficients(np.asarray([T_C_other], dtype=float), U0,
                                                                     model.L, 5))[0]
        return gains_for_polynomials(model, desired_coefficients(T_C_other, U0, model.L))

    def family(self, model, U0: float, T_C: float, T_C_levels) -> np.ndarray:
        from workbench.model.control_law import desired_coefficients, gains_for_polynomials

        T = np.asarray(T_C_levels, dtype=float)
        if self.n_states == 5:  # integral action: five poles at -1/T_C
            return gains_for_polynomials(model, desired_coefficients(T, U0, model.L, 5))
        from workbench.model.plant import closed_loop_matrix

        p0 = np.linalg.eigvals(closed_loop_matrix(model, self.K, U0))
        coeffs = np.array([np.real(np.poly(p0 * T_C / t)) for t in T])
        return gains_for_polynomials(model, coeffs)

    def nominal_poles(self, model, U0: float, T_C: float) -> np.ndarray:
        from workbench.model.plant import closed_loop_matrix

        return sorted_eigenvalues(np.linalg.eigvals(closed_loop_matrix(model, self.gains(model, U0, T_C), U0)))

    def _provenance_table(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.provenance}

    def table(self) -> dict[str, Any]:
        ctl: dict[str, Any] = {"K": [float(k) for k in self.K]}
        if self.provenance:
            ctl["provenance"] = self._provenance_table()
        return ctl

    def to_dict(self) -> dict[str, Any]:
        return {"type": self.TYPE, **({"provenance": self._provenance_table()} if self.provenance else {})}

    def text(self) -> str:
        p = dict(self.provenance)
        if "method" in p:
            how = {"lmi": "LMI search", "direct_search": "direct search"}.get(p["method"], p["method"])
            cert = f", certified U/U0 {p['certified'][0]:.3g}-{p['certified'][1]:.3g}" if "certified" in p else ""
            return f"explicit, from workbench optimize ({how}{cert})"
        return "explicit, from the file"


def _provenance(table, *, src: str) -> tuple:
    """The (key, value) pairs of ``[controller.provenance]``, every key and type checked
    (strings; ``certified`` and ``verified`` are [lo, hi] ranges of U/U0)."""
    if table is None:
        return ()
    if not isinstance(table, dict):
        raise InputError("must be a table", source=src, key="controller.provenance", value=table)
    check_keys(table, set(PROVENANCE_KEYS), (), source=src, prefix="controller.provenance.")
    out = []
    for k in sorted(table):
        v = table[k]
        key = f"controller.provenance.{k}"
        if PROVENANCE_KEYS[k] is str:
            out.append((k, as_str(v, source=src, key=key)))
        elif PROVENANCE_KEYS[k] is float:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not _finite(v) or v < 0:
                raise InputError("must be a finite number >= 0", source=src, key=key, value=v)
            out.append((k, float(v)))
        else:
            ok = isinstance(v, list) and len(v) == 2 and all(
                isinstance(x, (int, float)) and not isinstance(x, bool) and _finite(x) for x in v)
            if not ok or v[0] > v[1]:
                raise InputError("must be [lo, hi] (U/U0, finite, lo <= hi)", source=src, key=key, value=v)
            out.append((k, (float(v[0]), float(v[1]))))
    return tuple(out)


def _finite(x) -> bool:
    try:
        return math.isfinite(float(x))
    except OverflowError:  # an integer too large for a float
        return False
