"""The PDF report: every section, the verdict, reproducible bytes, atomic writes."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from workbench.model.design import load_design
from workbench.presentation.report import PAGE_TITLES, build_report

pypdf = pytest.importorskip("pypdf")


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    d = load_design(None, ["report.studies=['planes']"])
    path = tmp_path_factory.mktemp("rep") / "r.pdf"
    _, verdict = build_report([d], path, quick=True, progress=False)
    return path, verdict


@pytest.fixture(scope="module")
def two_report(tmp_path_factory):
    """One quick report of the baseline and the LQR, built once for the comparison
    tests, with every page's figure kept (for the checks on their artists)."""
    from pathlib import Path

    import workbench.presentation.report as rep

    designs = Path(__file__).parent.parent / "designs"
    ds = [load_design(designs / "suboff-baseline.toml"), load_design(designs / "suboff-lqr.toml")]
    path = tmp_path_factory.mktemp("two") / "two.pdf"
    figs, keep = [], rep.plots.quantize_figure
    rep.plots.quantize_figure = lambda fig, *a, **k: (figs.append(fig), keep(fig, *a, **k))[1]
    try:
        build_report(ds, path, quick=True, progress=False)
    finally:
        rep.plots.quantize_figure = keep
    return ds, path, figs


def _texts(path):
    return [p.extract_text() for p in pypdf.PdfReader(str(path)).pages]


def test_report_has_every_section_numbered_from_the_registry(report):
    """Ten pages from the registry plus one per requested study (before the methods
    page), each headed "N. title" with N its position."""
    path, _ = report
    texts = _texts(path)
    assert len(texts) == len(PAGE_TITLES) + 1
    wanted = list(PAGE_TITLES[:-1]) + ["Parameter study", PAGE_TITLES[-1]]
    for n, (page, title) in enumerate(zip(texts, wanted, strict=True), start=1):
        flat = page.replace("\n", " ")
        assert f"{n}. {title}" in flat, title


def test_report_states_the_verdict_and_the_assumptions(report):
    path, verdict = report
    first = _texts(path)[0].replace("\n", " ")
    assert "stable for 0.2128 < U/U0 < 1.0478" in verdict
    assert "subcritical Hopf bifurcation" in verdict and "supercritical stern-plane reversal" in verdict
    for words in ("stable for 0.2128", "Assumptions", "bow_planes.Z_delta", "defaults.C_D",
                  "roddy1990", "K_theta", "rad per m/s", "5.50 kn", "4.8 % above U0", "4.8276", "Margins",
                  "M_w +5 %"):
        assert words in first, words


def test_page_1_states_the_searched_T_C_range_and_the_files_bands(report):
    """Issue 19 item 6: "T_C' below: none in 1.58-14.2" although only 1.58-4.75 was
    searched; "M_w +10 % ... within Roddy's 4-10 %" although the file's M_w band is 5 %."""
    first = _texts(report[0])[0].replace("\n", " ")
    assert "none in 1.58-14.2" not in first and "4-10 %" not in first and "M_w +10 %" not in first
    assert "M_w +5 %" in first and "roddy1990" in first
    if "none in" in first:
        assert "none in 1.58-4.75" in first or "none in 4.75-14.2" in first


def test_report_pages_say_what_a_reviewer_asks(report):
    """Issue 10: Table 1 beside the paper's values with the stability in this model;
    Table 2 names the pitchfork; the differences page gives numbers; the tolerance
    page is there; the amplitude legend names the departed runs."""
    texts = [t.replace("\n", " ") for t in _texts(report[0])]
    from workbench.presentation.report import TITLES

    at = {key: texts[PAGE_TITLES.index(TITLES[key])] for key in ("table", "differences", "tolerance", "histories")}
    tables, diff, tol = at["table"], at["differences"], at["tolerance"]
    for words in ("0.4938", "stable, converged", "pitchfork", "paper T'", "T' meas."):
        assert words in tables, words
    assert "no Hopf crossing below U0" in diff and "times the paper's Table 1 values" in diff
    assert "Region V" in diff and "Roddy (1990)" in diff
    assert "dynamic loss of stability" in tol and "heave" in tol
    assert "supercritical" in at["histories"] and "Grey band" in at["histories"]


def test_methods_page_names_versions_and_tolerances(report):
    last = _texts(report[0])[-1].replace("\n", " ")
    for words in ("DOP853", "rtol 1e-9", "Kuznetsov", "numpy", "python-control", "bisection", "collocation",
                  "Settings: quick report"):
        assert words in last, words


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


def test_report_bytes_are_the_same_computed_on_one_process_or_two(report, tmp_path, monkeypatch):
    """A second build, on one process, has the bytes of the first, on two: the report is
    reproducible, and does not depend on where its analyses ran."""
    monkeypatch.setenv("WORKBENCH_SERIAL", "1")
    d = load_design(None, ["report.studies=['planes']"])
    serial = tmp_path / "serial.pdf"
    build_report([d], serial, quick=True, progress=False)
    assert serial.read_bytes() == report[0].read_bytes()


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


@pytest.mark.skipif(shutil.which("pdftoppm") is None, reason="pdftoppm (poppler-utils) not installed")
def test_first_pages_render_to_png(report, tmp_path):
    out = tmp_path / "page"
    subprocess.run(["pdftoppm", "-r", "40", "-png", "-f", "1", "-l", "3", str(report[0]), str(out)], check=True)
    pngs = sorted(tmp_path.glob("page*.png"))
    assert len(pngs) == 3 and all(p.stat().st_size > 5000 for p in pngs)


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


def test_a_report_of_several_designs_compares_them(two_report):
    """Issue 11: given several designs (here the paper's pole placement and an LQR),
    the report adds a comparison page after the map, with each controller type and
    the standing depth error."""
    _, path, _ = two_report
    texts = [t.replace("\n", " ") for t in _texts(path)]
    assert len(texts) == len(PAGE_TITLES) + 2  # the comparison and the envelope pages
    page = texts[2]
    assert "3. Comparison of the designs" in page and "pole placement" in page and "lqr" in page
    assert "standing depth" in page
    env = texts[3]
    assert "4. The designs across the speed envelope" in env
    for words in ("0.35 U0", "2 U0", "departed", "returned", "Slowest decay", "speed ramp"):
        assert words in env, words


def test_pages_drawn_in_page_order_give_the_same_report(report, tmp_path, monkeypatch):
    """Page 1 is drawn last and moved to the front of the file's page list; where a
    matplotlib has no such list the pages are drawn in order.  Both files show the
    same pages in the same order."""
    import workbench.presentation.report.pdf as rep_pdf

    monkeypatch.setattr(rep_pdf, "_page_list", lambda pdf: None)
    d = load_design(None, ["report.studies=['planes']"])
    path = tmp_path / "in-order.pdf"
    build_report([d], path, quick=True, progress=False)
    assert _texts(path) == _texts(report[0])


def test_no_text_is_cut_on_any_page(two_report, monkeypatch):
    """Issue 19 item 15: table cells ran under their neighbours ("supercritica", "peak
    plane (") and lines off the page (page 10's last line).  Every table cell fits its
    cell and every text lies on the page, on every page of a two-design report; the
    checker itself finds a cell that does not fit."""
    from matplotlib.figure import Figure

    import workbench.presentation.report.layout as rep

    _, _, figs = two_report
    assert len(figs) == len(PAGE_TITLES) + 2
    for fig in figs:
        assert rep.overflowing_texts(fig) == [], fig.texts[0].get_text()
    fig = Figure(figsize=rep.PAGE)
    monkeypatch.setattr(rep, "_fit_table", lambda *a, **k: None)
    rep._table(fig, [0.1, 0.1, 0.2, 0.1], ["a"], [["a cell far too long for its narrow column"]])
    assert rep.overflowing_texts(fig)


def test_page_1_has_a_title_block_and_the_map_and_locus_zoom_on_the_design_point(report):
    """Issue 19 item 16: date, version, inputs with sha256 and approval lines on page 1;
    insets around the design point (map) and the crossing nearest U0 (root locus)."""
    from workbench import __version__

    texts = [t.replace("\n", " ") for t in _texts(report[0])]
    first = texts[0]
    for words in ("Dive-plane stability report", "2026-12-15", f"workbench {__version__}", "sha256", "Approved:"):
        assert words in first, words
    assert "zoom on the design point" in texts[1] and "upper limit 1.0478" in texts[1]
    assert "zoom on the crossing at U/U0 1.0478" in texts[3]


def test_a_two_design_report_is_a_real_comparison(two_report):
    """Issue 19 item 17: the LQR's P was hidden under the baseline's, its design point
    drawn at T_C' 5.2 instead of 4.75, the caption spoke of shading that was not there,
    and the comparison page had no gains, poles, margins, responses or tolerance."""
    from matplotlib.figure import Figure

    from workbench.presentation import plots
    from workbench.synthesis.compare import compare

    designs, path, _ = two_report
    cmp = compare(designs, levels=60)
    ax = plots.plot_comparison(cmp, ax=Figure().add_subplot())
    stars = [ln for ln in ax.lines if ln.get_marker() == "*"]
    assert sorted(float(ln.get_ydata()[0]) for ln in stars) == [d.T_C for d in designs]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("every design" in t for t in labels) and any(t.startswith("suboff-lqr") for t in labels)
    texts = [t.replace("\n", " ") for t in _texts(path)]
    mp, cp = texts[1], texts[2]
    assert "no region shading" in mp and "Regions are shaded" not in mp
    for words in ("gains K", "poles at U0", "below U0", "above U0", "smallest pitch upset", "pitch (deg)",
                  "depth z (m)", "plane (deg)", "-0.1334", "+4.8 %"):
        assert words in cp, words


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


def test_table_footnote_and_branch_start_follow_the_data(report):
    """Issue 19 items 5 and 7: the footnote omitted that the paper's d is unstable too;
    page 7's branch started at 1.6507 (its first computed cycle) while the Hopf point
    is 1.6503 on pages 1 and 5."""
    texts = [t.replace("\n", " ") for t in _texts(report[0])]
    assert "b, c, d, e have an eigenvalue with positive real part" in texts[4]
    assert "from the Hopf point at U/U0 = 1.6503" in texts[6] and "1.6503" in texts[0]


def test_the_robust_page_claims_a_proof_only_when_there_is_one(report):
    """The baseline is not robust at U0: its page shows the counterexample and says what
    that shows; it claims no proven interval, and the figure's row is not labelled proven."""
    from workbench.presentation.report import TITLES

    texts = [t.replace("\n", " ") for t in _texts(report[0])]
    page = texts[PAGE_TITLES.index(TITLES["robust"])]
    assert "not robustly stable" in page and "What is shown" in page
    assert "What is proven" not in page and "(proven)" not in page


def test_a_schedule_is_compared_in_a_report_but_not_reported_first(cli, tmp_path):
    """A scheduled design has no T_C' family (no map): as the first design of a report it
    is refused in one line and nothing is written; the comparison code takes it beside
    a fixed-gain design (tests/test_schedule_synthesis.py checks compare's numbers)."""
    out = tmp_path / "r.pdf"
    designs = Path(__file__).parent.parent / "designs"
    r = cli("report", str(designs / "suboff-scheduled.toml"), "--quick", "-o", str(out))
    assert r.code == 2 and "first design" in r.err and len(r.err.strip().splitlines()) == 1
    assert not out.exists()
