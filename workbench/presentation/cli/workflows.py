"""The workflow commands: optimize, compare, report, tune, sweep and keys."""

from __future__ import annotations

import os
import sys
from pathlib import Path

from workbench.errors import InputError
from workbench.presentation.cli.analyses import _parse_disturbance
from workbench.presentation.cli.outputs import (
    FIGURE_FORMATS,
    _after_commit,
    _check_output,
    _progress,
    _show,
    safe_file_name,
)

#: The most designs a report compares (its comparison and envelope pages).
MAX_REPORT_DESIGNS = 4

def _cmd_optimize(args, design) -> dict:
    import math

    from workbench.synthesis.search import default_constraints, optimize, write_design

    for opt, name in ((args.save, "--save"), (args.save_direct, "--save-direct")):
        _check_output(opt, option=name, formats=(".toml",))
    if args.schedule or args.robust:  # --robust alone: fixed gains over the envelope, for the box
        return _optimize_schedule(args, design)
    if not 0 < args.lower < 1:
        raise InputError("must be between 0 and 1 (U_lo / U0)", source="--lower", value=args.lower)
    x0 = _parse_disturbance(args.disturbance)
    if not any(x0):
        raise InputError("the disturbance must not be zero", source="--disturbance", value=args.disturbance)
    cons = default_constraints(design, lower=args.lower, decay_max_factor=args.decay_max,
                               damping_deg=args.damping, disturbance=x0,
                               delta_max=None if args.delta_max is None else math.radians(args.delta_max))
    if args.decay_max <= 1:
        raise InputError("must be > 1 (times the decay floor 1/T_C)", source="--decay-max", value=args.decay_max)
    r = optimize(design, cons, direct=not args.no_direct)
    if args.save:
        write_design(r, args.save)
    if args.save_direct and r.direct_search:
        write_design(r, args.save_direct, which="direct")
    _show(args, r.text(), lambda: r.plot().figure)
    if args.save and args.json_path != "-":
        _after_commit(f"optimised design written to {args.save}")
    return r.to_dict()


def _optimize_schedule(args, design) -> dict:
    """``optimize --schedule``: a scheduled autopilot over the envelope, certified and verified."""
    import math

    from workbench.synthesis.schedule import ScheduleRequirements, design_schedule, ramp_profile, write_schedule
    from workbench.timedomain.profile import parse_speed_profile

    if args.save_direct:
        raise InputError("the envelope synthesis has no direct search", source="--save-direct", value=args.save_direct)
    try:
        lo, hi = (float(x) for x in args.envelope.split(","))
    except ValueError:
        raise InputError("expected LO,HI (U/U0), e.g. 0.35,2.0", source="--envelope", value=args.envelope) from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < 1 < hi <= 10):
        raise InputError("must hold U0: 0 < LO < 1 < HI <= 10 (U/U0)", source="--envelope", value=args.envelope)
    x0 = _parse_disturbance(args.disturbance)
    if not any(x0):
        raise InputError("the disturbance must not be zero", source="--disturbance", value=args.disturbance)
    req = ScheduleRequirements(envelope=(lo, hi), decay_per_length=args.decay_per_length,
                               damping_deg=75.0 if args.damping is None else args.damping,
                               delta_max=design.delta_sat if args.delta_max is None else math.radians(args.delta_max),
                               disturbance=tuple(float(v) for v in x0), rate=args.rate, robust=args.robust,
                               fixed_gains=not args.schedule)
    ramp = parse_speed_profile(ramp_profile(req), design.U0, source="--rate")  # the ramp it will fly, checked now
    from workbench.timedomain.simulate import MAX_STEPS

    if (ramp.duration + 600.0) / 4.0 > MAX_STEPS:  # the verification's steps are at most 4 s
        raise InputError(f"the verification's ramp {lo:g} -> {hi:g} -> {lo:g} U0 at this rate lasts "
                         f"{ramp.duration:.3g} s, more than {MAX_STEPS:,} steps can fly: at least "
                         f"{2 * (hi - lo) * design.U0 / (4.0 * MAX_STEPS - 600.0):.2g} m/s^2", source="--rate",
                         value=args.rate)
    if args.robust and not any(b > 0 for _, b in design.vehicle.bands):
        raise InputError("the vehicle file gives no coefficient band to be robust to", source="--robust", value=True)
    r = design_schedule(design, req)
    saved = bool(args.save and r.certified)
    if saved:
        write_schedule(r, args.save)
    _show(args, r.text(), lambda: r.plot().figure)
    if args.save and args.json_path != "-":
        what = "scheduled design" if args.schedule else "fixed-gain design"
        _after_commit(f"{what} written to {args.save}" if saved else
                      f"no gains were certified: nothing written to {args.save}")
    return {**r.to_dict(), "saved": args.save if saved else None}


def _cmd_compare(args, _design) -> dict:
    from workbench.model.design import load_design
    from workbench.synthesis.compare import compare

    _check_output(args.figure, option="--figure", formats=FIGURE_FORMATS)
    designs = [load_design(p, args.overrides) for p in args.designs]
    with _progress() as bar:
        cmp = compare(designs, tolerance=args.tolerance, robust=args.robust, envelope=args.envelope, progress=bar)
    _show(args, cmp.text(), lambda: cmp.plot().figure)
    return cmp.to_dict()


def _cmd_report(args, _design) -> dict:
    from workbench.model.design import load_design

    if len(args.designs) > MAX_REPORT_DESIGNS:
        raise InputError(f"a report compares at most {MAX_REPORT_DESIGNS} designs (its comparison pages have room "
                         f"for no more); got {len(args.designs)}", source="report", key="DESIGN")
    designs = [load_design(p, args.overrides) for p in args.designs] if args.designs else \
        [load_design(None, args.overrides)]
    if args.output:
        out = _check_output(args.output, option="--output", formats=(".pdf",))
    else:
        if Path("reports").exists() and not Path("reports").is_dir():
            raise InputError("the default output folder 'reports' is a file here: give -o PATH.pdf",
                             source="--output", value="reports")
        out = _check_output(str(Path("reports") / f"{safe_file_name(designs[0].name)}.pdf"), option="--output",
                            formats=(".pdf",), make_folder=True)
    if args.folds and designs[0].gain_schedule is not None:
        raise InputError("fold curves are continued in (U/U0, T_C') for fixed gains at each T_C'; "
                         "the first design is a gain schedule", source="--folds")
    from workbench.presentation.report import build_report

    summary = (_run_sweep(args.sweep, option=f"--sweep {args.sweep}", progress=not args.quiet)[0]
               if args.sweep else None)
    _, v = build_report(designs, out, quick=args.quick, progress=not args.quiet, sweep=summary, folds=args.folds)
    if args.json_path != "-":
        print(v)
        _after_commit(f"report written to {out}")
    return {"designs": [d.to_dict() for d in designs], "report": str(out), "verdict": v}


_GUI_HELP = ("to get a GUI toolkit: 'apt install python3-tk' (Debian/Ubuntu; then MPLBACKEND=TkAgg), "
             "or pip install 'workbench[gui]' (PyQt6; on Debian also apt install libxcb-cursor0 "
             "libxcb-icccm4 libxcb-keysyms1; then MPLBACKEND=QtAgg); in Jupyter use "
             "workbench.tune.Tuner with %matplotlib widget (pip install ipympl)")


def _gui_problem(backend: str) -> str | None:
    """Why an interactive window cannot open with ``backend``, or None if it can."""
    import importlib.util
    import subprocess

    b = backend.lower()
    headless = b in ("agg", "pdf", "svg", "ps", "cairo", "template")
    if sys.platform.startswith("linux") and (headless or b.startswith(("tk", "qt", "gtk", "wx"))) \
            and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        # without a display matplotlib falls back to Agg even where Tk is installed:
        # the display is what is missing, not a toolkit
        return "no display (DISPLAY is not set: run it on a desktop or over ssh -X)"
    if headless or b.startswith("module://matplotlib_inline"):
        return f"matplotlib's backend is {backend!r}, which opens no window"
    if b.startswith("tk"):
        if importlib.util.find_spec("tkinter") is None:
            return "this Python has no tkinter (the TkAgg backend needs it)"
        probe = "import tkinter; tkinter.Tk().destroy()"
    elif b.startswith("qt"):
        mods = [m for m in ("PyQt6", "PySide6", "PyQt5", "PySide2") if importlib.util.find_spec(m)]
        if not mods:
            return "no Qt binding is installed (the QtAgg backend needs PyQt6, PySide6, PyQt5 or PySide2)"
        probe = f"from {mods[0]}.QtWidgets import QApplication; QApplication([])"
    else:
        return None
    try:  # in a child process: a Qt platform plugin that cannot load aborts the process
        r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"the {backend} toolkit did not start ({type(exc).__name__})"
    if r.returncode != 0:
        last = (r.stderr.strip().splitlines() or ["it exited with status %d" % r.returncode])[-1]
        return f"the {backend} toolkit cannot open a window: {last[:160]}"
    return None


def _cmd_tune(args, design) -> dict:
    import matplotlib

    backend = matplotlib.get_backend()
    problem = _gui_problem(backend)
    if problem:
        hint = ("in Jupyter use workbench.tune.Tuner with %matplotlib widget (pip install ipympl)"
                if problem.startswith("no display") else _GUI_HELP)
        raise InputError(f"{problem}; {hint}", source="tune")
    import matplotlib.pyplot as plt

    from workbench.presentation.tune import Tuner

    if args.folds and design.gain_schedule is not None:
        raise InputError("fold curves are continued in (U/U0, T_C') for fixed gains at each T_C'; "
                         "this design is a gain schedule", source="--folds")
    tuner = Tuner(design, save_path=args.save, folds=bool(args.folds))
    if matplotlib.get_backend().lower() != backend.lower():  # matplotlib fell back silently
        raise InputError(f"matplotlib could not start the {backend} backend; {_GUI_HELP}", source="tune")
    plt.show()
    return {"design": tuner.design.to_dict()}


def _cmd_serve(args, design) -> dict:
    """``workbench serve``: the tuner's web app on ``--host``:``--port`` until interrupted."""
    import ipaddress
    import socket

    if args.folds and design.gain_schedule is not None:
        raise InputError("fold-of-cycles curves are not computed for a gain schedule; leave out --folds",
                         source="--folds")
    if not 1 <= args.port <= 65535:
        raise InputError(f"{args.port} is not a TCP port; give one from 1 to 65535", source="--port")
    host = str(args.host).strip()
    try:
        ipaddress.ip_address(host)
    except ValueError:
        if host != "localhost":
            raise InputError(f"{host!r} is not an IP address of this machine (or localhost)", source="--host") from None
    try:
        with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as probe:
            probe.bind((host, args.port))
    except OSError as exc:
        raise InputError(f"cannot listen on {host}:{args.port} ({exc.strerror or exc}); choose another --port "
                         "or --host", source="--port") from None
    try:
        import bokeh  # noqa: F401
    except ImportError:
        raise InputError("the web app needs Bokeh: pip install '.[web]' (or pip install bokeh)",
                         source="serve") from None
    from workbench.presentation.web import serve

    print(f"workbench: the tuner of {design.name} at http://{'[' + host + ']' if ':' in host else host}:{args.port}/ "
          "(ctrl+c stops it)", flush=True)
    serve(design, port=args.port, host=host, open_browser=not args.no_browser, folds=bool(args.folds))
    return {"design": design.to_dict()}


def _run_sweep(spec_path: str, *, option: str, store_path=None, workers=None, scheduler=None,
               progress: bool = True, csv_path=None):
    """Check, run (or resume) and summarize the sweep of ``spec_path``: every input
    checked before any case runs (the spec, the store, the engine).  Returns
    (summary, store path); ``csv_path`` also exports the cases."""
    import sqlite3

    from workbench._atomic import _is_special
    from workbench.synthesis.executors import make_executor
    from workbench.synthesis.store import SweepStore
    from workbench.synthesis.sweep import case_rows, load_spec, run_sweep, summarize, write_csv

    sp = Path(spec_path)
    if not sp.is_file():
        raise InputError("is a folder, not a sweep specification" if sp.is_dir() else
                         "is not a regular file (a FIFO, socket or device); give a sweep specification TOML"
                         if sp.exists() else "no such file (a sweep specification TOML)", source=option)
    spec = load_spec(spec_path)
    store_path = Path(store_path) if store_path else Path(spec_path).with_suffix(".sqlite")
    if store_path.is_dir() or not (store_path.parent if str(store_path.parent) else Path(".")).is_dir():
        raise InputError("must be a file in an existing folder", source="--store", value=str(store_path))
    if _is_special(store_path):
        raise InputError("must be a regular file (the store is a database)", source="--store", value=str(store_path))
    # the engine first: a scheduler that cannot be used must leave no new store behind
    ex = make_executor(workers=workers, scheduler=scheduler)
    try:
        try:
            store = SweepStore(store_path)
        except (sqlite3.DatabaseError, ValueError) as exc:
            raise InputError(f"is not a sweep store ({exc})", source="--store", value=str(store_path)) from None
        try:
            run = run_sweep(spec, store, ex, progress=progress)
            summary = summarize(spec, store, run=run, executor=ex)
            if csv_path:
                write_csv(case_rows(spec, store), csv_path)
        finally:
            store.close()
    finally:
        ex.close()
    return summary, store_path


def _cmd_sweep(args, _design) -> dict:
    if args.workers is not None and not 1 <= args.workers <= 1024:
        raise InputError("must be a whole number from 1 to 1024", source="--workers", value=args.workers)
    if args.workers is not None and args.scheduler:
        raise InputError("give either --workers (local processes) or --scheduler (a Dask cluster), not both",
                         source="--scheduler", value=args.scheduler)
    _check_output(args.csv, option="--csv", formats=(".csv",))
    summary, store_path = _run_sweep(args.spec, option=args.spec, store_path=args.store, workers=args.workers,
                                     scheduler=args.scheduler, progress=not args.quiet and args.json_path != "-",
                                     csv_path=args.csv)
    run = summary.run
    _show(args, summary.text(), lambda: summary.plot().figure)
    if args.json_path != "-":
        _after_commit(f"{run.computed + run.reused} cases in {store_path}"
                      + (f"; CSV written to {args.csv}" if args.csv else ""))
    if run.errors:
        _after_commit(f"workbench: {run.errors} case(s) failed with an internal error (stored with the message; "
                      "a bug: please report it)")
    return summary.to_dict()


def _cmd_keys(args, _design) -> dict:
    from workbench.model.design import key_table, keys_text

    if args.json_path != "-":
        print(keys_text())
    return {"keys": [dict(zip(("key", "unit", "default", "allowed", "meaning"), row, strict=True))
                     for row in key_table()]}
