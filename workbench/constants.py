"""Constants shared by every layer: one home, so that a value is changed once.

Units are SI unless named.  Import from here, not from the module that first used a
value.
"""

from __future__ import annotations

__all__ = ["STANDARD_HEAVE_DISTURBANCE", "STANDARD_DISTURBANCE", "MAP_U_RATIO", "MAP_T_C", "MAP_LEVELS",
           "REPORT_STUDIES", "KNOT", "OFFSET_FRACTION_OF_WEIGHT", "REGION_GRID", "REGION_GRID_COARSE",
           "REGION_GRID_STUDY", "DELTA_SAT_MIN", "PAPER_T_C", "IMAG_ZERO", "SIMULATION_DURATION",
           "RUN_DURATION"]

#: The seed paper's control time constant T_C' (dimensionless) of its Figs 2-5 and Tables 1-2.
PAPER_T_C = 4.75

#: An eigenvalue whose imaginary part (rad/s) is at most this is counted real.
IMAG_ZERO = 1e-9

#: The default length of a nonlinear simulation (s): the seed paper's runs.
SIMULATION_DURATION = 2000.0
#: The length of each run of a shorter, repeated analysis (s): Table 1's simulations, the
#: tolerance ensembles of the report, comparisons and sweeps, the tuner's click response.
RUN_DURATION = 1000.0

#: The smallest plane saturation angle (rad) a vehicle or design may give: below it the
#: saturated loop's normal forms lose every digit (1e-150 gave NaN in l1).
DELTA_SAT_MIN = 1e-4

#: The seed paper's standard disturbance: an initial heave velocity of 0.03 m/s.
STANDARD_HEAVE_DISTURBANCE = 0.03
#: The same as a state (theta rad, w m/s, q rad/s, z m).
STANDARD_DISTURBANCE = (0.0, STANDARD_HEAVE_DISTURBANCE, 0.0, 0.0)

#: Default map window: U/U0 range, T_C' range (the paper's maps) and number of levels.
MAP_U_RATIO = (0.05, 2.0)
MAP_T_C = (0.5, 30.0)
MAP_LEVELS = 400

#: Region-classification grids (n_T, n_u): a single map's, a comparison's (several
#: designs), a parameter study's (one per member).
REGION_GRID = (200, 320)
REGION_GRID_COARSE = (120, 200)
REGION_GRID_STUDY = (100, 160)

#: Parameter studies a design can ask its report for (workbench.paper.studies).
REPORT_STUDIES = ("speed", "metacentric", "bowplanes", "lowspeed", "planes", "trim")

#: m/s per knot.
KNOT = 1852.0 / 3600.0

#: The constant heave force of the steady-error comparison: 1 % of the weight.
OFFSET_FRACTION_OF_WEIGHT = 0.01

