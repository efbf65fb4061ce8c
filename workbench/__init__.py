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
    "Vehicle": "model.vehicles", "load_vehicle": "model.vehicles", "preset_names": "model.vehicles",
    "Design": "model.design", "load_design": "model.design", "default_design": "model.design",
    "ReducedModel": "model.dynamics", "reduced_model": "model.dynamics", "Loop": "model.loop",
    "plant": "model.plant", "system_matrices": "model.plant", "closed_loop_matrix": "model.plant",
    "closed_loop": ("model.nonlinear", "closed_loop_system"), "closed_loop_ss": "model.control_law",
    "ControlLaw": "model.control_law", "pole_placement": "model.control_law",
    "desired_coefficients": "model.control_law",
    "find_crossings": "linear.crossings", "Crossing": "linear.crossings",
    "CrossingSet": "linear.crossings",
    "eigen_sweep": "linear.eigen", "closed_loop_eigenvalues": "linear.eigen",
    "bifurcation_map": "bifurcation.maps", "map_family": "bifurcation.maps",
    "BifurcationMap": "linear.maps",
    "design_gains": "model.control_law", "family_gains": "model.control_law", "lqr_gains": "model.control_law",
    "normal_forms": "bifurcation.normal_form", "simulate": "timedomain.simulate",
    "cycle_branches": "bifurcation.cycles", "cycle_branches_in_T_C": "bifurcation.cycles",
    "disturbance_tolerance": "timedomain.tolerance", "codim2_points": "bifurcation.codim2",
    "fold_curves": "bifurcation.codim2",
    "speed_margins": "linear.margins", "tc_margins": "linear.margins",
    "coefficient_sensitivity": "linear.margins", "point_readout": "linear.readout",
    "eigen_tables": "paper.verification", "amplitude_response": "paper.verification",
    "compare": "synthesis.compare", "optimize": "synthesis.search", "run_study": "paper.studies",
    "build_report": "presentation.report", "Tuner": "presentation.tune", "tuner": "presentation.notebook",
}

__all__ = sorted(_EXPORTS) + ["__version__"]


def __getattr__(name: str):
    if name in _EXPORTS:
        module, attr = _EXPORTS[name] if isinstance(_EXPORTS[name], tuple) else (_EXPORTS[name], name)
        value = getattr(importlib.import_module(f".{module}", __name__), attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'workbench' has no attribute {name!r}")
