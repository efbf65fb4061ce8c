"""The command line's parser: every command, its options (the shared ones defined once) and examples."""

from __future__ import annotations

import argparse

from workbench.constants import SIMULATION_DURATION
from workbench.constants import STANDARD_HEAVE_DISTURBANCE as W0  # m/s, the paper's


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


def _robust(r: argparse.ArgumentParser) -> None:
    """The options of ``workbench robust``."""
    _common(r)
    r.add_argument("--coefficients", metavar="NAMES",
                   help="comma-separated band names to vary (default: every coefficient the vehicle file gives "
                        "a band), e.g. M_w,M_q")
    r.add_argument("--scale", type=_float("--scale", 10.0), metavar="S",
                   help="multiply every band by S (default 1: the vehicle file's bands)")
    r.add_argument("--sweep", metavar="SPEC",
                   help="a sweep specification TOML: run (or resume) it and draw its sampled P(stable) beside the "
                        "proof; the design and the box are then the sweep's")
    r.add_argument("--point", type=int, default=0, metavar="N",
                   help="with --sweep: which of the sweep's design points (default 0, the first)")
    r.add_argument("--quiet", action="store_true", help="with --sweep: no progress bar")
    r.add_argument("--decay", type=_float("--decay", 100.0), metavar="SIGMA",
                   help="prove instead that every pole has a real part below -SIGMA (1/s)")
    r.add_argument("--decay-per-length", action="store_true",
                   help="with --decay: SIGMA grows as U/U0 (every mode settles within the same distance travelled)")
    r.add_argument("--max-cells", type=int, default=200_000, metavar="N",
                   help="the proof's budget of cells for each end (default 200000)")
    _out(r, "write the proven interval")


_EXAMPLES = {
    "eig": ["workbench eig --u-ratio 1.03", "workbench eig designs/suboff-lqr.toml --tc 6 -o eig.png"],
    "crossings": ["workbench crossings", "workbench crossings designs/suboff-high-zgb.toml --tc 10 --json -"],
    "simulate": ["workbench simulate --u-ratio 0.52 --tc 10 -o cycle.png",
                 "workbench simulate --disturbance theta=0.1,z=1 --duration 4000"],
    "cycles": ["workbench cycles --tc 10 -o cycles.png", "workbench cycles --along-tc 0.6"],
    "tolerance": ["workbench tolerance -o tolerance.png", "workbench tolerance --speeds 30 --json -"],
    "margins": ["workbench margins -o margins.png", "workbench margins designs/suboff-lqr.toml --json -"],
    "robust": ["workbench robust designs/suboff-lqr.toml -o robust.png",
               "workbench robust --coefficients M_w,M_q --scale 0.5 --json -",
               "workbench robust --sweep designs/sweeps/suboff-uncertainty.toml -o robust.png"],
    "verify": ["workbench verify -o reports/", "workbench verify --quick -o /tmp/v"],
    "optimize": ["workbench optimize --save designs/suboff-optimized.toml",
                 "workbench optimize --schedule --robust --save designs/suboff-scheduled.toml",
                 "workbench optimize --robust --save designs/suboff-robust.toml"],
    "compare": ["workbench compare designs/suboff-baseline.toml designs/suboff-lqr.toml --tolerance"],
    "report": ["workbench report", "workbench report designs/suboff-baseline.toml designs/suboff-lqr.toml -o two.pdf"],
    "tune": ["workbench tune", "workbench tune designs/suboff-slow.toml"],
    "serve": ["workbench serve", "workbench serve designs/suboff-slow.toml --port 8080 --no-browser"],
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
    s_.add_argument("--u-ratio", type=_float("--u-ratio", 10.0), metavar="R",
                    help="speed ratio U/U0 (default 1, as for eig)")
    s_.add_argument("--speed-profile", metavar="FROM:TO:RATE[,...]",
                    help="fly through speed changes instead of at one speed: segments from U/U0 to U/U0 at RATE "
                         "m/s^2 (TO:RATE continues from the last), e.g. 0.35:2.0:0.05,0.35:0.05; --duration is "
                         "then the time held at the last speed")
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

    mg = sub.add_parser("margins", help="disk, gain and phase margins at the plane input along U/U0")
    _common(mg)
    mg.add_argument("--speeds", type=int, default=160, metavar="N",
                    help="Chebyshev points across the stable interval around U0 (default 160, 8-4000)")
    _out(mg, "write the margins figure")

    _robust(sub.add_parser("robust", help="the speed interval on which every vehicle within the coefficient "
                                          "bands is stable, proven"))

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
    o.add_argument("--schedule", action="store_true",
                   help="design gains scheduled on speed over --envelope instead (LMIs on every speed cell, then "
                        "verified: exact crossings, the decay proof, a rate certificate, simulated ramps)")
    o.add_argument("--robust", action="store_true",
                   help="for the vehicle file's coefficient bands too (and the decay proven for the whole box); "
                        "without --schedule: one row of fixed gains for the whole --envelope, by the same LMIs")
    o.add_argument("--rate", type=_float("--rate", 10.0), default=0.05, metavar="R",
                   help="with --schedule or --robust: the rate of speed change (m/s^2) to certify and fly "
                        "(default 0.05)")
    o.add_argument("--envelope", default="0.35,2.0", metavar="LO,HI",
                   help="with --schedule or --robust: the speed envelope in U/U0 (default 0.35,2.0; must hold 1)")
    o.add_argument("--decay-per-length", type=_float("--decay-per-length", 100.0), default=0.8, metavar="F",
                   help="with --schedule or --robust: every pole left of -F (U/U0)/T_C (default 0.8: each mode settles "
                        "within 1.25 T_C' boat lengths)")

    c2 = sub.add_parser("compare", help="overlay and tabulate several designs")
    c2.add_argument("designs", nargs="+", metavar="DESIGN", help="design TOML files")
    c2.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="override a parameter of every design")
    c2.add_argument("--json", dest="json_path", metavar="PATH", help="write the comparison JSON")
    _out(c2, "write the overlaid maps")
    c2.add_argument("--tolerance", action="store_true",
                    help="also the disturbance each design survives (nonlinear; a few seconds per design)")
    c2.add_argument("--robust", action="store_true",
                    help="also the speed interval proven for every vehicle within the coefficient bands (seconds "
                         "per design)")
    c2.add_argument("--envelope", action="store_true",
                    help="also across the speed envelope: decay, the standard disturbance simulated at 0.35, 0.5, "
                         "1, 1.5 and 2 U0, and a ramp 0.35 -> 2 -> 0.35 U0 at 0.05 m/s^2 (about 20 s per design)")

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
    rp.add_argument("--folds", action="store_true",
                    help="draw the curves of folds of cycles (map --folds) on the map page (about 20 s more)")

    tu = sub.add_parser("tune", help="interactive tuning of alpha, z_GB, T_C' and U0 on the live map")
    tu.add_argument("design", nargs="?", metavar="DESIGN",
                    help="design TOML file (default: the built-in SUBOFF baseline)")
    tu.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="override a design parameter (repeatable)")
    tu.add_argument("--save", metavar="PATH", help="where 'Save design' writes (default designs/NAME-tuned.toml)")
    tu.add_argument("--folds", action="store_true",
                    help="also draw the curves of folds of cycles, period doublings and tori (map --folds), "
                         "computed in the background, once for each alpha, z_GB and U0")

    sv = sub.add_parser("serve", help="the tuner as a web app in the browser (Bokeh; pip install '.[web]')")
    sv.add_argument("design", nargs="?", metavar="DESIGN",
                    help="design TOML file (default: the built-in SUBOFF baseline)")
    sv.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                    help="override a design parameter (repeatable)")
    sv.add_argument("--port", type=int, default=5006, metavar="N", help="TCP port (default 5006)")
    sv.add_argument("--host", default="127.0.0.1", metavar="H",
                    help="address to listen on (default 127.0.0.1, this machine only: reach a remote server "
                         "through an SSH tunnel)")
    sv.add_argument("--no-browser", action="store_true", help="do not open the page in a browser")
    sv.add_argument("--folds", action="store_true",
                    help="start with the fold-of-cycles, period-doubling and torus curves on (the page's "
                         "checkbox; computed in a separate process, once for each alpha, z_GB and U0)")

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
                   help="also continue every curve of folds of cycles (LPC) in (U/U0, T_C'), through its "
                        "turns, from every generalized Hopf point and every fold on the cycle branches of "
                        "six T_C' levels, and every curve of period doublings (PD) and tori (NS) from those "
                        "branches, in the model without drag (seconds on two cores)")
    m.add_argument("--atlas", action="store_true",
                   help="the map's whole atlas of cycle bifurcations: the same as --folds (the homoclinic "
                        "curves are not built yet)")
    m.add_argument("--folds-drag", action="store_true",
                   help="with --folds: continue the curves in the full model with cross-flow drag instead")
    m.add_argument("--loss", action="store_true",
                   help=f"also simulate the standard {W0:g} m/s heave disturbance in every linearly stable "
                        "cell and hatch where it is not rejected (the paper's Fig. 14; about 20 s)")
    return p
