"""Building the report: interruptions, workers, the CLI, progress, the bytes of a plot."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

from workbench.model.design import load_design
from workbench.presentation.report import build_report

pypdf = pytest.importorskip("pypdf")

def _interrupt(*a, **k):
    raise KeyboardInterrupt


def _fail(*a, **k):
    raise RuntimeError("worker failed")


@pytest.mark.parametrize("serial", ["1", "0"])
def test_interrupted_report_leaves_previous_file(tmp_path, monkeypatch, serial):
    """An interruption in the analysis (in this process, or in a worker process, where
    it arrives as an error) leaves the previous report untouched and no temporary file."""
    path = tmp_path / "r.pdf"
    path.write_bytes(b"previous report")
    import workbench.presentation.report.analyses as rep_analyses

    monkeypatch.setenv("WORKBENCH_SERIAL", serial)
    monkeypatch.setattr(rep_analyses, "_task_amplitude", _interrupt if serial == "1" else _fail)
    with pytest.raises(KeyboardInterrupt if serial == "1" else RuntimeError):
        build_report([load_design()], path, quick=True, progress=False)
    assert path.read_bytes() == b"previous report"
    assert [p.name for p in tmp_path.iterdir()] == ["r.pdf"]


def test_report_cli_default_writes_into_reports(cli, tmp_path, monkeypatch):
    """The CLI's default output path, reports/<design>.pdf, and its verdict line (the
    report itself is built by the other tests: here a stand-in writes the file)."""
    import workbench.presentation.report as rep

    def build(designs, path, **kw):
        Path(path).write_bytes(b"%PDF-1.4 stand-in")
        return path, f"{designs[0].name}: stable for the stand-in"

    monkeypatch.setattr(rep, "build_report", build)
    monkeypatch.chdir(tmp_path)
    r = cli("report", "--quick", "--quiet")
    assert r.code == 0 and (tmp_path / "reports" / "suboff-baseline.pdf").exists()
    assert "stable for" in r.out and r.err == ""


def test_report_cli_bad_output(cli, tmp_path):
    r = cli("report", "-o", tmp_path / "r.png")
    assert r.code == 2 and "unsupported format" in r.err
    r = cli("report", "--set", "report.studies=['nope']")
    assert r.code == 2 and "report.studies" in r.err
    r = cli("report", *["designs/suboff-baseline.toml"] * 5, "-o", tmp_path / "five.pdf")
    assert r.code == 2 and "at most 4 designs" in r.err and len(r.err.strip().splitlines()) == 1
    assert not (tmp_path / "five.pdf").exists()


def test_progress_bar_only_on_a_terminal(capsys, monkeypatch):
    import io
    import sys

    from workbench.presentation.report import Progress

    class TTY(io.StringIO):
        def isatty(self):
            return True

    tty = TTY()
    monkeypatch.setattr(sys, "stderr", tty)
    p = Progress(4, True)
    p.step("map")
    p.close()
    assert "[" in tty.getvalue() and "1/4 map" in tty.getvalue()
    plain = io.StringIO()
    monkeypatch.setattr(sys, "stderr", plain)
    q = Progress(4, True)
    q.step("map")
    q.close()
    assert plain.getvalue() == ""
    quiet = TTY()
    monkeypatch.setattr(sys, "stderr", quiet)
    Progress(4, False).step("map")
    assert quiet.getvalue() == ""


def test_progress_lines_for_a_program_that_reads_them(monkeypatch):
    """WORKBENCH_PROGRESS=lines: one parseable line per step, on a pipe as well (what
    workbench serve reads of a report's progress); --quiet still silences it."""
    import io

    from workbench.presentation.report import Progress
    from workbench.progress import LINES_ENV, parse_line

    monkeypatch.setenv(LINES_ENV, "lines")
    pipe = io.StringIO()
    p = Progress(3, True, stream=pipe)
    p.step("analysis")
    p.step("Root locus in U")
    p.close()
    lines = pipe.getvalue().splitlines()
    assert lines == ["progress 1/3 analysis", "progress 2/3 Root locus in U"]
    assert [parse_line(ln) for ln in lines] == [(1, 3, "analysis"), (2, 3, "Root locus in U")]
    assert parse_line("findfont: Font family not found") is None and parse_line("progress x/3 a") is None
    quiet = io.StringIO()
    Progress(3, False, stream=quiet).step("map")
    assert quiet.getvalue() == ""


def test_plotted_bytes_do_not_depend_on_the_last_bits(tmp_path):
    """Issue 13: results differ between BLAS kernels by ~1e-12..1e-9 relative; after
    quantize_figure a figure of such perturbed data has the same PDF bytes, while a
    visible change (1e-3) still changes them."""
    from matplotlib.figure import Figure

    from workbench.presentation.plots import save_figure

    rng = np.random.default_rng(13)
    x = np.linspace(0.2, 2.0, 400)
    y = np.cumsum(rng.normal(size=400))

    def write(name, yy, span_end):
        fig = Figure()
        ax = fig.add_subplot()
        ax.plot(x, yy)
        ax.scatter(x[::10], yy[::10], c=yy[::10])
        ax.axvspan(1.0, span_end, color="0.9")
        ax.text(x[5], yy[5], "a")
        save_figure(fig, tmp_path / name)
        return (tmp_path / name).read_bytes()

    ref = write("a.pdf", y, 1.5)
    assert write("b.pdf", y * (1 + 1e-11), 1.5 * (1 + 1e-12)) == ref
    assert write("c.pdf", y * (1 + 1e-3), 1.5) != ref


def test_a_killed_report_leaves_no_workers(tmp_path):
    """Issue 20 item 13: a SIGKILLed `workbench report` left its two workers computing,
    then sleeping forever; they now die with it (PR_SET_PDEATHSIG, as the sweep's)."""
    import os
    import signal
    import sys
    import time
    from pathlib import Path as P

    if not sys.platform.startswith("linux"):
        pytest.skip("Linux only (PR_SET_PDEATHSIG)")
    env = {k: v for k, v in os.environ.items() if k != "WORKBENCH_SERIAL"}
    env["PYTHONPATH"] = str(P(__file__).resolve().parents[1])
    proc = subprocess.Popen([sys.executable, "-m", "workbench", "report", "--quiet", "-o", str(tmp_path / "r.pdf")],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def children(pid):
        out = set()
        for task in P(f"/proc/{pid}/task").glob("*"):
            with contextlib.suppress(OSError):
                out |= {int(c) for c in (task / "children").read_text().split()}
        return out

    import contextlib

    kids, t0 = set(), time.time()
    while len(kids) < 2 and time.time() - t0 < 60 and proc.poll() is None:
        time.sleep(0.2)
        kids = children(proc.pid)
    if len(kids) < 2:
        proc.kill()
        pytest.skip("the report ran on one process here")
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    t0 = time.time()
    alive = kids
    while alive and time.time() - t0 < 20:
        time.sleep(0.2)
        alive = {k for k in alive if P(f"/proc/{k}").exists() and "Z" not in
                 (P(f"/proc/{k}/stat").read_text().split()[2] if P(f"/proc/{k}/stat").exists() else "Z")}
    assert not alive, alive


def test_a_schedule_is_reported_first_on_its_own_map(cli, tmp_path):
    """A scheduled design's map has the knots' family as its rows, so a report of it
    alone is a whole report: its map page marks the knots, page 1 names the schedule
    and its speed interval is that of the exact crossings."""
    from workbench.linear.crossings import find_crossings

    out = tmp_path / "r.pdf"
    d = load_design(Path(__file__).parent.parent / "designs" / "suboff-scheduled.toml")
    r = cli("report", str(Path(__file__).parent.parent / "designs" / "suboff-scheduled.toml"), "--quick", "--quiet",
            "-o", str(out))
    assert r.code == 0, r.err
    texts = [t.replace("\n", " ") for t in _texts(out)]
    lo, hi = find_crossings(d).stable_interval()
    assert hi is None and f"stable for {lo:.4f} < U/U0" in texts[0]
    assert "scheduled on speed, 4 knots" in texts[0]
    assert any("knots of the gain schedule" in t for t in texts[1:3])


def _texts(path):
    return [p.extract_text() for p in pypdf.PdfReader(str(path)).pages]
