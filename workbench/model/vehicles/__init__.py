"""Vehicle data: loading, validation and hull geometry (the bottom layer)."""

from workbench.model.vehicles.hull import Hull
from workbench.model.vehicles.vehicle import HYDRO_KEYS, Provenance, Vehicle, load_vehicle, preset_names

__all__ = ["Hull", "HYDRO_KEYS", "Provenance", "Vehicle", "load_vehicle", "preset_names"]
