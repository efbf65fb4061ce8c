"""Atomic file writes: a temporary file in the same folder, renamed into place.

An interrupted or failed write never leaves a truncated file, and a previous file of
the same name is untouched until the new one is complete.  The file gets the usual
permissions (0666 less the umask), not mkstemp's 0600.

- Inside :func:`transaction` (the CLI runs every command in one), writes are staged
  and committed together when the block ends without an error, so a command that
  fails writes none of its outputs (``map -o x.png --json bad/out.json`` leaves no
  x.png behind).
- A target that exists and is not a regular file (``/dev/null``, a terminal, a pipe)
  is written directly at commit: renaming over it would replace the device node.
- Temporary files are named ``.NAME.PID.XXXX.tmp``; those left by a process that no
  longer runs (a SIGKILL mid-write) are removed the next time NAME is written.
- Failures to write (a full disk, a folder that vanished) raise
  :class:`~workbench.errors.OutputError`, one line naming the file.
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import stat
import tempfile
import time
import zlib
from pathlib import Path
from typing import Callable, Iterator

from workbench.errors import OutputError

__all__ = ["atomic_write", "transaction", "probe_writable"]

_WRITE_ERRORS = (OSError, zlib.error)
_CURRENT: contextvars.ContextVar[list | None] = contextvars.ContextVar("workbench_outputs", default=None)


def _mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def _is_special(path: Path) -> bool:
    """Does ``path`` exist as something other than a regular file or a folder?"""
    try:
        mode = path.stat().st_mode
    except OSError:
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _remove_stale(path: Path) -> None:
    """Remove our own temporary files for ``path`` whose writer is gone."""
    prefix = f".{path.name}."
    try:
        names = os.listdir(path.parent or ".")
    except OSError:
        return
    for n in names:
        if not (n.startswith(prefix) and n.endswith(".tmp")):
            continue
        middle = n[len(prefix):-4].split(".", 1)[0]
        f = (path.parent or Path(".")) / n
        try:
            if middle.isdigit():
                stale = not _alive(int(middle))
            else:  # an older naming without the pid: stale after an hour
                stale = time.time() - f.stat().st_mtime > 3600
            if stale:
                f.unlink()
        except OSError:
            pass


class _Staged:
    """One output written to a temporary file, waiting to be committed."""

    def __init__(self, path: Path, write: Callable[[str], None]):
        self.path = path
        self.special = _is_special(path)
        folder = Path(tempfile.gettempdir()) if self.special else (path.parent or Path("."))
        if not self.special:
            _remove_stale(path)
        try:
            fd, self.tmp = tempfile.mkstemp(prefix=f".{path.name}.{os.getpid()}.", suffix=".tmp",
                                            dir=folder)
            os.close(fd)
        except _WRITE_ERRORS as exc:
            raise OutputError(path, exc) from None
        try:
            write(self.tmp)
            os.chmod(self.tmp, _mode())
        except _WRITE_ERRORS as exc:
            self.discard()
            raise OutputError(path, exc) from None
        except BaseException:
            self.discard()
            raise

    def commit(self) -> None:
        try:
            if self.special or _is_special(self.path):
                with open(self.tmp, "rb") as src, open(self.path, "wb") as dst:
                    while chunk := src.read(1 << 20):
                        dst.write(chunk)
                self.discard()
            else:
                os.replace(self.tmp, self.path)
        except _WRITE_ERRORS as exc:
            self.discard()
            raise OutputError(self.path, exc) from None

    def discard(self) -> None:
        with contextlib.suppress(OSError):
            os.unlink(self.tmp)


def atomic_write(path: str | Path, write: Callable[[str], None]) -> None:
    """Call ``write(tmp_path)`` and move the result to ``path`` atomically.

    Inside :func:`transaction` the move waits until the transaction commits.

    Parameters
    ----------
    path : str or Path
        The file to write.
    write : callable(str) -> None
        Writes the whole file to the temporary path it is given.

    Returns
    -------
    None
        The file is in place (or, in a transaction, will be at its commit).

    Raises
    ------
    OutputError
        When the file cannot be written; nothing is left behind.
    """
    staged = _Staged(Path(path), write)
    pending = _CURRENT.get()
    if pending is None:
        staged.commit()
    else:
        pending.append(staged)


@contextlib.contextmanager
def transaction() -> Iterator[None]:
    """Commit every :func:`atomic_write` of the block together, or none if it fails.

    Returns
    -------
    contextmanager
        Use as ``with transaction(): ...``.
    """
    pending: list[_Staged] = []
    token = _CURRENT.set(pending)
    try:
        yield
    except BaseException:
        for s in pending:
            s.discard()
        raise
    finally:
        _CURRENT.reset(token)
    # special targets (a pipe, a device) first: their writes cannot be undone but can
    # fail (a full disk, /dev/full), and then no regular file has been replaced yet;
    # the renames of the regular files, which hardly fail, come last
    pending.sort(key=lambda s: not (s.special or _is_special(s.path)))
    for k, s in enumerate(pending):
        try:
            s.commit()
        except OutputError:
            for rest in pending[k + 1:]:
                rest.discard()
            raise


def probe_writable(folder: str | Path) -> str | None:
    """Why a file cannot be created in ``folder``, or None if it can.

    Tried for real: ``os.access`` says yes to root on a read-only file system or in /proc.

    Parameters
    ----------
    folder : str or Path
        The folder.

    Returns
    -------
    str or None
        The reason, or None.
    """
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".workbench-probe.{os.getpid()}.", suffix=".tmp", dir=folder)
    except OSError as exc:
        return exc.strerror or str(exc)
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(tmp)
    return None
