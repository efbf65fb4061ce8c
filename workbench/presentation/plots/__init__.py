"""Figures: one function per figure, each drawing on (and returning) a matplotlib Axes.

This is the presentation layer: nothing in the numerical core imports it except
lazily, from the results' ``plot()`` methods.  Every result's ``plot()`` returns a
:class:`ResultPlot` (python-control's ``ControlPlot`` is the model): the figure, the
axes drawn on (a 2-D array) and the lines on them.
"""

from __future__ import annotations

from workbench.presentation.plots.base import (  # noqa: F401
    CODIM2_MARKS,
    CRITICALITY_COLOURS,
    CRITICALITY_TEXT,
    PLOT_DIGITS,
    REGION_COLOURS,
    REGION_ORDER,
    REGION_TEXT,
    ResultPlot,
    add_region_strips,
    design_title,
    mark_knots,
    mark_points,
    quantize_figure,
    save_figure,
    strip_polygons,
)
from workbench.presentation.plots.maps import (  # noqa: F401
    CYCLE_CODIM2_MARKS,
    CYCLE_CURVE_STYLES,
    plot_comparison,
    plot_criticality_panels,
    plot_dynamic_loss,
    plot_family,
    plot_l1,
    plot_map,
    plot_trim_map,
)
from workbench.presentation.plots.responses import (  # noqa: F401
    plot_amplitude_response,
    plot_cycle_branches,
    plot_eigenvalues,
    plot_frequencies,
    plot_loop_margins,
    plot_profile,
    plot_root_locus,
    plot_time_history,
    plot_tolerance,
)
from workbench.presentation.plots.synthesis import (  # noqa: F401
    plot_optimization,
    plot_responses,
    plot_robust,
    plot_schedule,
    plot_stable_intervals,
    plot_sweep,
)

__all__ = ["ResultPlot", "plot_sweep", "plot_eigenvalues", "plot_dynamic_loss", "plot_optimization", "plot_robust",
           "plot_map", "plot_family", "plot_comparison", "plot_criticality_panels", "plot_trim_map", "plot_root_locus",
           "plot_time_history", "plot_l1", "plot_amplitude_response", "plot_cycle_branches", "plot_tolerance",
           "quantize_figure", "save_figure", "REGION_COLOURS", "CRITICALITY_COLOURS"]
