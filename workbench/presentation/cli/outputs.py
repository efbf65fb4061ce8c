"""What the commands write: output paths checked before any work, JSON and figures written
atomically, notes printed after the files are committed."""

from __future__ import annotations

import contextlib
import json
import os
import sys
from pathlib import Path

from workbench.errors import InputError

FIGURE_FORMATS = (".png", ".pdf", ".svg")


def safe_file_name(name: str, *, limit: int = 120) -> str:
    """A file name made from a design's ``name``: letters, digits, '.', '-' and '_' only,
    no leading dot, at most ``limit`` characters (so ``--set name=../../x`` or an absolute
    name cannot leave the output folder).

    Parameters
    ----------
    name : str
        Any text.
    limit : int
        The longest name returned (characters).

    Returns
    -------
    str
        The safe name (``"design"`` if nothing is left).
    """
    import re

    safe = re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("._")[:limit]
    return safe or "design"


#: The longest output file name accepted (bytes): the staged temporary name adds to it,
#: and file systems allow 255.
MAX_NAME_BYTES = 200


def _check_output(path: str | None, *, option: str, formats=None, make_folder: bool = False) -> Path | None:
    """Refuse an output path before any work is done."""
    if path is None:
        return None
    if path == "-":
        if option == "--json":
            return None
        raise InputError("'-' (standard output) is only for --json; give a file name", source=option, value=path)
    p = Path(path)
    if len(p.name.encode()) > MAX_NAME_BYTES:
        raise InputError(f"the file name is {len(p.name.encode())} bytes; at most {MAX_NAME_BYTES}", source=option,
                         value=path if len(path) < 80 else path[:77] + "...")
    if make_folder and not p.parent.exists():
        p.parent.mkdir(parents=True, exist_ok=True)
    if formats and p.suffix.lower() not in formats:
        raise InputError(f"unsupported format; use one of {', '.join(formats)}", source=option,
                         value=path)
    from workbench._atomic import _is_special, probe_writable

    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"folder {str(parent)!r} does not exist", source=option, value=path)
    if p.is_dir():
        raise InputError("is a folder, not a file", source=option, value=path)
    if _is_special(p):  # /dev/null, a terminal, a pipe: written directly
        if not os.access(p, os.W_OK):
            raise InputError("is not writable", source=option, value=path)
        import stat

        if stat.S_ISFIFO(p.stat().st_mode):  # a FIFO nobody reads would block the write forever
            try:
                os.close(os.open(p, os.O_WRONLY | os.O_NONBLOCK))
            except OSError:
                raise InputError("is a FIFO with no reader (the write would wait forever)", source=option,
                                 value=path) from None
        return p
    why = probe_writable(parent)
    if why:
        raise InputError(f"cannot create a file in folder {str(parent)!r}: {why}", source=option,
                         value=path)
    return p


def _atomic_write_text(path: Path, text: str) -> None:
    from workbench._atomic import atomic_write

    atomic_write(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


def _emit_json(obj: dict, path: str | None) -> None:
    text = json.dumps(obj, indent=2, allow_nan=False) + "\n"
    if path == "-":
        sys.stdout.write(text)
    else:
        _atomic_write_text(Path(path), text)


_NOTES: list[str] = []


def _after_commit(message: str) -> None:
    """Say that something was written, once it really has been (after the commit)."""
    _NOTES.append(message)


def _figure(make, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from workbench.presentation.plots import save_figure

    fig = make()
    save_figure(fig, path)
    plt.close(fig)
    return fig


@contextlib.contextmanager
def _progress():
    """The package's one progress bar for a long command: on standard error when it is
    a terminal, nothing when piped; the line is ended however the command ends."""
    from workbench.progress import Progress

    bar = Progress(0, True)
    try:
        yield bar
    finally:
        bar.close()


def _show(args, text: str, make_figure) -> None:
    """Print a result's text (unless the JSON goes to standard output) and write its
    figure if one was asked for: the shape every analysis command shares."""
    if args.json_path != "-":
        print(text)
    if getattr(args, "figure", None):
        _figure(make_figure, args.figure)
        if args.json_path != "-":
            _after_commit(f"figure written to {args.figure}")


def _check_out_dir(path: str) -> None:
    """An output folder must exist and take new files: checked before any work."""
    from workbench._atomic import probe_writable

    if not Path(path).is_dir():
        raise InputError("folder does not exist", source="--out-dir", value=path)
    why = probe_writable(path)
    if why:
        raise InputError(f"cannot create files here: {why}", source="--out-dir", value=path)
