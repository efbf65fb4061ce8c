"""Design-space sweeps and coefficient uncertainty (issue 12).

A sweep specification (TOML) names a base design, the design parameters to vary (a
grid, or a Latin hypercube over ranges) and how many random draws of the hydrodynamic
coefficients to take at each design point, within the relative bands the vehicle file
gives with their sources (Roddy 1990, Appendix C for SUBOFF).  Every case (one design
point, one draw) is analysed exactly: the crossings of the imaginary axis and the
verified stable interval at the design T_C' (:func:`..analysis.crossings.find_crossings`),
and on request the criticality of the two bounding crossings, the area of region I of
the map (stable, over U/U0 and T_C'), the disturbance tolerance and simulations.

Cases are stored as they finish (:mod:`.store`), keyed by the SHA-256 of their inputs,
so a killed sweep resumes where it stopped and a changed specification recomputes only
the cases that changed.  They run here, on local processes or on a Dask cluster
(:mod:`.executors`), with the same results.

:func:`summarize` turns the stored cases into the robust answers: the probability that
a design point is stable at each U/U0 (and over U/U0 and T_C' with region data),
quantiles of the stable interval's ends, the worst case found over the coefficient box
(by optimisation from the worst draws, each point checked by the exact analysis; it is
the worst case *found*, not a guarantee), and which coefficients matter most (Spearman
rank correlation; Sobol indices with SALib when the spec asks for them).

Specification keys (every one checked before any work starts)::

    name = "suboff-uncertainty"        # default: the file's stem
    design = "../designs/suboff-baseline.toml"   # default: the built-in baseline
    seed = 1                           # of every random draw
    [parameters]                       # optional design sweep
    z_GB = [0.03, 0.06, 0.12]          # values, or
    T_C = { range = [3.0, 8.0], levels = 6 }     # levels of a grid (ranges for "lhs")
    [sampling]
    method = "grid"                    # or "lhs" (Latin hypercube over the ranges)
    points = 20                        # lhs: number of design points
    [uncertainty]
    draws = 200                        # coefficient draws per design point (0: nominal)
    method = "lhs"                     # "lhs", "random" (uniform) or "sobol" (SALib)
    scale = 1.0                        # multiplies every band
    coefficients = ["M_w", "Z_w"]      # default: every coefficient with a band
    bands = { M_w = 0.08 }             # relative half-widths replacing the vehicle's
    gains = "nominal"                  # or "retuned": each draw's own pole placement
    [outputs]
    criticality = true                 # l1 / a3 of the bounding crossings
    region = 16                        # T_C' levels for region I (0: off)
    tolerance = 0                      # speeds of the disturbance tolerance (0: off)
    simulate = []                      # U/U0 of nonlinear simulations per case
    [worst_case]
    starts = 2                         # optimisation starts per end and point (0: off)
"""

from workbench.synthesis.sweep.cases import SweepRun, evaluate_case, run_sweep
from workbench.synthesis.sweep.export import case_rows, to_pandas, write_csv
from workbench.synthesis.sweep.spec import (
    COEFFICIENTS,
    MAX_CASES,
    SWEEP_PARAMETERS,
    SweepCase,
    SweepSpec,
    design_point,
    latin_hypercube,
    load_spec,
    nominal_gains,
    perturbed,
)
from workbench.synthesis.sweep.summary import QUANTILES, PointSummary, SweepSummary, spearman, summarize
from workbench.synthesis.sweep.worst import worst_case

__all__ = ["SweepSpec", "SweepCase", "SweepSummary", "load_spec", "run_sweep", "summarize", "evaluate_case",
           "SWEEP_PARAMETERS", "COEFFICIENTS"]

__all__ += ["SweepRun", "PointSummary", "QUANTILES", "MAX_CASES", "design_point", "perturbed", "nominal_gains",
            "latin_hypercube", "spearman", "worst_case", "case_rows", "to_pandas", "write_csv"]
