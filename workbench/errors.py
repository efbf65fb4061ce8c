"""The one exception type for bad user input.

Everything a user can get wrong (a design or vehicle file, a ``--set`` override, a
command-line value) raises :class:`InputError`.  Its message is a single line naming
the file, the key, the value and what is allowed; the CLI prints it and exits with
status 2.
"""

from __future__ import annotations

__all__ = ["InputError", "UncontrollableError", "OutputError"]

_MISSING = object()


class InputError(ValueError):
    """A user-supplied value that the workbench refuses.

    Parameters
    ----------
    reason : str
        What is wrong and what is allowed, e.g. ``"must be > 0 (m)"``.
    source : str, optional
        The file (or ``--set``) the value came from.
    key : str, optional
        The key, dotted for nested tables (``"map.levels"``).
    value : object, optional
        The offending value, shown with ``repr``.
    """

    def __init__(self, reason: str, *, source: str | None = None, key: str | None = None,
                 value: object = _MISSING) -> None:
        self.reason = reason
        self.source = source
        self.key = key
        self.value = value
        parts = []
        if source:
            parts.append(str(source))
        if key is not None:
            parts.append(f"key '{key}'" if value is _MISSING else f"key '{key}' = {value!r}")
        parts.append(reason)
        super().__init__(": ".join(parts))


class UncontrollableError(InputError):
    """The plant is (numerically) uncontrollable at the design speed, so no gain exists.

    Parameters
    ----------
    reason : str
        What is wrong and what to do.
    source : str, optional
        The file or option the value came from.
    key : str, optional
        The key.
    value : object, optional
        The value.
    """


class OutputError(InputError):
    """An output file that cannot be written (full disk, vanished folder, ...).

    Reported like bad input: one line naming the file, exit status 2, and no output of
    the command is left behind.

    Parameters
    ----------
    path : str or Path
        The output file.
    exc : BaseException
        The error that stopped the write.
    """

    def __init__(self, path, exc: BaseException) -> None:
        why = getattr(exc, "strerror", None) or str(exc) or type(exc).__name__
        if type(exc).__module__ == "zlib":  # compression failed because the write did
            why = f"the disk may be full (zlib: {why})"
        super().__init__(f"cannot write: {why}", source=str(path))
