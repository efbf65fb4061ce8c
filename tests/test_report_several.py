"""The report of several designs: the comparison and envelope pages, every text on its page."""

from __future__ import annotations

from pathlib import Path

import pytest

from workbench.model.design import load_design
from workbench.presentation.report import PAGE_TITLES, build_report

pypdf = pytest.importorskip("pypdf")

@pytest.fixture(scope="module")
def two_report(tmp_path_factory):
    """One quick report of the baseline and the LQR, built once for the comparison
    tests, with every page's figure kept (for the checks on their artists)."""

    import workbench.presentation.report as rep
    import workbench.presentation.report.pdf as pdf

    designs = Path(__file__).parent.parent / "designs"
    ds = [load_design(designs / "suboff-baseline.toml"), load_design(designs / "suboff-lqr.toml")]
    path = tmp_path_factory.mktemp("two") / "two.pdf"
    figs, keep, start, data = [], rep.plots.quantize_figure, pdf._start, []
    rep.plots.quantize_figure = lambda fig, *a, **k: (figs.append(fig), keep(fig, *a, **k))[1]
    pdf._start = lambda *a, **k: (data.append(start(*a, **k)), data[-1])[1]
    try:
        build_report(ds, path, quick=True, progress=False)
    finally:
        rep.plots.quantize_figure, pdf._start = keep, start
    return ds, path, figs, data[0]


def test_a_report_of_several_designs_compares_them(two_report):
    """Issue 11: given several designs (here the paper's pole placement and an LQR),
    the report adds a comparison page after the map, with each controller type and
    the standing depth error."""
    _, path, _, _ = two_report
    texts = [t.replace("\n", " ") for t in _texts(path)]
    assert len(texts) == len(PAGE_TITLES) + 2  # the comparison and the envelope pages
    page = texts[2]
    assert "3. Comparison of the designs" in page and "pole placement" in page and "lqr" in page
    assert "standing depth" in page
    env = texts[3]
    assert "4. The designs across the speed envelope" in env
    for words in ("0.35 U0", "2 U0", "departed", "returned", "Slowest decay", "speed ramp"):
        assert words in env, words


def test_no_text_is_cut_on_any_page(two_report, monkeypatch):
    """Issue 19 item 15: table cells ran under their neighbours ("supercritica", "peak
    plane (") and lines off the page (page 10's last line).  Every table cell fits its
    cell and every text lies on the page, on every page of a two-design report; the
    checker itself finds a cell that does not fit."""
    from matplotlib.figure import Figure

    import workbench.presentation.report.layout as rep

    _, _, figs, _ = two_report
    assert len(figs) == len(PAGE_TITLES) + 2
    for fig in figs:
        assert rep.overflowing_texts(fig) == [], fig.texts[0].get_text()
    fig = Figure(figsize=rep.PAGE)
    monkeypatch.setattr(rep, "_fit_table", lambda *a, **k: None)
    rep._table(fig, [0.1, 0.1, 0.2, 0.1], ["a"], [["a cell far too long for its narrow column"]])
    assert rep.overflowing_texts(fig)


def test_a_two_design_report_is_a_real_comparison(two_report):
    """Issue 19 item 17: the LQR's P was hidden under the baseline's, its design point
    drawn at T_C' 5.2 instead of 4.75, the caption spoke of shading that was not there,
    and the comparison page had no gains, poles, margins, responses or tolerance."""
    from matplotlib.figure import Figure

    from workbench.presentation import plots
    from workbench.synthesis.compare import compare

    designs, path, _, _ = two_report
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


def test_four_designs_fit_the_comparison_and_envelope_pages(two_report):
    """A report compares up to 4 designs (the issue's pole placement, LQR, robust fixed
    gains and schedule; more are refused): with four, every cell of the comparison and
    envelope pages still holds its text (four once drew the envelope page's rows over
    each other and failed on the comparison page) and every axes has room."""
    from dataclasses import replace

    import workbench.presentation.report.front as front
    import workbench.presentation.report.layout as lay
    from workbench.presentation.cli.workflows import MAX_REPORT_DESIGNS

    _, _, _, data = two_report
    n = MAX_REPORT_DESIGNS // 2
    six = replace(data, designs=list(data.designs) * n, summaries=tuple(data.summaries) * n)
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    for fig in (front._comparison_page(six, 3), front._envelope_page(six, 4)):
        FigureCanvasAgg(fig).draw()  # laid out as the report draws it (legends placed)
        bad = lay.overflowing_texts(fig)
        assert not bad, "; ".join(bad)
        assert all(ax.get_position().height > 0.03 for ax in fig.axes), fig.texts[0].get_text()


def _texts(path):
    return [p.extract_text() for p in pypdf.PdfReader(str(path)).pages]
