"""Depth autopilots as values, one module per type.

A design's ``[controller]`` table names its type; :func:`from_table` checks the table's
keys against that type's and builds the value, once.  Every controller follows the one
protocol of :class:`~workbench.model.controllers.base.Controller`: its gains at U0, its
family over T_C' (the rows of a map), its nominal poles, the table it writes back and
its JSON.  Adding a type is one module and one row of :data:`TYPES`.
"""

from __future__ import annotations

from workbench.errors import InputError
from workbench.model.controllers.base import Controller, article
from workbench.model.controllers.explicit import PROVENANCE_KEYS, Explicit
from workbench.model.controllers.integral import Integral
from workbench.model.controllers.lqr import LQR, LQRWeights
from workbench.model.controllers.pole_placement import PolePlacement
from workbench.model.controllers.scheduled import GainPiece, Scheduled
from workbench.model.vehicles._toml import check_keys

__all__ = ["Controller", "PolePlacement", "Explicit", "LQR", "LQRWeights", "Integral", "Scheduled", "GainPiece",
           "TYPES", "KEYS", "PROVENANCE_KEYS", "from_table"]

#: The table of controller types: ``[controller] type`` -> its class, in the order
#: ``workbench keys`` lists them.
TYPES = {cls.TYPE: cls for cls in (PolePlacement, Explicit, LQR, Integral, Scheduled)}

#: Every key of a ``[controller]`` table: ``type`` and each type's own.
KEYS = {"type", *(k for cls in TYPES.values() for k in cls.KEYS)}


def from_table(ctl, *, source: str, src, delta_sat: float) -> Controller:
    """The controller of a design file's ``[controller]`` table, every key checked.

    Parameters
    ----------
    ctl : dict
        The table (``{}`` when the file has none: pole placement).
    source : str
        The design file (for errors).
    src : callable
        ``src(key)``: where a key's value came from (the file or ``--set``).
    delta_sat : float
        The design's plane saturation angle (rad): the default largest plane angle of
        Bryson's rule.

    Returns
    -------
    Controller
        One of the values of :data:`TYPES`.

    Raises
    ------
    InputError
        On an unknown type, a key of another type, or a value out of its bounds.
    """
    if not isinstance(ctl, dict):
        raise InputError("must be a table", source=source, key="controller")
    check_keys(ctl, KEYS, (), source=source, prefix="controller.")
    kind = ctl.get("type", "explicit" if "K" in ctl else "pole_placement")
    if kind not in TYPES:
        raise InputError(f"must be one of {', '.join(TYPES)}", source=src("controller.type"),
                         key="controller.type", value=kind)
    cls = TYPES[kind]
    allowed = {"type", *cls.KEYS}
    extra = sorted(set(ctl) - allowed)
    if extra:
        raise InputError(f"does not apply to {article(kind)} {kind} controller (its keys: "
                         f"{', '.join(sorted(allowed))})",
                         source=src(f"controller.{extra[0]}"), key=f"controller.{extra[0]}", value=ctl[extra[0]])
    return cls.from_table(ctl, source=source, src=src, delta_sat=delta_sat)
