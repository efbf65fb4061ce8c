"""Argument checks for the public Python API: the same refusals as the CLI's.

A function of ``workbench.__all__`` that is given a value it cannot use raises
:class:`~workbench.errors.InputError` naming the function, the argument, the value and
what is allowed, before any work: never a LinAlgError, TypeError or IndexError from
deep inside numpy, never a hang on NaN, never a silent answer for a reversed range.

Only calls from outside the package are checked (the package's own calls, in inner
loops, pass straight through).  Each public function declares its checks with
:func:`checked`::

    @checked(design=is_design, T_C=optional(real(0.01, 1e4)), K=optional(gains()))
    def find_crossings(design, T_C=None, K=None): ...

A check is a function ``(value) -> value`` (possibly converted, e.g. to a float) that
raises ``ValueError`` with what is allowed; :func:`checked` turns that into the
InputError.  Arguments without a check are passed through unchanged.
"""

from __future__ import annotations

import functools
import inspect
import sys
from collections.abc import Callable
from typing import Any

from workbench._argobjects import (  # noqa: F401  (the checks, importable from here)
    design_or_loop,
    design_or_model,
    designs,
    instance,
    is_design,
    is_model,
)
from workbench._argtypes import (  # noqa: F401  (the checks, importable from here)
    SPEED,
    T_C_PRIME,
    U_RATIO,
    finite_array,
    flag,
    gains,
    grid_or_flag,
    integer,
    one_of,
    optional,
    path_like,
    real,
    real_range,
    reals,
    strings,
    text,
    weights,
)
from workbench.errors import InputError

__all__ = ["checked", "finite_array", "T_C_PRIME", "U_RATIO", "SPEED", "is_design", "is_model", "optional", "real",
           "integer", "flag", "gains", "real_range", "one_of", "reals", "text", "design_or_model", "design_or_loop",
           "designs", "path_like", "strings", "weights", "grid_or_flag", "instance"]


#: Callers whose module name starts so are the package itself: their calls are not
#: checked again (closed_loop_matrix is called in the exact core's inner loops, where a
#: check would triple its cost; the CLI checks its input where it reads it).
_INSIDE = "workbench."


def checked(**checks: Callable[[Any], Any]):
    """Decorate a public function with argument checks (see the module docstring).

    The checks guard the boundary: a call from a module of the package itself goes
    straight through (see ``_INSIDE``).

    Parameters
    ----------
    **checks : callable
        One check per argument name (a function of this module, or a factory's result).

    Returns
    -------
    callable
        The decorator.
    """

    def wrap(fn):
        sig = inspect.signature(fn)
        unknown = set(checks) - set(sig.parameters)
        if unknown:  # a check for a parameter the function does not have is a bug here
            raise TypeError(f"{fn.__name__}: checks for unknown parameters {sorted(unknown)}")

        params = sig.parameters
        positional = [n for n, p in params.items() if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
        required = {n for n, p in params.items() if p.default is p.empty
                    and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)}
        open_ended = any(p.kind == p.VAR_POSITIONAL for p in params.values())
        any_keyword = any(p.kind == p.VAR_KEYWORD for p in params.values())
        where = f"workbench.{fn.__name__}"

        def check(name, value):
            try:
                return checks[name](value)
            except (ValueError, TypeError) as exc:
                raise InputError(str(exc), source=where, key=name, value=_shown(value)) from None

        @functools.wraps(fn)
        def inner(*args, **kwargs):
            if sys._getframe(1).f_globals.get("__name__", "").startswith(_INSIDE):
                return fn(*args, **kwargs)  # a call from inside the package: checked at its boundary
            # the arguments are matched by hand (inspect.Signature.bind costs more than
            # the call of a small function such as closed_loop_matrix); only a call
            # with the wrong arguments goes to bind, for its message
            given = positional[:len(args)]
            if ((len(args) > len(positional) and not open_ended) or not required <= {*given, *kwargs}
                    or any(k in given or (k not in params and not any_keyword) for k in kwargs)):
                try:
                    sig.bind(*args, **kwargs)
                except TypeError as exc:
                    raise InputError(str(exc), source=where) from None
            args = tuple(check(n, a) if n in checks else a for n,
                         a in zip(given, args, strict=False)) + args[len(given):]
            for k in checks.keys() & kwargs.keys():
                kwargs[k] = check(k, kwargs[k])
            return fn(*args, **kwargs)

        return inner

    return wrap


def _shown(value):
    """The value as the message shows it (short, whatever its type)."""
    r = repr(value)
    return value if len(r) <= 60 else r[:57] + "..."
