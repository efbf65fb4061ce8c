"""PDF design reports: every figure and table a design review needs, reproducibly.

``build_report(designs, path)`` writes a multi-page vector PDF (A4 landscape,
matplotlib, no LaTeX).  The pages come from a registry (:data:`PAGES`: title and
builder), so their numbers and the progress total follow by themselves:

1. Design summary: the verdict, the margins (speed in U/U0, m/s and knots; T_C';
   coefficient uncertainty; the disturbance the boat survives at U0), the design, its
   gains with units, the crossings, sources and assumptions.
2. Bifurcation map, with the paper's points a-e and the codimension-2 points.
3. l1 along the Hopf boundaries (Fig. 4) and the drag term d2 at the design T_C'.
4. Root locus in U (Fig. 6) with the design poles and the axis crossings.
5. Tables 1 and 2: ours beside the paper's.
6. Time histories at a stable, a cycling and a departing point.
7. Amplitude response: whole cycle branches through their folds, simulations on top.
8. Disturbance tolerance along U/U0 (the paper's dynamic loss of stability).
9. Loop margins at the plane input along U/U0 (disk, gain and phase).
10. Robust stability over the coefficient bands, proven.
11. Where this model differs from the paper, with numbers.
12. The parameter studies the design asks for (``[report] studies = [...]``).
13. How every number was computed: methods, settings, versions.

The quick analyses run first in this process; the long ones (simulations,
continuation, margins) run on two worker processes where the machine has them, and
each page is drawn as soon as what it shows is ready (page 1, which summarises
everything, is drawn last and put first).  The drawing computes nothing.  The file is
byte-identical for the same inputs and versions (no timestamps in the PDF metadata,
plotted coordinates rounded to 4 significant digits) and written atomically.
"""

from __future__ import annotations

from workbench.presentation import plots  # noqa: F401  (the module the pages draw with)
from workbench.presentation.report.analyses import ReportData, compute
from workbench.presentation.report.layout import TITLES, file_label, overflowing_texts, report_date, verdict
from workbench.presentation.report.pdf import PAGE_TITLES, PAGES, build_report
from workbench.progress import Progress  # noqa: F401 - the report's bar (and the name the tests use)

__all__ = ["build_report", "PAGES", "PAGE_TITLES", "TITLES", "verdict", "compute", "ReportData", "file_label",
           "overflowing_texts", "report_date"]
