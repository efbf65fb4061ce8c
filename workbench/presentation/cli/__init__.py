"""The ``workbench`` command line.

Commands print a short human-readable summary, or write the JSON of
``docs/conventions.md`` and ``docs/json.md`` with ``--json PATH`` (``-`` for standard
output).  Bad input of any kind gives one line on standard error and exit status 2;
output files are only written, atomically, after everything has been computed.

Commands that only compute (``eig``, ``crossings``, ``map`` without a figure) import
neither python-control nor matplotlib, so they start in about the time numpy does.
"""

from __future__ import annotations

import contextlib
import importlib
import os
import sys

from workbench.errors import InputError
from workbench.presentation.cli.outputs import (  # noqa: F401  (safe_file_name, MAX_NAME_BYTES: the report's)
    _NOTES,
    FIGURE_FORMATS,
    MAX_NAME_BYTES,
    _check_out_dir,
    _check_output,
    _emit_json,
    safe_file_name,
)
from workbench.presentation.cli.parser import _parser

__all__ = ["main"]


#: Each command's function as (module of this package, name), imported when it runs, so
#: that ``workbench crossings`` imports no other command's module.
_COMMANDS = {name: ("analyses", f"_cmd_{name}") for name in
             ("eig", "crossings", "simulate", "verify", "cycles", "tolerance", "margins", "robust", "map",
              "study")}
_COMMANDS.update({name: ("workflows", f"_cmd_{name}") for name in
                  ("optimize", "compare", "report", "tune", "serve", "sweep", "keys")})


def _command(name: str):
    """The function of command ``name`` (a callable put in the table is used as it is)."""
    entry = _COMMANDS[name]
    if callable(entry):
        return entry
    module, attr = entry
    return getattr(importlib.import_module(f"{__name__}.{module}"), attr)


def __getattr__(name: str):
    """The workflows' GUI checks, still importable from here."""
    if name in ("_gui_problem", "_GUI_HELP"):
        from workbench.presentation.cli import workflows

        return getattr(workflows, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``workbench`` console script.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0, or 2 for bad input (one line on standard error).
    """
    parser = _parser()
    args = parser.parse_args(argv)
    design = None
    try:
        from workbench._atomic import transaction

        json_path = getattr(args, "json_path", None)
        _check_output(json_path, option="--json")
        if getattr(args, "figure", None):
            _check_output(args.figure, option="--figure", formats=FIGURE_FORMATS)
        if getattr(args, "out_dir", None) is not None:
            _check_out_dir(args.out_dir)
        from workbench.model.design import load_design

        several = ("compare", "report", "sweep", "keys")  # no single design, or their own
        design = None if args.command in several else load_design(args.design, args.overrides)
        _NOTES.clear()
        # every output of a command is committed together, or none; the tuner is
        # interactive, and its buttons write when clicked, so it runs outside
        with transaction() if args.command not in ("tune", "serve") else contextlib.nullcontext():
            obj = _command(args.command)(args, design)
            if json_path and json_path != "-":
                _emit_json(obj, json_path)
            if json_path == "-":  # before the files are committed: a full stdout leaves none
                try:
                    _emit_json(obj, json_path)
                    sys.stdout.flush()
                except BrokenPipeError:
                    raise
                except OSError as exc:
                    from workbench.errors import OutputError

                    raise OutputError("standard output", exc) from None
        for note in _NOTES:
            print(note)
    except InputError as exc:
        if exc.source is None and design is not None:  # e.g. uncontrollable: name the file
            from workbench.model.design import DESIGN_KEYS

            src = (design.source_of(exc.key) if exc.key in DESIGN_KEYS and exc.key in design.overridden
                   else f"{design.source} (vehicle {design.vehicle.path})")
            exc = InputError(exc.reason, source=src, key=exc.key, value=exc.value)
        print(f"workbench: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("workbench: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `workbench ... | head`: the reader has gone, quietly
        with contextlib.suppress(OSError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except Exception as exc:  # a bug: still one line, and a way to see the traceback
        if os.environ.get("WORKBENCH_DEBUG"):
            raise
        print(f"workbench: internal error: {type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"
              " (a bug: please report it; WORKBENCH_DEBUG=1 shows the traceback)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
