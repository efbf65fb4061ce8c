"""Vehicle data: loading, validation and hull geometry (the bottom layer)."""

from .hull import Hull
from .model import HYDRO_KEYS, Provenance, Vehicle, load_vehicle, preset_names

__all__ = ["Hull", "HYDRO_KEYS", "Provenance", "Vehicle", "load_vehicle", "preset_names"]
