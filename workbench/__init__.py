"""Dive-plane stability workbench.

How far can a submarine's depth autopilot be pushed before it loses stability?  A
vertical-plane model (Papoulias, Bateman & Ornek), pole-placement depth control at a
design speed U0, and the exact bifurcation analysis of the closed loop when the actual
speed U differs from U0.

The public API is re-exported here lazily, so that ``import workbench`` (and the CLI)
stays as fast as importing numpy::

    >>> import workbench as wb
    >>> d = wb.load_design()                      # the built-in SUBOFF baseline
    >>> wb.find_crossings(d).stable_interval()    # U/U0 range of stability
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_EXPORTS = {
    "InputError": "errors", "UncontrollableError": "errors",
    "Vehicle": "vehicles", "load_vehicle": "vehicles", "preset_names": "vehicles",
    "Design": "design", "load_design": "design", "default_design": "design",
    "ReducedModel": "dynamics", "reduced_model": "dynamics",
    "plant": "linear", "system_matrices": "linear", "closed_loop_matrix": "linear",
    "closed_loop": ("nonlinear", "closed_loop_system"), "closed_loop_ss": "control_law",
    "ControlLaw": "control_law", "pole_placement": "control_law",
    "desired_coefficients": "control_law",
    "find_crossings": "analysis.crossings", "Crossing": "analysis.crossings",
    "CrossingSet": "analysis.crossings",
    "eigen_sweep": "analysis.eigen", "closed_loop_eigenvalues": "analysis.eigen",
    "bifurcation_map": "analysis.maps", "map_family": "analysis.maps",
    "BifurcationMap": "analysis.maps",
    "design_gains": "control_law", "family_gains": "control_law", "lqr_gains": "control_law",
    "normal_forms": "analysis.normal_form", "simulate": "analysis.simulate",
    "cycle_branches": "analysis.cycles", "cycle_branches_in_T_C": "analysis.cycles",
    "disturbance_tolerance": "analysis.tolerance", "codim2_points": "analysis.codim2",
    "fold_curves": "analysis.codim2",
    "speed_margins": "analysis.margins", "tc_margins": "analysis.margins",
    "coefficient_sensitivity": "analysis.margins", "point_readout": "analysis.readout",
    "eigen_tables": "analysis.verification", "amplitude_response": "analysis.verification",
    "compare": "synthesis.compare", "optimize": "synthesis.search", "run_study": "synthesis.studies",
    "build_report": "report", "Tuner": "tune",
}

__all__ = sorted(_EXPORTS) + ["__version__"]


def __getattr__(name: str):
    if name in _EXPORTS:
        module, attr = _EXPORTS[name] if isinstance(_EXPORTS[name], tuple) else (_EXPORTS[name], name)
        value = getattr(importlib.import_module(f".{module}", __name__), attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'workbench' has no attribute {name!r}")
