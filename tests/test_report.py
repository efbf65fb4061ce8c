"""The PDF report: every section, the verdict, reproducible bytes, atomic writes."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from workbench.design import load_design
from workbench.report import PAGE_TITLES, build_report

pypdf = pytest.importorskip("pypdf")


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    d = load_design(None, ["report.studies=['planes']"])
    path = tmp_path_factory.mktemp("rep") / "r.pdf"
    _, verdict = build_report([d], path, quick=True, progress=False)
    return path, verdict


def _texts(path):
    return [p.extract_text() for p in pypdf.PdfReader(str(path)).pages]


def test_report_has_every_section(report):
    path, _ = report
    texts = _texts(path)
    assert len(texts) == 9  # 8 sections + one study page
    wanted = list(PAGE_TITLES[:7]) + ["Parameter study", PAGE_TITLES[8]]
    for page, title in zip(texts, wanted):
        assert title in page.replace("\n", " "), title
    assert "Fig. 14" in texts[7]


def test_report_states_the_verdict_and_the_assumptions(report):
    path, verdict = report
    first = _texts(path)[0].replace("\n", " ")
    assert "stable for 0.2128 < U/U0 < 1.0478" in verdict
    assert "subcritical Hopf bifurcation" in verdict and "supercritical stern-plane reversal" in verdict
    for words in ("stable for 0.2128", "Assumptions", "bow_planes.Z_delta", "defaults.C_D",
                  "roddy1990", "K = ["):
        assert words in first, words


def test_methods_page_names_versions_and_tolerances(report):
    last = _texts(report[0])[-1].replace("\n", " ")
    for words in ("DOP853", "rtol 1e-9", "Kuznetsov", "numpy", "python-control", "bisected"):
        assert words in last, words


def test_report_bytes_are_reproducible(report, tmp_path):
    d = load_design(None, ["report.studies=['planes']"])
    again = tmp_path / "again.pdf"
    build_report([d], again, quick=True, progress=False)
    assert again.read_bytes() == report[0].read_bytes()


def test_interrupted_report_leaves_previous_file(tmp_path, monkeypatch):
    path = tmp_path / "r.pdf"
    path.write_bytes(b"previous report")
    import workbench.report as rep

    def boom(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(rep, "amplitude_response", boom)
    with pytest.raises(KeyboardInterrupt):
        build_report([load_design()], path, quick=True, progress=False)
    assert path.read_bytes() == b"previous report"
    assert [p.name for p in tmp_path.iterdir()] == ["r.pdf"]


def test_report_cli_default_writes_into_reports(cli, tmp_path, monkeypatch):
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

    from workbench.report import Progress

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

    from workbench.plots import save_figure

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
