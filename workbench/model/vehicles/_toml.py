"""Small helpers shared by the vehicle and design loaders: strict TOML reading."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

from workbench.errors import InputError

__all__ = ["read_toml", "check_keys", "as_float", "as_str"]


#: Largest input file read (bytes): design and vehicle files are a few kB.
MAX_FILE_BYTES = 1 << 20


def read_toml(path: Path) -> dict[str, Any]:
    """Read a TOML file, turning every failure into a one-line :class:`InputError`.

    Only regular files are read: a FIFO or a device would block or never end.

    Parameters
    ----------
    path : Path
        The file.

    Returns
    -------
    dict
        Its tables and values.

    Raises
    ------
    InputError
        A missing, unreadable or non-regular file, or invalid TOML (with its line).
    """
    import stat

    try:
        st = path.stat()
    except FileNotFoundError:
        raise InputError("no such file", source=str(path)) from None
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror}", source=str(path)) from None
    if stat.S_ISDIR(st.st_mode):
        raise InputError("is a directory, not a TOML file", source=str(path))
    if not stat.S_ISREG(st.st_mode):
        raise InputError("is not a regular file (a FIFO, socket or device); give a TOML file",
                         source=str(path))
    if st.st_size > MAX_FILE_BYTES:
        raise InputError(f"is {st.st_size} bytes; a design or vehicle file is at most "
                         f"{MAX_FILE_BYTES} bytes", source=str(path))
    try:
        text = path.read_bytes()
    except FileNotFoundError:
        raise InputError("no such file", source=str(path)) from None
    except IsADirectoryError:
        raise InputError("is a directory, not a TOML file", source=str(path)) from None
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror}", source=str(path)) from None
    try:
        data = tomllib.loads(text.decode("utf-8"))
    except UnicodeDecodeError:
        raise InputError("not UTF-8 text", source=str(path)) from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"invalid TOML: {exc}", source=str(path)) from None
    except RecursionError:
        raise InputError(f"nested more than Python can parse; a design or vehicle file nests at most "
                         f"{MAX_DEPTH} levels", source=str(path)) from None
    depth = _depth(data)
    if depth > MAX_DEPTH:
        raise InputError(f"nested {depth} levels deep; a design or vehicle file nests at most {MAX_DEPTH}",
                         source=str(path))
    return data


#: The deepest nesting of tables and arrays a design, vehicle or sweep file may have.
MAX_DEPTH = 8


def _depth(obj, level: int = 0) -> int:
    """How deeply tables and arrays nest (iteratively: no recursion limit)."""
    deepest, stack = level, [(obj, level)]
    while stack:
        o, k = stack.pop()
        deepest = max(deepest, k)
        if deepest > MAX_DEPTH:
            return deepest
        if isinstance(o, dict):
            stack.extend((v, k + 1) for v in o.values())
        elif isinstance(o, list):
            stack.extend((v, k + 1) for v in o)
    return deepest


def check_keys(table: dict, allowed, required, *, source: str, prefix: str = "") -> None:
    """Refuse unknown keys (typos) and missing required keys of one table.

    Parameters
    ----------
    table : dict
        The table.
    allowed : set of str
        Its allowed keys.
    required : iterable of str
        Keys it must have.
    source : str
        The file (for the error).
    prefix : str
        The table's dotted prefix, e.g. ``"controller."`` (for the error).

    Returns
    -------
    None
        Returns only if every key is allowed and every required key is there.

    Raises
    ------
    InputError
        Naming the first unknown or missing key (with the closest allowed key).
    """
    for key in table:
        if key not in allowed:
            hint = _closest(key, allowed)
            extra = f" (did you mean '{hint}'?)" if hint else ""
            raise InputError(f"unknown key{extra}; allowed: {', '.join(sorted(allowed))}",
                             source=source, key=prefix + key)
    for key in required:
        if key not in table:
            raise InputError("missing required key", source=source, key=prefix + key)


def _closest(key: str, allowed) -> str | None:
    import difflib

    m = difflib.get_close_matches(key, list(allowed), n=1, cutoff=0.6)
    return m[0] if m else None


def as_float(value: Any, *, source: str, key: str) -> float:
    """A finite real number (TOML int or float; booleans and NaN/inf refused).

    Parameters
    ----------
    value : object
        The TOML value.
    source : str
        The file (for the error).
    key : str
        The dotted key (for the error).

    Returns
    -------
    float
        The number.

    Raises
    ------
    InputError
        If ``value`` is not a finite real number.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"must be a number, got {type(value).__name__}", source=source,
                         key=key, value=value)
    try:
        v = float(value)
    except OverflowError:
        v = math.inf
    if not math.isfinite(v):
        shown = (value if not isinstance(value, int) or abs(value) < 10**30
                 else f"{str(value)[:12]}... ({len(str(value))} digits)")
        raise InputError("must be a finite number of at most about 1.8e308", source=source, key=key,
                         value=shown)
    return v


def as_str(value: Any, *, source: str, key: str) -> str:
    """A string value.

    Parameters
    ----------
    value : object
        The TOML value.
    source : str
        The file (for the error).
    key : str
        The dotted key (for the error).

    Returns
    -------
    str
        The string.

    Raises
    ------
    InputError
        If ``value`` is not a string.
    """
    if not isinstance(value, str):
        raise InputError(f"must be a string, got {type(value).__name__}", source=source,
                         key=key, value=value)
    return value
