"""The argument checks of the package's own objects (:func:`workbench._checks.checked`
applies them, as the checks of :mod:`workbench._argtypes`): each takes the value and
returns it, or raises ``TypeError`` or ``ValueError`` saying what is allowed.  The
classes are imported when first checked: the checks sit below the rooms that define
them.
"""

from __future__ import annotations

import functools
import importlib

__all__ = ["is_design", "is_model", "design_or_model", "design_or_loop", "designs", "instance"]


@functools.cache
def _cls(module: str, name: str) -> type:
    """A class of the package, imported when first checked (the checks sit below it)."""

    return getattr(importlib.import_module(module, __package__), name)


def is_design(v):
    """A :class:`~workbench.model.design.Design` (from :func:`workbench.load_design`).

    Parameters
    ----------
    v : object
        The argument's value.

    Returns
    -------
    Design
        The value.

    Raises
    ------
    TypeError, ValueError
        Saying what is allowed; :func:`checked` turns it into an InputError naming the
        function, the argument and the value.
    """
    if not isinstance(v, _cls(".model.design", "Design")):
        raise TypeError(f"must be a Design (workbench.load_design), not {type(v).__name__}")
    return v


def design_or_loop(v):
    """A :class:`~workbench.model.design.Design` or a :class:`~workbench.model.loop.Loop`
    (a design with its model and gains, built once).

    Parameters
    ----------
    v : object
        The argument's value.

    Returns
    -------
    Design or Loop
        The value.

    Raises
    ------
    TypeError, ValueError
        Saying what is allowed; :func:`checked` turns it into an InputError naming the
        function, the argument and the value.
    """
    if not isinstance(v, (_cls(".model.design", "Design"), _cls(".model.loop", "Loop"))):
        raise TypeError(f"must be a Design (workbench.load_design) or a Loop, not {type(v).__name__}")
    return v


def is_model(v):
    """A :class:`~workbench.model.dynamics.ReducedModel` (from :func:`workbench.reduced_model`).

    Parameters
    ----------
    v : object
        The argument's value.

    Returns
    -------
    ReducedModel
        The value.

    Raises
    ------
    TypeError, ValueError
        Saying what is allowed; :func:`checked` turns it into an InputError naming the
        function, the argument and the value.
    """
    if not isinstance(v, _cls(".model.dynamics", "ReducedModel")):
        raise TypeError(f"must be a ReducedModel (workbench.reduced_model), not {type(v).__name__}")
    return v


def design_or_model(v):
    """A Design or a ReducedModel.

    Parameters
    ----------
    v : object
        The argument's value.

    Returns
    -------
    Design or ReducedModel
        The value.

    Raises
    ------
    TypeError, ValueError
        Saying what is allowed; :func:`checked` turns it into an InputError naming the
        function, the argument and the value.
    """
    if not isinstance(v, _cls(".model.design", "Design") | _cls(".model.dynamics", "ReducedModel")):
        raise TypeError(f"must be a Design or a ReducedModel, not {type(v).__name__}")
    return v


def designs(v):
    """A non-empty sequence of Designs.

    Parameters
    ----------
    v : object
        The argument's value.

    Returns
    -------
    list of Design
        The designs.

    Raises
    ------
    TypeError, ValueError
        Saying what is allowed; :func:`checked` turns it into an InputError naming the
        function, the argument and the value.
    """
    Design = _cls(".model.design", "Design")
    if isinstance(v, Design | str | bytes) or not hasattr(v, "__iter__"):
        raise TypeError(f"must be a sequence of Designs, not {type(v).__name__}")
    out = list(v)
    if not out or not all(isinstance(x, Design) for x in out):
        raise ValueError("must be a non-empty sequence of Designs (workbench.load_design)")
    return out


def instance(cls_path: str):
    """An instance of the class at ``module:Name`` (imported when checked).

    Parameters
    ----------
    cls_path : str
        ``module:Name``, the module relative to the package.

    Returns
    -------
    callable
        The check: it takes the argument's value and returns it (converted), or raises
        TypeError or ValueError saying what is allowed.
    """

    mod, name = cls_path.split(":")

    def c(v):
        if not isinstance(v, _cls(mod, name)):
            raise TypeError(f"must be a {name}, not {type(v).__name__}")
        return v

    return c
