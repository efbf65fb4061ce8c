"""The ``workbench`` command line.

Commands print a short human-readable summary, or write the JSON of
``docs/conventions.md`` and ``docs/json.md`` with ``--json PATH`` (``-`` for standard
output).  Bad input of any kind gives one line on standard error and exit status 2;
output files are only written, atomically, after everything has been computed.

Commands that only compute (``eig``, ``crossings``, ``map`` without a figure) import
neither python-control nor matplotlib, so they start in about the time numpy does.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import sys
from pathlib import Path

from workbench.constants import SIMULATION_DURATION
from workbench.constants import STANDARD_HEAVE_DISTURBANCE as W0  # m/s, the paper's
from workbench.errors import InputError

__all__ = ["main"]

FIGURE_FORMATS = (".png", ".pdf", ".svg")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2 (argparse's own code)
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def _float(name: str, hi: float = 1e6, lo: float | None = None):
    def conv(text: str) -> float:
        import math

        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not math.isfinite(v) or v <= 0:
            raise argparse.ArgumentTypeError(f"{name} must be a finite number > 0, got {text!r}")
        if lo is not None and v < lo:
            raise argparse.ArgumentTypeError(f"{name} must be at least {lo:g}, got {text!r}")
        if v > hi:
            raise argparse.ArgumentTypeError(f"{name} must be at most {hi:g}, got {text!r}")
        return v

    return conv


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("design", nargs="?", metavar="DESIGN",
                   help="design TOML file (default: the built-in SUBOFF baseline)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a design parameter (repeatable), e.g. --set z_GB=0.12")
    p.add_argument("--json", dest="json_path", metavar="PATH",
                   help="write the machine-readable result to PATH ('-' for standard output)")


def _tc(p: argparse.ArgumentParser) -> None:
    """The ``--tc`` option, the same for every command that takes it."""
    from workbench.model.design import T_C_RANGE  # --tc takes the design key's bounds

    p.add_argument("--tc", type=_float("--tc", hi=T_C_RANGE[1], lo=T_C_RANGE[0]), metavar="T",
                   help="T_C' (default: the design's)")


def _out(p: argparse.ArgumentParser, what: str, *, dest: str = "figure", old: str = "--figure",
         formats: str = "(.png, .pdf, .svg)", **kw) -> None:
    """``-o/--output PATH``: the one output option of every command (the older long name
    of each command, ``--figure``, ``--out-dir`` or ``--output``, still works)."""
    names = ["-o", "--output"] + ([old] if old != "--output" else [])
    p.add_argument(*names, dest=dest, metavar=kw.pop("metavar", "PATH"), help=f"{what} {formats}".strip(), **kw)


_EXAMPLES = {
    "eig": ["workbench eig --u-ratio 1.03", "workbench eig designs/suboff-lqr.toml --tc 6 -o eig.png"],
    "crossings": ["workbench crossings", "workbench crossings designs/suboff-high-zgb.toml --tc 10 --json -"],
    "simulate": ["workbench simulate --u-ratio 0.52 --tc 10 -o cycle.png",
                 "workbench simulate --disturbance theta=0.1,z=1 --duration 4000"],
    "cycles": ["workbench cycles --tc 10 -o cycles.png", "workbench cycles --along-tc 0.6"],
    "tolerance": ["workbench tolerance -o tolerance.png", "workbench tolerance --speeds 30 --json -"],
    "verify": ["workbench verify -o reports/", "workbench verify --quick -o /tmp/v"],
    "optimize": ["workbench optimize --save designs/suboff-optimized.toml"],
    "compare": ["workbench compare designs/suboff-baseline.toml designs/suboff-lqr.toml --tolerance"],
    "report": ["workbench report", "workbench report designs/suboff-baseline.toml designs/suboff-lqr.toml -o two.pdf"],
    "tune": ["workbench tune", "workbench tune designs/suboff-slow.toml"],
    "sweep": ["workbench sweep designs/sweeps/suboff-uncertainty.toml -o unc.png --csv unc.csv"],
    "study": ["workbench study metacentric -o zgb.png"],
    "map": ["workbench map -o map.png", "workbench map --family z_GB=0.03,0.06,0.12 -o zgb.png",
            "workbench map --set alpha=1 --set U0=4.5 --json map.json"],
    "keys": ["workbench keys"],
}


def _epilog(command: str) -> str:
    lines = ["examples:"] + [f"  {e}" for e in _EXAMPLES.get(command, [])]
    if command not in ("keys", "sweep"):
        lines += ["", "design keys for --set KEY=VALUE: 'workbench keys' lists each with its unit, default "
                  "and bounds"]
    return "\n".join(lines)


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="workbench", description="Dive-plane stability workbench: how far a "
                "submarine's depth autopilot can be pushed before it loses stability.")
    from workbench import __version__

    p.add_argument("--version", action="version", version=f"workbench {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    add = sub.add_parser

    def add_parser(name, **kw):  # every command gets its examples and the pointer to 'keys'
        return add(name, epilog=_epilog(name), formatter_class=argparse.RawDescriptionHelpFormatter, **kw)

    sub.add_parser = add_parser

    e = sub.add_parser("eig", help="closed-loop eigenvalues at one speed ratio")
    _common(e)
    e.add_argument("--u-ratio", type=_float("--u-ratio", 10.0), default=1.0, metavar="R",
                   help="speed ratio U/U0 (default 1)")
    _tc(e)
    _out(e, "write the eigenvalues in the complex plane")

    c = sub.add_parser("crossings", help="every crossing of the imaginary axis along U/U0")
    _common(c)
    _tc(c)

    s_ = sub.add_parser("simulate", help="nonlinear simulation at one speed ratio")
    _common(s_)
    s_.add_argument("--u-ratio", type=_float("--u-ratio", 10.0), default=1.0, metavar="R",
                    help="speed ratio U/U0 (default 1, as for eig)")
    _tc(s_)
    s_.add_argument("--disturbance", default=f"w={W0:g}", metavar="STATE=VALUE[,...]",
                    help=f"initial disturbance, e.g. w={W0:g} (m/s, the paper's) or theta=0.1,z=1 "
                         "(theta in rad, q in rad/s, z in m)")
    s_.add_argument("--duration", type=_float("--duration"), default=SIMULATION_DURATION, metavar="S",
                    help=f"length of the run in s (default {SIMULATION_DURATION:g}; extended while still growing)")
    s_.add_argument("--depth-limit", type=_float("--depth-limit"), default=100.0, metavar="M",
                    help="|z| in m beyond which the run counts as departed (default 100)")
    s_.add_argument("--no-drag", action="store_true", help="leave out the cross-flow drag")
    _out(s_, "write the time histories")
    s_.add_argument("--series", action="store_true", help="include the time series in the JSON")

    cy = sub.add_parser("cycles", help="limit-cycle branches from every Hopf point, through their folds")
    _common(cy)
    _tc(cy)
    cy.add_argument("--max-amplitude", type=_float("--max-amplitude", 89.0), default=60.0, metavar="DEG",
                    help="end a branch at this pitch amplitude (deg, default 60)")
    cy.add_argument("--no-drag", action="store_true", help="leave out the cross-flow drag")
    cy.add_argument("--along-tc", type=_float("--along-tc", 10.0, lo=0.01), metavar="U_RATIO",
                    help="continue in T_C' instead, at this fixed U/U0 (over the map's T_C' range)")
    _out(cy, "write the branches")

    to = sub.add_parser("tolerance", help="the smallest pitch and heave disturbance not rejected, along U/U0")
    _common(to)
    _tc(to)
    to.add_argument("--speeds", type=int, default=12, metavar="N", help="speeds sampled (default 12, 1-60)")
    to.add_argument("--duration", type=_float("--duration", 20000.0), default=SIMULATION_DURATION, metavar="S",
                    help=f"length of each run in s (default {SIMULATION_DURATION:g})")
    _out(to, "write the tolerance figure")

    v = sub.add_parser("verify", help="the paper's verification tables and figures for a design")
    _common(v)
    _tc(v)
    v.add_argument("-o", "--output", "--out-dir", dest="out_dir", required=True, metavar="DIR",
                   help="folder for tables.json, tables.txt, amplitude.json, rootlocus.json, l1.json, l1.png, "
                        "amplitude.png and rootlocus.png")
    v.add_argument("--quick", action="store_true", help="fewer simulations and orbits")

    o = sub.add_parser("optimize", help="robust gain search (LMIs) for a larger stable speed range")
    _common(o)
    o.add_argument("--lower", type=_float("--lower"), default=0.8, metavar="R",
                   help="lower end U_lo/U0 of the interval kept fixed (default 0.8)")
    o.add_argument("--decay-max", type=_float("--decay-max"), default=2.0, metavar="F",
                   help="nominal poles no faster than F times 1/T_C (default 2)")
    o.add_argument("--damping", type=_float("--damping", 89.0), metavar="DEG",
                   help="nominal poles within DEG of the negative real axis")
    o.add_argument("--delta-max", type=_float("--delta-max", 89.0), metavar="DEG",
                   help="plane deflection bound for the disturbance (deg; default: the "
                        "saturation angle delta_sat)")
    o.add_argument("--disturbance", default=f"w={W0:g}", metavar="STATE=VALUE[,...]",
                   help=f"disturbance state defining the ellipsoid (default w={W0:g} m/s)")
    o.add_argument("--save", metavar="PATH", help="write the optimised design (gains explicit) here")
    o.add_argument("--save-direct", metavar="PATH", help="write the direct-search design here")
    _out(o, "write the stable speed ranges of the search")
    o.add_argument("--no-direct", action="store_true", help="skip the direct search")

    c2 = sub.add_parser("compare", help="overlay and tabulate several designs")
    c2.add_argument("designs", nargs="+", metavar="DESIGN", help="design TOML files")
    c2.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="override a parameter of every design")
    c2.add_argument("--json", dest="json_path", metavar="PATH", help="write the comparison JSON")
    _out(c2, "write the overlaid maps")
    c2.add_argument("--tolerance", action="store_true",
                    help="also the disturbance each design survives (nonlinear; a few seconds per design)")

    rp = sub.add_parser("report", help="the PDF design report (the main job)")
    rp.add_argument("designs", nargs="*", metavar="DESIGN",
                    help="design files (default: the built-in baseline); the first is reported in "
                         "detail, all are overlaid on the map")
    rp.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="override a parameter of every design")
    _out(rp, "PDF to write (default reports/NAME.pdf, NAME the design's name made a safe file name)",
         dest="output", old="--output", formats="")
    rp.add_argument("--quick", action="store_true", help="fewer simulations and orbits")
    rp.add_argument("--quiet", action="store_true", help="no progress bar")
    rp.add_argument("--json", dest="json_path", metavar="PATH", help="write a JSON summary")
    rp.add_argument("--sweep", metavar="SPEC", help="run (or resume) this sweep and add its page")

    tu = sub.add_parser("tune", help="interactive tuning of alpha, z_GB, T_C' and U0 on the live map")
    tu.add_argument("design", nargs="?", metavar="DESIGN",
                    help="design TOML file (default: the built-in SUBOFF baseline)")
    tu.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="override a design parameter (repeatable)")
    tu.add_argument("--save", metavar="PATH", help="where 'Save design' writes (default designs/NAME-tuned.toml)")

    sw = sub.add_parser("sweep", help="design-space sweep and coefficient uncertainty, resumable, on all cores "
                                      "or a Dask cluster")
    sw.add_argument("spec", metavar="SPEC", help="sweep specification TOML (see workbench.synthesis.sweep)")
    sw.add_argument("--store", metavar="PATH",
                    help="SQLite store of finished cases (default: SPEC with the suffix .sqlite); a killed "
                         "sweep resumes from it")
    sw.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: all CPUs; 1: serial)")
    sw.add_argument("--scheduler", metavar="ADDRESS", help="run on a Dask cluster, e.g. tcp://10.0.0.5:8786")
    sw.add_argument("--json", dest="json_path", metavar="PATH",
                    help="write the summary to PATH ('-' for standard output)")
    _out(sw, "write the probability of stability and the tornado chart")
    sw.add_argument("--csv", metavar="PATH", help="export the stored cases of this sweep as CSV")
    sw.add_argument("--quiet", action="store_true", help="no progress bar")

    ks = sub.add_parser("keys", help="every design key (for design files and --set) with its unit, default and bounds")
    ks.add_argument("--json", dest="json_path", metavar="PATH",
                    help="write the keys as JSON to PATH ('-' for standard output)")

    st = sub.add_parser("study", help="the paper's Section 5 parameter studies")
    st.add_argument("study", choices=["speed", "metacentric", "bowplanes", "lowspeed", "planes", "trim"],
                    help="speed (Fig. 7), metacentric (Fig. 8), bowplanes (Fig. 9), "
                         "lowspeed (Figs 10-12), planes (Fig. 14), trim (Section 5.3, Fig. 15)")
    _common(st)
    _out(st, "write the study figure")

    m = sub.add_parser("map", help="bifurcation map T_C' against U/U0")
    _common(m)
    _out(m, "write the map figure")
    m.add_argument("--family", metavar="PARAM=V1,V2,...",
                   help="overlay maps for several values of U0, z_GB, alpha, plane_scale, C_D or delta_sat")
    m.add_argument("--regions", action="store_true",
                   help="include the region grid in the JSON")
    m.add_argument("--folds", action="store_true",
                   help="also trace the curves of folds of cycles (LPC) from every generalized Hopf point, "
                        "in the model without drag (about 20 s)")
    m.add_argument("--loss", action="store_true",
                   help=f"also simulate the standard {W0:g} m/s heave disturbance in every linearly stable "
                        "cell and hatch where it is not rejected (the paper's Fig. 14; about 20 s)")
    return p


# -- output -------------------------------------------------------------------------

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


# -- commands -----------------------------------------------------------------------

_NOTES: list[str] = []


def _after_commit(message: str) -> None:
    """Say that something was written, once it really has been (after the commit)."""
    _NOTES.append(message)


def _cmd_eig(args, design) -> dict:
    from workbench.linear.eigen import eigenvalues_at

    pe = eigenvalues_at(design, args.u_ratio, T_C=args.tc)
    _show(args, pe.text(), lambda: pe.plot().figure)
    return pe.to_dict()


def _cmd_crossings(args, design) -> dict:
    from workbench.bifurcation.normal_form import with_normal_forms
    from workbench.linear.crossings import find_crossings

    cs, nfs = with_normal_forms(find_crossings(design, T_C=args.tc))
    if args.json_path != "-":
        print(cs.text())
    out = cs.to_dict()
    out["crossings"] = [nf.to_dict() for nf in nfs]  # the contract's keys and more
    return out


_STATE_INDEX = {"theta": 0, "w": 1, "q": 2, "z": 3, "z_I": 4}


def _parse_disturbance(text: str, n: int = 4) -> list[float]:
    """STATE=VALUE[,...] -> the initial state (n = 5 adds z_I, m s, with integral action)."""
    x0 = [0.0] * n
    names = "theta (rad), w (m/s), q (rad/s), z (m)" + (", z_I (m s)" if n == 5 else "")
    for part in text.split(","):
        name, sep, val = part.partition("=")
        name = name.strip()
        if not sep or name not in _STATE_INDEX or _STATE_INDEX[name] >= n:
            raise InputError(f"expected STATE=VALUE[,...] with STATE one of {names}",
                             source="--disturbance", value=text)
        try:
            v = float(val)
        except ValueError:
            raise InputError("values must be numbers", source="--disturbance", value=text) from None
        import math

        if not math.isfinite(v) or (name == "theta" and abs(v) >= math.pi / 2):
            raise InputError("must be finite (and |theta| < pi/2)", source="--disturbance", value=text)
        x0[_STATE_INDEX[name]] = v
    return x0


def _cmd_simulate(args, design) -> dict:
    from workbench.timedomain.simulate import simulate

    x0 = _parse_disturbance(args.disturbance, design.n_states)
    if abs(x0[3]) >= args.depth_limit:
        raise InputError(f"initial |z| must be below the depth limit {args.depth_limit:g} m",
                         source="--disturbance", value=args.disturbance)
    try:
        r = simulate(design, args.u_ratio, T_C=args.tc, x0=x0, duration=args.duration,
                     drag=not args.no_drag, depth_limit=args.depth_limit)
    except InputError as exc:
        if exc.key == "duration":
            raise InputError(exc.reason, source="--duration", value=args.duration) from None
        if exc.key == "x0":
            raise InputError(exc.reason, source="--disturbance", value=args.disturbance) from None
        raise
    _show(args, r.text(), lambda: r.plot().figure)
    return r.to_dict(series=args.series)


def _figure(make, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from workbench.presentation.plots import save_figure

    fig = make()
    save_figure(fig, path)
    plt.close(fig)
    return fig


def _cmd_verify(args, design) -> dict:
    import json as _json

    from workbench.bifurcation.maps import bifurcation_map
    from workbench.linear.eigen import eigen_sweep
    from workbench.paper.verification import amplitude_response, eigen_tables
    from workbench.presentation.plots import plot_l1

    out = Path(args.out_dir)
    T_C = design.T_C if args.tc is None else args.tc
    from workbench.constants import VERIFY_FULL, VERIFY_QUICK

    s = VERIFY_QUICK if args.quick else VERIFY_FULL
    tables = eigen_tables(design, T_C=args.tc, duration=s.table_duration)
    amp = amplitude_response(design, T_C=args.tc, n_sim=s.amplitude_speeds, orbit_steps=s.amplitude_orbit_steps,
                             duration=s.amplitude_duration)
    sweep = eigen_sweep(design, T_C=args.tc)
    bmap = bifurcation_map(design)
    files = {"tables.json": tables.to_dict(), "amplitude.json": amp.to_dict(),
             "rootlocus.json": sweep.to_dict(), "l1.json": bmap.to_dict()}
    for name, obj in files.items():
        _atomic_write_text(out / name, _json.dumps(obj, indent=2, allow_nan=False) + "\n")
    _atomic_write_text(out / "tables.txt", tables.text() + "\n")
    _figure(lambda: plot_l1(bmap).figure, out / "l1.png")
    _figure(lambda: amp.plot().figure, out / "amplitude.png")
    _figure(lambda: sweep.plot().figure, out / "rootlocus.png")
    if args.json_path != "-":
        print(tables.text())
        _after_commit(f"written to {out}: " + ", ".join(list(files) + ["tables.txt", "l1.png", "amplitude.png",
                                                                "rootlocus.png"]))
    return {"design": design.to_dict(), "T_C": T_C, "tables": tables.to_dict(),
            "files": sorted(list(files) + ["tables.txt", "l1.png", "amplitude.png", "rootlocus.png"])}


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


def _cmd_cycles(args, design) -> dict:
    from workbench.bifurcation.cycles import cycle_branches, cycle_branches_in_T_C

    if args.along_tc is not None:
        if args.tc is not None:
            raise InputError("give either --tc (branches in U/U0 at one T_C') or --along-tc (branches in "
                             "T_C' at one U/U0), not both", source="--along-tc", value=args.along_tc)
        cb = cycle_branches_in_T_C(design, args.along_tc, drag=not args.no_drag,
                                   max_amplitude_deg=args.max_amplitude)
    else:
        cb = cycle_branches(design, args.tc, drag=not args.no_drag, max_amplitude_deg=args.max_amplitude)
    _show(args, cb.text(), lambda: cb.plot().figure)
    return cb.to_dict()


def _cmd_tolerance(args, design) -> dict:
    from workbench.timedomain.tolerance import disturbance_tolerance

    if not 1 <= args.speeds <= 60:
        raise InputError("must be a whole number from 1 to 60", source="--speeds", value=args.speeds)
    with _progress() as bar:
        tol = disturbance_tolerance(design, args.tc, n_speeds=args.speeds, duration=args.duration, progress=bar)
    _show(args, tol.text(), lambda: tol.plot().figure)
    return tol.to_dict()


def _parse_family(text: str) -> tuple[str, list[float]]:
    from workbench.linear.maps import FAMILY_PARAMETERS

    name, sep, vals = text.partition("=")
    name = name.strip()
    if not sep or name not in FAMILY_PARAMETERS:
        raise InputError(f"expected PARAM=V1,V2,... with PARAM one of {', '.join(FAMILY_PARAMETERS)}",
                         source="--family", value=text)
    try:
        values = [float(v) for v in vals.split(",") if v.strip()]
    except ValueError:
        raise InputError("values must be numbers separated by commas", source="--family",
                         value=text) from None
    if not 1 <= len(values) <= 8:
        raise InputError("give 1 to 8 values", source="--family", value=text)
    return name, values


def _cmd_map(args, design) -> dict:
    from workbench.bifurcation.maps import bifurcation_map, map_family
    from workbench.linear.maps import MapFamily

    family = _parse_family(args.family) if args.family else None
    if family:
        fam = map_family(design, family[0], family[1], regions=bool(args.regions), strips=bool(args.figure))
        result, obj = fam, fam.to_dict()
    else:
        bmap = bifurcation_map(design, regions=bool(args.regions), codim2=True, strips=bool(args.figure))
        result, obj = bmap, bmap.to_dict(regions=bool(args.regions))
    folds = ()
    if args.folds:
        if family:
            raise InputError("goes with a single map, not with --family", source="--folds")
        from workbench.bifurcation.codim2 import fold_curves

        with _progress() as bar:
            folds = fold_curves(design, result, progress=bar)
        obj["boundaries"] = obj["boundaries"] + [c.to_dict() for c in folds]
    loss = None
    if args.loss:
        if family:
            raise InputError("goes with a single map, not with --family", source="--loss")
        from workbench.timedomain.loss import dynamic_loss

        with _progress() as bar:
            loss = dynamic_loss(design, progress=bar)
        obj["dynamic_loss"] = loss.to_dict()
    extra = {} if family else {"loss": loss, "folds": folds}
    text = result.text() if family else MapFamily(parameter="", values=(), maps=(result,)).text()
    _show(args, text, lambda: result.plot(**extra).figure)
    return obj


def _cmd_optimize(args, design) -> dict:
    import math

    from workbench.synthesis.search import default_constraints, optimize, write_design

    for opt, name in ((args.save, "--save"), (args.save_direct, "--save-direct")):
        _check_output(opt, option=name, formats=(".toml",))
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


def _cmd_compare(args, _design) -> dict:
    from workbench.model.design import load_design
    from workbench.synthesis.compare import compare

    _check_output(args.figure, option="--figure", formats=FIGURE_FORMATS)
    designs = [load_design(p, args.overrides) for p in args.designs]
    with _progress() as bar:
        cmp = compare(designs, tolerance=args.tolerance, progress=bar)
    _show(args, cmp.text(), lambda: cmp.plot().figure)
    return cmp.to_dict()


def _cmd_report(args, _design) -> dict:
    from workbench.model.design import load_design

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
    from workbench.presentation.report import build_report

    summary = (_run_sweep(args.sweep, option=f"--sweep {args.sweep}", progress=not args.quiet)[0]
               if args.sweep else None)
    _, v = build_report(designs, out, quick=args.quick, progress=not args.quiet, sweep=summary)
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

    tuner = Tuner(design, save_path=args.save)
    if matplotlib.get_backend().lower() != backend.lower():  # matplotlib fell back silently
        raise InputError(f"matplotlib could not start the {backend} backend; {_GUI_HELP}", source="tune")
    plt.show()
    return {"design": tuner.design.to_dict()}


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


def _cmd_study(args, design) -> dict:
    from workbench.paper.studies import run_study

    st = run_study(design, args.study)

    _show(args, st.text(), lambda: st.plot().figure)
    return st.to_dict()


_COMMANDS = {"tune": _cmd_tune, "report": _cmd_report, "study": _cmd_study, "eig": _cmd_eig,
             "crossings": _cmd_crossings, "map": _cmd_map, "simulate": _cmd_simulate, "verify": _cmd_verify,
             "cycles": _cmd_cycles, "tolerance": _cmd_tolerance, "optimize": _cmd_optimize,
             "compare": _cmd_compare, "sweep": _cmd_sweep, "keys": _cmd_keys}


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
        with transaction() if args.command != "tune" else contextlib.nullcontext():
            obj = _COMMANDS[args.command](args, design)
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


def _check_out_dir(path: str) -> None:
    """An output folder must exist and take new files: checked before any work."""
    from workbench._atomic import probe_writable

    if not Path(path).is_dir():
        raise InputError("folder does not exist", source="--out-dir", value=path)
    why = probe_writable(path)
    if why:
        raise InputError(f"cannot create files here: {why}", source="--out-dir", value=path)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
