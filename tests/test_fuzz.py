"""Fuzzed input never gives a traceback, a hang, a non-strict JSON or a partial output.

Every subcommand gets random ``--set`` overrides and option values, design files and
vehicle files mutated from the shipped ones.  Each run must end with exit 0 (and, with
``--json -``, strict JSON: no NaN or Infinity) or exit 2 with exactly one line on
standard error; after a failure no output file may exist.  Bounded: a few hundred
examples in all, derandomized so CI sees the same cases every run.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
import os
import re
from pathlib import Path

import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from workbench.model.design import DESIGN_KEYS
from workbench.presentation.cli import main

from conftest import examples  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SUBOFF = (ROOT / "workbench" / "model" / "vehicles" / "presets" / "suboff.toml").read_text()
BASELINE = (ROOT / "designs" / "suboff-baseline.toml").read_text()

FUZZ = settings(max_examples=examples(60), deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


def _strict(text: str):
    def bad(name):
        raise AssertionError(f"non-strict JSON constant {name}")

    return json.loads(text, parse_constant=bad)


def run(args: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main([str(a) for a in args])
        except SystemExit as exc:  # argparse
            code = exc.code
    return code, out.getvalue(), err.getvalue()


def check(args: list[str], outputs: list[Path] = ()) -> int:
    code, out, err = run(args)
    assert code in (0, 2), (args, code, err)
    assert "Traceback" not in err, (args, err)
    if code == 2:
        assert err.count("\n") == 1 and err.startswith("workbench"), (args, err)
        for p in outputs:
            assert not p.exists(), (args, p)
        assert not [q for p in outputs for q in p.parent.glob(f".{p.name}.*.tmp")], args
    else:  # a successful run prints no warning (glyphs, overflow, solver chatter)
        assert "Warning" not in err and "warning" not in err, (args, err)
        if "--json" in args and args[args.index("--json") + 1] == "-":
            _strict(out)
    return code


# -- values a careless user types -------------------------------------------------

numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 1e-300, 5e-324, 1e300, 1.69e-5, 0.01, 1e4, 0.1, 25, 2.7, 4.75, 0.03, 1,
                     10**400, -(10**30), 0.5, 2, 100, 1e-9]),
    st.integers(min_value=-(10**6), max_value=10**6),
)


def toml_value(x) -> str:
    if isinstance(x, float):
        if math.isnan(x):
            return "nan"
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return repr(x)
    return str(x)


values = st.one_of(
    numbers.map(toml_value),
    st.sampled_from(['"fast"', "true", "[]", "[1, 2]", "[0.5, 30]", "[30, 0.5]", "[0,0,0,0]",
                     "[-0.3547,2.1885,-3.3851,-0.000335]", "[1e308, 1, 1, 1]", "npsauv", "suboff",
                     "nosuch", "{a = 1}", "[\"speed\"]", "", "=", "[0.05, 1e9]", '"lqr"', '"integral"',
                     '"explicit"', '"pole_placement"', "[1, 0, 0, 1]", "[0, 0, 0, 0]"]),
    st.text(alphabet="0123456789.e-+[],=\"ab ", max_size=12),
)
keys = st.one_of(st.sampled_from(DESIGN_KEYS), st.sampled_from(["U_0", "map.x", "controller", "zGB", ""]))
overrides = st.lists(st.tuples(keys, values).map(lambda kv: f"{kv[0]}={kv[1]}"), max_size=3)
option_numbers = st.one_of(numbers.map(toml_value), st.sampled_from(["abc", "", "-", "1e", "0x10"]))


def set_args(over: list[str]) -> list[str]:
    return [a for o in over for a in ("--set", o)]


# -- the fast commands, exhaustively ------------------------------------------------

@FUZZ
@given(over=overrides, tc=st.none() | option_numbers, u=st.none() | option_numbers)
def test_eig_and_crossings_never_crash(over, tc, u):
    extra = (["--tc", tc] if tc is not None else [])
    check(["crossings", *set_args(over), *extra, "--json", "-"])
    check(["eig", *set_args(over), *extra, *(["--u-ratio", u] if u is not None else []), "--json", "-"])


@settings(FUZZ, max_examples=examples(25))
@given(over=overrides, regions=st.booleans())
def test_map_never_crashes_and_writes_all_or_nothing(over, regions, tmp_path_factory):
    d = tmp_path_factory.mktemp("map")
    fig, js = d / "m.png", d / "m.json"
    over = over + ["map.levels=24"]  # keep each case quick
    code = check(["map", *set_args(over), *(["--regions"] if regions else []), "-o", fig,
                  "--json", js], [fig, js])
    if code == 0:
        assert fig.exists() and js.exists()
        _strict(js.read_text())


@settings(FUZZ, max_examples=examples(20))
@given(over=overrides, u=st.sampled_from(["0.3", "0.9", "1.05", "1.5"]) | option_numbers, dist=st.sampled_from(
    ["w=0.03", "theta=0.1,z=1", "w=", "x=1", "theta=2", "w=nan", "q=1e300", "z=1e3", ""]),
    duration=st.sampled_from(["50", "200", "0", "-1", "1e9", "nan", "abc"]))
def test_simulate_never_crashes(over, u, dist, duration):
    check(["simulate", *set_args(over), "--u-ratio", u, "--disturbance", dist, "--duration", duration,
           "--json", "-"])


@settings(FUZZ, max_examples=examples(10))
@given(over=overrides, speeds=st.sampled_from(["8", "40", "7", "4001", "x", "-3", "1e3"]))
def test_margins_never_crashes(over, speeds):
    check(["margins", *set_args(over), "--speeds", speeds, "--json", "-"])


# -- slow commands: their input checks (bad values fail before any work) --------------

bad_override = st.tuples(st.sampled_from(["U0", "T_C", "z_GB", "plane_scale", "map.T_C",
                                          "controller.K", "vehicle", "nosuch"]),
                         st.sampled_from(["0", "-1", "nan", "1e300", "\"x\"", "[1]", "[0,0,0,0]",
                                          "nosuch", "9" * 400])).map(lambda kv: f"{kv[0]}={kv[1]}")


@settings(FUZZ, max_examples=examples(30))
@given(cmd=st.sampled_from(["report", "verify", "optimize", "compare", "study", "tune"]), bad=bad_override)
def test_slow_commands_refuse_bad_input_at_once(cmd, bad, tmp_path_factory):
    d = tmp_path_factory.mktemp(cmd)
    args = {"report": ["report", "--quick", "--quiet", "-o", d / "r.pdf"],
            "verify": ["verify", "--quick", "-o", d],
            "optimize": ["optimize", "--no-direct"],
            "compare": ["compare", ROOT / "designs" / "suboff-baseline.toml", "-o", d / "c.png"],
            "study": ["study", "metacentric", "-o", d / "s.png"],
            "tune": ["tune"]}[cmd]
    # every value drawn is invalid for its key, so each run must stop at once with one line
    assert check([*args, "--set", bad], [d / "r.pdf", d / "c.png", d / "s.png"]) == 2, bad


# -- files --------------------------------------------------------------------------

def mutate(text: str, data) -> str:
    """Replace, drop or add one line of a TOML file."""
    lines = text.splitlines()
    idx = [i for i, ln in enumerate(lines) if "=" in ln and not ln.lstrip().startswith("#")]
    i = data.draw(st.sampled_from(idx))
    how = data.draw(st.sampled_from(["value", "drop", "unknown", "type", "provenance", "garbage"]))
    key = lines[i].split("=", 1)[0]
    if how == "value":
        v = data.draw(numbers.map(toml_value))
        if "value =" in lines[i]:
            lines[i] = re.sub(r"value = [^,}]+", f"value = {v}", lines[i])
        else:
            lines[i] = f"{key}= {v}"
    elif how == "drop":
        del lines[i]
    elif how == "unknown":
        lines.insert(i, "unknown_key = 1")
    elif how == "type":
        lines[i] = f'{key}= "text"'
    elif how == "provenance":
        lines[i] = re.sub(r'source = "[^"]*"', 'unit = "m"', lines[i])
    else:
        lines[i] = lines[i][: len(lines[i]) // 2]
    return "\n".join(lines) + "\n"


@settings(FUZZ, max_examples=examples(60))
@given(data=st.data())
def test_mutated_design_files_never_crash(data, tmp_path_factory):
    d = tmp_path_factory.mktemp("design")
    f = d / "design.toml"
    f.write_text(mutate(BASELINE, data))
    check(["crossings", f, "--json", "-"])


@settings(FUZZ, max_examples=examples(60))
@given(data=st.data())
def test_mutated_vehicle_files_never_crash(data, tmp_path_factory):
    d = tmp_path_factory.mktemp("vehicle")
    (d / "v.toml").write_text(mutate(SUBOFF, data))
    f = d / "design.toml"
    f.write_text(BASELINE.replace('vehicle = "suboff"', 'vehicle = "v.toml"'))
    check(["crossings", f, "--json", "-"])
    check(["eig", f, "--u-ratio", "1.5", "--json", "-"])


def test_special_files_are_refused_not_waited_on(tmp_path):
    import os

    fifo = tmp_path / "design.toml"
    os.mkfifo(fifo)
    code, _, err = run(["crossings", fifo])
    assert code == 2 and "not a regular file" in err


def test_json_to_dev_null_leaves_the_device_alone():
    import stat

    before = os.stat("/dev/null")
    assert check(["crossings", "--json", "/dev/null"]) == 0
    after = os.stat("/dev/null")
    assert stat.S_ISCHR(after.st_mode) and after.st_rdev == before.st_rdev



# -- sweep specifications ---------------------------------------------------------------

SPEC_ENTRIES = {
    "": {"name": ['"s"', '""', "3"], "seed": ["1", "-1", "2.5", '"x"', str(2**70)],
         "design": ['"../nosuch.toml"', "1"], "colour": ["1"]},
    "parameters": {"z_GB": ["[0.03, 0.06]", "[]", "[0.03, 0.03]", "{ range = [0.02, 0.05], levels = 2 }",
                            "{ range = [0.05, 0.02] }", "{ range = [-1, 0.05] }",
                            "{ range = [0.02, 0.05], levels = 1 }",
                            "\"x\"", "[nan]"],
                   "T_C": ["[4.75, 8]", "{ range = [3, 8], levels = 20000 }", "[0]"], "zGB": ["[1]"],
                   "x_GB": ["[0.01]"]},
    "sampling": {"method": ['"grid"', '"lhs"', '"sobol"', "1"], "points": ["2", "0", "-3", "1e9", "2.5"]},
    "uncertainty": {"draws": ["0", "2", "-1", "2.5", "10000000", '"x"'],
                    "method": ['"lhs"', '"random"', '"sobol"', '"x"'],
                    "scale": ["0", "1", "-1", "nan", "1e9", "true"],
                    "coefficients": ['["M_w"]', '["M_x"]', "[]", '["Iy_prime"]', '"M_w"'],
                    "bands": ["{ M_w = 0.1 }", "{ M_w = -0.1 }", "{ M_w = 1 }", "{ M_x = 0.1 }", "{ M_q = 0.95 }",
                              "3"],
                    "gains": ['"nominal"', '"retuned"', '"x"']},
    "outputs": {"criticality": ["true", "1"], "region": ["0", "2", "401", "true"], "tolerance": ["0", "-1", "61"],
                "simulate": ["[]", "[0]", "[11]", '"x"']},
    "worst_case": {"starts": ["0", "-1", "65", '"x"']},
}


@st.composite
def sweep_specs(draw):
    tables = {}
    for table, entries in SPEC_ENTRIES.items():
        for key, vals in entries.items():
            if draw(st.booleans()):
                tables.setdefault(table, []).append(f"{key} = {draw(st.sampled_from(vals))}")
    # keep every accepted spec quick: a few cases, no worst-case search unless drawn
    tables.setdefault("worst_case", ["starts = 0"])
    lines = list(tables.pop("", []))
    for table, body in tables.items():
        lines += [f"[{table}]", *body]
    text = "\n".join(lines) + "\n"
    return text


@settings(FUZZ, max_examples=examples(40))
@given(text=sweep_specs())
def test_sweep_specs_never_crash(text, tmp_path_factory):
    d = tmp_path_factory.mktemp("sweep")
    spec = d / "s.toml"
    spec.write_text(text)
    fig, js = d / "s.png", d / "s.json"
    code = check(["sweep", spec, "--workers", "1", "--quiet", "--json", js, "-o", fig], [fig, js])
    if code == 2:
        assert not (d / "s.sqlite").exists()  # refused before the store was opened
    else:
        _strict(js.read_text())
