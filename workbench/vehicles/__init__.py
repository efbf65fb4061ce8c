"""Moved to :mod:`workbench.model.vehicles` (issue 21); this path is kept for one release."""

from workbench.model.vehicles import *  # noqa: F403
from workbench.model.vehicles import __all__  # noqa: F401
