"""Moved to :mod:`workbench.model.vehicles.hull` (issue 21); this path is kept for one release."""

import sys

from workbench.model.vehicles import hull as _moved

sys.modules[__name__] = _moved
