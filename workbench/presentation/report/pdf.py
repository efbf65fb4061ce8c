"""The page registry and the PDF: pages drawn as their analyses finish, in a fixed
order, then put in page order; written atomically."""

from __future__ import annotations

from pathlib import Path

from matplotlib.backends.backend_pdf import PdfPages

from workbench import __version__
from workbench._checks import checked, designs, flag, path_like
from workbench.presentation import plots
from workbench.presentation.report.analyses import ReportData, _executor, _start
from workbench.presentation.report.back import (
    _amplitude_page,
    _differences_page,
    _loop_margins_page,
    _methods_page,
    _robust_page,
    _study_page,
    _sweep_page,
    _table_page,
    _time_history_page,
    _tolerance_page,
)
from workbench.presentation.report.front import (
    _comparison_page,
    _envelope_page,
    _l1_page,
    _locus_page,
    _map_page,
    _summary_page,
)
from workbench.presentation.report.layout import TITLES, verdict
from workbench.progress import Progress  # noqa: F401 - the report's bar (and the name the tests use)

#: The report's pages in order: (title, builder(data, number) -> Figure).  The studies
#: the design asks for come before the last page.
PAGES = tuple((TITLES[key], build) for key, build in (
    ("summary", _summary_page),
    ("map", _map_page),
    ("l1", _l1_page),
    ("locus", _locus_page),
    ("table", _table_page),
    ("histories", _time_history_page),
    ("amplitude", _amplitude_page),
    ("tolerance", _tolerance_page),
    ("loop_margins", _loop_margins_page),
    ("robust", _robust_page),
    ("differences", _differences_page),
    ("methods", _methods_page),
))
PAGE_TITLES = tuple(t for t, _ in PAGES)

#: The order the pages are drawn in (not the order the file shows): first those whose
#: analyses are ready first, and page 1, which summarises them all, last.
_DRAW_RANK = {_table_page: 1, _differences_page: 1, _loop_margins_page: 1, _time_history_page: 2, _amplitude_page: 3,
              _tolerance_page: 4, _robust_page: 4, _envelope_page: 4, _summary_page: 9}
_STUDY_RANK = 5


@checked(designs=designs, path=path_like, quick=flag, progress=flag, folds=flag)
def build_report(designs, path, *, quick: bool = False, progress: bool = True, sweep=None, folds: bool = False):
    """Write the PDF report of ``designs`` (the first is reported in detail) to ``path``.

    Parameters
    ----------
    designs : sequence of Design
        The first is reported in detail; the others' boundaries are overlaid on the map.
    path : path
        The PDF to write (atomically: all of it or nothing).
    quick : bool
        Shorter simulations (the settings are stated on the methods page).
    progress : bool
        A progress bar on standard error, when it is a terminal.
    sweep : SweepSummary, optional
        A sweep's summary (:func:`workbench.synthesis.sweep.summarize`), shown on a page
        of its own before the methods page.
    folds : bool
        Draw the fold-of-cycles curves (:func:`workbench.bifurcation.atlas.fold_atlas`,
        the model without drag) on the map page; about 20 s more.

    Returns
    -------
    (path, verdict sentence)
    """
    designs = list(designs)
    d = designs[0]
    studies = list(getattr(d, "report_studies", ()) or ())
    pages = list(PAGES[:-1])
    if len(designs) > 1:
        pages.insert(2, (TITLES["comparison"], _comparison_page))
        pages.insert(3, (TITLES["envelope"], _envelope_page))
    ranks = [_DRAW_RANK.get(build, 0) for _, build in pages]
    for k, name in enumerate(studies):
        pages.append((f"Parameter study: {name}",
                      lambda dt, n, k=k: _study_page(dt.wait("studies").studies[k], n)))
        ranks.append(_STUDY_RANK)
    if sweep is not None:
        pages.append((f"Coefficient uncertainty and design sweep: {sweep.spec.name}",
                      lambda dt, n: _sweep_page(sweep, n)))
        ranks.append(1)
    pages.append(PAGES[-1])
    ranks.append(0)
    prog = Progress(1 + len(pages), progress)
    path = Path(path)
    try:
        with _executor() as ex:
            prog.step("analysis")
            data = _start(designs, quick, ex, folds=folds)
            data.pages = {title: n for n, (title, _) in enumerate(pages, start=1)}
            _write_pdf(data, pages, ranks, path, prog)
    finally:
        prog.close()
    return path, verdict(d, data.cs)


def _page_list(pdf):
    """The list of page objects of an open PdfPages, in the order the file shows them
    (matplotlib's PdfFile.pageList; None where a matplotlib version has no such list)."""
    ensure = getattr(pdf, "_ensure_file", None)
    pages = getattr(ensure(), "pageList", None) if callable(ensure) else None
    return pages if isinstance(pages, list) else None


def _write_pdf(data: ReportData, pages, ranks, path: Path, prog) -> None:
    """Draw and write the pages as their analyses finish, in the order of ``ranks``
    (page 1, which summarises them all, last), then put the file's page list in page
    order.  The drawing order is fixed, so the bytes do not depend on which analysis
    finished first."""
    from workbench._atomic import atomic_write

    meta = {"Title": "Dive-plane stability report", "Creator": f"workbench {__version__}",
            "Producer": f"workbench {__version__} (matplotlib)", "CreationDate": None, "ModDate": None}

    def write(tmp):
        with PdfPages(tmp, metadata=meta) as pdf:
            plist = _page_list(pdf)
            order = sorted(range(len(pages)), key=lambda i: (ranks[i], i)) if plist is not None else \
                list(range(len(pages)))
            for i in order:
                title, build = pages[i]
                prog.step(title[:40])
                pdf.savefig(plots.quantize_figure(build(data, i + 1)))
            if plist is not None:
                shown = dict(zip(order, list(plist), strict=False))
                plist[:] = [shown[i] for i in range(len(pages))]

    atomic_write(path, write)
