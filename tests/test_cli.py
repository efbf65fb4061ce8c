"""The command line: JSON contract, figures, errors (exit 2, one line, no output)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import DESIGNS


def test_eig_json_contract(cli):
    r = cli("eig", "--u-ratio", "1.03", "--json", "-")
    assert r.code == 0
    d = r.json()
    assert set(d) >= {"design", "K", "eigenvalues", "units"} and d["units"] == "1/s"
    assert len(d["K"]) == 4 and len(d["eigenvalues"]) == 4
    assert set(d["eigenvalues"][0]) == {"re", "im"}
    assert d["design"]["name"] == "suboff-baseline"


def test_eig_at_U0_is_the_placed_pole(cli):
    d = cli("eig", "--json", "-").json()
    a = 2.7 / (4.261 * 4.75)
    for e in d["eigenvalues"]:
        assert abs(complex(e["re"], e["im"]) + a) < 1e-3 * a  # eps^(1/4) spread


def test_crossings_json_contract(cli):
    d = cli("crossings", "--json", "-").json()
    assert set(d) >= {"design", "T_C", "crossings"} and d["T_C"] == 4.75
    c = d["crossings"]
    assert [x["u_ratio"] for x in c] == sorted(x["u_ratio"] for x in c)
    for x in c:
        assert set(x) >= {"u_ratio", "kind", "omega", "transversality", "l1", "criticality"}
        assert x["kind"] in ("pitchfork", "hopf")
    assert c[0]["kind"] == "pitchfork"


def test_crossings_tc_and_set(cli, tmp_path):
    out = tmp_path / "c.json"
    r = cli("crossings", DESIGNS / "suboff-high-zgb.toml", "--tc", "10", "--set", "alpha=0.5",
            "--json", out)
    assert r.code == 0
    d = json.loads(out.read_text())
    assert d["T_C"] == 10.0 and d["design"]["alpha"] == 0.5 and d["design"]["z_GB"] == 0.12


def test_map_json_and_figure(cli, tmp_path):
    fig = tmp_path / "map.png"
    r = cli("map", "--set", "map.levels=50", "-o", fig, "--json", tmp_path / "m.json")
    assert r.code == 0 and fig.stat().st_size > 10_000
    d = json.loads((tmp_path / "m.json").read_text())
    assert [b["label"] for b in d["boundaries"]][0] == "P"
    assert d["design"]["map"]["levels"] == 50


def test_map_family_figure(cli, tmp_path):
    fig = tmp_path / "fam.pdf"
    r = cli("map", "--family", "z_GB=0.03,0.12", "--set", "map.levels=30", "-o", fig)
    assert r.code == 0 and fig.read_bytes()[:4] == b"%PDF"


def test_figures_are_reproducible(cli, tmp_path):
    a, b = tmp_path / "a.pdf", tmp_path / "b.pdf"
    for p in (a, b):
        assert cli("map", "--set", "map.levels=30", "-o", p).code == 0
    assert a.read_bytes() == b.read_bytes()


@pytest.mark.parametrize("args, message", [
    (["eig", "--u-ratio", "-1"], "--u-ratio must be a finite number > 0"),
    (["eig", "--u-ratio", "x"], "--u-ratio must be a number"),
    (["crossings", "--tc", "0"], "--tc must be a finite number > 0"),
    (["map", "-o", "map.gif"], "unsupported format"),
    (["map", "--family", "speed=1,2"], "expected PARAM=V1,V2"),
    (["map", "--family", "z_GB=a,b"], "values must be numbers"),
    (["frobnicate"], "invalid choice"),
    (["crossings", "no/such/design.toml"], "no such file"),
])
def test_bad_arguments_exit_2_one_line(cli, args, message):
    r = cli(*args)
    assert r.code == 2 and message in r.err and r.err.count("\n") == 1 and "Traceback" not in r.err


def test_no_partial_output_on_error(cli, tmp_path):
    out, fig = tmp_path / "m.json", tmp_path / "m.png"
    r = cli("map", "--set", "x_GB=0.1", "--json", out, "-o", fig)
    assert r.code == 2 and not out.exists() and not fig.exists()
    assert list(tmp_path.iterdir()) == []


def test_interrupted_write_leaves_previous_file(cli, tmp_path, monkeypatch):
    fig = tmp_path / "m.png"
    fig.write_bytes(b"previous")
    import matplotlib.figure

    def boom(self, *a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", boom)
    r = cli("map", "--set", "map.levels=20", "-o", fig)
    assert r.code == 130 and fig.read_bytes() == b"previous"
    assert [p.name for p in tmp_path.iterdir()] == ["m.png"]


def test_crossings_imports_neither_control_nor_matplotlib():
    code = ("import sys; from workbench.cli import main; main(['crossings', '--json', '-']); "
            "bad = [m for m in ('matplotlib', 'control', 'scipy') if m in sys.modules]; "
            "sys.stderr.write(repr(bad))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env={**os.environ, "PYTHONPATH": str(DESIGNS.parent)})
    assert r.returncode == 0 and r.stderr == "[]"
    json.loads(r.stdout)


def test_map_json_keeps_scipy_optimize_and_plotting_out():
    """Issue 19 item 22: the map's edge solves and GH points are refined on plain floats,
    so ``map --json`` imports neither scipy.optimize nor python-control nor matplotlib."""
    code = ("import sys, os; from workbench.cli import main; main(['map', '--json', os.devnull]); "
            "bad = [m for m in ('matplotlib', 'control', 'scipy.optimize') if m in sys.modules]; "
            "sys.stderr.write(repr(bad))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env={**os.environ, "PYTHONPATH": str(DESIGNS.parent)})
    assert r.returncode == 0 and r.stderr == "[]", r.stderr


def test_console_entry_point_module():
    r = subprocess.run([sys.executable, "-m", "workbench", "crossings", "--json", "-"],
                       capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(DESIGNS.parent)})
    assert r.returncode == 0 and json.loads(r.stdout)["crossings"]


# -- issue 19 item 18: one output option, examples, `workbench keys`; issue 20 item 4

COMMANDS_WITH_OUTPUT = ["eig", "simulate", "cycles", "tolerance", "margins", "robust", "verify", "optimize", "compare",
                        "report", "sweep", "study", "map"]


@pytest.mark.parametrize("command", COMMANDS_WITH_OUTPUT)
def test_every_command_writes_with_o_and_output_and_shows_examples(command):
    from workbench.presentation.cli import _parser

    sub = _parser()._subparsers._group_actions[0].choices[command]
    opts = {o for a in sub._actions for o in a.option_strings}
    assert {"-o", "--output"} <= opts
    helptext = sub.format_help()
    assert "examples:" in helptext and f"workbench {command}" in helptext
    if command not in ("sweep",):
        assert "workbench keys" in helptext


def test_keys_lists_every_design_key_with_unit_default_and_bounds(cli):
    from workbench.model.design import DESIGN_KEYS

    r = cli("keys", "--json", "-")
    assert r.code == 0
    rows = json.loads(r.out)["keys"]
    assert [row["key"] for row in rows] == list(DESIGN_KEYS)
    assert all(row["unit"] and row["default"] and row["allowed"] and row["meaning"] for row in rows)
    u0 = next(row for row in rows if row["key"] == "U0")
    assert u0["unit"] == "m/s" and "0.1 to 25" in u0["allowed"]


def test_simulate_defaults_to_U0_as_eig_does(cli):
    r = cli("simulate", "--duration", "100", "--json", "-")
    assert r.code == 0 and json.loads(r.out)["outcome"]


@pytest.mark.parametrize("name", ["../../x", "/tmp/abs", "a/b", "..", "", "x" * 400])
def test_report_default_path_never_leaves_reports(cli, tmp_path, monkeypatch, name):
    """Issue 20 item 4: ``report --set name=../../x`` wrote outside reports/."""
    import workbench.presentation.report as wr

    seen = []
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(wr, "build_report", lambda designs, out, **kw: (seen.append(Path(out)), "ok"))
    r = cli("report", "--set", f"name={json.dumps(name)}")
    assert r.code == 0, r.err
    out = seen[0].resolve()
    assert out.parent == (tmp_path / "reports").resolve() and len(out.name) <= 124


def test_long_commands_show_one_progress_bar_on_a_terminal_and_nothing_when_piped(cli, monkeypatch):
    """Issue 19 item 19: tolerance, map --loss/--folds, compare and sweep print progress
    on a terminal (the package's one bar, workbench.progress) and nothing when piped."""
    import io

    class TTY(io.StringIO):
        def isatty(self):
            return True

    for args in (("tolerance", "--speeds", "1", "--duration", "200"),
                 ("compare", str(DESIGNS / "suboff-baseline.toml"), str(DESIGNS / "suboff-lqr.toml"))):
        tty = TTY()
        monkeypatch.setattr(sys, "stderr", tty)
        assert cli(*args).code == 0
        assert "[" in tty.getvalue() and "/" in tty.getvalue() and tty.getvalue().endswith("\n"), args
        plain = io.StringIO()
        monkeypatch.setattr(sys, "stderr", plain)
        assert cli(*args).code == 0
        assert plain.getvalue() == "", args
    import workbench.presentation.report as rep
    import workbench.synthesis.sweep as sw
    from workbench.progress import Progress

    assert rep.Progress is Progress and "Progress" not in {n for n in dir(sw) if n.startswith("_")}


def test_the_readmes_fig_14_example_shows_the_loss_region(cli, tmp_path):
    """Issue 19 item 10: the README's `map ... --loss` example hatched nothing ("0 of
    362 stable cells") and ran 23 s; the example it gives now finds stable cells where
    the 0.03 m/s disturbance is not rejected, and the title names the override."""
    import shlex

    readme = (DESIGNS.parent / "README.md").read_text()
    line = next(ln for ln in readme.splitlines() if "--loss" in ln and ln.strip().startswith("workbench map"))
    args = shlex.split(line.split("#")[0])[1:]
    args[args.index("-o") + 1] = str(tmp_path / "fig14.png")
    r = cli(*args, "--json", tmp_path / "m.json")
    assert r.code == 0, r.err
    loss = json.loads((tmp_path / "m.json").read_text())["dynamic_loss"]
    lost = sum(map(sum, loss["not_rejected"]))
    assert lost >= 5 and (tmp_path / "fig14.png").stat().st_size > 0
    from workbench.model.design import load_design
    from workbench.presentation.plots import design_title

    assert "plane_scale = 0.1" in design_title(load_design(None, ["plane_scale=0.1"]))


def test_the_package_depends_on_cvxpy_base_not_on_cvxpys_bundled_solvers():
    """Issue 19 item 23: `pip install .` pulled SCS (152 MB), a solver the project never
    uses; it now depends on cvxpy-base and Clarabel (the LMI search's solver)."""
    import tomllib

    deps = tomllib.loads((DESIGNS.parent / "pyproject.toml").read_text())["project"]["dependencies"]
    names = [d.split(">")[0].split("<")[0].split("=")[0].strip() for d in deps]
    assert "cvxpy-base" in names and "clarabel" in names and "cvxpy" not in names
