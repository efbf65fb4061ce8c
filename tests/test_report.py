"""The PDF report of one design: every section, the verdict, reproducible bytes."""

from __future__ import annotations

import os
import shutil
import subprocess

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


def test_report_bytes_are_the_same_computed_on_one_process_or_two(report, tmp_path, monkeypatch):
    """A second build, on one process, has the bytes of the first, on two: the report is
    reproducible, and does not depend on where its analyses ran."""
    monkeypatch.setenv("WORKBENCH_SERIAL", "1")
    d = load_design(None, ["report.studies=['planes']"])
    serial = tmp_path / "serial.pdf"
    build_report([d], serial, quick=True, progress=False)
    assert serial.read_bytes() == report[0].read_bytes()


@pytest.mark.skipif(shutil.which("pdftoppm") is None and not os.environ.get("CI"),
                    reason="pdftoppm (poppler-utils) not installed")
def test_first_pages_render_to_png(report, tmp_path):
    """The first three pages render (pdftoppm); under CI, where .ci/run installs
    poppler-utils, a missing pdftoppm fails rather than skips."""
    out = tmp_path / "page"
    subprocess.run(["pdftoppm", "-r", "40", "-png", "-f", "1", "-l", "3", str(report[0]), str(out)], check=True)
    pngs = sorted(tmp_path.glob("page*.png"))
    assert len(pngs) == 3 and all(p.stat().st_size > 5000 for p in pngs)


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


def test_the_amplitude_page_says_where_a_branch_ends_on_another_equilibrium():
    """A branch whose cycle shrank onto a secondary equilibrium (`end_equilibrium`, as
    suboff-slow's at its T_C') is drawn down to zero amplitude where level flight has no
    Hopf point; the page's note says which equilibrium, and where its Hopf point is.  A
    branch that ended otherwise says nothing more."""
    from types import SimpleNamespace

    from workbench.presentation.report.back import _branches

    orbits = [{"branch": 0, "u_ratio": u, "theta_deg": 1.0, "stable": False} for u in (0.51, 0.6)]
    orbits += [{"branch": 1, "u_ratio": 0.9, "theta_deg": 2.0, "stable": True}]
    eq = {"x": [-0.0349, -0.0195, 0.0, -322.9], "u_ratio": 0.620948, "omega": 0.2632}
    cb = SimpleNamespace(branches=[SimpleNamespace(hopf_u_ratio=0.5028, end_equilibrium=eq),
                                   SimpleNamespace(hopf_u_ratio=0.98, end_equilibrium=None)])
    lines = _branches(SimpleNamespace(orbits=orbits, branches=cb, simulations=[]))
    assert lines[0].endswith("It ends on the equilibrium at -2.0 deg pitch, -323 m depth offset, at its Hopf point "
                             "U/U0 = 0.6209.")
    assert "ends on" not in lines[1]
