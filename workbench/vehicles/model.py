"""Moved to :mod:`workbench.model.vehicles.vehicle` (issue 21); this path is kept for one release."""

import sys

from workbench.model.vehicles import vehicle as _moved

sys.modules[__name__] = _moved
