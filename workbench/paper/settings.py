"""How long and how many: the run settings of the report and of ``workbench verify``
(quick and full), in one place that the methods page reads too."""

from __future__ import annotations

from dataclasses import dataclass

from workbench.constants import RUN_DURATION, SIMULATION_DURATION

__all__ = ["RunSettings", "REPORT_FULL", "REPORT_QUICK", "VERIFY_FULL", "VERIFY_QUICK"]


@dataclass(frozen=True)
class RunSettings:
    """How long and how many: the runs behind the report's pages and ``workbench verify``.

    Attributes
    ----------
    table_duration : float
        Length of each Table 1 simulation (s).
    amplitude_speeds : int
        Speeds simulated on the amplitude response (Fig. 5).
    amplitude_orbit_steps : int
        Continuation steps of each periodic-orbit branch there.
    amplitude_duration : float
        Length of each of those simulations (s).
    tolerance_speeds : int
        Speeds of the disturbance tolerance (U0 and speeds clustered toward the ends).
    history_duration : float
        Length of the time histories (s).
    study_levels : int or None
        T_C' levels of a parameter study's maps; None: the design's.
    """

    table_duration: float
    amplitude_speeds: int
    amplitude_orbit_steps: int
    amplitude_duration: float
    tolerance_speeds: int
    history_duration: float
    study_levels: int | None


#: The full and the quick report (``workbench report [--quick]``; the methods page states them).
REPORT_FULL = RunSettings(table_duration=RUN_DURATION, amplitude_speeds=6, amplitude_orbit_steps=4,
                          amplitude_duration=3000.0, tolerance_speeds=8, history_duration=SIMULATION_DURATION,
                          study_levels=None)
REPORT_QUICK = RunSettings(table_duration=600.0, amplitude_speeds=3, amplitude_orbit_steps=2,
                           amplitude_duration=1500.0, tolerance_speeds=6, history_duration=800.0, study_levels=120)
#: ``workbench verify [--quick]``: the paper's checks sample the amplitude response more
#: densely than the report's page (10 and 4 speeds against 6 and 3).
VERIFY_FULL = RunSettings(table_duration=RUN_DURATION, amplitude_speeds=10, amplitude_orbit_steps=6,
                          amplitude_duration=3000.0, tolerance_speeds=8, history_duration=SIMULATION_DURATION,
                          study_levels=None)
VERIFY_QUICK = RunSettings(table_duration=600.0, amplitude_speeds=4, amplitude_orbit_steps=3,
                           amplitude_duration=3000.0, tolerance_speeds=6, history_duration=800.0, study_levels=120)
